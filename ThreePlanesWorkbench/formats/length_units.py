"""Length units a file declares or the user gives, as the factor that turns them into mm.

A file's declaration and the user's ``units`` option must agree
(:func:`resolve_units`): one that says inch and one that says mm is a mistake
to stop, not to guess at.
"""

import math

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.units import MM_PER_INCH

#: Length units a file may declare, as the factor that turns them into mm.
LENGTH_UNITS = {
    "mm": 1.0, "millimeter": 1.0, "millimeters": 1.0, "millimetre": 1.0,
    "millimetres": 1.0, "metric": 1.0,
    "inch": MM_PER_INCH, "inches": MM_PER_INCH, "in": MM_PER_INCH, "english": MM_PER_INCH,
    "imperial": MM_PER_INCH,
}


def unit_scale(name, file=None, line=None, element=None, known=LENGTH_UNITS):
    """The factor turning a length in unit ``name`` into mm (:class:`InputError` if unknown)."""
    key = name.strip().lower()
    if key not in known:
        raise InputError(f"unknown unit {name.strip()!r} (known: mm, inch)", file=file,
                         line=line, element=element)
    return known[key]


def resolve_units(declared, user, file=None, line=None, element=None):
    """Scale to mm from the file's declaration and the user's ``units`` option.

    ``declared`` is the file's factor (or None), ``user`` the option's unit
    name (or None). When both are given they must agree: a file that says one
    unit and a user who says another is a mistake to stop, not to guess at.
    """
    user_scale = unit_scale(user, element="units option") if user else None
    if declared is None:
        return 1.0 if user_scale is None else user_scale
    if user_scale is not None and not math.isclose(declared, user_scale):
        raise InputError(f"the file declares {_unit_name(declared)} but the units option "
                         f"says {user}", file=file, line=line, element=element)
    return declared


def _unit_name(scale):
    return "mm" if scale == 1.0 else "inch" if scale == MM_PER_INCH else f"{scale:g} mm per unit"
