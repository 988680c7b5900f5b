"""The motors' scale errors the points show beyond the 60 geometric parameters: a score
test at the full method's fit, and its warnings.
"""

from dataclasses import dataclass

import numpy as np

#: Warn when a motor's scale error (:func:`motor_scale_test`) is this many standard
#: deviations from zero: clean data give such a value with probability about 1e-6
#: per motor (t distribution of ~200 degrees of freedom). On the twin (20 poses +
#: home, 4 points per plane, 1 um) a 1 % error on one motor gave 3.6-11.8 standard
#: deviations (median 8.6) over 25 twins x 6 motors: 2 of the 150 stayed below 5,
#: designs in which the geometry absorbs all but 2-3 % of that motor's scale.
MOTOR_SCALE_SIGMA = 5.0
#: A motor's scale column with less than this fraction of its norm outside the
#: span of the geometric unknowns' columns is absorbed by the geometry: undetermined.
MOTOR_SCALE_SEPARABLE = 1e-6


@dataclass
class MotorScaleTest:
    """Scale errors of the motors the data show beyond the geometric model.

    ``estimate`` (6,) and ``std`` (6,): s_i with the motor moving (1 + s_i) h_i
    (a fraction: 0.01 is 1 %), NaN for a motor whose scale the data cannot
    tell from the geometry (it never moved, or the geometry absorbs it);
    ``z`` (6,) = |estimate| / std; ``visible`` (6,): the fraction (0-1) of the
    scale error's effect on the residuals that the geometric parameters cannot
    absorb (|Zp_i| / |Z_i|, see :func:`motor_scale_test`): the smaller, the
    less of a scale error the data show, and the less of it the calibration
    leaves in the pose errors.
    """

    estimate: np.ndarray
    std: np.ndarray
    z: np.ndarray
    visible: np.ndarray


def motor_scale_test(Z, U, r, sigma2):
    """Score test of the motors' scale errors at the geometric fit (Gauss-Newton step).

    ``Z`` (m, 6) = d r / d s (:meth:`.full_model.FullModel.motor_scale_jacobian`), ``U``
    (m, rank) an orthonormal basis of the span of the fit's Jacobian and ``r``
    (m,) its residuals (mm) on the kept points, ``sigma2`` the fit's noise
    variance (mm^2). The scale columns are
    projected out of the span of the geometric unknowns' (the geometry
    absorbs that part, so only the rest is evidence); the one-step estimate
    of the joint fit is ``s = -(Zp^T Zp)^-1 Zp^T r`` with covariance
    ``sigma2 (Zp^T Zp)^-1``. ``sigma2`` of the fit without scales is inflated
    by a real scale error, which only makes the test conservative.
    """
    Zp = Z - U @ (U.T @ Z)
    with np.errstate(invalid="ignore", divide="ignore"):
        visible = np.linalg.norm(Zp, axis=0) / np.linalg.norm(Z, axis=0)
    separable = visible > MOTOR_SCALE_SEPARABLE     # False for NaN: a motor that never moved
    estimate = np.full(Z.shape[1], np.nan)
    std = np.full(Z.shape[1], np.nan)
    if separable.any():
        Zs = Zp[:, separable]
        C = np.linalg.pinv(Zs.T @ Zs)
        estimate[separable] = -C @ (Zs.T @ r)
        std[separable] = np.sqrt(sigma2 * np.maximum(np.diag(C), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        z = np.abs(estimate) / std
    return MotorScaleTest(estimate=estimate, std=std, z=z, visible=visible)



def motor_scale_warnings(test):
    """The warnings of a :class:`MotorScaleTest`: one per motor whose scale error is more
    than :data:`MOTOR_SCALE_SIGMA` standard deviations from zero."""
    return [f"full method: motor {i + 1} moved {abs(test.estimate[i]) * 100:.3f} % "
            f"+- {test.std[i] * 100:.3f} % "
            f"{'more' if test.estimate[i] > 0 else 'less'} than its displacements "
            f"say ({test.z[i]:.0f} sigma): an error of the controller's axis scaling "
            f"(steps per mm, lead-screw pitch) that the 60 geometric parameters cannot "
            f"represent, partly absorbed into them; check axis {i + 1}'s scaling and measure "
            f"again"
            for i in np.flatnonzero(test.z > MOTOR_SCALE_SIGMA)]


__all__ = ["MotorScaleTest", "motor_scale_test", "motor_scale_warnings", "MOTOR_SCALE_SIGMA",
           "MOTOR_SCALE_SEPARABLE"]
