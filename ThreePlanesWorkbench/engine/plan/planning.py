"""Pose planning: choose the K measurement poses that make the calibration most accurate.

Which poses are measured decides how well the full method (probe points of
the three planes, all fitted at once; :mod:`identify.full`) can
separate the 60 geometric parameters. This module picks them.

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

Criterion of the start: D-optimality (D_s when nuisance unknowns are given)
    Maximise log det of the information matrix M = sum_k J_k^T J_k of the
    full method's whitened identification Jacobian over the chosen poses
    (J_k: the rows of pose k's probe points). Why D and not the observability
    index or E/A-optimality:

    - det M is invariant to the units and the scaling of the unknowns (mm for
      joint positions, unit-free track directions, rad for the CMM frame):
      rescaling a parameter multiplies det M by a constant, so the chosen
      design does not depend on an arbitrary column scaling. The minimum
      singular value (observability index O3), the condition number (O2)
      and trace criteria (A) all do.
    - It is the volume of the parameters' confidence ellipsoid, so it
      targets the whole covariance that is later propagated to the pose
      error, not one direction of it.
    - Adding or removing one pose changes log det by log det(I + A W A^T)
      (matrix determinant lemma, A the pose's block, W = M^-1): an exchange
      step scores every candidate with one batched product, which is what
      makes the exchange algorithm cheap. The observability index O1
      (geometric mean of the singular values over sqrt(rows)) is
      det(M)^(1/2n) / sqrt(rows) for a fixed column scaling, so at fixed K
      D-optimality is also O1-optimality.

    The CMM frame mTb and the planes' geometry in {p} are unknowns of the
    full method too but not of the robot: with ``interest`` given the
    criterion is D_s, log det M - log det M_nn (the information on the
    robot's parameters once the nuisance ones are estimated), whose gains
    use the lemma twice.

Criterion of the plan: I-optimality, started from the D_s design (default)
    What the calibration is for, and what the benchmark measures, is the
    pose error after calibration at poses the robot will be sent to. The
    I-optimal design minimises exactly its first-order prediction: tr(A
    M^-1) with A = sum_j G_j^T G_j over :data:`WEIGHT_POSES` random poses
    within the limits (``G_j`` the pose sensitivity of :func:`pose_sensitivity`
    per unknown; position and orientation weighed equally at the D_s
    design, :func:`pose_error_weight`). D_s spends information on every
    parameter combination alike, including ones the poses of use hardly see.
    The exchange (:func:`i_optimal_exchange`) starts from the D_s-optimal
    design: I needs a design with finite variances, and the D_s design is a
    good one. A single added pose changes tr(A M^-1) by a Woodbury term, so
    the exchange is as cheap as D's (about twice the planning time in all).
    Like D, I does not depend on the units or scaling of the unknowns (A
    transforms with them); unlike D it needs a choice of poses of use, the
    uniform ones within the limits that the benchmark holds out too.

    Chosen by ``benchmarks/bench_planning.py`` (5 twins, 50 held-out poses
    x 4 measurements of each plan, the twin's default spread probe pattern,
    both criteria from the same candidates): mean post-calibration RMS
    error, position um / orientation arc-min, I against D_s (random):
    K=10 1.05/0.102 against 1.26/0.106 (8.46/0.572); K=20 0.36/0.044
    against 0.37/0.043 (1.14/0.119); K=40 0.23/0.026 against 0.25/0.029
    (0.56/0.062). I is 17 % better in position at K=10, where it makes 10
    planned poses as good as 20 random ones (D_s: 10 % worse), and the same
    at K=20 and 40 (within the benchmark's noise); it costs 2.5-8 s of CPU
    for K=10-40 against 1-4 s. With uniformly random probe points
    (``--layout random``; measured when the design still assumed points on a
    circle) the same holds: K=10 1.85/0.160 against
    2.42/0.182, K=20 0.48/0.060 against 0.46/0.056, K=40 0.29/0.035
    against 0.31/0.035; but there 10 planned poses do not reach 20 random
    ones (1.37/0.147).

Algorithm (:func:`d_optimal_exchange`)
    Candidates: random poses within the limits, a quarter uniform in the box
    and three quarters on its faces, edges and corners (each coordinate at
    its limit with probability 0.7), pulled back along their ray from home
    to the edge of the feasible workspace where the strokes or the
    singularity margin forbid them. D-optimal designs live on the boundary,
    and uniform samples in a 6-D box rarely reach it. Home is always the first pose and stays in the
    design. A greedy start adds the best candidate one at a time; then a
    Fedorov-like exchange replaces, pose by pose, the design point by the
    candidate that increases the criterion most, until a pass improves
    nothing. Each candidate is used at most once (no repeated poses). The
    I-optimal exchange makes the same passes from the D_s design.

Prediction (:func:`predicted_pose_error`)
    The parameters' covariance sigma^2 M^-1 (the full method's estimator at
    the nominal, sigma^2 = 1 in whitened units) propagated to held-out poses
    by the pose sensitivity at fixed motor displacements: a pose commanded
    with the identified parameters misses by G (p_hat - p) to first order.
    The RMS over held-out poses of the position (mm) and of the orientation
    (rad, the small rotation vector; for these small errors it matches the
    RPY differences of :mod:`verification`) error is what the plan is
    predicted to achieve; the same for random plans in the same limits is
    the comparison.

    The probe points are laid out as :func:`design.design_points`
    does (a CMM program's spread pattern near the patch's corners): how well
    the prediction matches a measurement depends on how spread the real
    points are. On the twin's spread pattern the plans measure what is
    predicted (K=10: 1.05 um measured, 1.10 predicted; K=20 0.36 and 0.37;
    K=40 0.23 and 0.25); with uniformly random points (the twin's
    ``layout="random"``) it measures 1.4-1.5x the prediction, because with
    4 points per plane the information M varies from layout to layout and
    E[M^-1] > E[M]^-1 (for the D_s design at K=10, a Monte Carlo over
    random layouts predicted 2.15 um, measured 2.05-2.15 um). Neither is
    nonlinearity: the prediction at the twin's truth equals that at the
    nominal, and the errors have no bias.
"""

from dataclasses import dataclass

import numpy as np

from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.plan.design import full_method_jacobian
from ThreePlanesWorkbench.engine.robot import kinematics
from ThreePlanesWorkbench.core.errors import InputError

#: Default limits: the workspace the calibration benchmark of issue 4 uses.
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


# -- the exchange algorithm ----------------------------------------------------------


def _block_gains(blocks, W):
    """log det(I + A W A^T) for every block A (N, m, n); W (n, n) symmetric."""
    N, m, n = blocks.shape
    AW = (blocks.reshape(N * m, n) @ W).reshape(N, m, n)
    S = np.einsum("kin,kjn->kij", AW, blocks)
    S[:, np.arange(m), np.arange(m)] += 1.0
    sign, logdet = np.linalg.slogdet(S)
    return np.where(sign > 0, logdet, -np.inf)


def _block_trace_gains(blocks, W, A):
    """tr(A W) - tr(A W') for every block B (N, m, n), W' = (M + B^T B)^-1, W = M^-1.

    By the Woodbury identity W' = W - W B^T S^-1 B W with S = I + B W B^T, so
    the decrease is tr(S^-1 (B W) A (B W)^T): one batched (m, m) solve per block.
    """
    N, m, n = blocks.shape
    BW = (blocks.reshape(N * m, n) @ W).reshape(N, m, n)
    S = np.einsum("kin,kjn->kij", BW, blocks)
    S[:, np.arange(m), np.arange(m)] += 1.0
    Q = np.einsum("kin,kjn->kij", (BW.reshape(N * m, n) @ A).reshape(N, m, n), BW)
    return np.einsum("kii->k", np.linalg.solve(S, Q))


@dataclass
class Design:
    """A design chosen among candidates: ``indices`` into the candidate blocks."""

    indices: np.ndarray     # (K,) int, the chosen candidates in the order chosen
    criterion: float        # log det M (or D_s) with the ridge, see d_optimal_exchange;
                            # -tr(A M^-1) for i_optimal_exchange
    passes: int             # exchange passes run
    exchanges: int          # design points replaced in all


class _Criterion:
    """log det of the (ridged) information matrix, or D_s = log det M - log det M_nn."""

    def __init__(self, blocks, fixed, interest, ridge):
        self.blocks = blocks
        n = blocks.shape[2]
        self.M0 = ridge * np.eye(n)
        if fixed is not None and len(fixed):
            self.M0 = self.M0 + np.einsum("kin,kim->nm", fixed, fixed)
        self.nuisance = None
        if interest is not None:
            mask = np.zeros(n, dtype=bool)
            mask[np.asarray(interest)] = True
            if not np.all(mask):
                self.nuisance = np.flatnonzero(~mask)

    def information(self, indices):
        A = self.blocks[np.asarray(indices, dtype=int)]
        return self.M0 + np.einsum("kin,kim->nm", A, A)

    def value(self, M):
        v = np.linalg.slogdet(M)[1]
        if self.nuisance is not None:
            v -= np.linalg.slogdet(M[np.ix_(self.nuisance, self.nuisance)])[1]
        return v

    def gains(self, M, candidates):
        """Criterion increase of adding each candidate (index array) to the design of M."""
        A = self.blocks[candidates]
        gain = _block_gains(A, np.linalg.inv(M))
        if self.nuisance is not None:
            nn = self.nuisance
            gain = gain - _block_gains(A[:, :, nn], np.linalg.inv(M[np.ix_(nn, nn)]))
        return gain


class _ICriterion:
    """-tr(A M^-1): minus the weighted average variance A of the predicted pose errors."""

    def __init__(self, blocks, fixed, weight, ridge):
        self.blocks = blocks
        self.M0 = ridge * np.eye(blocks.shape[2])
        if fixed is not None and len(fixed):
            self.M0 = self.M0 + np.einsum("kin,kim->nm", fixed, fixed)
        self.A = weight

    def information(self, indices):
        A = self.blocks[np.asarray(indices, dtype=int)]
        return self.M0 + np.einsum("kin,kim->nm", A, A)

    def value(self, M):
        return -float(np.trace(self.A @ np.linalg.inv(M)))

    def gains(self, M, candidates):
        return _block_trace_gains(self.blocks[candidates], np.linalg.inv(M), self.A)


def _exchange(crit, blocks, chosen, free, max_passes, tol):
    """Fedorov-like passes over the design points ``chosen`` (list, changed in place)."""
    M = crit.information(chosen)
    value = crit.value(M)
    passes = exchanges = 0
    for passes in range(1, max_passes + 1):
        start = value
        for slot in range(len(chosen)):
            out = chosen[slot]
            M_out = M - blocks[out].T @ blocks[out]
            cand = np.append(np.flatnonzero(free), out)
            gains = crit.gains(M_out, cand)
            best = int(np.argmax(gains))
            if cand[best] != out and gains[best] > gains[-1] + tol(value):
                chosen[slot] = cand[best]
                free[out], free[cand[best]] = True, False
                # Recomputed rather than updated, so rounding cannot drift.
                M = crit.information(chosen)
                value = crit.value(M)
                exchanges += 1
        if value - start <= tol(value):
            break
    return passes, exchanges


def _column_scale(blocks):
    scale = np.sqrt(np.mean(np.sum(blocks ** 2, axis=1), axis=0))
    scale[scale == 0] = 1.0
    return scale


def d_optimal_exchange(blocks, count, fixed=None, interest=None, max_passes=20,
                       ridge=1e-9, tol=1e-9):
    """Choose ``count`` of the candidate blocks (N, m, n) maximising log det M.

    ``blocks[c]`` is candidate c's whitened Jacobian (m rows, n unknowns);
    ``fixed`` (F, m, n) are blocks always in the design (home); ``interest``
    (indices of unknowns) switches to D_s optimality for those unknowns.

    The columns are scaled to unit RMS over the candidates first (D is
    invariant to that, the ridge is not), then ``ridge`` (relative to that
    unit scale) keeps M invertible while the design is still too small to
    determine every unknown, and leaves directions that no candidate
    determines (gauge freedoms) as a constant. Greedy start, then exchange
    passes until one improves the criterion by less than ``tol`` or
    ``max_passes`` is reached. Returns a :class:`Design`.
    """
    blocks = np.asarray(blocks, dtype=float)
    N, m, n = blocks.shape
    if not 0 < count <= N:
        raise ValueError(f"cannot choose {count} of {N} candidates")
    scale = _column_scale(blocks)
    blocks = blocks / scale
    fixed = None if fixed is None else np.asarray(fixed, dtype=float).reshape(-1, m, n) / scale
    crit = _Criterion(blocks, fixed, interest, ridge)

    chosen = []
    free = np.ones(N, dtype=bool)
    M = crit.M0.copy()
    for _ in range(count):
        cand = np.flatnonzero(free)
        best = cand[int(np.argmax(crit.gains(M, cand)))]
        chosen.append(best)
        free[best] = False
        M += blocks[best].T @ blocks[best]

    passes, exchanges = _exchange(crit, blocks, chosen, free, max_passes, lambda v: tol)
    return Design(np.array(chosen, dtype=int), float(crit.value(crit.information(chosen))),
                  passes, exchanges)


def i_optimal_exchange(blocks, start, weight, fixed=None, max_passes=20, ridge=1e-9,
                       rtol=1e-9):
    """Exchange the design ``start`` (indices into blocks (N, m, n)) to minimise tr(A M^-1).

    ``weight`` A (n, n) is symmetric positive semi-definite: with A = sum_j
    G_j^T G_j over representative poses, tr(A M^-1) is the summed predicted
    variance of their pose errors (I-optimality). A design that determines
    every unknown A sees is needed to start from (the D_s design); its size
    is kept. Passes stop when one improves the criterion by less than
    ``rtol`` relative. Columns are scaled as in :func:`d_optimal_exchange`
    (I is invariant to that, the ridge is not). Returns a :class:`Design`.
    """
    blocks = np.asarray(blocks, dtype=float)
    N, m, n = blocks.shape
    chosen = [int(i) for i in start]
    if not 0 < len(chosen) <= N or len(set(chosen)) != len(chosen):
        raise ValueError(f"a start of {len(chosen)} distinct indices of {N} candidates is needed")
    scale = _column_scale(blocks)
    blocks = blocks / scale
    fixed = None if fixed is None else np.asarray(fixed, dtype=float).reshape(-1, m, n) / scale
    crit = _ICriterion(blocks, fixed, np.asarray(weight, dtype=float) / np.outer(scale, scale),
                       ridge)
    free = np.ones(N, dtype=bool)
    free[chosen] = False
    passes, exchanges = _exchange(crit, blocks, chosen, free, max_passes,
                                  lambda v: rtol * abs(v))
    return Design(np.array(chosen, dtype=int), crit.value(crit.information(chosen)),
                  passes, exchanges)


# -- prediction --------------------------------------------------------------------


def pseudo_inverse_covariance(M, rtol=1e-10):
    """Covariance M^+ restricted to the directions M determines (column-scaled eigen cut).

    Directions whose (scaled) eigenvalue is below ``rtol`` times the largest
    carry no information; they are gauge freedoms when the pose sensitivity
    is blind to them too, and are left out rather than blown up.
    Returns ``(C (n, n), rank)``.
    """
    M = np.asarray(M, dtype=float)
    d = np.sqrt(np.diag(M))
    d[d == 0] = 1.0
    S = M / np.outer(d, d)
    w, V = np.linalg.eigh(S)
    keep = w > rtol * w[-1]
    C = (V[:, keep] / w[keep]) @ V[:, keep].T
    return C / np.outer(d, d), int(np.count_nonzero(keep))


@dataclass
class PoseErrorPrediction:
    """Predicted RMS pose error over held-out poses (first-order, from the covariance)."""

    position_rms_mm: float      # mm, sqrt(mean over poses of E|dt|^2 / 3), per axis
    orientation_rms_rad: float  # rad, sqrt(mean over poses of E|w|^2 / 3), per axis
    per_axis: np.ndarray     # (6,) RMS of dt_x, dt_y, dt_z (mm) and w_x, w_y, w_z (rad)


def predicted_pose_error(covariance, sensitivities):
    """Propagate a parameter covariance (n, n) through pose sensitivities (J, 6, n).

    ``sensitivities[j]`` is d(twist)/d(parameters) of held-out pose j at
    fixed motor displacements: rows dt (mm) then w (rad), the twist
    convention of :mod:`kinematics`.
    """
    G = np.asarray(sensitivities, dtype=float)
    var = np.einsum("jan,nm,jam->ja", G, covariance, G)   # diag(G C G^T) per pose
    per_axis = np.sqrt(np.mean(np.maximum(var, 0.0), axis=0))
    return PoseErrorPrediction(float(np.sqrt(np.mean(per_axis[:3] ** 2))),
                               float(np.sqrt(np.mean(per_axis[3:] ** 2))), per_axis)


def pose_sensitivity(params, T, h):
    """d(twist)/d(60 parameters) (..., 6, 60) of the pose reached at fixed displacements h.

    Implicit differentiation of the link closure r(p, T, h) = 0 at fixed h:
    Jx d(twist) + (dr/dp) dp = 0, with Jx = -diag(jh) (dh/dx) and jh = dr/dh
    = -e.u (e the unit link direction), so d(twist)/dp = (dx/dh) diag(1/jh)
    (dr/dp). Rows dt (mm) then w (rad) (the twist of :mod:`kinematics`);
    columns the parameter vector of :meth:`RobotParameters.to_vector`.
    """
    T = np.asarray(T, dtype=float)
    h = np.asarray(h, dtype=float)
    v = kinematics.link_vectors(params, T, h)
    e = v / np.linalg.norm(v, axis=-1)[..., None]
    jh = -np.einsum("...ij,ij->...i", e, params.u)
    dr_dp = kinematics.link_parameter_derivatives(params, T, h)        # (..., 6, 10)
    blocks = kinematics.kinematic_jacobian(params, T, h) / jh[..., None, :]  # (..., 6, 6)
    # Link i's residual depends on link i's ten parameters only: column block i.
    G = blocks[..., :, :, None] * dr_dp[..., None, :, :]               # (..., 6, 6, 10)
    return G.reshape(T.shape[:-2] + (6, 60))


# -- the planner -------------------------------------------------------------------


@dataclass
class Plan:
    """A planned set of poses and what it is predicted to achieve."""

    poses: np.ndarray              # (K, 6) pose vectors, home (zeros) first; mm, degrees
    h: np.ndarray                  # (K, 6) nominal motor displacements, mm
    design: Design                 # the exchange's outcome (indices into the candidates)
    criterion: str                 # "I" or "D" (see plan_poses)
    rank: int                      # combinations of unknowns the plan determines
    identifiable: int              # ... and all candidates together
    unknowns: int                  # unknowns of the full method
    predicted: PoseErrorPrediction         # this plan, on the held-out poses
    random_predicted: list         # PoseErrorPrediction of each random plan
    candidates: int                # feasible candidates the plan was chosen from
    held_out: int                  # held-out poses of the prediction
    limits: WorkspaceLimits


def pose_error_weight(G, covariance):
    """The I-optimality weight A (n, n) from pose sensitivities G (J, 6, n) per unknown.

    A = sum_j Gt_j^T Gt_j + L^2 Gw_j^T Gw_j: tr(A C) is the summed variance
    of the position errors (mm^2) plus L^2 times that of the orientation
    errors (rad^2) over the J poses. L (mm) is chosen so that both parts are
    equal for ``covariance`` (the D_s design's): neither unit (mm against
    rad) nor the robot's size decides which of the two errors counts.
    """
    Gt, Gw = G[:, :3], G[:, 3:]
    At = np.einsum("jan,jam->nm", Gt, Gt)
    Aw = np.einsum("jan,jam->nm", Gw, Gw)
    return At + np.trace(At @ covariance) / np.trace(Aw @ covariance) * Aw


CRITERIA = ("I", "D")
DEFAULT_CRITERION = "I"
#: Representative poses of the I-optimality weight (separate from the prediction's).
WEIGHT_POSES = 500


def plan_poses(params, count, limits, jacobian=None, rng=None, candidates=DEFAULT_CANDIDATES,
               random_plans=10, held_out=200, progress=None, criterion=DEFAULT_CRITERION):
    """Plan ``count`` poses (home first) for the robot ``params`` within ``limits``.

    ``jacobian(params, h (K, 6)) -> DesignJacobian`` is the full method's
    identification Jacobian at the nominal; the default is
    :func:`design.full_method_jacobian` (1 um CMM noise, 4 points
    per plane laid out as the twin's CMM touches them).
    The prediction assumes the whitened noise of that Jacobian (sigma = 1 in
    its units); ``random_plans`` random designs of the same size within the
    same limits are predicted for comparison on the same ``held_out`` poses.
    ``progress(fraction, message)`` is called between stages. ``criterion``
    "D" is the D_s-optimal design; "I" (the default) exchanges it further to
    the I-optimal one for :data:`WEIGHT_POSES` random poses within the limits
    (module docstring), unless the D_s design leaves some unknown
    undetermined (too few poses, or limits such as no rotation that no pose
    can resolve): then the plan stays D_s and ``Plan.criterion`` says "D".
    """
    if criterion not in CRITERIA:
        raise InputError(f"criterion {criterion!r}: one of {', '.join(CRITERIA)}")
    if count < 2:
        raise InputError(f"count {count} must be at least 2 (home and one more pose)")
    if jacobian is None:
        jacobian = full_method_jacobian
    rng = np.random.default_rng() if rng is None else rng
    report = progress or (lambda fraction, message: None)
    report(0.0, "candidate poses")
    poses, h = candidate_poses(params, limits, candidates, rng)
    if len(poses) < count - 1:
        raise InputError(f"only {len(poses)} feasible candidate poses for a plan of {count}: "
                         f"ask for more candidates")
    home = np.zeros((1, 6))
    report(0.2, "identification Jacobian of the candidates")
    design_jac = jacobian(params, np.vstack([home, h]))
    home_block, blocks = design_jac.blocks[:1], design_jac.blocks[1:]
    report(0.4, "exchange")
    design = d_optimal_exchange(blocks, count - 1, fixed=home_block,
                                interest=design_jac.interest)
    M_all = np.einsum("kin,kim->nm", design_jac.blocks, design_jac.blocks)
    identifiable = pseudo_inverse_covariance(M_all)[1]
    chosen = np.concatenate([home_block, blocks[design.indices]])
    C, d_rank = pseudo_inverse_covariance(np.einsum("kin,kim->nm", chosen, chosen))
    if criterion == "I" and not d_rank == identifiable == blocks.shape[2]:
        # Variances are infinite (too few poses) or the limits leave gauge-like
        # combinations that the ridge would dominate: the D_s design stays.
        criterion = "D"
    if criterion == "I":
        report(0.5, "I-optimal exchange")
        weight_poses, weight_h = random_feasible_poses(params, limits, WEIGHT_POSES, rng)
        G = pose_sensitivity(params, pose_to_matrix(weight_poses), weight_h)
        weight = pose_error_weight(G @ design_jac.to_parameters, C)
        design = i_optimal_exchange(blocks, design.indices, weight, fixed=home_block)

    report(0.7, "prediction on held-out poses")
    test_poses, test_h = random_feasible_poses(params, limits, held_out, rng)
    G = pose_sensitivity(params, pose_to_matrix(test_poses), test_h)
    G = G @ design_jac.to_parameters                     # (J, 6, n) per unknown

    def predict(chosen):
        C, rank = pseudo_inverse_covariance(np.einsum("kin,kim->nm", chosen, chosen))
        if rank < identifiable:
            # Some combination the candidates determine is left free: no bound.
            return PoseErrorPrediction(np.inf, np.inf, np.full(6, np.inf)), rank
        return predicted_pose_error(C, G), rank

    predicted, rank = predict(np.concatenate([home_block, blocks[design.indices]]))
    random_predicted = []
    for _ in range(random_plans):
        # Random plans within the same limits: uniform feasible poses, not the edge ones.
        _, r_h = random_feasible_poses(params, limits, count - 1, rng)
        random_predicted.append(predict(np.concatenate([home_block,
                                                        jacobian(params, r_h).blocks]))[0])
    report(1.0, "done")
    return Plan(np.vstack([home, poses[design.indices]]), np.vstack([home, h[design.indices]]),
                design, criterion, rank, identifiable, blocks.shape[2], predicted,
                random_predicted, len(poses), held_out, limits)
