"""Pose planning: choose the K measurement poses that make the calibration most accurate.

Which poses are measured decides how well the full method (probe points of
the three planes, all fitted at once; :mod:`identify.full`) can
separate the 60 geometric parameters. :func:`plan_poses` picks them: among
candidate poses within the workspace limits (:mod:`.workspace`), by an
exchange on the full method's Jacobian at the nominal
(:mod:`.design_jacobian`, :mod:`.optimal_design`), and predicts the pose
error the plan achieves (:mod:`engine.robot.error_propagation`).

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
    within the limits (``G_j`` the pose sensitivity per unknown,
    :func:`engine.robot.error_propagation.pose_sensitivity`; position and
    orientation weighed equally at the D_s design, :func:`pose_error_weight`). D_s
    spends information on every parameter combination alike, including ones
    the poses of use hardly see. The exchange
    (:func:`.optimal_design.i_optimal_exchange`) starts from the D_s-optimal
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

Algorithm
    Candidates on the edge of the feasible workspace and uniform ones
    (:func:`.workspace.candidate_poses`). Home is always the first pose and
    stays in the design. The D_s-optimal design by a greedy start and
    Fedorov-like exchange passes (:func:`.optimal_design.d_optimal_exchange`);
    the I-optimal exchange makes the same passes from the D_s design.

Prediction (:func:`engine.robot.error_propagation.predicted_pose_error`)
    The parameters' covariance sigma^2 M^-1 (the full method's estimator at
    the nominal, sigma^2 = 1 in whitened units) propagated to held-out poses
    by the pose sensitivity at fixed motor displacements. The RMS over
    held-out poses of the position and orientation error is what the plan
    is predicted to achieve; the same for random plans in the same limits is
    the comparison.

    The probe points are laid out as :func:`.design_jacobian.design_points`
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
from ThreePlanesWorkbench.engine.plan.design_jacobian import full_method_jacobian
from ThreePlanesWorkbench.engine.plan.optimal_design import (Design, d_optimal_exchange,
                                                             i_optimal_exchange)
from ThreePlanesWorkbench.engine.plan.workspace import (DEFAULT_CANDIDATES, WorkspaceLimits,
                                                        candidate_poses, random_feasible_poses)
from ThreePlanesWorkbench.engine.robot.error_propagation import (PoseErrorPrediction,
                                                                 pose_sensitivity,
                                                                 predicted_pose_error,
                                                                 pseudo_inverse_covariance)
from ThreePlanesWorkbench.core.errors import InputError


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
    :func:`.design_jacobian.full_method_jacobian` (1 um CMM noise, 4 points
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
