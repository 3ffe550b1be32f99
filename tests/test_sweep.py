"""Rotor-speed sweeps and flutter points across methods (issue: coupled whirl-flutter solution)."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import whirlrom
from whirlrom import reference as ref
from whirlrom.coupling import CoupledSystem
from whirlrom.coupling.nonlinear import CoupledPropellerModel
from whirlrom.identification.houbolt_reed import houbolt_reed
from whirlrom.model import PropellerModel
from whirlrom.modes import Modes
from whirlrom.solvers.floquet import floquet_analysis
from whirlrom.structure.rigid_rotor import with_rigid_rotor
from whirlrom.studies.sweep import (
    METHODS,
    SweepContext,
    flutter_sweep,
    get_method,
    register_method,
    registered_methods,
    solve_point,
    unregister_method,
)
from whirlrom.warnings import WhirlromWarning


def test_reference_case_is_a_plain_value():
    case = ref.case("flap")
    assert pickle.loads(pickle.dumps(case)) == case
    op = case.operating_point(ref.ROTOR_SPEED)
    assert op.airspeed == pytest.approx(ref.AIRSPEED, rel=1e-14, abs=0)
    assert case.rotor_speeds[0] > 0 and case.rotor_speeds[-1] == pytest.approx(1.2 * ref.ROTOR_SPEED)
    assert case.dofs_to_identify == "in-plane"
    with pytest.raises(ValueError, match="rotor_speeds"):
        case.replace(rotor_speeds=(10.0, 5.0))
    with pytest.raises(ValueError, match=r"registered sweep methods \('rom', 'pk'.*'k-method'"):
        flutter_sweep(case, "k-method")


@pytest.mark.parametrize("method", ["exact", "houbolt_reed"])
def test_no_aerodynamics_whirl_frequencies_equal_gyroscopic_closed_form(method):
    """density 0: w = +/- J Omega / (2 I) + sqrt((J Omega / (2 I))^2 + K / I)
    (``docs/verification.md#the-ladder``, rung 6)."""
    case = ref.case("rigid", density=0.0)
    speeds = np.linspace(0.05, 1.2, 9) * ref.ROTOR_SPEED
    res = flutter_sweep(case, method, rotor_speeds=speeds)
    I, J, K = ref.PYLON_INERTIA, ref.POLAR_INERTIA, ref.PYLON_STIFFNESS
    a = J * speeds / (2 * I)
    forward = a + np.sqrt(a**2 + K / I)
    backward = -a + np.sqrt(a**2 + K / I)
    w_bw = 2 * math.pi * res.frequency_hz[:, res.mode("backward whirl")]
    w_fw = 2 * math.pi * res.frequency_hz[:, res.mode("forward whirl")]
    # round-off of the eigen-solution: observed 3.1e-15 (exact) and 2.9e-15; 3e-14 = 10x
    np.testing.assert_allclose(w_bw, backward, rtol=3e-14)
    np.testing.assert_allclose(w_fw, forward, rtol=3e-14)
    # observed 4.6e-15; 5e-14 = 11x
    assert np.allclose(res.damping_ratio, 0.0, rtol=0, atol=5e-14)
    assert res.flutter_points == ()


def test_exact_and_floquet_flutter_points_agree_rigid_wagner():
    case = ref.case("rigid", n_speeds=8)
    ctx = SweepContext(case)
    exact = flutter_sweep(case, "exact", context=ctx)
    floq = flutter_sweep(case, "floquet", context=ctx)
    pe, pf = exact.onset, floq.onset
    assert pe is not None and pf is not None
    assert pe.mode == pf.mode == "backward whirl"
    # Both are root-found to rtol 1e-8 (the default of the exact methods), which bounds their
    # difference by 2e-8 (the acceptance limit 0.1 % is the ceiling). Observed 5.9e-16 and
    # 1.2e-14 only because both root finds take the same iterates; the sharp comparison is the
    # eigenvalue at the same speed below.
    assert pf.rotor_speed == pytest.approx(pe.rotor_speed, rel=2e-8, abs=0)
    assert pf.frequency_hz == pytest.approx(pe.frequency_hz, rel=2e-8, abs=0)
    assert pe.airspeed == pytest.approx(ref.ADVANCE_RATIO * pe.rotor_speed * ref.TIP_RADIUS, rel=1e-14, abs=0)
    # the flutter point is a zero of the exact damping (not read off the grid): observed
    # 1.9e-11; the root-finding tolerance (1e-8 Omega, d zeta / d Omega ~ 3e-4 s) bounds it
    # by 3e-10, so 1e-9
    op = case.operating_point(pe.rotor_speed)
    cs = CoupledSystem(case.structure, ctx.model.linearize(op), op)
    assert abs(cs.critical_mode().damping_ratio[0]) < 1e-9
    # and Floquet's backward-whirl exponent at that speed is the exact eigenvalue: observed
    # 2.3e-15 relative; 2e-14 = 9x
    fl = floquet_analysis(CoupledPropellerModel(case.structure, ctx.model), op)
    lam_f = fl.eigenvalues[list(fl.labels).index("backward whirl")]
    lam_e = cs.critical_mode().eigenvalues[0]
    assert abs(lam_f - lam_e) < 2e-14 * abs(lam_e), (lam_f, lam_e)


def test_houbolt_reed_flutter_equals_quasi_steady_model():
    """Quasi-steady aerodynamics: flutter from the Houbolt-Reed derivatives (theodorsen=False)
    equals flutter of the quasi-steady CasADi model coupled exactly."""
    case = ref.case("rigid", aero="quasi-steady", n_speeds=8)
    ctx = SweepContext(case)
    exact = flutter_sweep(case, "exact", context=ctx).onset
    hr = flutter_sweep(case, "houbolt_reed", context=ctx, options={"theodorsen": False}).onset
    assert exact.mode == hr.mode == "backward whirl"
    # both root-found to rtol 1e-8: 2e-8 bounds the difference (observed 1.8e-14 and 1.6e-15,
    # the same iterates); the eigenvalues at one speed are the sharp comparison
    assert hr.rotor_speed == pytest.approx(exact.rotor_speed, rel=2e-8, abs=0)
    assert hr.frequency_hz == pytest.approx(exact.frequency_hz, rel=2e-8, abs=0)
    op = case.operating_point(exact.rotor_speed)
    lam = [
        CoupledSystem(case.structure, hub, op).structural_modes().by_label("backward whirl").eigenvalues[0]
        for hub in (houbolt_reed(case.propeller, op, theodorsen=False), ctx.model.linearize(op))
    ]
    # closed form vs symbolic Jacobians: observed 6.4e-16 relative; 1e-14 = 16x (round-off)
    assert abs(lam[0] - lam[1]) < 1e-14 * abs(lam[1]), lam


def test_rigid_blades_with_mass_equal_massless_blades_on_structure_with_their_inertia():
    """Rung 5.6: the rigid-mass propeller model on the reduced pylon has the same coupled
    eigenvalues as massless blades on the pylon that carries the blades' inertia (translation
    on the pivot arm, diametral J/2 and the polar J's gyroscopic coupling)."""
    prop_mass = ref.propeller("rigid-mass")
    reduced = ref.pylon("rigid-mass")
    full = with_rigid_rotor(reduced, prop_mass)
    assert full.inertia_pitch == pytest.approx(ref.PYLON_INERTIA, rel=1e-12, abs=0)
    assert full.polar_inertia == pytest.approx(1.98, rel=1e-12, abs=0)
    for om in (50.0, 150.0):
        op = ref.operating_point(om)
        e1 = CoupledSystem(reduced, PropellerModel(prop_mass, "wagner").linearize(op), op).eigenvalues
        e2 = CoupledSystem(
            full, PropellerModel(ref.propeller("rigid"), "wagner").linearize(op), op
        ).eigenvalues
        e1 = np.sort_complex(e1)
        matched = np.array([e2[np.argmin(np.abs(e2 - x))] for x in e1])
        # round-off of two 52-state eigenproblems: observed 7.7e-15; 1e-13 = 13x
        assert np.max(np.abs(matched - e1) / np.abs(e1)) < 1e-13


def test_general_modal_route_of_rigid_rotor_equals_pylon_route():
    pylon = ref.pylon("rigid-mass")
    prop = ref.propeller("rigid-mass")
    a = with_rigid_rotor(pylon, prop)
    b = with_rigid_rotor(pylon.to_modal(), prop)
    for om in (0.0, 100.0):
        np.testing.assert_allclose(b.D(om), a.D(om), rtol=1e-14, atol=1e-12)
    np.testing.assert_allclose(b.M, a.M, rtol=1e-14)


def test_failing_point_is_reported_and_sweep_kept(monkeypatch):
    case = ref.case("rigid", n_speeds=6)
    ctx = SweepContext(case)
    bad = case.rotor_speeds[2]
    original = ctx.model.linearize

    def flaky(op, *args, **kwargs):
        if op.rotor_speed == bad:
            raise FloatingPointError("injected failure")
        return original(op, *args, **kwargs)

    monkeypatch.setattr(ctx.model, "linearize", flaky)
    with pytest.warns(WhirlromWarning, match="failed"):
        res = flutter_sweep(case, "exact", context=ctx, find_flutter=False)
    assert [f[0] for f in res.failures] == [bad]
    assert "injected failure" in res.failures[0][1]
    assert np.all(np.isnan(res.eigenvalues[2]))
    others = np.delete(res.eigenvalues, 2, axis=0)
    assert np.all(np.isfinite(others))


def test_registry_lists_the_built_in_methods_with_their_properties():
    assert registered_methods()[: len(METHODS)] == METHODS
    spectra = {m for m in METHODS if get_method(m).uses_spectra}
    assert spectra == {"rom", "pk", "g", "cfrf"}
    assert {m: get_method(m).flutter_rtol for m in METHODS} == {
        "rom": 1e-6, "pk": 1e-6, "g": 1e-6, "cfrf": 1e-6, "exact": 1e-8, "floquet": 1e-8,
        "houbolt_reed": 1e-8}
    with pytest.raises(ValueError, match="registered already"):
        register_method("exact", get_method("exact").solve)
    with pytest.raises(TypeError, match="callable"):
        register_method("broken", 3.0)
    with pytest.raises(ValueError, match="built-in"):
        unregister_method("pk")


def test_user_method_reusing_exact_gives_the_exact_flutter_point():
    """A user method registered by name: the exact path restricted to the structural modes
    (so it tracks fewer modes) finds the same flutter point as 'exact', by the same root find."""
    calls = []

    def structural_exact(ctx, rotor_speed, options):
        calls.append(rotor_speed)
        return get_method("exact").solve(ctx, rotor_speed, options).structural()

    register_method("exact-structural", structural_exact, description="test method")
    try:
        assert "exact-structural" in registered_methods()
        case = ref.case("rigid", n_speeds=6)
        ctx = SweepContext(case)
        mine = flutter_sweep(case, "exact-structural", context=ctx)
        exact = flutter_sweep(case, "exact", context=ctx)
        assert mine.method == "exact-structural" and set(mine.labels) == {"backward whirl", "forward whirl"}
        assert len(calls) > len(case.rotor_speeds)  # the grid, then the root find
        assert mine.onset.rotor_speed == exact.onset.rotor_speed
        assert mine.onset.frequency_hz == exact.onset.frequency_hz
        assert ctx.timings["exact-structural"] > 0
        register_method("not-modes", lambda ctx, om, opts: (1.0,))
        with pytest.raises(TypeError, match="expected whirlrom.modes.Modes"):
            solve_point(ctx, "not-modes", 100.0)
    finally:
        for name in ("exact-structural", "not-modes"):
            if name in registered_methods():
                unregister_method(name)
    assert "exact-structural" not in registered_methods()


def test_solve_point_returns_the_oscillatory_modes():
    case = ref.case("flap")
    ctx = SweepContext(case)
    ms = solve_point(ctx, "exact", 120.0)
    assert isinstance(ms, Modes) and np.all(ms.eigenvalues.imag > 0)
    # the flap names come from the linearised propeller's mode namer, not from the sweep
    assert {"regressive flap", "progressive flap", "collective flap"} <= set(ms.labels)


def test_top_level_names():
    for name in ("Pylon2DOF", "ModalStructure", "CoupledSystem", "flutter_sweep", "Modes",
                 "HubStateSpace", "register_method"):
        assert hasattr(whirlrom, name)
    assert hasattr(ref, "case")


# --------------------------------------------------------------------- identification-based methods
# pk, g and cfrf are root-found to rtol 1e-9 here (default 1e-6) so that the comparison sees the
# methods' error on the identified spectra (~4e-8 on the flutter speed) rather than the root
# finder's tolerance
_TIGHT_ROOT = {"pk": 1e-9, "g": 1e-9, "cfrf": 1e-9}


@pytest.fixture(scope="module")
def rigid_sweeps():
    """All methods on one shared context (the identified spectra at the grid speeds are reused
    across methods); the flutter points of pk, g and cfrf are root finds of their own
    (reuse_identified=False), not narrowed with the speeds other methods identified, and
    converged to rtol 1e-9."""
    case = ref.case("rigid", n_speeds=6)
    ctx = SweepContext(case)
    out = {m: flutter_sweep(case, m, context=ctx) for m in ("exact", "floquet", "rom")}
    out.update({m: flutter_sweep(case, m, context=ctx, reuse_identified=False, flutter_rtol=rtol)
                for m, rtol in _TIGHT_ROOT.items()})
    return out


@pytest.mark.slow
def test_rigid_wagner_flutter_points_agree_across_methods(rigid_sweeps):
    """rom, floquet, pk, g and cfrf against the exact coupled linearisation on the flutter
    rotor speed and frequency; the unstable mode is the backward whirl. The acceptance limits
    (0.1 % for rom and floquet, 1 % for pk and g) are ceilings; the tolerances are a few times
    what each method shows."""
    ref_pt = rigid_sweeps["exact"].onset
    assert ref_pt.mode == "backward whirl"
    tolerances = {
        # (rotor speed, frequency). floquet: both root finds (rtol 1e-8) start from the same grid
        # and take the same iterates, so their difference is the eigenvalue difference at the
        # flutter point (3.8e-15) over the damping slope Omega d zeta / d Omega = 0.025, at most
        # 1.5e-13: observed 5.9e-14 and 1.2e-14
        "floquet": (3e-13, 5e-14),
        # the ROM's fit error (1.8e-5 on the spectra): observed 3.2e-5 and 5.3e-6
        "rom": (1e-4, 2e-5),
        # the identified spectra (error 1e-6), root finds of their own to rtol 1e-9: observed
        # pk 4.6e-8, 9.8e-9; g 4.4e-8, 9.4e-9; cfrf 4.1e-8, 8.8e-9
        "pk": (2e-7, 4e-8),
        "g": (2e-7, 4e-8),
        "cfrf": (2e-7, 4e-8),
    }
    for method, (tol_speed, tol_freq) in tolerances.items():
        p = rigid_sweeps[method].onset
        assert p is not None, method
        assert p.mode == "backward whirl", method
        assert p.rotor_speed == pytest.approx(ref_pt.rotor_speed, rel=tol_speed), method
        assert p.frequency_hz == pytest.approx(ref_pt.frequency_hz, rel=tol_freq), method
    # independent root finds: the three frequency-domain methods do not share iterates
    speeds = {rigid_sweeps[m].onset.rotor_speed for m in ("pk", "g", "cfrf")}
    assert len(speeds) == 3


def _structure_with_axial_dof():
    """Pitch/yaw pylon plus an axial hub DOF (8 Hz, 200 kg): couples the collective flap."""
    pylon = ref.pylon("flap")
    M = np.diag([pylon.inertia_pitch, pylon.inertia_yaw, 200.0])
    K = np.diag([pylon.stiffness_pitch, pylon.stiffness_yaw, 200.0 * (2 * math.pi * 8.0) ** 2])
    Phi = np.zeros((6, 3))
    Phi[:, :2] = pylon.Phi
    Phi[0, 2] = 1.0
    return whirlrom.ModalStructure(M, np.zeros((3, 3)), K, Phi, dofs=("theta", "psi", "x"))


@pytest.mark.slow
@pytest.mark.parametrize("axial", [False, True])
def test_flap_modes_found_by_cfrf_and_rom(axial):
    """Flap blades: cfrf and rom find both cyclic flap modes at the frequencies of the exact
    coupled linearisation (the 1 % acceptance limit is the ceiling; the tolerances are a few
    times what each method shows); the collective flap mode appears only when the structure
    moves the hub axially (it is reactionless for pitch and yaw)."""
    from whirlrom.studies.sweep import solve_point

    case = ref.case("flap")
    if axial:
        case = case.replace(structure=_structure_with_axial_dof())
        assert case.dofs_to_identify == "all"
    ctx = SweepContext(case)
    om = 120.0
    exact = solve_point(ctx, "exact", om)
    freqs = dict(zip(exact.labels, exact.frequency_hz, strict=False))
    assert {"regressive flap", "progressive flap", "collective flap"} <= set(freqs)
    # observed on the cyclic flap modes: cfrf (pole fit of the coupled FRF) up to 3.4e-5
    # (progressive flap, axial structure), rom up to 1.6e-6 (regressive flap; the parametric
    # model's five nodes: with six it was 1.7e-7)
    tolerance = {"cfrf": 1e-4, "rom": 5e-6}
    # collective flap (axial structure): observed 1.8e-5 (cfrf) and 8.0e-8 (rom); cfrf's pole fit
    # run on the exact spectra is itself 2.5e-5 off, so 1e-4 (4x the method's own error) as for
    # the cyclic modes
    tolerance_collective = {"cfrf": 1e-4, "rom": 4e-7}
    for method in ("cfrf", "rom"):
        got = solve_point(ctx, method, om)
        found = dict(zip(got.labels, got.frequency_hz, strict=False))
        for mode in ("regressive flap", "progressive flap"):
            assert mode in found, (method, got.labels)
            assert found[mode] == pytest.approx(freqs[mode], rel=tolerance[method], abs=0), (method, mode)
        if axial:
            assert "collective flap" in found, (method, got.labels)
            assert found["collective flap"] == pytest.approx(
                freqs["collective flap"], rel=tolerance_collective[method], abs=0
            ), method
        else:
            assert "collective flap" not in found, (method, got.labels)
