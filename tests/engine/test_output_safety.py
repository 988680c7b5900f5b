"""No output may destroy an input; several outputs are written all or none.

Every command of SPEC.md section 3 that reads files and writes files refuses
an output (``--out``, a second output, a file of an output folder, an
appended log) that is one of its inputs, before it computes anything: exit
status 2, one stderr line naming the output and the input, every file left
byte for byte. The commands run through ``cli_runner.run_cli`` (in the tests' interpreter, the
dispatcher's ``main`` as ``python3 -m ThreePlanesWorkbench`` runs it; a process for
the ``robot`` commands and an output under ``/dev/``), and as ``/usr/bin/python3 -m
ThreePlanesWorkbench`` in a subprocess (:func:`tp`) where the process's own
descriptors, file-size limit or user are what is tested; on files made by
``simulate`` and a journal recorded by ``robot session run`` on the controller
simulator.

The all-or-none writing is tested with real write failures: ``/dev/full``
(every write fails with ENOSPC) as one output among several, reached through
a symbolic link for the files of an output folder, a file-size limit
(RLIMIT_FSIZE: the kernel fails the write with EFBIG, for root too) for the
temporary files themselves, and a target made a folder after its temporary
file was written (the rename fails with EISDIR: the documented gap between
two renames). These facilities are Linux's (``/dev/full``, ``/proc/self/fd``,
RLIMIT_FSIZE, ``preexec_fn``): a test needing one that is missing is skipped
and says which.

Outputs to ``/dev/stdout`` are written through the standard output's own
descriptor (a redirection to a file keeps what the command prints after them),
every piece in order, and are checked for writing by the descriptor, not the
``/dev`` folder: tested as an unprivileged user (``setpriv`` when run as root).
"""
import json
import os
import re
import shutil
import subprocess
import threading

import pytest
from cli_runner import run_cli

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats import atomic
from ThreePlanesWorkbench.formats.atomic import all_or_none
from ThreePlanesWorkbench.formats.output_paths import check_not_input, check_writable

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PYTHON = "/usr/bin/python3"
SIMULATOR = "tpsim://q?time_factor=0"
CAMPAIGN = ("points.csv", "motors.csv", "nominal.json", "truth.json", "true_poses.csv")

needs_dev_full = pytest.mark.skipif(not os.path.exists("/dev/full"),
                                    reason="no /dev/full (a Linux device) to fail writes")
needs_proc_fd = pytest.mark.skipif(not os.path.isdir("/proc/self/fd"),
                                   reason="no /proc/self/fd (Linux) behind /dev/stdout")
try:
    import resource
    HAS_FSIZE = hasattr(resource, "RLIMIT_FSIZE")
except ImportError:  # not a POSIX system
    HAS_FSIZE = False
needs_fsize_limit = pytest.mark.skipif(
    not HAS_FSIZE or os.name != "posix",
    reason="no RLIMIT_FSIZE or no preexec_fn (POSIX only) to limit a child's file size")


def tp(*argv, cwd, stdout=subprocess.PIPE, preexec_fn=None):
    return subprocess.run([PYTHON, "-m", "ThreePlanesWorkbench", *argv], cwd=cwd,
                          stdout=stdout, stderr=subprocess.PIPE, text=True, timeout=120,
                          env=dict(os.environ, PYTHONPATH=ROOT), preexec_fn=preexec_fn)


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """A folder with simulate's files and a recorded session journal ``j.jsonl``."""
    folder = tmp_path_factory.mktemp("campaign")
    made = run_cli("simulate", "--out", "sim", "--poses", "3", "--seed", "5", cwd=folder)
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
    out = run_cli(*argv, cwd=work)
    err = out.stderr.splitlines()
    assert out.returncode == 2 and len(err) == 1, out.stderr
    assert err[0].startswith(f"error: {output}: this output "), err
    assert re.search(rf"(input|output)( folder)? {re.escape(inp)}[: ]", err[0]), err
    assert "Traceback" not in out.stderr and out.stdout == ""
    assert snapshot(work) == before  # the input byte for byte, nothing new


#: id -> (setup, --points, --out, what the refusal says after "error: OUT: this output ").
#: Only an output whose rename would replace the input's own file "would destroy" it; an
#: output that is a link to the input, or a hard link of it, would replace the link.
MESSAGES = {
    "same-path": (None, "points.csv", "points.csv",
                  "is the input points.csv: writing it would destroy the input"),
    "same-path-written-otherwise": (lambda w: os.mkdir(w / "sub"), "points.csv",
                                    "sub/../points.csv",
                                    "is the input points.csv: writing it would destroy the "
                                    "input"),
    "out-is-a-symlink-to-the-input": (
        lambda w: _link(w, "link.csv", "points.csv"), "points.csv", "link.csv",
        "is the same file as the input points.csv (through a link)"),
    "out-is-a-hard-link-of-the-input": (
        lambda w: _link(w, "hard.csv", w / "points.csv", hard=True), "points.csv", "hard.csv",
        "is the same file as the input points.csv (through a link)"),
    "the-input-is-a-symlink-to-out": (
        lambda w: _link(w, "link.csv", "points.csv"), "link.csv", "points.csv",
        "is the same file as the input link.csv (through a link): writing it would destroy "
        "the input"),
}


@pytest.mark.parametrize("case", list(MESSAGES), ids=list(MESSAGES))
def test_the_refusal_says_what_the_write_would_do(work, case):
    setup, points, output, says = MESSAGES[case]
    if setup:
        setup(work)
    out = run_cli("planes", "--points", points, "--out", output, cwd=work)
    assert out.returncode == 2
    assert out.stderr == f"error: {output}: this output {says}; choose another output\n"


def test_each_refusal_comes_before_any_computation(work):
    """A missing points file: the clash is found first (nothing is read before it)."""
    out = run_cli("calibrate", "--points", "missing.csv", "--motors", "motors.csv",
                  "--nominal", "nominal.json", "--out", "motors.csv", cwd=work)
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
        out = run_cli(*argv, cwd=work)
        assert out.returncode == 0, (argv, out.stderr)
    for name in ("planes.csv", "cmm/planes.json", "f.csv", "u.csv", "m.csv",
                 "export/points.csv", "export/motors.csv", "export/poses.csv"):
        assert os.path.getsize(work / name) > 0, name


@needs_proc_fd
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


# -- outputs to this process's descriptors ----------------------------------------------
@needs_proc_fd
def test_calibrate_to_stdout_redirected_to_a_file_keeps_the_json_then_the_summary(tmp_path):
    """The JSON goes through the standard output's descriptor, so the summary printed
    after it follows it in the file instead of overwriting its first bytes."""
    assert run_cli("simulate", "--out", "sim", "--poses", "5", "--seed", "5",
                   cwd=tmp_path).returncode == 0  # 72 probe points: enough for the 57 unknowns
    sim = tmp_path / "sim"
    argv = ["calibrate", "--points", "points.csv", "--motors", "motors.csv", "--nominal",
            "nominal.json", "--out"]
    assert run_cli(*argv, "r.json", cwd=sim).returncode == 0  # the same result, to a file
    with open(sim / "c.txt", "w") as captured:
        out = tp(*argv, "/dev/stdout", cwd=sim, stdout=captured)
    assert out.returncode == 0, out.stderr
    text = (sim / "c.txt").read_text()
    result, end = json.JSONDecoder().raw_decode(text)
    assert result == json.loads((sim / "r.json").read_text())
    assert text[end:].lstrip("\n").startswith("calibrate (full): 6 poses;")
    assert text[end:].rstrip("\n").endswith("wrote /dev/stdout")


@needs_proc_fd
def test_plan_to_stdout_redirected_to_a_file_keeps_the_csv_then_the_summary(work):
    argv = ["plan", "--nominal", "nominal.json", "--count", "3", "--candidates", "10",
            "--random-plans", "0", "--seed", "1", "--out"]
    assert run_cli(*argv, "p.csv", cwd=work).returncode == 0
    with open(work / "f.txt", "w") as captured:
        out = tp(*argv, "/dev/stdout", cwd=work, stdout=captured)
    assert out.returncode == 0, out.stderr
    text = (work / "f.txt").read_text()
    table = (work / "p.csv").read_text()
    assert text.startswith(table) and table.count("\n") == 4  # header and 3 poses
    assert text[len(table):].startswith("plan: 3 poses (home + 2)")
    assert text.rstrip("\n").endswith("wrote /dev/stdout")


@needs_proc_fd
@pytest.mark.parametrize("to_file", [False, True], ids=["pipe", "file"])
def test_two_outputs_to_stdout_are_both_written_in_order(work, to_file):
    """frames --out /dev/stdout --uncertainty /dev/stdout: the poses, then the uncertainties."""
    argv = ["frames", "--points", "points.csv"]
    assert run_cli(*argv, "--out", "f.csv", "--uncertainty", "u.csv",
                   cwd=work).returncode == 0
    expected = (work / "f.csv").read_text() + (work / "u.csv").read_text()
    argv += ["--out", "/dev/stdout", "--uncertainty", "/dev/stdout"]
    if to_file:
        with open(work / "both.txt", "w") as captured:
            out = tp(*argv, cwd=work, stdout=captured)
        written = (work / "both.txt").read_text()
    else:
        out = tp(*argv, cwd=work)
        written = out.stdout
    assert out.returncode == 0, out.stderr
    assert written == expected and written.startswith("pose,x,y,z,phi,theta,psi\n")


@needs_proc_fd
def test_stdout_a_socket_is_written_through_the_descriptor(work):
    """A socket cannot be opened by its /proc/self/fd link (ENXIO): the descriptor is
    written directly, as a shell's or a service's socket for a standard output."""
    import socket
    ours, theirs = socket.socketpair()
    with ours, theirs:
        child = subprocess.Popen([PYTHON, "-m", "ThreePlanesWorkbench", "planes", "--points",
                                  "points.csv", "--out", "/dev/stdout"], cwd=work,
                                 stdout=theirs, stderr=subprocess.PIPE,
                                 env=dict(os.environ, PYTHONPATH=ROOT))
        theirs.close()
        received = b"".join(iter(lambda: ours.recv(65536), b""))
        assert child.wait(timeout=120) == 0, child.stderr.read()
        child.stderr.close()
    assert received.startswith(b"pose,plane,x,y,z,") and received.count(b"\n") == 1 + 4 * 3


@needs_proc_fd
@pytest.mark.parametrize("order", ["device-first", "file-first"])
def test_a_file_output_that_is_behind_stdout_clashes_with_it(work, order):
    """--out f.csv with the standard output redirected to f.csv as well: the rename would
    take the file away from the descriptor; refused whichever output comes first."""
    pair = [("--out", "/dev/stdout"), ("--uncertainty", "f.csv")]
    if order == "file-first":
        pair = [("--out", "f.csv"), ("--uncertainty", "/dev/stdout")]
    with open(work / "f.csv", "w") as captured:
        out = tp("frames", "--points", "points.csv", *pair[0], *pair[1], cwd=work,
                 stdout=captured)
    assert out.returncode == 2, out.stderr
    later, earlier = pair[1][1], pair[0][1]
    assert out.stderr == (f"error: {later}: this output is also the output {earlier}: give "
                          f"two different files\n")
    assert (work / "f.csv").read_text() == ""


@needs_proc_fd
def test_stdout_appended_to_an_input_is_refused(work):
    """``planes --points points.csv --out /dev/stdout >> points.csv`` would append the
    planes table to the probe points."""
    before = (work / "points.csv").read_bytes()
    with open(work / "points.csv", "a") as appended:
        out = tp("planes", "--points", "points.csv", "--out", "/dev/stdout", cwd=work,
                 stdout=appended)
    assert out.returncode == 2
    assert out.stderr == ("error: /dev/stdout: this output writes into the input points.csv: "
                          "it would change the input; choose another output\n")
    assert (work / "points.csv").read_bytes() == before


@needs_proc_fd
def test_a_descriptor_open_for_reading_only_is_refused(work):
    """``--out /dev/stdin`` (a file opened for reading): refused before anything is
    computed, whatever the file's permissions (root may write any file)."""
    (work / "in.txt").write_text("kept\n")
    with open(work / "in.txt", "rb") as stdin:
        out = subprocess.run([PYTHON, "-m", "ThreePlanesWorkbench", "frames", "--points",
                              "points.csv", "--out", "/dev/stdin"], cwd=work, stdin=stdin,
                             capture_output=True, text=True, timeout=120,
                             env=dict(os.environ, PYTHONPATH=ROOT))
    assert out.returncode == 2
    assert out.stderr == ("error: /dev/stdin: cannot write: descriptor 0 is not open for "
                          "writing\n")
    assert (work / "in.txt").read_text() == "kept\n"


NOBODY = 65534


def _as_unprivileged():
    """The command prefix that runs a command as an ordinary user: none when we are one,
    ``setpriv`` to the user ``nobody`` when we are root (None: no way to)."""
    if os.geteuid() != 0:
        return []
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        return None
    return [setpriv, f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups", "--"]


@pytest.fixture
def shared_folder(campaign):
    """A folder every user may enter and read (pytest's own are root's only), holding
    the campaign's points and nominal and a copy of the package: the checkout may sit
    where the other user cannot read it (a home folder of mode 0700); removed after
    the test."""
    import tempfile
    folder = tempfile.mkdtemp(prefix="tp-output-safety-")
    try:
        os.chmod(folder, 0o755)
        for name in ("points.csv", "nominal.json"):
            shutil.copy(campaign / name, folder)
        shutil.copytree(os.path.join(ROOT, "ThreePlanesWorkbench"),
                        os.path.join(folder, "ThreePlanesWorkbench"),
                        ignore=shutil.ignore_patterns("__pycache__"))
        for path, dirs, files in os.walk(folder):
            for name in dirs:
                os.chmod(os.path.join(path, name), 0o755)
            for name in files:
                os.chmod(os.path.join(path, name), 0o644)
        yield folder
    finally:
        shutil.rmtree(folder)


@needs_proc_fd
@pytest.mark.skipif(_as_unprivileged() is None,
                    reason="running as root without setpriv: no way to run as another user")
@pytest.mark.parametrize("command", ["frames", "plan"])
def test_an_unprivileged_user_writes_to_stdout_redirected_to_a_file(shared_folder, command):
    """/dev may not be written by an ordinary user: /dev/stdout to a file is checked by
    its descriptor, not as a file to be made in /dev. The file is opened by the caller,
    as a shell does (root's file, 0644, when run through setpriv: only the descriptor
    permits the write, the file's permission would not)."""
    argv = {"frames": ["frames", "--points", "points.csv"],
            "plan": ["plan", "--nominal", "nominal.json", "--count", "3", "--candidates",
                     "10", "--random-plans", "0"]}[command]
    path = os.path.join(shared_folder, "out.txt")
    with open(path, "w") as captured:
        out = subprocess.run([*_as_unprivileged(), PYTHON, "-m", "ThreePlanesWorkbench",
                              *argv, "--out", "/dev/stdout"], cwd=shared_folder,
                             stdout=captured, stderr=subprocess.PIPE, text=True, timeout=120,
                             env=dict(os.environ, PYTHONPATH=shared_folder,
                                      PYTHONDONTWRITEBYTECODE="1"))
    assert out.returncode == 0, out.stderr
    lines = open(path).read().splitlines()
    assert lines[0] == "pose,x,y,z,phi,theta,psi"
    if command == "frames":  # the campaign's home and 3 poses, nothing else
        assert [line.split(",")[0] for line in lines[1:]] == ["0", "1", "2", "3"]
    else:  # 3 planned poses, then the summary
        assert [line.split(",")[0] for line in lines[1:4]] == ["0", "1", "2"]
        assert lines[4].startswith("plan: 3 poses")


# -- all or none -------------------------------------------------------------------------
def _no_temporaries(folder):
    return [n for n in os.listdir(folder) if n.startswith(".tmp-")] == []


@needs_dev_full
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


@needs_dev_full
def test_simulate_failing_on_its_third_file_leaves_every_file_old(work):
    """simulate writes points, motors, true_poses, nominal, truth: true_poses fails
    (a link to /dev/full), and the new points and motors (another seed) do not land."""
    sim = work / "again"
    assert run_cli("simulate", "--out", str(sim), "--poses", "3", "--seed", "1",
                   cwd=work).returncode == 0
    os.unlink(sim / "true_poses.csv")
    os.symlink("/dev/full", sim / "true_poses.csv")
    before = snapshot(sim)
    out = run_cli("simulate", "--out", str(sim), "--poses", "3", "--seed", "2", cwd=work)
    assert out.returncode == 2, out.stderr
    assert out.stderr.splitlines() == [f"error: {sim / 'true_poses.csv'}: cannot write: No "
                                       f"space left on device"], out.stderr
    assert snapshot(sim) == before and _no_temporaries(sim)
    # the control: without the failing file, seed 2 does replace them
    os.unlink(sim / "true_poses.csv")
    assert run_cli("simulate", "--out", str(sim), "--poses", "3", "--seed", "2",
                   cwd=work).returncode == 0
    assert (sim / "points.csv").read_bytes() != before["points.csv"]


@needs_dev_full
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


@needs_fsize_limit
def test_a_temporary_file_that_cannot_be_written_removes_every_temporary(tmp_path):
    """The kernel refuses the second temporary file's write (EFBIG beyond the file-size
    limit): the first target keeps its old bytes, no temporary file stays."""
    (tmp_path / "a.txt").write_text("old a\n")
    (tmp_path / "b.txt").write_text("old b\n")
    script = ("import sys\n"
              "from ThreePlanesWorkbench.core.errors import InputError\n"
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


def test_a_failed_rename_says_which_files_were_already_replaced(tmp_path):
    """The documented gap: renames are one call each. The second target is made a
    folder after its temporary file was written: its rename fails for real (EISDIR),
    the first is already done, the third is not."""
    for name in "abc":
        (tmp_path / name).write_text(f"old {name}")
    with pytest.raises(InputError) as caught:
        with all_or_none():
            for name in "abc":
                atomic.write_text_atomic(str(tmp_path / name), f"new {name}")
            os.unlink(tmp_path / "b")
            os.mkdir(tmp_path / "b")
    assert str(caught.value) == (f"{tmp_path / 'b'}: cannot write: Is a directory; "
                                 f"already replaced: {tmp_path / 'a'}")
    assert [(tmp_path / n).read_text() for n in "ac"] == ["new a", "old c"]
    assert os.listdir(tmp_path / "b") == []
    assert sorted(os.listdir(tmp_path)) == ["a", "b", "c"]  # no temporary file left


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
    reads = lambda name: name.endswith(".csv")
    with pytest.raises(InputError, match="input folder"):
        check_not_input([str(tmp_path / "cmm" / "new.csv")], [str(tmp_path / "cmm")], reads)
    check_not_input([str(tmp_path / "cmm" / "new.json")], [str(tmp_path / "cmm")], reads)
    check_not_input([str(tmp_path / "new.csv")], [str(tmp_path / "cmm")], reads)
    check_not_input([None, "/dev/null"], ["/dev/null", None])


def test_a_name_the_temporary_file_cannot_carry_is_refused_before_work(tmp_path):
    """check_writable refuses before any work a name whose temporary file (".tmp-",
    eight random characters, the name) would be over the folder's NAME_MAX; the longest
    name it accepts is then written."""
    longest = os.pathconf(tmp_path, "PC_NAME_MAX") - atomic.TEMPORARY_NAME_EXTRA
    too_long = str(tmp_path / ("p" * (longest - 4) + "x.json"))
    with pytest.raises(InputError, match="temporary file beside it"):
        check_writable(too_long)
    fits = str(tmp_path / ("p" * (longest - 5) + ".json"))
    check_writable(fits)
    atomic.write_text_atomic(fits, "{}\n")
    with open(fits, encoding="utf-8") as f:
        assert f.read() == "{}\n"
