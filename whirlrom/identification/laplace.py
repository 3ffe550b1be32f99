"""The rectangle-rule Laplace transform of uniform time samples (pulse identification).

``dt sum_n x_n e^{-s t_n}`` at any ``s`` by a blocked DFT-matrix product (notes of
:mod:`whirlrom.identification.pulse`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["laplace_samples"]

_BLOCK_ELEMENTS = 1 << 21  # complex entries of one DFT block (32 MB)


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
