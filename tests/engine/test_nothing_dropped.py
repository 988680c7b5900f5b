"""Nothing read is dropped unseen: a file or plane feature the plane map does not name is
refused (exit 2, naming the file and line) unless the user asks to skip them
(``--skip-unmapped``, which names them in a warning); a QIF plane whose FeatureItemId
points at nothing (its name unknown, no map could name it) is refused."""

import os
import shutil

import pytest
from cli_runner import run_cli

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.plane_map import parse_plane_map
from ThreePlanesWorkbench.formats.load import read_points

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "data", "formats")
MAP = "alpha=PLN_TOP,beta=PLN_SIDE,gamma=PLN_FRONT"


def cli(*args, cwd):
    return run_cli(*args, cwd=cwd)


@pytest.fixture
def two_files(tmp_path):
    """pose_4.dmo as the map labels it, and other_3.dmo: the same pose, other labels."""
    shutil.copy(os.path.join(DATA, "corner_pose_4.dmo"), tmp_path / "pose_4.dmo")
    text = open(os.path.join(DATA, "corner_pose_4.dmo")).read()
    for old, new in (("PLN_TOP", "PLN_A"), ("PLN_SIDE", "PLN_B"), ("PLN_FRONT", "PLN_C")):
        text = text.replace(old, new)
    (tmp_path / "other_3.dmo").write_text(text)
    return tmp_path


def test_a_file_none_of_whose_planes_is_mapped_is_refused_naming_it(two_files):
    out = cli("frames", "--points", "pose_4.dmo", "other_3.dmo", "--planes", MAP,
              "--absolute", "--out", "poses.csv", cwd=two_files)
    assert out.returncode == 2, out.stderr
    line = out.stderr.strip().splitlines()
    assert len(line) == 1 and line[0].startswith("error: other_3.dmo:")
    assert "PLN_A, PLN_B, PLN_C map to no plane" in line[0]
    assert "pose 3 would be lost" in line[0]
    assert not (two_files / "poses.csv").exists()


def test_skip_unmapped_leaves_them_out_and_names_the_file(two_files):
    out = cli("frames", "--points", "pose_4.dmo", "other_3.dmo", "--planes", MAP,
              "--absolute", "--skip-unmapped", "--out", "poses.csv", cwd=two_files)
    assert out.returncode == 0, out.stderr
    warned = [w for w in out.stderr.splitlines() if "left out" in w]
    assert len(warned) == 1 and warned[0].startswith("warning: other_3.dmo:")
    assert "PLN_A (pose 3), PLN_B (pose 3), PLN_C (pose 3)" in warned[0]
    assert "no plane of this file is used" in warned[0]
    rows = (two_files / "poses.csv").read_text().splitlines()[1:]
    assert [r.split(",")[0] for r in rows] == ["4"]


def test_an_extra_feature_of_a_mapped_file_is_refused_too(tmp_path):
    text = open(os.path.join(DATA, "corner_pose_4.dmo")).read()
    (tmp_path / "pose_4.dmo").write_text(text)
    (tmp_path / "pose_5.dmo").write_text(text.replace("PLN_FRONT", "DATUM_C"))
    with pytest.raises(InputError, match=r"pose_5.dmo:\d+: plane feature DATUM_C maps to no "
                                         r"plane \(pose 5; the plane map names PLN_TOP"):
        read_points(str(tmp_path), parse_plane_map(MAP))


def test_a_dangling_feature_item_id_is_named_and_refused(tmp_path):
    text = open(os.path.join(DATA, "corner_pose_6.qif")).read()
    assert text.count("<FeatureItemId>31</FeatureItemId>") == 1
    shutil.copy(os.path.join(DATA, "corner_pose_6.qif"), tmp_path / "pose_6.qif")
    (tmp_path / "pose_7.qif").write_text(text.replace("<FeatureItemId>31</FeatureItemId>",
                                                      "<FeatureItemId>99</FeatureItemId>"))
    with pytest.raises(InputError, match=r"pose_7.qif:\d+: .*PlaneFeatureMeasurement.*: the "
                                         r"FeatureItemId '99' of PlaneFeatureMeasurement 32 "
                                         r"names no element of the file"):
        read_points(str(tmp_path), parse_plane_map(MAP))
    out = cli("planes", "--points", "pose_6.qif", "pose_7.qif", "--planes", MAP, "--out",
              "planes.csv", cwd=tmp_path)
    assert out.returncode == 2
    line = out.stderr.strip().splitlines()
    assert len(line) == 1 and line[0].startswith("error: pose_7.qif:")
    assert "FeatureItemId '99'" in line[0]
    assert not (tmp_path / "planes.csv").exists()
