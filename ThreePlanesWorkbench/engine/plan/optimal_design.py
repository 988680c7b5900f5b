"""D- and I-optimal designs: the exchange that chooses K of N candidate Jacobian blocks.

Each candidate c is a block A_c (m rows, n unknowns) of a whitened
identification Jacobian; a design's information is M = sum A_c^T A_c over
its candidates (and fixed blocks, such as home's). Two criteria:

- D (:func:`d_optimal_exchange`): maximise log det M; with ``interest``
  given, D_s: log det M - log det M_nn (the information on the unknowns of
  interest once the nuisance ones are estimated). Adding or removing one
  candidate changes log det by log det(I + A W A^T) (matrix determinant
  lemma, W = M^-1): every candidate is scored with one batched product,
  and D_s uses the lemma twice.
- I (:func:`i_optimal_exchange`): minimise tr(A M^-1) for a weight A
  (n, n): with A = sum_j G_j^T G_j over poses of use, the summed predicted
  variance of their pose errors. A single added candidate changes it by a
  Woodbury term, so the exchange is as cheap as D's.

Algorithm: a greedy start adds the best candidate one at a time (D); then a
Fedorov-like exchange replaces, point by point, the design point by the
candidate that improves the criterion most, until a pass improves nothing.
Each candidate is used at most once (no repeated points). The I-optimal
exchange makes the same passes from a given design (the D_s one).
"""

from dataclasses import dataclass

import numpy as np


def _block_gains(blocks, W):
    """log det(I + A W A^T) for every block A (N, m, n); W (n, n) symmetric."""
    N, m, n = blocks.shape
    AW = (blocks.reshape(N * m, n) @ W).reshape(N, m, n)
    S = np.einsum("kin,kjn->kij", AW, blocks)
    S[:, np.arange(m), np.arange(m)] += 1.0
    sign, logdet = np.linalg.slogdet(S)
    return np.where(sign > 0, logdet, -np.inf)


def _block_trace_gains(blocks, W, A):
    """tr(A W) - tr(A W') for every block B (N, m, n), W' = (M + B^T B)^-1, W = M^-1.

    By the Woodbury identity W' = W - W B^T S^-1 B W with S = I + B W B^T, so
    the decrease is tr(S^-1 (B W) A (B W)^T): one batched (m, m) solve per block.
    """
    N, m, n = blocks.shape
    BW = (blocks.reshape(N * m, n) @ W).reshape(N, m, n)
    S = np.einsum("kin,kjn->kij", BW, blocks)
    S[:, np.arange(m), np.arange(m)] += 1.0
    Q = np.einsum("kin,kjn->kij", (BW.reshape(N * m, n) @ A).reshape(N, m, n), BW)
    return np.einsum("kii->k", np.linalg.solve(S, Q))


@dataclass
class Design:
    """A design chosen among candidates: ``indices`` into the candidate blocks."""

    indices: np.ndarray     # (K,) int, the chosen candidates in the order chosen
    criterion: float        # log det M (or D_s) with the ridge, see d_optimal_exchange;
                            # -tr(A M^-1) for i_optimal_exchange
    passes: int             # exchange passes run
    exchanges: int          # design points replaced in all


class _Criterion:
    """log det of the (ridged) information matrix, or D_s = log det M - log det M_nn."""

    def __init__(self, blocks, fixed, interest, ridge):
        self.blocks = blocks
        n = blocks.shape[2]
        self.M0 = ridge * np.eye(n)
        if fixed is not None and len(fixed):
            self.M0 = self.M0 + np.einsum("kin,kim->nm", fixed, fixed)
        self.nuisance = None
        if interest is not None:
            mask = np.zeros(n, dtype=bool)
            mask[np.asarray(interest)] = True
            if not np.all(mask):
                self.nuisance = np.flatnonzero(~mask)

    def information(self, indices):
        A = self.blocks[np.asarray(indices, dtype=int)]
        return self.M0 + np.einsum("kin,kim->nm", A, A)

    def value(self, M):
        v = np.linalg.slogdet(M)[1]
        if self.nuisance is not None:
            v -= np.linalg.slogdet(M[np.ix_(self.nuisance, self.nuisance)])[1]
        return v

    def gains(self, M, candidates):
        """Criterion increase of adding each candidate (index array) to the design of M."""
        A = self.blocks[candidates]
        gain = _block_gains(A, np.linalg.inv(M))
        if self.nuisance is not None:
            nn = self.nuisance
            gain = gain - _block_gains(A[:, :, nn], np.linalg.inv(M[np.ix_(nn, nn)]))
        return gain


class _ICriterion:
    """-tr(A M^-1): minus the weighted average variance A of the predicted pose errors."""

    def __init__(self, blocks, fixed, weight, ridge):
        self.blocks = blocks
        self.M0 = ridge * np.eye(blocks.shape[2])
        if fixed is not None and len(fixed):
            self.M0 = self.M0 + np.einsum("kin,kim->nm", fixed, fixed)
        self.A = weight

    def information(self, indices):
        A = self.blocks[np.asarray(indices, dtype=int)]
        return self.M0 + np.einsum("kin,kim->nm", A, A)

    def value(self, M):
        return -float(np.trace(self.A @ np.linalg.inv(M)))

    def gains(self, M, candidates):
        return _block_trace_gains(self.blocks[candidates], np.linalg.inv(M), self.A)


def _exchange(crit, blocks, chosen, free, max_passes, tol):
    """Fedorov-like passes over the design points ``chosen`` (list, changed in place)."""
    M = crit.information(chosen)
    value = crit.value(M)
    passes = exchanges = 0
    for passes in range(1, max_passes + 1):
        start = value
        for slot in range(len(chosen)):
            out = chosen[slot]
            M_out = M - blocks[out].T @ blocks[out]
            cand = np.append(np.flatnonzero(free), out)
            gains = crit.gains(M_out, cand)
            best = int(np.argmax(gains))
            if cand[best] != out and gains[best] > gains[-1] + tol(value):
                chosen[slot] = cand[best]
                free[out], free[cand[best]] = True, False
                # Recomputed rather than updated, so rounding cannot drift.
                M = crit.information(chosen)
                value = crit.value(M)
                exchanges += 1
        if value - start <= tol(value):
            break
    return passes, exchanges


def _column_scale(blocks):
    scale = np.sqrt(np.mean(np.sum(blocks ** 2, axis=1), axis=0))
    scale[scale == 0] = 1.0
    return scale


def d_optimal_exchange(blocks, count, fixed=None, interest=None, max_passes=20,
                       ridge=1e-9, tol=1e-9):
    """Choose ``count`` of the candidate blocks (N, m, n) maximising log det M.

    ``blocks[c]`` is candidate c's whitened Jacobian (m rows, n unknowns);
    ``fixed`` (F, m, n) are blocks always in the design (home); ``interest``
    (indices of unknowns) switches to D_s optimality for those unknowns.

    The columns are scaled to unit RMS over the candidates first (D is
    invariant to that, the ridge is not), then ``ridge`` (relative to that
    unit scale) keeps M invertible while the design is still too small to
    determine every unknown, and leaves directions that no candidate
    determines (gauge freedoms) as a constant. Greedy start, then exchange
    passes until one improves the criterion by less than ``tol`` or
    ``max_passes`` is reached. Returns a :class:`Design`.
    """
    blocks = np.asarray(blocks, dtype=float)
    N, m, n = blocks.shape
    if not 0 < count <= N:
        raise ValueError(f"cannot choose {count} of {N} candidates")
    scale = _column_scale(blocks)
    blocks = blocks / scale
    fixed = None if fixed is None else np.asarray(fixed, dtype=float).reshape(-1, m, n) / scale
    crit = _Criterion(blocks, fixed, interest, ridge)

    chosen = []
    free = np.ones(N, dtype=bool)
    M = crit.M0.copy()
    for _ in range(count):
        cand = np.flatnonzero(free)
        best = cand[int(np.argmax(crit.gains(M, cand)))]
        chosen.append(best)
        free[best] = False
        M += blocks[best].T @ blocks[best]

    passes, exchanges = _exchange(crit, blocks, chosen, free, max_passes, lambda v: tol)
    return Design(np.array(chosen, dtype=int), float(crit.value(crit.information(chosen))),
                  passes, exchanges)


def i_optimal_exchange(blocks, start, weight, fixed=None, max_passes=20, ridge=1e-9,
                       rtol=1e-9):
    """Exchange the design ``start`` (indices into blocks (N, m, n)) to minimise tr(A M^-1).

    ``weight`` A (n, n) is symmetric positive semi-definite: with A = sum_j
    G_j^T G_j over representative poses, tr(A M^-1) is the summed predicted
    variance of their pose errors (I-optimality). A design that determines
    every unknown A sees is needed to start from (the D_s design); its size
    is kept. Passes stop when one improves the criterion by less than
    ``rtol`` relative. Columns are scaled as in :func:`d_optimal_exchange`
    (I is invariant to that, the ridge is not). Returns a :class:`Design`.
    """
    blocks = np.asarray(blocks, dtype=float)
    N, m, n = blocks.shape
    chosen = [int(i) for i in start]
    if not 0 < len(chosen) <= N or len(set(chosen)) != len(chosen):
        raise ValueError(f"a start of {len(chosen)} distinct indices of {N} candidates is needed")
    scale = _column_scale(blocks)
    blocks = blocks / scale
    fixed = None if fixed is None else np.asarray(fixed, dtype=float).reshape(-1, m, n) / scale
    crit = _ICriterion(blocks, fixed, np.asarray(weight, dtype=float) / np.outer(scale, scale),
                       ridge)
    free = np.ones(N, dtype=bool)
    free[chosen] = False
    passes, exchanges = _exchange(crit, blocks, chosen, free, max_passes,
                                  lambda v: rtol * abs(v))
    return Design(np.array(chosen, dtype=int), crit.value(crit.information(chosen)),
                  passes, exchanges)
