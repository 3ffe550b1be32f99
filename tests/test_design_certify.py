"""Certified stable regions (whirlrom.design.certify).

Independent paths: the common-Lyapunov limit of a damped oscillator with an uncertain
stiffness against its closed form (a common P exists for k in [k1, k2] at decay rate alpha
exactly when sqrt(k2') - sqrt(k1') < 2 (sigma - alpha), k' = k - 2 sigma alpha + alpha^2,
derived in docs/design.md#certified-stable-regions); certificates re-checked here by the
eigenvalues of the LMI blocks from their exported matrices, and by dense sampling of the box
with CoupledSystem.
"""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

import whirlrom
from whirlrom import CoupledSystem, HubStateSpace, ModalStructure, WhirlCase, reference
from whirlrom.design import certify_box, largest_certified_box, sample_box, vertex_set
from whirlrom.identification import houbolt_reed

OMEGA = reference.ROTOR_SPEED
ROOT = Path(__file__).resolve().parents[1]
SIGMA = 0.5  # 1/s, decay rate of the test oscillator


def _oscillator(k=100.0, sigma=SIGMA):
    """q'' + 2 sigma q' + k q = 0 as a whirlrom case: a structure that moves no hub DOF and a
    hub model without states or loads."""
    st = ModalStructure([[1.0]], [[2.0 * sigma]], [[k]], np.zeros((6, 1)), dofs=("q",))
    case = WhirlCase(propeller=reference.propeller(), structure=st, advance_ratio=reference.ADVANCE_RATIO)
    hub = HubStateSpace(np.zeros((0, 0)), np.zeros((3, 0, 6)), np.zeros((6, 0)), np.zeros((3, 6, 6)))
    return case, hub


def _common_limit(k1, k2, sigma):
    """Largest decay rate a common quadratic Lyapunov function certifies for k in [k1, k2]."""

    def gap(a):
        return math.sqrt(k2 - 2 * sigma * a + a * a) - math.sqrt(k1 - 2 * sigma * a + a * a) - 2 * (sigma - a)

    return brentq(gap, 0.0, sigma - 1e-12) if gap(0.0) < 0 else None


def test_common_lyapunov_limit_of_an_oscillator_matches_its_closed_form():
    case, hub = _oscillator()
    # at decay rate 0 the limit is sqrt(k2) - sqrt(k1) < 2 sigma: k2 < 121 for k1 = 100
    ok = certify_box(case, {"stiffness[q]": (100.0, 120.0)}, rotor_speed=OMEGA, hub=hub, decay_rate=0.0)
    no = certify_box(case, {"stiffness[q]": (100.0, 122.0)}, rotor_speed=OMEGA, hub=hub, decay_rate=0.0)
    assert ok.certified and ok.status == "certified"
    assert not no.certified and no.status == "not certified" and "lyapunov='affine'" in no.message
    # the bisection on alpha against the closed form
    cert = certify_box(case, {"stiffness[q]": (100.0, 110.0)}, rotor_speed=OMEGA, hub=hub, rtol=1e-4)
    exact = _common_limit(100.0, 110.0, SIGMA)
    assert cert.certified and cert.decay_rate <= exact
    # observed 1.1e-4 below the limit (the bisection's resolution, 1e-4 of the vertex decay)
    assert (exact - cert.decay_rate) / exact < 5e-4


def test_affine_lyapunov_function_follows_the_oscillator_over_a_wide_box():
    case, hub = _oscillator()
    box = {"stiffness[q]": (50.0, 400.0)}  # 7 to 20 rad/s: far beyond any common P
    assert not certify_box(case, box, rotor_speed=OMEGA, hub=hub, decay_rate=0.0).certified
    cert = certify_box(case, box, rotor_speed=OMEGA, hub=hub, lyapunov="affine", rtol=1e-3)
    # every design decays at exactly sigma; observed 9.8e-4 below it (bisection resolution 1e-3)
    assert cert.certified and SIGMA * (1 - 3e-3) < cert.decay_rate < SIGMA
    assert cert.checks["curvature_min_eig"] > -1e-6 * np.max(np.abs(cert.P))


def test_damping_cone():
    case, hub = _oscillator()
    box = {"stiffness[q]": (100.0, 120.0)}
    zeta_min = SIGMA / math.sqrt(120.0)  # the least damped design of the box
    cert = certify_box(
        case,
        box,
        rotor_speed=OMEGA,
        hub=hub,
        lyapunov="affine",
        decay_rate=0.0,
        min_damping_ratio=0.9 * zeta_min,
    )
    assert cert.certified, cert.message
    d = cert.to_json_dict()
    assert d["min_damping_ratio"] == pytest.approx(0.9 * zeta_min)
    bad = certify_box(
        case, box, rotor_speed=OMEGA, hub=hub, lyapunov="affine", min_damping_ratio=1.05 * zeta_min
    )
    assert bad.status == "infeasible" and not bad.certified


@pytest.fixture(scope="module")
def houbolt():
    """Pylon coupled with quasi-steady Houbolt-Reed derivatives: a 4-state system."""
    case = reference.case("rigid", aero="quasi-steady")
    hr = houbolt_reed(case.propeller, case.operating_point(OMEGA), theodorsen=False)
    return case.replace(structure=case.rigid_structure), hr


BOX = {"pitch_frequency_hz": (9.0, 10.0), "yaw_frequency_hz": (4.0, 5.0)}


def _recheck(d):
    """The certificate's conditions from its JSON alone."""
    alpha = d["decay_rate"]
    names = list(d["box"])
    Ps = [np.array(v.get("P", d["P"])) for v in d["vertices"]]
    As = [np.array(v["A"]) for v in d["vertices"]]
    for A, P in zip(As, Ps, strict=True):
        assert np.linalg.eigvalsh(P).min() > 0
        L = A.T @ P + P @ A + 2 * alpha * P
        assert np.linalg.eigvalsh(0.5 * (L + L.T)).max() < 0
    if d["lyapunov"] == "affine":
        lo = {n: d["box"][n][0] for n in names}
        at = {tuple(v[n] != lo[n] for n in names): i for i, v in enumerate(d["vertices"])}
        base = at[(False,) * len(names)]
        for i in range(len(names)):
            e = tuple(j == i for j in range(len(names)))
            Ai, Pi = As[at[e]] - As[base], Ps[at[e]] - Ps[base]
            C = Ai.T @ Pi + Pi @ Ai
            # multi-convexity within round-off of the scale of the blocks
            assert np.linalg.eigvalsh(0.5 * (C + C.T)).min() > -1e-6 * np.abs(Ps[base]).max()
        assert np.allclose(np.array(d["P"]), np.mean(Ps, axis=0))
    return alpha


def test_certificate_rechecked_by_eigenvalues_and_sampling(houbolt):
    case, hr = houbolt
    cert = certify_box(case, BOX, rotor_speed=OMEGA, hub=hr, lyapunov="affine", rtol=1e-3)
    assert cert.certified
    d = json.loads(json.dumps(cert.to_json_dict()))
    assert set(d) >= {"rotor_speed", "box", "decay_rate", "P", "vertices"}
    assert d["box"] == {k: list(v) for k, v in BOX.items()} and d["rotor_speed"] == OMEGA
    assert len(d["vertices"]) == 4 and all(
        set(v) >= {"pitch_frequency_hz", "yaw_frequency_hz", "A"} for v in d["vertices"]
    )
    alpha = _recheck(d)
    # sampling inside the box with CoupledSystem (independent of the certificate's matrices)
    st0 = case.structure
    worst = -np.inf
    for fp in np.linspace(*BOX["pitch_frequency_hz"], 21):
        for fy in np.linspace(*BOX["yaw_frequency_hz"], 21):
            st = st0.replace(
                stiffness_pitch=40 * (2 * math.pi * fp) ** 2, stiffness_yaw=40 * (2 * math.pi * fy) ** 2
            )
            worst = max(
                worst,
                float(
                    np.max(
                        np.linalg.eigvals(
                            CoupledSystem(st, hr, case.operating_point(OMEGA)).state_matrix
                        ).real
                    )
                ),
            )
    assert worst <= -alpha
    # conservatism against the sampled truth: observed 1% below it
    assert alpha > 0.95 * -worst
    sampled = sample_box(case, BOX, n=21, rotor_speed=OMEGA, hub=hr)
    assert sampled.decay_rate == pytest.approx(-worst, rel=1e-12)


def test_common_lyapunov_function_is_conservative(houbolt):
    case, hr = houbolt
    assert certify_box(case, BOX, rotor_speed=OMEGA, hub=hr, decay_rate=0.0).status == "not certified"
    centre = {"pitch_frequency_hz": 9.5, "yaw_frequency_hz": 4.5}
    widths = {"pitch_frequency_hz": 0.5, "yaw_frequency_hz": 0.5}
    t, cert = largest_certified_box(
        case, centre, widths, lyapunov="common", rotor_speed=OMEGA, hub=hr, rtol=0.02
    )
    assert cert.certified and 0 < t < 1
    _recheck(cert.to_json_dict())
    # one common P follows a mode only across a frequency range below twice its decay rate
    # (the oscillator's limit, 2 sigma / 2 pi in Hz with sigma the slowest vertex decay): the
    # certified box is 0.92 of that width (2-DOF, coupled modes)
    width_hz = 2 * t * 0.5
    limit = 2 * cert.vertex_decay.min() / (2 * math.pi)
    assert 0.8 * limit < width_hz < limit


def test_the_state_matrix_is_affine_in_the_stiffnesses():
    case = reference.case("rigid")
    rom = whirlrom.SweepContext(case).rom(OMEGA)
    box = {"stiffness_pitch": (6e4, 9e4), "stiffness_yaw": (5e4, 8e4)}
    vs = vertex_set(case, box, rotor_speed=OMEGA, hub=rom)
    # the ROM's feed-through D2 is not zero (3.7e-6), M_eff = M - Po^T D2 Pi: still free of K
    assert np.abs(np.asarray(rom.hub_state_space().D[2])).max() > 0
    slopes = vs.slopes
    rng = np.random.default_rng(7)
    op = case.operating_point(OMEGA)
    for th in rng.uniform(size=(3, 2)):
        K = np.array([6e4, 5e4]) + th * 3e4
        S = np.asarray(
            CoupledSystem(
                case.structure.replace(stiffness_pitch=K[0], stiffness_yaw=K[1]), rom, op
            ).state_matrix
        )
        affine = vs.A[0] + th[0] * slopes[0] + th[1] * slopes[1]
        # observed 1.4e-18 of max|S|: affine to round-off
        assert np.max(np.abs(S - affine)) < 1e-15 * np.max(np.abs(S))
    assert vs.affinity_error < 1e-15
    with pytest.raises(ValueError, match="affinely"):
        vertex_set(case, {"inertia_pitch": (30.0, 50.0)}, rotor_speed=OMEGA, hub=rom)


def test_unstable_designs_are_reported(houbolt):
    case, hr = houbolt
    box = {"pitch_frequency_hz": (6.5, 7.5), "yaw_frequency_hz": (6.5, 7.5)}  # the flutter band
    cert = certify_box(case, box, rotor_speed=OMEGA, hub=hr, lyapunov="affine")
    assert cert.status == "unstable" and not cert.certified and math.isnan(cert.decay_rate)
    assert cert.P is None and cert.to_json_dict()["decay_rate"] is None
    with pytest.raises(ValueError, match="unstable"):
        largest_certified_box(
            case,
            {"pitch_frequency_hz": 7.0, "yaw_frequency_hz": 7.0},
            {"pitch_frequency_hz": 0.5, "yaw_frequency_hz": 0.5},
            rotor_speed=OMEGA,
            hub=hr,
        )
    with pytest.raises(ValueError, match="empty box"):
        certify_box(case, {"pitch_frequency_hz": (7.0, 7.0)}, rotor_speed=OMEGA, hub=hr)
    with pytest.raises(ValueError, match="at least one"):
        certify_box(case, {}, rotor_speed=OMEGA, hub=hr)
    with pytest.raises(ValueError, match="rotor_speed"):
        certify_box(case.replace(nominal_rotor_speed=None), BOX, hub=hr)


def _script(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "studies" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_certify_study(tmp_path):
    summary = _script("certify_pylon").main(["--out", str(tmp_path), "--quick"])
    d = json.loads((tmp_path / "certificate.json").read_text())
    assert d["rotor_speed"] == OMEGA
    (a, b), (c, e) = d["box"]["pitch_frequency_hz"], d["box"]["yaw_frequency_hz"]
    assert (b - a) * (e - c) >= 1.0
    alpha = _recheck(d)
    assert alpha > 0
    # sampling inside the box with the case's ROM (identified again here)
    case = reference.case("rigid")
    rom = whirlrom.SweepContext(case).rom(OMEGA)
    op = case.operating_point(OMEGA)
    for fp in np.linspace(a, b, 7):
        for fy in np.linspace(c, e, 7):
            st = case.structure.replace(
                stiffness_pitch=40 * (2 * math.pi * fp) ** 2, stiffness_yaw=40 * (2 * math.pi * fy) ** 2
            )
            assert np.max(np.linalg.eigvals(CoupledSystem(st, rom, op).state_matrix).real) <= -alpha
    # the vertex matrices are the coupled (structure + ROM) state matrices
    st = case.structure.replace(
        stiffness_pitch=40 * (2 * math.pi * a) ** 2, stiffness_yaw=40 * (2 * math.pi * c) ** 2
    )
    v0 = next(v for v in d["vertices"] if v["pitch_frequency_hz"] == a and v["yaw_frequency_hz"] == c)
    assert np.allclose(np.array(v0["A"]), CoupledSystem(st, rom, op).state_matrix, rtol=0, atol=1e-9)
    common = json.loads((tmp_path / "certificate_common.json").read_text())
    assert common["lyapunov"] == "common" and all("P" not in v for v in common["vertices"])
    _recheck(common)
    assert summary["affine"]["decay_rate"] <= summary["affine"]["sampled_decay_rate"]


def test_certificate_results_are_read_only():
    case, hub = _oscillator()
    box = {"stiffness[q]": (100.0, 110.0)}
    cert = certify_box(case, box, rotor_speed=OMEGA, hub=hub, decay_rate=0.0)
    sampled = sample_box(case, box, n=3, rotor_speed=OMEGA, hub=hub)
    for arr in (
        cert.P,
        cert.vertex_decay,
        cert.vertices.A,
        cert.vertices.values,
        sampled.abscissa,
        sampled.grids[0],
    ):
        with pytest.raises(ValueError):
            arr.flat[0] = 1.0
    with pytest.raises(TypeError):
        cert.checks["P_min_eig"] = 0.0
