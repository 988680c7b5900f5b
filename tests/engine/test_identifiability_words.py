"""The identifiability report in words (usecases/identifiability_words.py): what the poses
cannot determine, the parameters identified least precisely, and the poses that would help.

The twins' poses here leave out a known motion: poses that translate and turn only about Z
lack the tilts, so a tilt about X or Y makes the rank full and nothing else does; poses
that only translate cannot see a link's two ends shifting together (rank 39 of 57); and a
full-rank set without tilts about X is helped most by a tilt about X.
"""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.plan import design_jacobian
from ThreePlanesWorkbench.engine.plan.pose_advice import advise_poses
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.usecases import identifiability_words as words_of
from twin_poses import displacements, random_poses


@pytest.fixture(scope="module")
def twin():
    return make_twin(seed=3)


def test_translations_and_turns_about_z_lack_the_tilts(twin):
    params = twin.truth
    h = displacements(params, random_poses(2, 12, zero_columns=(4, 5)))
    advice = advise_poses(params, h)
    assert advice.rank_before < 57
    full = [c for c in advice.candidates if c.rank_after == 57]
    assert full and {(c.kind, c.axis) for c in full} <= {("rotation", "X"), ("rotation", "Y")}
    assert advice.best in full and advice.best.smallest_after > 0
    words = words_of.advice_paragraphs(advice)[0]
    assert f"a {advice.best.words} from home" in words
    assert "then every unknown is determined" in words


def test_hardly_tilted_poses_are_helped_most_by_a_tilt(twin):
    # Full rank, but the poses tilt about X and Y by 0.05 deg at most (they translate and
    # turn about Z fully): the weakest combinations need a tilt, which a translation or a
    # turn about Z hardly gives.
    params = twin.truth
    poses = np.random.default_rng(0).uniform(-1, 1, (12, 6)) * [8, 8, 8, 4, 0.05, 0.05]
    h = displacements(params, poses)
    advice = advise_poses(params, h)
    assert advice.rank_before == 57 and advice.smallest_before > 0
    smallest = [c.smallest_after for c in advice.candidates]
    assert smallest == sorted(smallest, reverse=True)
    tilts = advice.candidates[:4]
    assert {(c.kind, c.axis) for c in tilts} == {("rotation", "X"), ("rotation", "Y")}
    others = advice.candidates[4:]
    assert advice.best.smallest_after > 2.5 * advice.smallest_before
    assert max(c.smallest_after for c in others) < advice.best.smallest_after / 1.5
    # Independently: the smallest singular value of the column-scaled Jacobian with the
    # pose added, the columns scaled as the advice does (measured and every candidate).
    J0 = design_jacobian.model_jacobian(params, h)[0].reshape(-1, 57)
    Jc = design_jacobian.model_jacobian(params, displacements(params, [c.pose for c in
                                                                        advice.candidates]))[0]
    scale = np.sqrt((J0 ** 2).sum(0) + (Jc ** 2).sum((0, 1)))
    s = np.linalg.svd(np.vstack([J0, Jc[0]]) / scale, compute_uv=False)
    assert s[-1] == pytest.approx(advice.best.smallest_after, rel=1e-9)
    words = words_of.advice_paragraphs(advice)[0]
    assert f"a {advice.best.words} from home: makes the worst determined combination" in words
    assert "Turning the platform (about X, Y) is what these poses lack" in words


def test_the_report_in_words_names_what_is_missing_and_what_helps(twin):
    params = twin.truth
    h = displacements(params, random_poses(1, 12, zero_columns=(3, 4, 5)))
    data = design_jacobian.design_report(params, h).to_dict()
    text = "\n\n".join(words_of.identifiability_paragraphs(data, advise_poses(params, h), 12))
    assert "These 12 poses leave 18 of the 57 unknowns undetermined" in text
    assert "At least 3 more poses are needed" in text
    assert "its platform joint and its carriage joint shifted together along" in text
    assert "unless the platform turns" in text
    assert "Turning the platform (about X, Y, Z) is what these poses lack" in text
    assert "tilt about" in text and "translation along" not in text
    # No jargon: the words of the full method's internals stay out.
    for jargon in ("rank", "singular", "Jacobian", "B_z", "P_z", "column-scaled"):
        assert jargon not in text
    # Without the poses' displacements the report says why it cannot advise.
    text = "\n".join(words_of.identifiability_paragraphs(data, None, 12, "pose 3 is gone"))
    assert "cannot be worked out: pose 3 is gone" in text


def test_the_seed_methods_report_per_link():
    data = {"per_link": [{"link": k, "rank": 9 if k != 2 else 7, "free_parameters": 9,
                          "condition": 50.0 * k} for k in range(1, 7)]}
    text = "\n".join(words_of.identifiability_paragraphs(data, None))
    assert "link 2: 2 combinations" in text and "At least 2 more poses" in text
    data["per_link"][1]["rank"] = 9
    text = "\n".join(words_of.identifiability_paragraphs(data, None))
    assert "worst determined is link 6 (condition number 300" in text


def test_the_least_precise_parameters_are_named_with_their_std():
    std = np.full(60, 2e-3)
    std.reshape(6, 10)[:, 6:9] = 1e-5   # the track directions' components (unit-free)
    std[13] = 0.55     # link 2 Bx... index 13 is link 2's 4th: Bx
    std[15] = 0.04     # link 2 Bz
    std[26] = 1e-4     # link 3 uy: 0.344 arc-minutes
    text = words_of.precision_paragraphs(std)[0]
    assert text.startswith("Least precisely identified (one standard deviation): "
                           "B2x (carriage joint 2 at home, X in {b}) +-0.55 mm, "
                           "B2z (carriage joint 2 at home, Z in {b}) +-40 um, ")
    assert "track 3's, +-0.344 arc-minutes" in text
    assert words_of.precision_paragraphs(None) == []
    assert words_of.precision_paragraphs(np.full(60, np.nan)) == []


# -- more_poses_text: the Calibrate panel's one sentence ---------------------------

def test_poses_that_determine_everything_lack_nothing():
    assert words_of.more_poses_text(None) == ""
    assert words_of.more_poses_text({}) == ""
    assert words_of.more_poses_text({"rank": 57, "unknowns": 57}) == ""
    assert words_of.more_poses_text({"per_link": [{"free_parameters": 9, "rank": 9}] * 6}) == ""
    assert words_of.more_poses_text({"condition": 12.0}) == ""  # no rank: nothing to say


def test_the_full_method_gains_six_equations_a_pose_at_most():
    # 57 unknowns, rank 44: 13 missing, six a pose at most -> 3 more poses (not 2)
    assert words_of.more_poses_text({"rank": 44, "unknowns": 57}) == (
        "At least 3 more poses are needed (each pose adds at most 6 equations), moving the "
        "links differently from the poses measured (Drive the robot: Plan poses).")
    assert words_of.more_poses_text({"rank": 56, "unknowns": 57}).startswith(
        "At least 1 more pose is needed (each pose adds at most 6 equations)")


def test_the_papers_method_needs_what_its_worst_link_lacks():
    links = [{"free_parameters": 9, "rank": r} for r in (9, 7, 9, 4, 8, 9)]
    assert words_of.more_poses_text({"per_link": links}).startswith(
        "At least 5 more poses are needed (each pose adds one equation per link)")
