"""The digital twin beyond its geometry: drive errors, gravity compliance, CMM drift.

A real robot's ball screws do not put the carriages where the controller
says, its links give under the platform's load, and the CMM's view of the
base drifts as the room warms. :class:`EffectsTwin` is a
:class:`~ThreePlanesWorkbench.engine.simulate.twin.DigitalTwin` with any of the three,
so the models that estimate them (engine/robot/drive_model.py,
engine/robot/compliance.py, engine/identify/models.py) have a truth to be
compared with, and users can rehearse.

Independence: each effect is written in its own terms here, not with the
estimators' code: the drives as amplitude and phase (the estimators use sine
and cosine terms), the backlash as half a dead band either side, the loaded
pose by scipy's ``least_squares`` with the statics solved inside the
residual (exact, where the estimators shift the carriages).

Motion order (SPEC.md section 2): rows of commands are driven in order,
starting from home reached moving in the negative direction of every
track; :meth:`EffectsTwin.true_pose` of a (K, 6) array is that sequence.
"""

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from ThreePlanesWorkbench.engine.measure.rotations import make_transform
from ThreePlanesWorkbench.engine.simulate.twin import DigitalTwin, make_twin
from ThreePlanesWorkbench.engine.simulate.twin_kinematics import SOLVE_TOLERANCE_MM

#: The twin's default magnitudes: scale 0.15 %, periodic lead error 1.5-3 um
#: at a 5 mm pitch, backlash 4-8 um ...
SCREW_PITCH_MM = 5.0
SCALE_ERROR = 1.5e-3
LEAD_ERROR_UM = (1.5, 3.0)
BACKLASH_UM = (4.0, 8.0)
#: ... link compliance 1.2-2.8 um/N, a 150 N load off the platform's origin,
#: gravity along -Y_b (the paper's set-up).
COMPLIANCE_UM_PER_N = (1.2, 2.8)
LOAD_N = 150.0
CENTRE_OF_MASS_MM = 30.0
GRAVITY = (0.0, -1.0, 0.0)


@dataclass
class TwinDrives:
    """True drive errors: carriage = c (1 + scale) + sum_k A_k sin(2 pi k c / p + phase_k)
    + backlash/2 x (direction of the last motion, +1 or -1), measured from home.

    ``scale`` (6,), ``amplitude_mm`` and ``phase_rad`` (6, H), ``backlash_mm`` (6,).
    """

    pitch_mm: float
    scale: np.ndarray
    amplitude_mm: np.ndarray
    phase_rad: np.ndarray
    backlash_mm: np.ndarray

    def _raw(self, c, direction):
        k = np.arange(1, self.amplitude_mm.shape[1] + 1)
        angle = 2.0 * np.pi * c[..., None] * k / self.pitch_mm + self.phase_rad
        return (c * (1.0 + self.scale) + np.sum(self.amplitude_mm * np.sin(angle), axis=-1)
                + 0.5 * self.backlash_mm * direction)

    def carriage(self, commands):
        """True carriage displacements (K, 6) mm of commands driven in row order from home."""
        c = np.atleast_2d(np.asarray(commands, dtype=float))
        direction = np.empty_like(c)
        state = -np.ones(c.shape[1])          # home is reached moving negative
        last = np.zeros(c.shape[1])
        for k in range(len(c)):
            state = np.where(c[k] > last, 1.0, np.where(c[k] < last, -1.0, state))
            direction[k] = state
            last = c[k]
        home = self._raw(np.zeros(c.shape[1]), -np.ones(c.shape[1]))
        return self._raw(c, direction) - home

    def to_dict(self):
        return {"pitch_mm": self.pitch_mm, "scale": self.scale.tolist(),
                "amplitude_mm": self.amplitude_mm.tolist(), "phase_rad": self.phase_rad.tolist(),
                "backlash_mm": self.backlash_mm.tolist()}


@dataclass
class TwinLoad:
    """True load: link compliance (6,) mm/N, weight N along the unit ``gravity`` (in {b}),
    centre of mass (3,) mm in {p}."""

    compliance_mm_per_n: np.ndarray
    weight_n: float
    centre_mm: np.ndarray
    gravity: np.ndarray

    def forces(self, truth, R, t, h):
        """Axial link forces (6,) N (compression positive) at the pose (R, t), carriages h."""
        rho = truth.P @ R.T
        v = rho + t - truth.B - h[:, None] * truth.u
        e = v / np.linalg.norm(v, axis=1, keepdims=True)
        lines = np.hstack([e, np.cross(rho, e)])               # row i: link i's line
        g = self.gravity * self.weight_n
        wrench = np.concatenate([g, np.cross(R @ self.centre_mm, g)])
        return np.linalg.solve(lines.T, -wrench)

    def to_dict(self):
        return {"compliance_mm_per_n": self.compliance_mm_per_n.tolist(),
                "weight_n": self.weight_n, "centre_mm": self.centre_mm.tolist(),
                "gravity": self.gravity.tolist(),
                "compliance_x_load_mm": (self.compliance_mm_per_n * self.weight_n).tolist()}


@dataclass
class TwinDrift:
    """The CMM's view of the base drifting linearly over the session: at the k-th of K
    measured poses, mTb(k) = mTb . [exp(tau w), tau dt] with tau = k / (K - 1).
    ``dt_mm`` (3,) and ``w_rad`` (3,) are the whole session's drift, in {b}."""

    dt_mm: np.ndarray
    w_rad: np.ndarray

    def to_dict(self):
        return {"dt_mm": self.dt_mm.tolist(), "w_rad": self.w_rad.tolist()}


@dataclass
class EffectsTwin(DigitalTwin):
    """A :class:`DigitalTwin` with drive errors, a load on compliant links and CMM drift,
    each optional (None: absent)."""

    drives: TwinDrives = None
    load: TwinLoad = None
    drift: TwinDrift = None
    _free_lengths: np.ndarray = field(default=None, repr=False)

    def carriages(self, commands):
        """True carriage displacements (K, 6) of commands driven in row order from home."""
        c = np.atleast_2d(np.asarray(commands, dtype=float))
        return c if self.drives is None else self.drives.carriage(c)

    def true_pose(self, h, T0=None):
        """True bTp of commands ``h``: (6,) one move from home, (K, 6) a sequence from home."""
        h = np.asarray(h, dtype=float)
        single = h.ndim == 1
        carriage = self.carriages(h)
        if self.load is None:
            poses = DigitalTwin.true_pose(self, carriage, T0)
        else:
            poses = np.array([self._loaded_pose(row, T0) for row in carriage])
        return poses[0] if single else poses

    def free_lengths(self):
        """Unloaded link lengths (6,) mm: the truth's lengths are those at home under the load."""
        if self._free_lengths is None:
            f = self.load.forces(self.truth, np.eye(3), np.zeros(3), np.zeros(6))
            self._free_lengths = self.truth.l + self.load.compliance_mm_per_n * f
        return self._free_lengths

    def _loaded_pose(self, carriage, T0=None):
        truth, load, free = self.truth, self.load, self.free_lengths()

        def residual(x):
            R = Rotation.from_rotvec(x[3:]).as_matrix()
            joints = truth.P @ R.T + x[:3]
            v = joints - truth.B - carriage[:, None] * truth.u
            f = load.forces(truth, R, x[:3], carriage)
            return np.linalg.norm(v, axis=1) - (free - load.compliance_mm_per_n * f)

        rigid = DigitalTwin.true_pose(self, carriage, T0)
        x0 = np.concatenate([rigid[:3, 3], Rotation.from_matrix(rigid[:3, :3]).as_rotvec()])
        sol = least_squares(residual, x0, xtol=1e-15, ftol=1e-15, gtol=1e-15, method="lm")
        worst = np.max(np.abs(residual(sol.x)))
        if not worst < SOLVE_TOLERANCE_MM:
            raise RuntimeError(f"twin: the loaded links do not close (residual {worst:.3g} mm)")
        return make_transform(Rotation.from_rotvec(sol.x[3:]).as_matrix(), sol.x[:3])

    def cmm_frames(self, count):
        if self.drift is None:
            return DigitalTwin.cmm_frames(self, count)
        tau = np.arange(count) / max(count - 1, 1)
        motion = np.tile(np.eye(4), (count, 1, 1))
        motion[:, :3, :3] = Rotation.from_rotvec(tau[:, None] * self.drift.w_rad).as_matrix()
        motion[:, :3, 3] = tau[:, None] * self.drift.dt_mm
        return self.mTb @ motion

    def effects_truth(self):
        out = {}
        for name in ("drives", "load", "drift"):
            effect = getattr(self, name)
            if effect is not None:
                out["twin_" + name] = effect.to_dict()
        return out


def random_drives(rng, pitch_mm=SCREW_PITCH_MM, scale=SCALE_ERROR, lead_um=LEAD_ERROR_UM,
                  backlash_um=BACKLASH_UM, harmonics=1):
    """Drive errors of the default magnitudes: scale +-``scale`` (random sign), lead error
    amplitude uniform in ``lead_um`` at a random phase (a second harmonic of half that, when
    ``harmonics`` is 2), backlash uniform in ``backlash_um``."""
    amplitude = rng.uniform(*lead_um, (6, 1)) * 1e-3
    if harmonics == 2:
        amplitude = np.hstack([amplitude, 0.5 * rng.uniform(*lead_um, (6, 1)) * 1e-3])
    return TwinDrives(pitch_mm, scale * rng.choice([-1.0, 1.0], 6), amplitude,
                      rng.uniform(-np.pi, np.pi, amplitude.shape),
                      rng.uniform(*backlash_um, 6) * 1e-3)


def random_load(rng, compliance_um_per_n=COMPLIANCE_UM_PER_N, weight_n=LOAD_N,
                centre_mm=CENTRE_OF_MASS_MM, gravity=GRAVITY):
    """A load of the default magnitudes: compliance uniform in the range per link, the
    centre of mass ``centre_mm`` from the platform's origin in a random direction."""
    direction = rng.normal(size=3)
    return TwinLoad(rng.uniform(*compliance_um_per_n, 6) * 1e-3, float(weight_n),
                    centre_mm * direction / np.linalg.norm(direction),
                    np.asarray(gravity, dtype=float) / np.linalg.norm(gravity))


def random_drift(rng, size_um):
    """A drift of ``size_um`` (translation over the session) in a random direction, with a
    rotation moving a point 100 mm away by as much."""
    a, b = rng.normal(size=3), rng.normal(size=3)
    return TwinDrift(size_um * 1e-3 * a / np.linalg.norm(a),
                     size_um * 1e-3 / 100.0 * b / np.linalg.norm(b))


def make_effects_twin(seed=0, drives=None, load=None, drift=None, **twin_options):
    """:func:`~ThreePlanesWorkbench.engine.simulate.twin.make_twin` of ``seed`` with the effects given
    (:class:`TwinDrives`, :class:`TwinLoad`, :class:`TwinDrift` or None); the geometry, CMM
    frame, planes and noise are those of the plain twin of the same seed."""
    base = make_twin(seed=seed, **twin_options)
    fields = {name: getattr(base, name) for name in
              ("nominal", "truth", "mTb", "plane_normals", "noise_um", "points_per_plane",
               "layout", "rng", "seed")}
    return EffectsTwin(drives=drives, load=load, drift=drift, **fields)


__all__ = ["EffectsTwin", "TwinDrives", "TwinLoad", "TwinDrift", "make_effects_twin",
           "random_drives", "random_load", "random_drift", "SCREW_PITCH_MM", "GRAVITY"]
