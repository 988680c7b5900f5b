"""Where the planner may put poses: workspace limits, poses checked against them, candidates.

Workspace limits (:class:`WorkspaceLimits`)
    Every coordinate of the pose vector within +-translation (x, y, z, mm)
    and +-rotation (phi, theta, psi, degrees); reachable (inverse kinematics
    of the nominal has a real root for every link); every motor displacement
    within its stroke; and a minimum distance from singular configurations:
    the condition number of the scaled inverse Jacobian dh/d(dt, w L)
    (:func:`kinematics.jacobian_condition`) at most ``max_condition``. That
    one number covers both kinds of singularity of this robot: a link
    perpendicular to its track (a row of dh/dx blows up) and a platform that
    gains a free motion (dh/dx loses rank).

Candidates (:func:`candidate_poses`)
    Random poses within the limits, a quarter uniform in the box and three
    quarters on its faces, edges and corners (each coordinate at its limit
    with probability 0.7), pulled back along their ray from home to the edge
    of the feasible workspace where the strokes or the singularity margin
    forbid them. D-optimal designs live on the boundary, and uniform samples
    in a 6-D box rarely reach it. :func:`random_feasible_poses` are the
    uniform ones alone: a random plan, or poses of use within the limits.
"""

from dataclasses import dataclass

import numpy as np

from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.robot import kinematics
from ThreePlanesWorkbench.core.errors import InputError

#: Default limits: the workspace benchmarks/bench_calibration.py plans in.
DEFAULT_TRANSLATION = 8.0   # mm
DEFAULT_ROTATION = 4.0      # degrees
#: Default singularity margin: at most this condition number of the scaled
#: inverse Jacobian (the default robot has 1.57 at home, about 2 at the
#: corners of +-8 mm/+-4 deg, and it rises steeply near singularities).
DEFAULT_MAX_CONDITION = 10.0
DEFAULT_CANDIDATES = 2000
#: Candidates on the box's faces: each coordinate at its limit with this probability.
#: On the default robot a plan from such candidates predicts ~20 % lower pose errors
#: than one from uniform and ray-pushed candidates (0.5-0.95 give the same).
CORNER_PROBABILITY = 0.7
#: Bisection steps when pushing a candidate to the workspace edge (2^-12 of the ray).
_EDGE_STEPS = 12


@dataclass
class WorkspaceLimits:
    """Where the planner may put poses.

    ``translation`` mm and ``rotation`` degrees bound each coordinate of the
    pose vector (x, y, z and phi, theta, psi); ``stroke`` (6, 2) [h_min,
    h_max] mm per motor; ``max_condition`` bounds
    :func:`kinematics.jacobian_condition`.
    """

    translation: float = DEFAULT_TRANSLATION
    rotation: float = DEFAULT_ROTATION
    stroke: np.ndarray = None
    max_condition: float = DEFAULT_MAX_CONDITION

    def __post_init__(self):
        if not (np.isfinite(self.translation) and self.translation >= 0):
            raise InputError(f"translation limit {self.translation:g} mm must be >= 0")
        if not (np.isfinite(self.rotation) and 0 <= self.rotation < 90):
            raise InputError(f"rotation limit {self.rotation:g} deg must be in [0, 90)")
        if not self.max_condition >= 1:
            raise InputError(f"maximum condition number {self.max_condition:g} must be >= 1")
        if self.stroke is None:
            raise InputError("no stroke limits: the nominal has no 'stroke' and none was given")
        self.stroke = np.broadcast_to(np.asarray(self.stroke, dtype=float), (6, 2)).copy()
        for i, (lo, hi) in enumerate(self.stroke):
            if not (np.isfinite(lo) and np.isfinite(hi) and lo <= 0.0 <= hi):
                raise InputError(f"link {i + 1}: stroke [{lo:g}, {hi:g}] mm must be finite "
                                 f"and contain the home displacement 0")
        if self.translation == 0 and self.rotation == 0:
            raise InputError("translation and rotation limits are both 0: home is the only pose")

    @property
    def box(self):
        """Half-widths (6,) of the pose-vector box (mm, mm, mm, deg, deg, deg)."""
        return np.array([self.translation] * 3 + [self.rotation] * 3)


@dataclass
class PoseCheck:
    """Outcome of :func:`check_poses` for n poses (arrays of length n)."""

    h: np.ndarray            # (n, 6) motor displacements (NaN where unreachable), mm
    reachable: np.ndarray    # (n,) bool
    in_stroke: np.ndarray    # (n,) bool
    in_box: np.ndarray       # (n,) bool
    condition: np.ndarray    # (n,) scaled Jacobian condition (inf where unreachable)
    ok: np.ndarray           # (n,) bool: all of the above within the limits


def check_poses(params, poses, limits):
    """Check pose vectors ``(n, 6)`` (mm, deg) against ``limits`` for the robot ``params``."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    n = len(poses)
    T = pose_to_matrix(poses)
    h = np.full((n, 6), np.nan)
    reachable = np.ones(n, dtype=bool)
    try:
        h[:] = kinematics.inverse_kinematics(params, T)
    except kinematics.UnreachablePoseError as exc:
        reachable = ~np.any(exc.unreachable.reshape(n, 6), axis=1)
        if np.any(reachable):
            h[reachable] = kinematics.inverse_kinematics(params, T[reachable])
    in_stroke = np.zeros(n, dtype=bool)
    in_stroke[reachable] = np.all((h[reachable] >= limits.stroke[:, 0])
                                  & (h[reachable] <= limits.stroke[:, 1]), axis=1)
    condition = np.full(n, np.inf)
    if np.any(reachable):
        condition[reachable] = kinematics.jacobian_condition(params, T[reachable], h[reachable])
    # A tiny tolerance so that poses exactly on the box edge (pushed there) count as inside.
    in_box = np.all(np.abs(poses) <= limits.box * (1 + 1e-12) + 1e-12, axis=1)
    ok = reachable & in_stroke & in_box & (condition <= limits.max_condition)
    return PoseCheck(h, reachable, in_stroke, in_box, condition, ok)


def sample_poses(rng, count, limits):
    """``count`` pose vectors uniform in the box of ``limits`` (not checked otherwise)."""
    return rng.uniform(-1.0, 1.0, (count, 6)) * limits.box


def random_feasible_poses(params, limits, count, rng, max_rounds=50):
    """``(poses (count, 6), h (count, 6))``: uniform in the box, kept where feasible.

    This is the "random plan within the same limits". Raises
    :class:`InputError` when the limits leave (almost) no feasible pose.
    """
    poses, hs, drawn = [], [], 0
    have = 0
    for _ in range(max_rounds):
        batch = sample_poses(rng, max(2 * (count - have), 64), limits)
        drawn += len(batch)
        check = check_poses(params, batch, limits)
        poses.append(batch[check.ok])
        hs.append(check.h[check.ok])
        have += int(np.count_nonzero(check.ok))
        if have >= count:
            return np.concatenate(poses)[:count], np.concatenate(hs)[:count]
    raise InputError(f"only {have} of {drawn} random poses within +-{limits.translation:g} mm, "
                     f"+-{limits.rotation:g} deg are reachable within the strokes and the "
                     f"singularity margin (condition <= {limits.max_condition:g}); "
                     f"widen the strokes or narrow the limits")


def push_to_edge(params, poses, limits):
    """Scale each pose vector along its ray from home to the edge of the feasible workspace.

    Poses feasible as given are first stretched to the box surface (the
    largest coordinate at its limit); where that is not feasible, the
    largest feasible scale is found by bisection between home (scale 0,
    always feasible within sane limits) and the stretched pose. Returns the
    feasible poses found (home itself is dropped).
    """
    poses = np.asarray(poses, dtype=float)
    reach = np.max(np.abs(poses) / np.where(limits.box > 0, limits.box, np.inf), axis=1)
    poses = poses[reach > 0] / reach[reach > 0, None]   # on the box surface
    lo = np.zeros(len(poses))
    hi = np.ones(len(poses))
    ok_full = check_poses(params, poses, limits).ok
    lo[ok_full] = 1.0
    todo = ~ok_full
    for _ in range(_EDGE_STEPS):
        if not np.any(todo):
            break
        mid = 0.5 * (lo[todo] + hi[todo])
        ok = check_poses(params, poses[todo] * mid[:, None], limits).ok
        idx = np.flatnonzero(todo)
        lo[idx[ok]] = mid[ok]
        hi[idx[~ok]] = mid[~ok]
    scaled = poses * lo[:, None]
    keep = lo > 0
    return scaled[keep]


def corner_biased_poses(rng, count, limits, at_limit=CORNER_PROBABILITY):
    """``count`` pose vectors whose coordinates are each at +-limit with probability
    ``at_limit`` and uniform within the limits otherwise (corners, edges, faces of the box)."""
    poses = sample_poses(rng, count, limits)
    on_face = rng.random(poses.shape) < at_limit
    poses[on_face] = np.sign(poses[on_face]) * np.broadcast_to(limits.box, poses.shape)[on_face]
    return poses


def candidate_poses(params, limits, count=DEFAULT_CANDIDATES, rng=None):
    """``(poses (N, 6), h (N, 6))``: feasible candidate poses, about ``count`` of them.

    A quarter uniform within the limits; three quarters
    :func:`corner_biased_poses` pushed back to the edge of the feasible
    workspace where they are not feasible (:func:`push_to_edge`). All are
    checked by :func:`check_poses`.
    """
    rng = np.random.default_rng() if rng is None else rng
    uniform = count // 4
    interior, _ = random_feasible_poses(params, limits, uniform, rng)
    edge = push_to_edge(params, corner_biased_poses(rng, count - uniform, limits), limits)
    poses = np.concatenate([interior, edge])
    check = check_poses(params, poses, limits)
    return poses[check.ok], check.h[check.ok]
