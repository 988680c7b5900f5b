"""core.plane_map: the plane map parsed from its text and applied to the points read."""

import os

import pytest

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.plane_map import parse_plane_map
from ThreePlanesWorkbench.formats.load import read_points

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "data", "formats")


def test_map_errors(tmp_path):
    qif = os.path.join(DATA, "corner_pose_6.qif")
    with pytest.raises(InputError, match=r"'PLN_X' \(mapped to gamma\) matches no plane"):
        read_points(qif, parse_plane_map("alpha=PLN_TOP,beta=PLN_SIDE,gamma=PLN_X"))
    with pytest.raises(InputError, match="names a Circle feature, not a measured plane"):
        read_points(qif, parse_plane_map("alpha=PLN_TOP,beta=PLN_SIDE,gamma=HOLE1"))
    for bad, words in (("alpha=A,alpha=B", "alpha is given twice"),
                       ("alpha=A,beta=a", "label 'a' is mapped twice"),
                       ("delta=A", "'delta' is not alpha, beta or gamma"),
                       ("alpha", "is not NAME=LABEL"), ("alpha=", "no label given")):
        with pytest.raises(InputError, match=words):
            parse_plane_map(bad)


def test_two_features_mapped_to_one_plane_of_a_pose(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("pose,plane,x,y,z\n" + "".join(
        f"0,{label},{x},{y},5\n" for label in ("alpha", "PLN_A")
        for x, y in ((0, 0), (10, 0), (0, 10))))
    with pytest.raises(InputError, match="pose 0: both 'alpha' .* and 'PLN_A' are plane alpha"):
        read_points(str(path), {"PLN_A": "alpha"})
