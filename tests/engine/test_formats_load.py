"""read_points: folders of one-pose files, pose numbers, duplicates, and the CLI.

(The plane map it applies: test_plane_map.py.)"""

import csv
import os
import shutil
import warnings

import numpy as np
import pytest

from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.load import read_points
from ThreePlanesWorkbench.core.plane_map import parse_plane_map
from cli_runner import run_cli

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "data", "formats")
MAP = "alpha=PLN_TOP,beta=PLN_SIDE,gamma=PLN_FRONT"


def quietly(*args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("error", ThreePlanesWarning)
        return read_points(*args, **kwargs)


def campaign(tmp_path):
    """A folder with a DMIS file (pose 4), a QIF file (pose 6) and a QIF copy as pose 10."""
    folder = tmp_path / "campaign"
    folder.mkdir()
    shutil.copy(os.path.join(DATA, "corner_pose_4.dmo"), folder)
    shutil.copy(os.path.join(DATA, "corner_pose_6.qif"), folder)
    shutil.copy(os.path.join(DATA, "corner_pose_6.qif"), folder / "corner_pose_10.QIF")
    return folder


def test_a_folder_of_dmis_and_qif_files_one_pose_each(tmp_path):
    m = quietly(str(campaign(tmp_path)), parse_plane_map(MAP))
    by_pose = m.require_planes().by_pose()
    assert list(by_pose) == [4, 6, 10]
    assert by_pose[4]["alpha"].feature == "PLN_TOP"
    assert by_pose[10]["gamma"].source.endswith("corner_pose_10.QIF")


def test_files_are_taken_in_natural_order_and_others_skipped_with_a_warning(tmp_path):
    folder = campaign(tmp_path)
    (folder / "notes.pdf").write_bytes(b"%PDF")
    (folder / ".hidden.csv").write_text("garbage")
    with pytest.warns(ThreePlanesWarning, match="skipped 1 entry of no known type: notes.pdf"):
        m = read_points(str(folder), parse_plane_map(MAP))
    sources = [os.path.basename(p.source) for p in m.planes]
    assert sources.index("corner_pose_6.qif") < sources.index("corner_pose_10.QIF")


def test_pose_option_per_file(tmp_path):
    folder = campaign(tmp_path)
    m = quietly(str(folder), parse_plane_map(MAP), pose={"corner_pose_10.QIF": 0})
    assert m.poses() == [0, 4, 6]
    single = quietly(os.path.join(DATA, "corner_pose_6.qif"), parse_plane_map(MAP), pose=0)
    assert single.poses() == [0]
    with pytest.raises(InputError, match="one pose number given for 3 files"):
        read_points(str(folder), pose=1)
    with pytest.raises(InputError, match="a pose is given for 'other.qif', which is not among"):
        read_points(str(folder), pose={"other.qif": 1})


def test_a_duplicated_pose_names_both_files(tmp_path):
    folder = campaign(tmp_path)
    shutil.copy(os.path.join(DATA, "corner_pose_6.qif"), folder / "again_6.qif")
    with pytest.raises(InputError) as caught:
        read_points(str(folder), parse_plane_map(MAP))
    message = str(caught.value)
    assert "pose 6, plane PLN_" in message and "is also given by" in message
    assert "again_6.qif" in message and "corner_pose_6.qif" in message


def test_one_plane_per_file_exports_make_up_a_pose(tmp_path):
    for name, rows in (("alpha_2.txt", ["0 0 5", "10 0 5", "0 10 5"]),
                       ("beta_2.txt", ["0 0 0", "0 5 0", "0 0 5"]),
                       ("gamma_2.txt", ["0 0 0", "5 0 0", "0 0 5"])):
        (tmp_path / name).write_text("\n".join(rows) + "\n")
    m = quietly(str(tmp_path)).require_planes()
    assert list(m.by_pose()) == [2]


def test_missing_and_unknown_paths(tmp_path):
    with pytest.raises(InputError, match="no such file or folder"):
        read_points(str(tmp_path / "nothing.csv"))
    (tmp_path / "points.json").write_text("{}")
    with pytest.raises(InputError, match="unknown file type '.json'"):
        read_points(str(tmp_path / "points.json"))
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(InputError, match="the folder holds no file of a known type"):
        read_points(str(empty))
    qif = os.path.join(DATA, "corner_pose_6.qif")
    with pytest.raises(InputError, match="a file is given twice"):
        read_points([qif, qif])


def test_units_option_reaches_the_readers(tmp_path):
    path = tmp_path / "alpha_0.txt"
    path.write_text("0 0 5\n10 0 5\n0 10 5\n")
    plane = read_points(str(path), units="inch").planes[0]
    np.testing.assert_allclose(plane.xyz[1], [254.0, 0.0, 127.0])
    with pytest.raises(InputError, match="declares inch but the units option says mm"):
        read_points(os.path.join(DATA, "corner_pose_4.dmo"), units="mm")


def test_planes_command_reads_dmis_and_qif_end_to_end(tmp_path):
    out = tmp_path / "planes.csv"
    result = run_cli("planes", "--points", str(campaign(tmp_path)), "--planes", MAP,
                     "--out", str(out))
    assert result.returncode == 0, result.stderr
    with open(out, newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["pose"], r["plane"]) for r in rows] == [
        (p, n) for p in ("4", "6", "10") for n in ("alpha", "beta", "gamma")]
    pose6 = {r["plane"]: r for r in rows if r["pose"] == "6"}
    # the QIF ball centres are 1.5 mm outside: the written planes are the faces
    assert float(pose6["alpha"]["z"]) == pytest.approx(30.0, abs=1e-9)
    assert float(pose6["beta"]["x"]) == pytest.approx(100.0, abs=1e-9)
    pose4 = {r["plane"]: r for r in rows if r["pose"] == "4"}
    assert float(pose4["alpha"]["z"]) == pytest.approx(1.2 * 25.4, abs=1e-9)  # inch -> mm


def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path):
    folder = campaign(tmp_path)
    text = (folder / "corner_pose_4.dmo").read_text().replace("3.9, 1.35", "3.9, 1.3S")
    (folder / "corner_pose_4.dmo").write_text(text)
    out = tmp_path / "planes.csv"
    result = run_cli("planes", "--points", str(folder), "--planes", MAP, "--out", str(out))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0] == (f"error: {folder / 'corner_pose_4.dmo'}:12: PTMEAS y = '1.3S' is not "
                        "a number")
    assert not out.exists()


def test_a_missing_plane_exits_2_naming_the_file(tmp_path):
    folder = tmp_path / "two_planes"
    folder.mkdir()
    text = open(os.path.join(DATA, "corner_pose_4.dmo")).read()
    cut = text.index("FA(F1)")
    (folder / "corner_pose_4.dmo").write_text(text[:cut] + "ENDFIL\n")
    path = folder / "corner_pose_4.dmo"
    with pytest.raises(InputError, match=r"pose 4: plane gamma is missing \(found alpha, "
                                         r"beta\)") as caught:
        read_points(str(path), {"PLN_TOP": "alpha", "PLN_SIDE": "beta"}).require_planes()
    assert caught.value.file == str(path)
    out = tmp_path / "poses.csv"
    result = run_cli("frames", "--points", str(path), "--planes",
                     "alpha=PLN_TOP,beta=PLN_SIDE", "--out", str(out))
    assert result.returncode == 2 and str(path) in result.stderr
    assert "plane gamma is missing" in result.stderr and not out.exists()
