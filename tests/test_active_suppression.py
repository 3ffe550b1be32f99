"""Active whirl suppression: controllers, closed loops and the study, each against a path that
does not share the code under test.

- ``close_loop`` against python-control's own interconnection of the same two systems;
- the LQG controller against the separation principle (closed-loop eigenvalues are those of
  ``A - B K`` and ``A - L C``), with and without the roll-off filter;
- the nonlinear coupled model with a controller: its Floquet exponents against the linear
  closed loop of the exact linearisation;
- ``studies/active_suppression.py`` with small settings; its ``controller.json`` re-checked on
  the exact linearisation through python-control alone (``json`` and ``control`` only).
"""

from __future__ import annotations

import json
import math

import control
import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from whirlrom import reference as ref
from whirlrom.coupling import CoupledSystem
from whirlrom.coupling.nonlinear import CoupledPropellerModel
from whirlrom.model import PropellerModel
from whirlrom.suppression import (
    close_loop,
    controller_state_space,
    load_controller,
    lqg_controller,
    peak_gain,
    save_controller,
)


def _rate_controller(gain: float, corner: float = 60.0):
    """Filtered rate feedback ``u = -gain B_q^-1 s w / (s + w) y``: a small controller written by
    hand, with ``B_q`` the quasi-steady generalised forces per unit cyclic pitch of the
    reference pylon (``docs/cyclic_pitch.md``: ``Q = B_q (pitch_1c, pitch_1s)``)."""
    Bq = np.array([[9960.0, 8206.0], [-8206.0, 9960.0]])
    M = -gain * np.linalg.inv(Bq)
    w = corner
    return controller_state_space(-w * np.eye(2), w * np.eye(2), -w * M, w * M)


def _match(a, b):
    """Largest relative distance of a one-to-one assignment of two eigenvalue sets."""
    a, b = np.asarray(a), np.asarray(b)
    C = np.abs(a[:, None] - b[None, :])
    r, c = linear_sum_assignment(C)
    return float(np.max(C[r, c] / np.maximum(np.abs(b[c]), 1.0)))


@pytest.fixture(scope="module")
def wagner_rigid():
    return PropellerModel(ref.propeller("rigid"), "wagner")


@pytest.fixture(scope="module")
def nominal_plant(wagner_rigid):
    op = ref.operating_point()
    return CoupledSystem(ref.pylon("rigid"), wagner_rigid.linearize(op, cyclic_pitch=True), op)


def test_close_loop_equals_python_control_interconnection(nominal_plant):
    """The closed loop assembled by close_loop against control.interconnect of the plant and the
    controller (positive feedback by signal names)."""
    K = _rate_controller(150.0)
    P = nominal_plant.to_control()
    cl = close_loop(nominal_plant, K)
    Ks = control.ss(np.array(K.A), np.array(K.B[0]), np.array(K.C), np.array(K.D[0]),
                    inputs=list(K.inputs), outputs=list(K.outputs), name="K")
    sys = control.interconnect([P, Ks], inplist=["Q_theta", "Q_psi"], outlist=["theta", "psi"],
                               check_unused=False)
    # observed 6e-15 relative: two eigen-solutions of the same matrix up to a similarity
    assert _match(cl.eigenvalues, np.linalg.eigvals(sys.A)) < 5e-14
    w = np.array([0.0, 10.0, 20.0, 100.0])
    H_ref = np.moveaxis(np.asarray(control.frequency_response(sys, w).complex), -1, 0)
    sel = control.ss(cl.A, cl.B, cl.C[:2], cl.D[:2])
    H = np.moveaxis(np.asarray(control.frequency_response(sel, w).complex), -1, 0)
    # observed 4.7e-15 of the peak
    assert np.max(np.abs(H - H_ref)) < 5e-14 * np.max(np.abs(H_ref))
    assert cl.inputs == ("Q_theta", "Q_psi") and cl.outputs[-2:] == ("pitch_1c", "pitch_1s")


@pytest.mark.parametrize("rolloff_hz", [None, 25.0])
def test_lqg_closed_loop_obeys_the_separation_principle(nominal_plant, rolloff_hz):
    """LQG on the exact plant: the closed-loop eigenvalues are those of A - B K (regulator) and
    A - L C (estimator), computed here directly with scipy's Riccati solvers."""
    from scipy.linalg import solve_continuous_are

    P = nominal_plant.to_control()
    n = P.nstates
    pylon = ref.pylon("rigid")
    Q = np.zeros((n, n))
    Q[:2, :2], Q[2:4, 2:4] = pylon.K, pylon.M
    R, W, V = 1e-2, 1.0, 1e-8
    K = lqg_controller(P, Q, R, W, V, rolloff_hz=rolloff_hz)
    A, Bu, G, Cy = np.asarray(P.A), np.asarray(P.B[:, 2:]), np.asarray(P.B[:, :2]), np.asarray(P.C[:2])
    if rolloff_hz is not None:
        wr = 2 * math.pi * rolloff_hz
        A = np.block([[A, Bu], [np.zeros((2, n)), -wr * np.eye(2)]])
        Bu = np.vstack([np.zeros((n, 2)), wr * np.eye(2)])
        G = np.vstack([G, np.zeros((2, 2))])
        Cy = np.hstack([Cy, np.zeros((2, 2))])
        Q = np.block([[Q, np.zeros((n, 2))], [np.zeros((2, n + 2))]])
    X = solve_continuous_are(A, Bu, Q, R * np.eye(2))
    Y = solve_continuous_are(A.T, Cy.T, W * G @ G.T, V * np.eye(2))
    expected = np.concatenate([np.linalg.eigvals(A - Bu @ (Bu.T @ X) / R),
                               np.linalg.eigvals(A - (Y @ Cy.T / V) @ Cy)])
    cl = close_loop(P, K)
    if rolloff_hz is not None:
        # the delivered controller F K_a holds one more copy of the filter, which only
        # duplicates the filter poles (F K_a on P is K_a on P F)
        expected = np.concatenate([expected, np.full(2, -wr)])
    # observed 4.9e-13 (no roll-off), 8.7e-14 (roll-off) relative: Riccati solutions of a 52- and
    # 54-state plant by two code paths
    assert _match(cl.eigenvalues, expected) < 5e-12
    assert cl.is_stable and K.is_stable
    assert K.inputs == ("theta", "psi") and K.outputs == ("pitch_1c", "pitch_1s")
    # strictly proper LQG: the gain falls as 1/s far above the plant's fastest poles, as 1/s^2
    # with the roll-off (observed ratios 2.000 and 4.000 per octave at 2e5 rad/s)
    g1, g2 = (np.linalg.svd(K.transfer([w])[0], compute_uv=False)[0] for w in (2e5, 4e5))
    assert g1 / g2 == pytest.approx(2.0 if rolloff_hz is None else 4.0, rel=1e-3)


def test_peak_gain_and_json_round_trip(tmp_path):
    K = _rate_controller(150.0)
    peak, f_peak = peak_gain(K, 20.0)
    f = np.linspace(0.0, 20.0, 20001)
    dense = np.linalg.svd(K.transfer(2 * math.pi * f), compute_uv=False)[:, 0]
    # the rate filter rises monotonically: the peak is at the band edge, found on the grid
    assert peak == pytest.approx(dense.max(), rel=1e-12) and f_peak == pytest.approx(20.0)
    save_controller(tmp_path / "controller.json", K)
    data = json.loads((tmp_path / "controller.json").read_text())
    assert data["inputs"] == ["theta", "psi"] and data["outputs"] == ["pitch_1c", "pitch_1s"]
    assert np.array_equal(np.array(data["A"]), K.A) and np.array_equal(np.array(data["D"]), K.D[0])
    K2 = load_controller(tmp_path / "controller.json")
    for name in ("A", "B", "C", "D"):
        assert np.array_equal(getattr(K2, name), getattr(K, name))
    assert K2.states == K.states
    bad = dict(data)
    del bad["C"]
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    with pytest.raises(ValueError, match="lacks the keys"):
        load_controller(tmp_path / "bad.json")


def test_floquet_of_the_controlled_nonlinear_model_equals_the_linear_closed_loop(wagner_rigid, nominal_plant):
    """The coupled CasADi model with the controller's states (blade coordinates, periodic)
    analysed by Floquet against close_loop on the exact multi-blade linearisation."""
    from whirlrom.solvers.floquet import floquet_analysis

    K = _rate_controller(150.0)
    op = ref.operating_point()
    coupled = CoupledPropellerModel(ref.pylon("rigid"), wagner_rigid, K)
    assert coupled.n_states == 4 + wagner_rigid.n_states + 2
    assert coupled.state_names[-2:] == ("ctrl.x0", "ctrl.x1")
    fl = floquet_analysis(coupled, op)
    cl = close_loop(nominal_plant, K)
    # observed 8.2e-10 relative: the Floquet exponents' integration tolerance
    assert _match(fl.eigenvalues, cl.eigenvalues) < 5e-9
    # the controller stabilises the nominal point, unstable in open loop
    assert nominal_plant.critical_mode().eigenvalues[0].real > 0 and cl.is_stable


def test_controller_is_checked_by_the_coupled_model(wagner_rigid):
    pylon = ref.pylon("rigid")
    with pytest.raises(ValueError, match="not measured signals"):
        CoupledPropellerModel(pylon, wagner_rigid, controller_state_space(
            -np.eye(1), np.ones((1, 1)), np.ones((2, 1)), np.zeros((2, 1)), inputs=("alpha",)))
    with pytest.raises(ValueError, match="control inputs"):
        CoupledPropellerModel(pylon, wagner_rigid, controller_state_space(
            -np.eye(1), np.ones((1, 2)), np.ones((1, 1)), np.zeros((1, 2)), outputs=("pitch_0",)))
    with pytest.raises(TypeError, match="HubStateSpace"):
        CoupledPropellerModel(pylon, wagner_rigid, np.eye(2))


@pytest.mark.slow
def test_study_script_writes_a_controller_that_the_exact_model_confirms(tmp_path):
    """studies/active_suppression.py with a three-point sweep (0.25, 0.725, 1.2 x nominal), two
    candidate weights and a short free decay; the JSON controller is then closed, with json and
    python-control only, around the exact linearisation at every point of the full reference
    sweep (twelve speeds, nine of them not seen by the design)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "studies" / "active_suppression.py"
    spec = importlib.util.spec_from_file_location("active_suppression", path)
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    out = tmp_path / "out"
    summary = script.main(["--out", str(out), "--n-speeds", "3", "--decay-duration", "1.5",
                           "--measurement-noise", "3.16e-9,1e-8"])
    for name in ("controller.json", "summary.json", "closed_loop_damping.png", "controller_gain.png",
                 "free_decay.png"):
        assert (out / name).is_file(), name
    data = json.loads((out / "controller.json").read_text())
    assert data["inputs"] == ["theta", "psi"] and data["outputs"] == ["pitch_1c", "pitch_1s"]
    assert len(data["states"]) == len(data["A"])
    Ks = control.ss(np.array(data["A"]), np.array(data["B"]), np.array(data["C"]), np.array(data["D"]),
                    inputs=data["inputs"], outputs=data["outputs"], name="K")
    # peak gain 0..20 Hz on a dense grid through python-control
    f = np.linspace(0.0, 20.0, 4001)
    G = np.asarray(control.frequency_response(Ks, 2 * math.pi * f).complex)  # (2, 2, n)
    peak = np.linalg.svd(np.moveaxis(G, -1, 0), compute_uv=False)[:, 0].max()
    assert peak <= 2.0
    assert peak == pytest.approx(summary["controller"]["peak_gain"], rel=1e-6)
    model = PropellerModel(ref.propeller("rigid"), "wagner")
    pylon = ref.pylon("rigid")
    worst = math.inf
    for om in ref.case("rigid").rotor_speeds:
        op = ref.operating_point(om)
        P = CoupledSystem(pylon, model.linearize(op, cyclic_pitch=True), op).to_control()
        cl = control.interconnect([P, Ks], inplist=["Q_theta", "Q_psi"], outlist=["theta", "psi"],
                                  check_unused=False)
        lam = np.linalg.eigvals(cl.A)
        assert lam.real.max() < 0, om
        band = lam[(lam.imag >= 0) & (lam.imag < 2 * math.pi * 10.0)]
        zeta = -band.real / np.abs(band)
        if om >= 0.5 * ref.ROTOR_SPEED:
            worst = min(worst, zeta.min())
    assert worst >= 0.02, worst
    # the study's own exact verification agrees with this one where the speeds coincide
    for row in summary["sweep"]:
        assert row["stable_exact"] and row["closed_loop_spectral_abscissa_exact"] < 0
    for d in summary["free_decay"]:
        # nonlinear decay rate (matrix pencil of the record) against the least-damped whirl mode
        # of the linear closed loop, 1 deg pylon pitch: observed 2.2e-6 (1.0 x), 6.6e-6 (1.2 x)
        assert d["decay_rate_error"] < 3e-5, d
        # whole histories: observed 2.3e-4, 2.8e-4 of the peak (the kinematic nonlinearity at
        # 1 deg); the largest pitch agrees to 4e-7
        assert d["deviation_from_linear"] < 1e-3, d
        assert d["max_cyclic_pitch_deg"] == pytest.approx(d["max_cyclic_pitch_deg_linear"], rel=2e-6)
        assert d["max_cyclic_pitch_deg"] < 2.0 * d["initial_pitch_deg"]


def test_results_are_read_only(nominal_plant):
    from whirlrom.suppression import tune_lqg

    K = _rate_controller(150.0)
    cl = close_loop(nominal_plant, K)
    P = nominal_plant.to_control()
    n = P.nstates
    Q = np.zeros((n, n))
    Q[:2, :2] = ref.pylon("rigid").K
    cand = [{"control_weight": 1e-2, "process_noise": 1.0, "measurement_noise": 1e-8}]
    # this stiffness-only weight gives a peak gain of 5.1 rad/rad: infeasible under the default
    # limit of 2 (an explicit "no controller"), feasible under 10
    none = tune_lqg(P, [P], Q, candidates=cand)
    assert none.controller is None and none.choice == -1 and not none.feasible[0]
    assert none.peak_gain[0] > 2.0 and none.spectral_abscissa[0, 0] < 0
    tun = tune_lqg(P, [P], Q, candidates=cand, gain_limit=10.0)
    assert tun.choice == 0 and tun.feasible[0] and tun.controller is not None
    for arr in (cl.A, cl.B, cl.C, cl.D, cl.eigenvalues, cl.band(), tun.peak_gain, tun.min_damping,
                tun.spectral_abscissa, tun.feasible, K.A):
        with pytest.raises(ValueError):
            arr.flat[0] = 0
    with pytest.raises(AttributeError):
        cl.A = None
