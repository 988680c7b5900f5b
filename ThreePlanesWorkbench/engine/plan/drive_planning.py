"""The order of a plan's poses for the drive model: backlash needs arrivals from both sides.

A plan's poses (engine/plan/planning.py) determine the geometry whatever order
they are driven in; the drive model's backlash does not: a motor's backlash
is only seen between poses reached moving up and poses reached moving down,
at displacements that the geometry cannot explain otherwise. The scale and
the lead error do not depend on the order.

:func:`order_for_drives` keeps home first and searches orders of the other
poses (random permutations, reproducible from the generator) for the one
that minimises the sum of the backlash's predicted variances (the order
changes nothing else), from the full method's design Jacobian with the
drive columns (design_jacobian.model_jacobian) and every other unknown
estimated with it (the Schur complement). Only the backlash columns change
with the order, by the direction of each motor's last move: the Jacobian is
computed once with every motor "up" and its backlash columns masked per order.
"""

from dataclasses import dataclass

import numpy as np

from ThreePlanesWorkbench.engine.identify.identifiability import analyse
from ThreePlanesWorkbench.engine.identify.models import ModelTerms
from ThreePlanesWorkbench.engine.identify.unknowns import UNKNOWNS
from ThreePlanesWorkbench.engine.plan.design_jacobian import model_jacobian
from ThreePlanesWorkbench.engine.robot.drive_model import last_directions

#: Orders tried besides the planned one.
DEFAULT_ORDERS = 300
RANK_RTOL = 1e-9


@dataclass
class DriveDesign:
    """The order chosen and what it determines (1 sigma at the stated CMM noise).

    ``order`` (K,) indices into the plan's poses, home (0) first; ``std`` (6,)
    and ``labels`` of the motors' backlash (mm) in that order; ``std_planned``
    the same for the plan's own order; ``report`` the identifiability
    analysis of the whole design (IdentifiabilityReport), naming what the
    poses cannot separate.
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
    F = Js[:, fixed]
    F_info_inv = np.linalg.pinv(F.T @ F, rcond=RANK_RTOL, hermitian=True)
    free_backlash = Js[:, backlash]

    def backlash_cov(order):
        """Backlash covariance (6, 6), mm^2, of driving the poses in ``order``."""
        up = np.empty((K, 6))
        up[order] = last_directions(h[order])
        B = free_backlash * up[rows]
        cross = F.T @ B
        schur = B.T @ B - cross.T @ F_info_inv @ cross
        return np.linalg.pinv(schur, rcond=RANK_RTOL, hermitian=True) / np.outer(
            scale[backlash], scale[backlash])

    def cost(order):
        return float(np.trace(backlash_cov(order)))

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
    return DriveDesign(order=best, std=np.sqrt(np.diag(backlash_cov(best))),
                       std_planned=np.sqrt(np.diag(backlash_cov(planned))),
                       labels=[labels[j] for j in backlash], report=analyse(Jb, labels))


__all__ = ["order_for_drives", "DriveDesign"]
