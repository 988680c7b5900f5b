"""What adding measured poses to a session says (usecases/pose_import_words.py): the
Drive the robot panel's question, undo titles and status line, the Import panel's undo
title, and pose numbers as a short list."""

from ThreePlanesWorkbench.usecases import pose_import_words as words


def test_poses_text_names_one_pose_a_run_or_a_list():
    assert words.poses_text([3]) == "pose 3"
    assert words.poses_text([7, 3]) == "2 poses 3, 7"
    assert words.poses_text(range(21)) == "21 poses 0-20"
    assert words.poses_text([1, 3, 5, 7, 9, 11, 13, 15, 17]) == (
        "9 poses 1, 3, 5, 7, 9, 11, 13, 15, ...")


def test_question_without_results_or_clash():
    assert words.add_recorded_question("Session", [0, 1, 2], [], [3, 4], "/j/run.jsonl") == (
        "Session holds 3 measured pose(s).\n\n"
        "Replace: its measurements become the 2 recorded poses of /j/run.jsonl.\n"
        "Add: the recorded poses join them (their pose numbers must be new).")


def test_question_names_the_stale_results_and_the_clash_with_the_way_out():
    text = words.add_recorded_question("Session001", [0, 1, 2, 5], ["Result", "Result001"],
                                       [0, 1, 2, 3], "run.jsonl")
    assert text == (
        "Session001 holds 4 measured pose(s) and 2 calibration result(s) computed from them "
        "(Result, Result001), which stay (marked stale).\n\n"
        "Replace: its measurements become the 4 recorded poses of run.jsonl.\n"
        "Add: the recorded poses join them (their pose numbers must be new).\n\n"
        "Session001 has 3 poses 0-2 of these already: Add would be refused. Replace them, "
        "or plan and run poses numbered after 5.")


def test_the_question_title_and_choices():
    assert words.ADD_RECORDED_TITLE == "Add the recorded poses"
    assert words.ADD_RECORDED_CHOICES == [("replace", "Replace"), ("add", "Add")]
    assert words.NOT_ADDED_TEXT == "Not added: the session's measurements are unchanged."


def test_undo_titles_say_what_undo_takes_back():
    assert words.add_recorded_title(None, 12, True) == "New session with 12 recorded poses"
    assert words.add_recorded_title("Session", 12, True) == "Replace 12 recorded poses in Session"
    assert words.add_recorded_title("Session", 3, False) == "Add 3 recorded poses to Session"
    assert words.import_title("Session002", 21) == "Import 21 poses into Session002"
    assert words.import_title(None, 21) == "Import probe points"


def test_outcome_warns_only_when_results_were_calibrated_from_replaced_poses():
    assert words.add_recorded_outcome("Session", 4, 9, []) == (
        "4 poses added to Session (9 measured poses now).", False)
    assert words.add_recorded_outcome("Session", 4, 4, ["Result", "Result001"]) == (
        "4 poses replace the measurements of Session. Result, Result001 was calibrated from "
        "the replaced measurements: calibrate again.", True)
