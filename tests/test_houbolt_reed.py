"""Houbolt-Reed derivatives against independent paths.

- a nonlinear quasi-steady strip model written here in plain numpy (kinematics, angles,
  lift, sums over blades and strips), differentiated by complex step and by central
  differences, at several azimuth origins;
- the CasADi propeller model's exact linearisation (quasi-steady; and the Wagner model at zero
  frequency for the Jones lift deficiency);
- time-domain single-blade computations of the lagged lift (exact Theodorsen response of the
  1/rev angle of attack; integrated R. T. Jones Wagner states) for the sign of the lag mixing;
- closed-form strip integrals (constant chord) for the Rodden-Rose coefficients;
- physical invariants: axisymmetry (ROTATION_90), linearity in density, similarity at
  constant advance ratio.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from whirlrom import reference
from whirlrom.aero.theodorsen import (
    JONES_A1,
    JONES_A2,
    JONES_B1,
    JONES_B2,
    jones_lift_deficiency,
    theodorsen,
)
from whirlrom.identification.houbolt_reed import (
    HouboltReedDerivatives,
    RoddenRoseCoefficients,
    houbolt_reed,
    matrices_from_rodden_rose,
    rodden_rose_coefficients,
)
from whirlrom.labels import HUB_DOFS, HUB_LOADS, ROTATION_90
from whirlrom.model import PropellerModel
from whirlrom.propeller import OperatingPoint, Propeller
from whirlrom.transfer_matrix import TransferMatrix
from whirlrom.warnings import AssumptionWarning

EX = np.array([1.0, 0.0, 0.0])
IN_PLANE = [HUB_DOFS.index(d) for d in ("y", "z", "theta", "psi")]


# ----------------------------------------------------------------------------------------
# independent nonlinear quasi-steady strip model (plain numpy, complex-step friendly)
# ----------------------------------------------------------------------------------------
def _rot(axis: int, ang):
    c, s = np.cos(ang), np.sin(ang)
    R = np.zeros((3, 3), dtype=np.result_type(ang, float))
    dR = np.zeros_like(R)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R[axis, axis] = 1.0
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    dR[i, i], dR[i, j], dR[j, i], dR[j, j] = -s, -c, c, -s
    return R, dR


def _hub_rotation(phi, theta, psi, dphi, dtheta, dpsi):
    """R = Rz(psi) Ry(theta) Rx(phi) and its time derivative (any sequence: first order)."""
    Rx, dRx = _rot(0, phi)
    Ry, dRy = _rot(1, theta)
    Rz, dRz = _rot(2, psi)
    R = Rz @ Ry @ Rx
    dR = dRz * dpsi @ Ry @ Rx + Rz @ (dRy * dtheta) @ Rx + Rz @ Ry @ (dRx * dphi)
    return R, dR


def strip_state(prop: Propeller, op: OperatingPoint, X, Xd, azimuths):
    """Per blade (rows) and strip (columns): angle of attack, W^2, inflow angle, section axes
    n, t and the arm R r e_r; azimuths of shape (n_b,)."""
    X = np.asarray(X)
    Xd = np.asarray(Xd)
    dtype = np.result_type(X, Xd, float)
    R, dR = _hub_rotation(X[3], X[4], X[5], Xd[3], Xd[4], Xd[5])
    V, Om = op.airspeed, op.rotor_speed
    r = prop.strip_radii
    a = np.asarray(azimuths)[:, None]  # (n_b, 1)
    zero = np.zeros_like(a)
    e_r = np.stack(np.broadcast_arrays(zero, np.cos(a), np.sin(a)), axis=-1)  # (n_b, 1, 3)
    e_t = np.stack(np.broadcast_arrays(zero, -np.sin(a), np.cos(a)), axis=-1)
    rr = r[None, :, None]
    arm = (rr * e_r) @ R.T  # R (r e_r), shape (n_b, n_s, 3)
    vel = Xd[:3] + (rr * e_r) @ dR.T + (Om * rr * e_t) @ R.T
    v_rel = vel + V * EX  # the air moves at -V x
    n = np.broadcast_to(R @ EX, arm.shape).astype(dtype)
    t = np.broadcast_to(e_t @ R.T, arm.shape).astype(dtype)
    u_n = np.sum(v_rel * n, axis=-1)
    u_t = np.sum(v_rel * t, axis=-1)
    phi_in = np.arctan(u_n / u_t)  # u_t > 0: atan2 == atan, and arctan takes complex input
    alpha = prop.strip_pitch[None, :] - phi_in
    return alpha, u_n**2 + u_t**2, phi_in, n, t, arm


def hub_loads(prop, op, X, Xd, t0=0.0):
    """Nonlinear quasi-steady hub loads (Fx, Fy, Fz, Mx, My, Mz) at time t0 (fixed frame; the
    steady loads vanish at windmilling, so the frame's tilt is a second-order effect)."""
    N = prop.n_blades
    azimuths = op.rotor_speed * t0 + 2 * np.pi * np.arange(N) / N
    alpha, W2, phi_in, n, t, arm = strip_state(prop, op, X, Xd, azimuths)
    L = 0.5 * op.density * W2 * prop.chords[None, :] * prop.lift_slope * alpha
    f = (L * prop.strip_width)[..., None] * (np.cos(phi_in)[..., None] * n - np.sin(phi_in)[..., None] * t)
    F = f.sum(axis=(0, 1))
    M = np.cross(arm, f).sum(axis=(0, 1))
    return np.concatenate([F, M])


def jacobians_complex_step(prop, op, t0=0.0, h=1e-20):
    K = np.zeros((6, 6))
    D = np.zeros((6, 6))
    for j in range(6):
        e = np.zeros(6, dtype=complex)
        e[j] = 1j * h
        K[:, j] = hub_loads(prop, op, e, np.zeros(6, dtype=complex), t0).imag / h
        D[:, j] = hub_loads(prop, op, np.zeros(6, dtype=complex), e, t0).imag / h
    return K, D


def jacobians_central(prop, op, t0=0.0, h=1e-6):
    K = np.zeros((6, 6))
    D = np.zeros((6, 6))
    z = np.zeros(6)
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        K[:, j] = (hub_loads(prop, op, e, z, t0) - hub_loads(prop, op, -e, z, t0)) / (2 * h)
        D[:, j] = (hub_loads(prop, op, z, e, t0) - hub_loads(prop, op, z, -e, t0)) / (2 * h)
    return K, D


def _scale(M):
    return np.max(np.abs(M))


@pytest.fixture(scope="module")
def ref():
    return reference.propeller(), reference.operating_point()


# ----------------------------------------------------------------------------------------
# 1. closed form vs the independent nonlinear strip model
# ----------------------------------------------------------------------------------------
def test_closed_form_matches_complex_step_of_nonlinear_strip_model(ref):
    prop, op = ref
    hr = houbolt_reed(prop, op, theodorsen=False)
    for t0 in (0.0, 0.37 / op.rotor_speed, 2.1 / op.rotor_speed):
        K, D = jacobians_complex_step(prop, op, t0)
        # complex step has no subtractive cancellation: the derivative is exact to round-off
        # of the load sums, observed 3.9e-16 (K) and 2.6e-16 (D) of the largest entry; 5e-15
        np.testing.assert_allclose(K, hr.K, rtol=0, atol=5e-15 * _scale(hr.K))
        np.testing.assert_allclose(D, hr.D, rtol=0, atol=5e-15 * _scale(hr.D))


def test_closed_form_matches_central_differences(ref):
    prop, op = ref
    hr = houbolt_reed(prop, op, theodorsen=False)
    K, D = jacobians_central(prop, op, t0=0.5 / op.rotor_speed, h=1e-6)
    # central differences, step 1e-6 (rad, m/s, rad/s): truncation h^2 |F'''| / 6 ~ 1e-12
    # relative (the loads vary on scales of 1 rad and V ~ 100 m/s), round-off
    # eps |alpha terms| L / h ~ 1e-10 relative; observed 4.5e-11 (K) and 2.7e-9 (D, rates
    # per m/s: a smaller derivative of the same loads); 3e-10 and 2e-8 (7x)
    np.testing.assert_allclose(K, hr.K, rtol=0, atol=3e-10 * _scale(hr.K))
    np.testing.assert_allclose(D, hr.D, rtol=0, atol=2e-8 * _scale(hr.D))


def test_closed_form_general_propeller_nonuniform_chord_four_blades():
    # tapered chord, 4 blades, explicit windmilling pitch at a point off the reference
    V, Om = 80.0, 120.0
    prop0 = Propeller(n_blades=4, tip_radius=1.3, hub_radius=0.25, chord=[0.3, 0.26, 0.22, 0.18, 0.14],
                      n_strips=5, design_advance_ratio=V / (Om * 1.3))
    op = OperatingPoint(airspeed=V, rotor_speed=Om, density=0.9)
    hr = houbolt_reed(prop0, op, theodorsen=False)
    K, D = jacobians_complex_step(prop0, op, t0=0.2)
    # round-off: observed 1.6e-15 (K) and 7.9e-16 (D) of the largest entry; 1e-14
    np.testing.assert_allclose(K, hr.K, rtol=0, atol=1e-14 * _scale(hr.K))
    np.testing.assert_allclose(D, hr.D, rtol=0, atol=1e-14 * _scale(hr.D))


def test_structure_of_filled_entries(ref):
    prop, op = ref
    hr = houbolt_reed(prop, op, theodorsen=True)
    ix, iphi = HUB_DOFS.index("x"), HUB_DOFS.index("phi")
    iFx, iMx = HUB_LOADS.index("Fx"), HUB_LOADS.index("Mx")
    # no stiffness in x, y, z, phi (uniform free stream, no inflow)
    assert np.all(hr.K[:, [0, 1, 2, 3]] == 0)
    # axial/roll and in-plane blocks uncoupled
    assert np.all(hr.K[[iFx, iMx]] == 0)
    assert np.all(hr.D[np.ix_([iFx, iMx], IN_PLANE)] == 0)
    assert np.all(hr.D[np.ix_(IN_PLANE, [ix, iphi])] == 0)
    # physical signs: thrust damping of axial motion, roll damping, fin-like normal force
    assert hr.D[iFx, ix] < 0 and hr.D[iMx, iphi] < 0
    c = hr.coefficients
    assert c.Cz_theta < 0 < c.Cy_psi and c.Cm_q < 0 and c.Cn_r < 0 and c.Cn_theta < 0
    assert c.Cy_theta > 0 and c.Cm_theta > 0 and c.Cz_q < 0  # the lag's signs


# ----------------------------------------------------------------------------------------
# acceptance: the CasADi propeller model's exact linearisation
# ----------------------------------------------------------------------------------------
def test_equals_quasi_steady_casadi_linearisation():
    prop, op = reference.propeller("rigid"), reference.operating_point()
    lin = PropellerModel(prop, aero="quasi-steady").linearize(op)
    omega = np.array([0.0, 3.0, 40.0, 2 * np.pi * 90.0])
    H = lin.transfer(omega)
    hr = houbolt_reed(prop, op, theodorsen=False)
    Hh = hr.transfer(omega)
    # both exact (symbolic Jacobians vs hand-derived closed form): round-off of the 24-term
    # strip sums, observed 2.7e-16 of the largest entry; 3e-15 = 11x
    for k in range(omega.size):
        np.testing.assert_allclose(H[k], Hh[k], rtol=0, atol=3e-15 * np.abs(Hh[k]).max())


def test_jones_stiffness_equals_wagner_linearisation_at_zero_frequency():
    prop, op = reference.propeller("rigid"), reference.operating_point()
    model = PropellerModel(prop, aero="wagner")
    H0 = model.linearize(op).transfer([0.0])[0]
    hr = houbolt_reed(prop, op, theodorsen="jones")
    # a static hub tilt is a 1/rev signal for the blades: the Wagner states respond with
    # jones_lift_deficiency(Omega b / W) exactly, and perturbations of W multiply the zero
    # steady lift -- so H(0) = K_HR(jones) to round-off: observed 3.2e-16 of the largest
    # entry (real part) and 1.3e-17 (imaginary part); 3e-15 and 1e-15
    np.testing.assert_allclose(H0.real, hr.K, rtol=0, atol=3e-15 * _scale(hr.K))
    assert np.max(np.abs(H0.imag)) <= 1e-15 * _scale(hr.K)


# ----------------------------------------------------------------------------------------
# 2. physical invariants
# ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("option", [False, True, "jones"])
def test_axisymmetry_rotation_90(ref, option):
    prop, op = ref
    hr = houbolt_reed(prop, op, theodorsen=option)
    for M in (hr.K, hr.D):
        scale = _scale(M)
        for i, out in enumerate(HUB_LOADS):
            mo, so = ROTATION_90[out]
            for j, dof in enumerate(HUB_DOFS):
                md, sd = ROTATION_90[dof]
                other = M[HUB_LOADS.index(mo), HUB_DOFS.index(md)]
                # exact algebraic identities of the closed form: round-off only
                assert abs(M[i, j] - so * sd * other) <= 1e-14 * scale, (out, dof)


def test_linear_in_density(ref):
    prop, _ = ref
    a = houbolt_reed(prop, reference.operating_point(density=1.225))
    b = houbolt_reed(prop, reference.operating_point(density=0.6125))
    np.testing.assert_allclose(a.K, 2 * b.K, rtol=1e-14, atol=0)
    np.testing.assert_allclose(a.D, 2 * b.D, rtol=1e-14, atol=0)
    zero = houbolt_reed(prop, reference.operating_point(density=0.0))
    assert np.all(zero.K == 0) and np.all(zero.D == 0)
    assert all(val == 0 for val in zero.coefficients.as_dict().values())


@pytest.mark.parametrize("option", [False, True])
def test_similarity_at_constant_advance_ratio(ref, option):
    prop, _ = ref
    s = 1.7
    a = houbolt_reed(prop, reference.operating_point(reference.ROTOR_SPEED), theodorsen=option)
    b = houbolt_reed(prop, reference.operating_point(s * reference.ROTOR_SPEED), theodorsen=option)
    # loads ~ rho V^2 R^2: stiffness per rad or per m scales with V^2, damping with V
    # (reduced frequencies Omega b / W are unchanged, so is C(k)); round-off: observed 4.4e-16
    # and 1.5e-16 of the largest entry, 2.0e-16 (k), 5.6e-16 (coefficients)
    np.testing.assert_allclose(b.K, s**2 * a.K, rtol=0, atol=3e-15 * _scale(b.K))
    np.testing.assert_allclose(b.D, s * a.D, rtol=0, atol=3e-15 * _scale(b.D))
    np.testing.assert_allclose(b.reduced_frequency, a.reduced_frequency, rtol=2e-15)
    ca, cb = a.coefficients.as_dict(), b.coefficients.as_dict()
    for name in ca:
        assert cb[name] == pytest.approx(ca[name], rel=5e-15, abs=1e-16)


# ----------------------------------------------------------------------------------------
# 3. Rodden-Rose coefficients
# ----------------------------------------------------------------------------------------
def test_coefficients_reproduce_matrices(ref):
    prop, op = ref
    hr = houbolt_reed(prop, op, theodorsen=True)
    c = hr.coefficients
    q = 0.5 * op.density * op.airspeed**2
    R = prop.tip_radius
    S, Dia, V = math.pi * R**2, 2 * R, op.airspeed
    rate = Dia / (2 * V)
    iy, iz, ith, ips = (HUB_DOFS.index(d) for d in ("y", "z", "theta", "psi"))
    # F = q S (C_theta theta + C_psi psi + C_q theta' D/2V + C_r psi' D/2V + C_v y'/V + C_w z'/V);
    # round-off: observed 1.8e-16 relative, asserted at 2e-15 (the identities below: 1.9e-16
    # and exactly 0, asserted at 2e-15 and 1e-15)
    for name, row, ref_force in (("Cy", "Fy", q * S), ("Cz", "Fz", q * S),
                                 ("Cm", "My", q * S * Dia), ("Cn", "Mz", q * S * Dia)):
        i = HUB_LOADS.index(row)
        assert hr.K[i, ith] == pytest.approx(ref_force * getattr(c, f"{name}_theta"), rel=2e-15, abs=0)
        assert hr.K[i, ips] == pytest.approx(ref_force * getattr(c, f"{name}_psi"), rel=2e-15, abs=0)
        assert hr.D[i, ith] == pytest.approx(ref_force * rate * getattr(c, f"{name}_q"), rel=2e-15, abs=0)
        assert hr.D[i, ips] == pytest.approx(ref_force * rate * getattr(c, f"{name}_r"), rel=2e-15, abs=0)
        assert hr.D[i, iy] == pytest.approx(ref_force / V * getattr(c, f"{name}_v"), rel=2e-15, abs=0)
        assert hr.D[i, iz] == pytest.approx(ref_force / V * getattr(c, f"{name}_w"), rel=2e-15, abs=0)
    # a hub velocity is an equivalent angle: y'/V acts like psi = -y'/V, z'/V like theta
    for name in ("Cy", "Cz", "Cm", "Cn"):
        assert getattr(c, f"{name}_v") == pytest.approx(-getattr(c, f"{name}_psi"), rel=2e-15, abs=0)
        assert getattr(c, f"{name}_w") == pytest.approx(getattr(c, f"{name}_theta"), rel=2e-15, abs=0)
    # axisymmetry relations (any right-handed axes)
    assert c.Cz_theta == pytest.approx(-c.Cy_psi, rel=1e-15, abs=0)
    assert c.Cy_theta == pytest.approx(c.Cz_psi, rel=1e-15, abs=0)
    assert c.Cm_theta == pytest.approx(c.Cn_psi, rel=1e-15, abs=0)
    assert c.Cn_theta == pytest.approx(-c.Cm_psi, rel=1e-15, abs=0)
    assert c.Cz_q == pytest.approx(-c.Cy_r, rel=1e-15, abs=0)
    assert c.Cy_q == pytest.approx(c.Cz_r, rel=1e-15, abs=0)
    assert c.Cm_q == pytest.approx(c.Cn_r, rel=1e-15, abs=0)
    assert c.Cn_q == pytest.approx(-c.Cm_r, rel=1e-15, abs=0)


def test_rodden_rose_roundtrip_and_sign_mapping(ref):
    prop, op = ref
    hr = houbolt_reed(prop, op, theodorsen=True)
    kw = dict(dynamic_pressure=op.dynamic_pressure, tip_radius=prop.tip_radius, airspeed=op.airspeed)
    K, D = matrices_from_rodden_rose(hr.coefficients, **kw)
    # round-off: observed 1.8e-16 and 1.4e-16 relative; 2e-15
    np.testing.assert_allclose(K[np.ix_(IN_PLANE, IN_PLANE)], hr.K[np.ix_(IN_PLANE, IN_PLANE)], rtol=2e-15)
    np.testing.assert_allclose(D[np.ix_(IN_PLANE, IN_PLANE)], hr.D[np.ix_(IN_PLANE, IN_PLANE)], rtol=2e-15)
    # x aft, y starboard, z up (180 deg about y): normal force and yaw flip, relations survive
    flip = {"Fz": -1, "Mz": -1, "z": -1, "psi": -1}
    c2 = rodden_rose_coefficients(hr.K, hr.D, signs=flip, **kw)
    c = hr.coefficients
    assert c2.Cz_theta == -c.Cz_theta and c2.Cy_theta == c.Cy_theta and c2.Cn_psi == c.Cn_psi
    assert c2.Cz_theta == pytest.approx(-c2.Cy_psi, rel=1e-15, abs=0)
    assert c2.Cn_theta == pytest.approx(-c2.Cm_psi, rel=1e-15, abs=0)
    K2, D2 = matrices_from_rodden_rose(c2, signs=flip, **kw)
    # observed 0 (sign flips are exact)
    np.testing.assert_allclose(K2, K, rtol=1e-15, atol=0)
    np.testing.assert_allclose(D2, D, rtol=1e-15, atol=0)
    with pytest.raises(ValueError, match="unknown label"):
        rodden_rose_coefficients(hr.K, hr.D, signs={"Mx": -1}, **kw)
    with pytest.raises(ValueError, match=r"\+1 or -1"):
        rodden_rose_coefficients(hr.K, hr.D, signs={"Fz": 2}, **kw)
    with pytest.raises(TypeError, match="RoddenRoseCoefficients"):
        matrices_from_rodden_rose({"Cz_theta": 1.0}, **kw)


def _integrals(lam, x0=0.0, h=0.0):
    """int_x0^1 x^m / sqrt(lam^2 + x^2) dx for m = 0, 2, 4 (tables of integrals); with h > 0,
    minus the leading Euler-Maclaurin error of the midpoint rule of step h,
    (h^2 / 24) (f'(1) - f'(x0)), i.e. the prediction of the midpoint sum to O(h^4)."""
    def prim(x):
        s = math.sqrt(lam**2 + x**2)
        i0 = math.asinh(x / lam)
        i2 = 0.5 * (x * s - lam**2 * i0)
        i4 = (x**3 / 4 - 3 * lam**2 * x / 8) * s + 3 * lam**4 / 8 * i0
        return np.array([i0, i2, i4])

    def slope(x):  # d/dx of x^m / s for m = 0, 2, 4
        s = math.sqrt(lam**2 + x**2)
        return np.array([m * x ** max(m - 1, 0) / s - x ** (m + 1) / s**3 for m in (0, 2, 4)])

    return prim(1.0) - prim(x0) - h**2 / 24 * (slope(1.0) - slope(x0))


def _closed_form_coefficients(N, c, R, a, lam, x0=0.0, h=0.0):
    """Strip-theory coefficients of a constant-chord rotor (no Theodorsen), integrated
    analytically: sigma = N c / (pi R); h as in _integrals."""
    I0, I2, I4 = _integrals(lam, x0, h)
    sigma = N * c / (math.pi * R)
    return {
        "Cz_theta": -0.5 * sigma * a * lam * I0,
        "Cn_theta": -0.25 * sigma * a * I2,
        "Cy_q": -0.5 * sigma * a * I2,
        "Cm_q": -0.25 * sigma * a * I4 / lam,
        "Cy_v": -0.5 * sigma * a * lam * I0,
    }


def test_coefficients_against_closed_form_integrals_zero_hub_radius():
    V, Om, R = reference.AIRSPEED, reference.ROTOR_SPEED, 1.0
    lam = V / (Om * R)
    n_s = 4000
    prop = Propeller(n_blades=3, tip_radius=R, hub_radius=0.0, chord=0.2, n_strips=n_s,
                     design_advance_ratio=lam)
    c = houbolt_reed(prop, OperatingPoint(V, Om), theodorsen=False).coefficients.as_dict()
    exact = _closed_form_coefficients(3, 0.2, R, prop.lift_slope, lam)
    for name, val in exact.items():
        # midpoint rule on a smooth integrand: relative error ~ h^2 |f'(1) - f'(0)| / (24 |I|)
        # < 1e-7 for h = 1/4000 (observed 3.8e-8: the estimate is the tolerance)
        assert c[name] == pytest.approx(val, rel=1e-7), name


def test_reference_coefficients_magnitude_against_closed_form(ref):
    prop, op = ref
    c = houbolt_reed(prop, op, theodorsen=False).coefficients.as_dict()
    lam = reference.ADVANCE_RATIO
    x0, h = prop.hub_radius / prop.tip_radius, prop.strip_width / prop.tip_radius
    exact = _closed_form_coefficients(3, reference.CHORD, prop.tip_radius, prop.lift_slope, lam, x0)
    predicted = _closed_form_coefficients(3, reference.CHORD, prop.tip_radius, prop.lift_slope, lam,
                                          x0, h)
    for name, val in exact.items():
        # 8 midpoint strips (h = 0.1) differ from the exact integrals by up to 0.6 % (Cm_q,
        # the r^4 integral); the Euler-Maclaurin term h^2 (f'(1) - f'(x0)) / 24 predicts that
        # difference up to the O(h^4) remainder 7 h^4 |f'''(1) - f'''(x0)| / 5760 ~ 1e-6 of
        # the integrals (observed 6.0e-3 and 1.9e-6), so the corrected prediction must agree to
        # 1e-5 (the 1 % bound on the uncorrected sums is the physical claim)
        assert c[name] == pytest.approx(val, rel=1e-2), name
        assert c[name] == pytest.approx(predicted[name], rel=1e-5, abs=0), name


# ----------------------------------------------------------------------------------------
# 4. Theodorsen correction: time-domain checks of the rotating-to-fixed mapping
# ----------------------------------------------------------------------------------------
def _single_strip_propeller():
    return Propeller(n_blades=3, tip_radius=1.0, hub_radius=0.2, chord=0.2, n_strips=1,
                     design_advance_ratio=reference.ADVANCE_RATIO)


def _blade0_linear_alpha(prop, op, j, rate, times, h=1e-20):
    """d alpha / d X_j (or X'_j) of blade 0 at the given times, by complex step."""
    e = np.zeros(6, dtype=complex)
    e[j] = 1j * h
    z = np.zeros(6, dtype=complex)
    az = op.rotor_speed * np.asarray(times)
    X, Xd = (z, e) if rate else (e, z)
    alpha = np.array([strip_state(prop, op, X, Xd, np.array([a]))[0][0, 0] for a in az])
    return alpha.imag / h


def _fixed_frame_mean_loads(prop, op, times, alpha_e):
    """N times the revolution mean of blade 0's hub loads for a perturbation angle alpha_e(t)
    at the windmilling steady state (force = dL times the steady lift direction)."""
    r, c = prop.strip_radii[0], prop.chords[0]
    V, Om = op.airspeed, op.rotor_speed
    W2 = V**2 + (Om * r) ** 2
    phi0 = math.atan2(V, Om * r)
    a = Om * np.asarray(times)
    e_r = np.stack([0 * a, np.cos(a), np.sin(a)], axis=1)
    e_t = np.stack([0 * a, -np.sin(a), np.cos(a)], axis=1)
    dL = 0.5 * op.density * W2 * c * prop.lift_slope * alpha_e * prop.strip_width
    f = dL[:, None] * (math.cos(phi0) * EX[None, :] - math.sin(phi0) * e_t)
    m = np.cross(r * e_r, f)
    return prop.n_blades * np.concatenate([f, m], axis=1).mean(axis=0)


CASES = [("theta", False), ("psi", False), ("y", True), ("z", True), ("theta", True), ("psi", True)]


def test_theodorsen_mixing_matches_lagged_lift_time_domain():
    prop, op = _single_strip_propeller(), reference.operating_point()
    hr = houbolt_reed(prop, op, theodorsen=True)
    T = 2 * np.pi / op.rotor_speed
    M = 32
    times = np.arange(M) * T / M
    k = op.rotor_speed * prop.chords[0] / 2 / math.hypot(op.airspeed, op.rotor_speed * prop.strip_radii[0])
    C = theodorsen(k)
    for dof, rate in CASES:
        j = HUB_DOFS.index(dof)
        alpha = _blade0_linear_alpha(prop, op, j, rate, times)
        spec = np.fft.fft(alpha)
        # the angle of attack of a quasi-static hub perturbation is a pure 1/rev signal
        # (observed 1.8e-16 of the 1/rev line; 2e-15)
        assert np.max(np.abs(spec[2:-1])) < 2e-15 * np.max(np.abs(spec))
        # exact Theodorsen response at the blade frequency +Omega (and its conjugate at -Omega)
        spec_e = spec.copy()
        spec_e[1] *= C
        spec_e[-1] *= np.conj(C)
        alpha_e = np.fft.ifft(spec_e).real
        loads = _fixed_frame_mean_loads(prop, op, times, alpha_e)
        col = (hr.D if rate else hr.K)[:, j]
        # discrete means of products of 1st harmonics on 32 samples are exact: round-off only,
        # observed 4.8e-16 of the column; 5e-15
        np.testing.assert_allclose(loads, col, rtol=0, atol=5e-15 * _scale(col), err_msg=f"{dof} {rate}")


def test_jones_mixing_matches_integrated_wagner_states():
    prop, op = _single_strip_propeller(), reference.operating_point()
    hr = houbolt_reed(prop, op, theodorsen="jones")
    V, Om = op.airspeed, op.rotor_speed
    r, c = prop.strip_radii[0], prop.chords[0]
    W = math.hypot(V, Om * r)
    rate_scale = 2 * W / c  # d tau / d t
    T = 2 * np.pi / Om
    fit_t = np.linspace(0, T, 9, endpoint=False)
    for dof, rate in CASES:
        j = HUB_DOFS.index(dof)
        alpha = _blade0_linear_alpha(prop, op, j, rate, fit_t)
        # alpha(t) = p cos(Omega t) + s sin(Omega t), checked to round-off (observed 4.6e-16)
        basis = np.stack([np.cos(Om * fit_t), np.sin(Om * fit_t)], axis=1)
        (p, s), *_ = np.linalg.lstsq(basis, alpha, rcond=None)
        assert np.max(np.abs(basis @ [p, s] - alpha)) < 5e-15 * np.max(np.abs(alpha))

        def rhs(t, z, p=p, s=s):
            al = p * np.cos(Om * t) + s * np.sin(Om * t)
            return rate_scale * np.array(
                [JONES_B1 * (JONES_A1 * al - z[0]), JONES_B2 * (JONES_A2 * al - z[1])]
            )

        # slowest lag state decays at rate_scale * b1 ~ 60 1/s: after 14 revolutions (0.61 s)
        # the start-up transient is below 1e-15
        t_end = 14 * T
        sol = solve_ivp(rhs, (0.0, t_end), [0.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14,
                        dense_output=True)
        times = t_end - T + np.arange(32) * T / 32
        z = sol.sol(times)
        al = p * np.cos(Om * times) + s * np.sin(Om * times)
        alpha_e = (1 - JONES_A1 - JONES_A2) * al + z[0] + z[1]
        loads = _fixed_frame_mean_loads(prop, op, times, alpha_e)
        col = (hr.D if rate else hr.K)[:, j]
        # integration tolerance 1e-12 relative on O(1) lag states: observed 2.5e-13 of the
        # column; 2e-12 = 8x
        np.testing.assert_allclose(loads, col, rtol=0, atol=2e-12 * _scale(col), err_msg=f"{dof} {rate}")


def test_theodorsen_recovers_quasi_steady_as_k_vanishes():
    c = 1e-10  # tiny chord: k = Omega c / (2 W) ~ 6e-11
    prop = Propeller(n_blades=3, tip_radius=1.0, hub_radius=0.2, chord=c, n_strips=8,
                     design_advance_ratio=reference.ADVANCE_RATIO)
    op = reference.operating_point()
    qs = houbolt_reed(prop, op, theodorsen=False)
    for option in (True, "jones"):
        th = houbolt_reed(prop, op, theodorsen=option)
        k = th.reduced_frequency
        # |C(k) - 1| <= k (|ln(k/2)| + 2) for small k (|C_J - 1| <= k (A1/b1 + A2/b2) ~ 5 k):
        # an analytic bound, not a tolerance (the matrices use 65 % and 42 % of it)
        bound = np.max(k * (np.abs(np.log(k / 2)) + 6))
        assert bound < 1e-8
        np.testing.assert_allclose(th.K, qs.K, rtol=0, atol=bound * _scale(qs.K))
        np.testing.assert_allclose(th.D, qs.D, rtol=0, atol=bound * _scale(qs.D))
    # and C(k_j) per strip is what was used
    th = houbolt_reed(reference.propeller(), op, theodorsen=True)
    np.testing.assert_allclose(th.lift_deficiency_values, theodorsen(th.reduced_frequency), rtol=1e-15)
    jo = houbolt_reed(reference.propeller(), op, theodorsen="jones")
    np.testing.assert_allclose(
        jo.lift_deficiency_values, jones_lift_deficiency(jo.reduced_frequency), rtol=1e-15
    )


# ----------------------------------------------------------------------------------------
# API: transfer, state space, TransferMatrix
# ----------------------------------------------------------------------------------------
def test_transfer_and_hub_state_space(ref):
    prop, op = ref
    hr = houbolt_reed(prop, op)
    assert isinstance(hr, HouboltReedDerivatives)
    assert isinstance(hr.coefficients, RoddenRoseCoefficients)
    omega = np.linspace(0, 600, 7)
    H = hr.transfer(omega)
    assert H.shape == (7, 6, 6)
    np.testing.assert_array_equal(H[3], hr.K + 1j * omega[3] * hr.D)
    ss = hr.hub_state_space()
    assert ss.n_states == 0 and ss.inputs == HUB_DOFS and ss.outputs == HUB_LOADS
    np.testing.assert_allclose(ss.transfer(omega), H, rtol=1e-15, atol=0)
    np.testing.assert_allclose(hr.transfer_s([1.5 + 2j])[0], hr.K + (1.5 + 2j) * hr.D, rtol=1e-15)
    assert not hr.K.flags.writeable
    with pytest.raises(ValueError):
        hr.transfer(np.array([]))


def test_transfer_matrix(ref):
    prop, op = ref
    hr = houbolt_reed(prop, op)
    omega = np.linspace(0, 500, 11)
    tm = hr.transfer_matrix(omega)
    assert isinstance(tm, TransferMatrix)
    np.testing.assert_allclose(tm.H, hr.transfer(omega), rtol=0, atol=0)
    assert tm.operating_point == op
    assert tm.provenance["method"] == "houbolt-reed"
    assert tm.provenance["settings"]["lift_deficiency"] == "theodorsen"


# ----------------------------------------------------------------------------------------
# 5. validation
# ----------------------------------------------------------------------------------------
def test_validation_errors(ref):
    prop, op = ref
    with pytest.raises(ValueError, match="rotor_speed"):
        houbolt_reed(prop, OperatingPoint(airspeed=100.0, rotor_speed=0.0))
    with pytest.raises(ValueError, match="airspeed"):
        houbolt_reed(prop, OperatingPoint(airspeed=0.0, rotor_speed=100.0))
    two = Propeller(n_blades=2, tip_radius=1.0, hub_radius=0.2, chord=0.2,
                    design_advance_ratio=reference.ADVANCE_RATIO)
    with pytest.raises(ValueError, match="n_blades"):
        houbolt_reed(two, op)
    with pytest.raises(TypeError, match="propeller"):
        houbolt_reed("prop", op)
    with pytest.raises(TypeError, match="op"):
        houbolt_reed(prop, (100.0, 144.0))
    with pytest.raises(ValueError, match="theodorsen"):
        houbolt_reed(prop, op, theodorsen="pade")


def test_assumption_warnings(ref):
    _, op = ref
    with pytest.warns(AssumptionWarning, match="not windmilling"):
        houbolt_reed(reference.propeller(incidence_deg=5.0), op)
    with pytest.warns(AssumptionWarning, match="not windmilling"):
        houbolt_reed(reference.propeller(), OperatingPoint(airspeed=80.0, rotor_speed=reference.ROTOR_SPEED))
    drag = Propeller(n_blades=3, tip_radius=1.0, hub_radius=0.2, chord=0.2,
                     design_advance_ratio=reference.ADVANCE_RATIO, drag_coefficient=0.01)
    with pytest.warns(AssumptionWarning, match="profile drag"):
        houbolt_reed(drag, op)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        hr = houbolt_reed(reference.propeller("flap"), op)  # blade model only used for geometry
        assert np.max(np.abs(hr.steady_incidence)) < 1e-15  # observed 1.1e-16 rad


def test_theodorsen_stiffness_close_at_low_frequency_deviation_peaks_near_rotor_frequency():
    """Houbolt-Reed with Theodorsen against the exact Wagner spectra (independent paths: closed
    form with C(k) at the 1/rev reduced frequency vs the multi-blade linearisation of the
    Wagner-state model). At low frequency the stiffness terms agree to a few per cent
    (measured: direct terms up to 0.25 %, the lag cross terms Fy/theta, My/theta 5.5 %;
    Jones's fit differs from C(k) by up to 2 %; the 1 % and 8 % limits are physical claims,
    not numerical tolerances). Away from zero frequency the
    blades see the hub motion at |omega -/+ Omega| instead of Omega: the real-part (stiffness)
    deviation of the direct terms is largest near the rotor frequency (measured 18-23 % at
    24-25 Hz for Omega = 23 Hz) and falls again above it."""
    from whirlrom import reference
    from whirlrom.model import PropellerModel

    prop = reference.propeller("rigid")
    op = reference.operating_point()
    w = np.linspace(0.0, 2 * np.pi * 90.0, 901)
    He = PropellerModel(prop, "wagner").linearize(op).transfer(w)
    hr = houbolt_reed(prop, op, theodorsen=True)
    Hh = hr.transfer(w)
    direct = [(2, 4), (1, 5), (5, 4), (4, 5)]  # Fz/theta, Fy/psi, Mz/theta, My/psi
    cross = [(1, 4), (4, 4), (5, 5)]  # Fy/theta, My/theta, Mz/psi (from the lift lag only)
    for i, j in direct:
        assert abs(hr.K[i, j] - He[0, i, j].real) <= 0.01 * abs(He[0, i, j])
    for i, j in cross:
        assert abs(hr.K[i, j] - He[0, i, j].real) <= 0.08 * abs(He[0, i, j])
    f_rotor = op.rotor_speed / (2 * np.pi)
    for i, j in direct:
        dev = np.abs((Hh[:, i, j] - He[:, i, j]).real) / abs(He[0, i, j])
        f_peak = w[np.argmax(dev)] / (2 * np.pi)
        assert abs(f_peak - f_rotor) <= 0.2 * f_rotor, (i, j, f_peak)
        assert dev[-1] < 0.5 * dev.max()  # it falls again beyond the rotor frequency
