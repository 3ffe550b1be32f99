"""Roger and minimum-state RFAs: known functions of their own form, and a non-rational one."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import hankel2

from whirlrom.rational import (
    MinimumStateResult,
    RationalModel,
    RogerResult,
    minimum_state_fit,
    roger_fit,
)

TAU = 0.05                      # b/V, s: lag roots are reduced frequencies
BETA = np.array([0.1, 0.4, 1.2])
OMEGA = np.linspace(0.0, 40.0, 200)  # rad/s, k = omega tau up to 2


def lag_form(omega, A, lag_terms, beta=BETA, tau=TAU):
    """A0 + A1 p + A2 p^2 + sum_j L_j p/(p + beta_j), p = i omega tau (reference path)."""
    p = 1j * omega[:, None, None] * tau
    out = sum(Aq[None] * p**q for q, Aq in enumerate(A))
    for b, L in zip(beta, lag_terms, strict=True):
        out = out + L[None] * p / (p + b)
    return out


def roger_model(seed=0, p=3, m=2):
    rng = np.random.default_rng(seed)
    return rng.standard_normal((3, p, m)), rng.standard_normal((BETA.size, p, m))


def minimum_state_model(seed=1, p=3, m=2):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((3, p, m))
    D, E = rng.standard_normal((p, BETA.size)), rng.standard_normal((BETA.size, m))
    return A, D, E, np.einsum("il,lj->lij", D, E)


def theodorsen_matrix(k):
    """2x2 'aerodynamic' matrix with Theodorsen's C(k): smooth but not rational."""
    C = hankel2(1, k) / (hankel2(1, k) + 1j * hankel2(0, k))
    rng = np.random.default_rng(7)
    M0, M1, N0, N1 = rng.standard_normal((4, 2, 2))
    ik = 1j * k[:, None, None]
    return M0 + ik * M1 + C[:, None, None] * (N0 + ik * N1)


# ------------------------------------------------------------------------------------------
# d. exact recovery of functions of their own form
# ------------------------------------------------------------------------------------------
def test_roger_recovers_its_form_to_round_off():
    A, L = roger_model()
    H = lag_form(OMEGA, A, L)
    fit = roger_fit(OMEGA, H, BETA, 2, time_scale=TAU)
    assert isinstance(fit, RogerResult) and isinstance(fit, RationalModel)
    # linear LS on exact data: coefficients to round-off (condition of the lag basis ~1e3),
    # observed 1.9e-15 and 4.0e-15 (coefficients of O(1)), 2.6e-16 (error), 2.3e-16 of the
    # peak off the axis
    assert np.max(np.abs(fit.coefficients - A)) < 3e-14
    assert np.max(np.abs(fit.lag_coefficients - L)) < 3e-14
    assert fit.relative_error < 3e-15
    s_off = 0.3 + 1j * np.linspace(-5, 50, 37)
    ref = lag_form(s_off / 1j, A, L)  # the reference form at complex omega = s / i
    assert np.max(np.abs(fit.evaluate(s_off) - ref)) < 3e-15 * np.max(np.abs(ref))


def test_roger_pole_residue_form_and_state_space():
    A, L = roger_model(2)
    fit = roger_fit(OMEGA, lag_form(OMEGA, A, L), BETA, 2, time_scale=TAU)
    assert np.allclose(fit.poles, -BETA / TAU, rtol=1e-15, atol=0)  # observed 0
    s = 1j * np.linspace(0.0, 60.0, 97)
    ss = fit.to_state_space()
    # one state per lag and per input for full-rank lag matrices (Roger: n_in * n_lags)
    assert ss.n_states == BETA.size * min(L.shape[1:])
    ref = fit.evaluate(s)
    # round-off: observed 2.6e-16 of the peak; 3e-15
    assert np.max(np.abs(ss.transfer_s(s) - ref)) < 3e-15 * np.max(np.abs(ref))
    # generic pole-residue evaluation agrees with Roger's own form (observed 3.8e-16)
    from whirlrom.rational.realization import pole_residue_evaluate

    pr = pole_residue_evaluate(s, fit.poles, fit.residues, fit.polynomial)
    assert np.max(np.abs(pr - ref)) < 5e-15 * np.max(np.abs(ref))


def test_roger_match_steady_pins_A0():
    A, L = roger_model(3)
    rng = np.random.default_rng(0)
    H = lag_form(OMEGA, A, L) + 1e-3 * rng.standard_normal((OMEGA.size, 3, 2))  # not exact
    fit = roger_fit(OMEGA, H, BETA, 2, match_steady=True, time_scale=TAU)
    assert np.array_equal(fit.coefficients[0], H[0].real)
    assert np.max(np.abs(fit.evaluate([0.0])[0] - H[0].real)) < 1e-14
    free = roger_fit(OMEGA, H, BETA, 2, time_scale=TAU)
    assert free.J <= fit.J  # the constraint can only cost accuracy elsewhere
    given = roger_fit(OMEGA[1:], H[1:], BETA, 2, match_steady=H[0].real, time_scale=TAU)
    assert np.array_equal(given.coefficients[0], H[0].real)


def test_minimum_state_recovers_its_form_from_roger_start():
    A, D, E, lag = minimum_state_model()
    H = lag_form(OMEGA, A, lag)
    fit = minimum_state_fit(OMEGA, H, BETA, 2, time_scale=TAU)
    assert isinstance(fit, MinimumStateResult)
    # round-off: observed 5.5e-16 (error), 7.1e-15 (D E) and 2.6e-15 (A), entries of O(1)
    assert fit.relative_error < 5e-15
    # D E products (not D, E separately: the scale of each lag is free) and A terms
    assert np.max(np.abs(np.einsum("il,lj->lij", fit.D, fit.E) - lag)) < 7e-14
    assert np.max(np.abs(fit.coefficients - A)) < 3e-14


def test_minimum_state_alternation_converges_from_pattern_start():
    """From a 0/1-like starting D the alternating LS must find the exact D E by itself."""
    A, D, E, lag = minimum_state_model(4)
    H = lag_form(OMEGA, A, lag)
    D0 = np.ones_like(D) + 0.1 * np.random.default_rng(1).standard_normal(D.shape)
    fit = minimum_state_fit(OMEGA, H, BETA, 2, time_scale=TAU, initial_D=D0, n_iter=2000)
    assert fit.converged
    J = fit.J_history
    assert np.all(np.diff(J) <= 1e-12 * J[0])  # alternating LS never increases J
    # converged to round-off: observed J ratio 7.2e-29 and error 1.0e-15
    assert J[-1] < 1e-27 * J[0]
    assert fit.relative_error < 1e-14
    s = 1j * np.linspace(0.0, 60.0, 50)
    ss = fit.to_state_space()
    assert ss.n_states == BETA.size  # minimum state: one state per lag
    ref = lag_form(s / 1j, A, lag)
    assert np.max(np.abs(ss.transfer_s(s) - ref)) < 2e-14 * np.max(np.abs(ref))  # observed 1.9e-15


# ------------------------------------------------------------------------------------------
# d. a smooth non-rational function: error falls with the number of lags
# ------------------------------------------------------------------------------------------
K = np.linspace(0.01, 2.0, 300)        # reduced frequency (tau = 1)
NESTED_LAGS = ([0.3], [0.0455, 0.3], [0.02, 0.0455, 0.15, 0.3],
               [0.01, 0.02, 0.0455, 0.1, 0.15, 0.3, 0.6, 1.2])


def test_roger_error_decreases_with_lags():
    Q = theodorsen_matrix(K)
    err = [roger_fit(K, Q, lags).relative_error for lags in NESTED_LAGS]
    # nested lag sets: the LS optimum cannot get worse; it must get strictly better here
    assert all(b < a for a, b in zip(err, err[1:], strict=False))
    # Jones's two lags (0.0455, 0.3) are known to approximate C(k) to about 1e-2 (observed
    # 2.4e-3 on this matrix); the eight lags reach 9.1e-6 (bound 5e-5)
    assert err[1] < 1e-2
    assert err[-1] < 5e-5


def test_minimum_state_error_decreases_with_lags():
    Q = theodorsen_matrix(K)
    fits = [minimum_state_fit(K, Q, lags, entry_weights=1 / np.abs(Q).max(axis=0))
            for lags in NESTED_LAGS]
    err = [f.relative_error for f in fits]
    assert all(b < a for a, b in zip(err, err[1:], strict=False))
    for f in fits:
        assert np.all(np.diff(f.J_history) <= 1e-12 * f.J_history[0])


# ------------------------------------------------------------------------------------------
# validation
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        (dict(lag_poles=[-0.1, 0.3]), ValueError, "positive lag roots"),
        (dict(lag_poles=[]), ValueError, "at least one"),
        (dict(lag_poles=[0.3, 0.3]), ValueError, "distinct"),
        (dict(time_scale=0.0), ValueError, "time_scale"),
        (dict(polynomial_order=4), ValueError, "polynomial_order"),
        (dict(omega=OMEGA[1:], match_steady=True), ValueError, "omega = 0"),
        (dict(match_steady=np.ones(3)), ValueError, "match_steady"),
        (dict(polynomial_order=None, match_steady=True), ValueError, "A0"),
        (dict(omega=OMEGA[:2]), ValueError, "real equations"),
        (dict(weights=np.ones(3)), ValueError, "weights"),
    ],
)
@pytest.mark.parametrize("fit", [roger_fit, minimum_state_fit])
def test_rfa_invalid_inputs(fit, kwargs, exc, match):
    A, L = roger_model()
    args = dict(omega=OMEGA, lag_poles=BETA)
    args.update(kwargs)
    omega = args.pop("omega")
    H = lag_form(omega, A, L)
    with pytest.raises(exc, match=match):
        fit(omega, H, args.pop("lag_poles"), **args)


def test_minimum_state_initial_D_shape_checked():
    A, L = roger_model()
    with pytest.raises(ValueError, match="initial_D"):
        minimum_state_fit(OMEGA, lag_form(OMEGA, A, L), BETA, initial_D=np.ones((2, 2)))
