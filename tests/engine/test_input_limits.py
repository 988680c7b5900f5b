"""Limits stated and enforced before work starts: exit 2, one line naming the file or
option, the limit and the value, nothing written; never a traceback (they were
``_csv.Error``, ``RecursionError``, ``ValueError``, ``MemoryError`` after 45 s, and a
read of /dev/zero that took all memory)."""
import os

import pytest
from cli_runner import run_cli

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats import text
from ThreePlanesWorkbench.formats.load import read_points


def cli(*args, cwd):
    return run_cli(*args, cwd=cwd)


def one_error_line(run):
    assert run.returncode == 2, run.stderr
    assert "Traceback" not in run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    return lines[0]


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
