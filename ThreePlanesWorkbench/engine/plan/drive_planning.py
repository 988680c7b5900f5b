"""The order of a plan's poses for the drive model: backlash needs arrivals from both sides.

A plan's poses (engine/plan/planning.py) determine the geometry whatever order
they are driven in; the drive model's backlash does not: a motor's backlash
is only seen between poses reached moving up and poses reached moving down,
at displacements that the geometry cannot explain otherwise. The scale and
the lead error do not depend on the order.

:func:`order_for_drives` keeps home first and searches orders of the other
poses (random permutations, reproducible from the generator) for the one
that leaves the fewest motors' backlash undetermined and then minimises the
sum of the determined ones' predicted variances (the order changes nothing
else), from the full method's design Jacobian with the drive columns
(design_jacobian.model_jacobian) and every other unknown estimated with it
(the Schur complement, whose null space holds the backlash combinations the
other unknowns can explain: those backlashes have no finite std). Only the
backlash columns change with the order, by the direction of each motor's
last move: the Jacobian is computed once with every motor "up" and its
backlash columns masked per order.
"""

from dataclasses import dataclass

import numpy as np

from ThreePlanesWorkbench.engine.identify.identifiability import RANK_RTOL, analyse
from ThreePlanesWorkbench.engine.identify.models import ModelTerms
from ThreePlanesWorkbench.engine.identify.unknowns import UNKNOWNS
from ThreePlanesWorkbench.engine.plan.design_jacobian import model_jacobian
from ThreePlanesWorkbench.engine.robot.drive_model import last_directions

#: Orders tried besides the planned one.
DEFAULT_ORDERS = 300
#: A motor's backlash is undetermined when its unit vector has a component above this
#: along the Schur complement's null space (eigenvectors, unit length): eigenvectors of a
#: null space separated from the rest are accurate to rounding over the gap, far below it.
NULL_COMPONENT = 1e-6


@dataclass
class DriveDesign:
    """The order chosen and what it determines (1 sigma at the stated CMM noise).

    ``order`` (K,) indices into the plan's poses, home (0) first; ``std`` (6,)
    the predicted standard deviations (mm) of the motors' backlash, motor 1 to 6
    as ``labels`` names them, when the poses are driven in that order, every
    other unknown estimated with them: ``np.inf`` for a motor's backlash the
    poses do not determine (the geometry or the other drive terms can explain
    it; never nan); ``std_planned`` the same for the plan's own order;
    ``report`` the identifiability analysis of the whole design in the chosen
    order (IdentifiabilityReport), naming what the poses cannot separate.
    """

    order: np.ndarray
    std: np.ndarray
    std_planned: np.ndarray
    labels: list
    report: object


def order_for_drives(params, h, pitch_mm, harmonics=1, noise_um=1.0, points_per_plane=4,
                     orders=DEFAULT_ORDERS, rng=None):
    """The order of the plan's displacements ``h`` (K, 6), home first, that determines the
    backlash best (module docstring); returns a :class:`DriveDesign`."""
    h = np.atleast_2d(np.asarray(h, dtype=float))
    rng = np.random.default_rng(0) if rng is None else rng
    K = len(h)
    terms = ModelTerms(np.ones((K, 6)), np.linspace(0.0, 1.0, K), pitch_mm=pitch_mm,
                       harmonics=harmonics)
    blocks, labels, _ = model_jacobian(params, h, points_per_plane, extension=terms)
    J = blocks.reshape(-1, blocks.shape[-1]) / (noise_um * 1e-3)
    rows = np.repeat(np.arange(K), blocks.shape[1])
    per = 2 + 2 * harmonics
    backlash = UNKNOWNS + np.arange(6) * per + per - 1
    fixed = np.setdiff1d(np.arange(J.shape[1]), backlash)
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0] = 1.0
    Js = J / scale
    # The other unknowns are eliminated by projecting the backlash columns off the span of
    # theirs (an orthonormal basis from the SVD, cut like identifiability.analyse cuts): the
    # Schur complement R^T R is then positive semi-definite by construction, where
    # B^T B - B^T F (F^T F)^+ F^T B cancels to rounding noise of either sign.
    left, singular, _ = np.linalg.svd(Js[:, fixed], full_matrices=False)
    span = left[:, singular > RANK_RTOL * singular[0]]
    # Eigenvalues of the Schur complement are squared singular values: those at or below
    # (RANK_RTOL x the largest singular value of the scaled Jacobian)^2 count as zero, the
    # cut identifiability.analyse applies to the whole design's singular values.
    zero = (RANK_RTOL * np.linalg.norm(Js, 2)) ** 2
    free_backlash = Js[:, backlash]

    def backlash_variances(order):
        """Variances (6,), mm^2, of the motors' backlash from driving the poses in
        ``order``: ``np.inf`` for a backlash the poses do not determine."""
        up = np.empty((K, 6))
        up[order] = last_directions(h[order])
        B = free_backlash * up[rows]
        R = B - span @ (span.T @ B)
        eigenvalues, vectors = np.linalg.eigh(R.T @ R)
        kept = eigenvalues > zero
        # A backlash with a component along a null direction is not determined.
        undetermined = np.linalg.norm(vectors[:, ~kept], axis=1) > NULL_COMPONENT
        variances = (vectors[:, kept] ** 2 / eigenvalues[kept]).sum(axis=1) / scale[backlash] ** 2
        variances[undetermined] = np.inf
        return variances

    def cost(order):
        """What the search minimises: the fewest undetermined backlashes first (an unbounded
        variance cannot be traded for finite ones, and a sum with inf cannot rank orders),
        then the sum of the determined ones' variances (the trace of their covariance)."""
        variances = backlash_variances(order)
        finite = np.isfinite(variances)
        return int(np.count_nonzero(~finite)), float(variances[finite].sum())

    planned = np.arange(K)
    best, best_cost = planned, cost(planned)
    for _ in range(orders):
        order = np.concatenate([[0], 1 + rng.permutation(K - 1)])
        c = cost(order)
        if c < best_cost:
            best, best_cost = order, c
    up = np.empty((K, 6))
    up[best] = last_directions(h[best])
    Jb = J.copy()
    Jb[:, backlash] *= up[rows]
    return DriveDesign(order=best, std=np.sqrt(backlash_variances(best)),
                       std_planned=np.sqrt(backlash_variances(planned)),
                       labels=[labels[j] for j in backlash], report=analyse(Jb, labels))


__all__ = ["order_for_drives", "DriveDesign"]
