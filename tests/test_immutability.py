"""Values are immutable: every array of every public result object is read-only.

Each public result type is built once (small cases) and every ndarray reachable from its public
attributes (also inside mappings and tuples) must refuse a write with ValueError; writing an
attribute must raise too (frozen dataclasses). A coverage test checks that every dataclass of
the package-level public API is either tested here or named as a value that is not a result.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import pickle
from collections.abc import Mapping

import numpy as np
import pytest

import whirlrom
from whirlrom import reference as ref

PUBLIC_PACKAGES = ("whirlrom", "whirlrom.coupling", "whirlrom.solvers", "whirlrom.rational",
                   "whirlrom.identification", "whirlrom.model", "whirlrom.structure",
                   # modules whose public functions return result types of their own
                   "whirlrom.coupling.nonlinear", "whirlrom.identification.pulse",
                   "whirlrom.identification.harmonic")

# dataclasses of the public API that are inputs or settings (validated values with scalar fields
# or model definitions), not results of a computation
NOT_RESULTS = {
    "Propeller": "model definition",
    "RigidBlade": "model definition",
    "FlapBlade": "model definition",
    "OperatingPoint": "scalar flight condition",
    "Pulse": "identification settings",
    "Harmonic": "identification settings",
    "WhirlCase": "case definition",
    "Pylon2DOF": "structural model (scalar parameters)",
    "ModalStructure": "structural model (checked below: its matrices are frozen too)",
    "RoddenRoseCoefficients": "scalar coefficients",
    "FlutterPoint": "scalar result (frozen dataclass)",
    "VectorFitIteration": "history entry of VectorFitResult",
}


def _arrays(obj, path="", seen=None):
    """``(path, array)`` of every ndarray reachable from the public attributes of ``obj``."""
    seen = set() if seen is None else seen
    if id(obj) in seen:
        return
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        yield path, obj
        return
    if isinstance(obj, Mapping):
        for k, val in obj.items():
            yield from _arrays(val, f"{path}[{k!r}]", seen)
        return
    if isinstance(obj, tuple | list):
        for i, val in enumerate(obj):
            yield from _arrays(val, f"{path}[{i}]", seen)
        return
    if not (dataclasses.is_dataclass(obj) and type(obj).__module__.startswith("whirlrom")):
        return
    if path.count(".") and type(obj).__name__ in NOT_RESULTS:
        return  # an input held by a result (a structure, a propeller): not the result's arrays
    for name in dir(type(obj)):
        if name.startswith("_"):
            continue
        attr = getattr(type(obj), name, None)
        if callable(attr) and not isinstance(attr, property):
            continue
        try:
            value = getattr(obj, name)
        except AttributeError:  # e.g. a flap-only property of a rigid blade
            continue
        yield from _arrays(value, f"{path}.{name}", seen)
    for f in dataclasses.fields(obj):
        if not f.name.startswith("_"):
            yield from _arrays(getattr(obj, f.name), f"{path}.{f.name}", seen)


def _assert_read_only(obj):
    found = list(_arrays(obj, type(obj).__name__))
    for path, arr in found:
        assert not arr.flags.writeable, f"{path} is writeable"
        if arr.size:
            with pytest.raises(ValueError, match="read-only"):
                arr.flat[0] = arr.flat[0]
    if dataclasses.is_dataclass(obj) and dataclasses.fields(obj):
        name = dataclasses.fields(obj)[0].name
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, name, getattr(obj, name))
    return found


# ---------------------------------------------------------------------------------------------
# one instance of every result type (small cases)
# ---------------------------------------------------------------------------------------------
def _lag_model(om=80.0):
    V = ref.ADVANCE_RATIO * om
    q = 0.5 * 1.225 * V**2 * math.pi
    D = np.zeros((3, 4, 4))
    D[0, 3, 2], D[1, 2, 2], D[1, 3, 3] = -q, -q / V, -q / V
    B = np.zeros((3, 1, 4))
    B[0, 0, 3] = 0.5 * V
    C = np.zeros((4, 1))
    C[2, 0] = q
    return whirlrom.HubStateSpace(np.array([[-0.5 * V]]), B, C, D, inputs=("y", "z", "theta", "psi"),
                                  outputs=("Fy", "Fz", "My", "Mz"), states=("lag",))


OMEGA = np.linspace(0.0, 2 * math.pi * 60.0, 301)


@pytest.fixture(scope="module")
def results():
    from whirlrom.coupling import CoupledSystem, connect_hub
    from whirlrom.coupling.nonlinear import CoupledPropellerModel
    from whirlrom.identification.harmonic import Harmonic, harmonic_columns
    from whirlrom.identification.pulse import Pulse, pulse_columns
    from whirlrom.rational import minimum_state_fit, roger_fit, vector_fit
    from whirlrom.solvers import cfrf_modes
    from whirlrom.solvers.floquet import floquet_analysis

    om = 80.0
    op = ref.operating_point(om)
    pylon = ref.pylon()
    hub = _lag_model(om)
    model = whirlrom.PropellerModel(ref.propeller("flap"), "quasi-steady")
    lin = model.linearize(op)
    tm = whirlrom.TransferMatrix.from_model(hub, OMEGA, operating_point=op)
    rom = whirlrom.fit_rom(tm)
    cs = CoupledSystem(pylon, hub, op)
    cs.mode_labels  # noqa: B018 - fill the caches before the check
    hr = whirlrom.houbolt_reed(ref.propeller("rigid"), op)
    lam = np.array([-0.3 + 20j, -0.3 - 20j, -1.0 + 45j, -1.0 - 45j])
    t = np.arange(400) * 0.01
    record = np.real(np.exp(np.outer(t, lam)) @ np.ones(4))
    s = 1j * OMEGA[1:]
    H = tm.H[1:]
    case = ref.case("rigid", n_speeds=3)
    rigid_qs = whirlrom.PropellerModel(ref.propeller("rigid"), "quasi-steady")
    coupled = CoupledPropellerModel(ref.pylon("rigid"), rigid_qs)
    pulses = pulse_columns(rigid_qs, op, Pulse(), ("theta",), OMEGA[1:20])
    out = {
        "HubStateSpace": hub,
        "ControlStateSpace": hub.to_control(),
        "LinearPropeller": lin,
        "TrimResult": lin.trim,
        "SimulationResult": model.simulate(op, None, np.linspace(0.0, 0.01, 3)),
        "TransferMatrix": tm,
        "SpectrumError": tm.relative_error(tm),
        "PropellerROM": rom,
        "FitAccuracy": rom.error,
        "PoleTable": rom.pole_table(),
        "HouboltReedDerivatives": hr,
        "CoupledSystem": cs,
        "HubConnection": connect_hub(pylon.Phi, hub.inputs, hub.outputs),
        "Modes": cs.modes(),
        "Modes (pk)": whirlrom.pk_solve(pylon, tm),
        "Modes (g)": whirlrom.g_method(pylon, tm),
        "Modes (cfrf)": cfrf_modes(pylon, tm),
        "Modes (floquet)": floquet_analysis(
            CoupledPropellerModel(ref.pylon("rigid"), whirlrom.PropellerModel(ref.propeller("rigid"),
                                                                              "quasi-steady")),
            op, n_samples=8),
        "PKSweepResult": whirlrom.pk_sweep(pylon, [tm, tm]),
        "TrackedModes": whirlrom.track_modes([cs.eigenvalues, cs.eigenvalues],
                                             [cs.shapes, cs.shapes]),
        "ModalIdResult": whirlrom.matrix_pencil(record, 0.01, order=4),
        "FlutterSweep": whirlrom.flutter_sweep(case, "houbolt_reed"),
        "StabilityMap": whirlrom.stability_map(case, pitch_frequency_hz=[3.0, 5.0, 7.0],
                                               yaw_frequency_hz=[3.0, 5.0, 7.0], method="houbolt_reed"),
        "VectorFitResult": vector_fit(s, H, 4, 2),
        "RogerResult": roger_fit(OMEGA, tm.H, [0.5, 2.0], 2, time_scale=0.05),
        "MinimumStateResult": minimum_state_fit(OMEGA, tm.H, [0.5, 2.0], 2, time_scale=0.05),
        "ModalStructure": pylon.to_modal(),
        "CoupledTrim": coupled.trim(op),
        "CoupledSimulation": coupled.simulate(op, np.linspace(0.0, 0.01, 3), q0=[1e-3, 0.0]),
        "PulseColumns": pulses,
        "PulseRecord": pulses.records["theta"],
        "HarmonicColumns": harmonic_columns(rigid_qs, op, Harmonic(n_periods=2), ("theta",),
                                            OMEGA[[5, 10]]),
    }
    return out


def test_every_public_result_class_is_covered(results):
    tested = {type(obj).__name__ for obj in results.values()}
    public = set()
    for pkg in PUBLIC_PACKAGES:
        mod = importlib.import_module(pkg)
        for name in getattr(mod, "__all__", ()):
            obj = getattr(mod, name)
            if isinstance(obj, type) and dataclasses.is_dataclass(obj):
                public.add(name)
    missing = public - tested - set(NOT_RESULTS)
    assert not missing, f"public dataclasses without an immutability check: {sorted(missing)}"
    assert not set(NOT_RESULTS) - public, "NOT_RESULTS names a class that is not public any more"


@pytest.mark.parametrize("name", [
    "HubStateSpace", "ControlStateSpace", "LinearPropeller", "TrimResult", "SimulationResult",
    "TransferMatrix", "SpectrumError", "PropellerROM", "FitAccuracy", "PoleTable",
    "HouboltReedDerivatives", "CoupledSystem", "HubConnection", "Modes", "Modes (pk)",
    "Modes (g)", "Modes (cfrf)", "Modes (floquet)", "PKSweepResult", "TrackedModes",
    "ModalIdResult", "FlutterSweep", "StabilityMap", "VectorFitResult", "RogerResult",
    "MinimumStateResult", "ModalStructure", "CoupledTrim", "CoupledSimulation", "PulseColumns",
    "PulseRecord", "HarmonicColumns",
])
def test_arrays_of_results_are_read_only(results, name):
    found = _assert_read_only(results[name])
    assert found, f"{name}: no arrays found (the walk is broken)"


def test_cached_eigen_solution_cannot_be_changed(results):
    """The issue's example: ``cs.eigenvalues[:] *= -1`` must not change what the object says."""
    cs = results["CoupledSystem"]
    before = cs.critical_mode().eigenvalues.copy()
    with pytest.raises(ValueError, match="read-only"):
        cs.eigenvalues[:] *= -1
    with pytest.raises(ValueError, match="read-only"):
        cs.structural_modes().eigenvalues[:] *= -1
    assert np.array_equal(cs.critical_mode().eigenvalues, before)


def test_mode_results_keep_diagnostics_read_only(results):
    pk = results["Modes (pk)"]
    with pytest.raises(ValueError, match="read-only"):
        pk.diagnostics["converged"][0] = False
    with pytest.raises(TypeError):
        pk.diagnostics["converged"] = np.zeros(2, bool)
    g = results["Modes (g)"]
    with pytest.raises(ValueError, match="read-only"):
        g.details["sigma"][0, 0] = 0.0
    sw = results["FlutterSweep"]
    assert isinstance(sw.flutter_points, tuple) and isinstance(sw.failures, tuple)
    with pytest.raises(TypeError):
        sw.timings["solve"] = 0.0


@pytest.mark.parametrize("name", ["HubStateSpace", "LinearPropeller", "PropellerROM", "Modes",
                                  "FlutterSweep", "TransferMatrix", "CoupledSimulation",
                                  "PulseColumns"])
def test_pickled_copies_stay_read_only(results, name):
    copy = pickle.loads(pickle.dumps(results[name]))
    assert type(copy) is type(results[name])
    _assert_read_only(copy)


def test_caller_arrays_are_copied():
    """A frozen result takes private copies: changing the caller's array changes nothing."""
    A = np.array([[-1.0]])
    hub = whirlrom.HubStateSpace(A, np.ones((3, 1, 1)), np.ones((1, 1)), np.zeros((3, 1, 1)),
                                 inputs=("y",), outputs=("Fy",))
    A[0, 0] = 5.0
    assert hub.A[0, 0] == -1.0
    lam = np.array([-1.0 + 2j])
    ms = whirlrom.Modes(eigenvalues=lam, shapes=np.ones((1, 1)), labels=("m",), participation=[1.0],
                        whirl_ratio=[0.0], indices=[0])
    lam[0] = 0.0
    assert ms.eigenvalues[0] == -1.0 + 2j
