"""The probe's path around the three-planes corner: clearance points and GoTo moves.

A CMM moves in straight lines between the points it is told to go to; keeping
the probe out of the part is the client's job (I++ DME 6.3.2.13). The part
near the probed corner is the material inside all three planes,
``{x : n_k . (x - o) <= 0 for k = alpha, beta, gamma}`` (o the corner, n_k
the outward normals; the twin's and the paper's convex corner).

The rule every move follows: both its ends lie at least ``clearance`` above
the SAME plane k (``n_k . (x - o) >= clearance``). A straight segment then
stays in that half-space, which holds no material, so the probe's ball (of
radius below the clearance) never touches the corner. Hence the path of one
pose:

- the park point: ``o + s * d`` with ``n_k . d = 1`` for all three planes
  (the direction out of the corner that rises above all three equally), ``s``
  the least that keeps it ``clearance`` above all three planes at EVERY
  planned pose and at poses interpolated between consecutive ones and from
  home to each: the probe waits there while the robot moves;
- for each plane, for each point p: GoTo ``p + clearance * n`` (above the
  point, along the normal), PtMeas(p, n) (the CMM approaches and retracts
  along n); after the plane's last point GoTo ``p + clearance * n`` again
  (retract along the normal) and GoTo the park point, from where the next
  plane starts.

Poses come from the plan: the motion of the part from home to pose k is
``D = mTp(home) bTp(k) mTp(home)^-1`` (the planned pose; the true one differs
by the robot's errors, which the clearance must cover).
"""

import numpy as np

from ThreePlanesWorkbench.engine.measure.rotations import matrix_to_pose, pose_to_matrix
from ThreePlanesWorkbench.core.errors import InputError

#: Default clearance, mm: the ball's centre keeps this far above a plane while moving;
#: covers a few mm of pose error on a 20-30 mm corner and leaves the probe near it.
DEFAULT_CLEARANCE_MM = 10.0
#: Poses sampled on each move between consecutive planned poses (park point check).
INTERPOLATED = 4


def corner_of(normals, points):
    """The corner o: the common point of the three planes ``n_k . x = n_k . p_k``."""
    normals = np.asarray(normals, dtype=float)
    offsets = np.einsum("ij,ij->i", normals, np.asarray(points, dtype=float))
    return np.linalg.solve(normals, offsets)


class CornerPath:
    """Clearance planning for one session.

    Parameters
    ----------
    corner : (3,) mm {m} at home; normals : (3, 3) unit outward normals at home (rows
    alpha, beta, gamma, {m}); clearance : mm; motions : list of (4, 4) D matrices of
    the planned poses in plan order (home = identity).
    """

    def __init__(self, corner, normals, clearance, motions):
        self.corner = np.asarray(corner, dtype=float)
        self.normals = np.asarray(normals, dtype=float)
        self.clearance = float(clearance)
        if not self.clearance > 0:
            raise InputError(f"the clearance must be positive, not {clearance!r} mm")
        # the direction that rises by 1 above every plane
        self.rise = np.linalg.solve(self.normals, np.ones(3))
        self.park = self._park_point(motions)

    def at(self, D):
        """Corner (3,) and normals (3, 3) of the part moved by ``D``."""
        return D[:3, :3] @ self.corner + D[:3, 3], self.normals @ D[:3, :3].T

    def heights(self, x, D):
        """Heights of point(s) ``x`` above the three planes at ``D``, (..., 3) mm."""
        corner, normals = self.at(D)
        return (np.asarray(x, dtype=float) - corner) @ normals.T

    def _park_point(self, motions):
        samples = [np.eye(4)]
        vectors = [matrix_to_pose(D) for D in motions]
        # the moves of the plan, and from home to every pose (a session resumed after
        # the robot was homed drives from there)
        moves = list(zip(vectors, vectors[1:])) + [(np.zeros(6), v) for v in vectors]
        for a, b in moves:
            for t in np.linspace(0.0, 1.0, INTERPOLATED + 2):
                samples.append(pose_to_matrix(a + t * (b - a)))
        need = self.clearance
        for D in samples:
            corner, normals = self.at(D)
            base = (self.corner - corner) @ normals.T      # heights of the home corner
            rate = self.rise @ normals.T                   # rise per unit s
            if np.any(rate <= 0):
                raise InputError("the planned poses turn the corner so far that no point "
                                 "stays above all three planes at every pose: plan smaller "
                                 "rotations")
            need = max(need, float(np.max((self.clearance - base) / rate)))
        return self.corner + need * self.rise

    def plane_moves(self, points, normal):
        """The clearance points of one plane: for each nominal point (n, 3) (its
        normal (3,) in {m}) the point ``clearance`` above it along the normal."""
        return np.asarray(points, dtype=float) + self.clearance * np.asarray(normal, dtype=float)

    def segment_clear(self, a, b, D, margin=None):
        """True when both ends are ``margin`` (default: the clearance, less 1 nm) above
        one same plane at ``D``: the straight move stays out of the corner."""
        margin = self.clearance - 1e-6 if margin is None else margin
        ha, hb = self.heights(a, D), self.heights(b, D)
        return bool(np.any((ha >= margin) & (hb >= margin)))

    def check(self, path, D, what):
        """Refuse (InputError) a sequence of GoTo points whose any move is not clear."""
        for a, b in zip(path, path[1:]):
            if not self.segment_clear(a, b, D):
                raise InputError(f"{what}: the move from {np.round(a, 3).tolist()} to "
                                 f"{np.round(b, 3).tolist()} is not {self.clearance:g} mm above "
                                 f"one plane at both ends")


__all__ = ["CornerPath", "corner_of", "DEFAULT_CLEARANCE_MM"]
