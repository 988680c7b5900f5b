"""Identifiability of the full method: what the data determine, and what they cannot separate.

All figures are of the *column-scaled* identification Jacobian: each column
(one unknown of :mod:`identify.unknowns`) divided by its 2-norm, so that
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

The Jacobian of a set of poses not yet measured (for the planner) is
:mod:`ThreePlanesWorkbench.engine.plan.design_jacobian`'s.
"""

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import qr

#: Singular values of the column-scaled Jacobian below this fraction of the
#: largest one count as zero (rank deficiency); the full method's fit uses the same cut.
RANK_RTOL = 1e-9
#: A combination counts as "hardly determined" below this fraction of s_1.
WEAK_RTOL = 1e-4
#: Components of a combination smaller than this fraction of its largest are not named.
NAME_FRACTION = 0.4
#: ... and at most this many are named (the phrase is for people).
NAME_COUNT = 6


#: Independent equations one more measured pose can add at most: its probe points depend
#: on the geometry only through the pose bTp(k), six numbers (x, y, z, phi, theta, psi).
EQUATIONS_PER_POSE = 6


def more_poses_needed(rank, unknowns):
    """The fewest further poses that could determine all ``unknowns`` from ``rank``: each
    pose raises the rank by :data:`EQUATIONS_PER_POSE` at most (0 when none are missing).
    A lower bound: poses that move the links like the ones measured add less."""
    missing = max(int(unknowns) - int(rank), 0)
    return -(-missing // EQUATIONS_PER_POSE)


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


def analyse(jacobian, labels, weakest=3, svd=None):
    """:class:`IdentifiabilityReport` of an identification Jacobian (m, n).

    ``labels`` names the n unknowns (see :func:`identify.unknowns.unknown_labels`);
    ``weakest`` determined combinations are described besides the null space.
    ``svd``: ``(s, Vt)`` of the column-scaled Jacobian when the caller has it (the
    full method's fit does; an SVD of 120,000 x 57 takes half a second).
    """
    J = np.asarray(jacobian, dtype=float)
    m, n = J.shape
    scale = np.linalg.norm(J, axis=0)
    dead = scale == 0
    scale[dead] = 1.0
    if svd is None:
        _, s, Vt = np.linalg.svd(J / scale, full_matrices=False)
    else:
        s, Vt = svd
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


__all__ = ["IdentifiabilityReport", "analyse", "describe_combination", "RANK_RTOL"]
