"""Fitting dense spectra on a subset of their samples, checked on the samples between.

Vector fitting costs time in proportion to the number of samples, but a rational function
with poles of decay rate ``sigma`` (1/s) is resolved by samples about ``sigma`` apart: the
1101-sample grids of the parametric ROM's nodes and interpolated spectra (0.51 rad/s apart,
least decay rates 2.9..10 1/s on the reference flap propeller) carry four to twenty samples
per resonance width. :func:`thinned_fit` fits every ``stride``-th sample and evaluates the
result on the samples half a stride away, which the fit has not seen; where the error there
is more than ``CHECK_SLACK`` times the error on the fitted samples, it refits on all
samples, so thinning can cost time but never accuracy.
:func:`sample_stride` chooses the stride from known poles (the neighbour's, for a parametric
model) or, without them, the cap ``MAX_STRIDE`` (then the check decides).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .accuracy import _accuracy, error_scales

__all__ = ["sample_stride", "thinned_fit", "MAX_STRIDE", "CHECK_SLACK"]

MAX_STRIDE = 4
"""Largest stride: every fourth sample (the reference flap fits then lose <= 1 % of their
accuracy: 4.49e-5 -> 4.51e-5 at 41 rad/s, 4.24e-5 -> 4.19e-5 at 117 rad/s)."""

CHECK_SLACK = 3.0
"""A check error above this multiple of the fitted samples' error (the fits' noise level
differs by less than two between the sample sets) means the thinned grid missed a feature."""


def sample_stride(omega, poles=None) -> int:
    """Stride of a thinned fit: samples about one least decay rate apart, at most
    :data:`MAX_STRIDE`.

    Parameters
    ----------
    omega : array_like, shape (n,)
        Uniform sample frequencies, rad/s.
    poles : array_like of complex, optional
        Poles expected in the fit (1/s), e.g. a neighbouring ROM's scaled to this speed.
    """
    w = np.asarray(omega, float)
    if w.size < 4 * MAX_STRIDE:
        return 1
    if poles is None or np.size(poles) == 0:
        return MAX_STRIDE
    step = float(w[1] - w[0])
    sigma = float(np.min(np.abs(np.real(np.asarray(poles, complex)))))
    if not (step > 0 and math.isfinite(sigma)):
        return 1
    return int(min(MAX_STRIDE, max(1, math.floor(sigma / step))))


def thinned_fit(spectra: Callable, n: int, stride: int, fit: Callable):
    """``fit`` of every ``stride``-th of ``n`` samples, refitted on all when the check fails.

    Parameters
    ----------
    spectra : callable
        ``spectra(indices) -> TransferMatrix`` of the samples with those indices (int array).
    n : int
        Number of samples.
    stride : int
        Stride (1: a plain fit of all samples).
    fit : callable
        ``fit(TransferMatrix) -> PropellerROM``.

    Returns
    -------
    PropellerROM
        Fitted on the thinned samples (``provenance['source']['n_freq']`` says how many), or
        on all when the check between them failed.
    """
    every = np.arange(n)
    if stride <= 1:
        return fit(spectra(every))
    kept = np.unique(np.concatenate([every[::stride], [n - 1]]))
    rom = fit(spectra(kept))
    check = np.setdiff1d(every[stride // 2::stride], kept)
    tm = spectra(check)
    H = np.asarray(tm.H)
    # the measure of the fit's own max_error, on the samples it has not seen
    err_check = _accuracy(rom.transfer_s(tm.s), H, error_scales(H, tm.outputs, tm.inputs), tm.outputs,
                          tm.inputs, tm.omega, tm.abscissa).max()
    fitted = float(rom.provenance["result"]["max_error"])
    if err_check > max(CHECK_SLACK * fitted, 1e-14):
        return fit(spectra(every))
    return rom
