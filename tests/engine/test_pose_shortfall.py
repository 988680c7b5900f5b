"""What a calibration's poses lack, in words (usecases/pose_shortfall.py)."""
from ThreePlanesWorkbench.usecases.pose_shortfall import more_poses_text


def test_poses_that_determine_everything_lack_nothing():
    assert more_poses_text(None) == ""
    assert more_poses_text({}) == ""
    assert more_poses_text({"rank": 57, "unknowns": 57}) == ""
    assert more_poses_text({"per_link": [{"free_parameters": 9, "rank": 9}] * 6}) == ""
    assert more_poses_text({"condition": 12.0}) == ""  # no rank: nothing to say


def test_the_full_method_gains_six_equations_a_pose_at_most():
    # 57 unknowns, rank 44: 13 missing, six a pose at most -> 3 more poses (not 2)
    assert more_poses_text({"rank": 44, "unknowns": 57}) == (
        "At least 3 more poses are needed (each pose adds at most 6 equations), moving the "
        "links differently from the poses measured (Drive the robot: Plan poses).")
    assert more_poses_text({"rank": 56, "unknowns": 57}).startswith(
        "At least 1 more pose is needed (each pose adds at most 6 equations)")


def test_the_papers_method_needs_what_its_worst_link_lacks():
    links = [{"free_parameters": 9, "rank": r} for r in (9, 7, 9, 4, 8, 9)]
    assert more_poses_text({"per_link": links}).startswith(
        "At least 5 more poses are needed (each pose adds one equation per link)")
