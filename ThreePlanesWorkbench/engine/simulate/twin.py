"""A digital twin of the robot on the CMM: a truth that the estimators never see.

The twin is a six-track robot whose TRUE geometry differs from the nominal by
the paper's magnitudes, standing somewhere on the CMM's table, with three
non-perpendicular planes machined on its platform (``plane_corner``), and a
CMM that touches a few points on each plane with about 1 um of noise. Tests,
benchmarks and the demo measure it like a real robot and compare what the
estimators find with the truth. Its true poses and the motors for a pose come
from its own kinematics (``twin_kinematics``), not the estimators'.

Frames and units (SPEC.md section 1): mm, {m} the CMM's frame, {b} the base
frame = the platform frame at home (h = 0), {p} the platform frame defined
by the planes: alpha is z = 0 with outward normal +z, beta contains the x
axis, gamma passes through the origin. The three planes are the faces of a
convex corner at the origin of {p} (material on the side where n . x < 0 for
all three), so every outward normal points away from the other two faces.
"""

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from ThreePlanesWorkbench.engine.measure.rotations import make_transform, matrix_to_pose
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.engine.robot.params import RobotParameters
from ThreePlanesWorkbench.engine.simulate.plane_corner import (BETA_TILT_DEG, GAMMA_NORMAL,
                                                               LAYOUTS, PATCH_RANGE_MM,
                                                               PATTERN_JITTER,
                                                               PLANE_DESIGN_SIGMA_DEG,
                                                               beta_normal, corner_edges,
                                                               probe_pattern)
from ThreePlanesWorkbench.engine.simulate.twin_kinematics import (closed_form_motors, solve_pose,
                                                                  solve_poses)
from ThreePlanesWorkbench.core.points import PLANE_NAMES, Measurements, PlanePoints

#: Perturbations of the truth from the nominal (1 sigma), after the paper's
#: Table I: joint positions ~1-2 mm, track directions a few mrad, lengths 0.5 mm.
JOINT_SIGMA_MM = 1.0
TRACK_TILT_SIGMA_RAD = 3e-3
LENGTH_SIGMA_MM = 0.5


@dataclass
class DigitalTwin:
    """A robot with a known truth on a simulated CMM.

    Attributes
    ----------
    nominal : RobotParameters
        What the user believes (the embedded default unless given).
    truth : RobotParameters
        The real geometry; closes at home (|P_i - B_i| = l_i), so h = 0 gives bTp = I.
    mTb : ndarray (4, 4)
        The base frame in the CMM frame (mm).
    plane_normals : ndarray (3, 3)
        True outward unit normals of alpha, beta, gamma in {p}; all three
        planes pass through the origin of {p}.
    noise_um : float
        Standard deviation (um) of the CMM's error on each coordinate of a point.
    points_per_plane : int
        Points the CMM touches on each plane at each pose.
    layout : str
        Where on each face's patch they are: ``"spread"`` (a CMM program's
        :func:`probe_pattern`, jittered by :data:`PATTERN_JITTER` per pose) or
        ``"random"`` (uniform on the patch, sometimes nearly collinear).
    rng : numpy.random.Generator
        Source of the measurement noise and of the random poses.
    seed : int or None
        The seed :func:`make_twin` built the twin from (written to truth.json).
    injected_outliers : list
        ``(pose, plane, index)`` of the mis-touched points of the last :meth:`measure`.
    """

    nominal: RobotParameters
    truth: RobotParameters
    mTb: np.ndarray
    plane_normals: np.ndarray
    noise_um: float = 1.0
    points_per_plane: int = 4
    layout: str = "spread"
    rng: np.random.Generator = field(default_factory=np.random.default_rng)
    seed: int = None
    injected_outliers: list = field(default_factory=list)

    @property
    def edges(self):
        """Edge directions of the corner in {p}, see :func:`corner_edges`."""
        return corner_edges(self.plane_normals)

    # -- kinematics of the truth (own code, see module docstring) -------------
    def true_pose(self, h, T0=None):
        """True bTp for motor displacements ``h`` (6,) -> (4, 4), or (K, 6) -> (K, 4, 4).

        :func:`solve_pose` of the truth for each row (:func:`solve_poses`, all at
        once), each started from ``T0`` (default home, which reaches every pose of
        the +-8 mm / +-4 deg workspace).
        """
        h = np.asarray(h, dtype=float)
        if h.ndim == 1:
            return solve_pose(self.truth, h, T0)
        return solve_poses(self.truth, h, T0)

    def motors_for(self, poses, params=None):
        """Motor displacements (K, 6) that put ``params`` (default: the nominal) at ``poses``.

        ``poses`` are pose vectors (K, 6) (mm, degrees) or transforms
        (K, 4, 4). This is what the robot's controller does with the model it
        has: with the nominal, the robot misses the desired poses by the
        nominal's errors. The root kept is the one on the home side of each
        platform joint (SPEC's branch rule). Raises ``ValueError`` if a
        pose cannot be reached.
        """
        h = closed_form_motors(poses, self.nominal if params is None else params)
        if np.any(np.isnan(h)):
            k, i = np.argwhere(np.isnan(h))[0]
            raise ValueError(f"twin: pose {k} is out of reach of link {i + 1}")
        return h

    def random_poses(self, k, translation=8.0, rotation=4.0, rng=None):
        """``k`` desired poses (k, 6) (mm, degrees), uniform in +-translation / +-rotation.

        Poses the nominal or the true robot could not reach within the strokes
        are drawn again.
        """
        rng = self.rng if rng is None else rng
        limit = np.array([translation] * 3 + [rotation] * 3, dtype=float)
        out = np.zeros((0, 6))
        for _ in range(100):
            if len(out) >= k:
                break
            trial = rng.uniform(-1.0, 1.0, (2 * k, 6)) * limit
            ok = np.ones(len(trial), dtype=bool)
            for params in (self.nominal, self.truth):
                h = closed_form_motors(trial, params)
                if params.stroke is not None:
                    ok &= np.all((h >= params.stroke[:, 0]) & (h <= params.stroke[:, 1]), axis=1)
                ok &= np.all(np.isfinite(h), axis=1)
            out = np.vstack([out, trial[ok]])
        if len(out) < k:
            raise ValueError(f"twin: could not draw {k} reachable poses within "
                             f"+-{translation} mm / +-{rotation} deg")
        return out[:k]

    def calibration_motors(self, k, translation=8.0, rotation=4.0, rng=None):
        """Displacements (k + 1, 6) of a calibration campaign: home (zeros) first,
        then the nominal's displacements for ``k`` random desired poses."""
        desired = self.random_poses(k, translation, rotation, rng)
        return np.vstack([np.zeros((1, 6)), self.motors_for(desired)])

    # -- the CMM ----------------------------------------------------------------
    def cmm_frames(self, count):
        """mTb (count, 4, 4) while the CMM measures each of ``count`` poses in turn: the
        same transform throughout (a drifting twin, engine/simulate/twin_effects.py, moves it)."""
        return np.broadcast_to(self.mTb, (count, 4, 4))

    def effects_truth(self):
        """Further keys of truth.json: the truth of effects beyond the geometry (none here)."""
        return {}

    def measure(self, h_list, outliers=0, outlier_um=30.0, rng=None):
        """Probe points of the three planes at each displacement row of ``h_list`` (K, 6).

        Pose numbers are 0..K-1 in the order of ``h_list`` (a row of zeros is a
        home measurement). On each plane ``points_per_plane`` points are placed
        on the face's patch (:data:`PATCH_RANGE_MM` from the corner along both
        edges) by :attr:`layout`: the jittered :func:`probe_pattern` or
        uniformly at random; then moved to {m} through the true pose and
        ``mTb``, and given Gaussian noise of ``noise_um`` per coordinate. ``ijk`` is the
        true outward normal in {m} (the probe's approach is along -ijk).

        ``outliers`` points, chosen at random, are mis-touched: displaced by
        ``outlier_um`` (random sign) along the normal; they are listed in
        :attr:`injected_outliers`.
        """
        rng = self.rng if rng is None else rng
        h_list = np.atleast_2d(np.asarray(h_list, dtype=float))
        edges = self.edges
        lo, hi = PATCH_RANGE_MM
        n = self.points_per_plane
        if self.layout not in LAYOUTS:
            raise ValueError(f"twin: unknown probe layout {self.layout!r} "
                             f"(one of {', '.join(LAYOUTS)})")
        pattern = probe_pattern(n) if self.layout == "spread" else None
        out = Measurements()
        mTp_all = self.cmm_frames(len(h_list)) @ self.true_pose(h_list)
        for pose, mTp in enumerate(mTp_all):
            R, t = mTp[:3, :3], mTp[:3, 3]
            for k, name in enumerate(PLANE_NAMES):
                # Both layouts draw the same (n, 2) uniforms, so the noise and
                # the mis-touches that follow are the same for both.
                if pattern is None:
                    s = rng.uniform(lo, hi, (n, 2))
                else:
                    fraction = pattern + rng.uniform(-PATTERN_JITTER, PATTERN_JITTER, (n, 2))
                    s = lo + fraction * (hi - lo)
                local = s[:, :1] * edges[k, 0] + s[:, 1:] * edges[k, 1]   # on the face, {p}
                xyz = local @ R.T + t + rng.normal(0.0, self.noise_um * 1e-3, (n, 3))
                ijk = np.tile(R @ self.plane_normals[k], (n, 1))
                out.add(PlanePoints(pose=pose, label=name, xyz=xyz, ijk=ijk,
                                    source="twin"))
        self.injected_outliers = []
        if outliers:
            picks = rng.choice(len(h_list) * 3 * n, size=outliers, replace=False)
            for flat in sorted(picks):
                plane = out.planes[flat // n]
                index = int(flat % n)
                sign = rng.choice([-1.0, 1.0])
                plane.xyz[index] += sign * outlier_um * 1e-3 * plane.ijk[index]
                self.injected_outliers.append((plane.pose, plane.label, index))
        return out

    # -- a campaign ---------------------------------------------------------------
    def campaign(self, h_list, outliers=0, outlier_um=30.0):
        """A measurement campaign at the motor displacements ``h_list`` (K x 6, mm):
        :meth:`measure` with ``outliers`` points mis-touched by ``outlier_um`` (um),
        with the true poses and the truth to compare with.

        The truth is the true parameters plus keys ``mTb`` (4x4 rows),
        ``plane_normals`` (in {p}), ``noise_um``, ``seed``, ``layout``,
        ``injected_outliers`` and the effects' own (:meth:`effects_truth`): what
        ``simulate`` writes to truth.json (``usecases.simulated_campaign``).
        """
        h_list = np.atleast_2d(np.asarray(h_list, dtype=float))
        measurements = self.measure(h_list, outliers=outliers, outlier_um=outlier_um)
        truth = self.truth.copy()
        truth.extra.update({"mTb": self.mTb.tolist(),
                            "plane_normals": self.plane_normals.tolist(),
                            "noise_um": self.noise_um, "seed": self.seed,
                            "layout": self.layout,
                            "injected_outliers": [list(o) for o in self.injected_outliers]})
        truth.extra.update(self.effects_truth())
        return SimulatedCampaign(measurements=measurements, poses=np.arange(len(h_list)),
                                 h=h_list, true_poses=matrix_to_pose(self.true_pose(h_list)),
                                 nominal=self.nominal, truth=truth)


@dataclass
class SimulatedCampaign:
    """What :meth:`DigitalTwin.campaign` measured: the SPEC's files' contents.

    ``measurements`` the probe points (``core.points.Measurements``), ``poses``
    the pose numbers 0..K-1, ``h`` (K, 6) their motor displacements (mm),
    ``true_poses`` (K, 6) the true bTp of each as pose vectors (mm, degrees),
    ``nominal`` and ``truth`` (``RobotParameters``, the truth with the twin's keys).
    """

    measurements: Measurements
    poses: np.ndarray
    h: np.ndarray
    true_poses: np.ndarray
    nominal: RobotParameters
    truth: RobotParameters


def perturbed_truth(nominal, rng, joint_sigma=JOINT_SIGMA_MM, tilt_sigma=TRACK_TILT_SIGMA_RAD,
                    length_sigma=LENGTH_SIGMA_MM):
    """A true geometry near ``nominal`` that still closes at home.

    P_i and B_i move by ``joint_sigma`` (mm, per coordinate), u_i tilts by
    ``tilt_sigma`` (rad, about two axes across it), l_i changes by
    ``length_sigma`` (mm); then B_i slides along its true track to where the
    link closes at home, |P_i - B_i| = l_i, on the same side as the nominal.
    """
    P = nominal.P + rng.normal(0.0, joint_sigma, (6, 3))
    B = nominal.B + rng.normal(0.0, joint_sigma, (6, 3))
    tilt = np.zeros((6, 3))
    for i in range(6):
        # A rotation vector perpendicular to u_i tilts it without spinning.
        w = rng.normal(0.0, tilt_sigma, 3)
        tilt[i] = w - (w @ nominal.u[i]) * nominal.u[i]
    u = Rotation.from_rotvec(tilt).apply(nominal.u)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    l = nominal.l + rng.normal(0.0, length_sigma, 6)
    d = P - B
    along = np.einsum("ij,ij->i", d, u)
    side = np.sign(np.einsum("ij,ij->i", nominal.P - nominal.B, nominal.u))
    disc = along ** 2 - np.einsum("ij,ij->i", d, d) + l ** 2
    # Slide B_i by s along u_i: |d - s u|^2 = l^2, root on the nominal's side.
    s = along - side * np.sqrt(disc)
    B = B + s[:, None] * u
    stroke = None if nominal.stroke is None else nominal.stroke.copy()
    return RobotParameters(P, B, u, l, stroke=stroke)


def make_twin(seed=0, noise_um=1.0, points_per_plane=4, nominal=None,
              joint_sigma=JOINT_SIGMA_MM, tilt_sigma=TRACK_TILT_SIGMA_RAD,
              length_sigma=LENGTH_SIGMA_MM, layout="spread"):
    """A reproducible :class:`DigitalTwin` from ``seed``.

    ``nominal`` defaults to :func:`~ThreePlanesWorkbench.engine.robot.nominal.default_nominal`;
    the truth is :func:`perturbed_truth` of it. The CMM frame is anywhere on the
    table: the base's origin 200-600 mm x 100-500 mm x 50-200 mm in {m},
    turned by any angle about the CMM's z and tilted by up to ~0.5 deg. The
    planes' design (:data:`BETA_TILT_DEG`, :data:`GAMMA_NORMAL`) is machined
    with ~1 deg errors, which the estimators must find. ``layout`` places the
    probe points (see :attr:`DigitalTwin.layout`); the default ``"spread"`` is
    what a real CMM program does. Raises ``ValueError`` for an unknown layout
    or fewer than 3 points per plane.
    """
    if layout not in LAYOUTS:
        raise ValueError(f"twin: unknown probe layout {layout!r} (one of {', '.join(LAYOUTS)})")
    if int(points_per_plane) < 3:
        raise ValueError(f"twin: a plane needs at least 3 probe points, not {points_per_plane}")
    rng = np.random.default_rng(seed)
    nominal = default_nominal() if nominal is None else nominal
    truth = perturbed_truth(nominal, rng, joint_sigma, tilt_sigma, length_sigma)
    yaw = rng.uniform(-np.pi, np.pi)
    tilt = rng.normal(0.0, np.radians(0.3), 2)
    R = Rotation.from_euler("ZYX", [yaw, tilt[0], tilt[1]]).as_matrix()
    t = rng.uniform([200.0, 100.0, 50.0], [600.0, 500.0, 200.0])
    beta = np.radians(BETA_TILT_DEG + rng.normal(0.0, PLANE_DESIGN_SIGMA_DEG))
    gamma = np.asarray(GAMMA_NORMAL) + rng.normal(0.0, np.radians(PLANE_DESIGN_SIGMA_DEG), 3)
    normals = np.array([[0.0, 0.0, 1.0], beta_normal(beta), gamma / np.linalg.norm(gamma)])
    return DigitalTwin(nominal=nominal, truth=truth, mTb=make_transform(R, t),
                       plane_normals=normals, noise_um=float(noise_um),
                       points_per_plane=int(points_per_plane), layout=layout, rng=rng,
                       seed=seed)


__all__ = ["DigitalTwin", "SimulatedCampaign", "make_twin", "perturbed_truth"]
