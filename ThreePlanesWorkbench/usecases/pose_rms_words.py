"""The RMS of the six pose components in words: x, y, z in um and phi, theta, psi in
arc-minutes, named and united as ``engine.verify.verification``'s COMPONENTS and UNITS.
"""

from ThreePlanesWorkbench.engine.verify.verification import COMPONENTS, UNITS

POSITION_COMPONENTS, ANGLE_COMPONENTS = COMPONENTS[:3], COMPONENTS[3:]
POSITION_UNIT, ANGLE_UNIT = UNITS[0], UNITS[3]


def pose_rms_words(rms, position_format=".3g", angle_format=".3g", angle_unit=ANGLE_UNIT):
    """``x 1.2, y 1.1, z 0.9 um; phi 0.11, theta 0.13, psi 0.12 '``.

    ``rms``: the six RMS (um, arc-minutes) in COMPONENTS' order, or ``{component: RMS}``
    (a component missing is left out); ``angle_unit``: the angles' unit as written (a
    saved document's statistics say ``arcmin``).
    """
    values = rms if isinstance(rms, dict) else dict(zip(COMPONENTS, rms))
    position = ", ".join(f"{k} {values[k]:{position_format}}" for k in POSITION_COMPONENTS
                         if k in values)
    angles = ", ".join(f"{k} {values[k]:{angle_format}}" for k in ANGLE_COMPONENTS
                       if k in values)
    return f"{position} {POSITION_UNIT}; {angles} {angle_unit}"


def pose_rms_change_words(before, after):
    """``x 12.3 -> 1.2 um, ..., psi 0.5 -> 0.1 '``: each component's RMS before and after
    (six each, um and arc-minutes, in COMPONENTS' order)."""
    return ", ".join(f"{n} {b:.3g} -> {a:.3g} {u}" for n, u, b, a in
                     zip(COMPONENTS, UNITS, before, after))
