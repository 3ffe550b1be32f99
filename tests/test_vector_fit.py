"""Vector fitting against known rational functions (``docs/verification.md#the-ladder``: known
model vs fit)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reference_functions import rational  # tests/ is on sys.path (pytest prepend import mode)
from scipy.optimize import linear_sum_assignment

from whirlrom.rational import VectorFitResult, starting_poles, vector_fit
from whirlrom.warnings import FitWarning


# ------------------------------------------------------------------------------------------
# helpers: the truth is evaluated by this independent partial-fraction sum, never by the fit
# ------------------------------------------------------------------------------------------
def pole_errors(fitted, true):
    """Relative distance of each true pole to its one-to-one matched fitted pole."""
    cost = np.abs(fitted[None, :] - true[:, None]) / np.abs(true)[:, None]
    r, c = linear_sum_assignment(cost)
    assert len(r) == len(true), "fit returned fewer poles than the truth"
    return cost[r, c]


def random_model(seed, p, m, n_pairs, n_real, n_poly, unstable):
    """Known real rational matrix with separated poles in the band 0.1..10 rad/s."""
    rng = np.random.default_rng(seed)
    w = 1.0 + 8.0 * (np.arange(n_pairs) + rng.uniform(0.25, 0.75, n_pairs)) / max(n_pairs, 1)
    zeta = rng.uniform(0.01, 0.1, n_pairs)
    if unstable and n_pairs:
        # lightly unstable pairs (Re a up to +0.3), as in coupled or identified spectra
        k = rng.integers(n_pairs)
        zeta[k] = -rng.uniform(0.01, 0.03)
    upper = -zeta * w + 1j * w
    real = -(0.5 + 7.5 * (np.arange(n_real) + rng.uniform(0.25, 0.75, n_real)) / max(n_real, 1))
    if unstable and n_real:
        real[rng.integers(n_real)] *= -0.4  # an unstable real pole in [0.2, 3.2]
    poles = np.concatenate([real, np.ravel(np.column_stack([upper, upper.conj()]))]).astype(complex)
    Rr = rng.standard_normal((n_real, p, m)) * np.abs(real)[:, None, None]
    Rc = (rng.standard_normal((n_pairs, p, m)) + 1j * rng.standard_normal((n_pairs, p, m))) * w[:, None, None]
    Rc_full = np.empty((2 * n_pairs, p, m), complex)
    Rc_full[0::2], Rc_full[1::2] = Rc, Rc.conj()
    residues = np.concatenate([Rr.astype(complex), Rc_full])
    scale = (1.0, 0.1, 0.01)
    poly = [rng.standard_normal((p, m)) * scale[q] for q in range(n_poly)]
    return poles, residues, poly


# ------------------------------------------------------------------------------------------
# a. random known rational matrices (stable and unstable) are recovered
# ------------------------------------------------------------------------------------------
@settings(max_examples=12, derandomize=True, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    p=st.integers(1, 3),
    m=st.integers(1, 3),
    n_pairs=st.integers(1, 4),
    n_real=st.integers(0, 2),
    polynomial_order=st.sampled_from([None, 0, 1, 2]),
    unstable=st.booleans(),
    off_axis=st.booleans(),
)
def test_recovers_known_rational_matrix(seed, p, m, n_pairs, n_real, polynomial_order, unstable,
                                        off_axis):
    n_poly = 0 if polynomial_order is None else polynomial_order + 1
    poles, residues, poly = random_model(seed, p, m, n_pairs, n_real, n_poly, unstable)
    omega = np.linspace(0.1, 10.0, 200)
    # exponential-window data sit at s = a + i omega; a = 0.5 keeps >= 0.2 from every pole
    shift = 0.5 if off_axis else 0.0
    s = shift + 1j * omega
    F = rational(s, poles, residues, poly)
    res = vector_fit(s, F, poles.size, polynomial_order)

    # exact data, so only round-off limits the recovery: over the 12 examples observed 2.9e-14
    # (poles), 5.4e-14 of the largest magnitude (evaluation on the grid, between the grid
    # points and on the other sampling line: i omega for off-axis data, a + i omega otherwise)
    # and 2.8e-14 (the fit's own error); 1e-12 each leaves room for other draws of the models
    assert np.max(pole_errors(res.poles, poles)) < 1e-12
    om_mid = 0.5 * (omega[1:] + omega[:-1])
    for pts in (s, shift + 1j * om_mid, (0.5 - shift) + 1j * om_mid):
        ref = rational(pts, poles, residues, poly)
        assert np.max(np.abs(res.evaluate(pts) - ref)) < 1e-12 * np.max(np.abs(ref))
    assert res.relative_error < 1e-12
    assert res.polynomial.shape == (n_poly, p, m)


# ------------------------------------------------------------------------------------------
# b. the 18-pole test function of Gustavsen & Semlyen (1999) / vectfit3 ex2
# ------------------------------------------------------------------------------------------
# Source: B. Gustavsen, A. Semlyen, "Rational approximation of frequency domain responses by
# vector fitting", IEEE Trans. Power Delivery 14(3), 1999, section 4 (artificial example,
# 2 real poles + 8 complex pairs, 1 Hz..100 kHz), distributed as example ex2.m of the SINTEF
# VFIT3 package. Values (in Hz, multiplied by 2 pi) as given in the public copies of that script
# (e.g. the VFIT3 ex2 example and its Julia port RationalVectorFitting.jl test/test-ex2.jl),
# which agree with each other; the paper's own table was not available to us.
GS_POLES_HZ = np.array([
    -4500, -41000, -100 + 5e3j, -120 + 15e3j, -3e3 + 35e3j, -200 + 45e3j, -1500 + 45e3j,
    -500 + 70e3j, -1e3 + 73e3j, -2e3 + 90e3j])
GS_RESIDUES_HZ = np.array([
    -3000, -83000, -5 + 7e3j, -20 + 18e3j, 6e3 + 45e3j, 40 + 60e3j, 90 + 10e3j,
    5e4 + 80e3j, 1e3 + 45e3j, -5e3 + 92e3j])
GS_D, GS_E = 0.2, 2e-5


def gustavsen_semlyen():
    """Full conjugate-closed pole/residue lists of the 18-pole function, rad/s."""
    real_p, real_r = GS_POLES_HZ[:2].real, GS_RESIDUES_HZ[:2].real
    up, ur = GS_POLES_HZ[2:], GS_RESIDUES_HZ[2:]
    poles = np.concatenate([real_p, np.ravel(np.column_stack([up, up.conj()]))]) * 2 * np.pi
    res = np.concatenate([real_r, np.ravel(np.column_stack([ur, ur.conj()]))]) * 2 * np.pi
    return poles.astype(complex), res.astype(complex)


def test_gustavsen_semlyen_18_poles_scalar():
    poles, res = gustavsen_semlyen()
    assert poles.size == 18
    s = 2j * np.pi * np.linspace(1.0, 1e5, 200)  # the paper's band, linearly sampled
    F = rational(s, poles, res[:, None, None], [np.full((1, 1), GS_D), np.full((1, 1), GS_E)])[:, 0, 0]
    fit = vector_fit(s, F, 18, polynomial_order=1)
    assert fit.shape == (1, 1) and fit.n_poles == 18
    # exact data, round-off recovery: observed 1.6e-13 (poles), 2.7e-12 (residues), 1.9e-12
    # (D, E), 1.9e-13 of the peak (evaluation between the samples)
    assert np.max(pole_errors(fit.poles, poles)) < 1e-12
    order = linear_sum_assignment(np.abs(fit.poles[None, :] - poles[:, None]))[1]
    assert np.max(np.abs(fit.residues[order, 0, 0] - res) / np.abs(res)) < 2e-11
    assert fit.polynomial[:, 0, 0] == pytest.approx([GS_D, GS_E], rel=2e-11, abs=0)
    f_mid = 2j * np.pi * np.linspace(1.0, 1e5, 777)
    ref = rational(f_mid, poles, res[:, None, None], [np.full((1, 1), GS_D), np.full((1, 1), GS_E)])
    assert np.max(np.abs(fit.evaluate(f_mid) - ref)) < 2e-12 * np.max(np.abs(ref))


def test_gustavsen_semlyen_two_element_common_poles():
    """vectfit3 ex2 proper: f1 uses poles 1..10, f2 poles 9..18; one common set of 18."""
    poles, res = gustavsen_semlyen()
    s = 2j * np.pi * np.linspace(1.0, 1e5, 100)
    R = np.zeros((18, 1, 2), complex)
    R[:10, 0, 0] = res[:10]
    R[8:, 0, 1] = res[8:]
    D = [np.array([[GS_D, 2 * GS_D]]), np.array([[GS_E, 3 * GS_E]])]
    F = rational(s, poles, R, D)
    fit = vector_fit(s, F, 18, polynomial_order=1)
    # observed 7.8e-13 (poles), 9.6e-12 of the largest D (polynomial), 1.4e-13 (fit error)
    assert np.max(pole_errors(fit.poles, poles)) < 5e-12
    assert np.max(np.abs(fit.polynomial - np.array(D))) < 5e-11 * np.max(np.abs(D), axis=None)
    assert np.max(fit.max_error_per_entry) < 1e-12


# ------------------------------------------------------------------------------------------
# c. unstable poles are kept unless stable=True (docs/rational.md#vector-fitting)
# ------------------------------------------------------------------------------------------
def unstable_2x2(seed=3):
    rng = np.random.default_rng(seed)
    upper = np.array([0.05 + 2j, -0.1 + 5j])
    poles = np.array([upper[0], upper[0].conj(), upper[1], upper[1].conj(), -3.0])
    Rc = rng.standard_normal((2, 2, 2)) + 1j * rng.standard_normal((2, 2, 2))
    R = np.stack([Rc[0], Rc[0].conj(), Rc[1], Rc[1].conj(), rng.standard_normal((2, 2))])
    return poles, R


def test_unstable_pair_kept_without_flipping():
    poles, R = unstable_2x2()
    s = 1j * np.linspace(0.1, 10.0, 300)
    F = rational(s, poles, R)
    fit = vector_fit(s, F, 5)
    # round-off: observed 3.1e-14 (poles) and 3.7e-14 (fit error)
    assert np.max(pole_errors(fit.poles, poles)) < 3e-13
    assert np.sum(fit.poles.real > 0) == 2
    assert fit.max_error_per_entry.max() < 3e-13


def test_unstable_pair_lost_with_stable_true():
    poles, R = unstable_2x2()
    s = 1j * np.linspace(0.1, 10.0, 300)
    F = rational(s, poles, R)
    with pytest.warns(FitWarning, match="relative error"):
        fit = vector_fit(s, F, 5, stable=True)
    assert np.all(fit.poles.real < 0)
    # the flipped pair cannot reproduce the data: nowhere near the unstable pole, large error
    assert np.min(np.abs(fit.poles - (0.05 + 2j))) > 0.05
    assert fit.relative_error > 0.3  # observed 0.94: the data cannot be fitted at all


def test_stable_flag_is_harmless_on_stable_data():
    rng = np.random.default_rng(5)
    poles, R, poly = random_model(11, 2, 2, 3, 1, 1, unstable=False)
    s = 1j * np.linspace(0.1, 10.0, 250)
    F = rational(s, poles, R, poly)
    a = vector_fit(s, F, 7, 0, stable=True)
    b = vector_fit(s, F, 7, 0, stable=False)
    # round-off: observed 1.1e-14 both
    assert np.max(pole_errors(a.poles, poles)) < 1e-13
    assert np.max(pole_errors(b.poles, poles)) < 1e-13
    del rng


def test_spurious_poles_removed_when_over_ordered():
    poles, R = unstable_2x2()
    s = 1j * np.linspace(0.1, 10.0, 300)
    F = rational(s, poles, R)
    fit = vector_fit(s, F, 9)  # 4 more poles than the data hold
    assert fit.removed_poles.size >= 1
    assert fit.n_poles + fit.removed_poles.size == 9
    # the kept poles are the true ones (the extra ones had no contribution above 1e-6):
    # observed 1.9e-15 (poles) and 1.3e-14 (fit error)
    assert np.max(pole_errors(fit.poles, poles)) < 2e-14
    assert fit.max_error_per_entry.max() < 1e-13
    kept = vector_fit(s, F, 9, remove_spurious=False)
    assert kept.n_poles == 9


def test_off_axis_samples_recover_unstable_pair():
    """Exponential window: samples at s = 0.3 + i omega (``docs/identification.md#exponential-window``)."""
    poles, R = unstable_2x2()
    s = 0.3 + 1j * np.linspace(0.1, 10.0, 300)
    fit = vector_fit(s, rational(s, poles, R), 5)
    # round-off: observed 6.5e-15 (poles) and 8.3e-14 of the peak (evaluation on the axis)
    assert np.max(pole_errors(fit.poles, poles)) < 5e-14
    on_axis = 1j * np.linspace(0.1, 10.0, 301)
    ref = rational(on_axis, poles, R)
    assert np.max(np.abs(fit.evaluate(on_axis) - ref)) < 1e-12 * np.max(np.abs(ref))


# ------------------------------------------------------------------------------------------
# weights: two code paths (separable vs per-sample-and-entry) must agree
# ------------------------------------------------------------------------------------------
def test_full_weights_path_matches_separable_path():
    poles, R, poly = random_model(7, 2, 3, 3, 2, 1, unstable=True)
    s = 1j * np.linspace(0.1, 10.0, 200)
    F = rational(s, poles, R, poly)
    rng = np.random.default_rng(0)
    # non-rational perturbation so that the weights matter (exact data would be fitted anyway)
    F = F + 1e-3 * np.max(np.abs(F)) * (rng.standard_normal(F.shape) + 1j * rng.standard_normal(F.shape))
    w = 1.0 + rng.uniform(size=s.size)
    c = 1.0 / np.max(np.abs(F), axis=0)
    a = vector_fit(s, F, 8, 0, weights=w, entry_weights=c, tol=1.0)
    b = vector_fit(s, F, 8, 0, weights=w[:, None, None] * c[None], tol=1.0)
    # same weighted problem through the batched per-entry QR: equal to LS round-off, observed
    # 1.6e-14 (poles), 5.2e-16 (error), 7.5e-15 of the peak (evaluation)
    assert np.max(pole_errors(b.poles, a.poles)) < 2e-13
    assert a.relative_error == pytest.approx(b.relative_error, rel=5e-15, abs=0)
    assert np.max(np.abs(a.evaluate(s) - b.evaluate(s))) < 1e-13 * np.max(np.abs(F))


def test_entry_weights_balance_small_entries():
    """An entry 1e6 times smaller is fitted relatively well only when it is weighted up."""
    rng = np.random.default_rng(4)
    s = 1j * np.linspace(0.1, 10.0, 200)
    poles, R, _ = random_model(21, 1, 2, 4, 0, 0, unstable=False)
    F = rational(s, poles, R)
    F[:, 0, 1] *= 1e-6
    F = F + 1e-4 * np.abs(F).max(axis=0) * rng.standard_normal(F.shape)  # relative noise
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        plain = vector_fit(s, F, 4)
        weighted = vector_fit(s, F, 4, entry_weights=1.0 / np.abs(F).max(axis=0))
    assert weighted.error_per_entry[0, 1] < plain.error_per_entry[0, 1]


# ------------------------------------------------------------------------------------------
# automatic order
# ------------------------------------------------------------------------------------------
def test_auto_order_reaches_tolerance():
    poles, R, poly = random_model(13, 2, 2, 4, 2, 1, unstable=True)
    s = 1j * np.linspace(0.1, 10.0, 300)
    F = rational(s, poles, R, poly)
    fit = vector_fit(s, F, "auto", 0, tol=1e-8)
    assert fit.relative_error <= 1e-8
    assert fit.n_poles >= poles.size
    assert fit.n_poles <= poles.size + 4


def test_auto_order_warns_at_max_order():
    s = 1j * np.linspace(0.1, 10.0, 100)
    F = np.exp(-2.0 * s)  # a delay is not rational: the error stalls
    with pytest.warns(FitWarning, match="largest order"):
        fit = vector_fit(s, F, "auto", 0, tol=1e-12, max_poles=6)
    assert fit.n_poles <= 6


# ------------------------------------------------------------------------------------------
# result object and shapes
# ------------------------------------------------------------------------------------------
def test_scalar_input_and_result_layout():
    poles, R, poly = random_model(2, 1, 1, 2, 1, 1, unstable=False)
    s = 1j * np.linspace(0.1, 10.0, 120)
    F = rational(s, poles, R, poly)[:, 0, 0]
    fit = vector_fit(s, F, 5, 0)
    assert isinstance(fit, VectorFitResult)
    assert fit.residues.shape == (5, 1, 1) and fit.polynomial.shape == (1, 1, 1)
    assert fit.evaluate(s).shape == (120, 1, 1)
    # layout: real poles first, then pairs adjacent with Im > 0 first and conjugate residues
    n_real = int(np.sum(fit.poles.imag == 0))
    pairs = fit.poles[n_real:]
    assert np.all(pairs[0::2].imag > 0) and np.all(pairs[0::2] == pairs[1::2].conj())
    assert np.all(fit.residues[n_real::2] == fit.residues[n_real + 1::2].conj())
    assert fit.history and fit.n_iter == len(fit.history) and fit.converged
    with pytest.raises(ValueError, match="read-only"):
        fit.poles[0] = 0.0  # frozen arrays
    with pytest.raises(AttributeError):
        fit.n_iter = 3  # frozen dataclass


def test_starting_poles_cover_the_band():
    s = 1j * np.linspace(0.0, 100.0, 50)
    p0 = starting_poles(s, 7)
    assert p0.size == 7 and np.sum(p0.imag == 0) == 1
    up = p0[p0.imag > 0]
    assert up.imag.min() > 0 and up.imag.max() < 100
    assert np.allclose(up.real, -0.01 * up.imag, rtol=1e-15, atol=0)  # observed 0
    p_log = starting_poles(1j * np.geomspace(1, 1e4, 50), 6, spacing="log")
    assert p_log[p_log.imag > 0].imag == pytest.approx([1, 100, 1e4], rel=1e-14, abs=0)  # observed 0


# ------------------------------------------------------------------------------------------
# e. errors and warnings
# ------------------------------------------------------------------------------------------
S = 1j * np.linspace(0.1, 10.0, 20)
F22 = np.ones((20, 2, 2), complex) / (S[:, None, None] + 1.0)


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        (dict(s=np.array([]), F=np.zeros((0, 1, 1))), ValueError, "at least one"),
        (dict(s=np.r_[S[:-1], np.nan], F=F22), ValueError, "non-finite"),
        (dict(s=S, F=np.where(np.arange(20)[:, None, None] == 3, np.inf, F22)), ValueError, "non-finite"),
        (dict(s=S[:-1], F=F22), ValueError, "19 points"),
        (dict(s=S, F=F22[:, :, 0]), ValueError, r"shape \(n,\)"),
        (dict(s=S, F=F22, n_poles=0), ValueError, "positive integer"),
        (dict(s=S, F=F22, n_poles=2.5), TypeError, "positive integer"),
        (dict(s=S, F=F22, n_poles="many"), ValueError, "'auto'"),
        (dict(s=S, F=F22, polynomial_order=3), ValueError, "polynomial_order"),
        (dict(s=S, F=F22, polynomial_order="1"), TypeError, "polynomial_order"),
        (dict(s=S, F=F22, n_poles=21), ValueError, "real equations"),
        (dict(s=S, F=F22, weights=np.ones(19)), ValueError, "weights"),
        (dict(s=S, F=F22, weights=-np.ones(20)), ValueError, ">= 0"),
        (dict(s=S, F=F22, entry_weights=np.ones(2)), ValueError, "entry_weights"),
        (dict(s=S, F=F22, initial_poles=[-1 + 1j, -2 - 3j]), ValueError, "conjugation"),
        (dict(s=S, F=F22, n_poles=2, initial_poles=[-1.0]), ValueError, "initial_poles has 1"),
        (dict(s=S, F=F22, pole_tol=-1.0), ValueError, "pole_tol"),
    ],
)
def test_invalid_inputs_raise(kwargs, exc, match):
    args = dict(n_poles=2)
    args.update(kwargs)
    with pytest.raises(exc, match=match):
        vector_fit(args.pop("s"), args.pop("F"), args.pop("n_poles"), **args)


def test_equation_count_counts_real_samples_once():
    # 3 samples, one at s = 0: 5 real equations; 2 poles + D0 need 5 -> allowed, 3 poles not
    s = np.array([0.0, 1j, 2j])
    F = 1.0 / (s + 1.0) + 1.0 / (s + 2.0)
    vector_fit(s, F, 2, 0)
    with pytest.raises(ValueError, match="real equations"):
        vector_fit(s, F, 3, 0)


def test_poor_fit_warns_with_advice():
    poles, R = unstable_2x2()
    s = 1j * np.linspace(0.1, 10.0, 300)
    with pytest.warns(FitWarning, match="more poles") as rec:
        fit = vector_fit(s, rational(s, poles, R), 2)
    assert f"{fit.relative_error:.3g}" in str(rec[0].message)
    # no warning when the tolerance is met
    with warnings.catch_warnings():
        warnings.simplefilter("error", FitWarning)
        vector_fit(s, rational(s, poles, R), 5)


def test_far_unstable_poles_warn():
    """A missing s^2 term is mimicked by poles far outside the band (seen on hub spectra)."""
    poles, R, poly = random_model(17, 2, 2, 3, 1, 3, unstable=False)
    poly[2] = poly[2] * 100.0  # a strong s^2 (mass-like) term
    s = 1j * np.linspace(0.1, 10.0, 300)
    F = rational(s, poles, R, poly)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        fit = vector_fit(s, F, poles.size + 4, polynomial_order=1)
    far = fit.poles[(fit.poles.real > 0) & (np.abs(fit.poles) > 100.0)]
    messages = [str(r.message) for r in rec if issubclass(r.category, FitWarning)]
    assert far.size > 0  # the s^2 term went into unstable poles beyond 10 max|s|
    assert any(f"{far.size} pole(s) with Re > 0 lie far outside" in msg for msg in messages)
    # with the right polynomial order the fit is exact and silent
    with warnings.catch_warnings():
        warnings.simplefilter("error", FitWarning)
        exact = vector_fit(s, F, poles.size, polynomial_order=2)
    assert exact.relative_error < 5e-14  # observed 3.9e-15
