"""No output may destroy an input; several outputs are written all or none.

Every command of SPEC.md section 3 that reads files and writes files refuses
an output (``--out``, a second output, a file of an output folder, an
appended log) that is one of its inputs, before it computes anything: exit
status 2, one stderr line naming the output and the input, every file left
byte for byte. The commands run as the user runs them, ``/usr/bin/python3 -m
ThreePlanesWorkbench`` in a subprocess, on files made by ``simulate`` and a
journal recorded by ``robot session run`` on the controller simulator.

The all-or-none writing is tested with real write failures: ``/dev/full``
(every write fails with ENOSPC) as one output among several, reached through
a symbolic link for the files of an output folder, and a file-size limit
(RLIMIT_FSIZE: the kernel fails the write with EFBIG, for root too) for the
temporary files themselves. Only the failure of a rename, which no
unprivileged setup can provoke after its temporary file was written, is
simulated by patching ``os.replace``.
"""
import os
import re
import shutil
import subprocess
import threading

import pytest

from ThreePlanesWorkbench.errors import InputError
from ThreePlanesWorkbench.formats import atomic
from ThreePlanesWorkbench.formats.atomic import all_or_none, check_not_input, write_files_atomic

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PYTHON = "/usr/bin/python3"
SIMULATOR = "tpsim://q?time_factor=0"
CAMPAIGN = ("points.csv", "motors.csv", "nominal.json", "truth.json", "true_poses.csv")


def tp(*argv, cwd, stdout=subprocess.PIPE, preexec_fn=None):
    return subprocess.run([PYTHON, "-m", "ThreePlanesWorkbench", *argv], cwd=cwd,
                          stdout=stdout, stderr=subprocess.PIPE, text=True, timeout=120,
                          env=dict(os.environ, PYTHONPATH=ROOT), preexec_fn=preexec_fn)


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """A folder with simulate's files and a recorded session journal ``j.jsonl``."""
    folder = tmp_path_factory.mktemp("campaign")
    made = tp("simulate", "--out", "sim", "--poses", "3", "--seed", "5", cwd=folder)
    assert made.returncode == 0, made.stderr
    sim = folder / "sim"
    run = tp("robot", "session", "run", "--port", SIMULATOR, "--params", "nominal.json",
             "--poses", "true_poses.csv", "--journal", "j.jsonl", "--cmm", "twin:5", cwd=sim)
    assert run.returncode == 0, run.stderr
    os.unlink(sim / "j.jsonl.log")
    return sim


@pytest.fixture
def work(campaign, tmp_path):
    """A private copy of the campaign (the cases add links and folders to it)."""
    folder = tmp_path / "w"
    shutil.copytree(campaign, folder)
    return folder


def snapshot(folder):
    """``{relative path: bytes or link target}`` of everything under ``folder``."""
    found = {}
    for top, dirs, names in os.walk(folder):
        for name in dirs + names:
            path = os.path.join(top, name)
            key = os.path.relpath(path, folder)
            if os.path.islink(path):
                found[key] = ("link", os.readlink(path))
            elif os.path.isfile(path):
                with open(path, "rb") as f:
                    found[key] = f.read()
            else:
                found[key] = "folder"
    return found


def _link(folder, name, target, hard=False):
    (os.link if hard else os.symlink)(target, folder / name)


#: id -> (setup(folder) or None, argv, the output the error names, the input it names).
CLASHES = {
    "planes-out-is-points": (None, ["planes", "--points", "points.csv", "--out", "points.csv"],
                             "points.csv", "points.csv"),
    "planes-out-is-points-by-another-path": (
        lambda w: os.mkdir(w / "sub"),
        ["planes", "--points", "points.csv", "--out", "sub/../points.csv"],
        "sub/../points.csv", "points.csv"),
    "planes-out-is-a-symlink-to-points": (
        lambda w: _link(w, "link.csv", "points.csv"),
        ["planes", "--points", "points.csv", "--out", "link.csv"], "link.csv", "points.csv"),
    "planes-out-is-a-hard-link-to-points": (
        lambda w: _link(w, "hard.csv", w / "points.csv", hard=True),
        ["planes", "--points", "points.csv", "--out", "hard.csv"], "hard.csv", "points.csv"),
    "planes-points-is-a-symlink-to-out": (
        lambda w: _link(w, "link.csv", "points.csv"),
        ["planes", "--points", "link.csv", "--out", "points.csv"], "points.csv", "link.csv"),
    "planes-out-into-the-points-folder": (
        lambda w: (os.mkdir(w / "cmm"), shutil.copy(w / "points.csv", w / "cmm")),
        ["planes", "--points", "cmm", "--out", "cmm/planes.csv"], "cmm/planes.csv", "cmm"),
    "planes-out-over-a-file-of-the-points-folder": (
        lambda w: (os.mkdir(w / "cmm"), shutil.copy(w / "points.csv", w / "cmm")),
        ["planes", "--points", "cmm", "--out", "cmm/points.csv"], "cmm/points.csv",
        "cmm/points.csv"),
    "planes-out-is-a-file-the-points-folder-links-to": (
        lambda w: (os.mkdir(w / "cmm"), _link(w / "cmm", "pose.csv", "../points.csv")),
        ["planes", "--points", "cmm", "--out", "points.csv"], "points.csv", "cmm/pose.csv"),
    "frames-out-is-points": (None, ["frames", "--points", "points.csv", "--out", "points.csv"],
                             "points.csv", "points.csv"),
    "frames-out-is-motors": (
        None, ["frames", "--points", "points.csv", "--motors", "motors.csv", "--out",
               "motors.csv"], "motors.csv", "motors.csv"),
    "frames-uncertainty-is-points": (
        None, ["frames", "--points", "points.csv", "--out", "f.csv", "--uncertainty",
               "points.csv"], "points.csv", "points.csv"),
    "frames-uncertainty-is-out": (
        None, ["frames", "--points", "points.csv", "--out", "f.csv", "--uncertainty", "f.csv"],
        "f.csv", "f.csv"),
    "calibrate-out-is-nominal": (
        None, ["calibrate", "--points", "points.csv", "--motors", "motors.csv", "--nominal",
               "nominal.json", "--out", "nominal.json"], "nominal.json", "nominal.json"),
    "calibrate-out-is-motors": (
        None, ["calibrate", "--points", "points.csv", "--motors", "motors.csv", "--nominal",
               "nominal.json", "--out", "motors.csv"], "motors.csv", "motors.csv"),
    "calibrate-out-is-points": (
        lambda w: _link(w, "points.json", "points.csv"),
        ["calibrate", "--points", "points.csv", "--motors", "motors.csv", "--nominal",
         "nominal.json", "--out", "points.json"], "points.json", "points.csv"),
    "ik-out-is-poses": (
        None, ["ik", "--params", "truth.json", "--poses", "true_poses.csv", "--out",
               "true_poses.csv"], "true_poses.csv", "true_poses.csv"),
    "ik-out-is-params": (
        None, ["ik", "--params", "truth.json", "--poses", "true_poses.csv", "--out",
               "truth.json"], "truth.json", "truth.json"),
    "fk-out-is-motors": (
        None, ["fk", "--params", "truth.json", "--motors", "motors.csv", "--out", "motors.csv"],
        "motors.csv", "motors.csv"),
    "fk-out-is-params": (
        None, ["fk", "--params", "truth.json", "--motors", "motors.csv", "--out", "truth.json"],
        "truth.json", "truth.json"),
    "plan-out-is-nominal": (
        None, ["plan", "--nominal", "nominal.json", "--count", "3", "--out", "nominal.json"],
        "nominal.json", "nominal.json"),
    "plan-motors-out-is-nominal": (
        None, ["plan", "--nominal", "nominal.json", "--count", "3", "--out", "p.csv",
               "--motors-out", "nominal.json"], "nominal.json", "nominal.json"),
    "robot-move-log-is-params": (
        None, ["robot", "move", "--port", SIMULATOR, "--params", "nominal.json", "--pose",
               "0,0,0,0,0,0", "--log", "nominal.json"], "nominal.json", "nominal.json"),
    "robot-home-log-is-params": (
        None, ["robot", "home", "--port", SIMULATOR, "--params", "nominal.json", "--log",
               "nominal.json"], "nominal.json", "nominal.json"),
    "session-run-journal-is-poses": (
        None, ["robot", "session", "run", "--port", SIMULATOR, "--params", "nominal.json",
               "--poses", "true_poses.csv", "--journal", "true_poses.csv", "--cmm", "twin:5"],
        "true_poses.csv", "true_poses.csv"),
    "session-run-log-is-params": (
        None, ["robot", "session", "run", "--port", SIMULATOR, "--params", "nominal.json",
               "--poses", "true_poses.csv", "--journal", "new.jsonl", "--cmm", "twin:5",
               "--log", "nominal.json"], "nominal.json", "nominal.json"),
    "session-run-export-over-the-cmm-file": (
        None, ["robot", "session", "run", "--port", SIMULATOR, "--params", "nominal.json",
               "--poses", "true_poses.csv", "--journal", "new.jsonl", "--cmm",
               "file:points.csv", "--export", "."], "./points.csv", "points.csv"),
    "session-run-export-into-the-watched-folder": (
        lambda w: os.mkdir(w / "cmm"),
        ["robot", "session", "run", "--port", SIMULATOR, "--params", "nominal.json",
         "--poses", "true_poses.csv", "--journal", "new.jsonl", "--cmm", "watch:cmm",
         "--export", "cmm"], "cmm/points.csv", "cmm"),
    "session-run-journal-is-the-cmm-file": (
        None, ["robot", "session", "run", "--port", SIMULATOR, "--params", "nominal.json",
               "--poses", "true_poses.csv", "--journal", "points.csv", "--cmm",
               "file:points.csv"], "points.csv", "points.csv"),
    "session-resume-log-is-journal": (
        None, ["robot", "session", "resume", "--port", SIMULATOR, "--journal", "j.jsonl",
               "--cmm", "twin:5", "--log", "j.jsonl"], "j.jsonl", "j.jsonl"),
    "session-resume-export-over-the-journal": (
        lambda w: os.rename(w / "j.jsonl", w / "poses.csv"),
        ["robot", "session", "resume", "--port", SIMULATOR, "--journal", "poses.csv",
         "--cmm", "twin:5", "--export", "."], "./poses.csv", "poses.csv"),
    "session-resume-export-over-the-cmm-file": (
        None, ["robot", "session", "resume", "--port", SIMULATOR, "--journal", "j.jsonl",
               "--cmm", "file:motors.csv", "--export", "."], "./motors.csv", "motors.csv"),
    "session-export-over-the-journal": (
        lambda w: os.rename(w / "j.jsonl", w / "motors.csv"),
        ["robot", "session", "export", "--journal", "motors.csv", "--out", "."],
        "./motors.csv", "motors.csv"),
}


@pytest.mark.parametrize("case", list(CLASHES), ids=list(CLASHES))
def test_an_output_that_is_an_input_is_refused_and_nothing_changes(work, case):
    setup, argv, output, inp = CLASHES[case]
    if setup:
        setup(work)
    before = snapshot(work)
    out = tp(*argv, cwd=work)
    err = out.stderr.splitlines()
    assert out.returncode == 2 and len(err) == 1, out.stderr
    assert err[0].startswith(f"error: {output}: this output "), err
    assert re.search(rf"(input|output)( folder)? {re.escape(inp)}[: ]", err[0]), err
    assert "Traceback" not in out.stderr and out.stdout == ""
    assert snapshot(work) == before  # the input byte for byte, nothing new


def test_each_refusal_comes_before_any_computation(work):
    """A missing points file: the clash is found first (nothing is read before it)."""
    out = tp("calibrate", "--points", "missing.csv", "--motors", "motors.csv", "--nominal",
             "nominal.json", "--out", "motors.csv", cwd=work)
    assert out.returncode == 2
    assert out.stderr.startswith("error: motors.csv: this output is the input motors.csv")


def test_the_same_names_apart_from_the_inputs_are_written(work):
    """The controls: the commands above with an output that is no input succeed."""
    os.mkdir(work / "cmm")
    shutil.copy(work / "points.csv", work / "cmm")
    for argv in (["planes", "--points", "cmm", "--out", "planes.csv"],
                 ["planes", "--points", "cmm", "--out", "cmm/planes.json"],
                 ["frames", "--points", "points.csv", "--out", "f.csv", "--uncertainty",
                  "u.csv"],
                 ["ik", "--params", "truth.json", "--poses", "true_poses.csv", "--out",
                  "m.csv"],
                 ["robot", "session", "export", "--journal", "j.jsonl", "--out", "export"]):
        out = tp(*argv, cwd=work)
        assert out.returncode == 0, (argv, out.stderr)
    for name in ("planes.csv", "cmm/planes.json", "f.csv", "u.csv", "m.csv",
                 "export/points.csv", "export/motors.csv", "export/poses.csv"):
        assert os.path.getsize(work / name) > 0, name


def test_a_device_output_never_clashes(work):
    """``--out /dev/stdout`` with the standard output a pipe, and through a link to the
    standard output's descriptor when it is a regular file: written into, the link kept."""
    out = tp("planes", "--points", "points.csv", "--out", "/dev/stdout", cwd=work)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("pose,plane,x,y,z,i,j,k,points,flatness,rms")
    os.symlink("/proc/self/fd/1", work / "to-stdout")
    with open(work / "captured.txt", "w") as captured:
        out = tp("planes", "--points", "points.csv", "--out", "to-stdout", cwd=work,
                 stdout=captured)
    assert out.returncode == 0, out.stderr
    assert os.path.islink(work / "to-stdout")  # not replaced by a file
    text = (work / "captured.txt").read_text()
    assert text.startswith("pose,plane,") and len(text.splitlines()) == 1 + 4 * 3


# -- all or none -------------------------------------------------------------------------
def _no_temporaries(folder):
    return [n for n in os.listdir(folder) if n.startswith(".tmp-")] == []


@pytest.mark.parametrize("argv,full", [
    (["frames", "--points", "points.csv", "--out", "old.csv", "--uncertainty", "/dev/full"],
     "/dev/full"),
    (["plan", "--nominal", "nominal.json", "--count", "3", "--candidates", "10",
      "--random-plans", "0", "--out", "old.csv", "--motors-out", "/dev/full"], "/dev/full"),
], ids=["frames", "plan"])
def test_a_failed_second_output_leaves_the_first_old(work, argv, full):
    """The second output fails for real (ENOSPC) after the first one was prepared."""
    (work / "old.csv").write_text("the previous run's file\n")
    before = snapshot(work)
    out = tp(*argv, cwd=work)
    assert out.returncode == 2, out.stderr
    assert out.stderr.splitlines() == [f"error: {full}: cannot write: No space left on "
                                       f"device"], out.stderr
    assert snapshot(work) == before and _no_temporaries(work)


def test_simulate_failing_on_its_third_file_leaves_every_file_old(work):
    """simulate writes points, motors, true_poses, nominal, truth: true_poses fails
    (a link to /dev/full), and the new points and motors (another seed) do not land."""
    sim = work / "again"
    assert tp("simulate", "--out", str(sim), "--poses", "3", "--seed", "1",
              cwd=work).returncode == 0
    os.unlink(sim / "true_poses.csv")
    os.symlink("/dev/full", sim / "true_poses.csv")
    before = snapshot(sim)
    out = tp("simulate", "--out", str(sim), "--poses", "3", "--seed", "2", cwd=work)
    assert out.returncode == 2, out.stderr
    assert out.stderr.splitlines() == [f"error: {sim / 'true_poses.csv'}: cannot write: No "
                                       f"space left on device"], out.stderr
    assert snapshot(sim) == before and _no_temporaries(sim)
    # the control: without the failing file, seed 2 does replace them
    os.unlink(sim / "true_poses.csv")
    assert tp("simulate", "--out", str(sim), "--poses", "3", "--seed", "2",
              cwd=work).returncode == 0
    assert (sim / "points.csv").read_bytes() != before["points.csv"]


def test_session_export_failing_on_its_third_file_leaves_the_others_old(work):
    export = work / "export"
    os.mkdir(export)
    for name in ("points.csv", "motors.csv"):
        (export / name).write_text(f"old {name}\n")
    os.symlink("/dev/full", export / "poses.csv")
    before = snapshot(export)
    out = tp("robot", "session", "export", "--journal", "j.jsonl", "--out", "export", cwd=work)
    assert out.returncode == 2, out.stderr
    assert out.stderr.splitlines() == ["error: export/poses.csv: cannot write: No space "
                                       "left on device"], out.stderr
    assert snapshot(export) == before and _no_temporaries(export)


def _limit_file_size(size):
    def limit():
        import resource
        resource.setrlimit(resource.RLIMIT_FSIZE, (size, size))
    return limit


def test_a_temporary_file_that_cannot_be_written_removes_every_temporary(tmp_path):
    """The kernel refuses the second temporary file's write (EFBIG beyond the file-size
    limit): the first target keeps its old bytes, no temporary file stays."""
    (tmp_path / "a.txt").write_text("old a\n")
    (tmp_path / "b.txt").write_text("old b\n")
    script = ("import sys\n"
              "from ThreePlanesWorkbench.errors import InputError\n"
              "from ThreePlanesWorkbench.formats.atomic import write_files_atomic\n"
              "try:\n"
              "    write_files_atomic({'a.txt': b'new a\\n', 'b.txt': b'x' * 4096})\n"
              "except InputError as exc:\n"
              "    sys.exit(str(exc))\n")
    out = subprocess.run([PYTHON, "-c", script], cwd=tmp_path, capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=ROOT), timeout=60,
                         preexec_fn=_limit_file_size(1024))
    assert out.returncode == 1 and out.stderr == "b.txt: cannot write: File too large\n"
    assert sorted(os.listdir(tmp_path)) == ["a.txt", "b.txt"]
    assert (tmp_path / "a.txt").read_text() == "old a\n"
    assert (tmp_path / "b.txt").read_text() == "old b\n"
    # the control: under the limit both are written
    out = subprocess.run([PYTHON, "-c", script.replace("4096", "100")], cwd=tmp_path,
                         capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=ROOT),
                         timeout=60, preexec_fn=_limit_file_size(1024))
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "a.txt").read_text() == "new a\n"
    assert (tmp_path / "b.txt").read_text() == "x" * 100


def test_a_failed_rename_says_which_files_were_already_replaced(tmp_path, monkeypatch):
    """The documented gap: renames are one call each. Simulated: the second fails."""
    for name in "abc":
        (tmp_path / name).write_text(f"old {name}")
    real_replace, calls = os.replace, []

    def replace(src, dst):
        calls.append(dst)
        if len(calls) == 2:
            raise OSError(5, "Input/output error")
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    paths = {str(tmp_path / n): f"new {n}".encode() for n in "abc"}
    with pytest.raises(InputError) as caught:
        write_files_atomic(paths)
    assert str(caught.value) == (f"{tmp_path / 'b'}: cannot write: Input/output error; "
                                 f"already replaced: {tmp_path / 'a'}")
    assert [(tmp_path / n).read_text() for n in "abc"] == ["new a", "old b", "old c"]
    assert sorted(os.listdir(tmp_path)) == ["a", "b", "c"]


def test_an_exception_in_the_block_writes_nothing(tmp_path):
    (tmp_path / "a").write_text("old")
    with pytest.raises(RuntimeError):
        with all_or_none() as group:
            atomic.write_text_atomic(str(tmp_path / "a"), "new")
            group.stage(str(tmp_path / "b"), lambda p: open(p, "w").write("staged"))
            # both prepared, neither in place yet
            assert (tmp_path / "a").read_text() == "old" and not (tmp_path / "b").exists()
            raise RuntimeError("a later step fails")
    assert os.listdir(tmp_path) == ["a"] and (tmp_path / "a").read_text() == "old"


def test_a_block_renames_at_its_end_and_leaves_other_threads_alone(tmp_path):
    seen = {}

    def other_thread():
        atomic.write_text_atomic(str(tmp_path / "t"), "thread")
        seen["t"] = (tmp_path / "t").read_text()

    with all_or_none() as group:
        atomic.write_text_atomic(str(tmp_path / "a"), "first")
        atomic.write_text_atomic(str(tmp_path / "a"), "second")  # the last data counts
        with all_or_none():  # nested: joins the outer block
            atomic.write_text_atomic(str(tmp_path / "n"), "nested")
        group.stage(str(tmp_path / "s"), lambda p: open(p, "w").write("staged"))
        worker = threading.Thread(target=other_thread)
        worker.start()
        worker.join()
        assert seen == {"t": "thread"}  # written at once: not part of this block
        # inside the block only temporary files (and staging folders) besides "t"
        assert [n for n in os.listdir(tmp_path) if not n.startswith(".tmp-")] == ["t"]
    assert sorted(os.listdir(tmp_path)) == ["a", "n", "s", "t"]
    assert [(tmp_path / n).read_text() for n in "ans"] == ["second", "nested", "staged"]


def test_check_not_input_folder_rule(tmp_path):
    """An input folder: a name the reader would take clashes, existing or not; others not."""
    (tmp_path / "cmm").mkdir()
    reads = lambda name: name.endswith(".csv")  # noqa: E731
    with pytest.raises(InputError, match="input folder"):
        check_not_input([str(tmp_path / "cmm" / "new.csv")], [str(tmp_path / "cmm")], reads)
    check_not_input([str(tmp_path / "cmm" / "new.json")], [str(tmp_path / "cmm")], reads)
    check_not_input([str(tmp_path / "new.csv")], [str(tmp_path / "cmm")], reads)
    check_not_input([None, "/dev/null"], ["/dev/null", None])
