"""What a calibration's poses lack, in words: how many more poses at least, and why.

Read from a calibration's identifiability figures (``CalibrationResult.identifiability``):
the paper's per-link method gains one equation per link and pose, the full method at
most ``EQUATIONS_PER_POSE`` (``engine.identify.identifiability.more_poses_needed``).
"""

from ThreePlanesWorkbench.engine.identify.identifiability import (EQUATIONS_PER_POSE,
                                                                  more_poses_needed)


def more_poses_text(data):
    """What the poses lack, in words ("" when they determine every unknown): how many more
    poses at least (``engine.identify.identifiability.more_poses_needed``)."""
    if not data:
        return ""
    if "per_link" in data:  # the paper's method: each pose adds one equation per link
        needed = max((link["free_parameters"] - link["rank"] for link in data["per_link"]),
                     default=0)
        adds = "one equation per link"
    elif data.get("rank") is not None and data.get("unknowns") is not None:
        needed = more_poses_needed(data["rank"], data["unknowns"])
        adds = f"at most {EQUATIONS_PER_POSE} equations"
    else:
        return ""
    if needed <= 0:
        return ""
    poses = "1 more pose is" if needed == 1 else f"{needed} more poses are"
    return (f"At least {poses} needed (each pose adds {adds}), moving the links differently "
            f"from the poses measured (Drive the robot: Plan poses).")
