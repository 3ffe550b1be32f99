"""Transfer-matrix identification against independent paths.

Rungs of ``docs/verification.md#the-ladder``: pulse-identified spectra (nonlinear CVODES runs,
ratio of Laplace transforms) against the exact linearised spectra ``lin.transfer`` (MBC Jacobians,
no simulation); harmonic (stepped-sine) samples against both; mirrored columns against
directly perturbed ones; closed-form transforms for the DFT and the pulse spectrum.

Error metric (``docs/verification.md#accuracy-measure``): per entry, ``max_k |H_id - H_exact|``
over that entry's largest exact magnitude in the band. Entries that vanish by axial symmetry
(the collective loads Fx, Mx under cyclic hub motion y, z, theta, psi and the cyclic loads
under collective motion x, phi: the multi-blade collective and cyclic coordinates decouple for
N >= 3) have no magnitude of their own; they are compared against the largest exact entry of the same
kind (force or moment) in their column, after checking that they do vanish in the exact H.
"""

from __future__ import annotations

import functools
import math
import warnings

import numpy as np
import pytest

import whirlrom
from whirlrom import reference as ref
from whirlrom.identification.harmonic import Harmonic
from whirlrom.identification.identify import identify, mirror_column, rotation_matrix
from whirlrom.identification.pulse import Pulse, laplace_samples, pulse_columns
from whirlrom.labels import HUB_DOFS, HUB_LOADS
from whirlrom.model import PropellerModel
from whirlrom.transfer_matrix import TransferMatrix
from whirlrom.warnings import IdentificationWarning, StabilityWarning, WhirlromWarning

OMEGA = np.linspace(0.0, 2.0 * math.pi * ref.BAND_HZ, ref.N_FREQUENCIES)
IN_PLANE = ("y", "z", "theta", "psi")
# The acceptance limit of identification vs exact spectra is 1e-3 (a ceiling, not a
# tolerance): the tests below assert a few times the error each comparison shows with the
# default symmetric (+A/-A) pulse, so that a tenfold regression fails. The one-sided pulse
# (Pulse(symmetric=False)) carries the O(A) even-order error, 8e-5 (rigid) and 1.3e-4 (flap)
# at the default 1e-6 amplitude, and fails them.
# observed max entry error of the default pulse vs exact: rigid 9.6e-7, flap 3.0e-6
TOL_PULSE = {"rigid": 5e-6, "flap": 1e-5}  # 5.2x and 3.4x
# Harmonic frequencies: indices on the reference grid (spacing 2 pi 90 / 1100 rad/s), so the
# pulse spectra are compared there without interpolation: 0 (static), 19 rad/s, 61.7 rad/s,
# 111.6 rad/s (the flap blades' regressing cyclic mode at 111.9 rad/s), 144.5 rad/s (1/rev),
# 257 rad/s, 375 rad/s and the band edge 565 rad/s.
HARMONIC_INDEX = np.array([0, 37, 120, 217, 281, 500, 730, 1100])


@functools.cache
def _model(blade: str, incidence_deg: float = 0.0, aero: str = "wagner") -> PropellerModel:
    return PropellerModel(ref.propeller(blade, incidence_deg=incidence_deg), aero=aero)


@functools.cache
def _unstable_model() -> PropellerModel:
    # A negative hinge spring just beyond the centrifugal stiffening: the collective and cyclic
    # flap modes diverge slowly (Re p = +2.16 1/s), quasi-steady aerodynamics (6 states).
    prop = whirlrom.Propeller(
        n_blades=3,
        tip_radius=1.0,
        hub_radius=0.2,
        chord=0.2,
        design_advance_ratio=ref.ADVANCE_RATIO,
        blade=whirlrom.FlapBlade(mass_per_length=2.0, hinge_stiffness=-9800.0),
    )
    return PropellerModel(prop, "quasi-steady")


@functools.cache
def _linear(blade: str, incidence_deg: float = 0.0):
    return _model(blade, incidence_deg).linearize(ref.operating_point())


def _vanishes(load: str, dof: str) -> bool:
    """Entry zero at linear order by axial symmetry (collective/cyclic decoupling)."""
    return (load in ("Fx", "Mx")) != (dof in ("x", "phi"))


def _errors(H_id: np.ndarray, H_ex: np.ndarray, inputs, H_scale: np.ndarray | None = None) -> np.ndarray:
    """Relative error per entry (6, n_in) with the metric of the module docstring.

    ``H_scale`` (default ``H_ex``) gives the band magnitudes; it must be the exact H on the
    full band when ``H_ex`` holds a few frequencies only.
    """
    H_scale = H_ex if H_scale is None else H_scale
    err = np.abs(H_id - H_ex).max(axis=0)
    peak = np.abs(H_scale).max(axis=0)
    rel = np.empty_like(err)
    for i, load in enumerate(HUB_LOADS):
        kind = [k for k in range(6) if (k < 3) == (i < 3)]
        for j, dof in enumerate(inputs):
            if _vanishes(load, dof):
                top = max(peak[k, j] for k in kind if not _vanishes(HUB_LOADS[k], dof))
                # the reason for the other reference: the exact entry is round-off
                # (observed 6.3e-14 of the column's largest entry; 1e-12 = 16x)
                assert peak[i, j] <= 1e-12 * top, (load, dof, peak[i, j], top)
                rel[i, j] = err[i, j] / top
            else:
                rel[i, j] = err[i, j] / peak[i, j]
    return rel


def _exact(blade, inputs, omega=OMEGA, incidence_deg=0.0):
    cols = [HUB_DOFS.index(d) for d in inputs]
    return _linear(blade, incidence_deg).transfer(omega)[:, :, cols]


def _clean_identify(*args, **kwargs) -> TransferMatrix:
    """identify() with every whirlrom warning turned into an error (default runs are clean)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", WhirlromWarning)
        return identify(*args, **kwargs)


@pytest.fixture(scope="module")
def op():
    return ref.operating_point()


@functools.cache
def _pulse_tm(blade: str) -> TransferMatrix:
    return _clean_identify(_model(blade), ref.operating_point())


# ----------------------------------------------------------------------------------------
# closed forms behind the method
# ----------------------------------------------------------------------------------------
def test_laplace_samples_equal_geometric_series():
    # x_n = exp(-c n dt): the rectangle-rule sum is a finite geometric series in closed form.
    # 40000 samples against 300 frequencies span several time blocks of the implementation.
    dt, c, n = 1e-3, 7.0, 40000
    s = 3.0 + 1j * np.linspace(-500.0, 2000.0, 300)
    x = np.exp(-c * dt * np.arange(n))
    q = np.exp(-(s + c) * dt)
    closed = dt * (1 - q**n) / (1 - q)
    got = laplace_samples(np.column_stack([x, 2 * x]), dt, s)
    # round-off of the block products only (each block offset is a direct exponential):
    # observed 1.1e-14; 1e-13 = 9x
    assert np.max(np.abs(got[:, 0] - closed) / np.abs(closed)) < 1e-13
    assert np.allclose(got[:, 1], 2 * closed, rtol=1e-13, atol=0)


def test_gaussian_pulse_spectrum_equals_closed_form():
    # U(i w) of exp(-(t - t0)^2 / (2 tau^2)) is tau sqrt(2 pi) exp(-w^2 tau^2 / 2 - i w t0);
    # the width rule puts |U(f_max)| at band_ratio |U(0)|
    # (docs/identification.md#pulse-identification).
    import casadi as ca

    p = Pulse()
    t = np.arange(int(p.pulse_end / p.step) + 1) * p.step
    ts = ca.SX.sym("t")
    g = np.asarray(ca.Function("g", [ts], [p.shape_function(ts)]).map(t.size)(t[None, :])).ravel()
    w = np.linspace(0.0, 2 * math.pi * 2 * p.f_max_hz, 200)
    tau, t0 = p.pulse_width, p.pulse_start
    closed = tau * math.sqrt(2 * math.pi) * np.exp(-((w * tau) ** 2) / 2 - 1j * w * t0)
    # the pulse spectrum is negligible beyond the 900 Hz Nyquist frequency, so the rectangle
    # rule is exact up to the truncated tails (1e-12 of the peak by construction) and
    # round-off: observed 9.1e-14 of |U(0)|; 1e-12 = 11x (the tails' own bound)
    err = np.max(np.abs(laplace_samples(g, p.step, 1j * w) - closed))
    assert err < 1e-12 * abs(closed[0])
    ratio = abs(np.exp(-((2 * math.pi * p.f_max_hz * tau) ** 2) / 2))
    # observed 5.2e-16 (round-off of the width formula); 5e-15 = 10x
    assert ratio == pytest.approx(p.band_ratio, rel=5e-15, abs=0)


def test_rotation_relation_holds_for_exact_spectra():
    # physics behind the mirroring: the exact H of the axisymmetric rotor commutes with the
    # 90 deg rotation, R_F H = H R_X, and mirror_column rebuilds the z and psi columns
    H = _linear("flap").transfer(OMEGA[::50])
    RF, RX = rotation_matrix(HUB_LOADS), rotation_matrix(HUB_DOFS)
    # round-off of the linearisation: observed 1.5e-15 of max |H|; 1e-14 = 7x
    assert np.max(np.abs(RF @ H - H @ RX)) < 1e-14 * np.abs(H).max()
    for src, dst in (("y", "z"), ("theta", "psi")):
        image, col = mirror_column(H[:, :, HUB_DOFS.index(src)], src)
        assert image == dst
        exact = H[:, :, HUB_DOFS.index(dst)]
        # observed 2.4e-14 of the column's largest entry (round-off); 2e-13 = 8x
        assert np.max(np.abs(col - exact)) < 2e-13 * np.abs(exact).max()


# ----------------------------------------------------------------------------------------
# 1. pulse spectra against the exact linearisation
# ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("blade", ["rigid", "flap"])
def test_pulse_in_plane_block_matches_exact(blade):
    tm = _pulse_tm(blade)
    assert tm.inputs == IN_PLANE and tm.outputs == HUB_LOADS
    assert tm.H.shape == (ref.N_FREQUENCIES, 6, 4)
    assert np.array_equal(tm.omega, OMEGA)
    rel = _errors(tm.H, _exact(blade, IN_PLANE), IN_PLANE)
    # see TOL_PULSE: the symmetric pulse leaves the O(A^2) remainder and the integration
    # error; the one-sided pulse's O(A) even-order term (8e-5 / 1.3e-4) fails here
    assert rel.max() <= TOL_PULSE[blade], rel
    prov = tm.provenance
    assert prov["method"] == "pulse" and prov["aero"] == "wagner"
    assert prov["blade_model"] == blade and prov["model"] == ref.propeller(blade)
    assert prov["settings"]["perturbed"] == ("y", "theta")
    assert prov["settings"]["mirrored"] == {"z": "y", "psi": "theta"}
    assert prov["exponential_window"] == 0.0
    assert prov["excitation"] == Pulse()
    assert "whirlrom_version" in prov
    assert max(prov["diagnostics"]["tail"].values()) <= Pulse().decay_tol


def test_all_six_columns_match_exact(op):
    # dofs="all": x and phi perturbed directly too (collective motion), z and psi mirrored
    tm = _clean_identify(_model("rigid"), op, dofs="all")
    assert tm.inputs == HUB_DOFS
    assert tm.provenance["settings"]["perturbed"] == ("x", "y", "phi", "theta")
    rel = _errors(tm.H, _exact("rigid", HUB_DOFS), HUB_DOFS)
    # observed 9.6e-7 (the in-plane block; the axial x, phi columns are below it)
    assert rel.max() <= TOL_PULSE["rigid"], rel


def test_incidence_thrust_case_matches_exact(op):
    # 5 deg incidence: steady thrust and torque present, subtracted from the loads; the
    # steady-thrust tilt terms appear in H
    lin = _linear("rigid", 5.0)
    assert lin.trim.thrust > 100.0  # a real thrust case (N)
    tm = _clean_identify(_model("rigid", 5.0), op)
    rel = _errors(tm.H, _exact("rigid", IN_PLANE, incidence_deg=5.0), IN_PLANE)
    # observed 1.2e-6; 5e-6 = 4x
    assert rel.max() <= 5e-6, rel


@pytest.mark.slow
def test_incidence_thrust_case_flap_matches_exact(op):
    tm = _clean_identify(_model("flap", 5.0), op)
    rel = _errors(tm.H, _exact("flap", IN_PLANE, incidence_deg=5.0), IN_PLANE)
    # observed 7.3e-6 (the thrust case's coning adds nonlinearity); 3e-5 = 4x
    assert rel.max() <= 3e-5, rel


def test_one_minus_cosine_pulse_matches_exact(op):
    tm = _clean_identify(_model("rigid"), op, Pulse(shape="one-minus-cosine"))
    rel = _errors(tm.H, _exact("rigid", IN_PLANE), IN_PLANE)
    # observed 3.1e-7; 1.5e-6 = 5x
    assert rel.max() <= 1.5e-6, rel


def test_symmetric_pulse_cancels_even_order_error(op):
    # at 1e-4 the one-sided pulse carries the O(A) even-order error (observed 7.6e-3, beyond
    # the acceptance); +A/-A leaves O(A^2) plus the integration floor (observed 9.8e-7)
    amp = {"y": 1e-4, "theta": 1e-4}
    ex = _exact("rigid", IN_PLANE)
    one = identify(_model("rigid"), op, Pulse(amplitude=amp, symmetric=False))
    sym = _clean_identify(_model("rigid"), op, Pulse(amplitude=amp, symmetric=True))
    e_one = _errors(one.H, ex, IN_PLANE).max()
    e_sym = _errors(sym.H, ex, IN_PLANE).max()
    # the nonlinearity the option is for is really there at this amplitude (a lower bound,
    # 1.5x below the observed 7.6e-3: 100 times the one-sided error at the default 1e-6)
    assert e_one > 5e-3, e_one
    # 5e-6 = 5x the observed 9.8e-7; the cancellation (observed e_one / e_sym = 7800) by a
    # factor 1000 at least
    assert e_sym <= 5e-6 and e_sym < e_one / 1000, (e_one, e_sym)


def test_record_extended_in_chunks_from_the_tail(op):
    # a wrong (far too fast) decay-rate guess gives a first record just past the pulse; the
    # simulated tail then drives the extension in chunks (integration continued from the last
    # state), and the chunked record still gives the exact spectra
    res = pulse_columns(_model("rigid"), op, Pulse(), ("theta",), OMEGA, decay_rate=1e4)
    rec = res.records["theta"]
    assert rec.n_simulations >= 2 and rec.tail <= Pulse().decay_tol
    # observed 5.6e-14 (round-off of the time grid); 1e-12 = 18x
    assert np.allclose(np.diff(rec.t), Pulse().step, rtol=1e-12, atol=0)
    rel = _errors(res.columns["theta"][:, :, None], _exact("rigid", ("theta",)), ("theta",))
    # observed 5.0e-7 (as the single record: the chunks join without a seam); 3e-6 = 6x
    assert rel.max() <= 3e-6, rel


# ----------------------------------------------------------------------------------------
# 2. harmonic samples
# ----------------------------------------------------------------------------------------
# observed harmonic vs exact: rigid 6.7e-6, flap 3.4e-6 (the transient left after the settle
# time); pulse vs harmonic the same (the harmonic error dominates)
TOL_HARMONIC = {"rigid": 3e-5, "flap": 1.5e-5}  # 4.5x and 4.4x


def _check_harmonic(blade, op):
    w = OMEGA[HARMONIC_INDEX]
    tm_h = _clean_identify(_model(blade), op, Harmonic(omega=w))
    assert tm_h.provenance["method"] == "harmonic" and tm_h.n_freq == len(w) >= 8
    H_band = _exact(blade, IN_PLANE)
    rel = _errors(tm_h.H, H_band[HARMONIC_INDEX], IN_PLANE, H_scale=H_band)
    assert rel.max() <= TOL_HARMONIC[blade], rel
    # the pulse spectra agree with the harmonic samples at those frequencies (two methods)
    tm_p = _pulse_tm(blade)
    rel_p = _errors(tm_p.H[HARMONIC_INDEX], tm_h.H, IN_PLANE, H_scale=H_band)
    assert rel_p.max() <= TOL_HARMONIC[blade], rel_p


def test_harmonic_samples_match_exact_and_pulse_rigid(op):
    _check_harmonic("rigid", op)


@pytest.mark.slow
def test_harmonic_samples_match_exact_and_pulse_flap(op):
    _check_harmonic("flap", op)


def test_harmonic_settling_check_fires_on_a_transient_not_on_round_off(op):
    """The settling check warns when the transient is cut short (Wagner lag states, settle time
    far below their decay time) and stays silent on a model without states, whose vanishing
    entries carry only the round-off of the trim-load subtraction (~eps |F_trim| / A)."""
    w = np.array([0.0, 2 * math.pi * 5.0, 2 * math.pi * 15.0])
    with pytest.warns(IdentificationWarning, match="not periodic"):
        identify(_model("rigid"), op, Harmonic(omega=w, settle_time=1e-3), dofs=("theta",), mirror=False)
    stateless = PropellerModel(ref.propeller("rigid"), "quasi-steady")
    assert stateless.n_states == 0
    with warnings.catch_warnings():
        warnings.simplefilter("error", IdentificationWarning)
        tm = identify(stateless, op, Harmonic(omega=w), dofs=("y", "theta"), mirror=False)
    spread = max(float(np.max(e)) for e in tm.provenance["diagnostics"]["settle_error"].values())
    # observed 1.9e-6 (integration and trim-subtraction round-off); 1e-5 = 5x, the
    # warning threshold periodicity_tol is 1e-4
    assert spread <= 1e-5, spread


# ----------------------------------------------------------------------------------------
# 3. mirrored columns against directly identified ones
# ----------------------------------------------------------------------------------------
def _check_mirror(blade, op):
    direct = _clean_identify(_model(blade), op, dofs=IN_PLANE, mirror=False)
    assert direct.provenance["settings"]["perturbed"] == ("y", "z", "theta", "psi")
    assert direct.provenance["settings"]["mirrored"] == {}
    mirrored = _pulse_tm(blade)
    rel = _errors(mirrored.H, direct.H, IN_PLANE, H_scale=_exact(blade, IN_PLANE))
    # observed 4.2e-7 (rigid), 2.5e-7 (flap): the two runs' nonlinear and integration errors
    # differ, the rotation itself is exact; 2e-6 = 5x and 8x
    assert rel.max() <= 2e-6, rel


def test_mirrored_columns_equal_direct_rigid(op):
    _check_mirror("rigid", op)


@pytest.mark.slow
def test_mirrored_columns_equal_direct_flap(op):
    _check_mirror("flap", op)


# ----------------------------------------------------------------------------------------
# 5. warnings and errors
# ----------------------------------------------------------------------------------------
def test_short_record_warns_leakage(op):
    with pytest.warns(IdentificationWarning, match="has not decayed"):
        identify(_model("rigid"), op, Pulse(duration=0.1), dofs=("y",))


def test_large_amplitude_fails_linearity_check(op):
    with pytest.warns(IdentificationWarning, match="not in the linear range"):
        identify(
            _model("rigid"), op, Pulse(amplitude=1e-3, symmetric=False), dofs=("y",), check_linearity=True
        )


def test_linearity_estimate_predicts_the_error(op):
    # the half-amplitude estimate (2 |H_A - H_A/2|) against the true error vs the exact H:
    # at 1e-4 the O(A) term dominates the error, so the two agree to its O(A^2) remainder
    # (observed est / true = 1.0005; 5e-3 = 10x)
    amp = 1e-4
    with pytest.warns(IdentificationWarning, match="linear range"):
        tm = identify(
            _model("rigid"), op, Pulse(amplitude=amp, symmetric=False), dofs=("y",), check_linearity=True
        )
    est = tm.provenance["diagnostics"]["linearity_error"]["y"]
    true = _errors(tm.H, _exact("rigid", ("y",)), ("y",)).max()
    assert abs(est / true - 1) < 5e-3, (est, true)
    # at the default amplitude the check passes silently (observed estimate 8.5e-7)
    tm0 = _clean_identify(_model("rigid"), op, dofs=("y",), check_linearity=True)
    assert tm0.provenance["diagnostics"]["linearity_error"]["y"] < 5e-6


def test_f_max_beyond_nyquist_raises():
    with pytest.raises(ValueError, match="Nyquist"):
        Pulse(time_step=0.01)  # Nyquist 50 Hz < f_max 90 Hz
    with pytest.raises(ValueError, match="Nyquist"):
        Pulse(samples_per_period=1.5)


def test_grid_beyond_nyquist_raises(op):
    w = np.linspace(0.0, 2 * math.pi * 1000.0, 11)  # Nyquist of the default step: 900 Hz
    with pytest.raises(ValueError, match="Nyquist"):
        identify(_model("rigid"), op, omega=w)


def test_grid_beyond_pulse_band_warns(op):
    # |U(150 Hz)| = 0.01^((150/90)^2) ~ 3e-6 of the peak for the default Gaussian
    w = np.linspace(0.0, 2 * math.pi * 150.0, 301)
    with pytest.warns(IdentificationWarning, match="spectrum is weak.*Raise f_max_hz"):
        identify(_model("rigid"), op, omega=w, dofs=("y",))


def test_two_blades_raise(op):
    prop = whirlrom.Propeller(
        n_blades=2, tip_radius=1.0, hub_radius=0.2, chord=0.2, design_advance_ratio=ref.ADVANCE_RATIO
    )
    model = PropellerModel(prop, "quasi-steady")
    with pytest.raises(ValueError, match="N >= 3"):
        identify(model, op)
    with pytest.raises(ValueError, match="N >= 3"):
        identify(model, op, Harmonic(omega=[10.0]), mirror=False)


def test_non_finite_simulation_raises(op):
    with pytest.raises(FloatingPointError, match="non-finite"):
        identify(_model("rigid"), op, Pulse(amplitude=1e200), dofs=("y",))


def test_unstable_propeller_warns(op):
    # the growing response is also reported as not decayed
    with pytest.warns(IdentificationWarning, match="has not decayed.*unstable"):
        with pytest.warns(StabilityWarning, match="exponential_window"):
            identify(_unstable_model(), op, Pulse(duration=0.3), dofs=("y",))
    with pytest.raises(ValueError, match="no steady state"):
        identify(_unstable_model(), op, Harmonic(omega=[10.0]))


def test_exponential_window_samples_h_at_a_plus_i_omega(op):
    # the unstable propeller through the window a = 20 1/s > max Re p = 2.16 1/s: the
    # identified samples equal the exact H(a + i omega) (an independent evaluation of the
    # linearisation off the imaginary axis). Symmetric pulse: this near-divergent flap has a
    # large even-order term (6e-4 at 1e-6 rad one-sided).
    a = 20.0
    model = _unstable_model()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StabilityWarning)
        lin = model.linearize(op)
    assert lin.poles().real.max() > 0
    tm = _clean_identify(model, op, Pulse(exponential_window=a, symmetric=True))
    assert tm.provenance["exponential_window"] == a
    cols = [HUB_DOFS.index(d) for d in IN_PLANE]
    H_s = lin.transfer_s(a + 1j * OMEGA)[:, :, cols]
    rel = _errors(tm.H, H_s, IN_PLANE)
    # observed 2.3e-6; 1e-5 = 4x
    assert rel.max() <= 1e-5, rel


# ----------------------------------------------------------------------------------------
# interface
# ----------------------------------------------------------------------------------------
def test_provenance_survives_save_and_load(tmp_path):
    tm = _pulse_tm("rigid")
    path = tmp_path / "h.h5"
    tm.save(path)
    back = TransferMatrix.load(path)
    assert back.identical(tm)
    assert back.provenance["excitation"] == Pulse()
    assert back.provenance["settings"]["amplitudes"]["theta"] == 1e-6


def test_bad_arguments_raise(op):
    model = _model("rigid")
    with pytest.raises(ValueError, match="shape"):
        Pulse(shape="square")
    with pytest.raises(ValueError, match="dofs"):
        identify(model, op, dofs=("y", "w"))
    with pytest.raises(ValueError, match="dofs"):
        identify(model, op, dofs="out-of-plane")
    with pytest.raises(TypeError, match="excitation"):
        identify(model, op, excitation="pulse")
    with pytest.raises(ValueError, match="amplitude"):
        Pulse(amplitude={"q": 1e-6})
    with pytest.raises(ValueError, match="duration"):
        Pulse(duration=0.01)  # shorter than the pulse itself
    with pytest.raises(ValueError, match="omega"):
        identify(model, op, Harmonic(omega=[1.0, 2.0]), omega=[1.0, 3.0])
