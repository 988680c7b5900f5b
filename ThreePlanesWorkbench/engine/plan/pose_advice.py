"""Which further pose would determine the parameters best: tilts and translations tried one by one.

A calibration's poses leave some combinations of the parameters undetermined
(the rank of the identification Jacobian is short) or weakly determined (its
smallest singular values are small). This module tries simple poses a design
engineer can drive by hand, each a single motion from home: a translation
of +-``translation`` mm along X, Y or Z, or a tilt of +-``rotation`` degrees
about X, Y or Z of the base frame {b} (pose vectors of
``engine.measure.rotations.pose_to_matrix``: a turn about Z is phi, about Y theta, about X
psi). For every candidate it adds the candidate's rows to the full method's Jacobian
of the poses measured (``design_jacobian.model_jacobian``: the probe-point layout of a CMM
program, at the given parameters) and measures what the candidate adds:

- ``rank_after``: the rank of the column-scaled Jacobian with the pose added;
- ``smallest_after``: its smallest singular value (0 while the rank is short);
- ``weak_gain``: log det of the information along the weakest directions of
  the poses measured (their null space and the :data:`WEAK_DIRECTIONS`
  weakest determined ones), with the pose added, minus without it. It ranks
  the candidates while one pose cannot make the rank full (the smallest
  singular value stays 0 for every candidate then).

Candidates are ranked by rank first, then by the smallest singular value
when the rank becomes full, by ``weak_gain`` otherwise. The columns are
scaled once, by the norms of the measured and all candidate rows together,
so that every candidate is compared on the same scale. Candidates that the
robot cannot reach within its strokes are pulled back towards home
(``workspace.push_to_edge``); those that remain out of reach are left out.
"""

from dataclasses import dataclass, field

import numpy as np

from ThreePlanesWorkbench.core.units import MAX_PLAUSIBLE_MM
from ThreePlanesWorkbench.engine.identify.identifiability import RANK_RTOL
from ThreePlanesWorkbench.engine.plan import design_jacobian
from ThreePlanesWorkbench.engine.plan.workspace import (DEFAULT_ROTATION, DEFAULT_TRANSLATION,
                                                        WorkspaceLimits, check_poses, push_to_edge)

#: The weakest determined directions besides the null space that a candidate should raise.
WEAK_DIRECTIONS = 3
#: Regularisation of the weak subspace's log det, as a fraction of the largest singular
#: value: a null direction the candidate does not touch counts as this small, not as zero.
RIDGE_FRACTION = 1e-6
#: The axis of {b} each pose-vector entry moves along or turns about: x, y, z, then
#: phi about Z, theta about Y, psi about X (R = Rz(phi) Ry(theta) Rx(psi)).
AXIS_OF_COLUMN = ("X", "Y", "Z", "Z", "Y", "X")
#: The motions in the order tried: translations along X, Y, Z, tilts about X, Y, Z.
COLUMN_ORDER = (0, 1, 2, 5, 4, 3)


@dataclass
class CandidatePose:
    """One pose tried: ``pose`` (6,) mm and degrees, ``words`` saying which motion it is."""

    pose: np.ndarray
    words: str
    kind: str          # "translation" or "rotation" (a tilt about X or Y, or about Z)
    axis: str          # "X", "Y" or "Z" of the base frame
    rank_after: int
    smallest_after: float
    weak_gain: float

    def to_dict(self):
        return {"pose": [float(v) for v in self.pose], "words": self.words, "kind": self.kind,
                "axis": self.axis, "rank_after": int(self.rank_after),
                "smallest_after": float(self.smallest_after),
                "weak_gain": float(self.weak_gain)}


@dataclass
class PoseAdvice:
    """The candidates, best first, and the figures of the poses measured they are added to."""

    unknowns: int
    rank_before: int
    smallest_before: float
    largest_before: float
    candidates: list = field(default_factory=list)

    @property
    def best(self):
        return self.candidates[0] if self.candidates else None

    def to_dict(self):
        return {"unknowns": self.unknowns, "rank_before": self.rank_before,
                "smallest_before": self.smallest_before, "largest_before": self.largest_before,
                "candidates": [c.to_dict() for c in self.candidates]}


def single_motion_poses(translation=DEFAULT_TRANSLATION, rotation=DEFAULT_ROTATION):
    """The twelve single motions from home: ``(poses (12, 6), words, kinds, axes)``."""
    poses, words, kinds, axes = [], [], [], []
    for column in COLUMN_ORDER:
        for sign in (1.0, -1.0):
            pose = np.zeros(6)
            turn = column >= 3
            pose[column] = sign * (rotation if turn else translation)
            axis = AXIS_OF_COLUMN[column]
            poses.append(pose)
            kinds.append("rotation" if turn else "translation")
            axes.append(axis)
            words.append(_words(pose, column, axis, turn))
    return np.array(poses), words, kinds, axes


def _words(pose, column, axis, turn):
    value = pose[column]
    if turn:
        return f"{'rotation' if axis == 'Z' else 'tilt'} about {axis} by {value:+.3g} deg"
    return f"translation along {axis} by {value:+.3g} mm"


def advise_poses(params, h, translation=DEFAULT_TRANSLATION, rotation=DEFAULT_ROTATION,
                 points_per_plane=4):
    """:class:`PoseAdvice` for the poses measured at motor displacements ``h`` (K, 6) mm.

    ``params`` (RobotParameters) are where the Jacobian is taken (the identified
    ones; close enough to the truth for what the poses determine) and whose
    strokes bound the candidates.
    """
    h = np.atleast_2d(np.asarray(h, dtype=float))
    poses, words, kinds, axes = single_motion_poses(translation, rotation)
    # Parameters without a stroke limit get a stroke no robot has: reachability alone bounds.
    stroke = params.stroke if params.stroke is not None else np.tile(
        [-MAX_PLAUSIBLE_MM, MAX_PLAUSIBLE_MM], (6, 1))
    limits = WorkspaceLimits(translation=max(translation, 0.0), rotation=max(rotation, 0.0),
                             stroke=stroke)
    reached = _reachable(params, poses, limits)
    measured, _, _ = design_jacobian.model_jacobian(params, h, points_per_plane)
    measured = measured.reshape(-1, measured.shape[-1])
    n = measured.shape[1]
    kept = [k for k in range(len(poses)) if reached[k] is not None]
    tried = np.array([reached[k] for k in kept]).reshape(-1, 6)
    blocks = np.zeros((0, 0, n))
    if len(tried):
        hc = check_poses(params, tried, limits).h
        blocks, _, _ = design_jacobian.model_jacobian(params, hc, points_per_plane)
    # One column scale for all: the measured rows and every candidate's.
    scale = np.sqrt(np.sum(measured ** 2, axis=0) + np.sum(blocks ** 2, axis=(0, 1)))
    scale[scale == 0] = 1.0
    A0 = measured / scale
    _, s, Vt = np.linalg.svd(A0, full_matrices=True)
    s = np.concatenate([s, np.zeros(n - len(s))])
    cut = RANK_RTOL * s[0]
    rank = int(np.count_nonzero(s > cut))
    weak = Vt[max(rank - WEAK_DIRECTIONS, 0):].T   # (n, d): weakest determined, then null
    ridge = (RIDGE_FRACTION * s[0]) ** 2
    base = A0 @ weak
    base_logdet = _logdet(base.T @ base + ridge * np.eye(weak.shape[1]))
    candidates = []
    for index, k in enumerate(kept):
        Ak = blocks[index] / scale
        sk = np.linalg.svd(np.vstack([A0, Ak]), compute_uv=False)
        sk = np.concatenate([sk, np.zeros(n - len(sk))])
        rank_after = int(np.count_nonzero(sk > cut))
        added = Ak @ weak
        gain = _logdet(base.T @ base + added.T @ added + ridge * np.eye(weak.shape[1])) \
            - base_logdet
        pose = reached[k]
        column = int(np.argmax(np.abs(pose)))
        text = words[k] if np.allclose(pose, poses[k]) else _words(
            pose, column, axes[k], kinds[k] == "rotation")
        candidates.append(CandidatePose(pose=pose, words=text, kind=kinds[k], axis=axes[k],
                                        rank_after=rank_after,
                                        smallest_after=float(sk[-1]) if rank_after == n else 0.0,
                                        weak_gain=float(gain)))
    candidates.sort(key=lambda c: (-c.rank_after, -c.smallest_after, -c.weak_gain))
    return PoseAdvice(unknowns=n, rank_before=rank,
                      smallest_before=float(s[-1]) if rank == n else 0.0,
                      largest_before=float(s[0]), candidates=candidates)


def _reachable(params, poses, limits):
    """Each pose as given when the robot reaches it, else pulled towards home to where it
    does (None when not even that)."""
    out = []
    ok = check_poses(params, poses, limits).ok
    for pose, good in zip(poses, ok):
        if good:
            out.append(pose)
            continue
        pulled = push_to_edge(params, pose[None, :], limits)
        out.append(pulled[0] if len(pulled) else None)
    return out


def _logdet(M):
    sign, value = np.linalg.slogdet(M)
    return float(value) if sign > 0 else float("-inf")


__all__ = ["PoseAdvice", "CandidatePose", "advise_poses", "single_motion_poses",
           "WEAK_DIRECTIONS"]
