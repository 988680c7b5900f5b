"""Gravity compliance of the links: each link shortens by its compliance times its axial force.

Statics. The platform carries a load of weight W (N) along the unit gravity
direction ``g`` (in {b}; the paper's set-up is ``(0, -1, 0)``), its centre of
mass at ``c`` (mm, in {p}). Link i pushes on its platform joint with the
force ``f_i e_i`` (``e_i`` the unit direction from the carriage joint to the
platform joint; f_i > 0 is compression). Equilibrium of the platform, forces
and moments about its origin, is the 6x6 system of the links' lines

    sum_i f_i [e_i ; rho_i x e_i] = -W [g ; (R c) x g],    rho_i = R P_i,

whose matrix is the transpose of the kinematics' constraint Jacobian.

Model. Link i shortens by ``c_i f_i``. The base frame is the platform frame
at home, under the load: the link lengths of the parameters (|P_i - B_i|)
are the loaded lengths at home, and at a pose T the link is shorter than
that by ``c_i (f_i(T) - f_i(home))``. Only the products ``kappa_i = c_i W``
(mm: link i's shortening per unit of force-to-weight ratio) and the centre
of mass c are identifiable: the data cannot tell a stiffer link under a
heavier load from a softer one under a lighter load. With ``phi_i(T, c) =
f_i / W`` (dimensionless, linear in c), the shortening is

    delta_i(T) = kappa_i (phi_i(T, c) - phi_i(I, c)).

The parameters JSON keeps the term under the added key ``compliance_model``.
"""

from dataclasses import dataclass

import numpy as np

from ThreePlanesWorkbench.core.units import LINKS


def unit_gravity(gravity):
    """The unit vector of a gravity direction (3,); ValueError when it is zero or not finite."""
    g = np.asarray(gravity, dtype=float).reshape(3)
    norm = float(np.linalg.norm(g))
    if not (np.all(np.isfinite(g)) and norm > 0):
        raise ValueError(f"gravity direction {g.tolist()} is not a direction")
    return g / norm


def link_lines(params, T):
    """Unit link directions e (K, 6, 3) and the joints' offsets rho = R P_i (K, 6, 3) at poses T,
    for the carriages where the rigid geometry closes at T (h from its closure)."""
    T = np.asarray(T, dtype=float).reshape(-1, 4, 4)
    R, t = T[:, :3, :3], T[:, :3, 3]
    rho = np.einsum("kab,ib->kia", R, params.P)
    d = rho + t[:, None, :] - params.B
    along = np.einsum("kia,ia->ki", d, params.u)
    side = np.sign(np.einsum("ia,ia->i", params.P - params.B, params.u))
    disc = np.maximum(along ** 2 - np.einsum("kia,kia->ki", d, d) + params.l ** 2, 0.0)
    h = along - side * np.sqrt(disc)
    v = d - h[..., None] * params.u
    return v / np.linalg.norm(v, axis=-1, keepdims=True), rho


def force_ratios(params, T, gravity):
    """``(phi0 (K, 6), Phi (K, 6, 3))``: link forces over the weight, ``phi = phi0 + Phi c``.

    Solves the statics of the module docstring at poses T (K, 4, 4) for a unit
    weight along ``gravity`` (unit, {b}); Phi is linear in the centre of mass c
    (mm, {p}).
    """
    T = np.asarray(T, dtype=float).reshape(-1, 4, 4)
    g = unit_gravity(gravity)
    e, rho = link_lines(params, T)
    A = np.concatenate([e, np.cross(rho, e)], axis=-1)              # (K, 6 links, 6)
    At_inv = np.linalg.inv(np.swapaxes(A, 1, 2))                    # (K, 6 links, 6 wrench)
    phi0 = -At_inv[:, :, :3] @ g
    # Moment of the load (R c) x g = -[g]x R c: linear in c.
    gx = np.array([[0.0, -g[2], g[1]], [g[2], 0.0, -g[0]], [-g[1], g[0], 0.0]])
    moment = -np.einsum("ab,kbc->kac", gx, T[:, :3, :3])            # (K, 3, 3) d moment / d c
    Phi = -np.einsum("kia,kac->kic", At_inv[:, :, 3:], moment)
    return phi0, Phi


@dataclass
class ComplianceModel:
    """Compliance-times-load products ``kappa`` (6,) mm, centre of mass ``centre`` (3,) mm in
    {p}, unit ``gravity`` (3,) in {b} (see module docstring)."""

    kappa: np.ndarray
    centre: np.ndarray
    gravity: np.ndarray

    def __post_init__(self):
        self.kappa = np.array(self.kappa, dtype=float).reshape(LINKS)
        self.centre = np.array(self.centre, dtype=float).reshape(3)
        self.gravity = unit_gravity(self.gravity)

    @classmethod
    def zero(cls, gravity):
        return cls(np.zeros(LINKS), np.zeros(3), gravity)

    PER_MODEL = LINKS + 3

    def to_vector(self):
        return np.concatenate([self.kappa, self.centre])

    @classmethod
    def from_vector(cls, vector, gravity):
        v = np.asarray(vector, dtype=float)
        return cls(v[:LINKS], v[LINKS:LINKS + 3], gravity)

    @staticmethod
    def labels():
        return ([f"link {i + 1} compliance x load" for i in range(LINKS)]
                + [f"load's centre of mass {a}" for a in "xyz"])

    def shortening(self, params, T):
        """delta (K, 6) mm: how much shorter each link is at poses T than at home."""
        return self.shortening_and_columns(params, T)[0]

    def shortening_and_columns(self, params, T):
        """delta (K, 6) and d delta_i / d(kappa, c) (K, 6, 9)."""
        T = np.asarray(T, dtype=float).reshape(-1, 4, 4)
        phi0, Phi = force_ratios(params, T, self.gravity)
        home0, homePhi = force_ratios(params, np.eye(4)[None], self.gravity)
        dphi0, dPhi = phi0 - home0, Phi - homePhi
        ratio = dphi0 + dPhi @ self.centre                              # (K, 6)
        columns = np.zeros(ratio.shape + (LINKS + 3,))
        rows = np.arange(LINKS)
        columns[:, rows, rows] = ratio
        columns[:, :, LINKS:] = self.kappa[:, None] * dPhi
        return self.kappa * ratio, columns

    def to_dict(self):
        return {"kappa_mm": [float(repr(float(v))) for v in self.kappa],
                "centre_of_mass_mm": [float(repr(float(v))) for v in self.centre],
                "gravity": [float(repr(float(v))) for v in self.gravity],
                "note": "only compliance x load products are identifiable: kappa_i = c_i W "
                        "(link compliance mm/N times the load's weight N); link i is shorter "
                        "than at home by kappa_i (f_i(T) - f_i(home)) / W"}

    @classmethod
    def from_dict(cls, data):
        try:
            return cls(data["kappa_mm"], data["centre_of_mass_mm"], data["gravity"])
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"compliance_model: malformed ({exc})") from None


def length_change_to_displacement(params, T, h, delta, slope=False):
    """Carriage shift (K, 6) mm that a rigid link needs to close where the link, shorter by
    ``delta`` (K, 6), closes with the carriage at ``h`` (K, 6), at poses T: exact (eqn 9).

    With d = bTp.P_i - B_i: the loaded link closes at
    ``h = u.d - s sqrt((u.d)^2 - |d|^2 + (l - delta)^2)``, the rigid one at the
    same expression with l; the shift is the difference (rigid - loaded).
    With ``slope``, returns ``(shift, d shift / d delta)`` (K, 6) each.
    """
    T = np.asarray(T, dtype=float).reshape(-1, 4, 4)
    R, t = T[:, :3, :3], T[:, :3, 3]
    d = np.einsum("kab,ib->kia", R, params.P) + t[:, None, :] - params.B
    along = np.einsum("kia,ia->ki", d, params.u)
    side = np.sign(np.einsum("ia,ia->i", params.P - params.B, params.u))
    base = along ** 2 - np.einsum("kia,kia->ki", d, d)
    rigid = np.sqrt(np.maximum(base + params.l ** 2, 0.0))
    loaded = np.sqrt(np.maximum(base + (params.l - delta) ** 2, 0.0))
    shift = side * (loaded - rigid)
    if not slope:
        return shift
    return shift, -side * (params.l - delta) / loaded


__all__ = ["ComplianceModel", "force_ratios", "unit_gravity", "link_lines",
           "length_change_to_displacement"]
