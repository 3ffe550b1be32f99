"""Eigenvalue sensitivities of the coupled system (whirlrom.design.sensitivity).

Independent paths: the analytic derivatives (left/right eigenvectors and the exact dS/dp of the
assembly) against finite differences of CoupledSystem eigenvalues with the parameter changed;
the ROM-coupled derivatives against the same derivatives with the exact linearised propeller as
hub model; the rotor-speed derivative by similarity against differences of independent exact
linearisations at neighbouring speeds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

import whirlrom
from whirlrom import CoupledSystem, reference
from whirlrom.design import (
    design_parameters,
    eigenvalue_sensitivity,
    parameter,
    rotor_speed_sensitivity,
    speed_sensitivity,
)
from whirlrom.design.hub_family import hub_family, obeys_similarity, scale_hub

OMEGA = reference.ROTOR_SPEED
PYLON_NAMES = (
    "stiffness_pitch",
    "stiffness_yaw",
    "damping_pitch",
    "damping_yaw",
    "inertia_pitch",
    "inertia_yaw",
    "pivot_distance",
    "polar_inertia",
    "structural_damping",
    "pitch_frequency_hz",
    "yaw_frequency_hz",
)


@pytest.fixture(scope="module")
def rigid():
    case = reference.case("rigid")
    ctx = whirlrom.SweepContext(case)
    op = case.operating_point(OMEGA)
    return case, ctx, op, ctx.model.linearize(op), ctx.rom(OMEGA)


def _design(case):
    # anisotropic, damped and with hysteretic damping, so that every derivative term is active
    st = case.structure
    return st.replace(
        stiffness_pitch=40 * (2 * math.pi * 7.0) ** 2,
        stiffness_yaw=40 * (2 * math.pi * 6.5) ** 2,
        damping_pitch=20.0,
        damping_yaw=5.0,
        structural_damping=0.02,
    )


def _matched(ref, other):
    rows, cols = linear_sum_assignment(np.abs(ref[:, None] - other[None, :]))
    out = np.empty_like(ref)
    out[rows] = other[cols]
    return out


def _fd(structure, p, hub, op, propeller, rel=1e-4):
    """Fourth-order central difference of the coupled eigenvalues in parameter ``p``."""
    x0 = p.value(structure, propeller)
    h = rel * max(abs(x0), 1.0)
    lam0 = np.asarray(CoupledSystem(structure, hub, op).eigenvalues)

    def lam(x):
        return _matched(
            lam0, np.asarray(CoupledSystem(p.apply(structure, x, propeller), hub, op).eigenvalues)
        )

    return (8 * (lam(x0 + h) - lam(x0 - h)) - (lam(x0 + 2 * h) - lam(x0 - 2 * h))) / (12 * h)


@pytest.mark.parametrize("hub", ["exact", "rom"])
def test_structural_sensitivities_match_finite_differences(rigid, hub):
    case, ctx, op, lin, rom = rigid
    model = lin if hub == "exact" else rom
    st = _design(case)
    cs = CoupledSystem(st, model, op)
    sens = eigenvalue_sensitivity(cs, PYLON_NAMES, propeller=case.propeller)
    idx = cs.structural_modes().indices
    for j, name in enumerate(PYLON_NAMES):
        fd = _fd(st, parameter(st, name), model, op, case.propeller)[idx]
        an = sens.derivatives[idx, j]
        # fourth-order differences with a 1e-4 relative step, both hub models: observed <= 9e-10
        # relative, except the dampers (derivatives 1e4 times smaller than the eigenvalues, so
        # the differences' round-off shows): <= 7.6e-8
        tol = 3e-7 if name.startswith("damping_") else 3e-9
        assert np.max(np.abs(fd - an) / np.abs(an)) < tol, name
    # damping-ratio and frequency derivatives against differences of zeta and f themselves
    p = parameter(st, "stiffness_pitch")
    h = 1e-4 * p.value(st)
    lam0 = np.asarray(cs.eigenvalues)
    lp, lm = (
        _matched(lam0, np.asarray(CoupledSystem(p.apply(st, p.value(st) + s * h), model, op).eigenvalues))
        for s in (1, -1)
    )
    for got, f in (
        (sens.damping_ratio_derivatives, whirlrom._eigen.damping_ratio),
        (sens.frequency_hz_derivatives, whirlrom._eigen.frequency_hz),
    ):
        fd = (f(lp) - f(lm))[idx] / (2 * h)
        # second-order differences, step 1e-4: observed 1.1e-7 (zeta) and 3.7e-8 (f) relative
        assert np.max(np.abs(fd - got[idx, 0]) / np.abs(got[idx, 0])) < 5e-7


def test_modal_structure_parameters(rigid):
    case, ctx, op, lin, rom = rigid
    st = _design(case).to_modal()
    names = ("stiffness[theta]", "mass[psi]", "damping[theta]", "frequency_hz[psi]", "structural_damping")
    assert set(names) <= set(design_parameters(st))
    cs = CoupledSystem(st, lin, op)
    sens = eigenvalue_sensitivity(cs, names, propeller=case.propeller)
    idx = cs.structural_modes().indices
    for j, name in enumerate(names):
        fd = _fd(st, parameter(st, name), lin, op, case.propeller)[idx]
        # observed <= 1.7e-10 relative, 2e-8 for the damper (round-off, as for the pylon)
        tol = 1e-7 if name.startswith("damping") else 1e-9
        assert np.max(np.abs(fd - sens.derivatives[idx, j]) / np.abs(sens.derivatives[idx, j])) < tol, name


def test_rom_sensitivities_match_the_exact_linearisation_path(rigid):
    case, ctx, op, lin, rom = rigid
    st = _design(case)
    names = ("stiffness_pitch", "stiffness_yaw", "pivot_distance", "inertia_pitch")
    by_rom = eigenvalue_sensitivity(CoupledSystem(st, rom, op), names)
    cs = CoupledSystem(st, lin, op)
    by_exact = eigenvalue_sensitivity(cs, names)
    idx = cs.structural_modes().indices
    ref = by_exact.derivatives[idx]
    got = _matched(by_exact.eigenvalues[idx], by_rom.eigenvalues)
    assert np.allclose(got, by_exact.eigenvalues[idx], rtol=1e-5)
    rows = [int(np.argmin(np.abs(by_rom.eigenvalues - lam))) for lam in by_exact.eigenvalues[idx]]
    # the ROM fits the spectra to 3e-6 (fit_rom tol 1e-5); observed derivative differences
    # <= 1.2e-5 relative, so 6e-5 leaves 5x
    assert np.max(np.abs(by_rom.derivatives[rows] - ref) / np.abs(ref)) < 6e-5


def test_similarity_premise_holds_for_rigid_blades(rigid):
    case, ctx, op, lin, rom = rigid
    assert obeys_similarity(case)
    assert not obeys_similarity(reference.case("flap"))
    st = _design(case)
    for om in (0.3 * OMEGA, 1.2 * OMEGA):
        opi = case.operating_point(om)
        direct = np.asarray(CoupledSystem(st, ctx.model.linearize(opi), opi).eigenvalues)
        scaled = np.asarray(CoupledSystem(st, scale_hub(lin, om / OMEGA), opi).eigenvalues)
        # observed 6e-15: the similarity is exact for rigid blades at constant advance ratio
        assert np.max(np.abs(_matched(direct, scaled) - direct) / np.abs(direct)) < 5e-14


def test_speed_derivative_against_independent_linearisations(rigid):
    case, ctx, op, lin, rom = rigid
    st = _design(case)
    cs = CoupledSystem(st, lin, op)
    idx = cs.structural_modes().indices
    an = rotor_speed_sensitivity(cs).derivatives[idx, 0]
    h = 1e-4
    lam0 = np.asarray(cs.eigenvalues)

    def lam(om):
        o = case.operating_point(om)
        return _matched(lam0, np.asarray(CoupledSystem(st, ctx.model.linearize(o), o).eigenvalues))

    fd = (lam(OMEGA * (1 + h)) - lam(OMEGA * (1 - h))) / (2 * h * OMEGA)
    # observed 1.8e-9 relative (central difference, step 1e-4 of the speed)
    assert np.max(np.abs(fd[idx] - an) / np.abs(an)) < 8e-9
    # the ROM path (identified once, scaled): limited by the ROM's accuracy; observed 1.8e-5
    by_rom = rotor_speed_sensitivity(CoupledSystem(st, rom, op))
    rows = [int(np.argmin(np.abs(by_rom.eigenvalues - x))) for x in lam0[idx]]
    assert np.max(np.abs(by_rom.derivatives[rows, 0] - an) / np.abs(an)) < 6e-5


def test_speed_sensitivity_difference_method_and_its_error(rigid):
    case, ctx, op, lin, rom = rigid
    st = _design(case)
    sim = speed_sensitivity(case, OMEGA, hub="exact", method="similarity", structure=st, context=ctx)
    dif = speed_sensitivity(case, OMEGA, hub="exact", method="difference", structure=st, context=ctx)
    assert sim.method == "analytic" and sim.error is None and dif.method == "difference"
    idx = CoupledSystem(st, lin, op).structural_modes().indices
    gap = np.abs(dif.derivatives[idx, 0] - sim.derivatives[idx, 0])
    # the stated error bounds the plain central difference; the returned (extrapolated) value
    # is closer: observed gap 1.8e-9 relative against a stated bound of 4e-6..2e-5
    assert np.all(gap <= dif.error[idx, 0])
    assert np.max(gap / np.abs(sim.derivatives[idx, 0])) < 8e-9
    with pytest.raises(ValueError, match="similarity"):
        speed_sensitivity(reference.case("flap"), OMEGA, method="similarity")


def test_hub_family_refuses_similarity_where_it_fails():
    flap = reference.case("flap")
    with pytest.raises(ValueError, match="similarity does not hold"):
        hub_family(flap, "exact", similarity=True, reference_speed=OMEGA)
    with pytest.raises(ValueError, match="reference_speed"):
        hub_family(reference.case("rigid"), "exact")


def test_bad_parameters_are_refused(rigid):
    case, ctx, op, lin, rom = rigid
    cs = CoupledSystem(_design(case), lin, op)
    with pytest.raises(ValueError, match="valid names are"):
        eigenvalue_sensitivity(cs, ["stiffness_roll"])
    with pytest.raises(ValueError, match="anisotropic"):
        eigenvalue_sensitivity(cs, ["frequency_hz"])  # the isotropic frequency of an anisotropic pylon
    with pytest.raises(ValueError, match="at least one"):
        eigenvalue_sensitivity(cs, [])
    with pytest.raises(TypeError, match="CoupledSystem"):
        eigenvalue_sensitivity(lin, ["stiffness_pitch"])


def test_sensitivity_results_are_read_only(rigid):
    case, ctx, op, lin, rom = rigid
    sens = eigenvalue_sensitivity(CoupledSystem(_design(case), lin, op), ["stiffness_pitch"])
    for arr in (sens.derivatives, sens.eigenvalues, sens.condition, sens.damping_ratio_derivatives):
        with pytest.raises(ValueError):
            arr.flat[0] = 0.0
