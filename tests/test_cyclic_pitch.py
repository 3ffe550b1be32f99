"""Cyclic blade pitch inputs ``pitch_1c``, ``pitch_1s``: the exact linearisation against
independent paths.

- hand-derived strip theory (``docs/cyclic_pitch.md#closed-form-derivatives``): quasi-steady
  and Wagner (R. T. Jones's lift deficiency at the blade-frame frequencies ``omega +- Omega``);
- the nonlinear simulation with a small harmonic cyclic pitch and with a smooth cyclic step;
- the axial symmetry (the 90-degree rotation takes ``pitch_1c`` to ``pitch_1s``);
- pulse identification of the pitch columns (direct and mirrored) against the exact ones;
- the coupled system passes the pitch inputs through, with every number of the free problem
  unchanged.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from whirlrom import reference as ref
from whirlrom.coupling import CoupledSystem
from whirlrom.identification import identify, mirror_column
from whirlrom.labels import HUB_DOFS, HUB_LOADS, PITCH_INPUTS, ROTATION_90, entry_scales
from whirlrom.model import PropellerModel

OMEGA_TEST = np.array([0.0, 3.7, 25.0, 144.5, 400.0])  # rad/s, includes 0 and the 1/rev frequency
IC, IS = 6, 7  # columns of pitch_1c, pitch_1s in a cyclic-pitch linearisation


def hand_derived_pitch(prop, op, omega, lift_deficiency=None) -> np.ndarray:
    """Hub loads per unit cyclic pitch of rigid massless blades at windmilling, (n, 6, 2).

    Strip theory (``docs/cyclic_pitch.md``): with the hub at rest the relative velocity of a strip
    at radius r is unperturbed (u_n = V, u_t = Omega r, alpha_0 = 0 at windmilling), so the
    angle of attack changes by the pitch itself, ``d alpha_k = c1 cos a_k + c2 sin a_k``, and only
    the lift magnitude changes: ``df = kappa d alpha (Omega r e_x - V e_t)``,
    ``kappa = 1/2 rho W0 c a dr``, ``dM = r e_r x df``. Summing over N >= 3 blades:

        Fy = (N/2) kappa V A_s,         Fz = -(N/2) kappa V A_c,
        My = (N/2) kappa Omega r^2 A_s,  Mz = -(N/2) kappa Omega r^2 A_c,    Fx = Mx = 0,

    with ``(A_c, A_s) = (c1, c2)`` quasi-steadily. With a lift deficiency ``C(k)`` the blade sees
    the pattern as ``exp(+i a)`` and ``exp(-i a)`` components at ``omega + Omega`` and
    ``omega - Omega``: ``A_c = (P + M) / 2``, ``A_s = i (P - M) / 2`` with
    ``P = C(k+) (c1 - i c2)``, ``M = C(k-) (c1 + i c2)``, ``k+- = (omega +- Omega) c / (2 W0)``.
    """
    V, Om, rho = op.airspeed, op.rotor_speed, op.density
    N = prop.n_blades
    w = np.asarray(omega, float)
    H = np.zeros((w.size, 6, 2), complex)
    for r, c in zip(prop.strip_radii, prop.chords, strict=True):
        W0 = math.hypot(V, Om * r)
        kappa = 0.5 * rho * W0 * c * prop.lift_slope * prop.strip_width
        if lift_deficiency is None:
            Cp = Cm = np.ones(w.size, complex)
        else:
            Cp, Cm = (lift_deficiency(f * c / (2 * W0)) for f in (w + Om, w - Om))
        for col, (c1, c2) in enumerate(((1.0, 0.0), (0.0, 1.0))):
            P, M = Cp * (c1 - 1j * c2), Cm * (c1 + 1j * c2)
            Ac, As = (P + M) / 2, 1j * (P - M) / 2
            H[:, 1, col] += (N / 2) * kappa * V * As
            H[:, 2, col] += -(N / 2) * kappa * V * Ac
            H[:, 4, col] += (N / 2) * kappa * Om * r**2 * As
            H[:, 5, col] += -(N / 2) * kappa * Om * r**2 * Ac
    return H


def jones_lift_deficiency(k):
    """R. T. Jones's approximation of Wagner's function as printed in NACA Report 681 (1940),
    phi(tau) = 1 - 0.165 exp(-0.0455 tau) - 0.335 exp(-0.3 tau), as a function of the reduced
    frequency k (any sign)."""
    ik = 1j * np.asarray(k, float)
    return 1.0 - 0.165 * ik / (ik + 0.0455) - 0.335 * ik / (ik + 0.3)


@pytest.fixture(scope="module")
def wagner_rigid():
    return PropellerModel(ref.propeller("rigid"), "wagner")


def _relative_error(H, Hh):
    """Worst entry error over the entry's own peak (entries that vanish: over the column peak)."""
    scale = np.max(np.abs(Hh))
    worst = 0.0
    for i in range(H.shape[1]):
        for j in range(H.shape[2]):
            mag = np.max(np.abs(Hh[:, i, j]))
            err = np.max(np.abs(H[:, i, j] - Hh[:, i, j]))
            worst = max(worst, err / (mag if mag > 1e-6 * scale else scale))
    return worst


@pytest.mark.parametrize("rotor_speed", [None, 80.0])
def test_quasi_steady_pitch_derivatives_equal_hand_derivation(rotor_speed):
    model = PropellerModel(ref.propeller("rigid"), "quasi-steady")
    op = ref.operating_point(rotor_speed)
    lin = model.linearize(op, cyclic_pitch=True)
    assert lin.inputs == HUB_DOFS + PITCH_INPUTS
    H = lin.transfer(OMEGA_TEST)[:, :, IC:]
    Hh = hand_derived_pitch(model.propeller, op, OMEGA_TEST)
    # observed 4.4e-16 (nominal), 4.8e-16 (80 rad/s): round-off of the sums over 24 strips
    assert _relative_error(H, Hh) < 3e-15
    # the pitch enters the angle of attack only: no pitch-rate or pitch-acceleration terms
    assert not np.any(lin.B[1:, :, IC:]) and not np.any(lin.D[1:, :, IC:])


@pytest.mark.parametrize("rotor_speed", [None, 80.0])
def test_wagner_pitch_derivatives_equal_hand_derivation_with_jones_lift_deficiency(wagner_rigid, rotor_speed):
    """The Wagner lag acts on the pitch as the blade sees it, at omega +- Omega: at omega = 0 the
    cyclic pitch is a 1/rev input to every blade and already lags (cross-coupling Fy/pitch_1c)."""
    op = ref.operating_point(rotor_speed)
    lin = wagner_rigid.linearize(op, cyclic_pitch=True)
    H = lin.transfer(OMEGA_TEST)[:, :, IC:]
    Hh = hand_derived_pitch(wagner_rigid.propeller, op, OMEGA_TEST, lift_deficiency=jones_lift_deficiency)
    # observed 2.0e-15 (nominal) and 1.7e-15 (80 rad/s): round-off of the strip sums and the solve
    assert _relative_error(H, Hh) < 1e-14
    assert not np.any(lin.B[1:, :, IC:]) and not np.any(lin.D[1:, :, IC:])
    # the lag matters: the quasi-steady derivation is off by 42 % (nominal), 53 % (80 rad/s)
    Hq = hand_derived_pitch(wagner_rigid.propeller, op, OMEGA_TEST)
    assert np.max(np.abs(Hq - Hh)) > 0.1 * np.max(np.abs(Hh))
    assert abs(H[0, HUB_LOADS.index("Fy"), 0]) > 0.1 * abs(H[0, HUB_LOADS.index("Fy"), 1])


@pytest.mark.parametrize("blade", ["rigid", "flap"])
def test_hub_columns_unchanged_by_the_pitch_inputs(blade):
    """Asking for the pitch inputs adds two columns and changes no matrix entry (bitwise); the
    frequency response of the hub columns differs by round-off only (the batched solves see
    eight right-hand sides instead of six)."""
    model = PropellerModel(ref.propeller(blade, incidence_deg=5.0), "wagner")
    op = ref.operating_point()
    lin, lin_c = model.linearize(op), model.linearize(op, cyclic_pitch=True)
    assert lin.inputs == HUB_DOFS and lin_c.inputs == HUB_DOFS + PITCH_INPUTS
    assert np.array_equal(lin.A, lin_c.A) and np.array_equal(lin.C, lin_c.C)
    assert np.array_equal(lin.B, lin_c.B[:, :, :6]) and np.array_equal(lin.D, lin_c.D[:, :, :6])
    H, H_c = lin.transfer(OMEGA_TEST), lin_c.transfer(OMEGA_TEST)[:, :, :6]
    # observed 6e-17 (rigid), 2.3e-16 (flap) of the largest entry
    assert np.max(np.abs(H - H_c)) < 2e-15 * np.max(np.abs(H))


@pytest.mark.parametrize("blade", ["rigid", "flap"])
def test_pitch_columns_obey_the_90_degree_rotation(blade):
    """pitch_1c -> pitch_1s under the +90 deg rotation: H[:, :, pitch_1s] = R_F H[:, :, pitch_1c]
    (and the exact columns vanish in Fx, Mx, the collective loads)."""
    model = PropellerModel(ref.propeller(blade, incidence_deg=5.0), "wagner")
    H = model.linearize(ref.operating_point(), cyclic_pitch=True).transfer(OMEGA_TEST)
    assert ROTATION_90["pitch_1c"] == ("pitch_1s", 1) and ROTATION_90["pitch_1s"] == ("pitch_1c", -1)
    image, mirrored = mirror_column(H[:, :, IC], "pitch_1c")
    assert image == "pitch_1s"
    scale = np.max(np.abs(H[:, :, IS]))
    # observed 6.7e-16 (rigid), 1.1e-14 (flap) of the column peak: round-off
    assert np.max(np.abs(mirrored - H[:, :, IS])) < 5e-14 * scale
    # pitch_1s -> -pitch_1c: H[:, :, pitch_1c] = -R_F H[:, :, pitch_1s], the sign applied by mirror_column
    image, back = mirror_column(H[:, :, IS], "pitch_1s")
    assert image == "pitch_1c" and np.max(np.abs(back - H[:, :, IC])) < 5e-14 * scale
    # observed 1.6e-16 (rigid), 7.9e-15 (flap)
    assert np.max(np.abs(H[:, [0, 3], IC:])) < 5e-14 * scale


def _harmonic_amplitude(t, y, w):
    """Complex amplitude of e^{i w t} by projection over whole periods (uniform grid)."""
    return 2 * np.mean(y * np.exp(-1j * w * t)[:, None], axis=0)


@pytest.mark.parametrize("blade, columns", [
    ("rigid", (0, 1)),
    pytest.param("flap", (0,), marks=pytest.mark.slow),  # pitch_1s follows by the symmetry test
])
def test_harmonic_cyclic_pitch_simulation_reproduces_the_linear_columns(blade, columns):
    """Nonlinear simulation with a small harmonic cyclic pitch (5 deg incidence, so the trim
    carries thrust; flap blades add blade dynamics) reproduces the exact columns after the
    transient. A pitch-rate term missing from the linearisation would grow with frequency: the
    two frequencies, 4 and 31 Hz, bracket the whirl band and the 1/rev."""
    model = PropellerModel(ref.propeller(blade, incidence_deg=5.0), "wagner")
    op = ref.operating_point()
    lin = model.linearize(op, cyclic_pitch=True)
    amp = 1e-5
    worst = 0.0
    for f_hz, n_per in ((4.0, 4), (31.0, 31)):
        w = 2 * math.pi * f_hz
        t = np.linspace(0.0, 1.0 + n_per / f_hz, 4001)
        for col in columns:
            def pitch(ts, col=col, w=w):
                c = [0.0, 0.0]
                c[col] = amp * ca.sin(w * ts)
                return c
            res = model.simulate(op, None, t, pitch=pitch, atol=1e-9 * amp)
            assert np.max(np.abs(res.pitch[:, col] - amp * np.sin(w * t))) < 1e-15
            sel = t >= 1.0  # the slowest decay (flap, Wagner lag) is ~13 1/s
            coef = _harmonic_amplitude(t[sel][:-1], res.perturbation_loads[sel][:-1], w)
            H_sim = coef / (-1j * amp)
            H_lin = lin.transfer([w])[0][:, 6 + col]
            worst = max(worst, float(np.max(np.abs(H_sim - H_lin)) / np.max(np.abs(H_lin))))
    # observed 5.8e-9 (rigid), 4.4e-8 (flap): the O(amp) kinematic nonlinearity and the
    # integrator tolerance; a missing pitch-rate term would show at 31 Hz
    assert worst < 2e-7, worst


def test_cyclic_step_simulation_follows_the_linear_step_response(wagner_rigid):
    """A small smooth cyclic step (erf ramp of 20 ms) in the nonlinear model against the linear
    model's response to the same input, integrated independently (scipy, exact input)."""
    from scipy.integrate import solve_ivp
    from scipy.special import erf

    op = ref.operating_point()
    lin = wagner_rigid.linearize(op, cyclic_pitch=True).select(inputs=PITCH_INPUTS)
    amp, t0, tau = 1e-5, 0.05, 0.02
    t = np.linspace(0.0, 0.6, 601)
    res = wagner_rigid.simulate(op, None, t, atol=1e-9 * amp,
                                pitch=lambda ts: [0.0, amp * 0.5 * (1 + ca.erf((ts - t0) / tau))])

    def u(tt):
        return np.array([0.0, amp * 0.5 * (1 + erf((tt - t0) / tau))])

    A, B0, C, D0 = np.asarray(lin.A), np.asarray(lin.B[0]), np.asarray(lin.C), np.asarray(lin.D[0])
    sol = solve_ivp(lambda tt, x: A @ x + B0 @ u(tt), (0.0, t[-1]), np.zeros(A.shape[0]), t_eval=t,
                    rtol=1e-10, atol=1e-12 * amp, method="LSODA")
    y_lin = (C @ sol.y).T + np.array([D0 @ u(tt) for tt in t])
    y_sim = res.perturbation_loads
    err = np.max(np.abs(y_sim - y_lin)) / np.max(np.abs(y_lin))
    # observed 2.8e-8: second order in the amplitude plus the two integrators' tolerances
    assert err < 1e-7, err
    # the step settles to the zero-frequency gain (observed 4.6e-9 after 0.55 s)
    H0 = lin.transfer([0.0])[0][:, 1] * amp
    assert np.max(np.abs(y_sim[-1] - H0.real)) < 2e-8 * np.max(np.abs(H0))


@pytest.mark.parametrize("mirror", [True, False])
def test_pulse_identified_pitch_columns_match_the_exact_ones(wagner_rigid, mirror):
    """Pulse identification of the pitch columns (pitch_1s mirrored from pitch_1c or perturbed)
    against the exact linearisation, entry by entry over the 0-90 Hz band."""
    op = ref.operating_point()
    tm = identify(wagner_rigid, op, dofs="in-plane+pitch", mirror=mirror)
    assert tm.inputs == ("y", "z", "theta", "psi", "pitch_1c", "pitch_1s")
    assert ("pitch_1s" in tm.provenance["settings"]["perturbed"]) != mirror
    He = wagner_rigid.linearize(op, cyclic_pitch=True).select(inputs=tm.inputs).transfer(tm.omega)
    err = np.abs(tm.H - He).max(axis=0) / entry_scales(He, tm.inputs)
    # observed 9.8e-7 (pitch columns, mirrored and direct) and 1.3e-6 (hub column z, perturbed):
    # the symmetric pulse's identification error
    assert err[:, 4:].max() < 3e-6, err[:, 4:].max()
    assert err.max() < 4e-6


def test_harmonic_identification_of_a_pitch_column(wagner_rigid):
    """The stepped-sine method (static ramp at 0, sines at 25 and 150 rad/s) on pitch_1c."""
    from whirlrom.identification import Harmonic

    op = ref.operating_point()
    tm = identify(wagner_rigid, op, Harmonic(omega=[0.0, 25.0, 150.0]), dofs=("pitch_1c",), mirror=False)
    He = wagner_rigid.linearize(op, cyclic_pitch=True).select(inputs=("pitch_1c",)).transfer(tm.omega)
    err = np.abs(tm.H - He).max(axis=0) / entry_scales(He, ("pitch_1c",))
    # observed 1.4e-8: the sine projection after the settle time
    assert err.max() < 1e-7, err.max()


def test_simulate_checks_the_pitch_history(wagner_rigid):
    op = ref.operating_point()
    t = np.linspace(0.0, 0.01, 3)
    with pytest.raises(TypeError, match="pitch"):
        wagner_rigid.simulate(op, None, t, pitch=[0.0, 1e-4])
    with pytest.raises(ValueError, match="2 values"):
        wagner_rigid.simulate(op, None, t, pitch=lambda ts: [0.0, 0.0, 1e-4 * ts])
    with pytest.raises(TypeError, match="non-finite"):
        wagner_rigid.simulate(op, None, t, pitch=lambda ts: [math.sin(ts), 0.0])
    res = wagner_rigid.simulate(op, None, t)
    assert res.pitch.shape == (3, 2) and not np.any(res.pitch) and not res.pitch.flags.writeable
    with pytest.raises(TypeError, match="cyclic_pitch"):
        wagner_rigid.linearize(op, cyclic_pitch="yes")


def test_coupled_system_passes_the_pitch_through(wagner_rigid):
    """The pitch inputs are held at zero in the free problem (eigenvalues bitwise as without
    them) and become inputs of to_control() beside Q_theta, Q_psi; their columns are the pitch
    columns of H mapped to generalised forces, compared here at s = 0 with a direct solve."""
    op = ref.operating_point()
    pylon = ref.pylon("rigid")
    cs0 = CoupledSystem(pylon, wagner_rigid.linearize(op), op)
    lin = wagner_rigid.linearize(op, cyclic_pitch=True)
    cs = CoupledSystem(pylon, lin, op)
    assert np.array_equal(cs0.eigenvalues, cs.eigenvalues)
    assert cs.connection.passthrough_inputs == PITCH_INPUTS
    sys = cs.to_control()
    assert sys.input_labels == ["Q_theta", "Q_psi", "pitch_1c", "pitch_1s"]
    assert sys.output_labels[:2] == ["theta", "psi"]
    # static response: K q = Q_aero(q) + Phi^T H_pitch(0) u, an independent solve
    H0 = lin.transfer([0.0])[0]
    Phi = np.asarray(pylon.Phi)
    Kq = np.asarray(pylon.K) - Phi.T @ H0[:, :6].real @ Phi
    q_static = np.linalg.solve(Kq, Phi.T @ H0[:, 6:].real)
    G0 = np.asarray(sys.C[:2] @ np.linalg.solve(-sys.A, sys.B[:, 2:]))
    # observed 4e-15 relative: the two solves differ by round-off
    assert np.max(np.abs(G0 - q_static)) < 2e-14 * np.max(np.abs(q_static))


@pytest.fixture(scope="module")
def pitch_spectra(wagner_rigid):
    op = ref.operating_point()
    return identify(wagner_rigid, op, dofs="in-plane+pitch")


def test_fit_rom_keeps_the_pitch_columns_without_rate_terms(wagner_rigid, pitch_spectra, tmp_path):
    """The ROM of the identified spectra has the pitch inputs, exactly zero D1, D2 there, and
    matches the exact linearisation (hub and pitch columns); it survives a file round trip."""
    from whirlrom.rational import PropellerROM, fit_rom

    op = ref.operating_point()
    rom = fit_rom(pitch_spectra, tol=1e-5)
    assert rom.inputs == ("y", "z", "theta", "psi", "pitch_1c", "pitch_1s")
    assert not np.any(rom.D[1:, :, 4:]) and np.any(rom.D[1:, :, :4])
    He = wagner_rigid.linearize(op, cyclic_pitch=True).select(inputs=rom.inputs).transfer(pitch_spectra.omega)
    err = np.abs(rom.transfer(pitch_spectra.omega) - He).max(axis=0) / entry_scales(He, rom.inputs)
    # observed 1.7e-6 on the samples (fit) and 2.4e-6 against the exact spectra (fit plus the
    # identification error of ~1e-6)
    assert rom.error.max() < 1e-5 and err.max() < 1e-5, (rom.error.max(), err.max())
    rom.save(tmp_path / "rom.h5")
    back = PropellerROM.load(tmp_path / "rom.h5")
    assert back.inputs == rom.inputs and np.array_equal(back.D, rom.D)
    # the ROM couples like the exact model: pitch inputs pass through, and the free problem's
    # critical whirl eigenvalue agrees (observed 3.4e-7 relative)
    cs_rom = CoupledSystem(ref.pylon("rigid"), rom, op)
    cs_ex = CoupledSystem(ref.pylon("rigid"), wagner_rigid.linearize(op), op)
    assert cs_rom.to_control().input_labels == ["Q_theta", "Q_psi", "pitch_1c", "pitch_1s"]
    lam_r, lam_e = cs_rom.critical_mode().eigenvalues[0], cs_ex.critical_mode().eigenvalues[0]
    assert abs(lam_r - lam_e) < 2e-6 * abs(lam_e)


def test_fit_rom_refuses_pitch_columns_with_real_lag_fits(pitch_spectra):
    from whirlrom.rational import fit_rom

    with pytest.raises(ValueError, match="cyclic-pitch columns"):
        fit_rom(pitch_spectra, method="roger")
