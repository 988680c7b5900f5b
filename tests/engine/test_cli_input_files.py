"""What the commands take as input files, on the command line (``cli_runner.run_cli``).

Rows in any order (and a plane given twice), motors and poses tables in every
separator style, a planes or frames table given as points, a folder the
project wrote given as points.
"""
import csv

import numpy as np
import pytest
from cli_runner import run_cli


def table(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


# -- SPEC section 2 sets no row order -------------------------------------------------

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
    # x + 0.5 mm keeps alpha's points on its plane (normal near z), not the others'.
    said = [line.split("; the blocks ") for line in run.stderr.splitlines()]
    assert [s[1].split(" ")[0] for s in said] == ["agree", "disagree:", "disagree:"], said
    assert [s[0] for s in said] == [
        f"warning: {points}:{14 + 4 * k}: pose 0, plane {label} is given in 2 separate "
        f"blocks (lines {2 + 4 * k}-{5 + 4 * k} and {14 + 4 * k}-{17 + 4 * k}), each a whole "
        f"plane of 3 or more points: they are read as one plane of 8 points (a plane "
        f"measured again, pasted with the same pose number?)"
        for k, label in enumerate(("alpha", "beta", "gamma"))]


# -- motors and poses tables in the points CSV's separator styles ----------------------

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


# -- a planes or frames table given as points ------------------------------------------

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


# -- a folder written by the project given as points -----------------------------------

def test_simulate_folder_as_points_reads_its_points_and_skips_its_tables(campaign, tmp_path):
    from_file = run_cli("frames", "--points", campaign / "points.csv", "--out",
                        tmp_path / "from_file.csv")
    from_folder = run_cli("frames", "--points", campaign, "--out", tmp_path / "from_folder.csv")
    assert from_file.returncode == 0 and from_folder.returncode == 0, from_folder.stderr
    assert (tmp_path / "from_folder.csv").read_text() == (tmp_path / "from_file.csv").read_text()
    # one note names what was skipped: information, not a warning (no data are lost)
    notes = [line for line in from_folder.stderr.splitlines() if line.startswith("note:")]
    assert len(notes) == 1, from_folder.stderr
    assert "warning:" not in from_folder.stderr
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


# -- a plane measured again at the end of the file -------------------------------------

def remeasured(campaign, path, offset_mm, noise_mm=0.0):
    """points.csv with pose 3's beta measured again at its end, ``offset_mm`` outward."""
    rows = list(csv.reader(open(campaign / "points.csv")))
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


def test_a_remeasured_plane_a_millimetre_off_is_said_to_disagree(campaign, tmp_path):
    (a, b), (c, d) = remeasured(campaign, tmp_path / "again.csv", 1.0, noise_mm=0.001)
    done = run_cli("planes", "--points", tmp_path / "again.csv", "--out", tmp_path / "p.csv")
    assert done.returncode == 0, done.stderr
    warned = [w for w in done.stderr.splitlines() if "separate blocks" in w]
    assert len(warned) == 1, done.stderr
    assert f"the blocks disagree: lines {c}-{d} lie 1 mm (RMS) off the plane of lines " \
           f"{a}-{b}" in warned[0], warned[0]


def test_a_remeasured_plane_that_agrees_is_said_to(campaign, tmp_path):
    (a, b), (c, d) = remeasured(campaign, tmp_path / "again.csv", 0.0, noise_mm=0.001)
    done = run_cli("planes", "--points", tmp_path / "again.csv", "--out", tmp_path / "p.csv")
    assert done.returncode == 0, done.stderr
    warned = [w for w in done.stderr.splitlines() if "separate blocks" in w]
    assert len(warned) == 1 and f"the blocks agree (lines {c}-{d} lie" in warned[0], done.stderr
