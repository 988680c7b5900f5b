"""The session's file-naming rules (usecases.session_files), on real files in a temporary
folder: default journal per document, new journal names, plans never over a poses file."""
import json
import os
import time

import pytest

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.usecases import session_files as sf

NOON = time.strptime("2026-12-17 12:34:56", "%Y-%m-%d %H:%M:%S")


def touch(path, text="x\n"):
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)
    return str(path)


def journal_file(path, poses_file):
    """A journal whose header names the poses file it was planned from."""
    return touch(path, json.dumps({"record": "session", "schema": "journal",
                                   "options": {"poses_file": poses_file}}) + "\n")


def test_plan_path_is_beside_the_journal_named_after_it(tmp_path):
    assert sf.plan_path_of(str(tmp_path / "cell é.jsonl")) == str(tmp_path / "cell é-poses.csv")
    assert sf.plan_path_of("run") == "run-poses.csv"


def test_free_journal_path_counts_past_journals_and_their_plans(tmp_path):
    journal = str(tmp_path / "s.jsonl")
    assert sf.free_journal_path(journal) == str(tmp_path / "s-2.jsonl")
    touch(tmp_path / "s-2.jsonl")
    touch(tmp_path / "s-3-poses.csv")  # a plan without its journal also takes the name
    assert sf.free_journal_path(journal) == str(tmp_path / "s-4.jsonl")
    # a stem ending in -N counts on from N; no extension gets .jsonl
    assert sf.free_journal_path(str(tmp_path / "s-7.jsonl")) == str(tmp_path / "s-8.jsonl")
    assert sf.free_journal_path(str(tmp_path / "t")) == str(tmp_path / "t-2.jsonl")


def test_journals_planned_from_read_the_headers_of_the_folder(tmp_path):
    poses = str(tmp_path / "plan.csv")
    first = journal_file(tmp_path / "a.jsonl", poses)
    journal_file(tmp_path / "b.jsonl", str(tmp_path / "other.csv"))
    touch(tmp_path / "c.jsonl", "not json\n")      # not a journal: skipped
    touch(tmp_path / "d.jsonl", "[1, 2]\n")        # JSON, not a header: skipped
    # nested past the readers' depth limit (json.loads would raise RecursionError): skipped
    touch(tmp_path / "f.jsonl", "[" * 200000 + "\n")
    touch(tmp_path / "g.jsonl", json.dumps({"record": "pose", "pose": 0}) + "\n")  # no header
    journal_file(tmp_path / "e.txt", poses)        # not a .jsonl
    assert sf.journals_planned_from(poses) == [first]
    assert sf.journals_planned_from(str(tmp_path / "missing" / "p.csv")) == []


def test_default_journal_remembered_then_beside_the_file_then_user_data(tmp_path):
    assert sf.default_journal_path("/x/run.jsonl", "/d/cell.FCStd", "Cell", str(tmp_path),
                                   NOON) == "/x/run.jsonl"
    assert sf.default_journal_path(None, "/d/cell 3.FCStd", "Cell", str(tmp_path),
                                   NOON) == "/d/cell 3-session.jsonl"
    folder = tmp_path / "ThreePlanes" / "sessions"
    unsaved = sf.default_journal_path("", "", "Unnamed", str(tmp_path), NOON)
    assert unsaved == str(folder / "Unnamed-20261217-123456-session.jsonl")
    # a name taken by an earlier run of a document of that name is not proposed again
    folder.mkdir(parents=True)
    touch(unsaved)
    assert sf.default_journal_path("", "", "Unnamed", str(tmp_path), NOON) == \
        str(folder / "Unnamed-20261217-123456-session-2.jsonl")


def test_journal_path_is_absolute_and_makes_only_the_sessions_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert sf.journal_path("  run.jsonl ") == str(tmp_path / "run.jsonl")
    with pytest.raises(InputError, match="no journal path"):
        sf.journal_path("   ")
    sessions = tmp_path / "ThreePlanes" / "sessions"
    assert sf.journal_path(str(sessions / "a.jsonl")) == str(sessions / "a.jsonl")
    assert sessions.is_dir()
    sf.journal_path(str(tmp_path / "elsewhere" / "a.jsonl"))
    assert not (tmp_path / "elsewhere").exists()


def test_plan_destination_never_writes_over_a_poses_file(tmp_path):
    journal = str(tmp_path / "s.jsonl")
    # nothing there: the plan goes beside the journal
    assert sf.plan_destination(journal) == sf.PlanDestination(journal,
                                                              str(tmp_path / "s-poses.csv"))
    # the journal exists: a new journal and its own plan
    touch(journal)
    dest = sf.plan_destination(journal)
    assert (dest.journal, dest.poses) == (str(tmp_path / "s-2.jsonl"),
                                          str(tmp_path / "s-2-poses.csv"))
    assert f"The journal {journal} exists (its session was planned already)" in dest.note
    os.remove(journal)
    # another journal of the folder was planned from this journal's plan file
    plan = touch(tmp_path / "s-poses.csv")
    other = journal_file(tmp_path / "other.jsonl", plan)
    dest = sf.plan_destination(journal)
    assert dest.journal == str(tmp_path / "s-2.jsonl")
    assert f"The journal {other} exists and was planned from {plan}" in dest.note
    os.remove(other)
    # a poses file alone (its journal kept elsewhere) is kept too
    dest = sf.plan_destination(journal)
    assert dest.poses == str(tmp_path / "s-2-poses.csv")
    assert f"The poses file {plan} exists" in dest.note
    assert dest.note.endswith(f"this plan is for a new journal, {dest.journal}.")


def test_a_new_journal_needs_a_poses_file_that_is_not_itself(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    journal = str(tmp_path / "s.jsonl")
    assert sf.check_new_journal(journal, " plan.csv ") == str(tmp_path / "plan.csv")
    with pytest.raises(InputError, match="no planned poses"):
        sf.check_new_journal(journal, "")
    with pytest.raises(InputError, match="cannot be the poses file"):
        sf.check_new_journal(journal, "s.jsonl")
