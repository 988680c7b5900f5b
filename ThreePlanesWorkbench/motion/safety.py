"""Checks made before anything is sent to the controller.

- Every motor displacement is inside its track's stroke: ``RobotParameters.stroke``
  (6, 2) when the parameters carry it, else the stroke given as an option.
- Every pose is reachable: inverse kinematics has a real root on the SPEC's
  branch for each link.
- The straight joint-space path from where the robot is to where it goes
  (grbl and the GCS driver move all axes together along it) stays in the
  workspace on the same assembly branch: forward kinematics, continued along
  the path, converges at every sample and inverse kinematics of each pose
  found gives back the sampled displacements.
- The feed is capped at ``max_feed`` (mm/min).

A refused move raises :class:`MoveRefused`, an :class:`InputError` (exit status
2 on the command line) that names the pose and link.
"""

import numpy as np

from ThreePlanesWorkbench.core.units import LINKS, MAX_PLAUSIBLE_MM
from ThreePlanesWorkbench.engine.identify.model_kinematics import (model_inverse_kinematics,
                                                                   models_of)
from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.robot.kinematics import (UnreachablePoseError, forward_kinematics,
                                                          inverse_kinematics)
from ThreePlanesWorkbench.core.errors import InputError

#: Default feed cap (mm/min) when none is configured.
DEFAULT_MAX_FEED = 600.0
#: Samples of the joint-space path checked by forward kinematics (ends excluded).
PATH_SAMPLES = 8
#: IK of the FK solution must give back the sampled displacement within this (mm).
BRANCH_TOLERANCE = 1e-6


class MoveRefused(InputError):
    """A move that the safety checks refuse; nothing was sent."""




def parse_stroke(text, option="--stroke"):
    """``"LO:HI"`` or ``"LO,HI"`` (mm, every link) -> (6, 2) array; InputError when malformed.

    The one reading of ``--stroke`` (``plan``, the ``robot`` commands) and of the
    simulator's ``--limits`` (``option`` names it in the messages).
    """
    try:
        lo, hi = (float(v) for v in str(text).replace(",", ":").split(":"))
    except ValueError:
        raise InputError(f"{option} {text!r} is not LO:HI (or LO,HI) in mm, "
                         "e.g. -40:40") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and lo <= 0.0 <= hi and lo < hi):
        raise InputError(f"{option} {text!r}: LO <= 0 <= HI and LO < HI required (mm; home "
                         "is h = 0)")
    if max(-lo, hi) > MAX_PLAUSIBLE_MM:
        raise InputError(f"{option} {text!r}: a stroke beyond {MAX_PLAUSIBLE_MM:g} mm is no "
                         f"track's")
    return np.tile([lo, hi], (LINKS, 1))


class MotionLimits:
    """Stroke limits (6, 2) mm and the feed cap (mm/min)."""

    def __init__(self, stroke, max_feed=DEFAULT_MAX_FEED):
        self.stroke = np.asarray(stroke, dtype=float).reshape(LINKS, 2)
        if not max_feed > 0:
            raise InputError(f"maximum feed {max_feed!r} mm/min must be positive")
        self.max_feed = float(max_feed)

    @classmethod
    def for_params(cls, params, stroke_option=None, max_feed=DEFAULT_MAX_FEED, source=None):
        """The parameters' strokes when present, else ``stroke_option`` ("LO:HI" or (6,2))."""
        if params.stroke is not None:
            stroke = params.stroke
        elif stroke_option is not None:
            stroke = parse_stroke(stroke_option) if isinstance(stroke_option, str) \
                else stroke_option
        else:
            raise InputError("the robot parameters give no stroke limits: give them with "
                             "--stroke LO:HI (mm)", file=source)
        return cls(stroke, max_feed)

    def feed(self, requested=None):
        """The feed to command: ``requested`` (mm/min) capped at the maximum."""
        if requested is None:
            return self.max_feed
        if not requested > 0:
            raise InputError(f"feed {requested!r} mm/min must be positive")
        return min(float(requested), self.max_feed)

    def check(self, h, what="the move"):
        """Raise :class:`MoveRefused` when a displacement is outside its stroke."""
        h = np.asarray(h, dtype=float).reshape(LINKS)
        if not np.all(np.isfinite(h)):
            raise MoveRefused(f"{what}: a motor displacement is not finite: {h.tolist()}")
        lo, hi = self.stroke[:, 0], self.stroke[:, 1]
        bad = np.flatnonzero((h < lo) | (h > hi))
        if bad.size:
            details = "; ".join(f"link {i + 1}: h = {h[i]:.4f} mm outside "
                                f"[{lo[i]:g}, {hi[i]:g}]" for i in bad)
            raise MoveRefused(f"{what} refused, outside the stroke: {details}")


def displacements_for_poses(params, pose_vectors, limits, labels=None, start=None, up=None):
    """Motor displacements (n, 6) of pose vectors (n, 6) (mm, deg), all checked.

    With a drive model or compliance term in ``params``, the commands of the
    model's inverse for the poses driven in row order from where the robot
    stands: ``start`` (6,) its commanded displacements and ``up`` (6,) the
    directions of its motors' last motions (1, 0 or NaN for unknown), default
    home reached moving negative (:meth:`DriveModel.commands_for`). A pose the
    drive model cannot reach by a single move of some motor (a move shorter
    than its backlash, or a motor of unknown direction that would not move)
    is refused.

    ``labels`` name the poses in messages (default ``pose 0``, ``pose 1``...).
    Raises :class:`MoveRefused` for an unreachable pose or a stroke violation;
    its ``pose_index`` is the row of ``pose_vectors`` refused (for a caller to
    name the line of its file).
    """
    vectors = np.atleast_2d(np.asarray(pose_vectors, dtype=float))
    labels = labels or [f"pose {k}" for k in range(len(vectors))]
    T = pose_to_matrix(vectors)
    try:
        drive, compliance = models_of(params)
    except ValueError as exc:
        raise MoveRefused(f"the parameters' models cannot be used: {exc}") from None
    try:
        if drive is None and compliance is None:
            h = inverse_kinematics(params, T)
        else:
            # Calibrated drives or compliance (engine/identify/models.py): the rows
            # are driven in order from home, the drive model inverted with each move's
            # direction.
            h, consistent = model_inverse_kinematics(params, T, drive, compliance, start, up)
            for k, j in np.argwhere(~consistent)[:1]:
                refused = MoveRefused(
                    f"{labels[k]} ({_pose_text(vectors[k])}) refused: motor {j + 1} moves less "
                    f"than its backlash from where it stands (or its last direction is "
                    f"unknown), so no single move puts its carriage there by the drive model; "
                    f"approach it from farther")
                refused.pose_index = int(k)
                raise refused
    except UnreachablePoseError as exc:
        k = exc.pose_index
        refused = MoveRefused(f"{labels[k]} ({_pose_text(vectors[k])}) is unreachable: link "
                              f"{exc.link} is {exc.shortfall:.4g} mm too short")
        refused.pose_index = k
        raise refused from None
    for k in range(len(vectors)):
        try:
            limits.check(h[k], f"{labels[k]} ({_pose_text(vectors[k])})")
        except MoveRefused as refused:
            refused.pose_index = k
            raise
    return h


def check_path(params, h_from, h_to, samples=PATH_SAMPLES, what="the move"):
    """Refuse a straight joint-space move that leaves the workspace or changes branch."""
    check_paths(params, np.reshape(h_from, (1, LINKS)), np.reshape(h_to, (1, LINKS)),
                samples, [what])


def check_paths(params, h_from, h_to, samples=PATH_SAMPLES, whats=None):
    """:func:`check_path` of a sequence of moves ``h_from[m] -> h_to[m]`` (M, 6), mm.

    One batch of forward kinematics for every sample of every move, each
    started from the pose at the move's start, and one of inverse kinematics
    back; the refusal is that of the first failing move in order, at its first
    failing sample (``whats[m]`` names move m, default ``the move``); its
    ``move_index`` is m.
    """
    h_from = np.asarray(h_from, dtype=float).reshape(-1, LINKS)
    h_to = np.asarray(h_to, dtype=float).reshape(-1, LINKS)
    whats = whats or ["the move"] * len(h_from)
    moving = np.flatnonzero([not np.allclose(a, b) for a, b in zip(h_from, h_to)])
    if moving.size == 0:
        return
    start, end = h_from[moving], h_to[moving]
    T_start, info = forward_kinematics(params, start, full_output=True)
    fractions = np.linspace(0.0, 1.0, samples + 2)[1:]
    h = start[:, None, :] + fractions[None, :, None] * (end - start)[:, None, :]
    T, along = forward_kinematics(params, h, T0=T_start[:, None], full_output=True)
    back = _inverse_or_nan(params, T)
    on_branch = np.all(np.abs(back - h) < BRANCH_TOLERANCE, axis=-1)
    for k, m in enumerate(moving):
        refusal = _path_refusal(info["converged"][k], along["converged"][k], on_branch[k],
                                fractions, start[k])
        if refusal:
            refused = MoveRefused(f"{whats[m]}: {refusal}")
            refused.move_index = int(m)
            raise refused


def _path_refusal(start_converged, converged, on_branch, fractions, h_start):
    """Why one move is refused (its first failing sample), or None."""
    if not start_converged:
        return (f"the present displacements {h_start.round(4).tolist()} have no pose "
                f"(forward kinematics fails)")
    for s, sample_converged, kept in zip(fractions, converged, on_branch):
        if not sample_converged:
            return (f"the motor path passes near a singular or unreachable configuration "
                    f"at {s:.0%} of the way")
        if not kept:
            return f"the motor path leaves the assembly branch of home at {s:.0%} of the way"
    return None


def _inverse_or_nan(params, T):
    """Inverse kinematics of poses ``T (..., 4, 4)``, NaN rows for the unreachable ones."""
    try:
        return inverse_kinematics(params, T)
    except UnreachablePoseError as exc:
        reachable = ~np.any(exc.unreachable, axis=-1)
        h = np.full(T.shape[:-2] + (LINKS,), np.nan)
        h[reachable] = inverse_kinematics(params, T[reachable])
        return h


def _pose_text(vector):
    return ",".join(f"{v:g}" for v in vector)
