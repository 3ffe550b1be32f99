"""Floquet analysis of the coupled periodic model against the exact multi-blade linearisation,
and the nonlinear coupled simulation against the eigenvalues (``docs/verification.md#the-ladder``,
rung 5)."""

from __future__ import annotations

import numpy as np
import pytest

from whirlrom import reference as ref
from whirlrom.coupling import CoupledSystem
from whirlrom.coupling.nonlinear import CoupledPropellerModel
from whirlrom.model import PropellerModel
from whirlrom.solvers import matrix_pencil
from whirlrom.solvers.floquet import floquet_analysis


def _closest(values, targets):
    values = np.asarray(values)
    return np.array([values[np.argmin(np.abs(values - t))] for t in targets])


@pytest.fixture(scope="module", params=["rigid", "flap"])
def coupled_case(request):
    blade = request.param
    pm = PropellerModel(ref.propeller(blade), "wagner")
    return blade, pm, ref.pylon(blade), CoupledPropellerModel(ref.pylon(blade), pm)


@pytest.mark.parametrize("rotor_speed", [70.0, 140.0])
def test_floquet_exponents_equal_exact_linearisation(coupled_case, rotor_speed):
    """Independent paths: Floquet exponents of the periodic blade-coordinate model (monodromy
    by integrating the sensitivities, frequency from the dominant harmonic) against the
    eigenvalues of the multi-blade (time-invariant) linearisation coupled algebraically."""
    blade, pm, pylon, coupled = coupled_case
    op = ref.operating_point(rotor_speed)
    fl = floquet_analysis(coupled, op)
    cs = CoupledSystem(pylon, pm.linearize(op), op)
    exact = cs.eigenvalues
    assert fl.method == "floquet" and fl.eigenvalues.size == exact.size
    match = _closest(exact, fl.eigenvalues)
    # every exponent maps to a distinct exact eigenvalue (one-to-one)
    assert len({complex(m) for m in match}) == exact.size
    rel = np.abs(fl.eigenvalues - match) / np.abs(match)
    # the integration tolerance (1e-12) sets the error: observed 1.3e-10 (rigid, 70 rad/s) to
    # 1.9e-9 (flap, 70 rad/s); 1e-8 = 5x (the acceptance limit 1e-6 is the ceiling)
    assert np.max(rel) < 1e-8
    freq_exact = np.abs(match.imag)
    oscillatory = freq_exact > 1e-6 * np.max(freq_exact)
    rel_f = np.abs(np.abs(fl.eigenvalues.imag) - freq_exact)[oscillatory] / freq_exact[oscillatory]
    # observed 4.6e-10 (rigid) to 6.1e-9 (flap, 70 rad/s); 3e-8 = 5x
    assert np.max(rel_f) < 3e-8
    # the equivalent system is time-invariant (N = 3): each Floquet mode is one harmonic
    # (observed 1 - share = 2.6e-12 rigid, 2.8e-9 flap; 1e-8 = 3.6x)
    assert np.min(fl.diagnostics["harmonic_share"]) > 1 - 1e-8
    # both paths name every mode alike (the flap names through the propeller's mode namer)
    idx = [int(np.argmin(np.abs(exact - lam))) for lam in fl.eigenvalues]
    assert list(fl.labels) == [cs.mode_labels[i] for i in idx]
    for lab in ("backward whirl", "forward whirl"):
        assert lab in fl.labels
    if blade == "flap":
        for lab in ("regressive flap", "progressive flap", "collective flap"):
            assert lab in fl.labels


@pytest.mark.slow
def test_variational_and_cvodes_sensitivities_agree():
    """The fast variational-equation monodromy against CasADi's CVODES forward sensitivities of
    the nonlinear integrator (quasi-steady flap blades keep the CVODES run short)."""
    pm = PropellerModel(ref.propeller("flap"), "quasi-steady")
    coupled = CoupledPropellerModel(ref.pylon("flap"), pm)
    op = ref.operating_point(100.0)
    a = floquet_analysis(coupled, op, n_samples=12)
    b = floquet_analysis(coupled, op, n_samples=12, method="cvodes", rtol=1e-11, atol=1e-13)
    mb = _closest(b.eigenvalues, a.eigenvalues)
    # both integrate to ~1e-11; observed 1.2e-10 (CVODES' sensitivity error control);
    # 1e-9 = 8x
    assert np.max(np.abs(a.eigenvalues - mb) / np.abs(mb)) < 1e-9


def test_floquet_rejects_rotor_at_rest():
    pm = PropellerModel(ref.propeller("rigid"), "quasi-steady")
    coupled = CoupledPropellerModel(ref.pylon("rigid"), pm)
    with pytest.raises(ValueError, match="rotor_speed"):
        floquet_analysis(coupled, ref.operating_point(100.0).replace(rotor_speed=0.0))


@pytest.mark.slow
@pytest.mark.parametrize("rotor_speed, stable", [(70.0, True), (130.0, False)])
def test_nonlinear_coupled_free_decay_damping(rotor_speed, stable):
    """Damping of the least-damped mode extracted (matrix pencil) from a nonlinear coupled
    simulation after a small pylon disturbance equals the exact eigenvalue's.

    The kinematic nonlinearity of a free decay puts its even-order part into other harmonics;
    the shift of the fundamental's eigenvalue is O(amp^2) ~ 1e-8, which is what both
    comparisons see."""
    pm = PropellerModel(ref.propeller("rigid"), "wagner")
    pylon = ref.pylon("rigid")
    op = ref.operating_point(rotor_speed)
    exact = CoupledSystem(pylon, pm.linearize(op), op)
    crit = exact.critical_mode()
    lam_ref = crit.eigenvalues[0]
    zeta_ref = crit.damping_ratio[0]
    assert (zeta_ref > 0) == stable
    coupled = CoupledPropellerModel(pylon, pm)
    dt = 1.0 / 200.0
    t = np.arange(0.0, 6.0, dt)
    amp = 1e-4  # rad: small, so that the eigenvalue shift of the nonlinearity is O(amp^2)
    sim = coupled.simulate(op, t, q0=[amp, 0.0], atol=1e-9 * amp)
    sel = t >= 0.5  # the aerodynamic lag modes (|Re| > 10 1/s) have decayed by then
    y = np.column_stack([sim.q[sel], sim.q_dot[sel] / 20.0])
    res = matrix_pencil(y, dt, order=8)
    j = int(np.argmin(np.abs(res.poles - lam_ref)))
    # observed |dlambda| / |lambda| 2.0e-10 (70 rad/s) and 1.1e-9 (130 rad/s); 5e-9 = 4.6x
    assert abs(res.poles[j] - lam_ref) < 5e-9 * abs(lam_ref)
    # observed 4.0e-8 and 4.1e-8 relative (zeta 0.0044 and -0.0156); 2e-7 = 5x
    assert res.damping_ratio[j] == pytest.approx(zeta_ref, rel=2e-7, abs=0)
