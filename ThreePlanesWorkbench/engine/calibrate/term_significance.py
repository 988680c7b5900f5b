"""Which unknowns of a model beyond the geometry the data show: a Wald test per group of
a term's unknowns, a likelihood-ratio test between two fits, and how much of each
unknown's effect a change of the geometric parameters cannot absorb.

The fits are the full method's (``FullFit``, its Jacobian columns the 57 unknowns of
the geometry, CMM frame and planes, then the model's); ``terms`` their
``identify.models.ModelTerms``.
"""

import numpy as np
from scipy import stats

from ThreePlanesWorkbench.engine.identify.unknowns import UNKNOWNS


#: A group of unknowns is kept when its test's p-value is below this.
SELECT_P = 0.01


#: A term whose Jacobian column lies this close to the span of the geometric columns (the
#: fraction of its norm outside it) is not separable from the geometry: on the twin of
#: ``simulate --drive-errors --seed 3 --poses 30`` the scales' columns are 5-8 % outside
#: (their standard deviations 12-20 times those of a separable term), the lead errors'
#: and backlashes' 42-81 %.
SEPARABLE = 0.1


def separable_fractions(fit, terms):
    """Per unknown of the full layout (``terms.layout_count``): the fraction of its
    Jacobian column's norm outside the span of the fit's geometric, frame and plane
    columns (column-scaled, rank to 1e-10); NaN for unknowns not in the fit."""
    J = fit.jacobian
    G = J[:, :UNKNOWNS]
    norms = np.linalg.norm(G, axis=0)
    U, S, _ = np.linalg.svd(G / np.where(norms > 0, norms, 1.0), full_matrices=False)
    Q = U[:, :int(np.sum(S > S[0] * 1e-10))]
    out = np.full(terms.layout_count, np.nan)
    for k, j in enumerate(np.flatnonzero(terms.active)):
        c = J[:, UNKNOWNS + k]
        size = np.linalg.norm(c)
        if size > 0:
            out[j] = np.linalg.norm(c - Q @ (Q.T @ c)) / size
    return out


def likelihood_ratio_p(larger, smaller):
    """p-value of the F test of the residual decrease from the fit ``smaller`` to the fit
    ``larger`` (FullFit each, the latter with more unknowns)."""
    extra = max(smaller.dof - larger.dof, 1)
    ssr_l, ssr_s = larger.sigma ** 2 * larger.dof, smaller.sigma ** 2 * smaller.dof
    F = max(ssr_s - ssr_l, 0.0) / extra / (ssr_l / larger.dof)
    return float(stats.f.sf(F, extra, larger.dof))


#: A group whose Jacobian columns are all below this fraction of the largest one is not
#: excited by the poses.
NOT_EXCITED = 1e-12


def significant_terms(fit, terms):
    """Mask (full layout) of the groups (:meth:`ModelTerms.groups`) whose estimates differ
    from zero significantly: Wald test theta^T C^-1 theta / p against F(p, dof)."""
    layout = np.flatnonzero(terms.active)          # full-layout index of each unknown
    where = {int(j): UNKNOWNS + k for k, j in enumerate(layout)}
    mask = terms.active.copy()
    reference = float(np.linalg.norm(fit.jacobian, axis=0).max())
    for _, entries in terms.groups():
        idx = [where[j] for j in entries if j in where]
        if not idx:
            continue
        if not np.any(np.linalg.norm(fit.jacobian[:, idx], axis=0) > NOT_EXCITED * reference):
            # Columns of zeros (a motor that never moved): nothing to estimate, and the
            # fit's round-off (1e-15 over a variance of 1e-33) is no evidence.
            mask[entries] = False
            continue
        theta = fit.unknowns[idx]
        C = fit.unknown_covariance[np.ix_(idx, idx)]
        statistic = float(theta @ np.linalg.pinv(C) @ theta) / len(idx)
        if stats.f.sf(statistic, len(idx), max(fit.dof, 1)) > SELECT_P:
            mask[entries] = False
    return mask


__all__ = ["SELECT_P", "SEPARABLE", "separable_fractions", "likelihood_ratio_p",
           "significant_terms"]
