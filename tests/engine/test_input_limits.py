"""Limits stated and enforced before work starts: exit 2, one line naming the file or
option, the limit and the value, nothing written; never a traceback (they were
``_csv.Error``, ``RecursionError``, ``ValueError``, ``MemoryError`` after 45 s, and a
read of /dev/zero that took all memory)."""
import csv
import json
import os

import pytest
from cli_runner import one_error_line, run_cli

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats import text
from ThreePlanesWorkbench.formats.load import read_points
from ThreePlanesWorkbench.motion.safety import parse_stroke

MAP = "alpha=PLN_ALPHA,beta=PLN_BETA,gamma=PLN_GAMMA"


def cli(*args, cwd):
    return run_cli(*args, cwd=cwd)


@pytest.fixture(scope="module")
def nominal(tmp_path_factory):
    folder = tmp_path_factory.mktemp("campaign")
    run = cli("simulate", "--out", folder / "c", "--poses", "3", cwd=folder)
    assert run.returncode == 0, run.stderr
    return folder / "c" / "nominal.json"


def test_a_csv_field_over_the_csv_limit_names_file_line_and_limit(tmp_path):
    big = tmp_path / "big.csv"
    big.write_text("pose,plane,x,y,z\n0,alpha," + "1" * 200_000 + ",0,0\n")
    line = one_error_line(cli("planes", "--points", big.name, "--out", "p.csv", cwd=tmp_path))
    assert line == ("error: big.csv:2: a line of 200012 characters: over the limit of "
                    f"{text.MAX_LINE_CHARS}")
    # in a folder too (it broke reading any folder holding such a file)
    (tmp_path / "folder").mkdir()
    big.rename(tmp_path / "folder" / "big.csv")
    line = one_error_line(cli("planes", "--points", "folder", "--out", "p.csv", cwd=tmp_path))
    assert line.startswith("error: folder/big.csv:2: a line of 200012 characters")
    assert not (tmp_path / "p.csv").exists()


def test_a_dmis_line_over_the_limit(tmp_path):
    path = tmp_path / "pose_1.dmi"
    path.write_text("UNITS/MM,ANGDEC\n$$ " + "x" * (text.MAX_LINE_CHARS + 1) + "\n")
    with pytest.raises(InputError, match=r"pose_1.dmi:2: a line of 131076 characters"):
        read_points(str(path))


@pytest.mark.parametrize("content, message", [
    ("[" * 100_000 + "]" * 100_000, "JSON nested 100000 deep: over the limit of 64"),
    ('{"schema": ' + "9" * 5000 + "}",
     "an integer of 5000 digits in the JSON: over the limit of 30"),
], ids=["deep", "long-integer"])
def test_hostile_json_is_refused_before_it_is_parsed(tmp_path, nominal, content, message):
    bad = tmp_path / "bad.json"
    bad.write_text(content)
    line = one_error_line(cli("plan", "--nominal", bad.name, "--count", "5", "--out", "x.csv",
                              cwd=tmp_path))
    assert line == f"error: bad.json: {message}"
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize("option, value, limit", [
    ("--seed", "-1", "0..4294967295"), ("--count", "10001", "0..10000"),
    ("--candidates", "99999999999", "0..100000")])
def test_plan_whole_number_options_are_bounded(tmp_path, nominal, option, value, limit):
    args = {"--count": "5", option: value}
    line = one_error_line(cli("plan", "--nominal", nominal, *sum(map(list, args.items()), []),
                              "--out", "x.csv", cwd=tmp_path))
    assert line.startswith(f"error: {option} {value}: outside {limit}")


def test_simulate_refuses_a_pose_count_beyond_its_limit_before_allocating(tmp_path):
    line = one_error_line(cli("simulate", "--out", "s", "--poses", "100000000", cwd=tmp_path))
    assert line.startswith("error: --poses 100000000: outside 0..100000")
    assert not (tmp_path / "s").exists()  # no empty folder left behind either


def test_a_csv_link_to_a_device_is_refused_at_once(tmp_path):
    os.symlink("/dev/zero", tmp_path / "zero.csv")
    line = one_error_line(cli("planes", "--points", "zero.csv", "--out", "p.csv",
                              cwd=tmp_path))
    assert line == "error: zero.csv: a device, not a file (the readers take files and pipes)"


def test_a_file_over_the_size_limit_is_refused_before_it_is_read(tmp_path):
    path = tmp_path / "points.csv"
    with open(path, "wb") as f:
        f.truncate(text.MAX_FILE_BYTES + 1)  # sparse: no disk used
    with pytest.raises(InputError, match=rf"points.csv: {text.MAX_FILE_BYTES + 1} bytes: over "
                                         rf"the limit of {text.MAX_FILE_BYTES} bytes"):
        text.read_bytes(str(path))


def test_a_huge_pose_number_is_refused_not_rounded(tmp_path):
    path = tmp_path / "points.csv"
    path.write_text("pose,plane,x,y,z\n99999999999999999999999,alpha,0,0,0\n")
    with pytest.raises(InputError, match=r"points.csv:2: pose '99999999999999999999999' is "
                                         r"not a whole number from 0 to 2147483647"):
        read_points(str(path))


def pose_file(campaign, folder, name):
    """Pose 1 of ``campaign`` as a DMIS file ``folder/name``."""
    rows = [r for r in csv.DictReader(open(campaign / "points.csv")) if r["pose"] == "1"]
    dmis = ["UNITS/MM"]
    for plane in ("alpha", "beta", "gamma"):
        points = [r for r in rows if r["plane"] == plane]
        dmis.append(f"MEAS/PLANE, F(PLN_{plane.upper()}), {len(points)}")
        dmis += ["PTMEAS/CART, " + ", ".join(r[c] for c in "xyzijk") for r in points]
        dmis.append("ENDMES")
    folder.mkdir(exist_ok=True)
    (folder / name).write_text("\n".join(dmis + ["ENDFIL", ""]))
    return folder / name


def test_a_pose_number_beyond_the_limit_in_a_file_name_is_refused(campaign, tmp_path):
    # It was read as a float and written back as 99999999999999991611392.
    big = pose_file(campaign, tmp_path / "big", "pose_99999999999999999999999.dmi")
    line = one_error_line(run_cli("planes", "--points", big, "--planes", MAP, "--out",
                                  tmp_path / "p.csv"))
    assert str(big) in line and "2147483647" in line
    assert not (tmp_path / "p.csv").exists()
    largest = pose_file(campaign, tmp_path / "largest", "pose_2147483647.dmi")
    done = run_cli("planes", "--points", largest, "--planes", MAP, "--out", tmp_path / "p.csv")
    assert done.returncode == 0, done.stderr
    assert {r["pose"] for r in csv.DictReader(open(tmp_path / "p.csv"))} == {"2147483647"}


def test_a_pose_number_beyond_the_limit_in_a_table_is_refused(campaign, tmp_path):
    rows = open(campaign / "motors.csv").read().splitlines()
    rows[2] = "99999999999999999999999" + rows[2][rows[2].index(","):]
    (tmp_path / "motors.csv").write_text("\n".join(rows) + "\n")
    line = one_error_line(run_cli("fk", "--params", campaign / "nominal.json", "--motors",
                                  tmp_path / "motors.csv", "--out", tmp_path / "f.csv"))
    assert line.startswith(f"error: {tmp_path / 'motors.csv'}:3: ") and "2147483647" in line


@pytest.mark.parametrize("where, value", [("l", 1e308), ("P", 1e308), ("B", -1e300),
                                          ("l", 2e6)])
def test_a_huge_length_is_one_short_line(campaign, tmp_path, where, value):
    data = json.load(open(campaign / "nominal.json"))
    if where == "l":
        data["links"][2]["l"] = value
    else:
        data["links"][2][where][1] = value
    (tmp_path / "n.json").write_text(json.dumps(data))
    line = one_error_line(run_cli("ik", "--params", tmp_path / "n.json", "--poses",
                                  campaign / "true_poses.csv", "--out", tmp_path / "m.csv"))
    assert len(line) < 200, line   # a 1e308 printed with :f was 300 digits
    assert f"link 3: {where} = {value:.6g} mm is beyond 1e+06 mm" in line


def test_robot_refuses_machine_positions_and_strokes_beyond_a_kilometre(campaign):
    # --origin 1e308 reached the controller as a 300-digit G53 target and the session's
    # path check as inf (found by tests/engine/test_cli_hostile.py, TP_HOSTILE=all).
    line = one_error_line(run_cli("robot", "home", "--port", "tpsim://", "--origin",
                                  "1e308,0,0,0,0,0"))
    assert line == "error: --origin '1e308,0,0,0,0,0': a machine position beyond 1e+06 mm"
    with pytest.raises(InputError, match="a stroke beyond 1e"):
        parse_stroke("-1e308:1e308")
    assert parse_stroke("-40:40").tolist() == [[-40.0, 40.0]] * 6
