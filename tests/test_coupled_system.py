"""CoupledSystem: the ROM-augmented eigenproblem checked against independent paths."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from whirlrom import reference
from whirlrom.coupling import CoupledSystem, connect_hub
from whirlrom.hub_model import HubStateSpace
from whirlrom.labels import HUB_DOFS, HUB_LOADS
from whirlrom.model import PropellerModel
from whirlrom.propeller import OperatingPoint
from whirlrom.structure import ModalStructure, Pylon2DOF
from whirlrom.warnings import AssumptionWarning

INS = ("y", "z", "theta", "psi")
OUTS = ("Fy", "Fz", "My", "Mz")


def static_model(D0, D1=None, D2=None, inputs=INS, outputs=OUTS):
    """Feed-through-only hub model F = D0 X + D1 X' + D2 X''."""
    p, m = len(outputs), len(inputs)
    D1 = np.zeros((p, m)) if D1 is None else D1
    D2 = np.zeros((p, m)) if D2 is None else D2
    return HubStateSpace(np.zeros((0, 0)), np.zeros((3, 0, m)), np.zeros((p, 0)),
                         np.stack([D0, D1, D2]), inputs=inputs, outputs=outputs)


def lag_model(rotor_speed, cc=1.0, dd=1.0, beta_c=0.5, mass=0.0):
    """Whirl-flutter-like model with one aerodynamic lag state (scales like q = rho V^2 / 2).

    Cross stiffness My <- lag(psi), Mz <- -theta (circulatory, destabilising the backward
    whirl), aerodynamic damping on theta', psi', small in-plane forces, optional hub mass.
    """
    V = reference.ADVANCE_RATIO * rotor_speed
    q = 0.5 * 1.225 * V**2 * math.pi
    beta = beta_c * V
    D0, D1, D2 = np.zeros((4, 4)), np.zeros((4, 4)), np.zeros((4, 4))
    D0[3, 2] = -cc * q
    D1[2, 2] = D1[3, 3] = -dd * q / max(V, 1e-12)
    D0[0, 3], D0[1, 2] = 0.1 * q, -0.1 * q
    D2[0, 0] = D2[1, 1] = -mass
    A = np.array([[-beta]])
    B = np.zeros((3, 1, 4))
    B[0, 0, 3] = beta
    C = np.zeros((4, 1))
    C[2, 0] = cc * q
    return HubStateSpace(A, B, C, np.stack([D0, D1, D2]), inputs=INS, outputs=OUTS,
                         states=("lag",))


def whirl_closed_form(jp, om, inertia, k):
    """``docs/verification.md#the-ladder`` rung 6: w = -+ J_p Omega/(2I) + sqrt((J_p Omega/(2I))^2 + K/I)."""
    a = jp * om / (2 * inertia)
    r = math.sqrt(a * a + k / inertia)
    return -a + r, a + r  # backward, forward


@pytest.mark.parametrize("om", [0.0, 30.0, reference.ROTOR_SPEED, 1.2 * reference.ROTOR_SPEED])
@pytest.mark.parametrize("zero_model", [False, True])
def test_no_aero_whirl_frequencies_closed_form(om, zero_model):
    p = reference.pylon()
    op = reference.operating_point(om) if om > 0 else OperatingPoint(0.0, 0.0)
    prop = None
    if zero_model:
        prop = static_model(np.zeros((6, 6)), inputs=HUB_DOFS, outputs=HUB_LOADS)
    cs = CoupledSystem(p, prop, op)
    wb, wf = whirl_closed_form(p.polar_inertia, om, p.inertia_pitch, p.stiffness_pitch)
    ms = cs.structural_modes()
    assert len(ms) == 2
    # eigenvalues of a 4x4 real matrix: round-off, observed 1.1e-15 relative (omega) and
    # 1.6e-16 (damping ratio); 1e-14 and 2e-15
    assert np.sort(ms.omega) == pytest.approx([wb, wf], rel=1e-14, abs=0)
    assert ms.damping_ratio == pytest.approx([0.0, 0.0], abs=2e-15)
    if om > 0:
        assert ms.labels[int(np.argmin(ms.omega))] == "backward whirl"
        assert ms.labels[int(np.argmax(ms.omega))] == "forward whirl"


def test_whirl_labels_match_time_domain_sense_of_rotation():
    """Independent check of the label rule: follow the real motion of each mode and measure
    the turning of the hub tilt (theta, psi) -- positive turning from +y to +z is the
    rotor's sense (+x)."""
    p = Pylon2DOF.from_frequencies(0.8, 40.0, 30.0, 4.0, 4.6, polar_inertia=2.0)
    om = 120.0
    cs = CoupledSystem(p, lag_model(om), reference.operating_point(om))
    ms = cs.structural_modes()
    for lam, u, label in zip(ms.eigenvalues, ms.shapes.T, ms.labels, strict=True):
        t = np.linspace(0, 2 * math.pi / lam.imag, 200)
        X = p.Phi @ u
        th = np.real(X[4] * np.exp(1j * lam.imag * t))
        ps = np.real(X[5] * np.exp(1j * lam.imag * t))
        # angle swept by the rotation vector (0, theta, psi) over one period
        ang = np.unwrap(np.arctan2(ps, th))
        sense = np.sign(ang[-1] - ang[0])
        assert label == ("forward whirl" if sense > 0 else "backward whirl")
    assert set(ms.labels) == {"forward whirl", "backward whirl"}


def _quadratic_eigs(M, D, K):
    """Eigenvalues of M s^2 + D s + K via the generalised (pencil) companion, no inversion."""
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -D]])
    B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
    return scipy.linalg.eigvals(A, B)


def _match(a, b):
    """max relative distance of two eigenvalue sets (optimal pairing)."""
    from scipy.optimize import linear_sum_assignment

    C = np.abs(a[:, None] - b[None, :])
    r, c = linear_sum_assignment(C)
    return float(np.max(C[r, c] / np.maximum(np.abs(a[r]), 1e-300)))


def test_quasi_steady_with_mass_feedthrough_equals_quadratic_problem():
    """H(s) = K_a + s D_a + s^2 M_a (no states): the coupled eigenvalues are those of
    (M - P^T M_a P) s^2 + (D - P^T D_a P) s + (K - P^T K_a P), solved as a pencil."""
    rng = np.random.default_rng(7)
    p = Pylon2DOF.from_frequencies(0.8, 40.0, 35.0, 4.0, 4.5, damping_ratio=0.01,
                                   polar_inertia=2.0)
    Ka, Da, Ma = rng.normal(size=(3, 4, 4)) * np.array([3e3, 30.0, 1.0])[:, None, None]
    om = 100.0
    cs = CoupledSystem(p, static_model(Ka, Da, Ma), reference.operating_point(om))
    rows = [HUB_DOFS.index(d) for d in INS]
    P = p.Phi[rows]
    ref = _quadratic_eigs(p.M - P.T @ Ma @ P, p.D(om) - P.T @ Da @ P, p.K - P.T @ Ka @ P)
    assert cs.n_states == 4
    # two eigen-solvers on a well-conditioned 4x4 problem: observed 3.6e-13; 3e-12 = 8x
    assert _match(cs.eigenvalues, ref) < 3e-12


def test_hub_point_mass_equals_structural_added_mass():
    """F = -m X'' on y and z (a point mass at the hub carried by the propeller model) is the
    same as adding m a^2 to both pylon inertias: closed-form whirl frequencies."""
    m = 3.0
    p = reference.pylon()
    D2 = np.zeros((4, 4))
    D2[0, 0] = D2[1, 1] = -m
    om = reference.ROTOR_SPEED
    cs = CoupledSystem(p, static_model(np.zeros((4, 4)), D2=D2), reference.operating_point(om))
    wb, wf = whirl_closed_form(p.polar_inertia, om, p.inertia_pitch + m * 0.8**2, p.stiffness_pitch)
    # round-off: observed 3.8e-16; 5e-15
    assert np.sort(cs.structural_modes().omega) == pytest.approx([wb, wf], rel=5e-15, abs=0)


@pytest.mark.parametrize("om", [20.0, 60.0, 140.0])
def test_lag_model_eigenvalues_are_roots_of_the_dynamic_stiffness(om):
    """Every coupled eigenvalue lambda makes M l^2 + D l + K - Phi^T H(l) Phi singular, with
    H(s) from HubStateSpace.transfer_s (resolvent path, independent of the state matrix)."""
    p = reference.pylon()
    hub = lag_model(om, mass=0.5)
    cs = CoupledSystem(p, hub, reference.operating_point(om))
    assert cs.n_states == 5
    conn = connect_hub(p.Phi, hub.inputs, hub.outputs)
    lam = cs.eigenvalues
    Q = conn.generalised(hub.transfer_s(lam))
    for li, Qi in zip(lam, Q, strict=True):
        Z = p.M * li**2 + p.D(om) * li + p.K - Qi
        s = np.linalg.svd(Z, compute_uv=False)
        # smallest singular value relative to the matrix scale, round-off: observed 1.7e-14;
        # 2e-13 = 12x
        assert s[-1] / s[0] < 2e-13
    labels = cs.mode_labels
    assert labels.count("propeller") == 1
    # the propeller mode is the real root near the lag pole -beta (observed exactly real)
    i = labels.index("propeller")
    assert abs(lam[i].imag) < 1e-14 * abs(lam[i])
    assert len(cs.structural_modes()) == 2


def test_structure_variants_agree():
    """Pylon2DOF and the same pylon as a ModalStructure give identical eigenvalues."""
    p = Pylon2DOF.from_frequencies(0.8, 40.0, 30.0, 4.0, 4.6, damping_ratio=0.02,
                                   polar_inertia=2.0)
    om = 80.0
    a = CoupledSystem(p, lag_model(om), reference.operating_point(om))
    b = CoupledSystem(p.to_modal(), lag_model(om), reference.operating_point(om))
    assert _match(a.eigenvalues, b.eigenvalues) < 1e-13
    # general modal structures are labelled by their dominant DOF
    assert set(b.structural_modes().labels) <= {"theta", "psi"}


def test_label_checks():
    p = reference.pylon()
    op = reference.operating_point()
    # missing input 'y' and output 'Mz'
    hub = static_model(np.zeros((3, 3)), inputs=("z", "theta", "psi"), outputs=("Fy", "Fz", "My"))
    with pytest.raises(ValueError, match=r"inputs \['y'\].*outputs \['Mz'\]"):
        CoupledSystem(p, hub, op)
    # a structure that does not move y (zero row) may use a model without it
    s = ModalStructure(np.eye(2), np.zeros((2, 2)), np.eye(2),
                       np.array([[0, 0], [0, 0], [1.0, 0], [0, 0], [0, 1.0], [0, 0]]))
    hub2 = static_model(np.zeros((2, 2)), inputs=("z", "theta"), outputs=("Fz", "My"))
    cs = CoupledSystem(s, hub2, OperatingPoint(10.0, 10.0))
    assert cs.eigenvalues.size == 4
    # models with extra DOFs the structure does not move are fine (x, phi of a 6x6 model)
    CoupledSystem(p, static_model(np.zeros((6, 6)), inputs=HUB_DOFS, outputs=HUB_LOADS), op)
    with pytest.raises(TypeError, match="op"):
        CoupledSystem(p, None, 100.0)
    with pytest.raises(TypeError, match="structure"):
        CoupledSystem(object(), None, op)
    with pytest.raises(TypeError, match="hub_state_space"):
        CoupledSystem(p, object(), op)


def test_propeller_providers():
    """A hub model is a HubStateSpace or has hub_state_space() returning one."""
    om = 60.0
    op = reference.operating_point(om)

    class Provider:
        def hub_state_space(self):
            return lag_model(om)

    class Wrong:
        def hub_state_space(self):
            return np.eye(2)

    p = reference.pylon()
    ref = CoupledSystem(p, lag_model(om), op).eigenvalues
    assert np.array_equal(CoupledSystem(p, Provider(), op).eigenvalues, ref)
    with pytest.raises(TypeError, match="must return a HubStateSpace"):
        CoupledSystem(p, Wrong(), op)


def _with_control_input(hub, b0, d0, extra_output=None):
    """The hub model with one more input 'pitch_1c' (no derivative terms) and, optionally, an
    output 'thrust_like' that is not a hub load."""
    n, (p, m) = hub.n_states, hub.shape
    B = np.concatenate([hub.B, np.zeros((3, n, 1))], axis=2)
    B[0, :, m] = b0
    D = np.concatenate([hub.D, np.zeros((3, p, 1))], axis=2)
    D[0, :, m] = d0
    C, outputs = hub.C, hub.outputs
    if extra_output is not None:
        C = np.vstack([C, extra_output[0]])
        D = np.concatenate([D, extra_output[1][:, None, :]], axis=1)
        outputs = outputs + ("thrust_like",)
    return HubStateSpace(hub.A, B, C, D, inputs=hub.inputs + ("pitch_1c",), outputs=outputs,
                         states=hub.states)


def test_pass_through_labels_leave_the_coupled_system_unchanged():
    """Inputs that are not hub DOFs (a control input) are held at zero in the free problem and
    outputs that are not hub loads load nothing: the coupled eigenvalues are bitwise those of
    the model without them."""
    om = 80.0
    p = reference.pylon()
    op = reference.operating_point(om)
    hub = lag_model(om, mass=0.5)
    rng = np.random.default_rng(3)
    ext = _with_control_input(hub, b0=[2.0], d0=rng.normal(size=4) * 1e3,
                              extra_output=(rng.normal(size=(1, 1)), rng.normal(size=(3, 5))))
    a, b = CoupledSystem(p, hub, op), CoupledSystem(p, ext, op)
    assert b.connection.passthrough_inputs == ("pitch_1c",)
    assert b.connection.passthrough_outputs == ("thrust_like",)
    assert np.array_equal(a.eigenvalues, b.eigenvalues)
    assert a.mode_labels == b.mode_labels
    # labels are free strings now, but still distinct and non-empty
    with pytest.raises(ValueError, match="distinct"):
        HubStateSpace(np.zeros((0, 0)), np.zeros((3, 0, 2)), np.zeros((1, 0)), np.zeros((3, 1, 2)),
                      inputs=("y", "y"), outputs=("Fy",))
    with pytest.raises(ValueError, match="non-empty"):
        HubStateSpace(np.zeros((0, 0)), np.zeros((3, 0, 1)), np.zeros((1, 0)), np.zeros((3, 1, 1)),
                      inputs=("",), outputs=("Fy",))


def test_control_input_response_matches_direct_solution():
    """to_control takes the pass-through input: its response equals the direct solution of the
    coupled frequency-domain equations [-w^2 M + i w D + K - Q(w)] q = Phi^T (C x + D0 u) with
    the hub states driven by the control input too (H_u(s) = C (sI - A)^-1 b0 + d0)."""
    import control

    om = 70.0
    p = reference.pylon()
    hub = lag_model(om, mass=0.5)
    d0 = np.array([40.0, -25.0, 300.0, 150.0])
    ext = _with_control_input(hub, b0=[3.0], d0=d0)
    cs = CoupledSystem(p, ext, reference.operating_point(om))
    sys = cs.to_control()
    assert isinstance(sys, control.StateSpace)
    assert sys.input_labels == ["Q_theta", "Q_psi", "pitch_1c"]
    conn = connect_hub(p.Phi, hub.inputs, hub.outputs)
    w = np.array([4.0, 19.0, 33.0])
    Q = conn.generalised(hub.transfer(w))
    Hu = ext.transfer(w)[:, :, -1]  # hub loads per unit control input, (n_w, 4)
    G = np.array(sys(1j * w))
    for k, wk in enumerate(w):
        Z = -wk**2 * p.M + 1j * wk * p.D(om) + p.K - Q[k]
        q = np.linalg.solve(Z, conn.phi_out.T @ Hu[k])
        # tolerance: a 2x2 solve against the state-space resolvent, round-off level
        assert G[:2, 2, k] == pytest.approx(q, rel=1e-9)
    with pytest.raises(ValueError, match="derivative terms"):
        B = np.array(ext.B)
        B[1, 0, -1] = 1.0
        CoupledSystem(p, HubStateSpace(ext.A, B, ext.C, ext.D, inputs=ext.inputs, outputs=ext.outputs),
                      reference.operating_point(om)).to_control()


class _TagLightlyDamped:
    """Test namer: renames the 'propeller' modes whose lag-state participation exceeds 0.5."""

    def __init__(self):
        self.calls = []

    def name_modes(self, labels, eigenvalues, participation, shapes, state_names, offset):
        self.calls.append((len(labels), participation.shape, shapes.shape, tuple(state_names), offset))
        row = offset + list(state_names).index("lag")
        return tuple("lag mode" if lab == "propeller" and participation[row, j] > 0.5 else lab
                     for j, lab in enumerate(labels))


def test_mode_namer_hook_renames_propeller_modes():
    om = 60.0
    hub = lag_model(om)
    namer = _TagLightlyDamped()
    named = HubStateSpace(hub.A, hub.B, hub.C, hub.D, inputs=hub.inputs, outputs=hub.outputs,
                          states=hub.states, mode_namer=namer)
    p = reference.pylon()
    op = reference.operating_point(om)
    plain, cs = CoupledSystem(p, hub, op), CoupledSystem(p, named, op)
    i = plain.mode_labels.index("propeller")
    assert cs.mode_labels[i] == "lag mode"
    assert [lab for j, lab in enumerate(cs.mode_labels) if j != i] == [
        lab for j, lab in enumerate(plain.mode_labels) if j != i]
    assert namer.calls == [(5, (5, 5), (5, 5), ("lag",), 4)]
    assert "lag mode" in cs.modes(upper=False).labels
    with pytest.raises(TypeError, match="name_modes"):
        HubStateSpace(hub.A, hub.B, hub.C, hub.D, inputs=hub.inputs, outputs=hub.outputs,
                      mode_namer=object())


def test_to_control_matches_direct_frequency_response():
    import control

    om = 70.0
    p = reference.pylon()
    hub = lag_model(om, mass=0.5)
    cs = CoupledSystem(p, hub, reference.operating_point(om))
    sys = cs.to_control(hub_loads=True)
    assert isinstance(sys, control.StateSpace)
    assert sys.input_labels == ["Q_theta", "Q_psi", *HUB_LOADS]
    assert sys.output_labels == ["theta", "psi"] + [f"hub_{d}" for d in HUB_DOFS]
    # observed 0 (the same state matrix); 1e-14 leaves room for another eigen-solver path
    assert _match(np.asarray(sys.poles()), cs.eigenvalues) < 1e-14
    conn = connect_hub(p.Phi, hub.inputs, hub.outputs)
    w = np.array([5.0, 23.0, 41.0])
    Q = conn.generalised(hub.transfer(w))
    G = np.array(sys(1j * w))  # (n_out, n_in, n_w)
    for k, wk in enumerate(w):
        Z = -wk**2 * p.M + 1j * wk * p.D(om) + p.K - Q[k]
        Hq = np.linalg.inv(Z)  # q per unit generalised force
        # inversion of a well-conditioned 2x2 vs the state-space resolvent: observed 4.1e-15
        # relative; 5e-14 = 12x (the entries of the unmoved hub DOFs are exactly zero)
        assert G[:2, :2, k] == pytest.approx(Hq, rel=5e-14, abs=0)
        assert G[2:, :2, k] == pytest.approx(p.Phi @ Hq, rel=5e-14, abs=0)
        # hub loads enter as Phi^T F
        assert G[:2, 2:, k] == pytest.approx(Hq @ p.Phi.T, rel=5e-14, abs=0)


def test_hysteretic_damping_treatment():
    M = np.diag([2.0, 3.0])
    K = np.array([[500.0, -100.0], [-100.0, 800.0]])
    s = ModalStructure(M, np.zeros((2, 2)), K, np.zeros((6, 2)), structural_damping=0.06)
    op = OperatingPoint(0.0, 0.0)
    cs = CoupledSystem(s, None, op)
    # equivalent viscous: zeta = g / 2 in each in-vacuo mode; frequency sqrt(1 - zeta^2) w_r
    wr = np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True))
    ms = cs.structural_modes()
    # round-off: observed 8.3e-17, 1.4e-15 and 6.0e-17
    assert ms.damping_ratio == pytest.approx([0.03, 0.03], abs=1e-15)
    assert np.sort(np.abs(ms.eigenvalues)) == pytest.approx(wr, rel=2e-14, abs=0)
    with pytest.warns(AssumptionWarning, match="ignored"):
        cs2 = CoupledSystem(s, None, op, hysteretic="ignore")
    assert cs2.structural_modes().damping_ratio == pytest.approx([0, 0], abs=1e-15)


def test_singular_coupled_mass_is_reported():
    p = reference.pylon()
    D2 = np.zeros((4, 4))
    D2[2, 2] = D2[3, 3] = p.inertia_pitch  # cancels the pylon inertia exactly
    cs = CoupledSystem(p, static_model(np.zeros((4, 4)), D2=D2), reference.operating_point())
    with pytest.raises(ValueError, match="singular"):
        _ = cs.eigenvalues


@pytest.fixture(scope="module")
def propeller_models():
    return (PropellerModel(reference.propeller("rigid"), aero="wagner"),
            PropellerModel(reference.propeller("rigid-mass"), aero="wagner"))


@pytest.mark.parametrize("om, rho", [(70.0, 0.0), (70.0, 1.225), (reference.ROTOR_SPEED, 1.225)])
def test_blade_inertia_in_propeller_equals_inertia_in_structure(propeller_models, om, rho):
    """``docs/verification.md#the-ladder`` rung 6 with the exact linearised propeller (Wagner):
    rigid blades with mass on the reduced pylon (I = 35.94, J_p = 0) give the same coupled
    eigenvalues as massless blades on a pylon carrying the blades' rigid-body inertia (I = 40,
    J_p = J_b = 1.98). This checks the D2 elimination and that the gyroscopic sign of Pylon2DOF
    agrees with the propeller model's blade inertia loads."""
    massless, massive = propeller_models
    op = reference.operating_point(om, density=rho)
    jb = reference.propeller("rigid-mass").polar_inertia
    a = CoupledSystem(reference.pylon("rigid-mass"), massive.linearize(op), op)
    b = CoupledSystem(reference.pylon("rigid").replace(polar_inertia=jb), massless.linearize(op))
    ma, mb = a.structural_modes(), b.structural_modes()
    assert ma.labels == mb.labels == ("backward whirl", "forward whirl")
    # two eigenproblems of 52 states, round-off: observed 5.0e-15; 5e-14 = 10x
    assert ma.eigenvalues == pytest.approx(mb.eigenvalues, rel=5e-14, abs=0)
    if rho == 0.0:
        wb, wf = whirl_closed_form(jb, om, 40.0, reference.PYLON_STIFFNESS)
        # observed 3.0e-15; 3e-14
        assert ma.omega == pytest.approx([wb, wf], rel=3e-14, abs=0)


def test_operating_point_mismatch_warns(propeller_models):
    massless, _ = propeller_models
    lin = massless.linearize(reference.operating_point(60.0))
    with pytest.warns(AssumptionWarning, match="different flight conditions"):
        CoupledSystem(reference.pylon(), lin, reference.operating_point(61.0))
    assert CoupledSystem(reference.pylon(), lin).op == reference.operating_point(60.0)
    with pytest.raises(ValueError, match="op is required"):
        CoupledSystem(reference.pylon(), lag_model(60.0))


def test_hub_state_space_interface():
    """transfer is vectorised over frequency (same as one frequency at a time), validates its
    argument, and select/poles/is_stable/shape describe the same model."""
    hub = lag_model(70.0, mass=0.5)
    w = np.array([0.0, 3.0, 41.0])
    H = hub.transfer(w)
    assert H.shape == (3, 4, 4)
    for k, wk in enumerate(w):
        assert np.array_equal(hub.transfer(wk)[0], H[k])
    assert hub.transfer_s(1j * w) == pytest.approx(H, rel=0, abs=0)
    with pytest.raises(TypeError, match="real angular frequencies"):
        hub.transfer(1j * w)
    with pytest.raises(ValueError, match="dimension"):
        hub.transfer(np.ones((2, 2)))
    with pytest.raises(ValueError, match="non-finite"):
        hub.transfer([np.nan])
    assert hub.shape == (4, 4) and hub.n_states == 1
    assert np.array_equal(hub.poles(), np.linalg.eigvals(hub.A)) and hub.is_stable
    sub = hub.select(inputs=("psi", "theta"), outputs=("Mz",))
    assert sub.inputs == ("psi", "theta") and sub.outputs == ("Mz",)
    assert np.array_equal(sub.transfer(w), H[:, [3], :][:, :, [3, 2]])
    assert hub.hub_state_space() is hub


def test_linear_propeller_is_a_hub_state_space(propeller_models):
    """The exact linearisation is a HubStateSpace with its metadata; the 18-column Jacobian form
    of the multi-blade matrices maps back to B[3, n, 6] and D[3, 6, 6]."""
    massless, massive = propeller_models
    op = reference.operating_point(90.0)
    lin = massive.linearize(op)
    assert isinstance(lin, HubStateSpace)
    assert lin.inputs == HUB_DOFS and lin.outputs == HUB_LOADS and lin.op == op
    assert lin.trim.op == op and lin.azimuth == 0.0 and lin.aero.name == "wagner"
    A, Bj, C, Dj = lin.jacobian_form()
    assert Bj.shape == (lin.n_states, 18) and Dj.shape == (6, 18)
    assert np.array_equal(Bj.reshape(lin.n_states, 3, 6).transpose(1, 0, 2), lin.B)
    assert np.array_equal(Dj.reshape(6, 3, 6).transpose(1, 0, 2), lin.D)
    # the blade model names the modes its states dominate (rigid blades: none renamed)
    assert lin.mode_namer is lin.propeller.blade
    assert lin.select(inputs=("theta",), outputs=("My",)).states == lin.states
