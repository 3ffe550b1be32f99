"""The fast pulse engine against independent paths.

- compiled C code against CasADi's virtual machine (the same operations: equal results);
- the parametric shaped-motion simulation against the per-call symbolic simulation of the
  same motion written as a plain callable (an independent build of the integrated ODE);
- the FFT transform against the direct DFT-matrix product;
- the predicted record length against the simulated record (its tail) and against a record
  twice as long (the leakage actually cut off);
- the default pulse's spectra against the exact linearisation (the error budget).
"""

from __future__ import annotations

import functools
import math
import os
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

from whirlrom import reference as ref
from whirlrom.identification import laplace
from whirlrom.identification.identify import identify
from whirlrom.identification.pulse import Pulse, laplace_samples, pulse_record
from whirlrom.identification.record_length import linear_record_length
from whirlrom.labels import HUB_DOFS, entry_scales
from whirlrom.model import PropellerModel
from whirlrom.model import compiled as comp
from whirlrom.model.hub_motion import MOTION_SHAPES, ShapedMotion, shape_expression

OMEGA = np.linspace(0.0, 2.0 * math.pi * ref.BAND_HZ, ref.N_FREQUENCIES)
IN_PLANE = ("y", "z", "theta", "psi")


@functools.cache
def _model(blade="flap", aero="quasi-steady") -> PropellerModel:
    # flap blades with quasi-steady aerodynamics: 6 states, compiled in about a second
    return PropellerModel(ref.propeller(blade), aero)


def _pulse_motion(dof="theta", amplitude=1e-6):
    p = Pulse()
    return p, ShapedMotion(p.shape, p.shape_parameters, amplitude, dof=dof)


# ---- shaped motions --------------------------------------------------------------------------
@pytest.mark.parametrize("shape", tuple(MOTION_SHAPES))
def test_shaped_motion_callable_matches_its_compiled_form(shape):
    import casadi as ca

    params = {"gaussian": (0.04, 0.005), "one-minus-cosine": (0.01, 0.02), "sine": (37.0,),
              "ramp": (0.3,)}[shape]
    m = ShapedMotion(shape, params, -2e-6, dof="psi")
    t = ca.SX.sym("t")
    q = ca.SX.sym("q", ShapedMotion.n_values(shape))
    f_sym = ca.Function("f", [t, q], [ShapedMotion.symbolic_inputs(shape, t, q)[:6]])
    ts = np.linspace(0.0, 0.1, 17)
    direct = np.array([np.asarray(ca.evalf(ca.vertcat(*m(tk)))).ravel() for tk in ts])
    via = np.array([np.asarray(f_sym(tk, m.values())).ravel() for tk in ts])
    assert np.array_equal(direct, via)
    assert np.all(direct[:, :5] == 0.0)
    g = np.array([float(shape_expression(shape, tk, params)) for tk in ts])
    assert np.allclose(direct[:, 5], -2e-6 * g, rtol=0, atol=1e-22)


def test_shaped_motion_rejects_bad_arguments():
    with pytest.raises(ValueError, match="shape"):
        ShapedMotion("square", (1.0,), 1.0, dof="y")
    with pytest.raises(ValueError, match="parameters"):
        ShapedMotion("sine", (1.0, 2.0), 1.0, dof="y")
    with pytest.raises(ValueError, match="exactly one"):
        ShapedMotion("sine", (1.0,), 1.0)
    with pytest.raises(ValueError, match="dof"):
        ShapedMotion("sine", (1.0,), 1.0, dof="q")
    with pytest.raises(ValueError, match="pitch_direction"):
        ShapedMotion("sine", (1.0,), 1.0, dof="y", pitch_direction=(1.0, 0.0))
    with pytest.raises(ValueError, match="pitch_direction"):
        ShapedMotion("sine", (1.0,), 1.0, direction=(0,) * 6, pitch_direction=(1.0,))


# ---- simulations -----------------------------------------------------------------------------
def test_shaped_simulation_equals_the_symbolic_one():
    model = _model()
    op = ref.operating_point()
    pulse, motion = _pulse_motion()
    t = np.arange(900) * pulse.step
    generic = model.simulate(op, lambda ts: motion(ts), t, rtol=1e-10, atol=1e-17)
    shaped = model.simulate_shaped(op, motion, t, rtol=1e-10, atol=1e-17)
    assert np.array_equal(generic.hub_motion, shaped.hub_motion)
    y0, y1 = generic.perturbation_loads, shaped.perturbation_loads
    # two builds of the same ODE (constants folded or not) round differently and CVODES takes
    # other steps: observed 2.4e-9 of the peak at rtol 1e-10
    assert np.max(np.abs(y0 - y1)) <= 1e-8 * np.max(np.abs(y0))
    last = model.simulate_shaped(op, motion, t, rtol=1e-10, atol=1e-17, states="last")
    assert last.states.shape == (1, model.n_states)
    assert np.array_equal(last.states[0], shaped.states[-1])
    assert np.array_equal(last.hub_loads, shaped.hub_loads)


@pytest.mark.parametrize("dof", ["pitch_1c", "pitch_1s"])
def test_shaped_cyclic_pitch_simulation_equals_the_symbolic_one(dof):
    """The compiled family with the pitch inputs against simulate(pitch=callable), which
    builds the controlled ODE per call."""
    model = _model()
    op = ref.operating_point()
    pulse, motion = _pulse_motion(dof)
    assert motion.moves_pitch and motion.family != _pulse_motion()[1].family
    t = np.arange(900) * pulse.step
    generic = model.simulate(op, None, t, pitch=motion.pitch, rtol=1e-10, atol=1e-17)
    shaped = model.simulate_shaped(op, motion, t, rtol=1e-10, atol=1e-17)
    assert np.array_equal(generic.pitch, shaped.pitch)
    k = ("pitch_1c", "pitch_1s").index(dof)
    g = np.array([float(pulse.shape_function(tk)) for tk in t])
    assert np.all(shaped.hub_motion == 0.0) and np.all(shaped.pitch[:, 1 - k] == 0.0)
    assert np.allclose(shaped.pitch[:, k], 1e-6 * g, rtol=0, atol=1e-21)  # round-off of 1e-6 * g
    y0, y1 = generic.perturbation_loads, shaped.perturbation_loads
    # as for the hub pulse (observed 9.4e-10 and 6.9e-10 of the peak at rtol 1e-10)
    assert np.max(np.abs(y0 - y1)) <= 1e-8 * np.max(np.abs(y0))
    with pytest.raises(ValueError, match="one place"):
        model.simulate(op, motion, t, pitch=motion.pitch)


def test_simulate_dispatches_shaped_motions():
    model = _model()
    op = ref.operating_point()
    pulse, motion = _pulse_motion("y")
    t = np.arange(300) * pulse.step
    a = model.simulate(op, motion, t, rtol=1e-9, atol=1e-17)
    b = model.simulate_shaped(op, motion, t, rtol=1e-9, atol=1e-17, method="bdf")
    assert np.array_equal(a.hub_loads, b.hub_loads)


def test_simulate_shaped_rejects_bad_arguments():
    model = _model()
    op = ref.operating_point()
    _, motion = _pulse_motion()
    t = np.arange(10) * 1e-3
    with pytest.raises(TypeError, match="ShapedMotion"):
        model.simulate_shaped(op, lambda ts: [0] * 6, t)
    with pytest.raises(ValueError, match="method"):
        model.simulate_shaped(op, motion, t, method="rk4")
    with pytest.raises(ValueError, match="states"):
        model.simulate_shaped(op, motion, t, states="some")


def test_trim_is_reused():
    model = _model()
    op = ref.operating_point()
    assert model.trim(op) is model.trim(ref.operating_point())


_COMPARE_SCRIPT = textwrap.dedent("""
    import sys, numpy as np
    from whirlrom import reference as ref
    from whirlrom.model import PropellerModel
    from whirlrom.model.hub_motion import ShapedMotion
    from whirlrom.identification.pulse import Pulse
    model = PropellerModel(ref.propeller("flap"), "quasi-steady")
    p = Pulse()
    m = ShapedMotion(p.shape, p.shape_parameters, 1e-6, dof="theta")
    code = model.compiled_code(p.shape)
    code.wait()
    r = model.simulate_shaped(ref.operating_point(), m, np.arange(600) * p.step, method="adams",
                              rtol=3e-8, atol=1e-16)
    np.save(sys.argv[1], np.concatenate([r.hub_loads.ravel(), r.states.ravel()]))
    print(code.status)
""")


def _run_compare(tmp_path, env_extra, name):
    env = {**os.environ, **env_extra}
    out = tmp_path / f"{name}.npy"
    res = subprocess.run([sys.executable, "-c", _COMPARE_SCRIPT, str(out)], capture_output=True, text=True,
                         env=env, timeout=600, check=True)
    return np.load(out), res.stdout.strip()


def test_compiled_code_equals_the_virtual_machine(tmp_path):
    if comp.compiler() is None:
        pytest.skip("no C compiler (gcc) on this machine: only the virtual machine runs")
    compiled, status_c = _run_compare(tmp_path, {"WHIRLROM_COMPILE": "1"}, "compiled")
    vm, status_vm = _run_compare(tmp_path, {"WHIRLROM_COMPILE": "0"}, "vm")
    assert status_c == "compiled"
    assert status_vm.startswith("virtual machine")
    # gcc -O1 -ffp-contract=off performs the virtual machine's operations in its order
    assert np.array_equal(compiled, vm)


def test_compile_cache_on_disk_is_found_by_a_new_process(tmp_path):
    if comp.compiler() is None:
        pytest.skip("no C compiler (gcc) on this machine")
    env = {"WHIRLROM_CACHE": str(tmp_path / "cache")}
    first, status = _run_compare(tmp_path, env, "first")
    libs = list((tmp_path / "cache" / "compiled").glob("whirlrom_*.so"))
    assert status == "compiled" and len(libs) == 1
    stamp = libs[0].stat().st_mtime_ns
    second, status2 = _run_compare(tmp_path, env, "second")
    assert status2 == "compiled"
    assert libs[0].stat().st_mtime_ns == stamp  # loaded, not rebuilt
    assert np.array_equal(first, second)


def test_unfinished_builds_stop_with_their_process(tmp_path):
    """A process that exits while its model is still compiling stops the build: no compiler
    process outlives it (it would write into a directory being removed) and Python reports
    no subprocess left running."""
    if comp.compiler() is None:
        pytest.skip("no C compiler (gcc) on this machine")
    script = textwrap.dedent(
        """
        from whirlrom import reference as ref
        from whirlrom.identification.identify import identify
        from whirlrom.model import PropellerModel
        from whirlrom.model import compiled
        identify(PropellerModel(ref.propeller("flap")), ref.operating_point(), dofs=("theta",),
                 mirror=False)
        print(sorted({e.status for e in compiled._registry.values()}))
        """
    )
    env = {**os.environ, "WHIRLROM_COMPILE": "1", "TMPDIR": str(tmp_path)}
    env.pop("WHIRLROM_CACHE", None)
    out = subprocess.run([sys.executable, "-W", "always::ResourceWarning", "-c", script], env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert "ResourceWarning" not in out.stderr, out.stderr
    running = subprocess.run(["pgrep", "-f", str(tmp_path)], capture_output=True, text=True)
    assert running.stdout.strip() == "", running.stdout


# ---- the transform -----------------------------------------------------------------------------
@pytest.mark.parametrize("a", [0.0, 3.0])
def test_fft_transform_equals_the_direct_sum(a, monkeypatch):
    rng = np.random.default_rng(11)
    dt = 1.0 / 1800.0
    x = rng.standard_normal((2071, 5))
    s = a + 1j * OMEGA
    assert laplace._fft_layout(s, dt) == (a, 0, 22000)
    fast = laplace_samples(x, dt, s, t0=0.01)
    monkeypatch.setattr(laplace, "_MAX_FFT_LENGTH", 1)  # forces the DFT-matrix product
    direct = laplace_samples(x, dt, s, t0=0.01)
    # observed 4e-14 (a = 0) and 2e-14 (a = 3): round-off of two summation orders
    assert np.max(np.abs(fast - direct)) <= 5e-13 * np.max(np.abs(direct))


def test_fft_transform_folds_long_records(monkeypatch):
    rng = np.random.default_rng(12)
    dt = 1.0 / 1800.0
    x = rng.standard_normal(50_000)  # longer than the FFT length 22000
    fast = laplace_samples(x, dt, 1j * OMEGA)
    monkeypatch.setattr(laplace, "_MAX_FFT_LENGTH", 1)
    direct = laplace_samples(x, dt, 1j * OMEGA)
    # observed 7e-13 (the direct sum accumulates 50000 terms)
    assert np.max(np.abs(fast - direct)) <= 5e-12 * np.max(np.abs(direct))


def test_fft_layout_refuses_grids_it_cannot_take():
    dt = 1.0 / 1800.0
    assert laplace._fft_layout(1j * np.linspace(0.0, 100.0, 50) ** 1.5, dt) is None  # not uniform
    assert laplace._fft_layout(1j * np.linspace(0.0, 565.0, 1101) * math.pi, dt) is None  # spacing
    assert laplace._fft_layout(1j * OMEGA[:5], dt) is None  # too short to pay off


# ---- record length ----------------------------------------------------------------------------
@pytest.mark.parametrize("blade,factor", [("flap", 1.0), ("flap", 0.5), ("rigid", 1.0)])
def test_predicted_record_decays_as_required(blade, factor):
    model = PropellerModel(ref.propeller(blade), "wagner")
    op = ref.operating_point(factor * ref.ROTOR_SPEED)
    lin = model.linearize(op)
    pulse = Pulse()
    for dof in ("y", "theta"):
        T = linear_record_length(lin, pulse, dof, OMEGA)
        rec = pulse_record(model, op, pulse, dof, 1e-6, duration=T)
        # the simulated (nonlinear) tail at the predicted length: observed 0.03-0.22 of the level
        # (the leakage budget asks for the longer record here)
        assert rec.tail <= pulse.decay_tol
        # and not much longer than needed: 20 % shorter leaves 0.8 to 3 times the level
        short = pulse_record(model, op, pulse, dof, 1e-6, duration=0.8 * T)
        assert short.tail > 0.4 * pulse.decay_tol


def test_leakage_budget_bounds_the_truncation():
    model = PropellerModel(ref.propeller("rigid"), "wagner")
    op = ref.operating_point()
    pulse = Pulse(leakage_tol=1e-6)
    lin = model.linearize(op)
    T = {d: linear_record_length(lin, pulse, d, OMEGA) for d in ("y", "theta")}
    tm = identify(model, op, Pulse(duration=max(T.values())))
    longer = identify(model, op, Pulse(duration=2.0 * max(T.values())))
    scale = entry_scales(longer.H, IN_PLANE)
    cut = float((np.abs(tm.H - longer.H).max(axis=0) / scale).max())
    # what the shorter record cuts off (observed 7.9e-7): within the 1e-6 budget
    assert cut <= pulse.leakage_tol
    # a record at the old tail-only criterion cuts off more than the budget (observed 1.2e-5)
    tail_only = identify(model, op, Pulse(leakage_tol=1.0))
    cut_tail = float((np.abs(tail_only.H - longer.H).max(axis=0) / scale).max())
    assert cut_tail > 3 * pulse.leakage_tol


# ---- the error budget ----------------------------------------------------------------------------
@pytest.mark.parametrize("blade,incidence", [("flap", 0.0), ("rigid", 5.0)])
def test_default_pulse_meets_the_error_budget(blade, incidence):
    model = PropellerModel(ref.propeller(blade, incidence_deg=incidence), "wagner")
    op = ref.operating_point()
    H = model.linearize(op).transfer(OMEGA)[:, :, [HUB_DOFS.index(d) for d in IN_PLANE]]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        tm = identify(model, op)
    err = float((np.abs(tm.H - H).max(axis=0) / entry_scales(H, IN_PLANE)).max())
    assert tm.provenance["diagnostics"]["n_simulations"] == 4  # no extension run was needed
    # observed 9.4e-7 (flap) and 1.4e-6 (rigid, 5 deg) with the default Adams rtol 3e-8,
    # leakage budget 1e-6, symmetric pulse; the target is 1e-5
    assert err <= 4e-6
