"""Propeller model: trim, linearisation and simulation against independent derivations.

Each test climbs one rung of ``docs/verification.md#the-ladder``: hand-derived strip theory, closed-form
inertia and flap frequencies, blade-element sums, physical invariants, and the nonlinear
simulation against the exact linear spectra.
"""

from __future__ import annotations

import math
import pickle

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import whirlrom
from whirlrom import reference as ref
from whirlrom.labels import HUB_DOFS, HUB_LOADS
from whirlrom.model import PropellerModel
from whirlrom.warnings import StabilityWarning

OMEGA_TEST = np.array([0.0, 3.7, 25.0, 144.5, 400.0])  # rad/s, includes 0 and above 1/rev
IY, IZ, ITH, IPS = (HUB_DOFS.index(d) for d in ("y", "z", "theta", "psi"))


def _idx(load, dof):
    return HUB_LOADS.index(load), HUB_DOFS.index(dof)


def hand_derived_quasi_steady(prop, op, omega, lift_deficiency=None):
    """Quasi-steady strip-theory derivatives of rigid massless blades at windmilling.

    Derived by hand (first order in the hub DOFs, small rotation vector rho = (phi, theta, psi)):
    per strip at radius r and azimuth a, steady u_n0 = V, u_t0 = Omega r, W0^2 = V^2 + (Omega r)^2,
    alpha0 = 0 (windmilling), so only the lift magnitude is perturbed:
        du_n = x' + r (theta' sin a - psi' cos a)
        du_t = -y' sin a + z' cos a + r phi' + V (theta cos a + psi sin a)
        dalpha = -(Omega r du_n - V du_t) / W0^2
        df = 1/2 rho c a_l dr W0 dalpha (Omega r e_x - V e_t),     dM = r e_r x df.
    Writing q = Omega r du_n - V du_t = q0 + q_s sin a + q_c cos a and summing over N >= 3
    blades (sum sin^2 = sum cos^2 = N/2, sum sin = sum cos = sum sin cos = 0), with
    k = 1/2 rho c a_l dr / W0:
        Fx = -N k Omega r q0,  Mx = N k V r q0,
        Fy = -(N/2) k V q_s,   Fz = (N/2) k V q_c,
        My = -(N/2) k Omega r^2 q_s,  Mz = (N/2) k Omega r^2 q_c,
    q0 = Omega r x' - V r phi',  q_s = Omega r^2 theta' + V y' - V^2 psi,
    q_c = -Omega r^2 psi' - V z' - V^2 theta.

    With ``lift_deficiency`` (a function of the reduced frequency ``k = w c / (2 W0)``, any
    sign) the circulatory angle of attack is that of ``dalpha`` filtered in the rotating blade:
    q0 at the hub frequency w, and the cyclic part ``q_s sin a + q_c cos a`` split into
    ``exp(+i a)`` and ``exp(-i a)`` components seen by the blade at ``w + Omega`` and
    ``w - Omega``. At windmilling (alpha0 = 0) nothing else is perturbed to first order.
    """
    V, Om, rho = op.airspeed, op.rotor_speed, op.density
    N = prop.n_blades
    H = np.zeros((len(omega), 6, 6), complex)
    w = np.asarray(omega, float)
    s = 1j * w
    for r, c in zip(prop.strip_radii, prop.chords, strict=True):
        W0 = math.hypot(V, Om * r)
        k = 0.5 * rho * c * prop.lift_slope * prop.strip_width / W0
        if lift_deficiency is None:
            C0 = Cp = Cm = np.ones_like(s)
        else:
            C0, Cp, Cm = (lift_deficiency(f * c / (2 * W0)) for f in (w, w + Om, w - Om))
        # coefficient rows of q0, q_s, q_c on (x, y, z, phi, theta, psi) with s for rates
        zero = 0 * s
        q0 = {"x": Om * r * s, "phi": -V * r * s}
        qs = {"theta": Om * r**2 * s, "y": V * s, "psi": -(V**2) + zero}
        qc = {"psi": -Om * r**2 * s, "z": -V * s, "theta": -(V**2) + zero}
        for dof in HUB_DOFS:
            j = HUB_DOFS.index(dof)
            val0 = C0 * q0.get(dof, zero)
            vs, vc = qs.get(dof, zero), qc.get(dof, zero)
            a_plus, a_minus = Cp * (vc - 1j * vs) / 2, Cm * (vc + 1j * vs) / 2
            val_c, val_s = a_plus + a_minus, 1j * (a_plus - a_minus)
            H[:, 0, j] += -N * k * Om * r * val0
            H[:, 3, j] += N * k * V * r * val0
            H[:, 1, j] += -(N / 2) * k * V * val_s
            H[:, 4, j] += -(N / 2) * k * Om * r**2 * val_s
            H[:, 2, j] += (N / 2) * k * V * val_c
            H[:, 5, j] += (N / 2) * k * Om * r**2 * val_c
    return H


def jones_from_the_source(k):
    """R. T. Jones's two-state approximation of Wagner's function as printed in the source,
    phi(tau) = 1 - 0.165 exp(-0.0455 tau) - 0.335 exp(-0.3 tau) (R. T. Jones, "The unsteady lift
    of a wing of finite aspect ratio", NACA Report 681, 1940), as a lift-deficiency function of
    the reduced frequency k = w c / (2 W) (negative k for negative frequencies)."""
    ik = 1j * np.asarray(k, float)
    return 1.0 - 0.165 * ik / (ik + 0.0455) - 0.335 * ik / (ik + 0.3)


@pytest.fixture(scope="module")
def qs_rigid():
    return PropellerModel(ref.propeller("rigid"), aero="quasi-steady")


@pytest.fixture(scope="module")
def wagner_flap():
    return PropellerModel(ref.propeller("flap"), aero="wagner")


@pytest.mark.parametrize("rotor_speed", [None, 80.0])
def test_quasi_steady_derivatives_equal_hand_derivation(qs_rigid, rotor_speed):
    op = ref.operating_point(rotor_speed)
    H = qs_rigid.linearize(op).transfer(OMEGA_TEST)
    Hh = hand_derived_quasi_steady(qs_rigid.propeller, op, OMEGA_TEST)
    entries = [(i, j) for i in (1, 2, 4, 5) for j in (IY, IZ, ITH, IPS)]  # in-plane 4x4
    entries += [_idx("Fx", "x"), _idx("Fx", "phi"), _idx("Mx", "x"), _idx("Mx", "phi")]
    scale = np.max(np.abs(Hh))
    for i, j in entries:
        err = np.max(np.abs(H[:, i, j] - Hh[:, i, j]))
        ref_mag = np.max(np.abs(Hh[:, i, j]))
        # round-off of sums over 24 strips: observed 2.3e-15 of the entry; 3e-14 = 13x (entries
        # that vanish by symmetry are compared with the largest entry instead)
        tol = 3e-14 * (ref_mag if ref_mag > 1e-6 * scale else scale)
        assert err <= tol, (HUB_LOADS[i], HUB_DOFS[j], err, ref_mag)
    # in-plane motion produces no axial load and vice versa (axisymmetry), to round-off
    # (observed 1.0e-16 of the largest entry; 1e-15)
    assert (
        np.max(np.abs(H[:, np.ix_([0, 3], [1, 2, 4, 5])[0], np.ix_([0, 3], [1, 2, 4, 5])[1]])) < 1e-15 * scale
    )


@pytest.mark.parametrize("rotor_speed", [None, 80.0])
def test_wagner_derivatives_equal_hand_derivation_with_jones_lift_deficiency(rotor_speed):
    """Independent paths for the Wagner strip model: the CasADi linearisation in multi-blade
    coordinates against the hand derivation with R. T. Jones's lift deficiency, evaluated from
    the constants as printed in NACA Report 681 (this pins the model's constants to the source:
    b1 = 0.041 instead of 0.0455 moves an entry by 2e-2 of its size, 1e12 times the tolerance)."""
    model = PropellerModel(ref.propeller("rigid"), aero=whirlrom.aero.Wagner())
    op = ref.operating_point(rotor_speed)
    H = model.linearize(op).transfer(OMEGA_TEST)
    Hh = hand_derived_quasi_steady(model.propeller, op, OMEGA_TEST, lift_deficiency=jones_from_the_source)
    entries = [(i, j) for i in (1, 2, 4, 5) for j in (IY, IZ, ITH, IPS)]
    entries += [_idx("Fx", "x"), _idx("Fx", "phi"), _idx("Mx", "x"), _idx("Mx", "phi")]
    scale = np.max(np.abs(Hh))
    worst = 0.0
    for i, j in entries:
        ref_mag = np.max(np.abs(Hh[:, i, j]))
        err = np.max(np.abs(H[:, i, j] - Hh[:, i, j]))
        worst = max(worst, err / (ref_mag if ref_mag > 1e-6 * scale else scale))
    # observed 4e-15 (nominal) and 8e-15 (80 rad/s): round-off of the strip sums and the
    # state-space solve
    assert worst < 3e-14, worst
    # and the Wagner lag matters here: the quasi-steady derivation is off by more than 1 %
    Hqs = hand_derived_quasi_steady(model.propeller, op, OMEGA_TEST)
    assert np.max(np.abs(Hqs - Hh)) > 1e-2 * scale


def test_jones_constants_defined_once_and_pinned_to_the_source():
    """R. T. Jones (NACA Report 681, 1940): phi(tau) = 1 - 0.165 e^{-0.0455 tau} - 0.335 e^{-0.3 tau}.
    The strip model's defaults, the lift-deficiency function and the indicial function all use the
    one definition in whirlrom.aero."""
    from whirlrom.aero import JONES_A1, JONES_A2, JONES_B1, JONES_B2, Wagner, wagner_jones

    assert (JONES_A1, JONES_A2, JONES_B1, JONES_B2) == (0.165, 0.335, 0.0455, 0.3)
    w = Wagner()
    assert (w.a1, w.a2, w.b1, w.b2) == (0.165, 0.335, 0.0455, 0.3)
    tau = np.array([0.0, 0.5, 3.0, 20.0, 200.0])
    printed = 1 - 0.165 * np.exp(-0.0455 * tau) - 0.335 * np.exp(-0.3 * tau)
    assert np.array_equal(wagner_jones(tau), printed)


def test_aero_shorthands_resolve_to_model_objects():
    from whirlrom.aero import AeroModel, QuasiSteady, Wagner, aero_model

    assert aero_model("wagner") == Wagner() and aero_model("quasi-steady") == QuasiSteady()
    w = Wagner()
    assert aero_model(w) is w
    assert hash(Wagner()) == hash(Wagner()) and Wagner() != Wagner(b1=0.041)
    assert pickle.loads(pickle.dumps(Wagner(b1=0.041))) == Wagner(b1=0.041)
    assert isinstance(PropellerModel(ref.propeller(), "wagner").aero, AeroModel)
    assert Wagner().unsteady and not QuasiSteady().unsteady
    with pytest.raises(ValueError, match="quasi-steady"):
        aero_model("theodorsen")
    with pytest.raises(TypeError, match="AeroModel"):
        aero_model(3)
    with pytest.raises(ValueError, match="b1"):
        Wagner(b1=0.0)
    # the string and the object build the same equations, bit for bit
    op = ref.operating_point()
    prop = ref.propeller("flap", incidence_deg=5.0)
    H_str = PropellerModel(prop, "wagner").linearize(op).transfer(OMEGA_TEST)
    H_obj = PropellerModel(prop, Wagner()).linearize(op).transfer(OMEGA_TEST)
    assert np.array_equal(H_str, H_obj)


def test_inertial_loads_of_rigid_blades_equal_closed_form():
    """Rigid blades with mass minus massless blades = rigid-rotor inertia on the hub:
    F = -M_b X'', Mx = -J phi'', My = -J/2 theta'' - J Omega psi', Mz = -J/2 psi'' + J Omega theta'
    (angular momentum J Omega e_x, transport by the hub rotation rate)."""
    op = ref.operating_point()
    p_mass = ref.propeller("rigid-mass")
    H1 = PropellerModel(p_mass, "wagner").linearize(op).transfer(OMEGA_TEST)
    H0 = PropellerModel(ref.propeller("rigid"), "wagner").linearize(op).transfer(OMEGA_TEST)
    Mb, J, Om = p_mass.blades_mass, p_mass.polar_inertia, op.rotor_speed
    # the lumped values themselves, from the design table (round-off: observed 1.9e-16)
    assert Mb == pytest.approx(4.8, rel=2e-15, abs=0) and J == pytest.approx(1.98, rel=2e-15, abs=0)
    s = 1j * OMEGA_TEST
    expected = np.zeros_like(H1)
    for i in range(3):
        expected[:, i, i] = -Mb * s**2
    expected[:, 3, 3] = -J * s**2
    expected[:, 4, 4] = -J / 2 * s**2
    expected[:, 5, 5] = -J / 2 * s**2
    expected[:, 4, 5] = -J * Om * s
    expected[:, 5, 4] = J * Om * s
    diff = H1 - H0
    # round-off: observed 1.5e-16 of the largest entry; 2e-15
    assert np.max(np.abs(diff - expected)) <= 2e-15 * np.max(np.abs(expected))


def test_harmonic_simulation_reproduces_transfer(wagner_flap):
    """Nonlinear simulation (Wagner, flap blades, 5 deg incidence so steady loads exist) with a
    small harmonic hub motion reproduces the exact linear spectrum after the transient."""
    model = PropellerModel(ref.propeller("flap", incidence_deg=5.0), "wagner")
    op = ref.operating_point()
    lin = model.linearize(op)
    f_hz = 11.0
    w = 2 * math.pi * f_hz
    n_per = 11  # whole periods analysed: 1.0 s, after 1.0 s for the transient (slowest pole ~13/s)
    for dof, amp in (("theta", 1e-5), ("y", 1e-5)):
        j = HUB_DOFS.index(dof)

        def motion(t, j=j, amp=amp):
            X = [0.0] * 6
            X[j] = amp * ca.sin(w * t)
            return X

        t = np.linspace(0.0, 1.0 + n_per / f_hz, 4001)
        res = model.simulate(op, motion, t, atol=1e-9 * amp)
        sel = t >= 1.0
        tt, dF = t[sel][:-1], res.perturbation_loads[sel][:-1]
        # complex amplitude by projection on e^{i w t} over whole periods (rectangle rule on a
        # uniform grid is exact for trigonometric polynomials of degree below the sample count)
        coef = 2 * np.mean(dF * np.exp(-1j * w * tt)[:, None], axis=0)
        H_sim = coef / (-1j * amp)
        H_lin = lin.transfer([w])[0][:, j]
        rel = np.abs(H_sim - H_lin) / np.max(np.abs(H_lin))
        # the acceptance limit is 1e-3; observed 1.8e-7 (the even-order nonlinearity goes into
        # other harmonics, the integrator tolerance and the leftover transient remain); 1e-6
        assert np.max(rel) < 1e-6, (dof, rel)


def test_massless_transfer_is_linear_in_density():
    model = PropellerModel(ref.propeller("rigid", incidence_deg=5.0), "wagner")
    op1 = ref.operating_point()
    H1 = model.linearize(op1).transfer(OMEGA_TEST)
    H2 = model.linearize(op1.replace(density=2.5 * op1.density)).transfer(OMEGA_TEST)
    # exact up to round-off: every load is proportional to rho for massless blades (observed
    # 1.1e-16 of the largest entry; 1e-15)
    assert np.max(np.abs(H2 - 2.5 * H1)) <= 1e-15 * np.max(np.abs(H2))


@pytest.mark.parametrize("blade", ["rigid", "flap"])
def test_axisymmetry_of_transfer(blade):
    """Rotating the hub frame by 90 deg about the spin axis (y->z, z->-y, theta->psi,
    psi->-theta, same for the loads) leaves H unchanged: P H P^T = H."""
    model = PropellerModel(ref.propeller(blade, incidence_deg=5.0), "wagner")
    H = model.linearize(ref.operating_point()).transfer(OMEGA_TEST)
    P = np.zeros((6, 6))
    rot = {0: (0, 1), 1: (2, 1), 2: (1, -1), 3: (3, 1), 4: (5, 1), 5: (4, -1)}
    for i, (j, sgn) in rot.items():
        P[j, i] = sgn
    Hr = P @ H @ P.T
    # round-off of the linearisation: observed 7.2e-15; 5e-14 = 7x
    assert np.max(np.abs(Hr - H)) <= 5e-14 * np.max(np.abs(H))
    # the thrust tilt appears: at 5 deg the steady thrust rotates with the hub pitch
    if blade == "rigid":
        assert abs(H[0, 2, 4]) > 0


def test_multiblade_matrices_independent_of_azimuth(wagner_flap):
    op = ref.operating_point()
    lins = [wagner_flap.linearize(op, azimuth=a, check_invariance=False) for a in (0.0, 0.9, 2.3)]
    for other in lins[1:]:
        for name in ("A", "B", "C", "D"):
            M0, M1 = getattr(lins[0], name), getattr(other, name)
            # round-off of the multi-blade transform: observed 7.3e-15; 5e-14 = 7x
            assert np.max(np.abs(M0 - M1)) <= 5e-14 * np.max(np.abs(M0)), name


def test_cyclic_flap_resonances_at_flap_frequency_plus_minus_rotor_speed(wagner_flap):
    """The rotating flap mode omega_beta appears in the fixed frame at omega_beta +/- Omega.

    omega_beta from the lumped blade: I_b = sum m_j (r_j - e)^2, S_b = sum m_j (r_j - e), spring
    k = (2 pi 30 Hz)^2 I_b, centrifugal stiffening omega_beta^2 = k/I_b + Omega^2 (1 + e S_b/I_b).
    At a tenth of the reference density the aerodynamic damping is light (zeta ~ 0.02), so the
    peaks of |My/theta| sit at the undamped frequencies; at full density the Wagner lag adds an
    aerodynamic flap stiffness that lifts them by ~0.5 Hz.
    """
    prop = wagner_flap.propeller
    Om = ref.ROTOR_SPEED
    e = ref.HUB_RADIUS
    r = ref.HUB_RADIUS + (ref.TIP_RADIUS - ref.HUB_RADIUS) * (np.arange(8) + 0.5) / 8
    m = np.full(8, ref.BLADE_MASS_PER_LENGTH * 0.1)
    I_b = np.sum(m * (r - e) ** 2)
    S_b = np.sum(m * (r - e))
    k = (2 * math.pi * ref.FLAP_FREQUENCY_HZ) ** 2 * I_b
    w_beta = math.sqrt(k / I_b + Om**2 * (1 + e * S_b / I_b))
    assert prop.hinge_stiffness == pytest.approx(k, rel=1e-15, abs=0)  # observed 0
    op = ref.operating_point(density=0.1 * ref.DENSITY)
    lin = wagner_flap.linearize(op)
    omega = np.linspace(2 * math.pi * 5, 2 * math.pi * 90, 8001)
    mag = np.abs(lin.transfer(omega)[:, 4, 4])
    inner = np.flatnonzero((mag[1:-1] > mag[:-2]) & (mag[1:-1] > mag[2:])) + 1
    assert len(inner) == 2
    # refine each grid peak to the true maximum of |My/theta| between its neighbours
    peaks = [
        minimize_scalar(
            lambda w: -abs(lin.transfer([w])[0, 4, 4]),
            bounds=(omega[i - 1], omega[i + 1]),
            method="bounded",
            options={"xatol": 1e-8},
        ).x
        for i in inner
    ]
    # observed 3.0e-3 (regressing) and 8.6e-4 (advancing): the light aerodynamic stiffness and
    # damping left at a tenth of the density shift the peaks; 1e-2 = 3.3x
    np.testing.assert_allclose(np.sort(peaks), [w_beta - Om, w_beta + Om], rtol=1e-2)


def test_wagner_states_decay_at_r_t_jones_rates():
    """The lag states of the Wagner model against R. T. Jones's constants written out here
    (b1, b2) = (0.0455, 0.3): with rigid massless blades the state equations
    z_i' = (2 W / c) b_i (A_i alpha - z_i) do not feed back, so the poles of the linearised
    propeller are -(2 W_j / c_j) b_i for every strip j, collective (real) and cyclic
    (-+ i Omega in the fixed frame), W_j = sqrt(V^2 + (Omega r_j)^2) at windmilling."""
    from scipy.optimize import linear_sum_assignment

    model = PropellerModel(ref.propeller("rigid"), "wagner")
    op = ref.operating_point()
    prop = model.propeller
    rates = 2 * np.hypot(op.airspeed, op.rotor_speed * prop.strip_radii) / prop.chords
    expected = np.array([-b * rate + 1j * m * op.rotor_speed
                         for b in (0.0455, 0.3) for rate in rates for m in (-1, 0, 1)])
    poles = model.linearize(op).poles()
    assert poles.size == expected.size
    cost = np.abs(poles[:, None] - expected[None, :])
    r, c = linear_sum_assignment(cost)
    # round-off: observed 7.6e-16 relative; 1e-14 (W. P. Jones's b1 = 0.041 would give 10 %)
    assert np.max(cost[r, c] / np.abs(expected[c])) < 1e-14


def blade_element_thrust_torque(prop, op):
    """Independent blade-element sums (rigid blades, no inflow): per strip
    alpha = pitch - atan(V / (Omega r)), L = 1/2 rho W^2 c a alpha dr,
    dT = L cos(phi), dQ = L sin(phi) r, summed over N blades."""
    V, Om, rho = op.airspeed, op.rotor_speed, op.density
    T = Q = 0.0
    for r, c, th in zip(prop.strip_radii, prop.chords, prop.strip_pitch, strict=True):
        phi = math.atan2(V, Om * r)
        L = 0.5 * rho * (V**2 + (Om * r) ** 2) * c * prop.lift_slope * (th - phi) * prop.strip_width
        T += prop.n_blades * L * math.cos(phi)
        Q += prop.n_blades * L * math.sin(phi) * r
    return T, Q


@pytest.mark.parametrize("blade", ["rigid", "rigid-mass", "flap"])
def test_trim_windmilling_has_no_steady_loads(blade):
    model = PropellerModel(ref.propeller(blade), "wagner")
    tr = model.trim(ref.operating_point())
    # no loads: the only steady force, centrifugal, cancels over the blades (observed 1.1e-11 N
    # of centrifugal forces ~1e4 N per blade; 1e-10)
    assert np.max(np.abs(tr.hub_loads)) < 1e-10
    assert np.max(np.abs(tr.states), initial=0.0) < 1e-12


@pytest.mark.parametrize("rotor_speed", [None, 120.0])
@pytest.mark.parametrize("aero", ["wagner", "quasi-steady"])
def test_trim_thrust_and_torque_equal_blade_element_sum(rotor_speed, aero):
    prop = ref.propeller("rigid-mass", incidence_deg=5.0)
    op = ref.operating_point(rotor_speed)
    if rotor_speed is not None:  # off the design line: angle of attack varies along the span
        op = op.replace(airspeed=90.0)
    tr = PropellerModel(prop, aero).trim(op)
    T, Q = blade_element_thrust_torque(prop, op)
    assert T > 0 and Q > 0
    # round-off: observed 5.7e-16 (thrust), 3.8e-16 (torque), 5.4e-15 T (in-plane loads)
    assert tr.thrust == pytest.approx(T, rel=5e-15, abs=0)
    assert tr.torque == pytest.approx(Q, rel=5e-15, abs=0)
    assert np.max(np.abs(tr.hub_loads[[1, 2, 4, 5]])) < 5e-14 * T


def test_flap_trim_coning_balances_hinge_moment():
    """Coning from an independent moment balance about the hinge (rigid blade element sum):
    k beta + sum m Omega^2 (e + d cos b) d sin b ... solved here by scalar root finding."""
    from scipy.optimize import brentq

    prop = ref.propeller("flap", incidence_deg=5.0)
    op = ref.operating_point()
    tr = PropellerModel(prop, "quasi-steady").trim(op)
    V, Om, rho, e = op.airspeed, op.rotor_speed, op.density, prop.hub_radius
    d = prop.strip_radii - e
    m = prop.strip_masses

    def hinge_moment(b):
        # strip at radius e + d cos b in the disk plane, axial offset d sin b
        rr = e + d * math.cos(b)
        u_n, u_t = V * math.cos(b), Om * rr  # free stream on the coned normal, rotation speed
        phi = np.arctan2(u_n, u_t)
        W2 = u_n**2 + u_t**2
        L = 0.5 * rho * W2 * prop.chords * prop.lift_slope * (prop.strip_pitch - phi) * prop.strip_width
        aero = np.sum(L * np.cos(phi) * d)  # normal force times arm along the flapped span
        centrifugal = np.sum(m * Om**2 * rr * d * math.sin(b))
        return aero - centrifugal - prop.hinge_stiffness * b

    beta = brentq(hinge_moment, -0.3, 0.3, xtol=1e-15)
    # observed 0; the trim's Newton tolerance (residual 1e-13, step 1e-15) bounds it
    assert tr.coning == pytest.approx(beta, rel=1e-13, abs=0)
    assert beta > 0


# ---------------------------------------------------------------------------- bad input
def test_parameter_validation_names_the_parameter():
    kw = dict(n_blades=3, tip_radius=1.0, hub_radius=0.2, chord=0.2, design_advance_ratio=0.7)
    with pytest.raises(ValueError, match="tip_radius"):
        whirlrom.Propeller(**{**kw, "tip_radius": -1.0})
    with pytest.raises(ValueError, match="hub_radius"):
        whirlrom.Propeller(**{**kw, "hub_radius": 1.0})
    with pytest.raises(ValueError, match="n_blades"):
        whirlrom.Propeller(**{**kw, "n_blades": 1})
    with pytest.raises(TypeError, match="n_blades"):
        whirlrom.Propeller(**{**kw, "n_blades": 3.5})
    with pytest.raises(ValueError, match="chord"):
        whirlrom.Propeller(**{**kw, "chord": [0.2, 0.1]})
    with pytest.raises(ValueError, match="density"):
        whirlrom.OperatingPoint(airspeed=100.0, rotor_speed=100.0, density=-1.0)
    with pytest.raises(ValueError, match="aero"):
        PropellerModel(ref.propeller(), aero="theodorsen")
    with pytest.raises(ValueError, match="blade"):
        ref.propeller(blade="elastic")
    with pytest.raises(TypeError, match="blade"):
        whirlrom.Propeller(**kw, blade="flap")
    with pytest.raises(ValueError, match="flap_frequency_hz"):
        whirlrom.FlapBlade(mass_per_length=2.0, flap_frequency_hz=-3.0)
    with pytest.raises(ValueError, match="exactly one"):
        whirlrom.FlapBlade(mass_per_length=2.0)


def test_rpm_constructor_and_pickling():
    op = whirlrom.OperatingPoint.from_rpm(100.0, 1380.0)
    assert op.rotor_speed == pytest.approx(ref.ROTOR_SPEED, rel=1e-15, abs=0)
    prop = ref.propeller("flap", incidence_deg=5.0)
    assert pickle.loads(pickle.dumps(prop)) == prop
    assert pickle.loads(pickle.dumps(op)) == op
    model = pickle.loads(pickle.dumps(PropellerModel(prop, "quasi-steady")))
    assert model.trim(op).thrust > 0


def test_blade_records_of_earlier_files_still_load():
    """The blade classes moved to whirlrom.blades; records tagged with their former module
    (whirlrom.propeller, which re-exports them) load as the same values."""
    from whirlrom.io import dataclass_from_dict, dataclass_to_dict

    blade = whirlrom.FlapBlade(mass_per_length=2.0, flap_frequency_hz=30.0)
    record = dataclass_to_dict(blade)
    assert record["__dataclass__"] == "whirlrom.blades:FlapBlade"
    old = {**record, "__dataclass__": "whirlrom.propeller:FlapBlade"}
    assert dataclass_from_dict(old) == blade
    assert whirlrom.propeller.RigidBlade is whirlrom.blades.RigidBlade


def test_two_blades_rejected_by_linearize():
    prop = whirlrom.Propeller(n_blades=2, tip_radius=1.0, hub_radius=0.2, chord=0.2, design_advance_ratio=0.7)
    with pytest.raises(ValueError, match="N >= 3"):
        PropellerModel(prop, "quasi-steady").linearize(ref.operating_point())


@pytest.mark.parametrize(
    "motion",
    [
        lambda t: [0, 0, 0, 0, 1e-4 if t < 0.1 else 0.0, 0],  # Python branching on t
        lambda t: [0, 0, 0, 0, math.sin(t), 0],  # math cannot take a symbol
        lambda t: [0, 0, 0, 0, ca.if_else(t < 0.1, t, 0.0), 0],  # non-smooth
    ],
)
def test_non_differentiable_hub_motion_raises(qs_rigid, motion):
    with pytest.raises(TypeError, match="hub_motion"):
        qs_rigid.simulate(ref.operating_point(), motion, np.linspace(0, 0.01, 11))


def test_wrong_length_hub_motion_raises(qs_rigid):
    with pytest.raises(ValueError, match="6 values"):
        qs_rigid.simulate(ref.operating_point(), lambda t: [t, t], np.linspace(0, 0.01, 11))


def test_unstable_isolated_propeller_reported():
    # a negative hinge spring beyond the centrifugal stiffening (~9.8 kN m/rad here) diverges
    prop = whirlrom.Propeller(
        n_blades=3,
        tip_radius=1.0,
        hub_radius=0.2,
        chord=0.2,
        design_advance_ratio=ref.ADVANCE_RATIO,
        blade=whirlrom.FlapBlade(mass_per_length=2.0, hinge_stiffness=-20000.0),
    )
    with pytest.warns(StabilityWarning, match="unstable"):
        lin = PropellerModel(prop, "quasi-steady").linearize(ref.operating_point())
    assert not lin.is_stable
