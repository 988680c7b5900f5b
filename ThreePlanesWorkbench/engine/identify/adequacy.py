"""Does the model fit? The calibration's residual against what the CMM's noise allows.

After a full-method fit, the residual's standard deviation sigma (mm, along
the planes' normals, over m - rank degrees of freedom) is compared with the
CMM's own noise sigma_0, from (in this order of preference)

- a stated noise (``--cmm-noise-um``): chi-square test of SSR / sigma_0^2;
- the plane fits' own scatter (each plane of each pose fitted alone,
  :func:`plane_noise`): F test of sigma^2 / sigma_0^2, both
  estimates with their degrees of freedom.

With several home measurements, the scatter of all home poses' points about
one plane per face (``home_scatter_um``) is reported beside them: CMM noise
plus the robot's repeatability at home, including backlash (home reached
from either side) and drift, so it is a figure to read, not the test's
reference.

The model is said not to fit when the test's p-value is below
:data:`P_VALUE` and sigma exceeds sigma_0 by more than :data:`MIN_EXCESS`
(a significant but practically nil excess is not worth a warning).

Likely causes. Terms the model lacks are tried one group at a time by a
score test at the fit (their residual columns, made orthogonal to the span
of the fit's Jacobian, regressed on the residuals): each motor's scale,
backlash and (with a screw pitch) periodic lead error (engine/robot/drive_model.py)
and the CMM's drift in time (the frame's columns times the time).
The share of the residual's excess over the noise each explains names the
drives or the drift.

Pattern. Per pose, the residuals of its points are fitted by a platform
twist (the pose error the points show) and mapped to the motors by the
inverse Jacobian: ``apparent_motor_error_um`` (K, 6), what each motor would
have to be off by; plotted against each motor's displacement, coloured by
the direction of its last motion, a scale error is a slope, backlash a gap
between the colours, a lead error a wave; against time, a trend is drift.
"""

import numpy as np
from scipy import stats

from ThreePlanesWorkbench.engine.identify.identifiability import RANK_RTOL
from ThreePlanesWorkbench.engine.identify.models import ModelTerms
from ThreePlanesWorkbench.engine.identify.unknowns import UNKNOWNS
from ThreePlanesWorkbench.engine.robot import kinematics

#: A residual this unlikely under the CMM's noise alone is significant ...
P_VALUE = 1e-3
#: ... when sigma also exceeds the noise by this fraction.
MIN_EXCESS = 0.1
#: A cause is named when it explains at least this share of the excess sum of squares.
MIN_SHARE = 0.1


def noise_test(sigma, dof, noise=None, flatness=None, flatness_dof=None):
    """``(reference mm, source, p-value)`` of the residual sigma (mm) with ``dof``."""
    if noise is not None:
        chi2 = dof * sigma ** 2 / noise ** 2
        return noise, "stated CMM noise", float(stats.chi2.sf(chi2, dof))
    if flatness is not None and flatness_dof:
        return flatness, "plane fits' own scatter", float(
            stats.f.sf(sigma ** 2 / flatness ** 2, dof, flatness_dof))
    return None, None, None


def plane_noise(data, min_dof=10):
    """Pooled noise (mm) of the points about each plane's own best fit, or None.

    Independent of the robot model: sum over (pose, plane) of the TLS fit's
    SSR (smallest singular value squared of the centred points), over the sum
    of n - 3, when that is at least ``min_dof`` (outliers included, so it is
    an upper bound when there are mis-touches).
    """
    key = data.pose * 3 + data.plane
    order = np.argsort(key, kind="stable")      # each plane's points in their file order
    keys, first, counts = np.unique(key[order], return_index=True, return_counts=True)
    ssr_of = np.zeros(len(keys))
    # one stacked SVD per plane size: (planes, n, 3) centred
    for n in np.unique(counts[counts > 3]):
        groups = np.flatnonzero(counts == n)
        pts = data.x[order[first[groups, None] + np.arange(n)]]
        s = np.linalg.svd(pts - pts.mean(axis=1, keepdims=True), compute_uv=False)
        ssr_of[groups] = s[:, -1] ** 2
    ssr = 0.0
    for value in ssr_of[counts > 3].tolist():   # summed in the order of the planes' keys
        ssr += value
    dof = int(np.sum(counts[counts > 3] - 3))
    return float(np.sqrt(ssr / dof)) if dof >= min_dof else None


def _flatness_dof(data):
    key = data.pose * 3 + data.plane
    counts = np.bincount(np.unique(key, return_inverse=True)[1])
    return int(np.sum(np.maximum(counts - 3, 0)))


def home_scatter(data, home_poses, min_dof=10):
    """Scatter (mm) of the points of all home poses about one plane per face, or None
    when fewer than two homes or ``min_dof`` degrees of freedom."""
    if len(home_poses) < 2:
        return None
    ssr, dof = 0.0, 0
    at_home = np.isin(data.pose, home_poses)
    for plane in range(3):
        pts = data.x[at_home & (data.plane == plane)]
        if len(pts) > 3:
            ssr += float(np.linalg.svd(pts - pts.mean(axis=0), compute_uv=False)[-1] ** 2)
            dof += len(pts) - 3
    return float(np.sqrt(ssr / dof)) if dof >= min_dof else None


def candidate_causes(model, fit, pitch_mm=None):
    """Score tests of missing terms at the fit: list of dicts (name, kind, share, p)."""
    d = model.data
    kept = fit.kept
    r = fit.residuals[kept]
    if fit.span is not None:
        U = fit.span            # the same SVD and rank cut, done by the fit
    else:
        Jk = fit.jacobian
        scale = np.linalg.norm(Jk, axis=0)
        scale[scale == 0] = 1.0
        U, s, _ = np.linalg.svd(Jk / scale, full_matrices=False)
        U = U[:, s > RANK_RTOL * s[0]]
    up, tau = model.terms.up, model.terms.tau
    groups = []
    probe = ModelTerms(up, tau, pitch_mm=pitch_mm if pitch_mm else 1.0, drift=True)
    probe_model = probe.model(model.commands, d, model.dominant, model.free, model.signs)
    x = np.concatenate([fit.unknowns[:UNKNOWNS], np.zeros(probe.count)])
    T = fit.poses
    probe_model.h = model.h
    Z = probe_model.extra_jacobian(x, fit.mTb, T)[kept]
    per = 4
    for i in range(6):
        groups.append((f"motor {i + 1}'s scale", "drives", Z[:, i * per:i * per + 1]))
        if pitch_mm:
            groups.append((f"motor {i + 1}'s lead error at the {pitch_mm:g} mm pitch", "drives",
                           Z[:, i * per + 1:i * per + 3]))
        groups.append((f"motor {i + 1}'s backlash", "drives", Z[:, i * per + 3:i * per + 4]))
    if np.ptp(tau) > 0:
        groups.append(("the CMM's drift in time", "drift", Z[:, 6 * per:]))
    ssr = float(r @ r)
    out = []
    for name, kind, Zg in groups:
        Zp = Zg - U @ (U.T @ Zg)
        if not np.any(np.linalg.norm(Zp, axis=0) > 1e-9 * max(np.linalg.norm(Zg), 1e-300)):
            continue
        coef, *_ = np.linalg.lstsq(Zp, r, rcond=None)
        explained = float(np.sum((Zp @ coef) ** 2))
        p = Zg.shape[1]
        dof = max(len(r) - U.shape[1] - p, 1)
        F = (explained / p) / max((ssr - explained) / dof, 1e-300)
        out.append({"name": name, "kind": kind, "explained_ssr_mm2": explained,
                    "p_value": float(stats.f.sf(F, p, dof))})
    return out


def _least_squares(A, b):
    """Minimum-norm least-squares solutions (G, c) of stacked systems ``A`` (G, n, c),
    ``b`` (G, n), by SVD with ``numpy.linalg.lstsq``'s default cut (singular values
    below machine epsilon x max(n, c) x the largest count as zero)."""
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    cut = np.finfo(float).eps * max(A.shape[1:]) * s[:, :1]
    with np.errstate(divide="ignore"):
        inverse = np.where(s > cut, 1.0 / s, 0.0)
    return np.einsum("gji,gj->gi", Vt, inverse * np.einsum("gnj,gn->gj", U, b))


def residual_pattern(model, fit):
    """Per pose: the apparent motor errors (K, 6) um and twist (K, 6) (module docstring)."""
    d = model.data
    kept = fit.kept
    y, _, Rn, q = model._point_geometry(fit.unknowns, fit.mTb, fit.poses)
    A = model._twist_rows(Rn, q)
    K = len(fit.poses)
    twists = np.full((K, 6), np.nan)
    # Each pose's kept points in their order, poses of equal count solved together.
    points = np.flatnonzero(kept)
    points = points[np.argsort(d.pose[points], kind="stable")]
    counts = np.bincount(d.pose[points], minlength=K)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    for n in np.unique(counts[counts >= 6]):
        group = np.flatnonzero(counts == n)
        rows = points[first[group, None] + np.arange(n)]                   # (poses, n)
        twists[group] = -_least_squares(A[rows], fit.residuals[rows])
    params = model.params(fit.unknowns)
    Jinv = kinematics.inverse_jacobian(params, fit.poses, model.h)
    motor = np.einsum("kij,kj->ki", Jinv, np.nan_to_num(twists))
    motor[np.isnan(twists[:, 0])] = np.nan
    return motor * 1e3, twists


def assess(model, fit, cmm_noise_um=None, pitch_mm=None, model_name="geometric"):
    """The adequacy figures (JSON-ready dict) and a one-line warning or None."""
    flatness_dof = _flatness_dof(model.data)
    noise = None if cmm_noise_um is None else cmm_noise_um * 1e-3
    ref, source, p = noise_test(fit.sigma, fit.dof, noise, fit.flatness_sigma, flatness_dof)
    homes = np.flatnonzero(~np.any(model.commands != 0.0, axis=1))
    scatter = home_scatter(model.data, homes)
    out = {"sigma_um": fit.sigma * 1e3, "dof": fit.dof,
           "noise_um": None if ref is None else ref * 1e3, "noise_source": source,
           "p_value": p, "fits": True, "causes": [],
           "home_scatter_um": None if scatter is None else scatter * 1e3}
    motor, twists = residual_pattern(model, fit)
    out["pattern"] = {"apparent_motor_error_um": motor, "commands_mm": model.commands,
                      "last_motion_positive": model.terms.up, "time": model.terms.tau,
                      "twist_um_urad": twists * 1e3}
    if ref is None:
        out["fits"] = None
        return out, None
    excess = fit.sigma / ref - 1.0
    out["excess"] = excess
    if not (p < P_VALUE and excess > MIN_EXCESS):
        return out, None
    out["fits"] = False
    causes = candidate_causes(model, fit, pitch_mm)
    ssr = float(np.sum(fit.residuals[fit.kept] ** 2))
    excess_ssr = max(ssr - fit.dof * ref ** 2, 1e-300)
    named = []
    for kind in ("drives", "drift"):
        group = [c for c in causes if c["kind"] == kind and c["p_value"] < P_VALUE]
        share = sum(c["explained_ssr_mm2"] for c in group) / excess_ssr
        if group and share >= MIN_SHARE:
            group.sort(key=lambda c: -c["explained_ssr_mm2"])
            named.append((kind, min(share, 1.0), [c["name"] for c in group[:3]]))
    out["causes"] = [{"kind": k, "share_of_excess": s, "terms": t} for k, s, t in named]
    if named:
        likely = "; ".join(
            f"{'drive errors' if k == 'drives' else 'drift of the CMM or the robot in time'} "
            f"({', '.join(t)}{', ...' if k == 'drives' else ''}: "
            f"{s:.0%} of the excess)" for k, s, t in named)
        hint = {"drives": " (calibrate --model drive --screw-pitch MM)",
                "drift": " (measure home again during the session)"}
        likely += "".join(hint[k] for k, _, _ in named)
    else:
        likely = ("neither the drives nor drift in time explain it: deformation under load "
                  "(--model compliance --gravity GX,GY,GZ), thermal growth, or wrong motor "
                  "displacements")
    message = (f"model adequacy: the {model_name} model leaves {fit.sigma * 1e3:.2f} um "
               f"(sigma) where the CMM's noise allows {ref * 1e3:.2f} um ({source}; "
               f"p = {p:.1g}): likely {likely}")
    return out, message


__all__ = ["assess", "noise_test", "plane_noise", "candidate_causes", "residual_pattern"]
