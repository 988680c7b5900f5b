"""A probe touch compensated to the surface: the centre less the radius along the normal,
and NIST's DCXPart session, whose points are the commanded ones or refused."""
import os
import re

import numpy as np
import pytest

from ThreePlanesWorkbench.motion.faults import CmmError
from ThreePlanesWorkbench.motion.ipp_response import parse_data, parse_response
from ThreePlanesWorkbench.motion.probe_touch import Touch, surface_point, touch_of

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
IPPDME = os.path.join(ROOT, "..", "shared", "external", "ippdme")


def test_nist_dcx_session_compensates_to_the_commanded_points_or_is_refused():
    """NIST's DCXPart session: each PtMeas the server got and the centre it reported
    (ER 3 mm). Its simulator touches at the nominal point but always reports IJK(0,0,1):
    where that is the approach, centre - ER * IJK is the commanded point; where it is
    not (the side faces), the client refuses to compensate along a wrong direction."""
    commanded, exact, refused = {}, 0, 0
    for line in open(os.path.join(IPPDME, "DCXPart_Server.log")):
        match = re.search(r" received: (\d{5}) PtMeas\((.*)\)$", line)
        if match:
            values = {v.name: v.args for v in parse_data(match.group(2))}
            commanded[match.group(1)] = (np.array([float(values[a][0]) for a in "XYZ"]),
                                         np.array([float(v) for v in values["IJK"]]))
            continue
        match = re.search(r" Sent: (\d{5} # .*)$", line)
        if match and match.group(1)[:5] in commanded:
            response = parse_response(match.group(1))
            point, ijk = commanded.pop(response.tag)
            touch = touch_of(response.data)
            assert touch.radius == 3.0
            if np.allclose(ijk / np.linalg.norm(ijk), touch.ijk):
                surface, _, _ = surface_point(touch, None, ijk)
                assert np.allclose(surface, point, atol=1e-5)
                exact += 1
            else:
                with pytest.raises(CmmError, match="not compensated"):
                    surface_point(touch, None, ijk)
                refused += 1
    assert (exact, refused) == (8, 48) and not commanded


def test_surface_point_is_the_centre_less_the_radius_along_the_normal():
    touch = Touch(np.array([1.0, 2.0, 4.5]), np.array([0.0, 0.0, 2.0]), 1.5)
    point, ijk, radius = surface_point(touch, None, [0, 0, 1])
    assert np.allclose(point, [1.0, 2.0, 3.0]) and np.allclose(ijk, [0, 0, 1]) and radius == 1.5
    # without ER, the tool's radius; without either, refused
    point, _, _ = surface_point(Touch(touch.centre, None, None), 2.0, [0, 0, 1])
    assert np.allclose(point, [1.0, 2.0, 2.5])
    with pytest.raises(CmmError, match="no effective radius"):
        surface_point(Touch(touch.centre, None, None), None, [0, 0, 1])
    # NIST's simulator reports IJK(0,0,1) for a probe along -y: not compensated blindly
    with pytest.raises(CmmError, match="90 deg from the approach"):
        surface_point(Touch(touch.centre, np.array([0.0, 0.0, 1.0]), 3.0), None, [0, -1, 0])
