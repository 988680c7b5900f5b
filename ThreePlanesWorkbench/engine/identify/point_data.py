"""The probe points of a calibration as the full method fits them: flat arrays, each point
with its pose, plane, probe offset and the file and line it was read from.
"""

from dataclasses import dataclass

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import PLANE_NAMES


@dataclass
class PointData:
    """All probe points, flattened: ``x`` (m, 3) in {m}; ``pose`` (m,) index into the
    pose list; ``plane`` (m,) 0/1/2; ``offset`` (m,) mm; bookkeeping for messages."""

    x: np.ndarray
    pose: np.ndarray
    plane: np.ndarray
    offset: np.ndarray
    pose_number: np.ndarray
    index: np.ndarray
    source: list
    line: list


def gather_points(measurements, poses):
    """:class:`PointData` of the points of ``measurements`` (a ``core.points.Measurements``)
    at the pose numbers ``poses``, in that order; ``offset`` the probe radius of
    uncompensated ball centres, else 0.

    Raises :class:`InputError` (at the plane's file and line) for a label that is not
    alpha, beta or gamma, or a plane given as a fit without its points.
    """
    row_of = {p: k for k, p in enumerate(poses)}
    xs, pose, plane, offset, number, index, source, line = [], [], [], [], [], [], [], []
    for pp in measurements.planes:
        if pp.pose not in row_of:
            continue
        label = pp.label.lower()
        if label not in PLANE_NAMES:
            raise InputError(f"pose {pp.pose}: plane label {pp.label!r} is not alpha, beta or "
                             f"gamma (map the CMM's labels with --planes)", *pp.where(0))
        n = len(pp.xyz)
        if n == 0:
            raise InputError(f"pose {pp.pose}, plane {label}: the full method needs the probe "
                             f"points, not only a fitted plane (use --method seed)",
                             *pp.where(0))
        xs.append(pp.xyz)
        pose += [row_of[pp.pose]] * n
        plane += [PLANE_NAMES.index(label)] * n
        offset += [0.0 if pp.compensated else float(pp.probe_radius)] * n
        number += [pp.pose] * n
        index += list(range(n))
        source += [pp.source] * n
        known = list((pp.lines or [])[:n])     # as pp.where(q): None past the known lines
        line += known + [None] * (n - len(known))
    return PointData(np.concatenate(xs), np.array(pose), np.array(plane), np.array(offset),
                     np.array(number), np.array(index), source, line)


__all__ = ["PointData", "gather_points"]
