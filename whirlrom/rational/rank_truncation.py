"""Minimal realisation of a rational fit, with residue ranks reduced in the error metric.

Each pole (pair) contributes as many states as the rank of its residue (Gilbert,
:func:`~whirlrom.rational.realize`). Fitted residues of noisy data have full numerical rank
even where the physics gives a rank-one residue (a single whirl mode such as a cyclic flap
mode), so with ``rank_tol="auto"`` (:func:`~whirlrom.rational.rom.fit_rom`) the ranks are
reduced in the error metric (:mod:`whirlrom.rational.accuracy`): the SVD of every residue
(rows and columns scaled by the entry scales) is cut at the smallest rank for which the model,
with its output side and polynomial terms refitted by linear least squares (poles and input
directions, i.e. ``A`` and ``B``, fixed), stays within the error budget on the samples. The
budget is ``min(tol, e_fit + 0.1 tol)`` for a fit that met ``tol`` (the ROM still meets it)
and ``e_fit`` otherwise (no loss), ``e_fit`` being the error of the fit before truncation.
"""

from __future__ import annotations

import logging

import numpy as np

from .realization import pole_residue_evaluate, realize

__all__: list[str] = []  # the steps of fit_rom, no public API of their own

logger = logging.getLogger(__name__)

# Share of tol that residue-rank truncation may spend (rank_tol="auto", module notes).
_RANK_BUDGET = 0.1


def _pole_groups(poles: np.ndarray):
    """Index groups: ``[k]`` for real poles, ``[k, conj k]`` for pairs."""
    poles = np.asarray(poles, complex)
    scale = max(float(np.max(np.abs(poles))), 1e-300) if poles.size else 1.0
    real = np.abs(poles.imag) <= 1e-13 * scale
    groups = [[int(k)] for k in np.flatnonzero(real)]
    lower = list(np.flatnonzero(~real & (poles.imag < 0)))
    for k in np.flatnonzero(~real & (poles.imag > 0)):
        j = min(lower, key=lambda i: abs(poles[i] - np.conj(poles[k])))
        lower.remove(j)
        groups.append([int(k), int(j)])
    return groups


def _lstsq_refit(s, H, poles, groups, rights, n_poly, ew, poly_mask=None):
    """Left factors and polynomial terms for fixed poles and fixed right factors.

    ``H(s) ~ sum_k L_k V_k / (s - a_k) (+ conjugates) + sum_q D_q s^q`` is linear in the left
    factors ``L_k`` (p, rho_k) and ``D_q``: the "refit C, D with A, B fixed" step, solved in
    real arithmetic per output row with the entry weights ``ew`` (one QR per input column).
    ``poly_mask`` (n_poly, m) bool, optional: the polynomial terms ``D_q[:, j]`` that are
    unknowns; the others are held at zero (inputs without derivative terms).

    Returns ``(residues (n_poles, p, m), polynomial (n_poly, p, m))``.
    """
    n, p, m = H.shape
    cols = []                                       # each (n, m): response per unit unknown
    for g, V in zip(groups, rights, strict=True):
        a = poles[g[0]]
        e1 = 1.0 / (s - a)
        if len(g) == 1:
            cols += [np.outer(e1, V[q].real) for q in range(V.shape[0])]
        else:
            e2 = 1.0 / (s - np.conj(a))
            for q in range(V.shape[0]):
                t1, t2 = np.outer(e1, V[q]), np.outer(e2, np.conj(V[q]))
                cols += [t1 + t2, 1j * (t1 - t2)]
    n_pole_cols = len(cols)
    free = []                                       # (q, j) of each polynomial unknown
    for q in range(n_poly):
        for j in range(m):
            if poly_mask is not None and not poly_mask[q, j]:
                continue
            c = np.zeros((n, m), complex)
            c[:, j] = s**q
            cols.append(c)
            free.append((q, j))
    Mf = np.stack(cols, axis=-1)                    # (n, m, K)
    K = Mf.shape[-1]
    norm = np.sqrt(np.sum(np.abs(Mf) ** 2, axis=(0, 1)))
    norm[norm == 0] = 1.0
    Mf = Mf / norm
    R_blocks, T_blocks = [], []
    for j in range(m):
        Mj = np.concatenate([Mf[:, j].real, Mf[:, j].imag], axis=0)     # (2n, K)
        hj = np.concatenate([H[:, :, j].real, H[:, :, j].imag], axis=0)  # (2n, p)
        Q, R = np.linalg.qr(Mj, mode="reduced")
        R_blocks.append(R)
        T_blocks.append(Q.T @ hj)                                        # (K, p)
    X = np.zeros((K, p))
    for i in range(p):
        A = np.vstack([ew[i, j] * R_blocks[j] for j in range(m)])
        b = np.concatenate([ew[i, j] * T_blocks[j][:, i] for j in range(m)])
        X[:, i] = np.linalg.lstsq(A, b, rcond=None)[0]
    X = X / norm[:, None]
    residues = np.zeros((poles.size, p, m), complex)
    k = 0
    for g, V in zip(groups, rights, strict=True):
        rho = V.shape[0]
        if len(g) == 1:
            L = X[k:k + rho].T
            k += rho
            residues[g[0]] = (L @ V.real).astype(complex)
        else:
            blk = X[k:k + 2 * rho]
            k += 2 * rho
            L = (blk[0::2] + 1j * blk[1::2]).T                          # (p, rho)
            residues[g[0]] = L @ V
            residues[g[1]] = np.conj(residues[g[0]])
    if poly_mask is None:
        poly = X[n_pole_cols:].reshape(n_poly, m, p).transpose(0, 2, 1) if n_poly else np.zeros((0, p, m))
    else:
        poly = np.zeros((n_poly, p, m))
        for row, (q, j) in enumerate(free):
            poly[q, :, j] = X[n_pole_cols + row]
    return residues, poly


def _truncate_ranks(s, H, poles, residues, polynomial, scale, ew, allowed, poly_mask=None):
    """Reduce residue ranks where the refitted model stays within ``allowed``.

    Every residue is factored by the SVD of ``diag(r) R diag(c)`` (``r_i c_j ~ 1 / scale_ij``,
    so that singular values are ranked in the metric's units). Pole by pole (those whose
    discarded tails are cheapest first), the smallest rank is kept for which the model, with
    the left factors and the polynomial terms refitted by :func:`_lstsq_refit` (right factors,
    i.e. ``A`` and ``B``, fixed), has a per-entry error within ``allowed`` on the samples.

    ``poly_mask``: the free polynomial terms of :func:`_lstsq_refit` (None: all).

    Returns ``(residues, polynomial, ranks per pole)``; the inputs unchanged if no rank drops.
    """
    groups = _pole_groups(poles)
    ranks = np.zeros(poles.size, np.int64)
    if not groups:
        return residues, polynomial, ranks
    n_poly = polynomial.shape[0]
    c = 1.0 / np.max(scale, axis=0)                       # (m,)
    r = 1.0 / np.max(scale * c[None, :], axis=1)          # (p,)
    rights, full, cost = [], [], []
    for g in groups:
        a = poles[g[0]]
        kern = np.abs(1.0 / (s - a)) + (np.abs(1.0 / (s - np.conj(a))) if len(g) == 2 else 0.0)
        U, S, Vh = np.linalg.svd(r[:, None] * residues[g[0]] * c[None, :], full_matrices=False)
        keep = int(np.count_nonzero(S > S[0] * 1e-14)) if S.size and S[0] > 0 else 0
        tail = ((U[:, 1:] * S[1:]) @ Vh[1:]) / r[:, None] / c[None, :]
        rights.append(Vh / c[None, :])                    # right factors in the data's units
        full.append(keep)
        cost.append(float(np.max(np.abs(tail) / scale) * kern.max()) if keep > 1 else np.inf)

    def error(res, poly):
        Hf = pole_residue_evaluate(s, poles, res, poly)
        return float(np.max(np.max(np.abs(Hf - H), axis=0) / scale))

    rank = list(full)
    best = None
    for k in np.argsort(cost, kind="stable"):
        if not np.isfinite(cost[k]):
            continue
        for rho in range(1, rank[k]):
            trial = list(rank)
            trial[k] = rho
            trial_rights = [V[:q] for V, q in zip(rights, trial, strict=True)]
            res, poly = _lstsq_refit(s, H, poles, groups, trial_rights, n_poly, ew, poly_mask)
            if error(res, poly) <= allowed:
                rank, best = trial, (res, poly)
                break
    for g, rho in zip(groups, rank, strict=True):
        for i in g:
            ranks[i] = rho
    if best is None:
        return residues, polynomial, ranks
    return best[0], best[1], ranks


def _allowed_error(e_fit: float, tol: float) -> float:
    # truncation may spend a tenth of the target, but never push a fit that met tol beyond it,
    # nor make a fit that missed it any worse
    if e_fit <= tol:
        return min(tol, e_fit + _RANK_BUDGET * tol)
    return e_fit


def _realise(s, H, model, scales, ew, *, rank_tol, tol, poly_mask=None):
    """Realise a rational fit; returns ``(ss, residues, states per pole)``.

    ``poly_mask``: the polynomial terms the rank-truncation refits may use (None: all).
    """
    poles = np.asarray(model.poles, complex)
    residues = np.asarray(model.residues, complex)
    polynomial = np.asarray(model.polynomial, float)
    poly = np.zeros((3,) + residues.shape[1:])
    if rank_tol == "auto":
        e_fit = float(np.max(np.max(np.abs(model.evaluate(s) - H), axis=0) / scales[0]))
        residues, polynomial, ranks = _truncate_ranks(s, H, poles, residues, polynomial,
                                                      scales[0], ew, _allowed_error(e_fit, tol), poly_mask)
        poly[: polynomial.shape[0]] = polynomial
        # the truncated residues have exact rank: a tight threshold finds it again
        ss = realize(poles, residues, poly, rank_tol=1e-10)
    else:
        poly[: polynomial.shape[0]] = polynomial
        # the residues the realisation keeps, so that the ROM's pole-residue form and its
        # (A, B, C, D) describe the same model (PropellerROM checks that they do)
        residues = _rank_truncated(poles, residues, rank_tol)
        ss = realize(poles, residues, poly, rank_tol=rank_tol)
        ranks = np.zeros(poles.size, np.int64)
        for g in _pole_groups(poles):
            S = np.linalg.svd(residues[g[0]], compute_uv=False)
            rk = int(np.count_nonzero(S > rank_tol * S[0])) if S.size and S[0] > 0 else 0
            for k in g:
                ranks[k] = rk
    if int(ranks.sum()) != ss.n_states:
        # realize() decided a different numerical rank somewhere: recount from its blocks
        logger.debug("rank bookkeeping %d != %d states; recounting", int(ranks.sum()), ss.n_states)
        ranks = _recount(ss, poles)
    return ss, residues, ranks


def _rank_truncated(poles, residues, rank_tol: float) -> np.ndarray:
    """Each residue cut to its singular values above ``rank_tol`` times the largest, as
    :func:`~whirlrom.rational.realize` cuts it (the real part for a real pole, the upper pole of
    a pair and its conjugate)."""
    from .realization import _rank

    out = np.array(residues, complex)
    for g in _pole_groups(poles):
        real = len(g) == 1
        U, S, Vh = np.linalg.svd(out[g[0]].real if real else out[g[0]])
        rho = _rank(S, rank_tol)
        cut = (U[:, :rho] * S[:rho]) @ Vh[:rho]
        out[g[0]] = cut
        if not real:
            out[g[1]] = np.conj(cut)
    return out


def _recount(ss, poles) -> np.ndarray:
    lam = np.linalg.eigvals(ss.A) if ss.n_states else np.zeros(0, complex)
    ranks = np.zeros(poles.size, np.int64)
    for x in lam:
        ranks[int(np.argmin(np.abs(poles - x)))] += 1
    return ranks
