"""Stability-margin optimisation (whirlrom.design.optimize).

Independent paths: the ROM-based isotropic optimum against a one-dimensional bisection on the
stiffness with the exact linearisation (no ROM, no optimiser), the optimum against a dense
exact sweep (the result's own verification, built on ``flutter_sweep(..., method="exact")``),
the constraint Jacobian against finite differences. Bad inputs give errors or an "infeasible"
result.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

import whirlrom
from whirlrom import CoupledSystem, reference
from whirlrom.design import optimize_margins
from whirlrom.design.hub_family import hub_family
from whirlrom.design.optimize import MarginProblem, design_variables

NOMINAL = reference.ROTOR_SPEED
UPPER = 1.15 * NOMINAL
K0 = reference.PYLON_STIFFNESS
ROOT = Path(__file__).resolve().parents[1]
FAST = dict(max_operating_speed=NOMINAL, n_speeds=6, n_verify=21)


@pytest.fixture(scope="module")
def rigid():
    case = reference.case("rigid")
    return case, whirlrom.SweepContext(case)


def _bisection(case, speeds, lower, upper, rtol=1e-10):
    """Smallest isotropic stiffness stable at every speed, exact linearisation only."""
    ctx = whirlrom.SweepContext(case)
    lins = [(case.operating_point(om), ctx.model.linearize(case.operating_point(om))) for om in speeds]

    def stable(K):
        st = case.structure.replace(stiffness_pitch=K, stiffness_yaw=K)
        return all(np.max(np.asarray(CoupledSystem(st, lin, op).eigenvalues).real) <= 0 for op, lin in lins)

    assert stable(upper) and not stable(lower)
    while upper - lower > rtol * upper:
        mid = 0.5 * (lower + upper)
        lower, upper = (lower, mid) if stable(mid) else (mid, upper)
    return upper


def test_isotropic_optimum_against_exact_bisection(rigid):
    case, ctx = rigid
    res = optimize_margins(
        case,
        {"stiffness_pitch": (0.2 * K0, 10 * K0), "stiffness_yaw": "stiffness_pitch"},
        context=ctx,
        **FAST,
    )
    assert res.success and res.status == "optimal", res.message
    K = res.parameters["stiffness_pitch"]
    assert res.parameters["stiffness_yaw"] == K
    K_exact = _bisection(case, np.linspace(case.rotor_speeds[0], UPPER, 21), 0.2 * K0, 10 * K0)
    # the ROM (fit tol 1e-5) against the exact linearisation: observed 1.6e-5 relative
    assert abs(K - K_exact) / K_exact < 6e-5
    # the active constraint is the backward whirl at the top of the range
    assert any(a.mode == "backward whirl" and abs(a.rotor_speed - UPPER) < 1e-9 * UPPER for a in res.active)
    # IPOPT converges the active margin to ~1e-10: the ROM model flutters at the range's end
    assert abs(res.rom_flutter_speed - UPPER) / UPPER < 1e-7
    ver = res.verification
    assert ver.passed
    # the exact sweep's onset: observed 8e-6 below the range's end (the ROM's accuracy)
    assert abs(ver.onset_speed - UPPER) / UPPER < 4e-5
    assert ver.sweep.method == "exact" and ver.sweep.rotor_speeds[0] == case.rotor_speeds[0]
    d = json.loads(json.dumps(res.to_dict()))
    assert d["stiffness_pitch"] == K and d["verification"]["passed"]


def test_ks_aggregation_is_conservative(rigid):
    case, ctx = rigid
    spec = {"stiffness_pitch": (0.5 * K0, 10 * K0), "stiffness_yaw": "stiffness_pitch"}
    plain = optimize_margins(case, spec, context=ctx, verify=False, **FAST)
    ks = optimize_margins(case, spec, context=ctx, verify=False, aggregation="ks", ks_rho=2000.0, **FAST)
    assert plain.success and ks.success
    k_plain, k_ks = plain.parameters["stiffness_pitch"], ks.parameters["stiffness_pitch"]
    # KS under-estimates the least margin by at most ln(n)/rho: a stiffer, still feasible design
    assert k_ks >= k_plain
    n = plain.speeds.size * (2 * 2 + 1)
    # observed 1.6e-6 relative, far inside the ln(n)/rho bound (in margin units)
    assert (k_ks - k_plain) / k_plain < 1e-4
    assert ks.max_violation == 0.0 and np.log(n) / 2000.0 < 1e-2


def test_constraint_jacobian_matches_finite_differences(rigid):
    case, ctx = rigid
    dvs = design_variables(
        case.structure,
        {
            "stiffness_pitch": (1e3, 3e5),
            "stiffness_yaw": (1e3, 3e5),
            "pivot_distance": (0.3, 1.5),
            "polar_inertia": (0.5, 4.0),
        },
    )
    fam = hub_family(case, "rom", context=ctx, reference_speed=UPPER)
    pr = MarginProblem(case, dvs, fam, np.linspace(40.0, UPPER, 4), np.full(4, 0.01), 2, 25.0)
    x = np.array([9000.0, 40000.0, 0.8, 2.0])
    J = pr.evaluate(x)["jac"]
    for j in range(x.size):
        h = 1e-6 * abs(x[j])
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        fd = (pr.evaluate(xp, gradients=False)["g"] - pr.evaluate(xm, gradients=False)["g"]) / (2 * h)
        # observed <= 1.4e-7 of the column's largest entry (central differences, step 1e-6)
        assert np.max(np.abs(fd - J[:, j])) / np.max(np.abs(J[:, j])) < 7e-7


def test_infeasible_bounds_give_an_infeasible_result(rigid):
    case, ctx = rigid
    res = optimize_margins(
        case,
        {"stiffness_pitch": (0.5 * K0, 2.5 * K0), "stiffness_yaw": "stiffness_pitch"},
        context=ctx,
        **FAST,
    )
    # the isotropic optimum (~3.1 K0) lies above the upper bound
    assert res.status == "infeasible" and not res.success
    assert res.max_violation > 1e-3 and "widen the bounds" in res.message
    assert not res.verification.passed


def test_a_damping_floor_without_dampers_is_infeasible(rigid):
    case, ctx = rigid
    # g >= 0.03 up to V_D: the undamped pylon has almost no damping at low speed whatever its
    # stiffness; with dampers as variables the floor is met
    spec = {"stiffness_pitch": (0.5 * K0, 10 * K0), "stiffness_yaw": "stiffness_pitch"}
    res = optimize_margins(
        case, spec, context=ctx, damping_floor_g=0.03, verify=False, max_exchanges=0, **FAST
    )
    assert res.status == "infeasible"
    spec.update({"damping_pitch": (0.0, 2000.0), "damping_yaw": "damping_pitch"})
    weights = {"stiffness_pitch": 1.0, "stiffness_yaw": 1.0, "damping_pitch": 10.0, "damping_yaw": 10.0}
    res = optimize_margins(case, spec, weights, context=ctx, damping_floor_g=0.03, **FAST)
    assert res.success and res.verification.passed, res.message
    assert res.parameters["damping_pitch"] > 0


@pytest.mark.parametrize(
    "variables, match",
    [
        ({}, "at least one"),
        ({"stiffness_pitch": (2e4, 1e4)}, "empty bounds"),
        ({"stiffness_pitch": (1e4, 1e4)}, "empty bounds"),
        ({"stiffness_pitch": (-1.0, 1e4)}, "lower bound must be >= 0"),
        ({"stiffness_roll": (1e4, 2e4)}, "valid names are"),
        ({"stiffness_pitch": (1e4, 2e4), "stiffness_yaw": "stiffness_roll"}, "not a free design variable"),
        ({"stiffness_pitch": (1e4, 2e4), "pitch_frequency_hz": (3.0, 5.0)}, "both set the stiffness"),
        ({"pitch_frequency_hz": (3.0, 5.0), "inertia_pitch": (30.0, 50.0)}, "vary the stiffness"),
        ({"stiffness_pitch": (1e4, 2e4, 3e4)}, "initial must be <="),
        ({"stiffness_pitch": (1e4, 2e4), "stiffness_yaw": "pivot_distance"}, "not a free design variable"),
    ],
)
def test_bad_variables_are_refused(rigid, variables, match):
    case, ctx = rigid
    with pytest.raises((ValueError, TypeError), match=match):
        optimize_margins(case, variables, context=ctx, **FAST)


def test_bad_settings_are_refused(rigid):
    case, ctx = rigid
    spec = {"stiffness_pitch": (1e4, 2e5)}
    with pytest.raises(ValueError, match="max_operating_speed"):
        optimize_margins(case.replace(nominal_rotor_speed=None), spec, context=ctx)
    with pytest.raises(ValueError, match="speed_margin must be >= 1"):
        optimize_margins(case, spec, context=ctx, max_operating_speed=NOMINAL, speed_margin=0.9)
    with pytest.raises(ValueError, match="objective must be one of"):
        optimize_margins(case, spec, "mass", context=ctx, max_operating_speed=NOMINAL)
    with pytest.raises(ValueError, match="no design variable sets"):
        optimize_margins(case, spec, {"stiffness_yaw": 1.0}, context=ctx, max_operating_speed=NOMINAL)
    with pytest.raises(TypeError, match="WhirlCase"):
        optimize_margins(case.structure, spec, max_operating_speed=NOMINAL)


def _script(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "studies" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_reference_optimisation_study(tmp_path):
    res = _script("optimize_pylon").main(["--out", str(tmp_path)])
    data = json.loads((tmp_path / "optimum.json").read_text())
    assert data == json.loads(json.dumps(res))
    iso, ani = data["isotropic"], data["anisotropic"]
    for r in (iso, ani):
        assert r["status"] == "optimal" and r["verification"]["passed"]
        assert {"stiffness_pitch", "stiffness_yaw"} <= set(r)
        # the exact onset sits at the top of the constrained range: observed 8e-6 and 1.1e-5 below
        assert abs(r["flutter_speed_exact_rad_s"] - UPPER) / UPPER < 5e-5
    assert iso["stiffness_pitch"] == iso["stiffness_yaw"]
    # the ROM optimum against the exact bisection: observed 1.6e-5 relative
    assert abs(iso["bisection_exact"]["relative_difference"]) < 6e-5
    # stiffness asymmetry is stabilising: the anisotropic pylon needs far less in total
    assert ani["stiffness_sum"] < iso["stiffness_sum"]
    assert data["anisotropic_sum_over_isotropic_sum"] < 0.5


def test_minimum_damper_of_an_oscillator_matches_its_closed_form():
    # q'' + d q' + k q = 0 (a structure that moves no hub DOF): zeta = d / (2 sqrt(k)), so the
    # least damper with zeta >= zeta_min is d = 2 zeta_min sqrt(k)
    from whirlrom import HubStateSpace, ModalStructure, WhirlCase
    from whirlrom.design import ScaledHub

    k, zeta_min = 400.0, 0.05
    st = ModalStructure([[1.0]], [[1.0]], [[k]], np.zeros((6, 1)), dofs=("q",))
    case = WhirlCase(propeller=reference.propeller(), structure=st, advance_ratio=reference.ADVANCE_RATIO)
    hub = HubStateSpace(np.zeros((0, 0)), np.zeros((3, 0, 6)), np.zeros((6, 0)), np.zeros((3, 6, 6)))
    res = optimize_margins(
        case,
        {"damping[q]": (0.1, 10.0)},
        max_operating_speed=NOMINAL,
        min_damping_ratio=zeta_min,
        family=ScaledHub(hub, UPPER),
        n_speeds=3,
        verify=False,
    )
    assert res.success, res.message
    # IPOPT's tolerances (constraint violation 1e-10): observed 2e-9 relative
    assert res.parameters["damping[q]"] == pytest.approx(2 * zeta_min * np.sqrt(k), rel=1e-8)
    assert res.active and all(
        a.damping_ratio == pytest.approx(zeta_min, rel=1e-7) for a in res.active if a.mode != "static"
    )


def test_results_are_read_only(rigid):
    case, ctx = rigid
    res = optimize_margins(
        case,
        {"stiffness_pitch": (0.5 * K0, 10 * K0), "stiffness_yaw": "stiffness_pitch"},
        context=ctx,
        verify=False,
        **{k: v for k, v in FAST.items() if k != "n_verify"},
    )
    with pytest.raises(ValueError):
        res.speeds[0] = 0.0
    with pytest.raises(TypeError):
        res.values["stiffness_pitch"] = 1.0
    with pytest.raises(AttributeError):
        res.status = "optimal"
