"""The tests' three-plane corner: its normals, points probed on its faces as one
pose's planes, and ``Measurements`` of them with the file and lines they came from."""
import numpy as np

from ThreePlanesWorkbench.engine.measure import planes
from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.core.points import Measurements, PlanePoints

# A non-orthogonal corner in {p}: alpha is z = 0 (normal +z); beta contains the
# X axis and leans 17 deg off vertical, so n_beta x n_alpha = +x; gamma passes
# through the origin with a normal 20-ish deg off the X axis.
N_ALPHA = np.array([0.0, 0.0, 1.0])
N_BETA = np.array([0.0, np.cos(np.radians(17)), np.sin(np.radians(17))])
N_GAMMA = np.array([1.0, 0.25, 0.3]) / np.linalg.norm([1.0, 0.25, 0.3])


NORMALS = {"alpha": N_ALPHA, "beta": N_BETA, "gamma": N_GAMMA}

def face_edges(name):
    """The two edges of the convex corner {x : n . x <= 0 for all three n} on face ``name``."""
    others = [v for k, v in NORMALS.items() if k != name]
    edges = []
    for k, other in enumerate(others):
        e = np.cross(NORMALS[name], other)
        e /= np.linalg.norm(e)
        edges.append(-e if e @ others[1 - k] > 0 else e)   # inside the third face's half-space
    return edges


def corner_points(mTp, rng, n=4, noise=0.0, spread=20.0, offset=8.0, ijk=True):
    """Measurements of one pose: n points on each face of the convex corner, moved by mTp.

    The points lie on the faces ({x : n_i . x = 0, n_j . x <= 0}) from ``offset``
    to ``offset + spread`` mm along the face's edges, so the planes are not
    probed where they meet.
    """
    planes = {}
    for name, nrm in NORMALS.items():
        e1, e2 = face_edges(name)
        st = rng.uniform(offset, offset + spread, (n, 2))
        pts = st[:, :1] * e1 + st[:, 1:] * e2 + rng.normal(0, noise, (n, 1)) * nrm
        planes[name] = (pts @ mTp[:3, :3].T + mTp[:3, 3],
                        np.tile(mTp[:3, :3] @ nrm, (n, 1)) if ijk else None)
    return planes


def as_measurements(poses_points, source="points.csv"):
    m = Measurements()
    line = 2
    for pose, planes in poses_points.items():
        for name, (xyz, ijk) in planes.items():
            m.add(PlanePoints(pose, name, xyz, ijk, list(range(line, line + len(xyz))), source))
            line += len(xyz)
    return m


#: Poses of :func:`vectorised_campaign`: each plane name's stack takes the closed-form path.
POSES = 2 * planes.SMALL_STACK


def vectorised_campaign(rng, ijk=True, noise=0.001, n_points=None):
    """``(Measurements, true mTp (POSES, 4, 4))`` of a campaign large enough for the
    vectorised path of ``campaign_planes`` and ``campaign_frames``."""
    truth = pose_to_matrix(np.column_stack([rng.uniform(-5, 5, (POSES, 3)),
                                            rng.uniform(-8, 8, (POSES, 3))]) + [400, 300, 150, 0, 0, 30])
    points = {k: corner_points(T, rng, n=n_points(k) if n_points else 4, noise=noise,
                               ijk=ijk) for k, T in enumerate(truth)}
    return as_measurements(points), truth
