"""Frequencies and damping ratios from free-decay time responses.

Two subspace methods on uniformly sampled records ``y[n_samples, n_channels]`` that share
their poles across channels (free response of one linear system):

* :func:`matrix_pencil` (Hua & Sarkar 1990): Hankel matrices of every channel stacked, SVD,
  truncation to the model order, poles ``z = eig(W1^+ W2)`` from the shift invariance of the
  dominant right singular vectors.
* :func:`era` (Juang & Pappa 1985) for a free response: block Hankel matrices ``H0``, ``H1`` of
  the output vectors, ``A = S^-1/2 U^H H1 V S^-1/2`` from the truncated SVD of ``H0``.

The discrete poles map to continuous ones as ``lambda = ln(z) / dt`` (principal branch: the
frequencies must be below the Nyquist frequency ``1 / (2 dt)``). The order is chosen from the
singular values (above a noise floor estimated by their median, or a relative threshold), or
given. Residues come from a linear
least-squares fit of ``y_c[k] = sum_i R_ci z_i^k``.
"""

from __future__ import annotations

import logging
import math
import warnings
from dataclasses import dataclass

import numpy as np

from .. import _eigen
from .. import _validation as v
from ..warnings import IdentificationWarning

__all__ = ["ModalIdResult", "matrix_pencil", "era", "select_order"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class ModalIdResult:
    """Identified modes of a free-decay record, sorted by frequency (read-only arrays).

    A model of the record (poles and residues per channel, :meth:`reconstruct`), not a
    solution of a coupled system: the solvers' mode type is :class:`whirlrom.modes.Modes`.
    For real records each complex-conjugate pair is listed once (``Im lambda > 0``) and real
    poles once.

    Parameters
    ----------
    poles : ndarray, complex, shape (k,)
        Continuous-time poles ``lambda``, 1/s.
    frequency_hz : ndarray, shape (k,)
        Damped frequency ``|Im lambda| / (2 pi)``, Hz.
    damping_ratio : ndarray, shape (k,)
        ``-Re lambda / |lambda|`` (negative for growing modes).
    amplitudes : ndarray, shape (n_channels, k)
        Amplitude of each mode in each channel at the first sample (``2 |R|`` for a pair of a
        real record, ``|R|`` otherwise), in the units of ``y``.
    phases : ndarray, shape (n_channels, k)
        Phase ``arg R`` at the first sample, rad: the pair contributes
        ``amplitude exp(Re lambda t) cos(Im lambda t + phase)``.
    residues : ndarray, complex, shape (n_channels, k)
        Complex residues ``R`` (``y_c(t) = sum R e^{lambda t} + c.c.`` for pairs of a real
        record).
    singular_values : ndarray
        Singular values of the (block) Hankel matrix, normalised by the largest.
    order : int
        Number of discrete poles of the model (a pair counts 2).
    method : str
        ``'matrix pencil'`` or ``'era'``.
    all_poles : ndarray, complex, shape (order,)
        Every identified pole (both members of the pairs).
    all_residues : ndarray, complex, shape (n_channels, order)
    dt : float
        Sampling interval, s.
    real_record : bool
        Whether the record was real (then conjugate pairs are listed once).
    """

    poles: np.ndarray
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    amplitudes: np.ndarray
    phases: np.ndarray
    residues: np.ndarray
    singular_values: np.ndarray
    order: int
    method: str
    all_poles: np.ndarray
    all_residues: np.ndarray
    dt: float
    real_record: bool = True

    def __post_init__(self):
        for name in ("poles", "residues", "all_poles", "all_residues"):
            object.__setattr__(self, name, v.frozen_array(getattr(self, name), complex))
        for name in ("frequency_hz", "damping_ratio", "amplitudes", "phases", "singular_values"):
            object.__setattr__(self, name, v.frozen_array(getattr(self, name), float))

    def reconstruct(self, n_samples: int) -> np.ndarray:
        """Model response ``y[n_samples, n_channels]`` at ``t_k = k dt`` (real for real
        records, whose conjugate pairs cancel the imaginary part to round-off).

        Parameters
        ----------
        n_samples : int
            Number of samples from ``t = 0``.
        """
        n = v.integer("n_samples", n_samples, low=1)
        t = np.arange(n) * self.dt
        Y = np.exp(np.outer(t, self.all_poles)) @ self.all_residues.T
        return Y.real if self.real_record else Y


def _as_record(y) -> tuple[np.ndarray, bool]:
    arr = np.asarray(y)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise ValueError(f"y must have shape (n_samples,) or (n_samples, n_channels), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("y contains non-finite values (NaN or inf)")
    if arr.shape[0] < 4:
        raise ValueError(f"y must have at least 4 samples, got {arr.shape[0]}")
    real = np.isrealobj(arr)
    # real records stay real: the Hankel SVD then costs a quarter of the complex one
    return (arr.astype(float) if real else arr.astype(complex)), real


def select_order(singular_values, *, rtol: float | None = None, max_order: int | None = None,
                 criterion: str = "noise") -> int:
    """Model order from the singular values of a Hankel matrix.

    Parameters
    ----------
    singular_values : array_like
        Singular values in decreasing order.
    rtol : float, optional
        Keep the singular values above ``rtol * s_max`` (overrides ``criterion``).
    max_order : int, optional
        Upper bound of the order.
    criterion : {'noise', 'gap'}
        ``'noise'`` (default): keep the values above ``max(5 median(s), 1e-12 s_max)``. When
        the Hankel matrix has many more singular values than the model order (the default
        pencil gives hundreds) the median estimates the noise level, and noise singular values
        of a random Hankel matrix stay within a small factor (~2) of it; ``1e-12`` is the
        double-precision floor for noise-free records. ``'gap'``: the position of the largest
        ratio ``s_k / s_{k+1}`` among the values above ``1e-13 s_max``; fails when modal
        amplitudes differ by more than the signal-to-noise ratio (e.g. one growing mode).
    """
    s = np.asarray(singular_values, float)
    if s.size == 0 or s[0] <= 0:
        raise ValueError("singular_values must be non-empty with a positive largest value")
    v.choice("criterion", criterion, ("noise", "gap"))
    s = s / s[0]
    kmax = s.size if max_order is None else min(s.size, int(max_order))
    if rtol is not None:
        r = v.real_scalar("rtol", rtol, low=0.0, high=1.0, low_open=True)
        return max(1, min(int(np.sum(s > r)), kmax))
    if criterion == "noise":
        thr = max(5.0 * float(np.median(s)), 1e-12)
        return max(1, min(int(np.sum(s > thr)), kmax))
    if kmax == s.size and s.size > 1:
        kmax = s.size - 1  # a gap needs a value after it
    above = np.flatnonzero(s[:kmax] > 1e-13)
    if above.size == 0:
        return 1
    last = int(above[-1]) + 1
    tail = np.maximum(s[1:last + 1], 1e-300)
    gaps = np.log(s[:last]) - np.log(tail)
    return int(np.argmax(gaps)) + 1


def _finish(z: np.ndarray, Y: np.ndarray, real: bool, dt: float, sv: np.ndarray, method: str):
    with np.errstate(divide="ignore"):
        lam = np.log(z.astype(complex)) / dt
    if np.any(~np.isfinite(lam)):
        raise ValueError(f"{method}: a discrete pole is 0 (order too high for the record?)")
    N = Y.shape[0]
    Zv = np.exp(np.outer(np.arange(N) * dt, lam))  # z_i^k, stable evaluation via exp
    R, *_ = np.linalg.lstsq(Zv, Y, rcond=None)  # (order, n_channels)
    R = R.T
    # poles near the Nyquist limit are aliased or fitted noise
    fny = math.pi / dt
    if np.any(np.abs(lam.imag) > 0.95 * fny):
        warnings.warn(
            f"{method}: poles within 5 % of the Nyquist frequency {fny / (2 * math.pi):.6g} Hz; "
            "sample faster or lower the order.", IdentificationWarning, stacklevel=v.user_stacklevel(),
        )
    scale = max(float(np.max(np.abs(lam))), 1e-300)
    if real:
        tol = 1e-9 * scale
        keep = lam.imag > tol
        isreal = np.abs(lam.imag) <= tol
        sel = np.flatnonzero(keep | isreal)
        poles = np.where(isreal[sel], lam[sel].real + 0j, lam[sel])
        res = R[:, sel]
        amp = np.where(isreal[sel][None, :], np.abs(res), 2.0 * np.abs(res))
        n_unpaired = int(np.sum(keep)) - int(np.sum(lam.imag < -tol))
        if n_unpaired != 0:
            warnings.warn(
                f"{method}: the identified poles of a real record are not in conjugate pairs "
                f"({n_unpaired:+d}); the order is probably odd or too high.",
                IdentificationWarning, stacklevel=v.user_stacklevel(),
            )
    else:
        poles, res = lam, R
        amp = np.abs(res)
    order = np.lexsort((poles.real, np.abs(poles.imag)))
    poles, res, amp = poles[order], res[:, order], amp[:, order]
    return ModalIdResult(
        poles=poles, frequency_hz=_eigen.frequency_hz(poles), damping_ratio=_eigen.damping_ratio(poles),
        amplitudes=amp, phases=np.angle(res), residues=res, singular_values=sv,
        order=int(lam.size), method=method, all_poles=lam, all_residues=R, dt=dt,
        real_record=real,
    )


def matrix_pencil(y, dt: float, *, order: int | None = None, rtol: float | None = None,
                  pencil: int | None = None) -> ModalIdResult:
    """Matrix-pencil identification of a (multi-channel) free-decay record.

    Parameters
    ----------
    y : array_like, shape (n_samples,) or (n_samples, n_channels)
        Uniformly sampled free response, starting at ``t = 0`` (real or complex).
    dt : float
        Sampling interval, s (> 0).
    order : int, optional
        Number of discrete poles (a conjugate pair counts 2). Default: from the singular
        values (:func:`select_order`, noise-floor criterion, or ``rtol``).
    rtol : float, optional
        Relative singular-value threshold for the automatic order.
    pencil : int, optional
        Pencil parameter ``L`` (columns - 1 of the Hankel matrices), ``order <= L <= N - order``;
        default ``N // 3`` (Hua & Sarkar: N/3..N/2 minimises the noise sensitivity).

    Returns
    -------
    ModalIdResult
    """
    Y, real = _as_record(y)
    dt = v.real_scalar("dt", dt, low=0.0, low_open=True)
    N, C = Y.shape
    L = N // 3 if pencil is None else v.integer("pencil", pencil, low=1, high=N - 2)
    rows = N - L
    # Hankel of each channel: Yc[i, j] = y_c[i + j], i < N - L, j <= L; channels stacked
    idx = np.arange(rows)[:, None] + np.arange(L + 1)[None, :]
    H = np.concatenate([Y[idx, c] for c in range(C)], axis=0)
    _, s, Vh = np.linalg.svd(H, full_matrices=False)
    sv = s / s[0]
    M = (select_order(s, rtol=rtol, max_order=min(L, rows)) if order is None
         else v.integer("order", order, low=1, high=min(L, rows * C)))
    W = Vh[:M].T  # (L + 1, M): its columns span the vectors (1, z_i, ..., z_i^L)
    z = np.linalg.eigvals(np.linalg.lstsq(W[:-1], W[1:], rcond=None)[0])
    return _finish(z, Y, real, dt, sv, "matrix pencil")


def era(y, dt: float, *, order: int | None = None, rtol: float | None = None,
        block_rows: int | None = None) -> ModalIdResult:
    """Eigensystem realisation algorithm on a (multi-channel) free-decay record.

    The free response ``y_k = C A^k x0`` plays the part of the Markov parameters.

    Parameters
    ----------
    y : array_like, shape (n_samples,) or (n_samples, n_channels)
        Uniformly sampled free response, starting at ``t = 0``.
    dt : float
        Sampling interval, s (> 0).
    order : int, optional
        Number of discrete poles; default from the singular values (:func:`select_order`,
        noise-floor criterion, or ``rtol``).
    rtol : float, optional
        Relative singular-value threshold for the automatic order.
    block_rows : int, optional
        Block rows ``r`` of the Hankel matrix (columns ``N - r``); default makes it about
        square, ``r = N // (n_channels + 1)``.

    Returns
    -------
    ModalIdResult
    """
    Y, real = _as_record(y)
    dt = v.real_scalar("dt", dt, low=0.0, low_open=True)
    N, C = Y.shape
    r = max(2, N // (C + 1)) if block_rows is None else v.integer("block_rows", block_rows,
                                                                   low=2, high=N - 2)
    cols = N - r  # the shifted matrix H1 then reaches the last sample
    # H0[(i, c), j] = y_c[i + j], H1[(i, c), j] = y_c[i + j + 1]
    idx = np.arange(r)[:, None] + np.arange(cols)[None, :]
    H0 = Y[idx].transpose(0, 2, 1).reshape(r * C, cols)
    H1 = Y[idx + 1].transpose(0, 2, 1).reshape(r * C, cols)
    U, s, Vh = np.linalg.svd(H0, full_matrices=False)
    sv = s / s[0]
    M = (select_order(s, rtol=rtol) if order is None
         else v.integer("order", order, low=1, high=s.size))
    Sm = 1.0 / np.sqrt(s[:M])
    A = (Sm[:, None] * (U[:, :M].conj().T @ H1 @ Vh[:M].conj().T)) * Sm[None, :]
    z = np.linalg.eigvals(A)
    return _finish(z, Y, real, dt, sv, "era")
