"""A new aerodynamic model with rotor-level states and a blade with two DOFs, written here in
the tests (not in the package), run through the whole pipeline: trim, linearisation in
multi-blade coordinates, nonlinear simulation, pulse identification, coupling with the pylon
and Floquet analysis of the coupled periodic model. Each result is compared with an
independent path.

``FirstOrderInflow``: R. T. Jones's Wagner strips plus a fixed-frame induced velocity
``nu(r, psi) = nu_0 + (r / R) (nu_1c cos psi + nu_1s sin psi)`` (positive aft through the disk,
added to the free stream), whose three rotor-level states lag behind the aerodynamic thrust and
hub moments: ``tau nu' = -nu + g (Fx, -Mz / R, My / R)``. The (cos, sin) pair is driven by a
pair of moments that turns with it under a rotation about the spin axis, so the rotor stays
axisymmetric (time-invariant after the multi-blade transform, mirrored identification valid).

``FlapLagBlade``: a rigid blade on coincident flap and lag hinges at the hub radius with root
springs; its equations are the generalised forces of virtual work.
"""

from __future__ import annotations

import functools
import math
import pickle
import warnings
from dataclasses import dataclass, field
from typing import ClassVar

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import brentq, linear_sum_assignment

from whirlrom import reference as ref
from whirlrom.aero import AeroModel, StripLoads, Wagner
from whirlrom.blades import BladeModel, StripPose
from whirlrom.coupling import CoupledSystem
from whirlrom.coupling.nonlinear import CoupledPropellerModel
from whirlrom.identification import identify
from whirlrom.labels import HUB_DOFS, HUB_LOADS
from whirlrom.model import PropellerModel
from whirlrom.propeller import Propeller
from whirlrom.solvers.floquet import floquet_analysis
from whirlrom.warnings import WhirlromWarning

E_X = ca.DM([1.0, 0.0, 0.0])
OMEGA_TEST = np.array([0.0, 3.7, 25.0, 144.5, 400.0])  # rad/s


# ------------------------------------------------------------------------------ the models
@dataclass(frozen=True)
class FirstOrderInflow(AeroModel):
    """TEST ONLY. Wagner strips in a fixed-frame first-order induced-velocity lag.

    Parameters
    ----------
    gain : float
        Induced velocity per aerodynamic thrust (and per hub moment over R), m/s per N.
    time_constant : float
        Lag time constant tau, s (> 0).
    strips : AeroModel
        Strip model the induced velocity feeds.
    """

    gain: float = 0.005
    time_constant: float = 0.05
    strips: AeroModel = field(default_factory=Wagner)

    name: ClassVar[str] = "first-order inflow (test)"
    unsteady: ClassVar[bool] = True
    rotor_states: ClassVar[tuple[str, ...]] = ("nu_0", "nu_1c", "nu_1s")

    @property
    def strip_states(self):
        return self.strips.strip_states

    def strip_loads(self, flow, states, rotor_states):
        nu_0, nu_1c, nu_1s = rotor_states[0], rotor_states[1], rotor_states[2]
        cyclic = nu_1c * ca.cos(flow.azimuth) + nu_1s * ca.sin(flow.azimuth)
        nu = nu_0 + flow.radius / flow.tip_radius * cyclic
        # the air passes the disk faster aft by nu: the strip's velocity relative to it grows along +x
        return self.strips.strip_loads(flow.with_velocity(flow.velocity + nu * E_X), states, ca.SX(0, 1))

    def rotor_rates(self, loads, rotor_states):
        F, M, R = loads.force, loads.moment, loads.tip_radius
        drive = ca.vertcat(F[0], -M[2] / R, M[1] / R)
        return (self.gain * drive - rotor_states) / self.time_constant


@dataclass(frozen=True)
class FlapLagBlade(BladeModel):
    """TEST ONLY. Rigid blade on coincident flap and lag hinges at the hub radius.

    Parameters
    ----------
    mass_per_length : float
        kg/m, lumped at the strip midpoints.
    flap_stiffness, lag_stiffness : float
        Root springs, N m/rad.
    """

    mass_per_length: float
    flap_stiffness: float
    lag_stiffness: float

    dofs: ClassVar[tuple[str, ...]] = ("beta", "zeta")

    def strip_poses(self, propeller, frame):
        beta, zeta = frame.q[0], frame.q[1]
        e_r, e_t, r_h = frame.e_r, frame.e_t, propeller.hub_radius
        lagged = ca.cos(zeta) * e_r + ca.sin(zeta) * e_t  # span direction after the lag rotation
        tangent = -ca.sin(zeta) * e_r + ca.cos(zeta) * e_t
        span = ca.cos(beta) * lagged + ca.sin(beta) * E_X
        normal = -ca.sin(beta) * lagged + ca.cos(beta) * E_X
        return [StripPose(r_h * e_r + (r - r_h) * span, normal, tangent) for r in propeller.strip_radii]

    def equations(self, propeller, frame, strips):
        # virtual work: generalised force sum_j f_j . dP_j/dq, against the springs
        Q = sum(ca.mtimes(ca.jacobian(s.position, frame.q).T, s.force) for s in strips)
        return Q - ca.vertcat(self.flap_stiffness * frame.q[0], self.lag_stiffness * frame.q[1])

    def coning(self, states):
        return float(states["beta"])


def _propeller(blade=None, incidence_deg: float = 0.0) -> Propeller:
    base = ref.propeller("rigid", incidence_deg=incidence_deg)
    return base if blade is None else Propeller(
        n_blades=base.n_blades, tip_radius=base.tip_radius, hub_radius=base.hub_radius, chord=base.chord,
        n_strips=base.n_strips, design_advance_ratio=base.design_advance_ratio, incidence=base.incidence,
        blade=blade,
    )


@functools.cache
def _inflow_model(gain: float = 0.005, incidence_deg: float = 0.0) -> PropellerModel:
    return PropellerModel(_propeller(incidence_deg=incidence_deg), FirstOrderInflow(gain=gain))


@functools.cache
def _flap_lag_model(aero: str = "quasi-steady") -> PropellerModel:
    # the reference flap blade's mass and 30 Hz flap spring, a 9 Hz lag spring
    i_b = ref.propeller("flap").flap_inertia
    blade = FlapLagBlade(
        mass_per_length=ref.BLADE_MASS_PER_LENGTH,
        flap_stiffness=(2 * math.pi * 30.0) ** 2 * i_b,
        lag_stiffness=(2 * math.pi * 9.0) ** 2 * i_b,
    )
    return PropellerModel(_propeller(blade), aero)


def _rotation_90() -> np.ndarray:
    P = np.zeros((6, 6))
    for i, (j, sgn) in {0: (0, 1), 1: (2, 1), 2: (1, -1), 3: (3, 1), 4: (5, 1), 5: (4, -1)}.items():
        P[j, i] = sgn
    return P


def _one_to_one(values, targets):
    """The values assigned one-to-one to the targets (least total distance)."""
    values, targets = np.asarray(values), np.asarray(targets)
    rows, cols = linear_sum_assignment(np.abs(targets[:, None] - values[None, :]))
    out = np.empty(targets.shape, complex)
    out[rows] = values[cols]
    return out


# ---------------------------------------------------------------- the aerodynamic extension
def test_rotor_states_are_fixed_frame_states_of_the_model():
    model = _inflow_model()
    assert model.state_names[-3:] == ("nu_0", "nu_1c", "nu_1s")
    assert model.n_states == 2 * 8 * 3 + 3  # two Wagner states per strip and blade, three rotor
    lin = model.linearize(ref.operating_point())
    names = model.multiblade_state_names  # the order of lin's states
    assert len(names) == lin.A.shape[0]
    assert names[-3:] == ("nu_0", "nu_1c", "nu_1s") and "z1_s0_1c" in names
    # plain value: the model pickles by its definition and rebuilds the same equations
    again = pickle.loads(pickle.dumps(model))
    assert again.aero == model.aero and hash(again.aero) == hash(FirstOrderInflow())
    assert np.array_equal(again.linearize(ref.operating_point()).A, lin.A)


def test_zero_lag_gain_reproduces_wagner_model():
    """Limit: with g = 0 the inflow states are driven by nothing and decay at -1/tau; the loads
    are those of the Wagner model exactly."""
    op = ref.operating_point()
    lin0 = _inflow_model(gain=0.0).linearize(op)
    lin_w = PropellerModel(_propeller(), Wagner()).linearize(op)
    H0, Hw = lin0.transfer(OMEGA_TEST), lin_w.transfer(OMEGA_TEST)
    # observed 0: the inflow states are not excited, the solve returns Wagner's H bit for bit
    assert np.max(np.abs(H0 - Hw)) <= 1e-15 * np.max(np.abs(Hw))
    expected = np.concatenate([np.linalg.eigvals(lin_w.A), np.full(3, -1.0 / 0.05)])  # Wagner's, the lag's
    poles = np.linalg.eigvals(lin0.A)
    assert poles.size == expected.size
    # observed 0 (block-triangular state matrix)
    assert np.max(np.abs(_one_to_one(poles, expected) - expected) / np.abs(expected)) < 1e-14
    # with the default gain the lag matters: 2.7 % of the largest entry, 35 % of some entries
    Hg = _inflow_model().linearize(op).transfer(OMEGA_TEST)
    assert np.max(np.abs(Hg - Hw)) > 1e-2 * np.max(np.abs(Hw))


def blade_element_thrust(prop, airspeed: float, rotor_speed: float, density: float) -> float:
    """Independent blade-element thrust of rigid blades at the axial inflow ``airspeed``."""
    T = 0.0
    for r, c, th in zip(prop.strip_radii, prop.chords, prop.strip_pitch, strict=True):
        phi = math.atan2(airspeed, rotor_speed * r)
        W2 = airspeed**2 + (rotor_speed * r) ** 2
        lift = 0.5 * density * W2 * c * prop.lift_slope * (th - phi) * prop.strip_width
        T += prop.n_blades * lift * math.cos(phi)
    return T


def test_trim_induced_velocity_is_the_fixed_point_of_the_lag():
    """The steady inflow solves nu_0 = g T(V + nu_0) with the blade-element thrust T at the
    axial speed V + nu_0 (scalar root finding); the cyclic inflow vanishes (axisymmetry)."""
    model = _inflow_model(incidence_deg=5.0)
    op = ref.operating_point()
    tr = model.trim(op)
    g = model.aero.gain
    def residual(nu):
        return nu - g * blade_element_thrust(model.propeller, op.airspeed + nu, op.rotor_speed, op.density)

    nu0 = brentq(residual, 0.0, 20.0, xtol=1e-14)
    states = dict(zip(tr.state_names, tr.states, strict=True))
    assert nu0 > 0.5  # m/s: a real induced velocity (6.7 m/s)
    # observed 8e-16 and 1e-15 relative; the root bracket's xtol (1e-14 m/s) allows 2e-15
    assert states["nu_0"] == pytest.approx(nu0, rel=1e-14)
    assert tr.thrust == pytest.approx(nu0 / g, rel=1e-14)
    # observed 2e-15 m/s
    assert abs(states["nu_1c"]) < 1e-13 and abs(states["nu_1s"]) < 1e-13


def test_inflow_lag_keeps_the_rotor_axisymmetric():
    """P H P^T = H for the 90 deg rotation about the spin axis (what mirroring relies on)."""
    H = _inflow_model(incidence_deg=5.0).linearize(ref.operating_point()).transfer(OMEGA_TEST)
    P = _rotation_90()
    # observed 7e-16 of the largest entry
    assert np.max(np.abs(P @ H @ P.T - H)) <= 3e-15 * np.max(np.abs(H))


def test_linearisation_equals_nonlinear_simulation():
    """Harmonic hub motion through the nonlinear model (CVODES) against the linearised
    multi-blade transfer, at 5 deg incidence so that the trim has thrust and inflow."""
    model = _inflow_model(incidence_deg=5.0)
    op = ref.operating_point()
    lin = model.linearize(op)
    f_hz = 11.0
    w = 2 * math.pi * f_hz
    n_per = 11  # whole periods after 1.0 s of transient (slowest pole ~13 1/s)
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
        coef = 2 * np.mean(dF * np.exp(-1j * w * tt)[:, None], axis=0)
        H_sim = coef / (-1j * amp)
        H_lin = lin.transfer([w])[0][:, j]
        rel = np.max(np.abs(H_sim - H_lin)) / np.max(np.abs(H_lin))
        # observed 2e-9 (theta) and 4e-9 (y): kinematic nonlinearity O(amp), transient residue
        # and integrator tolerance
        assert rel < 1e-8, (dof, rel)


def test_pulse_identification_equals_linearisation():
    """identify() (nonlinear pulse responses, in-plane columns, z and psi mirrored) against the
    linearised transfer on the reference band."""
    model = _inflow_model()
    op = ref.operating_point()
    omega = np.linspace(0.0, 2 * math.pi * ref.BAND_HZ, ref.N_FREQUENCIES)
    with warnings.catch_warnings():
        warnings.simplefilter("error", WhirlromWarning)
        tm = identify(model, op, omega=omega)
    cols = [HUB_DOFS.index(d) for d in tm.inputs]
    H_ex = model.linearize(op).transfer(omega)[:, :, cols]
    rows = [HUB_LOADS.index(x) for x in ("Fy", "Fz", "My", "Mz")]
    err = np.abs(tm.H[:, rows] - H_ex[:, rows]).max(axis=0)
    rel = err / np.abs(H_ex[:, rows]).max(axis=0)
    assert tm.provenance["aero"] == FirstOrderInflow.name
    # observed 1.1e-6 (the identification's own error on the Wagner model: 9.6e-7)
    assert rel.max() < 3e-6, rel


def test_coupled_eigenvalues_equal_floquet_of_the_periodic_model():
    """Exact coupling of the multi-blade linearisation with the pylon against the Floquet
    exponents of the coupled nonlinear model (blade coordinates, rotor states fixed-frame)."""
    model = _inflow_model()
    pylon = ref.pylon("rigid")
    op = ref.operating_point(120.0)
    cs = CoupledSystem(pylon, model.linearize(op), op)
    exact = cs.eigenvalues
    fl = floquet_analysis(CoupledPropellerModel(pylon, model), op)
    assert fl.eigenvalues.size == exact.size
    match = _one_to_one(exact, fl.eigenvalues)
    rel = np.abs(fl.eigenvalues - match) / np.abs(match)
    # observed 3.6e-10 (integration tolerance 1e-12 of the monodromy)
    assert np.max(rel) < 1e-9, np.max(rel)
    # the lag couples into the whirl: the backward whirl mode moves by 4e-3 of its size
    # (Re 0.205 -> 0.253 1/s at 120 rad/s)
    wagner = CoupledSystem(pylon, PropellerModel(_propeller(), Wagner()).linearize(op), op)

    def backward(c):
        pairs = zip(c.eigenvalues, c.mode_labels, strict=True)
        return [m for m, lab in pairs if lab == "backward whirl" and m.imag > 0]

    assert abs(backward(cs)[0] - backward(wagner)[0]) > 1e-3 * abs(backward(wagner)[0])


# ----------------------------------------------------------------------- the blade extension
def test_flap_lag_blade_in_vacuum_has_the_closed_form_frequencies():
    """At zero density, the rotating flap and lag frequencies of the lumped blade are
    w_beta^2 = k_beta / I + Omega^2 (1 + e S / I) and w_zeta^2 = k_zeta / I + Omega^2 e S / I;
    in multi-blade coordinates (N = 3) each appears as the collective w and the cyclic
    w + Omega and |w - Omega|."""
    model = _flap_lag_model()
    assert model.state_names[:3] == ("beta[0]", "beta[1]", "beta[2]")
    op = ref.operating_point(density=0.0)
    poles = np.linalg.eigvals(model.linearize(op).A)
    prop = model.propeller
    e = prop.hub_radius
    d = prop.strip_radii - e
    m = prop.strip_masses
    I, S, Om = np.sum(m * d**2), np.sum(m * d), op.rotor_speed
    blade = prop.blade
    w_beta = math.sqrt(blade.flap_stiffness / I + Om**2 * (1 + e * S / I))
    w_zeta = math.sqrt(blade.lag_stiffness / I + Om**2 * e * S / I)
    expected = np.sort([w for w0 in (w_beta, w_zeta) for w in (w0, w0 + Om, abs(w0 - Om))])
    # undamped: the poles are on the imaginary axis
    assert np.max(np.abs(poles.real)) < 1e-9 * np.max(np.abs(poles))
    got = np.sort(poles.imag[poles.imag > 0])
    # observed 9e-16 relative
    np.testing.assert_allclose(got, expected, rtol=5e-15, atol=0)


def test_flap_lag_blade_coupled_eigenvalues_equal_floquet():
    """The two-DOF blade with quasi-steady strips on the reduced pylon: exact multi-blade
    coupling against Floquet analysis of the periodic coupled model."""
    model = _flap_lag_model()
    pylon = ref.pylon("flap")  # the pylon without the blades' inertia (same blade mass)
    op = ref.operating_point(100.0)
    exact = CoupledSystem(pylon, model.linearize(op), op).eigenvalues
    fl = floquet_analysis(CoupledPropellerModel(pylon, model), op)
    assert fl.eigenvalues.size == exact.size
    match = _one_to_one(exact, fl.eigenvalues)
    rel = np.abs(fl.eigenvalues - match) / np.abs(match)
    # observed 1.3e-13 (16 states: the monodromy integrates to near round-off)
    assert np.max(rel) < 5e-13, np.max(rel)



# ------------------------------------------------------------------ the interface's guards
@dataclass(frozen=True)
class _BrokenFlapBlade(FlapLagBlade):
    """Test-only: a flap-lag blade with one defect chosen by ``defect``."""

    defect: str = ""

    def strip_poses(self, propeller, frame):
        poses = super().strip_poses(propeller, frame)
        return poses[:-1] if self.defect == "strips" else poses

    def equations(self, propeller, frame, strips):
        res = super().equations(propeller, frame, strips)
        return res + frame.q_ddot**2 if self.defect == "nonlinear" else res

    def trim_guess(self, propeller, op):
        return {"gamma": 0.1} if self.defect == "guess" else {}


@dataclass(frozen=True)
class _WrongRates(AeroModel):
    """Test-only: declares two strip states but returns one rate."""

    strip_states: ClassVar[tuple[str, ...]] = ("z1", "z2")

    def strip_loads(self, flow, states, rotor_states):
        return StripLoads(force=ca.SX.zeros(3), rates=(states[0],))


@pytest.mark.parametrize(
    "defect, message",
    [
        ("strips", "strip_poses returned 7 strips"),
        ("nonlinear", "not affine"),
        ("guess", "unknown state names"),
    ],
)
def test_blade_interface_violations_are_reported(defect, message):
    blade = _BrokenFlapBlade(mass_per_length=2.0, flap_stiffness=1e4, lag_stiffness=1e3, defect=defect)
    with pytest.raises(ValueError, match=message):
        PropellerModel(_propeller(blade), "quasi-steady").trim(ref.operating_point())


def test_aero_interface_violations_are_reported():
    with pytest.raises(ValueError, match="returned 1 rates"):
        PropellerModel(_propeller(), _WrongRates())
