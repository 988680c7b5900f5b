"""A probe touch as the CMM reports it, and the surface point it is compensated to.

:func:`touch_of` reads a ``PtMeas`` data line (values by name, in any order)
into a :class:`Touch`: the probe ball's centre, the reported direction IJK and
effective radius ER when given. :func:`surface_point` compensates the centre
to the touched surface, ``centre - ER * IJK``, refusing a direction too far
from the approach. Coordinates in mm, in the CMM's frame {m}.
"""

from dataclasses import dataclass

import numpy as np

from ThreePlanesWorkbench.motion.faults import CmmError
from ThreePlanesWorkbench.motion.ipp_response import named_values


@dataclass
class Touch:
    """One PtMeas as reported: ``centre`` (3,) of the probe ball, mm {m}; ``ijk``
    the reported direction (unit, out of the material), None when not reported;
    ``radius`` the reported effective radius ER, None when not reported."""

    centre: np.ndarray
    ijk: np.ndarray
    radius: float


def _vector(args, size, what):
    if len(args) != size or not all(isinstance(a, float) for a in args):
        raise ValueError(f"{what}: expected {size} numbers, got {args!r}")
    return np.array([float(a) for a in args])


def touch_of(data):
    """The :class:`Touch` of a PtMeas data line (values by name, in any order)."""
    values = named_values(data)
    try:
        centre = np.array([float(values[a][0]) for a in "XYZ"])
        direction = _vector(values["IJK"], 3, "IJK") if "IJK" in values else None
        radius = float(values["ER"][0]) if values.get("ER") else None
    except (KeyError, IndexError, TypeError, ValueError):
        raise CmmError(f"PtMeas returned no X, Y, Z: {data!r}") from None
    return Touch(centre, direction, radius)


def surface_point(touch, fallback_radius, commanded_ijk, max_angle_deg=30.0):
    """The touched surface point ``centre - ER * IJK`` (IJK normalised, pointing out of
    the material towards the probe) and the radius used.

    The radius is the reported ER, else ``fallback_radius`` (the tool's); neither ->
    CmmError. IJK is the reported one, else the commanded; a reported direction more
    than ``max_angle_deg`` from the commanded one is refused (a wrong compensation
    would move the point by up to twice the radius)."""
    radius = touch.radius if touch.radius is not None else fallback_radius
    if radius is None:
        raise CmmError("the CMM reports no effective radius ER() and the tool's radius is "
                       "unknown (GetProp(Tool.AvrRadius()) gave none): the probe centre "
                       "cannot be compensated to the surface", kind="state")
    commanded = np.asarray(commanded_ijk, dtype=float)
    commanded = commanded / np.linalg.norm(commanded)
    ijk = commanded if touch.ijk is None else touch.ijk
    norm = np.linalg.norm(ijk)
    if not norm > 0:
        raise CmmError(f"the CMM reported the direction IJK{tuple(ijk)} of no length")
    ijk = ijk / norm
    angle = np.degrees(np.arccos(np.clip(ijk @ commanded, -1.0, 1.0)))
    if angle > max_angle_deg:
        raise CmmError(f"the CMM reported the direction IJK({', '.join(f'{v:.4f}' for v in ijk)}"
                       f") {angle:.0f} deg from the approach IJK({', '.join(f'{v:.4f}' for v in commanded)}"
                       f"): not compensated")
    return touch.centre - radius * ijk, ijk, radius
