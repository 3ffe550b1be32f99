"""Mode identity across parameter steps: MAC, one-to-one assignment, tracking.

LAPACK returns eigenvalues in no meaningful order, and modes cross in frequency along a sweep,
so identity is decided by a one-to-one assignment (``scipy.optimize.linear_sum_assignment``)
on the cost (``docs/solvers.md#mode-tracking``)

    cost_ij = |lambda_i^prev - lambda_j| / max(|lambda_i^prev|, |lambda_j|, scale)
              + weight * (1 - MAC(phi_i^prev, phi_j)).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from .. import _eigen
from .. import _validation as v

__all__ = ["mac", "assignment_cost", "assign_modes", "track_modes", "TrackedModes"]

logger = logging.getLogger(__name__)


def _as_columns(name: str, a) -> np.ndarray:
    arr = np.asarray(a)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a vector (n,) or a matrix of column vectors (n, k), "
                         f"got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains non-finite values")
    return arr.astype(complex)


def _step_eigenvalues(eigenvalues, s: int) -> np.ndarray:
    lam = np.atleast_1d(v.real_array(f"eigenvalues[{s}]", eigenvalues[s], dtype=complex, finite=False))
    if lam.ndim != 1:
        raise ValueError(f"eigenvalues[{s}] must be 1-D (the eigenvalues of step {s}), got shape {lam.shape}")
    if not np.all(np.isfinite(lam)):
        raise ValueError(f"eigenvalues[{s}] contains non-finite values (NaN or inf) at index "
                         f"{int(np.flatnonzero(~np.isfinite(lam))[0])}; drop lost modes before tracking")
    return lam


def mac(phi, psi) -> np.ndarray:
    """Modal assurance criterion between every column of ``phi`` and every column of ``psi``.

    ``MAC(a, b) = |a^H b|^2 / ((a^H a)(b^H b))``, 0..1, invariant to complex scaling.

    Parameters
    ----------
    phi : array_like, shape (n,) or (n, a)
        Mode shapes (columns), complex allowed.
    psi : array_like, shape (n,) or (n, b)
        Mode shapes (columns).

    Returns
    -------
    ndarray, shape (a, b)
        MAC values; 0 where either vector is zero.
    """
    A = _as_columns("phi", phi)
    B = _as_columns("psi", psi)
    if A.shape[0] != B.shape[0]:
        raise ValueError(f"phi and psi must have the same number of rows (DOFs), got "
                         f"{A.shape[0]} and {B.shape[0]}")
    cross = np.abs(A.conj().T @ B) ** 2
    na = np.sum(np.abs(A) ** 2, axis=0)
    nb = np.sum(np.abs(B) ** 2, axis=0)
    den = np.outer(na, nb)
    out = np.zeros(cross.shape)
    ok = den > 0
    out[ok] = cross[ok] / den[ok]
    return np.clip(out, 0.0, 1.0)


def assignment_cost(prev_eigs, prev_vecs, eigs, vecs, weight: float = 1.0,
                    scale: float | None = None) -> np.ndarray:
    """Cost matrix ``C[i, j]`` of matching previous mode i with candidate j.

    Parameters
    ----------
    prev_eigs : array_like, complex, shape (k,)
        Previous (or predicted) eigenvalues, 1/s.
    prev_vecs : array_like, shape (n, k) or None
        Previous mode shapes (columns); ``None`` uses eigenvalues only.
    eigs : array_like, complex, shape (m,)
        Candidate eigenvalues, 1/s.
    vecs : array_like, shape (n, m) or None
        Candidate mode shapes.
    weight : float
        Weight of ``1 - MAC`` against the relative eigenvalue distance (>= 0).
    scale : float, optional
        Floor of the eigenvalue magnitude in the relative distance, 1/s (avoids dividing by
        ~0 for modes near the origin); default 1e-3 times the largest magnitude.

    Returns
    -------
    ndarray, shape (k, m)
    """
    p = np.atleast_1d(np.asarray(prev_eigs, complex))
    e = np.atleast_1d(np.asarray(eigs, complex))
    w = v.real_scalar("weight", weight, low=0.0)
    mags = np.concatenate([np.abs(p), np.abs(e)])
    if scale is None:
        scale = 1e-3 * float(mags.max()) if mags.size else 1.0
    floor = max(float(scale), np.finfo(float).tiny)
    den = np.maximum(np.maximum(np.abs(p)[:, None], np.abs(e)[None, :]), floor)
    cost = np.abs(p[:, None] - e[None, :]) / den
    if w > 0 and prev_vecs is not None and vecs is not None:
        M = mac(prev_vecs, vecs)
        if M.shape != cost.shape:
            raise ValueError(f"prev_vecs/vecs give a MAC matrix {M.shape}, expected "
                             f"{cost.shape} (one column per eigenvalue)")
        cost = cost + w * (1.0 - M)
    return cost


def assign_modes(prev_eigs, prev_vecs, eigs, vecs, weight: float = 1.0,
                 scale: float | None = None) -> np.ndarray:
    """One-to-one assignment of candidates to previous modes.

    Minimises the summed :func:`assignment_cost` over one-to-one matches
    (``scipy.optimize.linear_sum_assignment``), so two previous modes never claim the same
    candidate, whatever order LAPACK returned the candidates in.

    Parameters
    ----------
    prev_eigs : array_like, complex, shape (k,)
        Previous (or predicted) eigenvalues, 1/s.
    prev_vecs : array_like, shape (n, k) or None
        Previous mode shapes (columns); ``None`` matches on eigenvalues only.
    eigs : array_like, complex, shape (m,)
        Candidate eigenvalues, 1/s; at least as many as previous modes (``m >= k``).
    vecs : array_like, shape (n, m) or None
        Candidate mode shapes (columns, same DOFs as ``prev_vecs``).
    weight : float
        Weight of ``1 - MAC`` against the relative eigenvalue distance (>= 0; 0 ignores the
        shapes).
    scale : float, optional
        Floor of the eigenvalue magnitude in the relative distance, 1/s; default 1e-3 times
        the largest magnitude (see :func:`assignment_cost`).

    Returns
    -------
    ndarray of int, shape (k,)
        ``order`` such that candidate ``order[i]`` continues previous mode ``i``
        (``eigs[order]`` is in the previous order).
    """
    cost = assignment_cost(prev_eigs, prev_vecs, eigs, vecs, weight=weight, scale=scale)
    k, m = cost.shape
    if m < k:
        raise ValueError(f"need at least as many candidates as previous modes, got {m} < {k}")
    rows, cols = linear_sum_assignment(cost)
    order = np.empty(k, int)
    order[rows] = cols
    return order


@dataclass(frozen=True, eq=False)
class TrackedModes(_eigen.EigenvalueMeasures):
    """Modes followed consistently over a sequence of steps (read-only arrays).

    Parameters
    ----------
    eigenvalues : ndarray, complex, shape (n_steps, n_modes)
        Column ``j`` is the same physical mode at every step.
    shapes : ndarray, complex, shape (n_steps, n_dof, n_modes) or None
        The mode shapes given, in the tracked order (None without them).
    order : ndarray of int, shape (n_steps, n_modes)
        Index of each tracked mode in the arrays given at that step.
    cost : ndarray, shape (n_steps, n_modes)
        Assignment cost of each step's match (0 at the first step); a large value flags a
        doubtful match (refine the step there).
    """

    eigenvalues: np.ndarray
    shapes: np.ndarray | None
    order: np.ndarray
    cost: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "eigenvalues", v.frozen_array(self.eigenvalues, complex))
        if self.shapes is not None:
            object.__setattr__(self, "shapes", v.frozen_array(self.shapes, complex))
        object.__setattr__(self, "order", v.frozen_array(self.order, np.int64))
        object.__setattr__(self, "cost", v.frozen_array(self.cost, float))


def track_modes(eigenvalues: Sequence, shapes: Sequence | None = None, *,
                weight: float = 1.0, modes=None, predict: bool = True,
                scale: float | None = None) -> TrackedModes:
    """Follow modes through a sequence of eigen-solutions.

    Parameters
    ----------
    eigenvalues : sequence of array_like, complex
        ``eigenvalues[k]`` has shape (m_k,), in any order (e.g. LAPACK's), at step k.
    shapes : sequence of array_like, optional
        ``shapes[k]`` has shape (n_dof, m_k), columns matching ``eigenvalues[k]``
        (e.g. the structural part of the coupled eigenvectors). ``None``: eigenvalues only.
    weight : float
        Weight of ``1 - MAC`` in the cost (see :func:`assignment_cost`).
    modes : array_like of int, optional
        Indices, at step 0, of the modes to follow (default: all of step 0).
    predict : bool
        Compare each step with the linear extrapolation ``2 lambda_{k-1} - lambda_{k-2}``
        (a first-order continuation predictor) instead of ``lambda_{k-1}``; helps where modes
        cross in frequency with similar shapes.
    scale : float, optional
        Eigenvalue floor of the relative distance (see :func:`assignment_cost`).

    Returns
    -------
    TrackedModes
    """
    n_steps = len(eigenvalues)
    if n_steps == 0:
        raise ValueError("eigenvalues must contain at least one step")
    if shapes is not None and len(shapes) != n_steps:
        raise ValueError(f"shapes must have one entry per step ({n_steps}), got {len(shapes)}")
    lam0 = _step_eigenvalues(eigenvalues, 0)
    sel = np.arange(lam0.size) if modes is None else np.asarray(modes, int)
    if sel.ndim != 1 or sel.size == 0 or sel.min() < 0 or sel.max() >= lam0.size:
        raise ValueError(f"modes must be indices into the {lam0.size} eigenvalues of step 0, "
                         f"got {modes!r}")
    k = sel.size
    lam_out = np.empty((n_steps, k), complex)
    order = np.empty((n_steps, k), int)
    cost = np.zeros((n_steps, k))
    vec_out = None
    lam_out[0] = lam0[sel]
    order[0] = sel
    if shapes is not None:
        V0 = _as_columns("shapes[0]", shapes[0])
        vec_out = np.empty((n_steps, V0.shape[0], k), complex)
        vec_out[0] = V0[:, sel]
    for s in range(1, n_steps):
        lam = _step_eigenvalues(eigenvalues, s)
        ref = lam_out[s - 1]
        if predict and s >= 2:
            ref = 2.0 * lam_out[s - 1] - lam_out[s - 2]
        Vs = prev_v = None
        if shapes is not None:
            Vs = _as_columns(f"shapes[{s}]", shapes[s])
            prev_v = vec_out[s - 1]
        c = assignment_cost(ref, prev_v, lam, Vs, weight=weight, scale=scale)
        if c.shape[1] < k:
            raise ValueError(f"step {s} has {c.shape[1]} eigenvalues, fewer than the {k} tracked")
        rows, cols = linear_sum_assignment(c)
        o = np.empty(k, int)
        o[rows] = cols
        order[s] = o
        cost[s] = c[np.arange(k), o]
        lam_out[s] = lam[o]
        if Vs is not None:
            vec_out[s] = Vs[:, o]
    return TrackedModes(eigenvalues=lam_out, shapes=vec_out, order=order, cost=cost)
