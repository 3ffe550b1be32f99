"""Relaxed vector fitting of matrix-valued frequency data with one common pole set.

Model (dimensional ``s``, 1/s)::

    F(s) ~ sum_n R_n / (s - a_n) + D0 + D1 s + D2 s^2        (polynomial terms optional)

Algorithm (``docs/rational.md#vector-fitting``):

* pole relocation by relaxed vector fitting (Gustavsen 2006): the scaling function
  ``sigma(s) = sum_n c_n/(s - a_n) + d`` has a free ``d``, fixed by one extra row
  ``Re sum_k sigma(s_k) = n_samples``; the new poles are the zeros of ``sigma``;
* real arithmetic throughout: a conjugate pair ``(a, conj a)`` uses the basis
  ``1/(s-a) + 1/(s-conj a)`` and ``i/(s-a) - i/(s-conj a)`` with real coefficients, and the
  equations are stacked as real and imaginary rows (the data are those of a real system,
  ``F(conj s) = conj F(s)``);
* fast QR compression (Deschrijver et al. 2008): the residue unknowns of each entry are
  projected out (batched over entries), so the relocation cost grows linearly with the number
  of entries and only the ``(n_poles + 1)`` unknowns of ``sigma`` are solved for jointly;
* column scaling of every least-squares problem and a frequency normalisation ``s / max|s|``;
* no pole flipping unless ``stable=True`` (coupled and identified spectra may have unstable
  poles, ``docs/rational.md#vector-fitting``); spurious poles are removed by their contribution and the
  residues refitted with the remaining poles fixed.

The sample points ``s`` need not lie on the imaginary axis: exponentially windowed data sit at
``s = a + i omega`` and are fitted as they are.
"""

from __future__ import annotations

import logging
import numbers
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment

from .. import _validation as v
from .._threads import blas_confined
from ..warnings import FitWarning
from .realization import PoleResidueMixin, _points

__all__ = ["VectorFitResult", "VectorFitIteration", "vector_fit", "starting_poles"]

logger = logging.getLogger(__name__)

DEFAULT_TOL = 1e-3
"""Weighted relative error above which a fit is reported as poor (and the target of
``n_poles="auto"``); the ROM rung (rung 4 of ``docs/verification.md#the-ladder``) asks for 1e-3."""

# Relaxation guard (vectfit3 TOLlow/TOLhigh): sigma's constant d is ~1 at convergence; a value
# outside [1e-8, 1e8] makes the zeros of sigma meaningless, so d is pinned and re-solved.
_D_LOW, _D_HIGH = 1e-8, 1e8
# The error-stagnation stop waits this many steps without improvement (VF is not monotone:
# a step may lose accuracy that the next ones recover, seen on hub spectra with 24 poles)
_PATIENCE = 3
# A weighted relative error below this is round-off: the data cannot move the poles further.
_ERROR_FLOOR = 1e-13
# Unstable poles beyond this multiple of max|s| are reported (they mimic polynomial terms).
_FAR = 10.0


# --------------------------------------------------------------------------------------------
# result objects
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class VectorFitIteration:
    """One pole-relocation step.

    Attributes
    ----------
    poles : ndarray, shape (n_poles,)
        Poles after the step, 1/s.
    change : float
        Largest relative pole change of the step, ``max |a_new - a_old| / |a_new|`` (poles
        matched one-to-one).
    relative_error : float
        Weighted relative error of the residue fit with these poles.
    """

    poles: np.ndarray
    change: float
    relative_error: float

    def __post_init__(self):
        object.__setattr__(self, "poles", v.frozen_array(self.poles, complex))


@dataclass(frozen=True, eq=False)
class VectorFitResult(PoleResidueMixin):
    """Common-pole rational fit ``F(s) ~ sum_n R_n/(s - a_n) + sum_q D_q s^q``.

    Attributes
    ----------
    poles : ndarray of complex, shape (n_poles,)
        Poles, 1/s: real poles first, then conjugate pairs (positive imaginary part first),
        each group sorted by ``|Im a|`` then ``Re a``.
    residues : ndarray of complex, shape (n_poles, p, m)
        Residue matrices (conjugate for conjugate poles, real for real poles).
    polynomial : ndarray of float, shape (k + 1, p, m)
        ``D0, D1, D2`` as requested by ``polynomial_order`` (``k + 1 = 0`` if strictly proper).
        Units: those of ``F`` times s^q.
    rms_error : float
        ``sqrt(mean |F_fit - F|^2)`` over samples and entries, units of ``F``.
    relative_error : float
        Weighted relative error ``||W (F_fit - F)|| / ||W F||`` (Frobenius over samples and
        entries, ``W`` = sample weights times entry weights).
    error_per_entry : ndarray, shape (p, m)
        ``||F_fit,ij - F_ij|| / ||F_ij||`` over the samples (unweighted).
    max_error_per_entry : ndarray, shape (p, m)
        ``max_k |F_fit,ij - F_ij| / max_k |F_ij|`` (``docs/verification.md#accuracy-measure``).
    history : tuple of VectorFitIteration
        Relocation steps of the final fit.
    n_iter : int
        Number of relocation steps taken.
    stop_reason : str
        ``"poles settled"`` (pole change below ``pole_tol``), ``"error at round-off"``
        (weighted relative error below 1e-13), ``"error stagnated"`` (the best error improved
        by less than ``error_rtol`` over three steps) or ``"n_iter_max"``.
    removed_poles : ndarray of complex
        Poles dropped as spurious (contribution below ``spurious_tol``).
    """

    poles: np.ndarray
    residues: np.ndarray
    polynomial: np.ndarray
    rms_error: float
    relative_error: float
    error_per_entry: np.ndarray
    max_error_per_entry: np.ndarray
    history: tuple[VectorFitIteration, ...]
    n_iter: int
    stop_reason: str
    removed_poles: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "poles", v.frozen_array(self.poles, complex))
        object.__setattr__(self, "residues", v.frozen_array(self.residues, complex))
        object.__setattr__(self, "polynomial", v.frozen_array(self.polynomial, float))
        object.__setattr__(self, "error_per_entry", v.frozen_array(self.error_per_entry))
        object.__setattr__(self, "max_error_per_entry", v.frozen_array(self.max_error_per_entry))
        object.__setattr__(self, "removed_poles", v.frozen_array(self.removed_poles, complex))
        object.__setattr__(self, "history", tuple(self.history))

    @property
    def converged(self) -> bool:
        """True unless the relocation stopped at ``n_iter_max``."""
        return self.stop_reason != "n_iter_max"

    @property
    def n_poles(self) -> int:
        return self.poles.size

    @property
    def shape(self) -> tuple[int, int]:
        """``(p, m)``: number of fitted outputs and inputs."""
        return self.residues.shape[1], self.residues.shape[2]

    @property
    def polynomial_order(self) -> int | None:
        return self.polynomial.shape[0] - 1 if self.polynomial.shape[0] else None


# --------------------------------------------------------------------------------------------
# input handling shared with the RFA modules
# --------------------------------------------------------------------------------------------
def _check_data(s, F, *, s_name: str = "s", F_name: str = "F"):
    """Validate sample points and data; return ``(s (n,), F (n, p, m))`` complex."""
    try:
        s = _points(s)
    except (ValueError, TypeError) as exc:
        raise type(exc)(str(exc).replace("s ", f"{s_name} ", 1)) from None
    if s.size == 0:
        raise ValueError(f"{s_name} must contain at least one sample point, got an empty array")
    F = np.asarray(F)
    if not np.issubdtype(F.dtype, np.number):
        raise TypeError(f"{F_name} must be a numeric (complex) array, got dtype {F.dtype}")
    F = F.astype(complex)
    if F.ndim == 1:
        F = F[:, None, None]
    if F.ndim != 3:
        raise ValueError(
            f"{F_name} must have shape (n,) for a scalar function or (n, p, m) for a matrix, got "
            f"{F.shape}")
    if F.shape[0] != s.size:
        raise ValueError(
            f"{F_name} has {F.shape[0]} samples along axis 0 but {s_name} has {s.size} points")
    if F.shape[1] == 0 or F.shape[2] == 0:
        raise ValueError(f"{F_name} must have at least one entry, got shape {F.shape}")
    if not np.all(np.isfinite(F)):
        raise ValueError(f"{F_name} contains non-finite values (NaN or inf)")
    return s, F


def _check_polynomial_order(polynomial_order) -> int:
    """Number of polynomial terms for ``polynomial_order`` in (None, 0, 1, 2)."""
    if polynomial_order is None:
        return 0
    if isinstance(polynomial_order, bool) or not isinstance(polynomial_order, numbers.Integral):
        raise TypeError(
            f"polynomial_order must be None, 0, 1 or 2, got {polynomial_order!r} "
            f"({type(polynomial_order).__name__})")
    if not 0 <= int(polynomial_order) <= 2:
        raise ValueError(f"polynomial_order must be None, 0, 1 or 2, got {polynomial_order!r}")
    return int(polynomial_order) + 1


def _check_weights(weights, entry_weights, n: int, p: int, m: int):
    """Return ``(w (n,) or None, W (n, p*m) or None, c (p*m,))``.

    ``w`` is set when the weights are separable (per sample times per entry), ``W`` when
    per-sample-and-entry weights were given.
    """
    w = W = None
    if weights is not None:
        arr = v.real_array("weights", weights)
        if arr.shape == (n,):
            w = arr
        elif arr.shape == (n, p, m):
            W = arr.reshape(n, p * m)
        else:
            raise ValueError(f"weights must have shape (n,) = ({n},) or (n, p, m) = {(n, p, m)}, "
                             f"got {arr.shape}")
        if np.any(arr < 0) or not np.any(arr > 0):
            raise ValueError("weights must be >= 0 and not all zero")
    c = np.ones(p * m)
    if entry_weights is not None:
        e = v.real_array("entry_weights", entry_weights)
        if e.shape != (p, m):
            raise ValueError(f"entry_weights must have shape (p, m) = {(p, m)}, got {e.shape}")
        if np.any(e < 0) or not np.any(e > 0):
            raise ValueError("entry_weights must be >= 0 and not all zero")
        c = e.reshape(-1).astype(float)
    if w is None and W is None:
        w = np.ones(n)
    return w, W, c


def _n_real_equations(s: np.ndarray) -> int:
    # a real sample point gives one real equation (its imaginary row is identically 0 = 0)
    return 2 * s.size - int(np.count_nonzero(s.imag == 0))


# --------------------------------------------------------------------------------------------
# pole sets in real arithmetic
# --------------------------------------------------------------------------------------------
def _split(poles: np.ndarray):
    """Real poles and the Im > 0 representatives of pairs, from a conjugate-closed set."""
    poles = np.asarray(poles, complex)
    real = poles[poles.imag == 0].real
    upper = poles[poles.imag > 0]
    return np.sort(real), upper[np.lexsort((upper.real, upper.imag))]


def _join(real: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Full pole array: reals, then pairs (Im > 0 first) adjacent."""
    pairs = np.empty(2 * upper.size, complex)
    pairs[0::2], pairs[1::2] = upper, np.conj(upper)
    return np.concatenate([real.astype(complex), pairs])


def _basis(s: np.ndarray, real: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Real-coefficient partial-fraction basis ``(n, n_real + 2 n_pairs)``, complex values."""
    n = s.size
    out = np.empty((n, real.size + 2 * upper.size), complex)
    out[:, : real.size] = 1.0 / (s[:, None] - real[None, :])
    a = 1.0 / (s[:, None] - upper[None, :])
    b = 1.0 / (s[:, None] - np.conj(upper)[None, :])
    out[:, real.size::2] = a + b
    out[:, real.size + 1::2] = 1j * (a - b)
    return out


def _poly_basis(s: np.ndarray, n_poly: int) -> np.ndarray:
    return s[:, None] ** np.arange(n_poly)[None, :] if n_poly else np.zeros((s.size, 0), complex)


def _real_stack(X: np.ndarray) -> np.ndarray:
    """Stack real and imaginary parts along axis 0 (the sample axis)."""
    return np.concatenate([X.real, X.imag], axis=0)


def _block_form(real: np.ndarray, upper: np.ndarray):
    """Real ``A`` (block diagonal) and ``b`` with ``c^T (sI - A)^-1 b`` = the basis above."""
    N = real.size + 2 * upper.size
    A = np.zeros((N, N))
    b = np.zeros(N)
    idx = np.arange(real.size)
    A[idx, idx] = real
    b[: real.size] = 1.0
    for k, a in enumerate(upper):
        i = real.size + 2 * k
        A[i, i] = A[i + 1, i + 1] = a.real
        A[i, i + 1], A[i + 1, i] = a.imag, -a.imag
        b[i] = 2.0
    return A, b


def _coefficients_to_residues(coef: np.ndarray, n_real: int, n_pairs: int) -> np.ndarray:
    """Real coefficients ``(n_real + 2 n_pairs, ne)`` -> complex residues of the full pole list."""
    ne = coef.shape[1]
    res = np.empty((n_real + 2 * n_pairs, ne), complex)
    res[:n_real] = coef[:n_real]
    r = coef[n_real::2][:n_pairs] + 1j * coef[n_real + 1::2][:n_pairs]
    res[n_real::2], res[n_real + 1::2] = r, np.conj(r)
    return res


def starting_poles(s, n_poles: int, *, n_real: int | None = None, spacing: str = "lin",
                  damping: float = 0.01) -> np.ndarray:
    """Starting poles spread over the band of the sample points.

    Parameters
    ----------
    s : array_like of complex, shape (n,)
        Sample points, 1/s; the band is ``|Im s|`` (``|s|`` if all are real).
    n_poles : int
        Number of poles (pairs count two).
    n_real : int, optional
        How many of them are real; default ``n_poles % 2``. ``n_poles - n_real`` must be even.
    spacing : {"lin", "log"}
        Spacing of the pair frequencies ``beta`` (midpoints of equal sub-bands, or geometric).
    damping : float
        ``alpha`` in the pairs ``-alpha beta +/- i beta``.

    Returns
    -------
    ndarray of complex, shape (n_poles,)
        Real poles ``-beta_r`` then pairs ``-alpha beta +/- i beta``.
    """
    s = _points(s)
    n_poles = v.integer("n_poles", n_poles, low=1)
    n_real = n_poles % 2 if n_real is None else v.integer("n_real", n_real, low=0, high=n_poles)
    if (n_poles - n_real) % 2:
        raise ValueError(f"n_poles - n_real must be even (pairs), got n_poles={n_poles}, "
                         f"n_real={n_real}")
    spacing = v.choice("spacing", spacing, ("lin", "log"))
    damping = v.real_scalar("damping", damping, low=0.0)
    w = np.abs(s.imag)
    if not np.any(w > 0):
        w = np.abs(s)
    hi = float(w.max())
    if hi == 0.0:
        raise ValueError("s must not be all zero: the band of the initial poles is undefined")
    lo = float(w.min())

    def spread(k: int) -> np.ndarray:
        if k == 0:
            return np.zeros(0)
        if spacing == "log":
            return np.geomspace(max(lo, 1e-4 * hi), hi, k)
        if hi - lo <= 1e-12 * hi:
            return hi * (np.arange(k) + 1.0) / k
        return lo + (hi - lo) * (np.arange(k) + 0.5) / k

    beta = spread((n_poles - n_real) // 2)
    return _join(-spread(n_real), -damping * beta + 1j * beta)


def _check_initial_poles(poles) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(poles))
    if arr.ndim != 1 or arr.size == 0 or not np.issubdtype(arr.dtype, np.number):
        raise ValueError(f"initial_poles must be a non-empty 1-D array of complex poles, got {poles!r}")
    arr = arr.astype(complex)
    if not np.all(np.isfinite(arr)):
        raise ValueError("initial_poles contains non-finite values (NaN or inf)")
    scale = float(np.max(np.abs(arr)))
    arr = np.where(np.abs(arr.imag) <= 1e-14 * scale, arr.real + 0j, arr)
    real, upper = _split(arr)
    lower = arr[arr.imag < 0]
    if lower.size == 0:
        return _join(real, upper)  # only the upper halves were given: complete them
    if lower.size != upper.size or not np.allclose(np.sort_complex(np.conj(lower)),
                                                   np.sort_complex(upper), rtol=1e-10, atol=0):
        raise ValueError("initial_poles must be closed under complex conjugation (or give only the "
                         "poles with Im >= 0)")
    return _join(real, upper)


def _pole_change(old: np.ndarray, new: np.ndarray) -> float:
    """Largest relative change between two pole sets matched one-to-one (Hungarian)."""
    if old.size == 0 or new.size == 0:
        return 0.0 if old.size == new.size else np.inf
    scale = np.maximum(np.abs(new), 1e-6)[:, None]  # normalised units: |a| ~ 1 in the band
    cost = np.abs(new[:, None] - old[None, :]) / scale
    r, c = linear_sum_assignment(cost)
    return float(cost[r, c].max()) if new.size == old.size else np.inf


# --------------------------------------------------------------------------------------------
# the least-squares kernels
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class _Problem:
    s: np.ndarray        # (n,) normalised sample points
    F: np.ndarray        # (n, ne) complex data
    w: np.ndarray | None  # (n,) sample weights if separable
    Wf: np.ndarray       # (n, ne) full weights (sample x entry)
    n_poly: int

    @property
    def separable(self) -> bool:
        return self.w is not None


@dataclass(frozen=True, eq=False)
class _Factor:
    """The weighted, column-scaled, real-stacked basis ``[Phi | s^q]`` of a pole set, QR-factored.

    One factorisation serves both the residue fit with these poles and the next relocation
    (whose residue columns are the same matrix). Separable weights: ``A (2n, K)``, ``d (K,)``,
    ``Q (2n, K)``, ``R (K, K)``; full weights: the same with a leading entry axis.
    """

    real: np.ndarray
    upper: np.ndarray
    M: np.ndarray      # (n, K) complex basis
    A: np.ndarray
    d: np.ndarray
    Q: np.ndarray
    R: np.ndarray


def _rows(X: np.ndarray) -> np.ndarray:
    """Real rows of complex equations: the float view of ``X`` (complex, equation axis last).

    The last axis of length ``n`` becomes ``2n`` interleaved (Re, Im) rows at no cost; every
    least-squares matrix here uses this one row order, so projections and QRs are consistent.
    """
    return np.ascontiguousarray(X).view(np.float64)


def _factor_basis(M: np.ndarray, w: np.ndarray | None, Wf: np.ndarray):
    """``(A, d, Q, R)`` of the weighted real basis of ``M (n, K)``, columns scaled to unit norm.

    Separable weights: ``A (2n, K)``; full weights: ``A (ne, 2n, K)``.
    """
    if w is not None:
        A = _rows((w[:, None] * M).T).T                               # (2n, K)
    else:
        Wt, Mt = np.ascontiguousarray(Wf.T), np.ascontiguousarray(M.T)
        A = _rows(Wt[:, None, :] * Mt[None, :, :]).transpose(0, 2, 1)   # (ne, 2n, K)
    d = np.linalg.norm(A, axis=-2, keepdims=True)
    d[d == 0] = 1.0
    A = A / d
    Q, R = np.linalg.qr(A, mode="reduced")
    return A, d, Q, R


def _solve_factored(A, d, Q, R, F: np.ndarray, w: np.ndarray | None, Wf: np.ndarray):
    """Real least-squares coefficients ``X (K, ne)`` from a factorisation of ``_factor_basis``."""
    if A.shape[-1] == 0:
        return np.zeros((0, F.shape[1]))
    diag = np.abs(np.diagonal(R, axis1=-2, axis2=-1))
    full_rank = bool(np.all(diag.min(axis=-1) > 1e-12 * diag.max(axis=-1)))
    if w is not None:
        B = _rows((w[:, None] * F).T).T                               # (2n, ne)
        if full_rank:
            return scipy.linalg.solve_triangular(R, Q.T @ B) / d[0][:, None]
        # (numerically) rank-deficient basis, e.g. coincident poles: minimum-norm solution
        return np.linalg.lstsq(A, B, rcond=None)[0] / d[0][:, None]
    rhs = _rows((Wf * F).T)[:, :, None]                               # (ne, 2n, 1)
    if full_rank:
        X = np.linalg.solve(R, Q.transpose(0, 2, 1) @ rhs)[:, :, 0]
    else:
        X = np.stack([np.linalg.lstsq(Ae, be, rcond=None)[0][:, 0]
                      for Ae, be in zip(A, rhs, strict=True)])
    return (X / d[:, 0, :]).T


def _basis_lstsq(M: np.ndarray, F: np.ndarray, w: np.ndarray | None, Wf: np.ndarray) -> np.ndarray:
    """Real coefficients ``X (K, ne)`` minimising ``||W_e (M X_e - F_e)||`` per entry.

    ``M (n, K)`` complex basis, ``F (n, ne)`` data; ``w (n,)`` when the weights are separable
    (one least-squares matrix for all entries, a constant entry factor cancels), else the full
    weights ``Wf (n, ne)`` (batched QR). Columns are scaled to unit norm.
    """
    if M.shape[1] == 0:
        return np.zeros((0, F.shape[1]))
    return _solve_factored(*_factor_basis(M, w, Wf), F, w, Wf)


def _factor(pb: _Problem, real: np.ndarray, upper: np.ndarray) -> _Factor:
    M = np.hstack([_basis(pb.s, real, upper), _poly_basis(pb.s, pb.n_poly)])
    return _Factor(real, upper, M, *_factor_basis(M, pb.w, pb.Wf))


def _residue_fit(pb: _Problem, fac: _Factor):
    """Least-squares residues and polynomial terms with the poles of ``fac``: ``coef (K, ne)``."""
    return _solve_factored(fac.A, fac.d, fac.Q, fac.R, pb.F, pb.w, pb.Wf)


def _r_factor(Y: np.ndarray) -> np.ndarray:
    """Triangular factor of the stacked blocks ``Y (n_blocks, rows, cols)`` by a one-level TSQR
    (QR of each block, then of the stacked factors): the ``R`` of ``qr(vstack(Y))`` up to row
    signs, about twice as fast for the tall stacks of the relocation (blocks stay in cache)."""
    nb, rows, cols = Y.shape
    if nb > 1 and rows >= cols:
        Y = np.linalg.qr(Y, mode="r")
    return np.linalg.qr(Y.reshape(-1, cols), mode="r")


def _relocate(pb: _Problem, fac: _Factor, stable: bool):
    """One relaxed pole-relocation step from the poles of ``fac``; returns ``(real, upper)``."""
    F, Wf = pb.F, pb.Wf
    n, ne = F.shape
    N = fac.real.size + 2 * fac.upper.size
    Sig = np.hstack([fac.M[:, :N], np.ones((n, 1))])                # sigma columns
    # sigma part, per entry: -W F_e * [Phi, 1] with columns scaled to unit norm (shared by the
    # entries); the norms need no product: ||col_j||^2 = sum_k |Sig_kj|^2 sum_e |G_ke|^2
    G = -(Wf * F)
    d2 = np.sqrt(np.sum(np.abs(G) ** 2, axis=1) @ np.abs(Sig) ** 2)
    d2[d2 == 0] = 1.0
    # complex (N+1, ne, n), viewed as real rows (N+1, ne, 2n): the transposed entry blocks
    # (contiguous operands: the broadcast product is ~7x faster than on transposed views)
    St, Gt = np.ascontiguousarray((Sig / d2).T), np.ascontiguousarray(G.T)
    A2t = _rows(St[:, None, :] * Gt[None, :, :])
    # project each entry's sigma block onto the complement of its residue columns: R22 of the
    # QR of [A1_e | A2_e] up to an orthogonal factor (Deschrijver's compression). Q1 is
    # orthonormal to round-off (Householder), so one pass is as accurate as the full QR.
    Q1 = fac.Q
    if pb.separable:
        Yt = A2t.reshape(-1, 2 * n)
        Yt = Yt - (Yt @ Q1) @ Q1.T                                  # ((N+1) ne, 2n)
        Y = Yt.reshape(N + 1, ne, 2 * n).transpose(1, 2, 0)         # (ne, 2n, N+1)
    else:
        Yt = A2t.transpose(1, 0, 2)                                 # (ne, N+1, 2n)
        Yt = Yt - (Yt @ Q1) @ Q1.transpose(0, 2, 1)
        Y = Yt.transpose(0, 2, 1)
    R = _r_factor(Y)
    # relaxed non-triviality: scale * Re sum_k sigma(s_k) = scale * n
    scale = np.linalg.norm(Wf * F) / n
    row = scale * np.sum(Sig, axis=0).real / d2
    AA = np.vstack([R, row[None, :]])
    bb = np.zeros(AA.shape[0])
    bb[-1] = scale * n
    y = np.linalg.lstsq(AA, bb, rcond=None)[0]
    c = y / d2
    dt = c[N]
    if not _D_LOW <= abs(dt) <= _D_HIGH:
        # pin d and solve the non-relaxed problem for the pole coefficients
        dt = np.copysign(_D_LOW if abs(dt) < _D_LOW else _D_HIGH, dt if dt != 0 else 1.0)
        yN = dt * d2[N]
        c = np.append(np.linalg.lstsq(R[:, :N], -R[:, N] * yN, rcond=None)[0] / d2[:N], dt)
    A, b = _block_form(fac.real, fac.upper)
    z = np.linalg.eigvals(A - np.outer(b, c[:N]) / dt)
    if stable:
        z = -np.abs(z.real) + 1j * z.imag
    return _split(z)


def _weighted_error(pb: _Problem, Fhat: np.ndarray) -> float:
    den = np.linalg.norm(pb.Wf * pb.F)
    num = np.linalg.norm(pb.Wf * (Fhat - pb.F))
    return float(num / den) if den > 0 else float(num)


def _contributions(pb: _Problem, real: np.ndarray, upper: np.ndarray, coef: np.ndarray,
                   c: np.ndarray) -> np.ndarray:
    """``max_k ||c o (pole term)_k||_F / max_k ||c o F_k||_F`` per real pole / pair."""
    s = pb.s
    fmax = np.max(np.linalg.norm(c * pb.F, axis=1))
    if fmax == 0:
        fmax = 1.0
    nr = real.size
    Cw = coef * c[None, :]
    out_r = np.linalg.norm(Cw[:nr], axis=1) * np.max(1.0 / np.abs(s[:, None] - real[None, :]),
                                                    axis=0) if nr else np.zeros(0)
    if upper.size:
        a = 1.0 / (s[:, None] - upper[None, :])
        b = 1.0 / (s[:, None] - np.conj(upper)[None, :])
        p1, p2 = a + b, 1j * (a - b)
        Rr, Ri = Cw[nr::2][: upper.size], Cw[nr + 1::2][: upper.size]
        n11 = np.sum(Rr * Rr, axis=1)
        n22 = np.sum(Ri * Ri, axis=1)
        n12 = np.sum(Rr * Ri, axis=1)
        sq = (np.abs(p1) ** 2 * n11 + np.abs(p2) ** 2 * n22 + 2 * (p1 * np.conj(p2)).real * n12)
        out_c = np.sqrt(np.max(np.maximum(sq, 0.0), axis=0))
    else:
        out_c = np.zeros(0)
    return out_r / fmax, out_c / fmax


# --------------------------------------------------------------------------------------------
# drivers
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class _Fit:
    real: np.ndarray
    upper: np.ndarray
    coef: np.ndarray
    Fhat: np.ndarray
    error: float
    history: tuple
    n_iter: int
    stop_reason: str
    removed: np.ndarray


def _fit_fixed_order(pb: _Problem, poles0: np.ndarray, c: np.ndarray, s0: float, *, stable: bool,
                     n_iter_max: int, pole_tol: float, error_rtol: float, remove_spurious: bool,
                     spurious_tol: float) -> _Fit:
    real, upper = _split(poles0)
    if stable:
        real, upper = -np.abs(real), -np.abs(upper.real) + 1j * upper.imag
    fac = _factor(pb, real, upper)
    old = _join(real, upper)
    history = []
    best = None
    best_err = []          # best error so far, after each step
    reason = "n_iter_max"
    for it in range(n_iter_max):
        real, upper = _relocate(pb, fac, stable)
        fac = _factor(pb, real, upper)    # residues now, and the next relocation
        new = _join(real, upper)
        change = _pole_change(old, new)
        coef = _residue_fit(pb, fac)
        Fhat = fac.M @ coef
        err = _weighted_error(pb, Fhat)
        history.append(VectorFitIteration(poles=new * s0, change=change, relative_error=err))
        logger.debug("VF iteration %d: pole change %.3e, relative error %.3e", it + 1, change, err)
        if best is None or err <= best[0]:
            best = (err, real, upper, coef, Fhat)
        best_err.append(best[0])
        old = new
        if change < pole_tol:
            reason = "poles settled"
            break
        if err <= _ERROR_FLOOR:
            reason = "error at round-off"
            break
        # poles that do not matter (clusters, far outside the band) may keep moving at
        # round-off level while the fit no longer improves: stop on a stagnating error too
        if (len(best_err) > _PATIENCE
                and best_err[-1] >= (1.0 - error_rtol) * best_err[-1 - _PATIENCE]):
            reason = "error stagnated"
            break
    err, real, upper, coef, Fhat = best
    removed = np.zeros(0, complex)
    if remove_spurious and real.size + upper.size:
        cr, cc = _contributions(pb, real, upper, coef, c)
        keep_r, keep_c = cr >= spurious_tol, cc >= spurious_tol
        if not (keep_r.all() and keep_c.all()):
            removed = _join(real[~keep_r], upper[~keep_c]) * s0
            logger.info("removing %d spurious pole(s): %s", removed.size, removed)
            real, upper = real[keep_r], upper[keep_c]
            fac = _factor(pb, real, upper)
            coef = _residue_fit(pb, fac)
            Fhat = fac.M @ coef
            err = _weighted_error(pb, Fhat)
    return _Fit(real, upper, coef, Fhat, err, tuple(history), len(history), reason, removed)


@blas_confined
def vector_fit(
    s,
    F,
    n_poles,
    polynomial_order: int | None = None,
    *,
    stable: bool = False,
    weights=None,
    entry_weights=None,
    initial_poles=None,
    n_real_initial: int | None = None,
    initial_spacing: str = "lin",
    n_iter_max: int = 30,
    pole_tol: float = 1e-10,
    error_rtol: float = 0.1,
    tol: float | None = None,
    max_poles: int = 80,
    remove_spurious: bool = True,
    spurious_tol: float = 1e-6,
) -> VectorFitResult:
    """Fit ``F(s) ~ sum_n R_n/(s - a_n) + D0 + D1 s + D2 s^2`` with poles common to all entries.

    Parameters
    ----------
    s : array_like of complex, shape (n,)
        Sample points, 1/s: ``i omega`` on the imaginary axis, or ``a + i omega`` for
        exponentially windowed data. Only one of each conjugate pair is needed (real system).
    F : array_like of complex, shape (n, p, m) or (n,)
        Data ``F[k, i, j]`` at ``s[k]`` (a 1-D array is a scalar function, fitted as (n, 1, 1)).
    n_poles : int or "auto"
        Number of poles (a conjugate pair counts two), or ``"auto"``: add pole pairs (each at
        the frequency of the largest weighted error) until ``relative_error <= tol`` or
        ``max_poles`` is reached.
    polynomial_order : {None, 0, 1, 2}, optional
        ``None``: strictly proper; ``0``: ``D0``; ``1``: ``D0 + D1 s``; ``2``: ``+ D2 s^2``.
    stable : bool, optional
        Reflect poles with ``Re a > 0`` into the left half plane at every step. Off by default:
        unstable poles of the data are kept.
    weights : array_like of float, shape (n,) or (n, p, m), optional
        Non-negative per-sample (or per-sample-and-entry) weights of the least-squares fit.
    entry_weights : array_like of float, shape (p, m), optional
        Non-negative per-entry weights, e.g. ``1 / max_k |F_ij|`` so that every entry counts
        relatively. They enter the pole relocation, the error measure and the spurious-pole
        test (the residues of each entry are fitted separately, where a constant factor cancels).
    initial_poles : array_like of complex, optional
        Starting poles (conjugate-closed, or only those with ``Im >= 0``); their number must
        equal ``n_poles`` when that is an integer. Default: :func:`starting_poles` over the band.
    n_real_initial : int, optional
        Number of real poles among the default starting poles (default ``n_poles % 2``).
    initial_spacing : {"lin", "log"}, optional
        Spacing of the default starting pole frequencies.
    n_iter_max : int, optional
        Maximum number of relocation steps per fit.
    pole_tol : float, optional
        Stop when the largest relative pole change of a step is below this.
    error_rtol : float, optional
        Also stop when the best weighted error improved by less than this fraction over the
        last three steps (poles that do not matter may keep moving at round-off level).
    tol : float, optional
        Target weighted relative error of ``n_poles="auto"`` and the threshold above which a
        :class:`~whirlrom.warnings.FitWarning` is issued; default :data:`DEFAULT_TOL` (1e-3).
    max_poles : int, optional
        Largest order tried by ``n_poles="auto"``.
    remove_spurious : bool, optional
        Drop poles whose largest contribution ``max_k ||R_n/(s_k - a_n)|| / max_k ||F_k||``
        (pairs together, entry weights applied) is below ``spurious_tol``, then refit residues.
    spurious_tol : float, optional
        Threshold of the spurious-pole test.

    Returns
    -------
    VectorFitResult
        Poles, residues, polynomial terms, errors and the relocation history. The result of the
        lowest-error relocation step is kept.

    Raises
    ------
    ValueError, TypeError
        Empty or non-finite ``s``/``F``, mismatched shapes, invalid ``polynomial_order`` or
        ``n_poles``, or more unknowns per entry (``2 n_poles + polynomial terms``) than real
        equations (``2 n`` minus one per real sample point).

    Warns
    -----
    FitWarning
        When the weighted relative error exceeds ``tol`` (or ``max_poles`` is reached), and when
        poles with ``Re a > 0`` lie far outside the band (``|a| > 10 max|s|``): those are not
        identified by the data and usually replace a missing polynomial term.
    """
    s, F = _check_data(s, F)
    n, p, m = F.shape
    n_poly = _check_polynomial_order(polynomial_order)
    auto = isinstance(n_poles, str)
    if auto:
        if n_poles != "auto":
            raise ValueError(f"n_poles must be a positive integer or 'auto', got {n_poles!r}")
    elif isinstance(n_poles, bool) or not isinstance(n_poles, numbers.Integral):
        raise TypeError(f"n_poles must be a positive integer or 'auto', got {n_poles!r} "
                        f"({type(n_poles).__name__})")
    elif n_poles < 1:
        raise ValueError(f"n_poles must be a positive integer or 'auto', got {n_poles}")
    stable = bool(stable)
    w, W, c = _check_weights(weights, entry_weights, n, p, m)
    n_iter_max = v.integer("n_iter_max", n_iter_max, low=1)
    pole_tol = v.real_scalar("pole_tol", pole_tol, low=0.0)
    error_rtol = v.real_scalar("error_rtol", error_rtol, low=0.0, high=1.0)
    tol = DEFAULT_TOL if tol is None else v.real_scalar("tol", tol, low=0.0, low_open=True)
    max_poles = v.integer("max_poles", max_poles, low=1)
    spurious_tol = v.real_scalar("spurious_tol", spurious_tol, low=0.0)
    initial_spacing = v.choice("initial_spacing", initial_spacing, ("lin", "log"))
    n_eq = _n_real_equations(s)

    def check_order(N: int, name: str):
        if 2 * N + n_poly > n_eq:
            raise ValueError(
                f"{name}: {N} poles and {n_poly} polynomial term(s) need {2 * N + n_poly} real "
                f"equations per entry for the pole relocation, but the {n} sample points give "
                f"only {n_eq}; use fewer poles or more samples")

    if initial_poles is not None:
        poles0 = _check_initial_poles(initial_poles)
        if not auto and poles0.size != n_poles:
            raise ValueError(f"initial_poles has {poles0.size} poles but n_poles={n_poles}")
    elif auto:
        poles0 = starting_poles(s, 2, n_real=0, spacing=initial_spacing)
    else:
        check_order(n_poles, "n_poles")
        poles0 = starting_poles(s, n_poles, n_real=n_real_initial, spacing=initial_spacing)
    check_order(poles0.size, "n_poles")

    # frequency normalisation keeps the basis columns O(1) and the poles near the unit circle
    s0 = float(np.max(np.abs(s)))
    if s0 == 0.0:
        raise ValueError("s must not be all zero")
    Wf = (w[:, None] if W is None else W) * c[None, :]
    pb = _Problem(s=s / s0, F=F.reshape(n, p * m), w=None if W is not None else w, Wf=Wf,
                  n_poly=n_poly)
    kw = dict(stable=stable, n_iter_max=n_iter_max, pole_tol=pole_tol, error_rtol=error_rtol,
              remove_spurious=remove_spurious, spurious_tol=spurious_tol)
    fit = _fit_fixed_order(pb, poles0 / s0, c, s0, **kw)
    hit_max = False
    if auto:
        n_max = min(max_poles, (n_eq - n_poly) // 2)
        last = fit
        # each step adds one pair; spurious-pole removal may undo it, so bound the steps
        for _ in range(n_max // 2 + 1):
            if fit.error <= tol:
                break
            current = _join(last.real, last.upper)
            if current.size + 2 > n_max:
                break
            # warm start: the last poles plus a pair where the weighted error is largest
            k = int(np.argmax(np.linalg.norm(pb.Wf * (last.Fhat - pb.F), axis=1)))
            beta = abs(pb.s[k].imag) or abs(pb.s[k]) or 1.0
            new = _join(np.zeros(0), np.array([-0.01 * beta + 1j * beta]))
            last = _fit_fixed_order(pb, np.concatenate([current, new]), c, s0, **kw)
            logger.info("auto order: %d poles -> relative error %.3e",
                        last.real.size + 2 * last.upper.size, last.error)
            if last.error < fit.error:
                fit = last
        hit_max = fit.error > tol

    result = _make_result(fit, pb, s0, F, c, p, m)
    far = result.poles[(result.poles.real > 0) & (np.abs(result.poles) > _FAR * s0)]
    if far.size:
        warnings.warn(
            f"vector_fit: {far.size} pole(s) with Re > 0 lie far outside the band "
            f"(|a| > {_FAR:g} max|s| = {_FAR * s0:.3g} 1/s, e.g. {far[0]:.3g}); the data cannot "
            "identify them and they usually stand in for a missing polynomial term, but they make "
            "a state-space model unstable. Try a higher polynomial_order, or stable=True if the "
            "system is known to be stable.", FitWarning, stacklevel=v.user_stacklevel())
    if result.relative_error > tol:
        why = (f"the largest order ({max_poles} poles, or what the {n} samples allow) was reached"
               if auto and hit_max else f"with {result.n_poles} poles")
        warnings.warn(
            f"vector_fit: weighted relative error {result.relative_error:.3g} exceeds "
            f"tol={tol:.3g} ({why}; worst entry max-error {result.max_error_per_entry.max():.3g}). "
            "Try more poles (or n_poles='auto'), a polynomial_order (0..2) if the data do not "
            "vanish at high frequency, stable=False if the data may hold unstable poles, or "
            "weights/entry_weights to balance the entries.", FitWarning, stacklevel=v.user_stacklevel())
    return result


def _make_result(fit: _Fit, pb: _Problem, s0: float, F: np.ndarray, c: np.ndarray, p: int,
                 m: int) -> VectorFitResult:
    n = F.shape[0]
    nr, nc = fit.real.size, fit.upper.size
    N = nr + 2 * nc
    poles = _join(fit.real, fit.upper) * s0
    residues = (_coefficients_to_residues(fit.coef[:N], nr, nc) * s0).reshape(N, p, m)
    poly = fit.coef[N:] / (s0 ** np.arange(pb.n_poly))[:, None]
    metrics = _error_metrics(F, fit.Fhat.reshape(n, p, m), pb.Wf.reshape(n, p, m))
    return VectorFitResult(
        poles=poles, residues=residues, polynomial=poly.reshape(pb.n_poly, p, m),
        history=fit.history, n_iter=fit.n_iter, stop_reason=fit.stop_reason,
        removed_poles=fit.removed, **metrics)


def _error_metrics(F: np.ndarray, Fhat: np.ndarray, W: np.ndarray) -> dict:
    """rms, weighted relative, per-entry norm-relative and max-relative errors of a fit.

    ``F``, ``Fhat`` and the weights ``W`` have shape (n, p, m). An identically zero entry is
    measured against the largest entry instead (no 0/0).
    """
    resid = Fhat - F
    den = np.linalg.norm(W * F)
    num = np.linalg.norm(W * resid)
    err_norm = np.linalg.norm(resid, axis=0)
    dat_norm = np.linalg.norm(F, axis=0)
    err_max = np.max(np.abs(resid), axis=0)
    dat_max = np.max(np.abs(F), axis=0)
    tiny = np.finfo(float).tiny
    dat_norm = np.where(dat_norm > 0, dat_norm, max(dat_norm.max(), tiny))
    dat_max = np.where(dat_max > 0, dat_max, max(dat_max.max(), tiny))
    return dict(rms_error=float(np.sqrt(np.mean(np.abs(resid) ** 2))),
                relative_error=float(num / den) if den > 0 else float(num),
                error_per_entry=err_norm / dat_norm, max_error_per_entry=err_max / dat_max)
