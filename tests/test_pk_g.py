"""pk- and g-method on tabulated spectra against exact eigenproblems and closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq, linear_sum_assignment

from whirlrom import reference
from whirlrom.coupling import CoupledSystem
from whirlrom.hub_model import HubStateSpace
from whirlrom.labels import HUB_DOFS, HUB_LOADS
from whirlrom.model import PropellerModel
from whirlrom.propeller import OperatingPoint
from whirlrom.solvers import (
    FrequencyResponse,
    g_method,
    generalised_aero_matrix,
    pk_solve,
    pk_sweep,
)
from whirlrom.structure import ModalStructure, Pylon2DOF
from whirlrom.transfer_matrix import TransferMatrix as TM

INS = ("y", "z", "theta", "psi")
OUTS = ("Fy", "Fz", "My", "Mz")
OMEGA = np.linspace(0.0, 2 * math.pi * 90.0, 1101)  # the band of docs/conventions.md#reference-case


class Spectra:
    """Tabulated H with piecewise-linear interpolation of the real and imaginary parts (exact
    for spectra linear in w): a second table besides TransferMatrix's cubic spline."""

    def __init__(self, omega, H, inputs, outputs):
        self.omega = np.asarray(omega, float)
        self.H = np.asarray(H, complex)
        self.inputs, self.outputs = tuple(inputs), tuple(outputs)

    def transfer(self, omega):
        w = np.atleast_1d(np.asarray(omega, float))
        if np.any(w < self.omega[0] - 1e-9) or np.any(w > self.omega[-1] + 1e-9):
            raise ValueError("frequency outside the tabulated band")
        k = np.clip(np.searchsorted(self.omega, w) - 1, 0, self.omega.size - 2)
        t = (w - self.omega[k]) / (self.omega[k + 1] - self.omega[k])
        return self.H[k] + t[:, None, None] * (self.H[k + 1] - self.H[k])

    @classmethod
    def of(cls, hub: HubStateSpace, omega=OMEGA):
        return cls(omega, hub.transfer(omega), hub.inputs, hub.outputs)


def static_model(D0, D1, inputs=INS, outputs=OUTS):
    p, m = len(outputs), len(inputs)
    return HubStateSpace(np.zeros((0, 0)), np.zeros((3, 0, m)), np.zeros((p, 0)),
                         np.stack([D0, D1, np.zeros((p, m))]), inputs=inputs, outputs=outputs)


def lag_model(rotor_speed, cc=1.0, dd=1.0, beta_c=0.5):
    """Whirl-flutter-like hub model with one aerodynamic lag state (see test_coupled_system)."""
    V = reference.ADVANCE_RATIO * rotor_speed
    q = 0.5 * 1.225 * V**2 * math.pi
    beta = beta_c * V
    D0, D1 = np.zeros((4, 4)), np.zeros((4, 4))
    D0[3, 2] = -cc * q
    D1[2, 2] = D1[3, 3] = -dd * q / V
    D0[0, 3], D0[1, 2] = 0.1 * q, -0.1 * q
    B = np.zeros((3, 1, 4))
    B[0, 0, 3] = beta
    C = np.zeros((4, 1))
    C[2, 0] = cc * q
    return HubStateSpace(np.array([[-beta]]), B, C, np.stack([D0, D1, np.zeros((4, 4))]),
                         inputs=INS, outputs=OUTS, states=("lag",))


def companion_eigs(M, D, K):
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    return np.linalg.eig(A)[0]


def nearest_error(found, exact):
    """max relative distance of each found root to its optimally assigned exact root."""
    C = np.abs(found[:, None] - exact[None, :])
    r, c = linear_sum_assignment(C)
    return float(np.max(C[r, c] / np.abs(exact[c])))


def _quasi_steady_case(seed=11, scale=1.0):
    """Pylon + random quasi-steady H(s) = K_a + s D_a with strongly damped/unstable modes."""
    rng = np.random.default_rng(seed)
    p = Pylon2DOF.from_frequencies(0.8, 40.0, 35.0, 4.0, 5.0, damping_ratio=0.02,
                                   polar_inertia=2.0)
    Ka = rng.normal(size=(4, 4)) * 4e3 * scale
    Da = rng.normal(size=(4, 4)) * 150.0 * scale
    return p, static_model(Ka, Da), Ka, Da


def test_models_and_tables_satisfy_the_protocol():
    assert isinstance(Spectra.of(lag_model(50.0)), FrequencyResponse)
    assert isinstance(lag_model(50.0), FrequencyResponse)
    assert isinstance(TM.from_model(lag_model(50.0), OMEGA), FrequencyResponse)


@pytest.mark.parametrize("seed, scale", [(11, 1.0), (4, 2.0), (2, 3.0)])
def test_pk_and_g_exact_for_aerodynamics_linear_in_s(seed, scale):
    """(i) H(s) = K_a + s D_a: Q_R + (Q_I / w) p and the first-order expansion are exact, so
    pk and g return eigenvalues of M s^2 + (D - P^T D_a P) s + K - P^T K_a P at any damping."""
    p, hub, Ka, Da = _quasi_steady_case(seed, scale)
    om = 110.0
    op = reference.operating_point(om)
    rows = [HUB_DOFS.index(d) for d in INS]
    P = p.Phi[rows]
    exact = companion_eigs(p.M, p.D(om) - P.T @ Da @ P, p.K - P.T @ Ka @ P)
    zeta_exact = -exact.real / np.abs(exact)
    assert np.max(np.abs(zeta_exact)) > 0.07  # the case really is far from zero damping
    tm = Spectra.of(hub)
    pk = pk_solve(p, tm, op)
    assert pk.diagnostics["converged"].all()
    # Q_I / w = D_a at every w, so the converged frequency does not enter: eigen-solver
    # round-off only, observed 6.6e-16 (pk) and 9.7e-16 (g); 1e-14 = 10x
    assert nearest_error(pk.eigenvalues, exact) < 1e-14
    g = g_method(p, tm, op)
    upper = exact[exact.imag > 0]
    assert g.eigenvalues.size == upper.size
    assert nearest_error(g.eigenvalues, upper) < 1e-14
    assert g.damping_ratio == pytest.approx(-g.eigenvalues.real / np.abs(g.eigenvalues))


def test_pk_and_g_aperiodic_roots_use_the_zero_frequency_limit():
    """A strong negative aerodynamic stiffness makes one mode aperiodic (divergence): pk
    converges to w = 0 with Q_I/w -> dQ_I/dw(0), the g-method finds the real roots at w = 0."""
    p = Pylon2DOF.from_frequencies(0.5, 40.0, 40.0, 4.0, 6.0, damping_ratio=0.05)
    Ka = np.zeros((4, 4))
    Ka[2, 2] = 1.2 * p.stiffness_pitch  # My = +k theta: statically unstable pitch
    Da = np.zeros((4, 4))
    Da[2, 2] = -30.0
    Da[3, 3] = -20.0
    op = OperatingPoint(50.0, 80.0)
    rows = [HUB_DOFS.index(d) for d in INS]
    P = p.Phi[rows]
    exact = companion_eigs(p.M, p.D(op.rotor_speed) - P.T @ Da @ P, p.K - P.T @ Ka @ P)
    real_roots = exact[np.abs(exact.imag) < 1e-9]
    assert real_roots.size == 2 and real_roots.real.max() > 0
    tm = Spectra.of(static_model(Ka, Da))
    pk = pk_solve(p, tm, op)
    assert pk.diagnostics["converged"].all()
    i = int(np.argmin(np.abs(pk.eigenvalues.imag)))
    assert pk.eigenvalues[i].imag == 0.0
    # round-off (observed 0, 3.7e-16 and 2.4e-17 below); 1e-14
    assert nearest_error(pk.eigenvalues, exact) < 1e-14
    assert pk.labels[i] == "theta (aperiodic)"
    assert np.isinf(pk.g[i])
    g = g_method(p, tm, op)
    ap = g.eigenvalues[g.diagnostics["crossing"] == 0]
    assert ap.size == 2 and nearest_error(ap, real_roots) < 1e-14
    osc = g.eigenvalues[g.diagnostics["crossing"] != 0]
    assert nearest_error(osc, exact[exact.imag > 1e-9]) < 1e-14


def _flutter_speed(zeta_of, lo=30.0, hi=70.0):
    return brentq(zeta_of, lo, hi, xtol=1e-11, rtol=1e-14)


@pytest.mark.parametrize("table, tol, tol_freq", [
    # linear interpolation of the 0.51 rad/s table: error h^2 |H''| / 8; observed 9.1e-6 on the
    # rotor speed and 1.0e-6 on the frequency
    ("linear", 3e-5, 5e-6),
    # whirlrom TransferMatrix, cubic spline: error ~ h^4 |H''''| / 384; observed 1.4e-10 and
    # 9.8e-12
    ("TransferMatrix", 1e-9, 5e-11),
    # the HubStateSpace itself (no table): exact at zero damping, only the pk convergence
    # tolerance (1e-10) and Brent's xtol remain; observed 2.1e-12 (pk) and 8.9e-16 (g) on the
    # rotor speed, 1.0e-13 and 1.1e-16 on the frequency
    ("model", 1e-11, 5e-13),
])
def test_flutter_point_of_lag_model_agrees_with_state_space(table, tol, tol_freq):
    """(ii) One aerodynamic lag state: pk and g are exact at zero damping, so the backward-whirl
    flutter rotor speed and frequency agree with the coupled state-space eigenproblem up to
    the interpolation error of the table (none for the model itself)."""
    p = reference.pylon()
    make = {"linear": Spectra.of, "TransferMatrix": lambda hub: TM.from_model(hub, OMEGA),
            "model": lambda hub: hub}[table]
    g_grid = OMEGA if table == "model" else None

    def zeta_exact(om):
        cs = CoupledSystem(p, lag_model(om), reference.operating_point(om))
        return cs.structural_modes().by_label("backward whirl")

    def pk_root(om):
        r = pk_solve(p, make(lag_model(om)), reference.operating_point(om))
        return r.eigenvalues[r.labels.index("backward whirl")]

    def g_root(om):
        r = g_method(p, make(lag_model(om)), reference.operating_point(om), omega=g_grid)
        return r.eigenvalues[r.labels.index("backward whirl")]

    om_ss = _flutter_speed(lambda om: zeta_exact(om).damping_ratio[0])
    om_pk = _flutter_speed(lambda om: -pk_root(om).real)
    om_g = _flutter_speed(lambda om: -g_root(om).real)
    w_ss = zeta_exact(om_ss).omega[0]
    assert om_pk == pytest.approx(om_ss, rel=tol, abs=0)
    assert om_g == pytest.approx(om_ss, rel=tol, abs=0)
    assert pk_root(om_pk).imag == pytest.approx(w_ss, rel=tol_freq, abs=0)
    assert g_root(om_g).imag == pytest.approx(w_ss, rel=tol_freq, abs=0)
    # away from flutter both are approximations; the g-method's first-order expansion is
    # closer than pk's. Observed at om = 120 rad/s (zeta ~ -0.2): pk |dp|/|p| = 1.02e-2,
    # g 1.04e-3 (properties of the methods, not tolerances: bounds at 2x and 1/5 of pk's)
    om = 120.0
    ex = zeta_exact(om).eigenvalues[0]
    dpk = abs(pk_root(om) - ex) / abs(ex)
    dg = abs(g_root(om) - ex) / abs(ex)
    assert dg < dpk / 5 and dpk < 0.02, (dg, dpk)


@pytest.mark.parametrize("om", [0.0, 50.0, reference.ROTOR_SPEED, 170.0])
def test_zero_aerodynamics_whirl_closed_form(om):
    """(iii) ``docs/verification.md#the-ladder`` rung 6 with zero spectra (density 0): pk and the
    state space both give w = -+ J_p Omega / (2 I) + sqrt((J_p Omega / (2 I))^2 + K / I)."""
    p = reference.pylon()
    op = OperatingPoint(reference.ADVANCE_RATIO * om, om, density=0.0)
    zero = Spectra(OMEGA, np.zeros((OMEGA.size, 6, 6)), HUB_DOFS, HUB_LOADS)
    a = p.polar_inertia * om / (2 * p.inertia_pitch)
    r = math.sqrt(a * a + p.stiffness_pitch / p.inertia_pitch)
    closed = np.array([r - a, r + a])
    pk = pk_solve(p, zero, op)
    # round-off of a 4x4 eigenproblem (pk is exact without aerodynamics): observed 4.0e-16;
    # 5e-15 = 12x
    assert np.sort(pk.omega) == pytest.approx(closed, rel=5e-15, abs=0)
    assert pk.damping_ratio == pytest.approx([0, 0], abs=1e-15)  # observed 3e-48
    cs = CoupledSystem(p, None, op)
    assert np.sort(cs.structural_modes().omega) == pytest.approx(closed, rel=5e-15, abs=0)
    g = g_method(p, zero, op)
    assert np.sort(g.eigenvalues.imag) == pytest.approx(closed, rel=5e-15, abs=0)
    if om > 0:
        assert pk.labels[int(np.argmin(pk.omega))] == "backward whirl"
    else:  # isotropic pylon at rest: a repeated root, one mode per DOF
        assert sorted(pk.labels) == ["psi", "theta"]


def test_hysteretic_damping_in_pk_and_g_closed_forms():
    """SDOF-like pylon without aerodynamics, complex stiffness K (1 + i g).
    pk: m p^2 + (g k / w) p + k = 0 at its fixed point w = Im p gives
    w^2 = (k/m) (1 + sqrt(1 - g^2)) / 2 and g_pk = 2 Re p / w = -2 g / (1 + sqrt(1 - g^2)).
    g-method: the expansion is exact (constant hysteretic term), s = i sqrt(k/m) sqrt(1 + i g)."""
    gs = 0.08
    p = Pylon2DOF.from_frequencies(0.8, 40.0, 40.0, 4.0, 6.0).replace(structural_damping=gs)
    zero = Spectra(OMEGA, np.zeros((OMEGA.size, 4, 4)), INS, OUTS)
    op = OperatingPoint(0.0, 0.0)
    pk = pk_solve(p, zero, op)
    g = g_method(p, zero, op)
    for kk in (p.stiffness_pitch, p.stiffness_yaw):
        b = kk / 40.0
        w = math.sqrt(b * (1 + math.sqrt(1 - gs**2)) / 2)
        j = int(np.argmin(np.abs(pk.omega - w)))
        # observed 2.5e-15 (omega), 1.5e-12 (g: the pk fixed point's convergence), 2.9e-17
        assert pk.omega[j] == pytest.approx(w, rel=3e-14, abs=0)
        assert pk.g[j] == pytest.approx(-2 * gs / (1 + math.sqrt(1 - gs**2)), rel=1e-11, abs=0)
        s = 1j * np.sqrt(b) * np.sqrt(1 + 1j * gs)
        i = g.nearest(s)
        assert g.eigenvalues[i] == pytest.approx(s, rel=1e-14, abs=0)


def test_pk_sweep_follows_modes_through_flutter():
    p = reference.pylon()
    oms = np.linspace(20.0, 120.0, 11)
    spectra = [Spectra.of(lag_model(om)) for om in oms]
    ops = [reference.operating_point(om) for om in oms]
    sw = pk_sweep(p, spectra, ops)
    assert sw.eigenvalues.shape == (11, 2) and sw.converged.all()
    for k, om in enumerate(oms):
        cs = CoupledSystem(p, lag_model(om), ops[k])
        assert sw.labels[k] == sw.labels[0]
        bw = sw.labels[k].index("backward whirl")
        ex = cs.structural_modes().by_label("backward whirl").eigenvalues[0]
        # pk approximation away from zero damping (see the flutter test): observed 1.02e-2 at
        # the far end (a property of the method; bound at 2x)
        assert abs(sw.eigenvalues[k, bw] - ex) < 0.02 * abs(ex)
    bw = sw.labels[0].index("backward whirl")
    assert sw.damping_ratio[0, bw] > 0 > sw.damping_ratio[-1, bw]


def test_generalised_aero_matrix_and_label_checks():
    p = reference.pylon()
    hub = lag_model(60.0)
    tm = Spectra.of(hub)
    Q = generalised_aero_matrix(p, tm)
    rows = [HUB_DOFS.index(d) for d in INS]
    P = p.Phi[rows]
    loads_rows = [HUB_LOADS.index(f) for f in OUTS]
    assert loads_rows == rows  # conjugate loads line up with the DOFs here
    ref = np.einsum("pi,kpm,mj->kij", P, tm.H, P)
    assert Q == pytest.approx(ref, rel=1e-14, abs=1e-12)
    bad = Spectra(OMEGA, tm.H[:, :3, :3], ("y", "z", "theta"), ("Fy", "Fz", "My"))
    with pytest.raises(ValueError, match=r"inputs \['psi'\].*outputs \['Mz'\]"):
        pk_solve(p, bad, reference.operating_point(60.0))
    with pytest.raises(ValueError, match=r"inputs \['psi'\]"):
        g_method(p, bad, reference.operating_point(60.0))
    with pytest.raises(TypeError, match="spectra must provide"):
        pk_solve(p, object(), reference.operating_point(60.0))
    with pytest.raises(ValueError, match="transfer returned shape"):
        pk_solve(p, Spectra(OMEGA, tm.H[:, :, :3], INS, OUTS), reference.operating_point(60.0))
    with pytest.raises(ValueError, match="omega is required"):
        g_method(p, hub, reference.operating_point(60.0))


def test_modal_structure_in_pk():
    """A ModalStructure (3 DOFs, one of them not moving the hub) in pk, quasi-steady case."""
    M = np.diag([40.0, 35.0, 2.0])
    K = np.diag([2.5e4, 3.0e4, 4.0e4])
    Phi = np.zeros((6, 3))
    Phi[4, 0] = Phi[5, 1] = 1.0
    Phi[2, 0], Phi[1, 1] = -0.8, 0.8
    gyro = np.zeros((3, 3))
    gyro[0, 1], gyro[1, 0] = 2.0, -2.0
    s = ModalStructure(M, 0.001 * K, K, Phi, gyro=gyro, dofs=("pitch", "yaw", "local"))
    rng = np.random.default_rng(2)
    Ka, Da = rng.normal(size=(4, 4)) * 3e3, rng.normal(size=(4, 4)) * 50
    op = OperatingPoint(60.0, 90.0)
    rows = [HUB_DOFS.index(d) for d in INS]
    P = s.Phi[rows]
    exact = companion_eigs(s.M, s.D(90.0) - P.T @ Da @ P, s.K - P.T @ Ka @ P)
    pk = pk_solve(s, Spectra.of(static_model(Ka, Da)), op)
    # exact for aerodynamics linear in s: round-off, observed 1.7e-16; 1e-14
    assert nearest_error(pk.eigenvalues, exact) < 1e-14
    assert "local" in pk.labels


def test_operating_point_taken_from_the_spectra():
    p = reference.pylon()
    op = reference.operating_point(60.0)
    tm = TM.from_model(lag_model(60.0), OMEGA, operating_point=op)
    a = pk_solve(p, tm)
    b = pk_solve(p, tm, op)
    assert np.array_equal(a.eigenvalues, b.eigenvalues)
    assert np.array_equal(g_method(p, tm).eigenvalues, g_method(p, tm, op).eigenvalues)
    with pytest.raises(ValueError, match="op is required"):
        pk_solve(p, Spectra.of(lag_model(60.0)))
    with pytest.raises(TypeError, match="op must be"):
        g_method(p, tm, 60.0)


def test_reference_case_flutter_point_pk_g_vs_state_space():
    """Reference case (rigid massless blades, Wagner aerodynamics, reference pylon) on the
    constant-advance-ratio line: pk and g on the exact spectra tabulated over the design band
    (1101 samples, cubic-spline TransferMatrix) against the eigenproblem of the coupled exact
    linearisation (52 states). Tolerance: spline error ~ (h / |lag pole|)^4 / 384 ~ 1e-10 with
    h = 0.51 rad/s and the slowest Wagner poles near 30 rad/s; observed 2.9e-12 (pk) and
    3.3e-12 (g), asserted at 2e-11."""
    model = PropellerModel(reference.propeller("rigid"), aero="wagner")
    p = reference.pylon()

    def lin(om):
        return model.linearize(reference.operating_point(om))

    def bw(result):
        return result.damping_ratio[result.labels.index("backward whirl")]

    def tm(om):
        return TM.from_model(lin(om), OMEGA, operating_point=reference.operating_point(om))

    om_ss = _flutter_speed(lambda om: bw(CoupledSystem(p, lin(om)).structural_modes()), 40, 110)
    om_pk = _flutter_speed(lambda om: bw(pk_solve(p, tm(om))), 40, 110)
    om_g = _flutter_speed(lambda om: bw(g_method(p, tm(om))), 40, 110)
    assert om_pk == pytest.approx(om_ss, rel=2e-11, abs=0)
    assert om_g == pytest.approx(om_ss, rel=2e-11, abs=0)


def test_solvers_accept_any_frequency_response_model():
    """pk, g and cFRF take a HubStateSpace-like model directly (no table): Houbolt-Reed
    derivatives (K + s D, for which pk and g are exact at any damping) against the coupled
    eigenproblem of the same derivatives; a fitted ROM and a linearised propeller run too."""
    from whirlrom.identification import houbolt_reed
    from whirlrom.rational import fit_rom
    from whirlrom.solvers import cfrf_modes

    p = reference.pylon()
    om = 120.0
    op = reference.operating_point(om)
    hr = houbolt_reed(reference.propeller("rigid"), op, theodorsen=False)
    exact = CoupledSystem(p, hr, op).structural_modes()
    pk = pk_solve(p, hr)  # operating point from the derivatives
    assert pk.method == "pk" and pk.labels == exact.labels
    # tolerance: round-off of 4x4 eigenproblems (pk converges to 1e-10 but is exact here);
    # observed 0
    assert nearest_error(pk.eigenvalues, exact.eigenvalues) < 1e-12
    g = g_method(p, hr, omega=OMEGA[OMEGA < 200.0])
    # the expansion is exact for Q linear in s; observed 4.5e-15 (Brent on the table)
    assert nearest_error(g.eigenvalues, exact.eigenvalues) < 2e-14
    cf = cfrf_modes(p, hr, omega=OMEGA[1:])
    whirl = cf.take([cf.labels.index(lab) for lab in exact.labels])
    # vector fit of the exact coupled FRF of a 2-DOF system: observed 2.3e-15
    assert nearest_error(whirl.eigenvalues, exact.eigenvalues) < 1e-13

    # a ROM (pk_solve(pylon, rom) was a TypeError in 0.1): the model path against the same ROM
    # tabulated on the grid and interpolated (cubic spline, error ~ h^4 |d^4 H / d w^4| / 384);
    # observed 2.3e-11
    rom = fit_rom(TM.from_model(lag_model(om), OMEGA, operating_point=op))
    a = pk_solve(p, rom)
    b = pk_solve(p, rom.spectra(OMEGA))
    assert a.labels == b.labels
    assert nearest_error(a.eigenvalues, b.eigenvalues) < 1e-10
    with pytest.raises(ValueError, match="omega is required"):
        g_method(p, rom)

    # the linearised propeller itself (a HubStateSpace with metadata): rigid massless blades
    # in quasi-steady flow have no states, H = K + s D, so pk is exact against the coupled
    # eigenproblem (observed 0) and its table (observed 5e-16)
    lin = PropellerModel(reference.propeller("rigid"), "quasi-steady").linearize(op)
    a = pk_solve(p, lin)
    assert lin.n_states == 0
    assert nearest_error(a.eigenvalues, CoupledSystem(p, lin).structural_modes().eigenvalues) < 1e-12
    b = pk_solve(p, TM.from_model(lin, OMEGA, operating_point=op))
    assert nearest_error(a.eigenvalues, b.eigenvalues) < 1e-13
