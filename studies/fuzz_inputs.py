"""Bad inputs across the public API, and how whirlrom answers them.

Every case calls one public function or constructor with one wrong argument (or one damaged
file) and classifies the outcome:

``clear``
    TypeError or ValueError (file errors: a :class:`whirlrom.io.WhirlromFileError` or an
    ``OSError``) whose message names the offending argument, key or path;
``warned``
    no error, but a ``UserWarning`` subclass whose message names it (the expected answer
    for inputs that are legal but doubtful, e.g. an ill-conditioned mass matrix);
``cryptic``
    an exception of another type, or one whose message does not name the argument;
``silent``
    a result and no warning naming the argument;
``hang``
    no answer within the time limit.

Usage::

    PYTHONPATH=. python studies/fuzz_inputs.py [--json OUT.json] [--only CLASS] [-v]

prints one line per case with ``-v`` and a table of outcomes per input class.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
import os
import shutil
import signal
import sys
import tempfile
import time
import traceback
import warnings
from collections import Counter, defaultdict
from functools import cache

import numpy as np

TIME_LIMIT_S = 120

CLASSES = {
    "complex": "complex where a real value is expected",
    "non-finite": "NaN or inf",
    "range": "out of the valid range (negative, zero, too large)",
    "type": "wrong type (string, None, bool, mapping)",
    "shape": "wrong shape or empty",
    "matrix": "matrix properties (asymmetric, indefinite, singular, ill-conditioned)",
    "name": "unknown name (label, choice, method)",
    "record": "what an identification record can support (window, durations)",
    "file": "damaged, altered, foreign or unwritable files",
}

CASES: list[tuple[str, str, object, tuple[str, ...], str]] = []


def case(cls: str, name: str, fn, names, expect: str = "error"):
    """Register ``fn`` (no arguments) as a bad-input case of class ``cls``.

    ``names``: strings any of which the message must contain (case-insensitive) to count as
    naming the argument; ``expect``: ``'error'`` or ``'warn'`` (both count as clear answers
    for 'warn')."""
    if isinstance(names, str):
        names = (names,)
    CASES.append((cls, name, fn, tuple(names), expect))


# ----------------------------------------------------------------------------------------
# shared objects (built once, lazily)
# ----------------------------------------------------------------------------------------
@cache
def W():
    import whirlrom

    return whirlrom


@cache
def ref():
    return W().reference


@cache
def rigid_model():
    return W().PropellerModel(ref().propeller("rigid"))


@cache
def op():
    return ref().operating_point()


@cache
def lin():
    return rigid_model().linearize(op())


@cache
def grid():
    return np.linspace(0.0, 2 * math.pi * 90.0, 181)


@cache
def tm():
    return W().TransferMatrix.from_model(lin(), grid(), operating_point=op())


@cache
def rom():
    return W().fit_rom(tm(), tol=1e-4)


@cache
def pylon():
    return ref().pylon("rigid")


@cache
def hr():
    return W().houbolt_reed(ref().propeller("rigid"), op())


@cache
def workdir():
    d = tempfile.mkdtemp(prefix="whirlrom-fuzz-")
    return d


def _prop_kwargs():
    p = ref().propeller("rigid")
    return {f.name: getattr(p, f.name) for f in dataclasses.fields(p)}


def _pylon_kwargs():
    p = pylon()
    return {f.name: getattr(p, f.name) for f in dataclasses.fields(p)}


BAD_SCALARS = {
    "complex": [("complex", 1.0 + 1.0j), ("numpy complex", np.complex128(2.0 + 0.5j))],
    "non-finite": [("nan", float("nan")), ("inf", float("inf"))],
    "type": [("string", "fast"), ("None", None), ("list", [1.0, 2.0])],
}


def scalar_cases(label, make, params, *, negative=(), zero=(), none_ok=()):
    """Cases for real scalar parameters ``params`` of ``make(**{param: value})``."""
    for p in params:
        for cls, values in BAD_SCALARS.items():
            for vname, val in values:
                if val is None and p in none_ok:
                    continue
                case(cls, f"{label}({p}={vname})", (lambda p=p, val=val: make(**{p: val})), p)
        if p in negative:
            case("range", f"{label}({p}=-1)", (lambda p=p: make(**{p: -1.0})), p)
        if p in zero:
            case("range", f"{label}({p}=0)", (lambda p=p: make(**{p: 0.0})), p)


# ----------------------------------------------------------------------------------------
# the cases
# ----------------------------------------------------------------------------------------
def build_cases():
    # ---- propeller, blades, operating point ----
    def propeller(**kw):
        return W().Propeller(**{**_prop_kwargs(), **kw})

    scalar_cases(
        "Propeller",
        propeller,
        ["tip_radius", "hub_radius", "lift_slope", "design_advance_ratio", "incidence", "drag_coefficient"],
        negative=["tip_radius", "hub_radius", "lift_slope", "drag_coefficient"],
        zero=["tip_radius", "lift_slope"],
        none_ok=["design_advance_ratio"],
    )
    for vname, val in [("complex", 0.2 + 0.01j), ("complex array", np.full(8, 0.2 + 0.0j))]:
        case("complex", f"Propeller(chord={vname})", lambda val=val: propeller(chord=val), "chord")
    case("non-finite", "Propeller(chord=[.., nan])", lambda: propeller(chord=[0.2] * 7 + [np.nan]), "chord")
    case("shape", "Propeller(chord=3 values for 8 strips)", lambda: propeller(chord=[0.2, 0.2, 0.2]), "chord")
    case("range", "Propeller(chord=-0.2)", lambda: propeller(chord=-0.2), "chord")
    case("type", "Propeller(chord='wide')", lambda: propeller(chord="wide"), "chord")
    case(
        "complex",
        "Propeller(pitch=complex)",
        lambda: propeller(design_advance_ratio=None, pitch=np.full(8, 0.3 + 0.1j)),
        "pitch",
    )
    case(
        "non-finite",
        "Propeller(pitch=nan)",
        lambda: propeller(design_advance_ratio=None, pitch=[np.nan] * 8),
        "pitch",
    )
    for p in ("n_blades", "n_strips"):
        case("type", f"Propeller({p}=3.5)", lambda p=p: propeller(**{p: 3.5}), p)
        case("type", f"Propeller({p}='3')", lambda p=p: propeller(**{p: "3"}), p)
        case("range", f"Propeller({p}=0)", lambda p=p: propeller(**{p: 0}), p)
        case("complex", f"Propeller({p}=3+0j)", lambda p=p: propeller(**{p: 3 + 0j}), p)
    case("range", "Propeller(hub_radius > tip_radius)", lambda: propeller(hub_radius=2.0), "hub_radius")
    case("type", "Propeller(blade='flap')", lambda: propeller(blade="flap"), "blade")

    def flap(**kw):
        return W().FlapBlade(**{"mass_per_length": 2.0, "flap_frequency_hz": 30.0, **kw})

    scalar_cases(
        "FlapBlade",
        flap,
        ["mass_per_length", "flap_frequency_hz", "hinge_damping"],
        negative=["mass_per_length", "flap_frequency_hz", "hinge_damping"],
        zero=["mass_per_length", "flap_frequency_hz"],
        none_ok=["flap_frequency_hz"],
    )
    for vname, val in [("complex", 1e4 + 1j), ("nan", np.nan), ("string", "stiff")]:
        cls = {"complex": "complex", "nan": "non-finite", "string": "type"}[vname]
        case(
            cls,
            f"FlapBlade(hinge_stiffness={vname})",
            lambda val=val: W().FlapBlade(mass_per_length=2.0, hinge_stiffness=val),
            "hinge_stiffness",
        )
    scalar_cases(
        "RigidBlade", lambda **kw: W().RigidBlade(**kw), ["mass_per_length"], negative=["mass_per_length"]
    )

    def opoint(**kw):
        return W().OperatingPoint(**{"airspeed": 100.0, "rotor_speed": 144.5, "density": 1.225, **kw})

    scalar_cases(
        "OperatingPoint",
        opoint,
        ["airspeed", "rotor_speed", "density"],
        negative=["airspeed", "rotor_speed", "density"],
    )
    for vname, val, cls in [
        ("nan", np.nan, "non-finite"),
        ("complex", 1380 + 1j, "complex"),
        ("string", "fast", "type"),
        ("-1", -1.0, "range"),
    ]:
        case(
            cls,
            f"OperatingPoint.from_rpm(rpm={vname})",
            lambda val=val: W().OperatingPoint.from_rpm(100.0, val),
            "rpm",
        )
        case(
            cls,
            f"OperatingPoint.from_hz(rotor_speed_hz={vname})",
            lambda val=val: W().OperatingPoint.from_hz(100.0, val),
            "rotor_speed_hz",
        )
    case(
        "non-finite",
        "OperatingPoint(rotor_speed=np.float64(nan))",
        lambda: opoint(rotor_speed=np.float64("nan")),
        "rotor_speed",
    )
    case(
        "non-finite",
        "OperatingPoint(rotor_speed=0-d array nan)",
        lambda: opoint(rotor_speed=np.array(np.nan)),
        "rotor_speed",
    )
    case(
        "type",
        "OperatingPoint(airspeed=np.array([100., 90.]))",
        lambda: opoint(airspeed=np.array([100.0, 90.0])),
        "airspeed",
    )

    # ---- reference helpers ----
    case("name", "reference.propeller(blade='flapping')", lambda: ref().propeller("flapping"), "blade")
    case(
        "non-finite",
        "reference.operating_point(rotor_speed=nan)",
        lambda: ref().operating_point(np.nan),
        "rotor_speed",
    )
    case(
        "complex",
        "reference.operating_point(rotor_speed=complex)",
        lambda: ref().operating_point(100 + 1j),
        "rotor_speed",
    )
    case("type", "reference.case(n_speeds=12.5)", lambda: ref().case("rigid", n_speeds=12.5), "n_speeds")
    case("name", "reference.case(aero='vortex')", lambda: ref().case("rigid", aero="vortex"), "aero")

    # ---- structures ----
    def pyl(**kw):
        return W().Pylon2DOF(**{**_pylon_kwargs(), **kw})

    scalar_cases(
        "Pylon2DOF",
        pyl,
        [
            "pivot_distance",
            "inertia_pitch",
            "inertia_yaw",
            "stiffness_pitch",
            "stiffness_yaw",
            "damping_pitch",
            "damping_yaw",
            "structural_damping",
            "polar_inertia",
        ],
        negative=["inertia_pitch", "stiffness_yaw", "damping_pitch", "structural_damping", "polar_inertia"],
        zero=["inertia_yaw"],
    )
    for vname, val, cls in [
        ("nan", np.nan, "non-finite"),
        ("complex", 4 + 1j, "complex"),
        ("-1", -1.0, "range"),
    ]:
        case(
            cls,
            f"Pylon2DOF.from_frequencies(frequency_pitch_hz={vname})",
            lambda val=val: W().Pylon2DOF.from_frequencies(0.8, 40.0, 40.0, val, 4.0),
            "frequency_pitch_hz",
        )
    case(
        "non-finite",
        "Pylon2DOF.from_frequencies(polar_inertia=nan)",
        lambda: W().Pylon2DOF.from_frequencies(0.8, 40.0, 40.0, 4.0, 4.0, polar_inertia=np.nan),
        "polar_inertia",
    )

    I2 = np.eye(2)
    Phi = pylon().Phi

    def modal(**kw):
        args = {"M": 40.0 * I2, "D": np.zeros((2, 2)), "K": 25000.0 * I2, "Phi_hub": Phi}
        args.update(kw)
        return W().ModalStructure(**args)

    for name in ("M", "D", "K", "Phi_hub"):
        base = {"M": 40.0 * I2, "D": np.zeros((2, 2)), "K": 25000.0 * I2, "Phi_hub": Phi}[name]
        case(
            "complex",
            f"ModalStructure({name}=complex)",
            lambda n=name, b=base: modal(**{n: b + 1j * 0.1}),
            name,
        )
        bad = np.array(base, float)
        bad[0, 0] = np.nan
        case("non-finite", f"ModalStructure({name} with nan)", lambda n=name, b=bad: modal(**{n: b}), name)
        case("shape", f"ModalStructure({name} of shape (3, 3))", lambda n=name: modal(**{n: np.eye(3)}), name)
        case("type", f"ModalStructure({name}='eye')", lambda n=name: modal(**{n: "eye"}), name)
    case("complex", "ModalStructure(gyro=complex)", lambda: modal(gyro=np.array([[0, 2j], [-2j, 0]])), "gyro")
    case("non-finite", "ModalStructure(gyro=nan)", lambda: modal(gyro=np.full((2, 2), np.nan)), "gyro")
    case("matrix", "ModalStructure(M indefinite)", lambda: modal(M=np.diag([40.0, -1.0])), "M")
    case("matrix", "ModalStructure(M asymmetric)", lambda: modal(M=np.array([[40.0, 5.0], [0.0, 40.0]])), "M")
    case("matrix", "ModalStructure(M singular)", lambda: modal(M=np.diag([40.0, 0.0])), "M")
    case(
        "matrix",
        "ModalStructure(M ill-conditioned 1e-13)",
        lambda: modal(M=np.diag([40.0, 40e-13])),
        "M",
        expect="warn",
    )
    case("matrix", "ModalStructure(K indefinite)", lambda: modal(K=np.diag([1.0, -1.0])), "K")
    case("matrix", "ModalStructure(K asymmetric)", lambda: modal(K=np.array([[1.0, 5.0], [0.0, 1.0]])), "K")
    case(
        "range",
        "ModalStructure(structural_damping=-0.1)",
        lambda: modal(structural_damping=-0.1),
        "structural_damping",
    )
    case(
        "non-finite",
        "ModalStructure(structural_damping=nan)",
        lambda: modal(structural_damping=np.nan),
        "structural_damping",
    )
    case("name", "ModalStructure(dofs repeated)", lambda: modal(dofs=("a", "a")), "dofs")

    class UserStructure:
        """A structure of the protocol, not a whirlrom class (no constructor checks)."""

        def __init__(self, M=None, K=None, D=None, Phi=None):
            self.M = 40.0 * I2 if M is None else M
            self.K = 25000.0 * I2 if K is None else K
            self._D = np.zeros((2, 2)) if D is None else D
            self.Phi = pylon().Phi if Phi is None else Phi
            self.dofs = ("theta", "psi")

        def D(self, rotor_speed=0.0):
            return self._D

    def coupled(st):
        return W().CoupledSystem(st, lin(), op()).eigenvalues

    case(
        "matrix",
        "CoupledSystem(user structure, M indefinite)",
        lambda: coupled(UserStructure(M=np.diag([40.0, -3.0]))),
        ("M", "mass"),
    )
    case(
        "matrix",
        "CoupledSystem(user structure, M asymmetric)",
        lambda: coupled(UserStructure(M=np.array([[40.0, 4.0], [0.0, 40.0]]))),
        ("M", "mass"),
    )
    case(
        "non-finite",
        "CoupledSystem(user structure, K nan)",
        lambda: coupled(UserStructure(K=np.full((2, 2), np.nan))),
        ("K", "stiffness"),
    )
    case(
        "complex",
        "CoupledSystem(user structure, M complex)",
        lambda: coupled(UserStructure(M=40.0 * I2 + 1j)),
        ("M", "mass"),
    )
    case(
        "non-finite",
        "CoupledSystem(user structure, Phi nan)",
        lambda: coupled(UserStructure(Phi=np.full((6, 2), np.nan))),
        "Phi",
    )
    case(
        "non-finite",
        "pk_solve(user structure, K nan)",
        lambda: W().pk_solve(UserStructure(K=np.full((2, 2), np.nan)), tm(), op()),
        ("K", "stiffness"),
    )
    case(
        "matrix",
        "pk_solve(user structure, M indefinite)",
        lambda: W().pk_solve(UserStructure(M=np.diag([40.0, -3.0])), tm(), op()),
        ("M", "mass"),
    )
    case("non-finite", "Pylon2DOF.D(rotor_speed=nan)", lambda: pylon().D(np.nan), "rotor_speed")
    case("complex", "Pylon2DOF.D(rotor_speed=complex)", lambda: pylon().D(10 + 1j), "rotor_speed")
    case(
        "complex",
        "ModalStructure.D(rotor_speed=complex)",
        lambda: modal(gyro=np.zeros((2, 2))).D(1j),
        "rotor_speed",
    )

    def in_vacuo(om):
        from whirlrom.solvers.pk import in_vacuo_modes

        return in_vacuo_modes(pylon(), om)

    case("non-finite", "in_vacuo_modes(rotor_speed=nan)", lambda: in_vacuo(np.nan), "rotor_speed")
    case("type", "CoupledSystem(op='nominal')", lambda: W().CoupledSystem(pylon(), lin(), "nominal"), "op")
    case(
        "name",
        "CoupledSystem(hysteretic='complex')",
        lambda: W().CoupledSystem(pylon(), lin(), op(), hysteretic="complex"),
        "hysteretic",
    )
    case("type", "CoupledSystem(propeller=3)", lambda: W().CoupledSystem(pylon(), 3, op()), "propeller")

    # ---- model, linearisation, transfer functions ----
    case(
        "name",
        "PropellerModel(aero='vortex')",
        lambda: W().PropellerModel(ref().propeller("rigid"), "vortex"),
        "aero",
    )
    case("type", "PropellerModel(aero=3)", lambda: W().PropellerModel(ref().propeller("rigid"), 3), "aero")
    case(
        "type", "PropellerModel(propeller='reference')", lambda: W().PropellerModel("reference"), "propeller"
    )
    case("type", "model.trim(op='nominal')", lambda: rigid_model().trim("nominal"), "op")
    case(
        "complex",
        "model.linearize(azimuth=complex)",
        lambda: rigid_model().linearize(op(), azimuth=0.1j),
        "azimuth",
    )
    case(
        "non-finite",
        "model.linearize(azimuth=nan)",
        lambda: rigid_model().linearize(op(), azimuth=np.nan),
        "azimuth",
    )
    case(
        "non-finite",
        "model.simulate(t with nan)",
        lambda: rigid_model().simulate(op(), None, np.array([0.0, np.nan, 0.2])),
        "t",
    )
    case(
        "shape",
        "model.simulate(t decreasing)",
        lambda: rigid_model().simulate(op(), None, np.array([0.2, 0.1, 0.0])),
        "t",
    )
    case(
        "complex",
        "model.simulate(t complex)",
        lambda: rigid_model().simulate(op(), None, np.array([0.0, 0.1j, 0.2])),
        "t",
    )
    for who, obj in [
        ("LinearPropeller", lin),
        ("PropellerROM", rom),
        ("HouboltReedDerivatives", hr),
        ("TransferMatrix", tm),
    ]:
        case(
            "complex",
            f"{who}.transfer(omega=complex)",
            lambda obj=obj: obj().transfer(np.array([10.0 + 1.0j])),
            "omega",
        )
        case(
            "non-finite",
            f"{who}.transfer(omega=nan)",
            lambda obj=obj: obj().transfer(np.array([np.nan])),
            "omega",
        )
        case(
            "non-finite",
            f"{who}.transfer(omega=inf)",
            lambda obj=obj: obj().transfer(np.array([np.inf])),
            "omega",
        )
        case("type", f"{who}.transfer(omega='low')", lambda obj=obj: obj().transfer("low"), "omega")
        case("shape", f"{who}.transfer(omega=[])", lambda obj=obj: obj().transfer([]), "omega")
        case("shape", f"{who}.transfer(omega 2-D)", lambda obj=obj: obj().transfer(np.ones((2, 2))), "omega")
    case("non-finite", "LinearPropeller.transfer_s(s=nan)", lambda: lin().transfer_s(np.array([np.nan])), "s")
    case(
        "non-finite", "PropellerROM.transfer_s(s=inf)", lambda: rom().transfer_s(np.array([np.inf + 0j])), "s"
    )
    case("complex", "TransferMatrix.at(omega=complex)", lambda: tm().at(np.array([5.0 + 1j])), "omega")
    case("range", "TransferMatrix.at(omega beyond the band)", lambda: tm().at(np.array([1e4])), "omega")
    case(
        "complex",
        "TransferMatrix.from_model(omega=complex)",
        lambda: W().TransferMatrix.from_model(lin(), grid() + 1j),
        "omega",
    )
    case(
        "complex",
        "TransferMatrix.from_function(omega=complex)",
        lambda: W().TransferMatrix.from_function(grid() + 1j, lin().transfer),
        "omega",
    )
    case(
        "complex", "TransferMatrix.resample(omega=complex)", lambda: tm().resample(grid()[:10] + 1j), "omega"
    )
    case(
        "complex",
        "TransferMatrix.relative_error(omega=complex)",
        lambda: tm().relative_error(tm(), omega=grid() + 1j),
        "omega",
    )
    case("complex", "PropellerROM.spectra(omega=complex)", lambda: rom().spectra(grid() + 1j), "omega")
    case(
        "non-finite",
        "band_grid(f_max_hz=nan)",
        lambda: __import__("whirlrom.identification.pulse", fromlist=["x"]).band_grid(np.nan),
        "f_max_hz",
    )
    case(
        "non-finite",
        "reference.sweep_rotor_speeds(stop_factor=nan)",
        lambda: ref().sweep_rotor_speeds(5, 0.1, np.nan),
        "stop_factor",
    )
    case(
        "non-finite",
        "OperatingPoint.replace(rotor_speed=nan)",
        lambda: op().replace(rotor_speed=np.nan),
        "rotor_speed",
    )
    case(
        "type",
        "model.simulate(hub_motion='pulse')",
        lambda: rigid_model().simulate(op(), "pulse", np.linspace(0, 0.1, 11)),
        "hub_motion",
    )

    def cfrf_omega(val):
        from whirlrom.solvers.cfrf import coupled_frf

        return coupled_frf(pylon(), tm(), op(), omega=val)

    case("complex", "coupled_frf(omega=complex)", lambda: cfrf_omega(grid() + 1j), "omega")
    case("non-finite", "coupled_frf(omega with nan)", lambda: cfrf_omega(np.r_[grid()[:-1], np.nan]), "omega")

    def hub(**kw):
        n = 2
        args = {"A": -np.eye(n), "B": np.zeros((3, n, 6)), "C": np.zeros((6, n)), "D": np.zeros((3, 6, 6))}
        args.update(kw)
        return W().HubStateSpace(**args)

    case("complex", "HubStateSpace(A=complex)", lambda: hub(A=-np.eye(2) + 1j), "A")
    case("complex", "HubStateSpace(B=complex)", lambda: hub(B=np.zeros((3, 2, 6)) + 1j), "B")
    case("complex", "HubStateSpace(D=complex)", lambda: hub(D=np.zeros((3, 6, 6)) + 1j), "D")
    case("non-finite", "HubStateSpace(A=nan)", lambda: hub(A=np.full((2, 2), np.nan)), "A")
    case("non-finite", "HubStateSpace(C=inf)", lambda: hub(C=np.full((6, 2), np.inf)), "C")
    case("shape", "HubStateSpace(B wrong shape)", lambda: hub(B=np.zeros((2, 2, 6))), "B")
    case("name", "HubStateSpace(inputs repeated)", lambda: hub(inputs=("x",) * 6), "inputs")

    # ---- transfer matrices ----
    def tmat(**kw):
        args = {"omega": grid(), "H": tm().H}
        args.update(kw)
        return W().TransferMatrix(**args)

    case("complex", "TransferMatrix(omega=complex)", lambda: tmat(omega=grid() + 0j), "omega")
    case(
        "non-finite",
        "TransferMatrix(omega with nan)",
        lambda: tmat(omega=np.r_[grid()[:-1], np.nan]),
        "omega",
    )
    case("shape", "TransferMatrix(omega decreasing)", lambda: tmat(omega=grid()[::-1]), "omega")
    case(
        "non-finite",
        "TransferMatrix(H with inf)",
        lambda: tmat(H=np.where(np.arange(grid().size)[:, None, None] == 3, np.inf, tm().H)),
        "H",
    )
    case("shape", "TransferMatrix(H wrong shape)", lambda: tmat(H=tm().H[:, :, :3]), "H")
    case("type", "TransferMatrix(H='spectra')", lambda: tmat(H="spectra"), "H")
    case("name", "TransferMatrix(inputs=('u',)*6)", lambda: tmat(inputs=("u",) * 6), "inputs")
    case(
        "type",
        "TransferMatrix(operating_point=100.0)",
        lambda: tmat(operating_point=100.0),
        "operating_point",
    )
    case("name", "TransferMatrix.entry('Fq', 'y')", lambda: tm().entry("Fq", "y"), ("Fq", "output"))

    # ---- ROM fitting ----
    case("non-finite", "fit_rom(tol=nan)", lambda: W().fit_rom(tm(), tol=np.nan), "tol")
    case("range", "fit_rom(tol=-1)", lambda: W().fit_rom(tm(), tol=-1.0), "tol")
    case("complex", "fit_rom(tol=complex)", lambda: W().fit_rom(tm(), tol=1e-4 + 1j), "tol")
    case("name", "fit_rom(method='pade')", lambda: W().fit_rom(tm(), "pade"), "method")
    case("type", "fit_rom(n_poles=4.5)", lambda: W().fit_rom(tm(), n_poles=4.5), "n_poles")
    case("range", "fit_rom(n_poles=-2)", lambda: W().fit_rom(tm(), n_poles=-2), "n_poles")
    case("type", "fit_rom(tm='spectra')", lambda: W().fit_rom("spectra"), "tm")
    case("non-finite", "fit_rom(time_scale=inf)", lambda: W().fit_rom(tm(), time_scale=np.inf), "time_scale")
    case("range", "fit_rom(max_poles=0)", lambda: W().fit_rom(tm(), max_poles=0), "max_poles")
    case("type", "fit_rom(stable='yes')", lambda: W().fit_rom(tm(), stable="yes"), "stable")

    # ---- identification ----
    def pulse(**kw):
        return W().Pulse(**kw)

    scalar_cases(
        "Pulse",
        pulse,
        [
            "f_max_hz",
            "width",
            "duration",
            "exponential_window",
            "samples_per_period",
            "time_step",
            "rtol",
            "atol_factor",
            "decay_tol",
            "max_duration",
            "band_ratio",
            "min_input_ratio",
        ],
        negative=["f_max_hz", "exponential_window", "max_duration", "duration"],
        zero=["f_max_hz", "max_duration"],
        none_ok=["width", "duration", "samples_per_period", "time_step"],
    )
    case("range", "Pulse(band_ratio=1.5)", lambda: pulse(band_ratio=1.5), "band_ratio")
    case("range", "Pulse(rtol=0.1)", lambda: pulse(rtol=0.1), "rtol")
    case("name", "Pulse(shape='square')", lambda: pulse(shape="square"), "shape")
    case("type", "Pulse(symmetric='yes')", lambda: pulse(symmetric="yes"), "symmetric")
    case("non-finite", "Pulse(amplitude={'y': nan})", lambda: pulse(amplitude={"y": np.nan}), "amplitude")
    case("complex", "Pulse(amplitude=complex)", lambda: pulse(amplitude=1e-6 + 1j), "amplitude")
    case("name", "Pulse(amplitude={'w': 1e-6})", lambda: pulse(amplitude={"w": 1e-6}), "amplitude")
    case(
        "range",
        "Pulse(samples_per_period=1.5: beyond Nyquist)",
        lambda: pulse(samples_per_period=1.5),
        ("samples_per_period", "nyquist"),
    )

    def harm(**kw):
        return W().Harmonic(**kw)

    for p in ("n_periods", "samples_per_period"):
        case("type", f"Harmonic({p}=2.5)", lambda p=p: harm(**{p: 2.5}), p)
        case("range", f"Harmonic({p}=0)", lambda p=p: harm(**{p: 0}), p)
    scalar_cases(
        "Harmonic",
        harm,
        ["settle_time", "rtol", "settle_tol", "periodicity_tol"],
        negative=["settle_time"],
        none_ok=["settle_time"],
    )
    case("complex", "Harmonic(omega=complex)", lambda: harm(omega=[1.0 + 1j, 2.0]), "omega")
    case("non-finite", "Harmonic(omega=nan)", lambda: harm(omega=[1.0, np.nan]), "omega")
    case("shape", "Harmonic(omega decreasing)", lambda: harm(omega=[2.0, 1.0]), "omega")

    ident = W().identify
    case("complex", "identify(omega=complex)", lambda: ident(rigid_model(), op(), omega=grid() + 1j), "omega")
    case(
        "non-finite",
        "identify(omega with nan)",
        lambda: ident(rigid_model(), op(), omega=np.r_[grid()[:-1], np.nan]),
        "omega",
    )
    case(
        "shape", "identify(omega decreasing)", lambda: ident(rigid_model(), op(), omega=grid()[::-1]), "omega"
    )
    case(
        "range",
        "identify(omega beyond the pulse band)",
        lambda: ident(rigid_model(), op(), omega=np.linspace(0, 2 * math.pi * 400, 50)),
        "omega",
    )
    case("name", "identify(dofs='lateral')", lambda: ident(rigid_model(), op(), dofs="lateral"), "dofs")
    case("name", "identify(dofs=('y', 'w'))", lambda: ident(rigid_model(), op(), dofs=("y", "w")), "dofs")
    case("type", "identify(excitation='pulse')", lambda: ident(rigid_model(), op(), "pulse"), "excitation")
    case("type", "identify(op=None)", lambda: ident(rigid_model(), None), "op")
    case("type", "identify(model=propeller)", lambda: ident(ref().propeller("rigid"), op()), "model")
    case(
        "non-finite",
        "identify(linearity_tol=nan)",
        lambda: ident(rigid_model(), op(), check_linearity=True, linearity_tol=np.nan),
        "linearity_tol",
    )
    case("type", "identify(mirror='yes')", lambda: ident(rigid_model(), op(), mirror="yes"), "mirror")
    case(
        "record",
        "identify(Pulse(f_max_hz=90, exponential_window=1000))",
        lambda: ident(rigid_model(), op(), W().Pulse(f_max_hz=90, exponential_window=1000)),
        "exponential_window",
        expect="warn",
    )
    case(
        "record",
        "identify(Pulse(f_max_hz=90, exponential_window=600))",
        lambda: ident(rigid_model(), op(), W().Pulse(f_max_hz=90, exponential_window=600), omega=grid()),
        "exponential_window",
        expect="warn",
    )
    case(
        "record",
        "identify(Pulse(exponential_window=1e5))",
        lambda: ident(rigid_model(), op(), W().Pulse(exponential_window=1e5), omega=grid()),
        "exponential_window",
        expect="warn",
    )

    def _max_duration_exceeded():
        tmx = ident(rigid_model(), op(), W().Pulse(max_duration=0.05), omega=grid())
        lengths = tmx.provenance["diagnostics"]["record_length_s"]
        if max(lengths.values()) > 0.05:
            return "exceeded"  # a result although the bound was exceeded: silent
        return None

    case(
        "record",
        "identify(Pulse(max_duration=0.05)): record longer than allowed",
        _max_duration_exceeded,
        "max_duration",
        expect="none-or-error",
    )
    case("record", "Pulse(duration shorter than the pulse)", lambda: W().Pulse(duration=0.01), "duration")
    case(
        "type",
        "houbolt_reed(theodorsen='yes')",
        lambda: W().houbolt_reed(ref().propeller("rigid"), op(), theodorsen="yes"),
        "theodorsen",
    )
    case("type", "houbolt_reed(op=None)", lambda: W().houbolt_reed(ref().propeller("rigid"), None), "op")

    # ---- solvers ----
    for p, val, cls in [
        ("rtol", np.nan, "non-finite"),
        ("rtol", -1.0, "range"),
        ("max_iter", 2.5, "type"),
        ("max_iter", 0, "range"),
        ("weight", 1j, "complex"),
        ("relaxation", 2.0, "range"),
        ("relaxation", np.inf, "non-finite"),
    ]:
        case(
            cls,
            f"pk_solve({p}={val!r})",
            lambda p=p, val=val: W().pk_solve(pylon(), tm(), op(), **{p: val}),
            p,
        )
    case(
        "complex",
        "pk_solve(initial=complex with nan)",
        lambda: W().pk_solve(pylon(), tm(), op(), initial=[np.nan + 1j]),
        "initial",
    )
    case("type", "pk_solve(structure='pylon')", lambda: W().pk_solve("pylon", tm(), op()), "structure")
    case("type", "pk_solve(spectra=3)", lambda: W().pk_solve(pylon(), 3, op()), "spectra")
    case(
        "complex",
        "g_method(omega=complex)",
        lambda: W().g_method(pylon(), tm(), op(), omega=grid()[:50] + 1j),
        "omega",
    )
    case(
        "non-finite",
        "g_method(omega with nan)",
        lambda: W().g_method(pylon(), tm(), op(), omega=np.r_[grid()[:49], np.nan]),
        "omega",
    )
    case("non-finite", "g_method(xtol=nan)", lambda: W().g_method(pylon(), tm(), op(), xtol=np.nan), "xtol")
    case(
        "complex",
        "g_method(weight=complex)",
        lambda: W().g_method(pylon(), tm(), op(), weight=1 + 1j),
        "weight",
    )

    def cfrf(**kw):
        from whirlrom.solvers.cfrf import cfrf_modes

        return cfrf_modes(pylon(), tm(), op(), **kw)

    case("name", "cfrf_modes(weighting='flat')", lambda: cfrf(weighting="flat"), "weighting")
    case("non-finite", "cfrf_modes(tol=nan)", lambda: cfrf(tol=np.nan), "tol")
    case("type", "cfrf_modes(n_poles=2.5)", lambda: cfrf(n_poles=2.5), "n_poles")
    case("complex", "cfrf_modes(omega=complex)", lambda: cfrf(omega=grid() + 1j), "omega")

    def floq(**kw):
        from whirlrom.coupling.nonlinear import CoupledPropellerModel
        from whirlrom.solvers.floquet import floquet_analysis

        cm = CoupledPropellerModel(pylon(), rigid_model())
        return floquet_analysis(cm, kw.pop("op", op()), **kw)

    case("type", "floquet_analysis(n_samples=4.5)", lambda: floq(n_samples=4.5), "n_samples")
    case("range", "floquet_analysis(n_samples=0)", lambda: floq(n_samples=0), "n_samples")
    case("name", "floquet_analysis(method='rk4')", lambda: floq(method="rk4"), "method")
    case("non-finite", "floquet_analysis(rtol=nan)", lambda: floq(rtol=np.nan), "rtol")
    case(
        "range",
        "floquet_analysis(op at rest)",
        lambda: floq(op=W().OperatingPoint(0.0, 0.0)),
        ("rotor_speed", "op"),
    )

    mac = W().mac
    case("non-finite", "mac(phi with nan)", lambda: mac(np.array([[np.nan], [1.0]]), np.ones((2, 1))), "phi")
    case("shape", "mac(rows differ)", lambda: mac(np.ones((2, 1)), np.ones((3, 1))), ("psi", "phi"))
    track = W().track_modes
    case(
        "non-finite",
        "track_modes(eigenvalues with nan)",
        lambda: track([np.array([-1 + 1j, np.nan]), np.array([-1 + 1j, -2 + 2j])]),
        "eigenvalues",
    )
    case("shape", "track_modes(no step)", lambda: track([]), "eigenvalues")
    case("range", "track_modes(weight=-1)", lambda: track([np.array([-1 + 1j])] * 2, weight=-1.0), "weight")
    t = np.arange(200) * 0.01
    y = np.exp(-0.3 * t) * np.cos(5 * t)
    case(
        "non-finite", "matrix_pencil(y with nan)", lambda: W().matrix_pencil(np.r_[y[:-1], np.nan], 0.01), "y"
    )
    case("non-finite", "matrix_pencil(dt=nan)", lambda: W().matrix_pencil(y, np.nan), "dt")
    case("complex", "matrix_pencil(dt=complex)", lambda: W().matrix_pencil(y, 0.01 + 1j), "dt")
    case("range", "era(dt=0)", lambda: W().era(y, 0.0), "dt")
    case("type", "era(order=2.5)", lambda: W().era(y, 0.01, order=2.5), "order")

    # ---- cases and sweeps ----
    def wcase(**kw):
        c = ref().case("rigid", n_speeds=3)
        return c.replace(**kw)

    case(
        "non-finite",
        "WhirlCase(rotor_speeds with nan)",
        lambda: wcase(rotor_speeds=(50.0, np.nan, 90.0)),
        "rotor_speeds",
    )
    case(
        "complex",
        "WhirlCase(rotor_speeds complex)",
        lambda: wcase(rotor_speeds=(50.0 + 1j, 90.0)),
        "rotor_speeds",
    )
    case("type", "WhirlCase(rotor_speeds='fast')", lambda: wcase(rotor_speeds="fast"), "rotor_speeds")
    scalar_cases(
        "WhirlCase",
        wcase,
        ["advance_ratio", "density", "band_hz"],
        negative=["advance_ratio", "density", "band_hz"],
    )
    case("type", "WhirlCase(n_frequencies=1e3)", lambda: wcase(n_frequencies=1e3), "n_frequencies")
    case("type", "WhirlCase(structure='pylon')", lambda: wcase(structure="pylon"), "structure")
    case("type", "WhirlCase(excitation='pulse')", lambda: wcase(excitation="pulse"), "excitation")
    case(
        "name", "WhirlCase(identified_dofs=('w',))", lambda: wcase(identified_dofs=("w",)), "identified_dofs"
    )
    case("type", "WhirlCase(fit_options=3)", lambda: wcase(fit_options=3), "fit_options")
    case(
        "complex",
        "WhirlCase.operating_point(rotor_speed=complex)",
        lambda: wcase().operating_point(100 + 1j),
        "rotor_speed",
    )
    case("non-finite", "WhirlCase.airspeed(rotor_speed=nan)", lambda: wcase().airspeed(np.nan), "rotor_speed")

    fs = W().flutter_sweep
    case("name", "flutter_sweep(method='vlm')", lambda: fs(wcase(), "vlm"), "method")
    case(
        "non-finite",
        "flutter_sweep(rotor_speeds with nan)",
        lambda: fs(wcase(), "exact", [50.0, np.nan, 90.0]),
        "rotor_speeds",
    )
    case(
        "complex",
        "flutter_sweep(rotor_speeds complex)",
        lambda: fs(wcase(), "exact", [50.0 + 1j, 90.0]),
        "rotor_speeds",
    )
    case(
        "shape",
        "flutter_sweep(rotor_speeds decreasing)",
        lambda: fs(wcase(), "exact", [90.0, 50.0]),
        "rotor_speeds",
    )
    case("type", "flutter_sweep(rotor_speeds='fast')", lambda: fs(wcase(), "exact", "fast"), "rotor_speeds")
    case(
        "non-finite",
        "flutter_sweep(damping_max=nan)",
        lambda: fs(wcase(), "exact", [50.0, 90.0], damping_max=np.nan),
        "damping_max",
    )
    case(
        "complex",
        "flutter_sweep(flutter_rtol=complex)",
        lambda: fs(wcase(), "exact", [50.0, 90.0], flutter_rtol=1e-6j),
        "flutter_rtol",
    )
    case("type", "flutter_sweep(case='reference')", lambda: fs("reference", "exact"), "case")
    case("type", "flutter_sweep(options=3)", lambda: fs(wcase(), "exact", [50.0, 90.0], options=3), "options")
    case("type", "register_method(solve=3)", lambda: W().register_method("fuzz-method", 3), "solve")

    # ---- plotting ----
    def plot(fn):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        try:
            return fn()
        finally:
            plt.close("all")

    case(
        "non-finite",
        "plot_spectra(f_max_hz=nan)",
        lambda: plot(lambda: W().plot_spectra(tm(), f_max_hz=np.nan)),
        "f_max_hz",
    )
    case(
        "name",
        "plot_spectra(magnitude='log2')",
        lambda: plot(lambda: W().plot_spectra(tm(), magnitude="log2")),
        "magnitude",
    )
    case(
        "name",
        "plot_spectra(entries=[('Fq', 'y')])",
        lambda: plot(lambda: W().plot_spectra(tm(), entries=[("Fq", "y")])),
        ("entries", "Fq"),
    )
    case(
        "name",
        "plot_spectra(phase_unit='grad')",
        lambda: plot(lambda: W().plot_spectra(tm(), phase_unit="grad")),
        "phase_unit",
    )
    case("type", "plot_spectra(tm_or_list=3)", lambda: plot(lambda: W().plot_spectra(3)), "tm_or_list")
    case("name", "plot_sweep(x='time')", lambda: plot(lambda: W().plot_sweep(_sweep(), x="time")), "x")
    case("type", "plot_sweep(sweeps=3)", lambda: plot(lambda: W().plot_sweep(3)), "sweeps")

    # ---- files ----
    file_cases()


@cache
def _sweep():
    c = ref().case("rigid", n_speeds=4)
    return W().flutter_sweep(c, "exact", find_flutter=True)


def _copy(src: str, name: str) -> str:
    dst = os.path.join(workdir(), name)
    shutil.copyfile(src, dst)
    return dst


@cache
def saved():
    d = workdir()
    paths = {
        "rom": os.path.join(d, "rom.h5"),
        "tm": os.path.join(d, "tm.h5"),
        "sweep": os.path.join(d, "sweep.h5"),
    }
    rom().save(paths["rom"])
    tm().save(paths["tm"])
    _sweep().save(paths["sweep"])
    return paths


def _alter(path: str, dataset: str, fn) -> None:
    import h5py

    with h5py.File(path, "r+") as f:
        data = f[dataset][()]
        f[dataset][...] = fn(np.array(data))


def _alter_attr(path: str, name: str, value) -> None:
    import h5py

    with h5py.File(path, "r+") as f:
        f.attrs[name] = value


def _loads_silently(loader, path, check=None):
    """Load ``path``; a loaded object (optionally passing ``check``) is a silent acceptance."""
    obj = loader(path)
    if check is not None:
        check(obj)
    return obj


def file_cases():
    def altered_A():
        p = _copy(saved()["rom"], "rom_altered_A.h5")

        def flip(A):
            A = A.copy()
            k = int(np.argmax(np.abs(np.diag(A))))
            A[k, k] = abs(A[k, k]) * 0.5  # a stable pole moved into the right half plane
            return A

        _alter(p, "A", flip)
        r = W().PropellerROM.load(p)
        return r.is_stable

    case(
        "file",
        "PropellerROM.load(A altered: a pole in the right half plane)",
        altered_A,
        ("rom_altered_A", "A", "checksum", "poles"),
    )

    def altered_H():
        p = _copy(saved()["tm"], "tm_altered_H.h5")
        _alter(p, "H", lambda H: np.where(np.arange(H.shape[0])[:, None, None, None] == 10, H * 1.01, H))
        return W().TransferMatrix.load(p)

    case(
        "file",
        "TransferMatrix.load(one spectrum value changed by 1 %)",
        altered_H,
        ("tm_altered_H", "checksum", "H"),
    )

    def altered_sweep():
        p = _copy(saved()["sweep"], "sweep_altered.h5")
        _alter(p, "eigenvalues", lambda L: L * 1.1)
        return W().FlutterSweep.load(p)

    case("file", "FlutterSweep.load(eigenvalues scaled)", altered_sweep, ("sweep_altered", "checksum"))

    def sweep_meta(value, name):
        def run():
            p = _copy(saved()["sweep"], f"sweep_meta_{name}.h5")
            _alter_attr(p, "flutter_points", value)
            return W().FlutterSweep.load(p)

        return run

    case(
        "file",
        "FlutterSweep.load(flutter_points = '[{\"speed\": 3}]')",
        sweep_meta('[{"speed": 3}]', "keys"),
        ("sweep_meta_keys", "flutter_points"),
    )
    case(
        "file",
        "FlutterSweep.load(flutter_points = 'not json')",
        sweep_meta("not json", "json"),
        ("sweep_meta_json", "flutter_points"),
    )
    case(
        "file",
        "FlutterSweep.load(flutter_points = '3')",
        sweep_meta("3", "scalar"),
        ("sweep_meta_scalar", "flutter_points"),
    )

    def sweep_method(value):
        def run():
            p = _copy(saved()["sweep"], "sweep_meta_method.h5")
            _alter_attr(p, "method", value)
            return W().FlutterSweep.load(p)

        return run

    case("file", "FlutterSweep.load(method = '3')", sweep_method("3"), ("sweep_meta_method", "method"))

    def truncated(kind):
        def run():
            p = _copy(saved()[kind], f"{kind}_truncated.h5")
            size = os.path.getsize(p)
            with open(p, "r+b") as fh:
                fh.truncate(size // 2)
            loader = {
                "rom": W().PropellerROM.load,
                "tm": W().TransferMatrix.load,
                "sweep": W().FlutterSweep.load,
            }[kind]
            return loader(p)

        return run

    for kind in ("rom", "tm", "sweep"):
        case("file", f"{kind} load (file truncated to half)", truncated(kind), f"{kind}_truncated")

    def foreign():
        p = _copy(saved()["rom"], "really_a_rom.h5")
        return W().TransferMatrix.load(p)

    case("file", "TransferMatrix.load(a ROM file)", foreign, "really_a_rom")

    def not_hdf5():
        p = os.path.join(workdir(), "notes.h5")
        with open(p, "w") as fh:
            fh.write("not an HDF5 file\n")
        return W().PropellerROM.load(p)

    case("file", "PropellerROM.load(text file)", not_hdf5, "notes.h5")

    def long_name(n):
        def run():
            d = os.path.join(workdir(), f"long{n}")
            os.makedirs(d, exist_ok=True)
            p = os.path.join(d, "r" * (n - 3) + ".h5")
            rom().save(p)
            return None  # success is the right answer

        return run

    for n in (242, 250, 255):
        CASES.append(
            (
                "file",
                f"PropellerROM.save(valid {n}-character file name)",
                long_name(n),
                ("r" * 10,),
                "success",
            )
        )

    def unwritable():
        d = os.path.join(workdir(), "readonly")
        os.makedirs(d, exist_ok=True)
        os.chmod(d, 0o555)
        try:
            rom().save(os.path.join(d, "rom.h5"))
        finally:
            os.chmod(d, 0o755)

    if os.geteuid() != 0:
        case("file", "PropellerROM.save(into a read-only folder)", unwritable, ("readonly", "rom.h5"))

    def missing_dir():
        rom().save(os.path.join(workdir(), "no", "such", "dir", "rom.h5"))

    case("file", "PropellerROM.save(missing folder)", missing_dir, ("no/such/dir",))

    def orphan_cleanup():
        """A dead writer's temporary file (from a killed process) must not stay forever."""
        import subprocess

        d = os.path.join(workdir(), "orphans")
        os.makedirs(d, exist_ok=True)
        dest = os.path.join(d, "rom.h5")
        code = (
            "import os, whirlrom, whirlrom.io as wio\n"
            f"with wio.write_file({dest!r}, 'PropellerROM', 1) as f:\n"
            "    os._exit(9)\n"
        )
        subprocess.run([sys.executable, "-c", code], check=False, env={**os.environ})
        tmps = [n for n in os.listdir(d) if n.endswith(".tmp")]
        old = time.time() - 7 * 24 * 3600
        for n in tmps:
            os.utime(os.path.join(d, n), (old, old))
        rom().save(dest)  # the next write in the folder
        left = [n for n in os.listdir(d) if n.endswith(".tmp")]
        if left:
            return "left"  # silent: the orphan stays
        return None

    CASES.append(
        (
            "file",
            "orphaned temp file of a killed writer cleaned by the next write",
            orphan_cleanup,
            ("tmp",),
            "success-clean",
        )
    )


# ----------------------------------------------------------------------------------------
# running and classifying
# ----------------------------------------------------------------------------------------
class _Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise _Timeout()


def _named(text: str, names) -> bool:
    """Whether ``text`` names one of ``names`` as a word (short names case-sensitively)."""
    import re

    for n in names:
        flags = re.IGNORECASE if len(n) > 2 else 0
        if re.search(rf"(?<![A-Za-z0-9_]){re.escape(n)}(?![A-Za-z0-9_])", text, flags):
            return True
    return False


def run_case(fn, names, expect):
    t0 = time.perf_counter()
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(TIME_LIMIT_S)
    detail = ""
    try:
        with warnings.catch_warnings(record=True) as ws:
            warnings.simplefilter("always")
            out = fn()
    except _Timeout:
        return "hang", f"no answer in {TIME_LIMIT_S} s", time.perf_counter() - t0
    except (TypeError, ValueError, OSError) as exc:
        msg = f"{type(exc).__name__}: {exc}"
        if expect.startswith("success"):
            return "cryptic", "failed: " + msg, time.perf_counter() - t0
        return ("clear" if _named(str(exc), names) else "cryptic"), msg, time.perf_counter() - t0
    except Exception as exc:  # noqa: BLE001 - classifying is the point
        tb = traceback.extract_tb(exc.__traceback__)[-1]
        return (
            "cryptic",
            f"{type(exc).__name__}: {exc} [{os.path.basename(tb.filename)}:{tb.lineno}]",
            time.perf_counter() - t0,
        )
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    dt = time.perf_counter() - t0
    if expect == "none-or-error":
        return ("clear", "honoured", dt) if out is None else ("silent", f"result: {out}", dt)
    if expect == "success":
        return "clear", "succeeded", dt
    if expect == "success-clean":
        return ("clear", "cleaned", dt) if out is None else ("silent", f"result: {out}", dt)
    relevant = [w for w in ws if issubclass(w.category, UserWarning) and _named(str(w.message), names)]
    if relevant:
        w = relevant[0]
        return "warned", f"{w.category.__name__}: {w.message}", dt
    others = sorted({w.category.__name__ for w in ws})
    detail = f"returned {type(out).__name__}" + (f" ({out!r})" if isinstance(out, str | bool) else "")
    if others:
        detail += f"; unrelated warnings {others}"
    return "silent", detail, dt


OUTCOMES = ("clear", "warned", "cryptic", "silent", "hang")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write every case and its outcome to this JSON file")
    ap.add_argument("--only", choices=sorted(CLASSES), help="run one input class")
    ap.add_argument("-v", "--verbose", action="store_true", help="one line per case")
    args = ap.parse_args(argv)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    build_cases()
    rows = []
    counts: dict[str, Counter] = defaultdict(Counter)
    t_all = time.perf_counter()
    for cls, name, fn, names, expect in CASES:
        if args.only and cls != args.only:
            continue
        outcome, detail, dt = run_case(fn, names, expect)
        if outcome == "warned" and expect == "error":
            outcome_key = "warned"
        else:
            outcome_key = outcome
        counts[cls][outcome_key] += 1
        rows.append(
            {
                "class": cls,
                "case": name,
                "outcome": outcome,
                "expect": expect,
                "detail": detail,
                "seconds": round(dt, 3),
            }
        )
        if args.verbose:
            print(f"{outcome:8s} {cls:10s} {name:70s} {detail[:160]}", flush=True)
    total = Counter()
    print(f"\n{'input class':12s} {'cases':>6s} " + " ".join(f"{o:>8s}" for o in OUTCOMES))
    for cls in CLASSES:
        if cls not in counts:
            continue
        c = counts[cls]
        total.update(c)
        print(f"{cls:12s} {sum(c.values()):6d} " + " ".join(f"{c[o]:8d}" for o in OUTCOMES))
    print(f"{'total':12s} {sum(total.values()):6d} " + " ".join(f"{total[o]:8d}" for o in OUTCOMES))
    print(f"({time.perf_counter() - t_all:.0f} s)")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(
                {"classes": CLASSES, "cases": rows, "counts": {k: dict(v) for k, v in counts.items()}},
                fh,
                indent=1,
            )
    with contextlib.suppress(OSError):
        shutil.rmtree(workdir())


if __name__ == "__main__":
    main()
