"""The dispatcher's rules on options and streams, on the real command line (``python3 -m``).

Option values that start with ``-`` (negative numbers) and ``--stroke``, Ctrl-C
and a closed output pipe, ``--out -`` for the standard output.
"""
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from cli_runner import one_error_line, run_cli

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = ROOT + os.pathsep + env.get("PYTHONPATH", "")
    return env


# -- option values starting with '-'; --stroke LO:HI and LO,HI -------------------------

@pytest.fixture(scope="module")
def bare_nominal(campaign, tmp_path_factory):
    """The campaign's nominal without strokes: the robot commands then need --stroke."""
    import json
    data = json.loads((campaign / "nominal.json").read_text())
    for link in data["links"]:
        link.pop("stroke", None)
    path = tmp_path_factory.mktemp("bare") / "bare.json"
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize("stroke", ["-40:40", "-40,40", "=-40:40"])
def test_robot_move_takes_a_negative_pose_and_stroke(bare_nominal, stroke, tmp_path):
    option = ["--stroke" + stroke] if stroke.startswith("=") else ["--stroke", stroke]
    run = run_cli("robot", "move", "--port", "tpsim://review8?dialect=grbl", "--params",
                  bare_nominal, "--pose", "-1,2,-1,0.5,-0.3,1", *option, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    # the traffic log goes to the working directory: the test's, not the checkout
    assert "> ?" in (tmp_path / "threeplanes-robot.log").read_text()
    # the displacements of that pose, not of another: the inverse kinematics of the pose
    # read with its signs (any sign lost moves some link by 0.1 mm or more)
    from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
    from ThreePlanesWorkbench.engine.robot.kinematics import inverse_kinematics
    from ThreePlanesWorkbench.usecases.parameter_files import read_parameters
    expected = inverse_kinematics(read_parameters(str(bare_nominal)),
                                  pose_to_matrix([-1, 2, -1, 0.5, -0.3, 1]))
    h = [float(v) for v in run.stdout.split("h = ")[1].split()[0].split(",")]
    # The read-back: grbl moves to the commanded 4 decimals and reports MPos with 3,
    # so it is within 0.5e-4 + 0.5e-3 mm of the inverse kinematics.
    np.testing.assert_allclose(h, expected, rtol=0, atol=0.55e-3 + 1e-9)


def test_an_abbreviated_option_takes_a_negative_value_too(bare_nominal):
    run = run_cli("robot", "move", "--port", "tpsim://review8b?dialect=grbl", "--params",
                  bare_nominal, "--pos", "-1,2,-1,0.5,-0.3,1", "--str", "-1:40", "--dry-run")
    # -1 mm of stroke does not let link 1 go down 2.2 mm: the stroke was read
    assert run.returncode == 2 and "outside [-1, 40]" in run.stderr, run.stderr


def test_stroke_is_read_alike_by_plan_and_robot(bare_nominal, tmp_path):
    plans = {}
    for stroke in ("-7:7", "-7,7"):
        out = tmp_path / f"plan{stroke.replace(':', '_')}.csv"
        run = run_cli("plan", "--nominal", bare_nominal, "--count", 5, "--out", out,
                      "--stroke", stroke, "--candidates", 200, "--random-plans", 0)
        assert run.returncode == 0, run.stderr
        plans[stroke] = out.read_text()
    assert plans["-7:7"] == plans["-7,7"]
    messages = set()
    for command in (["plan", "--nominal", bare_nominal, "--count", 5, "--out",
                     tmp_path / "no.csv"],
                    ["robot", "move", "--port", "tpsim://review8c?dialect=grbl", "--params",
                     bare_nominal, "--pose", "0,0,0,0,0,0", "--dry-run"]):
        run = run_cli(*command, "--stroke", "-40")
        assert run.returncode == 2
        messages.add(run.stderr)
    assert messages == {"error: --stroke '-40' is not LO:HI (or LO,HI) in mm, e.g. -40:40\n"}


def test_a_negative_seed_reaches_the_whole_number_check(tmp_path):
    run = run_cli("simulate", "--out", tmp_path / "s", "--seed", "-1")
    assert run.returncode == 2 and "expected one argument" not in run.stderr
    assert run.stderr == ("error: --seed -1: outside 0..4294967295 (see python3 -m "
                          "ThreePlanesWorkbench simulate --help)\n")
    assert not (tmp_path / "s").exists()


# -- Ctrl-C and a closed standard output -----------------------------------------------

def _cpu_seconds(pid):
    """User + system CPU time (s) of process ``pid`` so far (Linux /proc)."""
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def test_ctrl_c_during_plan_is_one_line_and_status_130(campaign, tmp_path):
    out = tmp_path / "plan.csv"
    # SIGINT's default action in the child even when the test runs with it ignored
    # (a background job): Python then turns it into KeyboardInterrupt.
    process = subprocess.Popen(
        [sys.executable, "-m", "ThreePlanesWorkbench", "plan", "--nominal",
         str(campaign / "nominal.json"), "--count", "20", "--out", str(out),
         "--candidates", "20000", "--random-plans", "0"],
        cwd=tmp_path, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    # well into the search (20000 candidates take a minute): after 1.5 s of the child's
    # own CPU time (its imports take a fraction of that), however loaded the machine is
    deadline = time.monotonic() + 120
    while _cpu_seconds(process.pid) < 1.5 and time.monotonic() < deadline and \
            process.poll() is None:
        time.sleep(0.05)
    assert process.poll() is None
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=60)
    assert process.returncode == 130
    assert stderr == "error: interrupted\n" and stdout == ""
    assert os.listdir(tmp_path) == []  # no plan, no temporary file


@pytest.fixture(scope="module")
def long_plan(tmp_path_factory):
    """401 poses (home and 400 within +-3 mm / deg): a dry run prints about 100 kB, more
    than a pipe holds, so the reader's going away is met by the command's writes."""
    rng = np.random.default_rng(16)
    rows = ["pose,x,y,z,phi,theta,psi", "0,0,0,0,0,0,0"]
    rows += [",".join([str(k)] + [f"{v:.3f}" for v in rng.uniform(-3, 3, 6)])
             for k in range(1, 401)]
    path = tmp_path_factory.mktemp("long") / "poses.csv"
    path.write_text("\n".join(rows) + "\n")
    return path


def test_a_dry_run_piped_into_head_ends_quietly(campaign, long_plan, tmp_path):
    command = " ".join(["'" + str(a) + "'" for a in (
        sys.executable, "-m", "ThreePlanesWorkbench", "robot", "session", "run", "--port",
        "tpsim://review16?dialect=grbl", "--params", campaign / "nominal.json", "--poses",
        long_plan, "--journal", tmp_path / "s.jsonl", "--cmm",
        f"file:{campaign / 'points.csv'}", "--dry-run")])
    run = subprocess.run(["bash", "-c", f"{command} 2>err.txt | head -1; "
                                        "echo \"status ${PIPESTATUS[0]}\""],
                         cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=120)
    assert run.stdout == "would send: ?\nstatus 141\n"
    assert (tmp_path / "err.txt").read_text() == ""  # no traceback, no message
    assert not (tmp_path / "s.jsonl").exists()


def test_an_output_to_a_closed_pipe_ends_quietly(campaign, tmp_path):
    """``--out -`` into a pipe nobody reads any more: the file cannot be written there,
    which is the reader's doing, not bad input."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        run = subprocess.run([sys.executable, "-m", "ThreePlanesWorkbench", "frames",
                              "--points", str(campaign / "points.csv"), "--out", "-"],
                             cwd=tmp_path, env=_env(), stdout=write_end,
                             stderr=subprocess.PIPE, text=True, timeout=120)
    finally:
        os.close(write_end)
    assert run.returncode == 141 and run.stderr == ""
    assert os.listdir(tmp_path) == []


# -- --out - is the standard output ------------------------------------------------------

def test_out_dash_writes_the_file_to_standard_output(campaign, tmp_path):
    expected = tmp_path / "frames.csv"
    assert run_cli("frames", "--points", campaign / "points.csv", "--out",
                   expected).returncode == 0
    work = tmp_path / "work"
    work.mkdir()
    run = run_cli("frames", "--points", campaign / "points.csv", "--out", "-", cwd=work)
    assert run.returncode == 0, run.stderr
    assert run.stdout == expected.read_text()
    assert os.listdir(work) == []  # no file named '-'


def test_out_dash_keeps_the_summary_off_the_data(campaign, tmp_path):
    run = run_cli("plan", "--nominal", campaign / "nominal.json", "--count", 5, "--out", "-",
                  "--candidates", 200, "--random-plans", 0, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert lines[0] == "pose,x,y,z,phi,theta,psi" and len(lines) == 6
    assert "plan: 5 poses" in run.stderr  # the summary went to stderr
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("command", [["simulate", "--poses", "2"], ["demo", "--poses", "2"]])
def test_out_dash_for_an_output_folder_is_refused(tmp_path, command):
    run = run_cli(*command, "--out", "-", cwd=tmp_path)
    assert run.returncode == 2
    assert run.stderr == ("error: --out -: the standard output cannot take a folder (give a "
                          "folder name)\n")
    assert os.listdir(tmp_path) == []


class _Raising:
    """A stand-in command module whose run raises ``error``."""

    def __init__(self, error):
        self.error = error

    def add_arguments(self, parser):
        parser.add_argument("--out")

    def run(self, args, diagnostics):
        raise self.error


def test_a_broken_pipe_that_is_not_stdout_is_not_hidden(monkeypatch, capsys):
    """A socket to a controller that breaks is a failure to report, not a reader gone."""
    from ThreePlanesWorkbench import cli
    monkeypatch.setattr(cli, "_load", lambda name: _Raising(BrokenPipeError(32, "socket")))
    with pytest.raises(BrokenPipeError):
        cli.main(["fk", "--out", "x.csv"])
    monkeypatch.setattr(cli, "_load", lambda name: _Raising(KeyboardInterrupt()))
    assert cli.main(["fk", "--out", "-"]) == 130
    assert capsys.readouterr().err == "error: interrupted\n"
    assert sys.stdout is not sys.stderr  # the '-' redirection is undone


# -- an empty --out, an empty file among the --points ----------------------------------

@pytest.mark.parametrize("command", [
    ["planes", "--points", "{campaign}/points.csv"],
    ["frames", "--points", "{campaign}/points.csv"],
    ["ik", "--params", "{campaign}/nominal.json", "--poses", "{campaign}/true_poses.csv"],
    ["fk", "--params", "{campaign}/nominal.json", "--motors", "{campaign}/motors.csv"],
    ["plan", "--nominal", "{campaign}/nominal.json", "--count", "5"],
    ["simulate"],
    ["calibrate", "--points", "{campaign}/points.csv", "--motors", "{campaign}/motors.csv",
     "--nominal", "{campaign}/nominal.json"],
    ["verify", "--desired", "{campaign}/true_poses.csv", "--points", "{campaign}/points.csv"],
])
def test_an_empty_out_is_named(campaign, command):
    args = [a.format(campaign=campaign) for a in command]
    line = one_error_line(run_cli(*args, "--out", ""))
    assert line == "error: --out: an empty value (it names nothing)"


def test_an_empty_file_among_the_points_is_named(campaign, tmp_path):
    line = one_error_line(run_cli("planes", "--points", campaign / "points.csv", "", "--out",
                                  tmp_path / "p.csv"))
    assert line.startswith("error: --points: an empty value among its 2 values")
