"""The twin's three planes and where its CMM touches them.

The planes' design in the platform frame {p} (a convex corner at its origin:
alpha is z = 0 with outward normal +z, beta contains the x axis, gamma
passes through the origin; material where n . x < 0 for all three), the
corner's edges, and the points a CMM program touches on each face's patch
(mm from the corner along its edges; the spread pattern as fractions of the patch).
"""

import numpy as np

#: Probe points are taken this far (mm) from the corner along each face's edges.
PATCH_RANGE_MM = (4.0, 25.0)
#: Where the CMM touches each face: "spread" = a CMM program's fixed, well-spread
#: pattern (:func:`probe_pattern`) jittered per pose; "random" = uniform on the patch.
LAYOUTS = ("spread", "random")
#: The spread pattern's outermost points sit at these fractions of the patch
#: (clear of its edges, as a CMM program keeps the stylus off the edges) ...
PATTERN_RANGE = (0.15, 0.85)
#: ... and each point moves by up to this fraction of the patch per pose
#: (uniform, per coordinate): the fixture and the touch are never exactly repeated.
PATTERN_JITTER = 0.1
#: The planes' design in {p}: beta tilted this much from the xz plane toward +z
#: (a bevel, not perpendicular to alpha), gamma's normal mostly along +x.
BETA_TILT_DEG = 15.0
GAMMA_NORMAL = (0.94, 0.22, 0.26)
PLANE_DESIGN_SIGMA_DEG = 1.0


def beta_normal(tilt_rad):
    """Outward normal of beta in {p} (contains the x axis): ``(0, cos t, sin t)``.

    Its y component is positive so that X = n_beta x n_alpha is +x.
    """
    return np.array([0.0, np.cos(tilt_rad), np.sin(tilt_rad)])


def corner_edges(normals):
    """Edge directions of the convex corner, per face: array (3, 2, 3).

    ``edges[k]`` are the two unit directions, from the corner along face k,
    of its edges with the two other faces; each edge direction ``e`` of faces
    k and j has ``n . e < 0`` for the third face (it runs along the material).
    """
    normals = np.asarray(normals, dtype=float)
    edges = np.zeros((3, 2, 3))
    for k in range(3):
        others = [j for j in range(3) if j != k]
        for slot, j in enumerate(others):
            third = 3 - k - j
            e = np.cross(normals[k], normals[j])
            e /= np.linalg.norm(e)
            edges[k, slot] = e if normals[third] @ e < 0 else -e
    return edges


def probe_pattern(n):
    """A CMM program's well-spread pattern of ``n`` >= 3 points, (n, 2) fractions of the patch.

    Rows of a grid between :data:`PATTERN_RANGE`: ``rows = max(2, round(sqrt(n)))``,
    filled row by row with ``ceil(n / rows)`` points, the last row holding
    the remainder, each row's points evenly spread across (a row of one is
    centred). 4 points are the patch's corners, 3 a triangle, 5 two rows of
    3 and 2, 9 a 3 x 3 grid. Never collinear: there are always two rows.
    """
    if n < 3:
        raise ValueError(f"twin: a plane needs at least 3 probe points, not {n}")
    lo, hi = PATTERN_RANGE
    rows = max(2, int(round(np.sqrt(n))))
    cols = int(np.ceil(n / rows))
    counts = [cols] * (n // cols) + ([n % cols] if n % cols else [])
    rows = len(counts)
    out = []
    for r, count in enumerate(counts):
        v = lo + (hi - lo) * r / (rows - 1)
        us = [0.5 * (lo + hi)] if count == 1 else np.linspace(lo, hi, count)
        out.extend((u, v) for u in us)
    return np.array(out)
