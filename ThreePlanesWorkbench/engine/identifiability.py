"""Identifiability of the full method: what the data determine, and what they cannot separate.

All figures are of the *column-scaled* identification Jacobian: each column
(one unknown of :mod:`identification_full`) divided by its 2-norm, so that
the figures do not depend on the units of the unknowns (mm, rad, unit-free
track components). With ``s_1 >= ... >= s_n`` its singular values and m rows:

- rank: singular values above ``RANK_RTOL`` x s_1;
- condition number s_1 / s_n (infinite when the rank is short);
- observability indices (Borm & Menq; Nahvi & Hollerbach):
  O1 = (s_1 ... s_n)^(1/n) / sqrt(m), O2 = s_n / s_1 (inverse condition),
  O3 = s_n (minimum singular value);
- the combinations of unknowns the data cannot separate: the right singular
  vectors of the (near-)zero singular values, written in words ("link 3:
  B_z and P_z together"), and the weakest determined ones.

:func:`full_method_jacobian` gives the planner (``engine/planning.py``) the
full method's Jacobian at the nominal for given motor displacements, with
probe points laid out on the platform planes' patches as the twin's CMM
touches them: no measured data needed.
"""

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import qr

from ThreePlanesWorkbench.engine import identification_full as full
from ThreePlanesWorkbench.engine import kinematics

#: Scaled singular values below this fraction of the largest count as zero.
RANK_RTOL = full.RANK_RTOL
#: A combination counts as "hardly determined" below this fraction of s_1.
WEAK_RTOL = 1e-4
#: Components of a combination smaller than this fraction of its largest are not named.
NAME_FRACTION = 0.4
#: ... and at most this many are named (the phrase is for people).
NAME_COUNT = 6


@dataclass
class IdentifiabilityReport:
    """Figures of a column-scaled identification Jacobian (module docstring).

    ``singular_values`` (n,) of the scaled Jacobian; ``unresolved`` a basis
    of the combinations in the null space (:func:`sparse_null_basis`; dicts
    with ``phrase`` and ``components`` {label: weight}), and ``weak`` the
    weakest determined combinations (the singular vectors, with their
    ``singular_value``).
    """

    rows: int
    unknowns: int
    rank: int
    condition: float
    observability: dict
    singular_values: np.ndarray
    unresolved: list = field(default_factory=list)
    weak: list = field(default_factory=list)

    def to_dict(self):
        return {"rows": self.rows, "unknowns": self.unknowns, "rank": self.rank,
                "condition": self.condition, "observability": self.observability,
                "unresolved": self.unresolved, "weak": self.weak,
                "singular_values": [float(v) for v in self.singular_values],
                "note": "column-scaled identification Jacobian of the full method"}

    def summary(self):
        """A few lines for a report or a terminal."""
        lines = [f"rank {self.rank} of {self.unknowns} unknowns ({self.rows} residuals), "
                 f"condition number {self.condition:.4g}, O1 {self.observability['O1']:.3g}, "
                 f"O3 {self.observability['O3']:.3g}"]
        for item in self.unresolved:
            lines.append(f"cannot separate: {item['phrase']}")
        for item in self.weak:
            lines.append(f"weakest: {item['phrase']} (scaled singular value "
                         f"{item['singular_value']:.3g})")
        return "\n".join(lines)


def describe_combination(vector, labels):
    """A combination of unknowns in words, and its named components.

    ``vector`` (n,) is a direction in the scaled unknowns; components below
    :data:`NAME_FRACTION` of the largest are left out, and at most
    :data:`NAME_COUNT` are named. Unknowns of one link
    are written ``link 3: B_z and P_z together``.
    """
    v = np.asarray(vector, dtype=float)
    v = v / v[np.argmax(np.abs(v))]
    order = [k for k in np.argsort(-np.abs(v)) if abs(v[k]) >= NAME_FRACTION][:NAME_COUNT]
    names = [labels[k] for k in order]
    components = {labels[k]: round(float(v[k]), 3) for k in order}
    prefixes = {n.rsplit(" ", 1)[0] for n in names if n.startswith("link ")}
    if len(prefixes) == 1 and all(n.startswith("link ") for n in names):
        head = prefixes.pop()
        body = [n.rsplit(" ", 1)[1] for n in names]
        text = f"{head}: " + (" and ".join(body) + " together" if len(body) > 1
                              else f"{body[0]} on its own")
    else:
        text = " and ".join(names) + (" together" if len(names) > 1 else " on its own")
    weights = ", ".join(f"{w:+.2f} {n}" for n, w in components.items())
    return f"{text} ({weights})", components


def sparse_null_basis(N):
    """A basis of the span of ``N`` (n, d) that names few unknowns per vector.

    SVD null vectors mix every free combination; pivoted QR picks d unknowns
    (pivots) whose rows of N are best conditioned, and the basis N N_p^-1 has
    each vector move one pivot by 1 and the other pivots not at all, so each
    says "this unknown, and what must move with it".
    """
    if N.shape[1] == 0:
        return N
    _, _, pivots = qr(N.T, pivoting=True, mode="economic")
    B = N @ np.linalg.inv(N[pivots[:N.shape[1]]])
    B[np.abs(B) < 1e-9 * np.abs(B).max()] = 0.0
    return B


def analyse(jacobian, labels, weakest=3):
    """:class:`IdentifiabilityReport` of an identification Jacobian (m, n).

    ``labels`` names the n unknowns (see :func:`identification_full.unknown_labels`);
    ``weakest`` determined combinations are described besides the null space.
    """
    J = np.asarray(jacobian, dtype=float)
    m, n = J.shape
    scale = np.linalg.norm(J, axis=0)
    dead = scale == 0
    scale[dead] = 1.0
    _, s, Vt = np.linalg.svd(J / scale, full_matrices=False)
    s = np.concatenate([s, np.zeros(n - len(s))]) if len(s) < n else s
    if len(Vt) < n:
        # Fewer rows than unknowns: complete the basis of the null space.
        _, _, Vt = np.linalg.svd(np.vstack([J / scale, np.zeros((n - len(Vt), n))]))
    rank = int(np.count_nonzero(s > RANK_RTOL * s[0])) if s[0] > 0 else 0
    condition = float(s[0] / s[-1]) if rank == n else float("inf")
    positive = s[s > 0]
    O1 = float(np.exp(np.mean(np.log(s)))) / np.sqrt(m) if rank == n else 0.0
    observability = {"O1": O1, "O2": float(s[-1] / s[0]) if s[0] > 0 else 0.0,
                     "O3": float(s[-1]), "max_singular_value": float(s[0]),
                     "min_nonzero_singular_value": float(positive[-1]) if len(positive) else 0.0}
    unresolved, weak = [], []
    for vector in sparse_null_basis(Vt[rank:].T).T:
        phrase, components = describe_combination(vector, labels)
        unresolved.append({"phrase": phrase, "components": components})
    for k in range(rank - 1, max(rank - 1 - weakest, -1), -1):
        phrase, components = describe_combination(Vt[k], labels)
        weak.append({"singular_value": float(s[k]), "phrase": phrase, "components": components,
                     "hardly_determined": bool(s[k] < WEAK_RTOL * s[0])})
    return IdentifiabilityReport(rows=m, unknowns=n, rank=rank, condition=condition,
                                 observability=observability, singular_values=s,
                                 unresolved=unresolved, weak=weak)


def design_points(points_per_plane=4, plane_normals=None):
    """Probe points (3, n, 3) in {p} laid out on the planes' patches, and the normals.

    ``plane_normals`` (3, 3) in {p} default to the twin's design
    (``twin.BETA_TILT_DEG``, ``twin.GAMMA_NORMAL``). The n points of a face are
    a CMM program's spread pattern (``twin.probe_pattern``, without the jitter)
    on its patch (the twin's ``PATCH_RANGE_MM`` along both edges from the
    corner), so that predictions assume the layout a metrologist probes.
    """
    from ThreePlanesWorkbench.engine import twin
    if plane_normals is None:
        gamma = np.asarray(twin.GAMMA_NORMAL, dtype=float)
        plane_normals = np.array([[0.0, 0.0, 1.0], twin.beta_normal(np.radians(twin.BETA_TILT_DEG)),
                                  gamma / np.linalg.norm(gamma)])
    plane_normals = np.asarray(plane_normals, dtype=float)
    edges = twin.corner_edges(plane_normals)
    lo, hi = twin.PATCH_RANGE_MM
    s, t = (lo + (hi - lo) * twin.probe_pattern(points_per_plane)).T
    points = s[None, :, None] * edges[:, None, 0] + t[None, :, None] * edges[:, None, 1]
    return points, plane_normals


def model_jacobian(params, h, points_per_plane=4, plane_normals=None, extension=None):
    """The full method's Jacobian (K, 3 n, 57) at ``params`` for displacements ``h`` (K, 6).

    ``extension`` (engine/identification_models.ModelTerms) appends its unknowns'
    columns, at zero (the drive model's, for ``plan --model drive``).

    Rows: the points of :func:`design_points` on alpha, beta, gamma at each
    pose (mm of residual per unit of each unknown); columns as
    :func:`identification_full.unknown_labels`. The CMM frame is taken as
    the base frame (the Jacobian does not depend on where the CMM is).
    Returns ``(blocks, labels, free_axes)``.
    """
    h = np.atleast_2d(np.asarray(h, dtype=float))
    points, normals = design_points(points_per_plane, plane_normals)
    u = params.u / np.linalg.norm(params.u, axis=1, keepdims=True)
    dominant, free = full.track_axes(u)
    signs = np.sign(u[np.arange(full.LINKS), dominant])
    x = np.concatenate([full.unknowns_from_robot(params, free), np.zeros(full.FRAME_UNKNOWNS),
                        full.plane_angles(normals)])
    closed = full.robot_from_unknowns(x, dominant, free, signs, params.stroke)
    T = kinematics.forward_kinematics(closed, h)
    K, n = len(h), points_per_plane
    # Points in {m} = {b}: each plane's pattern carried by the pose.
    local = np.broadcast_to(points.reshape(1, 3 * n, 3), (K, 3 * n, 3))
    xyz = np.einsum("kab,kmb->kma", T[:, :3, :3], local) + T[:, None, :3, 3]
    data = full.PointData(x=xyz.reshape(-1, 3), pose=np.repeat(np.arange(K), 3 * n),
                          plane=np.tile(np.repeat(np.arange(3), n), K),
                          offset=np.zeros(K * 3 * n), pose_number=np.repeat(np.arange(K), 3 * n),
                          index=np.tile(np.arange(n), 3 * K), source=[None] * (K * 3 * n),
                          line=[None] * (K * 3 * n))
    labels = full.unknown_labels(free)
    if extension is None:
        model = full.FullModel(h, data, dominant, free, signs, params.stroke)
    else:
        model = extension.model(h, data, dominant, free, signs, params.stroke)
        x = np.concatenate([x, extension.start()])
        labels = labels + extension.labels()
    _, J = model.evaluate(x, np.eye(4), T)
    return J.reshape(K, 3 * n, len(x)), labels, (dominant, free, closed)


def full_method_jacobian(params, h, noise_um=1.0, points_per_plane=4, plane_normals=None):
    """For the planner: the whitened Jacobian as ``planning.DesignJacobian``.

    ``blocks`` (K, 3 n, 57) = :func:`model_jacobian` / sigma (sigma =
    ``noise_um`` in mm, the CMM's noise along the normal), ``to_parameters``
    (60, 57) maps the unknowns to the 60-vector (zero columns for the CMM
    frame and the planes), ``interest`` the 48 robot unknowns.
    """
    from ThreePlanesWorkbench.engine.planning import DesignJacobian
    blocks, _, (dominant, free, closed) = model_jacobian(params, h, points_per_plane,
                                                         plane_normals)
    to_parameters = np.zeros((60, full.UNKNOWNS))
    to_parameters[:, :full.ROBOT_UNKNOWNS] = full.to_parameter_vector_map(closed, dominant, free)
    return DesignJacobian(blocks=blocks / (noise_um * 1e-3), to_parameters=to_parameters,
                          interest=np.arange(full.ROBOT_UNKNOWNS))


def design_report(params, h, points_per_plane=4, plane_normals=None):
    """:func:`analyse` of :func:`model_jacobian` for displacements ``h``: what a set of
    poses would determine, before measuring."""
    blocks, labels, _ = model_jacobian(params, h, points_per_plane, plane_normals)
    return analyse(blocks.reshape(-1, full.UNKNOWNS), labels)


__all__ = ["IdentifiabilityReport", "analyse", "describe_combination", "design_points",
           "model_jacobian", "full_method_jacobian", "design_report"]
