"""``calibrate_model``'s options from what a user typed: the model's terms, the screw pitch
(mm) of the drive term, gravity's direction in the base frame {b} of the compliance term.

The Calibrate panel's fields go through :func:`calibration_model_options`; a value that cannot be
used is an ``InputError`` naming its field.
"""

import math

from ThreePlanesWorkbench.core.errors import InputError


def calibration_model_options(model, method, pitch_text, gravity_text):
    """``{"model": ..., "screw_pitch_mm": ..., "gravity": [gx, gy, gz]}`` for ``model``
    ("geometric", "drive", "compliance" or "drive,compliance") calibrated with
    ``method``; the pitch and gravity only where the model's terms need them.

    ``pitch_text``: the pitch in mm ("5", "5,0" too); ``gravity_text``: "GX,GY,GZ", any
    length but not zero. InputError for a term beyond the geometry with a method other
    than the full one, or a pitch or gravity that cannot be used.
    """
    options = {"model": model}
    if model == "geometric":
        return options
    if method != "full":
        raise InputError("the drive and compliance terms need the full method "
                         "(Method: full)")
    if "drive" in model:
        text = pitch_text.strip().replace(",", ".")
        try:
            pitch = float(text)
        except ValueError:
            pitch = float("nan")
        if not math.isfinite(pitch) or pitch <= 0:
            raise InputError(f"Pitch {text!r}: give the screw pitch in mm (a positive "
                             f"number) for the drive term")
        options["screw_pitch_mm"] = pitch
    if "compliance" in model:
        text = gravity_text.strip()
        try:
            gravity = [float(v) for v in text.split(",")]
        except ValueError:
            gravity = []
        if len(gravity) != 3 or not all(map(math.isfinite, gravity)) or not any(gravity):
            raise InputError(f"Gravity {text!r}: give gravity's direction in the base "
                             f"frame as GX,GY,GZ (the paper's set-up: 0,-1,0)")
        options["gravity"] = gravity
    return options
