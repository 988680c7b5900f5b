"""The numbers every layer shares: the robot's link count, the unit factors, a size limit.

Every file and every pose vector ``(x, y, z, phi, theta, psi)`` is in millimetres
and degrees; rotation vectors and angles inside the engine are in radians, where a
function's docstring says so. Messages and reports show small errors in
micrometres and arc-minutes; names carry their unit (``*_mm``, ``*_um``,
``*_rad``, ``*_arcmin``).
"""

import math

#: The six links (tracks, motors) of the robot: link i is "link i+1" in messages and files.
LINKS = 6
MM_PER_INCH = 25.4
UM_PER_MM = 1000.0
ARCMIN_PER_DEG = 60.0
ARCMIN_PER_RAD = ARCMIN_PER_DEG * 180.0 / math.pi
#: A kilometre (mm): no robot's length, stroke or machine travel and no CMM's coordinate.
#: Beyond it a number is a unit or format mix-up, refused before any arithmetic (squares
#: of 1e154 mm overflow).
MAX_PLAUSIBLE_MM = 1e6
#: The units reports give small errors in, as (name, factor from mm) and (name, factor
#: from degrees): the form of the display units a caller passes.
REPORT_LENGTH_UNIT = ("um", UM_PER_MM)
REPORT_ANGLE_UNIT = ("arcmin", ARCMIN_PER_DEG)


def factors_from_report_units(length_unit, angle_unit):
    """(length, angle) factors taking micrometres and arc-minutes to the display units
    ``length_unit`` (name, factor from mm) and ``angle_unit`` (name, factor from degrees)."""
    return length_unit[1] / UM_PER_MM, angle_unit[1] / ARCMIN_PER_DEG
