"""Parametric ROMs over the rotor speed against independent paths.

- the similarity law on the exact linearisation (two linearisations at two speeds);
- similarity-scaled identified spectra against spectra identified directly at the other speed;
- the exact ROM transformation against the scaled transfer function;
- the rational interpolation in the spring parameter on a synthetic rational function, and the
  interpolated flap spectra (and their error estimate) against the exact linearisation;
- the rom route's flutter points against the exact route.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import warnings

import numpy as np
import pytest

from whirlrom import reference as ref
from whirlrom.blades import FlapBlade
from whirlrom.identification import Pulse, identify
from whirlrom.labels import HUB_DOFS, entry_scales
from whirlrom.model import PropellerModel
from whirlrom.rational import fit_rom
from whirlrom.rational.parametric import (
    InterpolatedROM,
    SimilarityROM,
    _rational_in_kappa,
    scale_to_speed,
    spring_parameter,
)
from whirlrom.studies.context import SweepContext, parametric_kind
from whirlrom.studies.sweep import flutter_sweep
from whirlrom.transfer_matrix import TransferMatrix

OMEGA = np.linspace(0.0, 2.0 * math.pi * ref.BAND_HZ, ref.N_FREQUENCIES)
IN_PLANE = ("y", "z", "theta", "psi")
COLS = [HUB_DOFS.index(d) for d in IN_PLANE]
OM0 = ref.ROTOR_SPEED


def _err(H, Hx, inputs=IN_PLANE):
    return float((np.abs(H - Hx).max(axis=0) / entry_scales(Hx, inputs)).max())


@functools.cache
def _model(blade, incidence=0.0, aero="wagner"):
    return PropellerModel(ref.propeller(blade, incidence_deg=incidence), aero)


# ---- the similarity law ------------------------------------------------------------------------
@pytest.mark.parametrize("blade,incidence,aero", [("rigid", 0.0, "wagner"), ("rigid", 5.0, "wagner"),
                                                  ("rigid-mass", 5.0, "wagner"),
                                                  ("rigid-mass", 5.0, "quasi-steady")])
@pytest.mark.parametrize("k", [0.4, 1.3])
def test_similarity_law_holds_for_the_exact_linearisation(blade, incidence, aero, k):
    model = _model(blade, incidence, aero)
    H0 = model.linearize(ref.operating_point(OM0))
    Hk = model.linearize(ref.operating_point(k * OM0)).transfer(OMEGA)
    scaled = k**2 * H0.transfer(OMEGA / k)
    # against the largest entry (quasi-steady massless entries that vanish to round-off have no
    # scale of their own): observed 4e-15
    assert np.max(np.abs(scaled - Hk)) <= 1e-13 * np.max(np.abs(Hk))
    # the exact state-space transformation gives the same model
    lin = scale_to_speed(H0, k * OM0)
    assert np.max(np.abs(lin.transfer(OMEGA) - Hk)) <= 1e-13 * np.max(np.abs(Hk))


def test_the_flap_spring_breaks_the_law_and_nothing_else():
    prop = ref.propeller("flap")
    k = 0.6
    spring = _model("flap").linearize(ref.operating_point(OM0))
    H_spring = _model("flap").linearize(ref.operating_point(k * OM0)).transfer(OMEGA)[:, :, COLS]
    # with the spring: off by its order of magnitude (observed 1.3)
    assert _err(k**2 * spring.transfer(OMEGA / k)[:, :, COLS], H_spring) > 0.1
    no_spring = FlapBlade(mass_per_length=2.0, hinge_stiffness=0.0)
    free = PropellerModel(dataclasses.replace(prop, blade=no_spring), "wagner")
    H0 = free.linearize(ref.operating_point(OM0))
    Hk = free.linearize(ref.operating_point(k * OM0)).transfer(OMEGA)
    # a flap hinge without spring: exact again (observed 1.2e-14)
    assert np.max(np.abs(k**2 * H0.transfer(OMEGA / k) - Hk)) <= 1e-13 * np.max(np.abs(Hk))
    assert parametric_kind(ref.case("flap")) == "interpolation"
    assert parametric_kind(ref.case("rigid-mass")) == "similarity"


@pytest.mark.slow
def test_scaled_identified_spectra_equal_spectra_identified_at_the_other_speed():
    model = _model("rigid", 5.0)
    k = 1.37
    tm0 = identify(model, ref.operating_point(OM0), omega=OMEGA)
    scaled = scale_to_speed(tm0, k * OM0)
    assert np.allclose(scaled.omega, k * OMEGA, rtol=1e-15, atol=0)
    direct = identify(model, ref.operating_point(k * OM0), Pulse(f_max_hz=k * ref.BAND_HZ), omega=k * OMEGA)
    # the two runs are the same run in the rotor's time up to rounding and a record one sample
    # longer or shorter: observed 4.2e-7 (the identification itself is 1.4e-6 off the exact)
    assert _err(scaled.H, direct.H) <= 1e-6
    exact = model.linearize(ref.operating_point(k * OM0)).transfer(k * OMEGA)[:, :, COLS]
    assert _err(scaled.H, exact) <= 4e-6


def test_rom_transformation_is_exact():
    model = _model("rigid-mass")
    lin = model.linearize(ref.operating_point(OM0))
    tm = TransferMatrix.from_function(OMEGA, lambda w: lin.transfer(w)[:, :, COLS], inputs=IN_PLANE,
                                      operating_point=ref.operating_point(OM0))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rom = fit_rom(tm, tol=1e-5)
    sim = SimilarityROM(rom)
    for k in (0.5, 2.0):
        at = sim.at(k * OM0)
        assert at.operating_point == ref.operating_point(k * OM0)
        s = 1j * OMEGA + 0.3
        # observed 3e-15: the transformation of (A, B, C, D) against the scaled function
        want = k**2 * rom.transfer_s(s / k)
        assert np.max(np.abs(at.transfer_s(s) - want)) <= 1e-12 * np.max(np.abs(want))
        assert np.max(np.abs(sim.transfer_s(s, k * OM0) - want)) <= 1e-12 * np.max(np.abs(want))
        assert np.allclose(at.poles, k * np.asarray(rom.poles), rtol=1e-14, atol=0)


def test_similarity_derivatives_against_differences():
    model = _model("rigid-mass")
    lin = model.linearize(ref.operating_point(OM0))
    tm = TransferMatrix.from_function(OMEGA, lambda w: lin.transfer(w)[:, :, COLS], inputs=IN_PLANE,
                                      operating_point=ref.operating_point(OM0))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = SimilarityROM(fit_rom(tm, tol=1e-5))
    s = np.array([-2.0 + 20.0j, 1j * 150.0])
    om, h = 1.1 * OM0, 1e-3 * OM0
    fd = (sim.transfer_s(s, om + h) - sim.transfer_s(s, om - h)) / (2 * h)
    an = sim.dtransfer_drotor_speed(s, om)
    # central difference, truncation ~h^2: observed 1e-8
    assert np.max(np.abs(an - fd)) <= 1e-6 * np.max(np.abs(an))
    hs = 1e-4
    fds = (sim.transfer_s(s + hs, om) - sim.transfer_s(s - hs, om)) / (2 * hs)
    assert np.max(np.abs(sim.dtransfer_ds(s, om) - fds)) <= 1e-6 * np.max(np.abs(fds))
    assert sim.error_estimate(om) == 0.0


# ---- rational interpolation in kappa --------------------------------------------------------------
def test_rational_interpolation_is_exact_for_a_degree_two_function():
    rng = np.random.default_rng(3)
    nf, ne = 7, 5
    q = rng.standard_normal((nf, 2)) + 1j * rng.standard_normal((nf, 2))
    a = rng.standard_normal((nf, ne, 3)) + 1j * rng.standard_normal((nf, ne, 3))

    def f(k):
        den = 1 + q[:, 0] * k + q[:, 1] * k**2
        return (a[:, :, 0] + a[:, :, 1] * k + a[:, :, 2] * k**2) / den[:, None]

    kn = np.array([0.3, 0.8, 1.5, 2.7, 4.0])
    Y = np.array([f(k) for k in kn])
    for kq in (0.5, 3.3, 6.0):  # inside and beyond the nodes
        got = _rational_in_kappa(kn, Y, kq)
        # observed 1.1e-11 (the normal equations of the common denominator and their 1e-14
        # regularisation)
        assert np.max(np.abs(got - f(kq))) <= 5e-11 * np.max(np.abs(f(kq)))


@functools.cache
def _flap_nodes():
    """Node ROMs from exact spectra (so that the test checks the interpolation, not the
    identification), each over the band that serves every target down to 0.3 Omega_0."""
    model = _model("flap")
    case = ref.case("flap")
    lo = 0.3 * OM0
    nodes = []
    for om in np.geomspace(0.35 * OM0, 1.1 * OM0, 6):
        factor = om / lo
        w = np.linspace(0.0, 2 * math.pi * ref.BAND_HZ * factor, int(1100 * factor) + 1)
        lin = model.linearize(case.operating_point(om))
        tm = TransferMatrix(w, lin.transfer(w)[:, :, COLS], inputs=IN_PLANE,
                            operating_point=case.operating_point(om))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            nodes.append(fit_rom(tm, tol=1e-6, rank_tol=1e-8))
    return tuple(nodes)


@pytest.mark.slow
def test_interpolated_flap_spectra_against_the_exact_linearisation():
    model = _model("flap")
    P = InterpolatedROM(_flap_nodes(), omega=OMEGA)
    rows = []
    for om in np.geomspace(0.3 * OM0, 1.2 * OM0, 9):
        exact = model.linearize(ref.operating_point(om)).transfer(OMEGA)[:, :, COLS]
        rows.append((om, _err(P.transfer(OMEGA, om), exact), P.error_estimate(om)))
    errs = np.array([r[1] for r in rows])
    ests = np.array([r[2] for r in rows])
    # six nodes (exact spectra) over a range of 4: observed at most 1.2e-5 (at 0.3 Omega_0,
    # beyond the lowest node), 2e-7..5e-6 inside
    assert errs.max() <= 5e-5
    # the estimate follows the truth within a factor 30 either way (observed ratios 0.07..20)
    assert np.all((ests > errs / 30) & (ests < errs * 30))
    # the spring parameter is the variable: kappa = (Omega_ref / Omega)^2
    assert spring_parameter(0.5 * OM0, OM0) == pytest.approx(4.0)


@pytest.mark.slow
def test_interpolated_rom_state_space_and_derivatives():
    P = InterpolatedROM(_flap_nodes(), omega=OMEGA)
    om = 0.8 * OM0
    rom = P.at(om)
    assert rom.operating_point == ref.operating_point(om)
    H = P.transfer(OMEGA, om)
    # the ROM fitted to the interpolated spectra: observed 3.9e-6 (its 1e-5 rank threshold)
    assert _err(rom.transfer(OMEGA), H) <= 2e-5
    s = np.array([-3.0 + 20.0j])
    h = 1e-3 * om
    fd = (P.transfer_s(s, om + h) - P.transfer_s(s, om - h)) / (2 * h)
    assert np.max(np.abs(P.dtransfer_drotor_speed(s, om) - fd)) <= 1e-4 * np.max(np.abs(fd))


# ---- the rom route ---------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("blade", ["rigid", "flap"])
def test_rom_route_on_the_parametric_model_finds_the_exact_flutter_point(blade):
    case = ref.case(blade)
    exact = flutter_sweep(case, "exact").onset
    ctx = SweepContext(case)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sweep = flutter_sweep(case, "rom", context=ctx)
    p = sweep.onset
    assert p.mode == exact.mode == "backward whirl"
    # target 1e-3; observed 1.2e-5 (rigid, similarity) and 3.7e-5 (flap, 5 nodes; frequency
    # 1.1e-5), the confirming ROM's own accuracy
    assert p.rotor_speed == pytest.approx(exact.rotor_speed, rel=1e-4)
    assert p.frequency_hz == pytest.approx(exact.frequency_hz, rel=5e-5)
    assert np.isfinite(p.model_error) and np.isfinite(p.confirmation_shift)
    assert abs(p.confirmation_shift) < 1e-3
    if blade == "rigid":
        assert isinstance(ctx.parametric_model, SimilarityROM) and p.model_error == 0.0
    else:
        assert isinstance(ctx.parametric_model, InterpolatedROM)
        # one node more than the initial five: the confirming identification
        assert len(ctx.parametric_model.nodes) == 6


class _Confirming:
    """A stand-in for a SweepContext on a parametric model: the damping ratio of the mode is
    ``zeta(Omega)`` before the confirming identification and ``zeta_after(Omega)`` after it."""

    def __init__(self, zeta, zeta_after):
        self.curves, self.confirmed_at = [zeta, zeta_after], None
        self.parametric_model = self

    def error_estimate(self, rotor_speed):
        return 0.0

    def confirm(self, rotor_speed):
        self.confirmed_at = rotor_speed
        self.curves.pop(0)

    def mode_at(self, om):
        z = self.curves[0](om)
        return 20.0 * (-z + 1j * math.sqrt(1.0 - z * z))  # 1/s: |lambda| = 20, damping ratio z


def _confirm(zeta, zeta_after, root):
    import whirlrom._eigen as eig
    from whirlrom.studies.sweep import _confirmed_root

    ctx = _Confirming(zeta, zeta_after)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        out = _confirmed_root(ctx, lambda om: float(eig.damping_ratio(ctx.mode_at(om))), ctx.mode_at, {},
                              root, 90.0, 110.0, 1e-5, 1e-12, "test mode")
    assert ctx.confirmed_at == root
    return out, [str(r.message) for r in rec]


def test_confirmation_newton_step_against_the_closed_form_root():
    # the model's root 100 with a slope 10 % too steep; the identified curve's root 100.05:
    # one Newton step with the model's slope lands at 100 + 0.05 / 1.1, i.e. off the truth by
    # the step times the slope's relative error (first order in each, second order in all)
    def before(om):
        return 1.1e-3 * (100.0 - om)

    def after(om):
        return 1e-3 * (100.05 - om)

    (root, lam, model_error, shift), warned = _confirm(before, after, 100.0)
    # the step by hand (the central difference of a linear curve is exact): observed 0 apart
    assert root == pytest.approx(100.0 + 0.05 / 1.1, rel=1e-12)
    assert abs(root - 100.05) <= 0.05 * 0.1  # step x relative slope error
    assert shift == pytest.approx(0.05 / 1.1 / 100.0, rel=1e-9) and model_error == 0.0 and not warned
    # the eigenvalue moved along the model's slope, z_c + slope * step = 0: no damping left
    assert float(-lam.real / abs(lam)) == pytest.approx(0.0, abs=1e-12)


def test_a_large_confirmation_shift_is_root_found_again_and_warned():
    def before(om):
        return 1e-3 * (100.0 - om)

    def after(om):
        return 1e-3 * (100.5 - om) * (1.0 + 0.02 * (om - 100.0))

    (root, lam, _, shift), warned = _confirm(before, after, 100.0)
    # a 5e-3 shift (over the 1e-3 limit of one Newton step): the root of the updated curve, to
    # brentq's xtol (1e-12 relative; observed 3e-14)
    assert root == pytest.approx(100.5, rel=2e-12)
    assert shift == pytest.approx(5e-3, rel=1e-9)
    assert len(warned) == 1 and "moves it by 5.00e-03" in warned[0] and "test mode" in warned[0]
