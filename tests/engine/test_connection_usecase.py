"""Connecting to the robot's controller (usecases.connection): the origin as typed."""
import numpy as np
import pytest

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.usecases.connection import parse_origin


def test_an_origin_as_typed():
    assert parse_origin(None) is None
    assert parse_origin(" Here ") == "here"
    np.testing.assert_array_equal(parse_origin("1,2,3,4,5,-6.5"), [1, 2, 3, 4, 5, -6.5])
    np.testing.assert_array_equal(parse_origin([0, 0, 0, 1, 0, 0]), [0, 0, 0, 1, 0, 0])
    for bad in ("", "1,2,3", "1,2,3,4,5,x", "1,2,3,4,5,nan", "there"):
        with pytest.raises(InputError, match=r"^Origin '.*' is not six numbers X,Y,Z,A,B,C "
                                             r"\(mm, the machine position of h = 0 of each "
                                             r"link\) nor 'here'$"):
            parse_origin(bad, "Origin")
