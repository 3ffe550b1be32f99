"""Theodorsen's function and R. T. Jones's Wagner approximation against independent paths:
published tables, a second Bessel-function formula, the asymptotic expansions, and the
time-domain indicial function (Fourier transform by quadrature)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, special

from whirlrom.aero.theodorsen import (
    JONES_A1,
    JONES_A2,
    JONES_B1,
    JONES_B2,
    jones_lift_deficiency,
    theodorsen,
    wagner_jones,
)

# Bisplinghoff, Ashley & Halfman, "Aeroelasticity" (1955), table 5-1 (also Fung, "An
# Introduction to the Theory of Aeroelasticity", ch. 6): F(k), G(k) to four decimals.
TABLE = [
    (0.1, 0.8319, -0.1723),
    (0.2, 0.7276, -0.1886),
    (0.5, 0.5979, -0.1507),
    (1.0, 0.5394, -0.1003),
]


def _theodorsen_kv(k):
    """Independent formula C = K1(ik) / (K0(ik) + K1(ik)) (modified Bessel functions)."""
    z = 1j * np.asarray(k, dtype=float)
    return special.kv(1, z) / (special.kv(0, z) + special.kv(1, z))


def test_jones_constants_are_r_t_jones_values():
    """The constants of the two-state Wagner approximation, pinned to their source: R. T.
    Jones, "Operational treatment of the nonuniform-lift theory in airplane dynamics", NACA
    Report 667 (1938), phi(tau) = 1 - 0.165 exp(-0.0455 tau) - 0.335 exp(-0.3 tau) (also in
    Bisplinghoff, Ashley & Halfman, *Aeroelasticity*, 1955). W. P. Jones's different fit
    (0.165, 0.335, 0.041, 0.32) must not creep in."""
    assert (JONES_A1, JONES_A2, JONES_B1, JONES_B2) == (0.165, 0.335, 0.0455, 0.3)


@pytest.mark.parametrize(("k", "F", "G"), TABLE)
def test_tabulated_values(k, F, G):
    C = theodorsen(k)
    # table values are rounded to 4 decimals: +-5e-5, plus 1e-5 for the table's own rounding
    assert abs(C.real - F) <= 6e-5
    assert abs(C.imag - G) <= 6e-5


def test_limits():
    assert theodorsen(0.0) == 1.0
    assert theodorsen(np.inf) == 0.5
    assert jones_lift_deficiency(0.0) == 1.0
    # 1 - 0.165 - 0.335 in floating point: observed 5.6e-17 from 1/2
    assert jones_lift_deficiency(np.inf) == pytest.approx(0.5, abs=5e-16)
    # approach to the limits: |C - 1| = k sqrt(pi^2/4 + (ln(k/2) + gamma)^2) (1 + O(k ln k))
    # for small k, |C - 1/2| = 1/(8k) (1 + O(1/k^2)) for large k; the neglected terms are
    # 2e-7 and 1e-16 relative here, round-off 5e-10 and 1e-7
    k = 1e-8
    small = k * math.hypot(math.pi / 2, math.log(k / 2) + np.euler_gamma)
    assert abs(theodorsen(k) - 1.0) == pytest.approx(small, rel=1e-6, abs=0)
    assert abs(theodorsen(1e8) - 0.5) == pytest.approx(1 / 8e8, rel=1e-6, abs=0)


def test_against_modified_bessel_formula():
    k = np.logspace(-10, 6, 400)
    C = theodorsen(k)
    Ck = _theodorsen_kv(k)
    # two algebraically identical formulas through different library functions: agreement to
    # a few ulps of |C| (which lies in [1/2, 1]): observed 3.3e-16; 3e-15
    assert np.max(np.abs(C - Ck)) < 3e-15


def test_asymptotic_branches_and_continuity():
    # small k: 1 - pi k / 2 + i k (ln(k/2) + gamma), neglected terms O(k^2 ln^2 k)
    ks = np.array([1e-300, 1e-100, 1e-20, 1e-13])
    expect = 1 - math.pi * ks / 2 + 1j * ks * (np.log(ks / 2) + np.euler_gamma)
    assert np.max(np.abs(theodorsen(ks) - expect)) < 1e-24
    # large k: 1/2 + 1/(16 k^2) - i/(8 k) + O(k^-3)
    kl = np.array([1e4, 1e6, 1e12, 1e50])
    expect = 0.5 + 1 / (16 * kl**2) - 1j / (8 * kl)
    assert np.all(np.abs(theodorsen(kl) - expect) < 1.0 / kl**3)
    assert theodorsen(1e300) == pytest.approx(0.5 - 1j / 8e300, abs=1e-300)
    # the branch switches (1e-12 and 1e3) are continuous to round-off (observed 2.9e-16; 3e-15)
    for kb in (1e-12, 1e3):
        lo, hi = theodorsen(kb * (1 - 1e-12)), theodorsen(kb * (1 + 1e-12))
        assert abs(hi - lo) < 3e-15


def test_sign_and_shape():
    k = np.linspace(0.01, 5, 12).reshape(3, 4)
    C = theodorsen(k)
    assert C.shape == (3, 4) and C.dtype == complex
    assert np.all(C.imag < 0)  # a lag at every frequency (exp(+i omega t) convention)
    assert np.all(np.diff(theodorsen(np.linspace(0, 50, 200)).real) < 0)  # F decreases
    assert isinstance(theodorsen(0.3), complex)
    assert jones_lift_deficiency(k).shape == (3, 4)
    assert isinstance(wagner_jones(1.0), float)


def test_jones_close_to_theodorsen():
    k = np.concatenate([np.logspace(-4, 1, 2000), [0.0, np.inf]])
    d = np.abs(jones_lift_deficiency(k) - theodorsen(k))
    # R. T. Jones's fit is quoted as accurate to 1-2 %: here 2 % of the steady value C(0) = 1
    # (a property of the fit, observed 1.45 %; relative to |C(k)| the largest error is 2.3 %,
    # near k = 0.56).
    assert d.max() <= 0.02


def test_jones_frequency_response_is_fourier_transform_of_wagner_jones():
    # Lift response to alpha = exp(i k tau): C_J(k) = i k * Laplace{phi}(i k)
    #   = 1 + i k * int_0^inf (phi(tau) - 1) exp(-i k tau) dtau   (phi - 1 decays exponentially)
    for k in (0.02, 0.1, 0.4, 1.5):
        def dev(tau):
            return wagner_jones(tau) - 1.0

        re, _ = integrate.quad(dev, 0, np.inf, weight="cos", wvar=k, limit=200)
        im, _ = integrate.quad(dev, 0, np.inf, weight="sin", wvar=k, limit=200)
        C_quad = 1.0 + 1j * k * (re - 1j * im)
        # quadrature (QAWF) on this smooth exponential integrand: observed 7.2e-16; 1e-14
        assert abs(C_quad - jones_lift_deficiency(k)) < 1e-14


def test_wagner_jones_values():
    assert wagner_jones(0.0) == pytest.approx(1 - JONES_A1 - JONES_A2, abs=1e-15)
    assert wagner_jones(0.0) == pytest.approx(0.5, abs=5e-16)  # observed 5.6e-17
    assert wagner_jones(1e4) == pytest.approx(1.0, abs=1e-15)
    tau = np.linspace(0, 200, 500)
    assert np.all(np.diff(wagner_jones(tau)) > 0)
    # indicial slope at 0+: A1 b1 + A2 b2 (forward difference: truncation h phi'' / (2 phi')
    # ~ 1.4e-7, observed 1.4e-7; 1e-6)
    h = 1e-6
    slope = (wagner_jones(h) - wagner_jones(0.0)) / h
    assert slope == pytest.approx(JONES_A1 * JONES_B1 + JONES_A2 * JONES_B2, rel=1e-6, abs=0)


@pytest.mark.parametrize("func", [theodorsen, jones_lift_deficiency])
def test_validation_reduced_frequency(func):
    with pytest.raises(ValueError, match="k must be >= 0"):
        func(-0.1)
    with pytest.raises(ValueError, match="NaN"):
        func([0.1, np.nan])
    with pytest.raises(TypeError, match="k must be real"):
        func(0.1 + 0.2j)
    with pytest.raises(TypeError):
        func("abc")


def test_validation_tau():
    with pytest.raises(ValueError, match="tau must be >= 0"):
        wagner_jones([-1.0, 1.0])
    with pytest.raises(TypeError, match="tau must be real"):
        wagner_jones(1j)
