"""The smaller faults of issue 19, item 9, each on real files through the command line.

(The 4-sigma rule's part is tests/engine/test_rejection.py.)
"""

import csv
import json
import shutil

import numpy as np
import pytest

from cli_runner import run_cli
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.motion.safety import parse_stroke

MAP = "alpha=PLN_ALPHA,beta=PLN_BETA,gamma=PLN_GAMMA"


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    folder = tmp_path_factory.mktemp("smaller") / "sim"
    done = run_cli("simulate", "--out", folder, "--poses", "6")
    assert done.returncode == 0, done.stderr
    return folder


def refused(done):
    """The one ``error:`` line of a refusal (exit 2)."""
    assert done.returncode == 2, (done.returncode, done.stdout, done.stderr)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), done.stderr
    return lines[0]


def pose_file(sim, folder, name):
    """Pose 1 of ``sim`` as a DMIS file ``folder/name``."""
    rows = [r for r in csv.DictReader(open(sim / "points.csv")) if r["pose"] == "1"]
    text = ["UNITS/MM"]
    for plane in ("alpha", "beta", "gamma"):
        points = [r for r in rows if r["plane"] == plane]
        text.append(f"MEAS/PLANE, F(PLN_{plane.upper()}), {len(points)}")
        text += ["PTMEAS/CART, " + ", ".join(r[c] for c in "xyzijk") for r in points]
        text.append("ENDMES")
    folder.mkdir(exist_ok=True)
    (folder / name).write_text("\n".join(text + ["ENDFIL", ""]))
    return folder / name


def test_a_pose_number_beyond_the_limit_in_a_file_name_is_refused(sim, tmp_path):
    # It was read as a float and written back as 99999999999999991611392.
    big = pose_file(sim, tmp_path / "big", "pose_99999999999999999999999.dmi")
    line = refused(run_cli("planes", "--points", big, "--planes", MAP, "--out",
                           tmp_path / "p.csv"))
    assert str(big) in line and "2147483647" in line
    assert not (tmp_path / "p.csv").exists()
    largest = pose_file(sim, tmp_path / "largest", "pose_2147483647.dmi")
    done = run_cli("planes", "--points", largest, "--planes", MAP, "--out", tmp_path / "p.csv")
    assert done.returncode == 0, done.stderr
    assert {r["pose"] for r in csv.DictReader(open(tmp_path / "p.csv"))} == {"2147483647"}


def test_a_pose_number_beyond_the_limit_in_a_table_is_refused(sim, tmp_path):
    rows = open(sim / "motors.csv").read().splitlines()
    rows[2] = "99999999999999999999999" + rows[2][rows[2].index(","):]
    (tmp_path / "motors.csv").write_text("\n".join(rows) + "\n")
    line = refused(run_cli("fk", "--params", sim / "nominal.json", "--motors",
                           tmp_path / "motors.csv", "--out", tmp_path / "f.csv"))
    assert line.startswith(f"error: {tmp_path / 'motors.csv'}:3: ") and "2147483647" in line


@pytest.mark.parametrize("args, named", [
    (["--load-n", "1e9"], "--load-n"),          # was a RuntimeError traceback
    (["--points-per-plane", "10000", "--poses", "100000"], "--points-per-plane"),  # was OOM
    (["--poses", "100000", "--repeat-home", "1"], "--repeat-home"),
    (["--outlier-um", "1e308", "--outliers", "3"], "--outlier-um"),
    (["--drift-um", "1e9"], "--drift-um"),
    (["--translation", "500"], "500"),
])
def test_a_failed_simulate_leaves_no_folder(tmp_path, args, named):
    out = tmp_path / "deep" / "twin"
    line = refused(run_cli("simulate", "--out", out, *args))
    assert named in line
    assert not (tmp_path / "deep").exists()


def test_verify_names_the_poses_it_does_not_verify(sim, tmp_path):
    desired = open(sim / "true_poses.csv").read().splitlines()
    (tmp_path / "d3.csv").write_text("\n".join(desired[:4]) + "\n")     # home, 1, 2
    done = run_cli("verify", "--desired", tmp_path / "d3.csv", "--points", sim / "points.csv")
    assert done.returncode == 0, done.stderr
    assert "over 2 poses" in done.stdout
    warned = [w for w in done.stderr.splitlines() if w.startswith("warning: ")]
    assert len(warned) == 1 and "pose(s) 3, 4, 5, 6 (4 of 7 measured poses) have no desired " \
        "pose and are not verified" in warned[0], done.stderr
    assert str(sim / "points.csv") in warned[0]


def test_verify_of_one_pose_prints_no_nan(sim, tmp_path):
    desired = open(sim / "true_poses.csv").read().splitlines()
    (tmp_path / "d1.csv").write_text("\n".join(desired[:3]) + "\n")     # home and pose 1
    done = run_cli("verify", "--desired", tmp_path / "d1.csv", "--points", sim / "points.csv")
    assert done.returncode == 0, done.stderr
    assert "nan" not in done.stdout.lower()
    assert "over 1 pose (um, arc-minutes); 3-sigma needs two poses or more" in done.stdout
    table = [line.split() for line in done.stdout.splitlines()[2:]]
    assert len(table) == 6 and all(row[-1] == "-" for row in table)
    done = run_cli("verify", "--desired", tmp_path / "d1.csv", "--points", sim / "points.csv",
                   "--before-points", sim / "points.csv")
    assert done.returncode == 0, done.stderr
    assert "nan" not in done.stdout.lower() and "not defined for a single pose" in done.stdout


def test_verify_of_home_alone_is_refused(sim, tmp_path):
    desired = open(sim / "true_poses.csv").read().splitlines()
    (tmp_path / "d0.csv").write_text("\n".join(desired[:2]) + "\n")     # home only
    line = refused(run_cli("verify", "--desired", tmp_path / "d0.csv", "--points",
                           sim / "points.csv"))
    assert "no pose besides home" in line


@pytest.mark.parametrize("command", [
    ["planes", "--points", "{sim}/points.csv"],
    ["frames", "--points", "{sim}/points.csv"],
    ["ik", "--params", "{sim}/nominal.json", "--poses", "{sim}/true_poses.csv"],
    ["fk", "--params", "{sim}/nominal.json", "--motors", "{sim}/motors.csv"],
    ["plan", "--nominal", "{sim}/nominal.json", "--count", "5"],
    ["simulate"],
    ["calibrate", "--points", "{sim}/points.csv", "--motors", "{sim}/motors.csv",
     "--nominal", "{sim}/nominal.json"],
    ["verify", "--desired", "{sim}/true_poses.csv", "--points", "{sim}/points.csv"],
])
def test_an_empty_out_is_named(sim, command):
    args = [a.format(sim=sim) for a in command]
    line = refused(run_cli(*args, "--out", ""))
    assert line == "error: --out: an empty value (it names nothing)"


def test_an_empty_file_among_the_points_is_named(sim, tmp_path):
    line = refused(run_cli("planes", "--points", sim / "points.csv", "", "--out",
                           tmp_path / "p.csv"))
    assert line.startswith("error: --points: an empty value among its 2 values")


@pytest.mark.parametrize("where, value", [("l", 1e308), ("P", 1e308), ("B", -1e300),
                                          ("l", 2e6)])
def test_a_huge_length_is_one_short_line(sim, tmp_path, where, value):
    data = json.load(open(sim / "nominal.json"))
    if where == "l":
        data["links"][2]["l"] = value
    else:
        data["links"][2][where][1] = value
    (tmp_path / "n.json").write_text(json.dumps(data))
    line = refused(run_cli("ik", "--params", tmp_path / "n.json", "--poses",
                           sim / "true_poses.csv", "--out", tmp_path / "m.csv"))
    assert len(line) < 200, line   # a 1e308 printed with :f was 300 digits
    assert f"link 3: {where} = {value:.6g} mm is beyond 1e+06 mm" in line


def remeasured(sim, path, offset_mm, noise_mm=0.0):
    """points.csv with pose 3's beta measured again at its end, ``offset_mm`` outward."""
    rows = list(csv.reader(open(sim / "points.csv")))
    rng = np.random.default_rng(4)
    again = []
    for r in rows[1:]:
        if r[:2] == ["3", "beta"]:
            x, i = np.array(r[2:5], float), np.array(r[5:8], float)
            moved = x + offset_mm * i + rng.normal(0, noise_mm, 3) + rng.normal(0, 2.0, 3) * (
                1 - np.abs(i))  # other points of the same plane, not the same points
            moved -= ((moved - x) @ i - offset_mm) * i   # exactly offset_mm off, plus noise
            moved += rng.normal(0, noise_mm) * i
            again.append(r[:2] + [repr(float(v)) for v in moved] + r[5:])
    with open(path, "w", newline="") as f:
        csv.writer(f).writerows(rows + again)
    first = [k + 1 for k, r in enumerate(rows) if r[:2] == ["3", "beta"]]
    return (first[0], first[-1]), (len(rows) + 1, len(rows) + len(again))


def test_a_remeasured_plane_a_millimetre_off_is_said_to_disagree(sim, tmp_path):
    (a, b), (c, d) = remeasured(sim, tmp_path / "again.csv", 1.0, noise_mm=0.001)
    done = run_cli("planes", "--points", tmp_path / "again.csv", "--out", tmp_path / "p.csv")
    assert done.returncode == 0, done.stderr
    warned = [w for w in done.stderr.splitlines() if "separate blocks" in w]
    assert len(warned) == 1, done.stderr
    assert f"the blocks disagree: lines {c}-{d} lie 1 mm (RMS) off the plane of lines " \
           f"{a}-{b}" in warned[0], warned[0]


def test_a_remeasured_plane_that_agrees_is_said_to(sim, tmp_path):
    (a, b), (c, d) = remeasured(sim, tmp_path / "again.csv", 0.0, noise_mm=0.001)
    done = run_cli("planes", "--points", tmp_path / "again.csv", "--out", tmp_path / "p.csv")
    assert done.returncode == 0, done.stderr
    warned = [w for w in done.stderr.splitlines() if "separate blocks" in w]
    assert len(warned) == 1 and f"the blocks agree (lines {c}-{d} lie" in warned[0], done.stderr


def test_robot_refuses_machine_positions_and_strokes_beyond_a_kilometre(sim):
    # --origin 1e308 reached the controller as a 300-digit G53 target and the session's
    # path check as inf (found by tests/engine/test_cli_hostile.py, TP_HOSTILE=all).
    line = refused(run_cli("robot", "home", "--port", "tpsim://", "--origin",
                           "1e308,0,0,0,0,0"))
    assert line == "error: --origin '1e308,0,0,0,0,0': a machine position beyond 1e+06 mm"
    with pytest.raises(InputError, match="a stroke beyond 1e"):
        parse_stroke("-1e308:1e308")
    assert parse_stroke("-40:40").tolist() == [[-40.0, 40.0]] * 6
