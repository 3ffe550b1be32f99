"""Modal parameters from free-decay records: matrix pencil and ERA vs known signals."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from whirlrom import reference
from whirlrom.coupling import CoupledSystem
from whirlrom.hub_model import HubStateSpace
from whirlrom.solvers import era, matrix_pencil
from whirlrom.solvers.modal_id import select_order
from whirlrom.warnings import IdentificationWarning

F_HZ = np.array([2.0, 5.5, 9.0])
ZETA = np.array([0.02, -0.01, 0.03])  # the 5.5 Hz mode grows
DT = 0.01
N = 1000


def _poles(f_hz=F_HZ, zeta=ZETA):
    wn = 2 * np.pi * f_hz
    return -zeta * wn + 1j * wn * np.sqrt(1 - zeta**2)


def _record(noise=0.0, seed=0, n=N):
    lam = _poles()
    R = np.array([[1.0, 0.3j, 0.5], [0.2 - 0.1j, 1.0, -0.7j]])  # (channels, modes)
    t = np.arange(n) * DT
    y = 2 * np.real(np.exp(np.outer(t, lam)) @ R.T)  # (n, 2)
    if noise:  # absolute standard deviation of white noise
        y = y + noise * np.random.default_rng(seed).normal(size=y.shape)
    return y, lam, R


@pytest.mark.parametrize("method", [matrix_pencil, era])
def test_noise_free_recovery(method):
    y, lam, R = _record()
    r = method(y, DT)
    assert r.order == 6  # chosen from the singular-value gap
    # noise-free data, round-off amplified by the Hankel SVD: observed 3.4e-14 (poles),
    # 3.2e-14 (frequencies), 9.4e-15 (damping ratios), 1.6e-12 (amplitudes), 7.8e-13 rad
    # (phases), 2.6e-13 of the peak (reconstruction); about 10x each
    assert r.poles == pytest.approx(lam, rel=3e-13, abs=0)
    assert r.frequency_hz == pytest.approx(np.abs(lam.imag) / (2 * np.pi), rel=3e-13, abs=0)
    assert r.damping_ratio == pytest.approx(ZETA, abs=1e-13)
    assert r.amplitudes == pytest.approx(2 * np.abs(R), rel=1e-11, abs=0)
    assert r.phases == pytest.approx(np.angle(R), abs=5e-12)
    assert r.reconstruct(N) == pytest.approx(y, abs=3e-12 * np.abs(y).max())


@pytest.mark.parametrize("method", [matrix_pencil, era])
@pytest.mark.parametrize("seed", [1, 2])
def test_slightly_noisy_recovery(method, seed):
    """White noise of standard deviation 1e-3 (modal amplitudes at t = 0 are 0.4 to 2; the
    growing mode reaches ~60 at the end). Cramer-Rao scale for the weakest-resolved mode
    (9 Hz, amplitude ~1, effective record 1/(zeta w dt) ~ 60 samples): std(w) ~ sqrt(24)
    sigma / (A N_eff^1.5 dt) ~ 1e-3 rad/s, i.e. ~2e-5 relative in frequency and in zeta.
    Observed: 2.1e-5 relative in frequency and 1.5e-5 absolute in zeta, at the Cramer-Rao
    scale (the subspace methods are near-optimal here); the tolerances (1e-4 both) are 5x and
    7x that. (With noise scaled to the peak of the growing mode instead, the 9 Hz mode's SNR
    drops 60-fold and the error rises to ~1e-3 as this estimate predicts.)"""
    y, lam, _ = _record(noise=1e-3, seed=seed)
    r = method(y, DT, order=6)
    assert r.frequency_hz == pytest.approx(F_HZ * np.sqrt(1 - ZETA**2), rel=1e-4, abs=0)
    assert r.damping_ratio == pytest.approx(ZETA, abs=1e-4)
    # the automatic order still finds the three pairs above the noise floor
    assert method(y, DT).order == 6


def test_single_channel_and_complex_record():
    y, lam, _ = _record()
    r = matrix_pencil(y[:, 0], DT)
    assert r.poles == pytest.approx(lam, rel=5e-14, abs=0)  # observed 4.9e-15
    assert r.amplitudes.shape == (1, 3)
    # a complex record keeps every pole (no pairing)
    t = np.arange(400) * DT
    z = np.exp(lam[0] * t) + 0.5 * np.exp(lam[2] * t)
    rc = era(z, DT)
    assert rc.poles.size == 2 and rc.poles == pytest.approx(lam[[0, 2]], rel=5e-14, abs=0)  # obs. 3.4e-15


def test_order_selection():
    s = np.array([1.0, 0.5, 1e-2, 1e-3, 1e-10, 1e-11])
    assert select_order(s, criterion="gap") == 4
    assert select_order(s, rtol=1e-2) == 2
    assert select_order(s, max_order=3, criterion="gap") == 2
    # noise criterion: four values far above a plateau of 200 noise values near 1e-4
    rng = np.random.default_rng(0)
    s2 = np.concatenate([[1.0, 0.9, 3e-3, 2e-3], 1e-4 * rng.uniform(0.5, 1.5, 200)])
    assert select_order(np.sort(s2)[::-1]) == 4
    with pytest.raises(ValueError, match="criterion"):
        select_order(s, criterion="bic")


def test_validation_and_warnings():
    y, _, _ = _record()
    with pytest.raises(ValueError, match="non-finite"):
        matrix_pencil(np.full(50, np.nan), DT)
    with pytest.raises(ValueError, match="at least 4"):
        era(np.ones(3), DT)
    with pytest.raises(ValueError, match="dt"):
        matrix_pencil(y, 0.0)
    with pytest.raises(ValueError, match="shape"):
        era(np.ones((5, 2, 2)), DT)
    # 45 Hz sampled at 100 Hz: too close to the 50 Hz Nyquist limit
    t = np.arange(300) * DT
    with pytest.warns(IdentificationWarning, match="Nyquist"):
        matrix_pencil(np.cos(2 * np.pi * 48.0 * t) * np.exp(-0.1 * t), DT, order=2)


def test_damping_of_a_simulated_coupled_free_decay():
    """Rung-5-like check: the decay of a simulated coupled response (exact discrete
    propagation, expm of the state matrix) gives back the coupled eigenvalues of the whirl
    modes: two different algorithms (time-domain pencil vs eig) on the same system."""
    p = reference.pylon()
    om = 60.0
    V = reference.ADVANCE_RATIO * om
    q = 0.5 * 1.225 * V**2 * math.pi
    D0, D1 = np.zeros((4, 4)), np.zeros((4, 4))
    D0[3, 2] = -q
    D1[2, 2] = D1[3, 3] = -q / V
    B = np.zeros((3, 1, 4))
    B[0, 0, 3] = 0.5 * V
    C = np.zeros((4, 1))
    C[2, 0] = q
    hub = HubStateSpace(np.array([[-0.5 * V]]), B, C, np.stack([D0, D1, np.zeros((4, 4))]),
                        inputs=("y", "z", "theta", "psi"), outputs=("Fy", "Fz", "My", "Mz"))
    cs = CoupledSystem(p, hub, reference.operating_point(om))
    S = cs.state_matrix
    dt = 0.005
    Phi_d = scipy.linalg.expm(S * dt)
    x = np.zeros(S.shape[0])
    x[0], x[3] = 1e-3, 2e-3  # theta and psi' initial conditions
    n = 1200
    Y = np.empty((n, 2))
    for k in range(n):
        Y[k] = x[:2]
        x = Phi_d @ x
    ms = cs.structural_modes()
    r = matrix_pencil(Y, dt, order=5)  # 2 pairs + the real lag root
    osc = r.poles[r.poles.imag > 0]
    assert osc.size == 2
    for lam in ms.eigenvalues:
        i = int(np.argmin(np.abs(osc - lam)))
        # noise-free record, expm round-off amplified by the pencil: observed 5.9e-15; 5e-14
        assert osc[i] == pytest.approx(lam, rel=5e-14, abs=0)
    assert (ms.damping_ratio < 0).any() and (ms.damping_ratio > 0).any()
