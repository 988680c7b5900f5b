"""What a one-pose CMM file's name says: its pose number and its plane's label.

``alpha_3.txt`` is plane ``alpha`` of pose 3; ``pose_12.dmo`` is pose 12.
"""

import os
import re

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.tables import MAX_POSE

_INTEGER = re.compile(r"\d+")


def pose_from_name(path, pose=None):
    """Pose number of a one-pose file: ``pose`` if given, else the last integer of its name.

    The name is the base name without its extension (``pose_12.dmo`` -> 12).
    A number beyond :data:`~ThreePlanesWorkbench.core.tables.MAX_POSE` is an
    :class:`InputError`.
    """
    if pose is not None:
        if isinstance(pose, bool) or not isinstance(pose, int) or not 0 <= pose <= MAX_POSE:
            raise InputError(f"pose {pose!r} is not a whole number from 0 to {MAX_POSE}",
                             file=path)
        return pose
    stem = os.path.splitext(os.path.basename(path))[0]
    numbers = _INTEGER.findall(stem)
    if not numbers:
        raise InputError("no pose number in the file name (name it like pose_3"
                         f"{os.path.splitext(path)[1]}, or give the pose)", file=path)
    if len(numbers[-1].lstrip("0")) > len(str(MAX_POSE)) or int(numbers[-1]) > MAX_POSE:
        raise InputError(f"the pose number {numbers[-1]} of the file name is beyond "
                         f"{MAX_POSE} (rename the file, or give the pose)", file=path)
    return int(numbers[-1])


def label_from_name(path, pose_in_name=True):
    """Plane label of a one-plane file: its name without extension and pose number.

    ``alpha_3.txt`` -> ``alpha``; ``PLN_A-07.xyz`` -> ``PLN_A``. With
    ``pose_in_name`` False (the user gave the pose) the whole name is the label.
    """
    stem = os.path.splitext(os.path.basename(path))[0]
    if pose_in_name:
        matches = list(_INTEGER.finditer(stem))
        if matches:
            m = matches[-1]
            left, right = stem[:m.start()].rstrip("_-. "), stem[m.end():].lstrip("_-. ")
            stem = "_".join(s for s in (left, right) if s)
    return stem or os.path.basename(path)
