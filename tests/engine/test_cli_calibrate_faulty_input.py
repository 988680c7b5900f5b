"""A calibration that cannot fit its data names the input at fault.

Each case is a `simulate` campaign edited as a careless user would: mis-touched
points, one DMIS file of 21 in inches whose units line says MM, points scaled by
1e-9. The error must name the points file (and line) that is wrong, not the
motors file, not every file, not a geometric symptom.
"""

import csv
import os
import re

import pytest

from cli_runner import one_error_line, run_cli

MAP = "alpha=PLN_ALPHA,beta=PLN_BETA,gamma=PLN_GAMMA"


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    folder = tmp_path_factory.mktemp("faulty_input")
    done = run_cli("simulate", "--out", folder / "sim", "--seed", "3")
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader(open(folder / "sim" / "points.csv")))
    return folder, rows


def write_points(path, rows, change=lambda k, row: row):
    with open(path, "w", newline="") as f:
        out = csv.DictWriter(f, fieldnames=list(rows[0]))
        out.writeheader()
        for k, row in enumerate(rows):
            out.writerow(change(k, dict(row)))


def write_dmis(folder, rows, scale_of=lambda pose: 1.0):
    """One DMIS file per pose, ``UNITS/MM`` in each, coordinates times ``scale_of(pose)``."""
    os.makedirs(folder, exist_ok=True)
    for pose in sorted({int(r["pose"]) for r in rows}):
        scale = scale_of(pose)
        text = [f"DMISMN/'pose {pose}', 5.2", "UNITS/MM, ANGDEC"]
        for plane in ("alpha", "beta", "gamma"):
            points = [r for r in rows if int(r["pose"]) == pose and r["plane"] == plane]
            text.append(f"MEAS/PLANE, F(PLN_{plane.upper()}), {len(points)}")
            text += ["  PTMEAS/CART, " + ", ".join(repr(float(r[c]) * scale) for c in "xyz")
                     + ", " + ", ".join(r[c] for c in "ijk") for r in points]
            text.append("ENDMES")
        (folder / f"pose_{pose}.dmi").write_text("\n".join(text + ["ENDFIL", ""]))


def calibrate(folder, points, method, *more):
    return run_cli("calibrate", "--points", points, "--motors", folder / "sim" / "motors.csv",
                   "--nominal", folder / "sim" / "nominal.json", "--out", folder / "r.json",
                   "--method", method, *more)


def off_along_probe_vector(k, row, every=10):
    """Every ``every``-th point 1 mm off its plane, along its probe vector (a mis-touch)."""
    if k % every == 3:
        for c, n in zip("xyz", "ijk"):
            row[c] = repr(float(row[c]) + float(row[n]))
    return row


@pytest.mark.parametrize("method", ["seed", "full"])
def test_ten_percent_of_points_a_millimetre_off_are_named_not_the_motors(campaign, method):
    folder, rows = campaign
    write_points(folder / "off.csv", rows, off_along_probe_vector)
    line = one_error_line(calibrate(folder, folder / "off.csv", method))
    assert "motors.csv" not in line.split(": ")[1]
    location = line.split(" ")[1]
    file, number = location.rstrip(":").rsplit(":", 1)
    assert file.endswith("off.csv")
    # The line named is of a plane holding a moved point (4 points a plane, lines from 2).
    pose, plane = rows[int(number) - 2]["pose"], rows[int(number) - 2]["plane"]
    moved = {(rows[k]["pose"], rows[k]["plane"]) for k in range(3, len(rows), 10)}
    assert (pose, plane) in moved
    assert "off flat" in line and "mis-touched" in line


def test_one_point_off_among_eight_is_named_by_its_own_line(tmp_path):
    done = run_cli("simulate", "--out", tmp_path / "sim", "--seed", "3",
                   "--points-per-plane", "8")
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader(open(tmp_path / "sim" / "points.csv")))
    write_points(tmp_path / "one.csv", rows,
                 lambda k, row: off_along_probe_vector(3, row) if k == 100 else row)
    # Row 100 of the data is line 102 of the file (the header is line 1).
    where = f"{tmp_path / 'one.csv'}:102: "
    # The paper's method fits the turned pose without a word of its own: the warning
    # names the point.
    done = calibrate(tmp_path, tmp_path / "one.csv", "seed")
    assert done.returncode == 0, done.stderr
    warned = [w for w in done.stderr.splitlines() if "off the plane" in w]
    assert len(warned) == 1 and warned[0].startswith(f"warning: {where}paper's method: "), \
        done.stderr
    # 1 mm off, to the noise (1 um) of the other seven points' plane and 3 digits.
    distance = re.search(r"this point is ([\d.]+) mm off the plane of its 7 others", warned[0])
    assert distance and abs(float(distance[1]) - 1.0) <= 0.002, warned[0]
    # The full method leaves it out, naming it.
    done = calibrate(tmp_path, tmp_path / "one.csv", "full")
    assert done.returncode == 0, done.stderr
    assert where in done.stderr, done.stderr


@pytest.mark.parametrize("inch_pose", [7, 0])
def test_one_dmis_file_in_inches_labelled_mm_is_the_one_named(campaign, inch_pose):
    folder, rows = campaign
    dmis = folder / f"dmis_{inch_pose}"
    write_dmis(dmis, rows, lambda pose: 1 / 25.4 if pose == inch_pose else 1.0)
    for method in ("full", "seed"):
        line = one_error_line(calibrate(folder, dmis, method, "--planes", MAP))
        assert line.startswith(f"error: {dmis / f'pose_{inch_pose}.dmi'}: "), line
        assert "inches read as millimetres" in line and "units line" in line


def test_every_dmis_file_in_inches_is_still_the_whole_campaign(campaign):
    folder, rows = campaign
    dmis = folder / "dmis_all"
    write_dmis(dmis, rows, lambda pose: 1 / 25.4)
    line = one_error_line(calibrate(folder, dmis, "full", "--planes", MAP))
    assert "(21 files)" in line and "inches read as millimetres" in line


def test_clean_dmis_files_calibrate(campaign):
    folder, rows = campaign
    write_dmis(folder / "dmis_clean", rows)
    done = calibrate(folder, folder / "dmis_clean", "full", "--planes", MAP)
    assert done.returncode == 0, done.stderr


def test_points_scaled_by_1e_9_are_named_as_a_scale_not_a_line(campaign):
    folder, rows = campaign

    def shrink(k, row):
        for c in "xyz":
            row[c] = repr(float(row[c]) * 1e-9)
        return row
    write_points(folder / "tiny.csv", rows, shrink)
    line = one_error_line(calibrate(folder, folder / "tiny.csv", "full"))
    assert line.startswith(f"error: {folder / 'tiny.csv'}:2: "), line
    assert "too small for a measured plane" in line and "units or scale" in line
    assert "on a line" not in line
