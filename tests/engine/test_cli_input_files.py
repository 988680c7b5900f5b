"""Fixes of the user review of 2026-12-12, on the real command line (``python3 -m``).

Items: 13 rows in any order (and a plane given twice), 14 motors/poses tables in every separator style,
15 a planes or frames table given as points, 8 negative option values and
``--stroke``, 16 Ctrl-C and a closed output pipe, 17 ``--out -``, 7 a folder
written by the project given as points.
"""
import csv
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run_cli(*args, cwd=None, **options):
    return subprocess.run([sys.executable, "-m", "ThreePlanesWorkbench", *map(str, args)],
                          cwd=cwd or ROOT, capture_output=True, text=True, timeout=120,
                          env=_env(), **options)


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = ROOT + os.pathsep + env.get("PYTHONPATH", "")
    return env


def table(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """``simulate``'s folder: points.csv, motors.csv, true_poses.csv, nominal and truth JSON."""
    folder = tmp_path_factory.mktemp("campaign") / "campaign"
    run = run_cli("simulate", "--out", folder, "--poses", 6, "--seed", 7)
    assert run.returncode == 0, run.stderr
    return folder


# -- 13: SPEC section 2 sets no row order ---------------------------------------------

@pytest.fixture(scope="module")
def campaign_8(tmp_path_factory):
    """``simulate``'s folder with 8 points per plane: shuffled, a plane's rows may form
    blocks of 3 or more (what the warning of a plane given twice looks at)."""
    folder = tmp_path_factory.mktemp("campaign8") / "campaign"
    run = run_cli("simulate", "--out", folder, "--poses", 6, "--seed", 7,
                  "--points-per-plane", 8)
    assert run.returncode == 0, run.stderr
    return folder


def test_shuffled_points_give_the_frames_of_the_sorted_file(campaign_8, tmp_path):
    with open(campaign_8 / "points.csv") as f:
        header, *rows = f.read().splitlines()
    assert len(rows) == 7 * 3 * 8
    order = np.random.default_rng(13).permutation(len(rows))
    (tmp_path / "shuffled.csv").write_text("\n".join([header] + [rows[k] for k in order]) + "\n")
    sorted_run = run_cli("frames", "--points", campaign_8 / "points.csv", "--out",
                         tmp_path / "sorted_frames.csv")
    shuffled_run = run_cli("frames", "--points", tmp_path / "shuffled.csv", "--out",
                           tmp_path / "shuffled_frames.csv")
    assert sorted_run.returncode == 0 and shuffled_run.returncode == 0, shuffled_run.stderr
    # every plane starts again after other rows, yet none is taken for a plane given twice
    assert shuffled_run.stderr == sorted_run.stderr == ""
    columns, expected = table(tmp_path / "sorted_frames.csv")
    columns_shuffled, got = table(tmp_path / "shuffled_frames.csv")
    assert columns_shuffled == columns and len(got) == 7
    np.testing.assert_array_equal(got[:, 0], expected[:, 0])  # the same poses, same order
    # The same points summed in another order: equal to rounding (1e-9 mm / deg).
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)


def test_a_pose_measured_again_under_the_same_number_is_warned_of(campaign, tmp_path):
    """Pose 0's 12 rows, then the same rows with x + 0.5 mm (a second measurement pasted
    with pose number 0): read as one plane of 8 points each, and each plane says so."""
    with open(campaign / "points.csv") as f:
        header, *rows = f.read().splitlines()
    pose0 = [r for r in rows if r.startswith("0,")]
    assert len(pose0) == 12
    moved = []
    for row in pose0:
        cells = row.split(",")
        cells[2] = repr(float(cells[2]) + 0.5)
        moved.append(",".join(cells))
    points = tmp_path / "twice.csv"
    points.write_text("\n".join([header] + pose0 + moved) + "\n")
    run = run_cli("planes", "--points", points, "--out", tmp_path / "planes.csv")
    assert run.returncode == 0, run.stderr
    with open(tmp_path / "planes.csv", newline="") as f:
        fitted = list(csv.DictReader(f))
    assert [(r["pose"], r["plane"], r["points"]) for r in fitted] == [
        ("0", "alpha", "8"), ("0", "beta", "8"), ("0", "gamma", "8")]
    # line 1 the header, lines 2-13 the first measurement (4 rows per plane), 14-25 the second
    assert run.stderr.splitlines() == [
        f"warning: {points}:{14 + 4 * k}: pose 0, plane {label} is given in 2 separate "
        f"blocks (lines {2 + 4 * k}-{5 + 4 * k} and {14 + 4 * k}-{17 + 4 * k}), each a whole "
        f"plane of 3 or more points: they are read as one plane of 8 points (a plane "
        f"measured again, pasted with the same pose number?)"
        for k, label in enumerate(("alpha", "beta", "gamma"))]


# -- 14: motors and poses tables in the points CSV's separator styles ------------------

def _restyle(source, target, separator):
    """``source`` CSV rewritten with ``separator`` and decimal commas."""
    text = open(source).read()
    target.write_text(text.replace(",", separator).replace(".", ","))


def test_semicolon_and_decimal_comma_motors_and_poses_on_the_command_line(campaign, tmp_path):
    _restyle(campaign / "motors.csv", tmp_path / "motors_semicolon.csv", ";")
    _restyle(campaign / "true_poses.csv", tmp_path / "poses_tab.csv", "\t")
    for name, motors in (("comma", campaign / "motors.csv"),
                         ("semicolon", tmp_path / "motors_semicolon.csv")):
        run = run_cli("fk", "--params", campaign / "truth.json", "--motors", motors,
                      "--out", tmp_path / f"fk_{name}.csv")
        assert run.returncode == 0, run.stderr
    assert (tmp_path / "fk_comma.csv").read_text() == (tmp_path / "fk_semicolon.csv").read_text()
    for name, poses in (("comma", campaign / "true_poses.csv"),
                        ("tab", tmp_path / "poses_tab.csv")):
        run = run_cli("ik", "--params", campaign / "truth.json", "--poses", poses,
                      "--out", tmp_path / f"ik_{name}.csv")
        assert run.returncode == 0, run.stderr
    assert (tmp_path / "ik_comma.csv").read_text() == (tmp_path / "ik_tab.csv").read_text()


# -- 15: a planes or frames table given as points --------------------------------------

@pytest.mark.parametrize("writer, words", [("planes", "this is a planes table"),
                                           ("frames", "this is a poses table")])
def test_a_planes_or_frames_output_given_as_points_is_named(campaign, tmp_path, writer, words):
    table_path = tmp_path / f"{writer}.csv"
    assert run_cli(writer, "--points", campaign / "points.csv", "--out",
                   table_path).returncode == 0
    for command in ("planes", "frames"):
        out = tmp_path / f"{command}_of_{writer}.csv"
        run = run_cli(command, "--points", table_path, "--out", out)
        assert run.returncode == 2 and not out.exists()
        assert run.stderr.splitlines() == [run.stderr.strip()]  # one line
        assert run.stderr.startswith(f"error: {table_path}:1: {words}"), run.stderr
        assert "not probe points" in run.stderr and "pose,plane,x,y,z" in run.stderr


# -- 7: a folder written by the project given as points --------------------------------

def test_simulate_folder_as_points_reads_its_points_and_skips_its_tables(campaign, tmp_path):
    from_file = run_cli("frames", "--points", campaign / "points.csv", "--out",
                        tmp_path / "from_file.csv")
    from_folder = run_cli("frames", "--points", campaign, "--out", tmp_path / "from_folder.csv")
    assert from_file.returncode == 0 and from_folder.returncode == 0, from_folder.stderr
    assert (tmp_path / "from_folder.csv").read_text() == (tmp_path / "from_file.csv").read_text()
    notes = [line for line in from_folder.stderr.splitlines() if line.startswith("warning:")]
    assert len(notes) == 1, from_folder.stderr  # one note names what was skipped
    for skipped in ("nominal.json", "truth.json", "motors.csv (motor displacements)",
                    "true_poses.csv (poses)"):
        assert skipped in notes[0]


def test_a_folder_with_a_planes_table_and_an_export_poses_table(campaign, tmp_path):
    """A session export folder (points.csv, motors.csv, poses.csv) with a planes table."""
    import shutil
    folder = tmp_path / "export"
    folder.mkdir()
    shutil.copy(campaign / "points.csv", folder / "points.csv")
    shutil.copy(campaign / "motors.csv", folder / "motors.csv")
    shutil.copy(campaign / "true_poses.csv", folder / "poses.csv")
    assert run_cli("planes", "--points", folder / "points.csv", "--out",
                   folder / "planes.csv").returncode == 0
    run = run_cli("planes", "--points", folder, "--out", tmp_path / "planes_again.csv")
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "planes_again.csv").read_text() == (folder / "planes.csv").read_text()
    assert "planes.csv (fitted planes)" in run.stderr and "poses.csv (poses)" in run.stderr


def test_a_folder_of_tables_only_says_so(campaign, tmp_path):
    import shutil
    folder = tmp_path / "tables"
    folder.mkdir()
    shutil.copy(campaign / "motors.csv", folder / "motors.csv")
    run = run_cli("frames", "--points", folder, "--out", tmp_path / "f.csv")
    assert run.returncode == 2 and not (tmp_path / "f.csv").exists()
    assert run.stderr == (f"error: {folder}: the folder holds no probe points, only the "
                          "project's tables: motors.csv (motor displacements)\n")


# -- 8: option values starting with '-'; --stroke LO:HI and LO,HI ----------------------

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
def test_robot_move_takes_a_negative_pose_and_stroke(bare_nominal, stroke):
    option = ["--stroke" + stroke] if stroke.startswith("=") else ["--stroke", stroke]
    run = run_cli("robot", "move", "--port", "tpsim://review8?dialect=grbl", "--params",
                  bare_nominal, "--pose", "-1,2,-1,0.5,-0.3,1", *option)
    assert run.returncode == 0, run.stderr
    # the displacements of that pose, not of another: the inverse kinematics of the pose
    # read with its signs (any sign lost moves some link by 0.1 mm or more)
    from ThreePlanesWorkbench.engine.kinematics import inverse_kinematics
    from ThreePlanesWorkbench.engine.params import RobotParameters
    from ThreePlanesWorkbench.engine.rotations import pose_to_matrix
    expected = inverse_kinematics(RobotParameters.read(str(bare_nominal)),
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


def test_a_negative_seed_reaches_the_command_s_own_check(tmp_path):
    run = run_cli("simulate", "--out", tmp_path / "s", "--seed", "-1")
    assert run.returncode == 2 and "expected one argument" not in run.stderr
    assert run.stderr == "error: --seed -1: the seed must be zero or positive\n"


def test_only_number_lists_are_joined_to_their_option():
    from ThreePlanesWorkbench.cli import CommandParser, _join_negative_values
    parser = CommandParser()
    parser.add_argument("--out")
    parser.add_argument("--flag", action="store_true")
    sub = parser.add_subparsers(dest="action").add_parser("move")
    sub.add_argument("--pose")
    argv = ["--out", "-", "--flag", "move", "--pose", "-1,2e-3,-1:0.5;-0.3", "--", "-4"]
    assert _join_negative_values(parser, argv) == [
        "--out", "-", "--flag", "move", "--pose=-1,2e-3,-1:0.5;-0.3", "--", "-4"]
    # a value that is not a number list is left for argparse (here: an error of its own)
    assert _join_negative_values(parser, ["move", "--pose", "-x"]) == ["move", "--pose", "-x"]
    # an option of the top parser is not known after the subcommand
    assert _join_negative_values(parser, ["move", "--out", "-1"]) == ["move", "--out", "-1"]


# -- 16: Ctrl-C and a closed standard output -------------------------------------------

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
    time.sleep(2.0)  # well into the search (20000 candidates take a minute)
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


# -- 17: --out - is the standard output --------------------------------------------------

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
