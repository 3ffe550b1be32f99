"""The rectangle-rule Laplace transform of uniform time samples (pulse identification).

``dt sum_n x_n e^{-s t_n}`` at any ``s``: one FFT per channel on a uniform grid whose spacing
divides the sampling frequency, a blocked DFT-matrix product otherwise (notes of
:mod:`whirlrom.identification.pulse`).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["laplace_samples"]

_BLOCK_ELEMENTS = 1 << 21  # complex entries of one DFT block (32 MB)
_MAX_FFT_LENGTH = 1 << 22  # longest FFT used for a uniform grid (beyond: the direct product)


def _exp_block(s: np.ndarray, dt: float, nb: int) -> np.ndarray:
    """``E[k, m] = exp(-s_k m dt)`` for m < nb by doubling: ``E[:, m + p] = E[:, m] e^{-s p dt}``
    with a direct exponential for each power of two ``p``, so every entry carries about
    log2(nb) roundings (~1e-15) instead of nb (recurrence) and costs one complex product."""
    E = np.empty((s.size, nb), dtype=complex)
    E[:, 0] = 1.0
    filled = 1
    while filled < nb:
        m = min(filled, nb - filled)
        np.multiply(E[:, :m], np.exp(-s * (filled * dt))[:, None], out=E[:, filled:filled + m])
        filled += m
    return E


def _fft_layout(s: np.ndarray, dt: float):
    """``(a, k0, N)`` when ``s_k = a + i (k0 + k) 2 pi / (N dt)`` (a uniform grid whose spacing
    divides the sampling frequency, such as the default 0..f_max grid: N = 1100 * 20), else None."""
    if s.size < 16:
        return None
    a = float(s[0].real)
    w = s.imag
    dw = (w[-1] - w[0]) / (w.size - 1)
    if dw <= 0 or np.any(s.real != a):
        return None
    if np.max(np.abs(np.diff(w) - dw)) > 1e-9 * dw:
        return None
    N = 2.0 * math.pi / (dw * dt)
    k0 = w[0] / dw
    if abs(N - round(N)) > 1e-6 or abs(k0 - round(k0)) > 1e-6 or round(N) > _MAX_FFT_LENGTH or round(N) < 2:
        return None
    return a, int(round(k0)), int(round(N))


def _laplace_fft(x, dt, s, t0, a, k0, N):
    """The rectangle rule on a grid of :func:`_fft_layout` by one FFT of length N.

    ``sum_n x_n e^{-s_k n dt} = sum_n (x_n e^{-a n dt}) e^{-2 pi i (k0 + k) n / N}``; samples
    beyond N are folded onto ``n mod N`` (the kernel has period N), so any record length is
    exact. Equal to the direct sum up to rounding."""
    n = x.shape[0]
    xw = x * np.exp(-a * dt * np.arange(n))[:, None] if a != 0.0 else x
    if n > N:
        pad = (-n) % N
        xw = np.concatenate([xw, np.zeros((pad, x.shape[1]), dtype=xw.dtype)])
        xw = xw.reshape(-1, N, x.shape[1]).sum(0)
    idx = (k0 + np.arange(s.size)) % N
    if np.isrealobj(xw) and idx.max() <= N // 2:
        X = np.fft.rfft(xw, n=N, axis=0)  # real records: half the work
    else:
        X = np.fft.fft(xw, n=N, axis=0)
    return X[idx] * (dt * np.exp(-s * t0))[:, None]


def laplace_samples(x, dt: float, s, t0: float = 0.0) -> np.ndarray:
    """Rectangle-rule Laplace transform of uniform samples: ``dt sum_n x_n e^{-s t_n}``.

    With ``t_n = t0 + n dt``. For a record whose content has decayed at both ends and whose
    spectrum is negligible beyond the Nyquist frequency this equals the continuous
    transform ``int x(t) e^{-s t} dt`` at any ``s`` (no bins; see the module notes).

    Parameters
    ----------
    x : array_like, shape (n_t,) or (n_t, k)
        Samples (real or complex).
    dt : float
        Time step, s.
    s : array_like, shape (n_s,)
        Complex (or real) Laplace variable, 1/s; ``s = a + i omega``.
    t0 : float
        Time of the first sample, s.

    Returns
    -------
    ndarray, complex, shape (n_s,) or (n_s, k)
    """
    x = np.asarray(x)
    one_d = x.ndim == 1
    if one_d:
        x = x[:, None]
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    n = x.shape[0]
    fft = _fft_layout(s, dt)
    if fft is not None:
        out = _laplace_fft(x, dt, s, t0, *fft)
        return out[:, 0] if one_d else out
    nb = int(min(n, max(64, _BLOCK_ELEMENTS // max(s.size, 1))))
    base = _exp_block(s, dt, nb)  # e^{-s m dt}, m = 0..nb-1
    xc = x.astype(complex, copy=False)
    out = np.zeros((s.size, x.shape[1]), dtype=complex)
    for start in range(0, n, nb):
        stop = min(start + nb, n)
        blk = base[:, : stop - start] @ xc[start:stop]
        out += np.exp(-s * (t0 + start * dt))[:, None] * blk
    out *= dt
    return out[:, 0] if one_d else out
