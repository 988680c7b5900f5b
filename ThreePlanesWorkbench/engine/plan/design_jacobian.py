"""The full method's Jacobian for poses not yet measured: what a plan of poses would determine.

:func:`full_method_jacobian` gives the planner (``engine/plan/planning.py``) the
full method's Jacobian at the nominal for given motor displacements, with
probe points laid out on the platform planes' patches as the twin's CMM
touches them: no measured data needed. :func:`design_report` is the
identifiability analysis
(:func:`ThreePlanesWorkbench.engine.identify.identifiability.analyse`) of such a plan.
"""

from dataclasses import dataclass

import numpy as np

from ThreePlanesWorkbench.engine.identify.full_model import model_of_points
from ThreePlanesWorkbench.engine.identify.identifiability import analyse
from ThreePlanesWorkbench.engine.identify.point_data import PointData
from ThreePlanesWorkbench.engine.identify.unknowns import (FRAME_UNKNOWNS, ROBOT_UNKNOWNS,
                                                           UNKNOWNS, plane_angles,
                                                           robot_from_unknowns,
                                                           to_parameter_vector_map,
                                                           track_parametrisation,
                                                           unknowns_from_robot)
from ThreePlanesWorkbench.engine.robot import kinematics
from ThreePlanesWorkbench.engine.simulate import plane_corner


@dataclass
class DesignJacobian:
    """The full method's identification Jacobian for given motor displacements.

    ``blocks`` (K, m, n): whitened residual rows (unit noise) of each pose's
    probe points against the n unknowns of the full method;
    ``to_parameters`` (60, n): d(60-vector of the robot)/d(unknowns), zero
    columns for the nuisance unknowns (CMM frame, planes); ``interest``:
    indices of the robot's unknowns (for D_s).
    """

    blocks: np.ndarray
    to_parameters: np.ndarray
    interest: np.ndarray



def design_points(points_per_plane=4, plane_normals=None):
    """Probe points (3, n, 3) in {p} laid out on the planes' patches, and the normals.

    ``plane_normals`` (3, 3) in {p} default to the twin's design
    (``plane_corner.BETA_TILT_DEG``, ``plane_corner.GAMMA_NORMAL``). The n points
    of a face are a CMM program's spread pattern (``plane_corner.probe_pattern``,
    without the jitter) on its patch (the twin's ``PATCH_RANGE_MM`` along both
    edges from the corner), so that predictions assume the layout a metrologist probes.
    """
    if plane_normals is None:
        gamma = np.asarray(plane_corner.GAMMA_NORMAL, dtype=float)
        beta = plane_corner.beta_normal(np.radians(plane_corner.BETA_TILT_DEG))
        plane_normals = np.array([[0.0, 0.0, 1.0], beta, gamma / np.linalg.norm(gamma)])
    plane_normals = np.asarray(plane_normals, dtype=float)
    edges = plane_corner.corner_edges(plane_normals)
    lo, hi = plane_corner.PATCH_RANGE_MM
    s, t = (lo + (hi - lo) * plane_corner.probe_pattern(points_per_plane)).T
    points = s[None, :, None] * edges[:, None, 0] + t[None, :, None] * edges[:, None, 1]
    return points, plane_normals


def model_jacobian(params, h, points_per_plane=4, plane_normals=None, extension=None):
    """The full method's Jacobian (K, 3 n, 57) at ``params`` for displacements ``h`` (K, 6).

    ``extension`` (engine/identify/models.ModelTerms) appends its unknowns'
    columns, at zero (the drive model's, for ``plan --model drive``).

    Rows: the points of :func:`design_points` on alpha, beta, gamma at each
    pose (mm of residual per unit of each unknown); columns as
    :func:`identify.unknowns.unknown_labels`. The CMM frame is taken as
    the base frame (the Jacobian does not depend on where the CMM is).
    Returns ``(blocks, labels, free_axes)``.
    """
    h = np.atleast_2d(np.asarray(h, dtype=float))
    points, normals = design_points(points_per_plane, plane_normals)
    dominant, free, signs = track_parametrisation(params.u)
    x = np.concatenate([unknowns_from_robot(params, free), np.zeros(FRAME_UNKNOWNS),
                        plane_angles(normals)])
    closed = robot_from_unknowns(x, dominant, free, signs, params.stroke)
    T = kinematics.forward_kinematics(closed, h)
    K, n = len(h), points_per_plane
    # Points in {m} = {b}: each plane's pattern carried by the pose.
    local = np.broadcast_to(points.reshape(1, 3 * n, 3), (K, 3 * n, 3))
    xyz = np.einsum("kab,kmb->kma", T[:, :3, :3], local) + T[:, None, :3, 3]
    data = PointData(x=xyz.reshape(-1, 3), pose=np.repeat(np.arange(K), 3 * n),
                     plane=np.tile(np.repeat(np.arange(3), n), K),
                     offset=np.zeros(K * 3 * n), pose_number=np.repeat(np.arange(K), 3 * n),
                     index=np.tile(np.arange(n), 3 * K), source=[None] * (K * 3 * n),
                     line=[None] * (K * 3 * n))
    model, x, labels = model_of_points(h, data, dominant, free, signs, params.stroke, x,
                                       extension)
    _, J = model.evaluate(x, np.eye(4), T)
    return J.reshape(K, 3 * n, len(x)), labels, (dominant, free, closed)


def full_method_jacobian(params, h, noise_um=1.0, points_per_plane=4, plane_normals=None):
    """For the planner: the whitened Jacobian as a :class:`DesignJacobian`.

    ``blocks`` (K, 3 n, 57) = :func:`model_jacobian` / sigma (sigma =
    ``noise_um`` in mm, the CMM's noise along the normal), ``to_parameters``
    (60, 57) maps the unknowns to the 60-vector (zero columns for the CMM
    frame and the planes), ``interest`` the 48 robot unknowns.
    """
    blocks, _, (dominant, free, closed) = model_jacobian(params, h, points_per_plane,
                                                         plane_normals)
    to_parameters = np.zeros((60, UNKNOWNS))
    to_parameters[:, :ROBOT_UNKNOWNS] = to_parameter_vector_map(closed, dominant, free)
    return DesignJacobian(blocks=blocks / (noise_um * 1e-3), to_parameters=to_parameters,
                          interest=np.arange(ROBOT_UNKNOWNS))


def design_report(params, h, points_per_plane=4, plane_normals=None):
    """:func:`analyse` of :func:`model_jacobian` for displacements ``h``: what a set of
    poses would determine, before measuring."""
    blocks, labels, _ = model_jacobian(params, h, points_per_plane, plane_normals)
    return analyse(blocks.reshape(-1, UNKNOWNS), labels)


__all__ = ["DesignJacobian", "design_points", "model_jacobian", "full_method_jacobian",
           "design_report"]
