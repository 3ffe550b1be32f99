"""Thinned fits (whirlrom.rational.thinning) against fits of all samples and a known function.

The truth is a rational function written out term by term (tests/reference_functions.py); the
thinned fit must be as accurate as the fit of every sample where the samples resolve the
poles, and must notice (and refit on all samples) where a stride steps over a resonance.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from reference_functions import rational  # tests/ is on sys.path (pytest prepend import mode)

from whirlrom.rational import fit_rom
from whirlrom.rational.thinning import MAX_STRIDE, sample_stride, thinned_fit
from whirlrom.transfer_matrix import TransferMatrix

OMEGA = np.linspace(0.0, 2.0 * math.pi * 90.0, 1101)  # 0.514 rad/s apart
INPUTS, OUTPUTS = ("y", "theta"), ("Fy", "My")


def _spectra(poles, weights=None):
    rng = np.random.default_rng(7)
    poles = np.asarray(poles, complex)
    res = rng.normal(size=(poles.size, 2, 2)) + 1j * rng.normal(size=(poles.size, 2, 2))
    res *= (np.abs(poles) if weights is None else np.asarray(weights, float))[:, None, None]
    # conjugate pairs with conjugate residues: a real system
    p_all = np.concatenate([poles, poles.conj()])
    r_all = np.concatenate([res, np.conj(res)])
    D0 = np.array([[1.0, 0.2], [0.3, 2.0]])

    def H(w):
        return rational(1j * np.asarray(w), p_all, r_all, (D0,))

    return H, TransferMatrix(OMEGA, H(OMEGA), outputs=OUTPUTS, inputs=INPUTS)


def _fit(tm, calls, n_poles=6):
    calls.append(tm.omega.size)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fit_rom(tm, n_poles=n_poles, polynomial_order=0, rank_tol=1e-8, tol=1e-10)


def _err(rom, H):
    w = np.linspace(0.0, OMEGA[-1], 4001)  # between every sample too
    ref = H(w)
    return float(np.max(np.abs(rom.transfer(w) - ref).max(axis=0) / np.abs(ref).max(axis=0)))


def test_stride_follows_the_least_decay_rate():
    step = OMEGA[1] - OMEGA[0]
    assert sample_stride(OMEGA, [-10.0 + 50j]) == MAX_STRIDE  # 19 samples per decay rate: capped
    assert sample_stride(OMEGA, [-1.2 + 50j, -10 + 80j]) == int(1.2 // step)  # the least one sets it
    assert sample_stride(OMEGA, [-0.1 + 50j]) == 1
    assert sample_stride(OMEGA) == MAX_STRIDE  # no poles known: the check decides
    assert sample_stride(OMEGA[:10], [-10.0 + 50j]) == 1  # too few samples to thin


def test_a_thinned_fit_is_as_accurate_as_the_fit_of_every_sample():
    H, tm = _spectra([-8.0 + 60j, -12.0 + 200j, -20.0 + 420j])
    calls: list[int] = []
    thin = thinned_fit(tm.take, tm.omega.size, MAX_STRIDE, lambda t: _fit(t, calls))
    assert calls == [276]  # one fit, of every fourth sample (and the last): the check passed
    full = _fit(tm, [])
    e_thin, e_full = _err(thin, H), _err(full, H)
    # exact model order on noise-free data: both at round-off (observed 1.3e-14 thinned, 7.3e-15
    # all samples)
    assert e_full < 1e-13
    assert e_thin < 1e-13


def test_a_stride_over_a_resonance_is_noticed_and_refitted():
    # a weak resonance 0.05 1/s wide midway between the samples a stride of four keeps (2.06
    # rad/s apart; 20 times smaller there than at its peak), and a fit one pole pair short of
    # the data: on the thinned samples the fit spends its poles on the three resonances it
    # sees; the samples half a stride away sit on the fourth and disagree
    spacing = MAX_STRIDE * (OMEGA[1] - OMEGA[0])
    hidden = -0.05 + 1j * spacing * 49.5
    H, tm = _spectra([hidden, -8.0 + 60j, -12.0 + 200j, -20.0 + 420j], weights=[0.5, 60, 200, 420])
    calls: list[int] = []
    rom = thinned_fit(tm.take, tm.omega.size, MAX_STRIDE,
                      lambda t: _fit(t, calls, n_poles=6))
    assert calls == [276, 1101]  # the thinned fit, then the fit of all samples
    full = _fit(tm, [], n_poles=6)
    assert _err(rom, H) == pytest.approx(_err(full, H), rel=1e-9)
