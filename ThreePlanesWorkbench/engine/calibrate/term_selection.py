"""Which unknowns of a model beyond the geometry are kept: those the data show.

:func:`selected_fit` fits the full model, fixes at zero the groups of unknowns the
data do not show and fits again; its tests: a Wald test per group of a term's
unknowns, a likelihood-ratio test between two fits (the bilinear compliance term),
and how much of each unknown's effect a change of the geometric parameters cannot
absorb (what the message says of a fixed unknown).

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


def selected_fit(fit_with, diagnostics):
    """The calibration with the groups of unknowns the data show; returns
    ``(result, terms, fixed)``: the final fit's CalibrationResult, its ModelTerms and
    the labels of the unknowns fixed at zero.

    ``fit_with(mask)`` runs the full method with the unknowns of the full layout where
    ``mask`` (bool, ``terms.layout_count``) is True (None: all) and returns
    ``(result, its Diagnostics, its ModelTerms)``. The final fit's messages and the
    selection's (which unknowns were fixed, and why) go to ``diagnostics``.
    """
    # The full model first; groups of unknowns the data do not show are then fixed
    # at zero and the fit repeated; the messages given are the final fit's.
    final = fit_with(None)
    layout = final[2]
    full_fit = final[0].details
    mask = significant_terms(final[0].details, layout)
    lo, hi = layout.spans()["compliance"]
    if hi > lo:
        # Bilinear (kappa x centre): the likelihood ratio against the fit without it.
        without = np.ones(layout.layout_count, dtype=bool)
        without[lo:hi] = False
        reduced = fit_with(without)
        mask[lo:hi] = likelihood_ratio_p(final[0].details, reduced[0].details) < SELECT_P
        if np.array_equal(mask, without):
            final = reduced
    if not mask.all() and not np.array_equal(mask, final[2].active):
        final = fit_with(mask)
    for d in final[1]:
        diagnostics.warn(d.message, d.file, d.line, d.element, kind=d.kind)
    fixed = [label for label, on in zip(layout.layout_labels(), mask) if not on]
    if fixed:
        apart = separable_fractions(full_fit, layout)
        absorbed = [label for label, on, f in zip(layout.layout_labels(), mask, apart)
                    if not on and f < SEPARABLE]
        unseen = [label for label in fixed if label not in absorbed]
        parts = []
        if absorbed:
            parts.append(f"{len(absorbed)} not separable from the geometry (less than "
                         f"{SEPARABLE:.0%} of their effect differs from a change of the "
                         f"geometric parameters: the geometry absorbs them): "
                         + _listed(absorbed))
        if unseen:
            parts.append(f"{len(unseen)} not shown by the data (p > {SELECT_P:g}): "
                         + _listed(unseen))
        diagnostics.warn(f"model: {len(fixed)} of {len(mask)} unknowns beyond the geometry "
                         f"were fixed at zero, " + "; ".join(parts))
    return final[0], final[2], fixed


def _listed(labels, shown=6):
    return ", ".join(labels[:shown]) + (", ..." if len(labels) > shown else "")


__all__ = ["SELECT_P", "SEPARABLE", "separable_fractions", "likelihood_ratio_p",
           "significant_terms", "selected_fit"]
