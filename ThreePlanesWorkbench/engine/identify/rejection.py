"""Which probe points the full method leaves out: the rule, the residuals it judges
(standardised by their leverage) and the report of the points left out.

After a fit, each residual is standardised by a robust scale (1.4826 x the
median absolute standardised residual) and its leverage
(``r_i / (s sqrt(1 - h_ii))``); points beyond ``reject_sigma`` are dropped
and the fit is repeated from where it stopped, re-admitting points that fit
again, until the set stops changing. The default threshold grows with the
number of points m (:func:`rejection_threshold`, Chauvenet's criterion with a
Bonferroni bound): m P(|z| > t) = :data:`FALSE_REJECTIONS`, never below
:data:`REJECT_SIGMA`, so that clean data lose no genuine point (expected
false rejections <= 0.01 per calibration; a fixed 4 sigma drops 1.5 of the
24,012 points of 2,001 poses) while a mis-touch of 10 um with 1 um noise is
still caught (t is 5.1 sigma at 24,012 points, 5.8 at 1.3 million).
The rejected points are reported with their file and line.
"""

import numpy as np
from scipy.special import ndtri

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import PLANE_NAMES
from ThreePlanesWorkbench.engine.identify.identifiability import RANK_RTOL

#: The least rejection threshold, in robust standard deviations (small point sets).
REJECT_SIGMA = 4.0
#: Expected number of genuine points rejected on clean (Gaussian) data, whatever
#: their number: the default threshold is chosen for it (:func:`rejection_threshold`).
FALSE_REJECTIONS = 0.01
#: Before the first fit, points this many robust deviations off the nominal's
#: prediction are set aside (a swapped plane label, a gross mis-touch) so that
#: they cannot drag the first fit away; they come back if they fit at the end.
PRESCREEN_SIGMA = 10.0
#: Refuse the data when more than this fraction of the points would be rejected:
#: then the data, not a few mis-touches, is wrong (plane map, motors file).
MAX_REJECTED_FRACTION = 0.1
#: Residuals below this (mm, 1 nm: under any CMM's resolution, above the forward
#: kinematics' 1e-12 mm) are numerical noise: noise-free data (a twin at 0 um)
#: converge there, and no point is rejected or warned about for deviating by less.
RESIDUAL_FLOOR_MM = 1e-6


def rejection_threshold(points, false_rejections=FALSE_REJECTIONS):
    """Rejection threshold (robust standard deviations) for ``points`` residuals.

    Chauvenet's criterion with a Bonferroni bound: the t with ``points`` x
    P(|z| > t) = ``false_rejections`` for standard normal z, so that clean data
    lose that many genuine points on average whatever their number; never below
    :data:`REJECT_SIGMA`.
    """
    return max(REJECT_SIGMA, float(-ndtri(false_rejections / (2.0 * max(points, 1)))))


def prescreened(r0):
    """The points (m,) bool kept for the first fit: residuals ``r0`` (m,) mm of the
    nominal within :data:`PRESCREEN_SIGMA` robust deviations."""
    return np.abs(r0) <= PRESCREEN_SIGMA * 1.4826 * np.median(np.abs(r0))


def points_kept(r, J, kept, reject_sigma):
    """The points (m,) bool within ``reject_sigma`` robust deviations after a fit on the
    points ``kept``, with residuals ``r`` (m,) mm and Jacobian ``J`` (m, n) of all
    points; and the SVD of :func:`standardised`, for the covariance when the set stays."""
    z, _, svd_of_kept = standardised(r, J, kept)
    robust = max(1.4826 * np.median(np.abs(z[kept])), RESIDUAL_FLOOR_MM)
    return np.abs(z) <= reject_sigma * robust, svd_of_kept


def standardised(r, J, kept):
    """Residuals over their standard deviation in units of sigma, the rank, and the
    SVD ``(U, s, Vt)`` of the kept rows of J column-scaled (as in :func:`.full.fit_full`),
    which the covariance reuses when the set of kept points stays.

    A kept point's residual has variance sigma^2 (1 - h_ii) (h_ii its leverage
    in the fit); a left-out point's, sigma^2 (1 + h) with h = J_i (J^T J)^-1 J_i^T
    (it did not pull the fit toward itself).
    """
    Jk = J[kept]
    scale = np.linalg.norm(Jk, axis=0)
    scale[scale == 0] = 1.0
    U, s, Vt = np.linalg.svd(Jk / scale, full_matrices=False)
    rank = int(np.count_nonzero(s > RANK_RTOL * s[0]))
    variance = np.empty(len(r))
    variance[kept] = 1.0 - np.sum(U[:, :rank] ** 2, axis=1)
    if not kept.all():
        # (J_i V_r / s_r)^2 summed: J_i (J^T J)^+ J_i^T of each left-out point.
        projected = (J[~kept] / scale) @ Vt[:rank].T / s[:rank]
        variance[~kept] = 1.0 + np.sum(projected ** 2, axis=1)
    return r / np.sqrt(np.maximum(variance, 1e-12)), rank, (U, s, Vt)


def outlier_records(data, r, kept):
    """The points left out (``~kept``) of the :class:`.point_data.PointData` ``data``, with
    residuals ``r`` (m,) mm: dicts of pose, plane, index, file, line and residual_um."""
    outliers = []
    for q in np.flatnonzero(~kept):
        outliers.append({"pose": int(data.pose_number[q]), "plane": PLANE_NAMES[data.plane[q]],
                         "index": int(data.index[q]), "file": data.source[q],
                         "line": data.line[q], "residual_um": float(r[q] * 1e3)})
    return outliers


def outlier_warning(outliers, reject_sigma):
    """The warning naming the first five ``outliers`` (:func:`outlier_records`), left out
    beyond ``reject_sigma`` robust deviations."""
    return (f"full method: {len(outliers)} probe point(s) do not fit the others (beyond "
            f"{reject_sigma:.3g} sigma) and were left out: "
            + "; ".join(_outlier_place(o) + f"pose {o['pose']} {o['plane']} point "
                        f"{o['index'] + 1} ({o['residual_um']:+.1f} um)" for o in outliers[:5])
            + ("; ..." if len(outliers) > 5 else ""))


def _outlier_place(outlier):
    """``file:line: `` of a rejected point, or '' when its file is not known."""
    where = str(InputError("", file=outlier["file"], line=outlier["line"]))
    return where if outlier["file"] else ""


__all__ = ["rejection_threshold", "prescreened", "points_kept", "standardised",
           "outlier_records", "outlier_warning", "REJECT_SIGMA", "FALSE_REJECTIONS",
           "PRESCREEN_SIGMA", "MAX_REJECTED_FRACTION", "RESIDUAL_FLOOR_MM"]
