"""Models beyond the 60 geometric parameters, identified by the full method.

Terms (any combination, on top of the geometry):

- ``drive``: per motor a scale error, a periodic lead error at the screw
  pitch (sine and cosine; a second harmonic as an option) and a backlash
  (engine/robot/drive_model.py). The forward kinematics runs at the carriage
  displacements the drive model gives for the commands and their motion
  order.
- ``compliance``: per link the compliance-times-load product kappa_i and the
  load's centre of mass (engine/robot/compliance.py); the links shorten by
  kappa_i (phi_i(T) - phi_i(home)) under the platform's static equilibrium.
  Only the products are identifiable, not compliance and load apart.
- ``drift``: the CMM-to-base transform moving linearly with time (the order
  the poses were measured in), mTb(tau) = mTb . [exp(tau w), tau dt], tau
  from 0 at the first row of the motors file to 1 at the last; estimated
  when several home measurements pin it down.

Jacobian, analytic like the geometry's (engine/identify/full_model.py): a
motor's carriage moved by dc_i moves the pose by ``M[:, :, i] (e_i . u_i)
dc_i`` (M the inverse of the closures' twist Jacobian); a link shorter by
d delta_i moves it as a carriage shift ``d delta_i (d shift / d delta)``
(the exact closure, engine/robot/compliance.py). The forces' own dependence on the
pose is left out of the derivatives (relative size delta / l, 1e-4): it
slows Levenberg-Marquardt by nothing measurable and changes no covariance.
Drift columns are the frame's columns times tau.

The unknowns follow the 57 of the geometric model in the order drive,
compliance, drift (:class:`ModelTerms`).
"""

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ThreePlanesWorkbench.engine.identify.full_model import FullModel, through_poses
from ThreePlanesWorkbench.engine.identify.model_kinematics import LOADED_ITERATIONS
from ThreePlanesWorkbench.engine.identify.unknowns import ROBOT_UNKNOWNS, UNKNOWNS
from ThreePlanesWorkbench.engine.robot import kinematics
from ThreePlanesWorkbench.engine.robot.compliance import (ComplianceModel,
                                                          length_change_to_displacement)
from ThreePlanesWorkbench.engine.robot.drive_model import DriveModel, last_directions

#: The names of ``calibrate --model``.
MODEL_TERMS = ("geometric", "drive", "compliance")
DRIFT_UNKNOWNS = 6


def parse_model(text):
    """``"drive,compliance"`` -> the set of terms; ValueError naming an unknown one."""
    terms = [t.strip().lower() for t in str(text).split(",") if t.strip()]
    for t in terms:
        if t not in MODEL_TERMS:
            raise ValueError(f"unknown model term {t!r} (use {', '.join(MODEL_TERMS)}, "
                             f"comma-separated)")
    return set(terms) - {"geometric"}


def motion_state(motors, poses):
    """Per measured pose (in the order of ``poses``): ``up`` (K, 6), the direction of each
    motor's last motion (1 positive), and ``tau`` (K,), the row's place in the motors
    file from 0 (first row) to 1 (last).

    ``motors`` is ``(pose_numbers, h)`` in the order driven (SPEC.md section 2) or a dict
    in that order.
    """
    if isinstance(motors, dict):
        numbers, h = list(motors), np.array([motors[p] for p in motors], dtype=float)
    else:
        numbers, h = list(motors[0]), np.asarray(motors[1], dtype=float)
    h = h.reshape(-1, 6)
    up_all = last_directions(h)
    row = {int(p): k for k, p in enumerate(numbers)}
    rows = np.array([row.get(int(p), 0) for p in poses])
    tau = rows / max(len(numbers) - 1, 1)
    return up_all[rows], tau


@dataclass
class ModelTerms:
    """What to identify beyond the geometry, and the motion order of the data.

    ``pitch_mm``/``harmonics``: the drive model (None: no drive term);
    ``gravity`` (3,): the compliance term's gravity direction in {b} (None: none);
    ``drift``: estimate the CMM's drift; ``up`` (K, 6), ``tau`` (K,): per measured
    pose the motors' last directions and its time (:func:`motion_state`);
    ``mask`` (bool, the full layout's length): the terms' entries that are
    unknowns, the others fixed at zero (None: all; see :meth:`groups`).
    """

    up: np.ndarray
    tau: np.ndarray
    pitch_mm: float = None
    harmonics: int = 1
    gravity: np.ndarray = None
    drift: bool = False
    mask: np.ndarray = None

    @property
    def drive_count(self):
        return 0 if self.pitch_mm is None else 6 * (2 + 2 * self.harmonics)

    @property
    def compliance_count(self):
        return 0 if self.gravity is None else ComplianceModel.PER_MODEL

    @property
    def layout_count(self):
        """Entries of the full layout: drive, compliance, drift."""
        return self.drive_count + self.compliance_count + (DRIFT_UNKNOWNS if self.drift else 0)

    @property
    def active(self):
        return (np.ones(self.layout_count, dtype=bool) if self.mask is None
                else np.asarray(self.mask, dtype=bool))

    @property
    def count(self):
        """Unknowns beyond the 57."""
        return int(np.count_nonzero(self.active))

    def names(self):
        out = []
        for name, (lo, hi) in self.spans().items():
            if hi > lo and self.active[lo:hi].any():
                out.append(name)
        return out

    def spans(self):
        """{term: (first, end)} in the full layout."""
        a = self.drive_count
        b = a + self.compliance_count
        return {"drive": (0, a), "compliance": (a, b), "drift": (b, self.layout_count)}

    def groups(self):
        """Entries tested together for significance: per motor its scale, its lead error
        (all harmonics) and its backlash; the compliance term; the drift."""
        out = []
        if self.pitch_mm is not None:
            per = 2 + 2 * self.harmonics
            for i in range(6):
                out += [(f"motor {i + 1} scale", [i * per]),
                        (f"motor {i + 1} lead error", list(range(i * per + 1, i * per + per - 1))),
                        (f"motor {i + 1} backlash", [i * per + per - 1])]
        lo, hi = self.spans()["compliance"]
        if hi > lo:
            out.append(("compliance x load", list(range(lo, hi))))
        lo, hi = self.spans()["drift"]
        if hi > lo:
            out.append(("CMM drift", list(range(lo, hi))))
        return out

    def with_mask(self, mask):
        return ModelTerms(self.up, self.tau, self.pitch_mm, self.harmonics, self.gravity,
                          self.drift, np.asarray(mask, dtype=bool))

    def expand(self, x):
        """The full layout's entries (zeros where fixed) of a full unknown vector x."""
        out = np.zeros(self.layout_count)
        out[self.active] = np.asarray(x, dtype=float)[UNKNOWNS:UNKNOWNS + self.count]
        return out

    def start(self):
        return np.zeros(self.count)

    def labels(self):
        return [label for label, on in zip(self.layout_labels(), self.active) if on]

    def layout_labels(self):
        out = []
        if self.pitch_mm is not None:
            out += DriveModel.zero(self.pitch_mm, self.harmonics).labels()
        if self.gravity is not None:
            out += ComplianceModel.labels()
        if self.drift:
            out += [f"CMM drift {a}" for a in "xyz"] + [f"CMM drift rotation about {a}"
                                                        for a in "xyz"]
        return out

    def split(self, x):
        """(DriveModel or None, ComplianceModel or None, drift (6,) or None) of the full x."""
        x = self.expand(x)
        c = 0
        drive = compliance = drift = None
        if self.pitch_mm is not None:
            drive = DriveModel.from_vector(x[c:c + self.drive_count], self.pitch_mm,
                                           self.harmonics)
            c += self.drive_count
        if self.gravity is not None:
            compliance = ComplianceModel.from_vector(x[c:c + self.compliance_count],
                                                     self.gravity)
            c += self.compliance_count
        if self.drift:
            drift = np.asarray(x[c:c + DRIFT_UNKNOWNS], dtype=float)
        return drive, compliance, drift

    def model(self, h, data, dominant, free, signs, stroke=None):
        return ExtendedModel(self, h, data, dominant, free, signs, stroke)


class ExtendedModel(FullModel):
    """The full method's model with the :class:`ModelTerms` (module docstring).

    ``self.h`` is the rigid-equivalent carriage displacement of the last
    evaluation (commands through the drive model, shifted by the links'
    shortening); ``self.commands`` the displacements of the motors file.
    """

    def __init__(self, terms, h, data, dominant, free, signs, stroke=None):
        super().__init__(h, data, dominant, free, signs, stroke)
        self.terms = terms
        self.commands = self.h.copy()

    def carriages(self, x):
        drive, _, _ = self.terms.split(x)
        return self.commands if drive is None else drive.carriage(self.commands, self.terms.up)

    def effective(self, x, T):
        """Rigid-equivalent displacements (K, 6) at poses T: carriages + the shortening's shift."""
        c = self.carriages(x)
        _, compliance, _ = self.terms.split(x)
        if compliance is None:
            return c
        params = self.params(x)
        return c + length_change_to_displacement(params, T, c, compliance.shortening(params, T))

    def poses(self, x, T0=None):
        params = self.params(x)
        c = self.carriages(x)
        self.h = c
        T = kinematics.forward_kinematics(params, c, T0=T0, tol=1e-12)
        if self.terms.gravity is not None:
            for _ in range(LOADED_ITERATIONS):
                self.h = self.effective(x, T)
                T = kinematics.forward_kinematics(params, self.h, T0=T, tol=1e-12)
        return T

    def _point_geometry(self, x, mTb, T):
        y, R, Rn, q = super()._point_geometry(x, mTb, T)
        _, _, drift = self.terms.split(x)
        if drift is not None:
            # mTb(tau) = mTb . E(tau): y -> E^-1 y = R_E^T (y - tau dt).
            tau = self.terms.tau[self.data.pose]
            R_E = Rotation.from_rotvec(tau[:, None] * drift[3:]).as_matrix()
            y = np.einsum("mba,mb->ma", R_E, y - tau[:, None] * drift[:3])
            q = y - T[self.data.pose, :3, 3]
        return y, R, Rn, q

    def evaluate(self, x, mTb, T, jacobian=True):
        self.h = self.effective(x, T)
        if not jacobian:
            return super().evaluate(x, mTb, T, jacobian=False)
        r, J = super().evaluate(x, mTb, T)
        return r, np.hstack([J, self.extra_jacobian(x, mTb, T)])

    def term_pose_derivatives(self, x, T):
        """d(pose twist)/d(drive and compliance entries) (K, 6, drive + compliance count),
        full layout, at fixed commands (see module docstring)."""
        params = self.params(x)
        drive, compliance, _ = self.terms.split(x)
        e, M = self._closures(params, T)
        along = np.einsum("kia,ia->ki", e, params.u)                     # e_i . u_i (K, 6)
        blocks = [np.zeros((len(T), 6, 0))]
        if drive is not None:
            # Pose per unknown of motor i: M[:, :, i] (e_i . u_i) d carriage_i / d unknown.
            cols = drive.columns(self.commands, self.terms.up)            # (K, 6, per)
            blocks.append(np.einsum("kti,ki,kip->ktip", M, along, cols).reshape(len(T), 6, -1))
        if compliance is not None:
            delta, dcols = compliance.shortening_and_columns(params, T)
            _, slope = length_change_to_displacement(params, T, self.carriages(x), delta,
                                                     slope=True)
            blocks.append(np.einsum("kti,ki,kip->ktp", M, along * slope, dcols))
        return np.concatenate(blocks, axis=2)

    def extra_jacobian(self, x, mTb, T):
        """d r / d(the terms' unknowns) (m, count), at poses T (see module docstring)."""
        d = self.data
        _, _, drift = self.terms.split(x)
        y, _, Rn, q = self._point_geometry(x, mTb, T)
        D = self.term_pose_derivatives(x, T)
        blocks = [through_poses(self._twist_rows(Rn, q), D, d.pose)]
        if drift is not None:
            tau = self.terms.tau[d.pose][:, None]
            blocks.append(np.hstack([-Rn * tau, -np.cross(y, Rn) * tau]))
        return np.hstack(blocks)[:, self.terms.active]

    def motor_scale_jacobian(self, x, mTb, T):
        """Scale errors of the commands (as the geometric model's test), through the drives."""
        params = self.params(x)
        e, M = self._closures(params, T)
        along = np.einsum("kia,ia->ki", e, params.u) * self.commands
        _, _, Rn, q = self._point_geometry(x, mTb, T)
        D = M * along[:, None, :]
        return through_poses(self._twist_rows(Rn, q), D, self.data.pose)


def term_results(terms, x, covariance):
    """The identified terms in words and their standard deviations, JSON-ready, and the
    model objects: ``(summary dict, {json key: model dict})``."""
    std = np.sqrt(np.maximum(np.diag(covariance), 0.0))
    drive, compliance, drift = terms.split(x)
    sdrive, scompliance, sdrift = terms.split(std)
    summary, keys = {}, {}
    fixed = [label for label, on in zip(terms.layout_labels(), terms.active) if not on]
    if fixed:
        summary["fixed_at_zero"] = fixed
    if drive is not None:
        summary["drive"] = {"pitch_mm": drive.pitch_mm}
        for name, unit, factor in (("scale", "ppm", 1e6), ("sin", "um", 1e3),
                                   ("cos", "um", 1e3), ("backlash", "um", 1e3)):
            key = name if name in ("scale", "backlash") else "lead_" + name
            summary["drive"][f"{key}_{unit}"] = (getattr(drive, name) * factor).tolist()
            summary["drive"][f"{key}_std_{unit}"] = (getattr(sdrive, name) * factor).tolist()
        keys["drive_model"] = drive.to_dict()
        keys["drive_model_std"] = sdrive.to_dict()["motors"]
    if compliance is not None:
        summary["compliance"] = {
            "kappa_um": (compliance.kappa * 1e3).tolist(),
            "kappa_std_um": (scompliance.kappa * 1e3).tolist(),
            "centre_of_mass_mm": compliance.centre.tolist(),
            "centre_of_mass_std_mm": scompliance.centre.tolist(),
            "gravity": compliance.gravity.tolist(),
            "note": "only compliance x load products are identifiable: kappa_i is link i's "
                    "compliance (um/N) times the load's weight (N)"}
        keys["compliance_model"] = compliance.to_dict()
    if drift is not None:
        size = float(np.linalg.norm(drift[:3]))
        summary["drift"] = {"dt_um": (drift[:3] * 1e3).tolist(),
                            "dt_std_um": (sdrift[:3] * 1e3).tolist(),
                            "w_urad": (drift[3:] * 1e6).tolist(),
                            "w_std_urad": (sdrift[3:] * 1e6).tolist(),
                            "size_um": size * 1e3,
                            "note": "the CMM-to-base transform's drift over the session "
                                    "(first to last row of the motors file), estimated and "
                                    "removed"}
    return summary, keys


def model_pose_sensitivity(model, x, T):
    """d(pose twist)/d(unknowns) (K, 6, n) at fixed commands, every unknown of the fit
    (frame, plane and drift columns zero: they do not move the robot)."""
    model.h = model.effective(x, T)
    D = np.zeros((len(T), 6, UNKNOWNS + model.terms.layout_count))
    D[:, :, :ROBOT_UNKNOWNS] = model.pose_derivatives(x, T)
    terms = model.term_pose_derivatives(x, T)
    D[:, :, UNKNOWNS:UNKNOWNS + terms.shape[2]] = terms
    return D[:, :, np.concatenate([np.ones(UNKNOWNS, dtype=bool), model.terms.active])]


__all__ = ["ModelTerms", "ExtendedModel", "MODEL_TERMS", "parse_model", "motion_state",
           "term_results", "model_pose_sensitivity"]
