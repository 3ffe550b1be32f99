"""Input checks at the public boundary: complex where real is expected, mass matrices,
non-finite values, and what a pulse record can support (exponential window, max_duration).

Every bad input asserts the error type and that the message names the offending argument.
"""

from __future__ import annotations

import dataclasses
import math
import re
import warnings

import numpy as np
import pytest

import whirlrom
from whirlrom import reference
from whirlrom.coupling import CoupledSystem
from whirlrom.identification.window import window_error
from whirlrom.structure import ModalStructure
from whirlrom.warnings import ConditioningWarning, IdentificationWarning


def _named(name):
    """``match`` pattern: the message names ``name`` as a word."""
    return rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])"


@pytest.fixture(scope="module")
def rigid_model():
    return whirlrom.PropellerModel(reference.propeller("rigid"))


@pytest.fixture(scope="module")
def lin(rigid_model):
    return rigid_model.linearize(reference.operating_point())


# ---- complex where real is expected ---------------------------------------------------------
def test_transfer_refuses_complex_omega(lin):
    # acceptance: linearize(op).transfer raising on complex omega (also with zero imaginary part)
    for omega in (np.array([10.0 + 1.0j]), np.array([10.0 + 0.0j]), [5.0, 6.0 + 2j]):
        with pytest.raises(TypeError, match=_named("omega")):
            lin.transfer(omega)


@pytest.mark.parametrize("value", [0.2 + 0.01j, np.full(8, 0.2 + 0.0j), [0.2] * 7 + [0.2 + 1e-3j]])
def test_propeller_refuses_complex_chord(value):
    kw = {f.name: getattr(reference.propeller(), f.name) for f in dataclasses.fields(whirlrom.Propeller)}
    with pytest.raises(TypeError, match=_named("chord")):
        whirlrom.Propeller(**{**kw, "chord": value})
    with pytest.raises(TypeError, match=_named("chord")):
        whirlrom.Propeller(**{**kw, "chord": "wide"})


@pytest.mark.parametrize("name", ["M", "D", "K", "Phi_hub", "gyro"])
def test_modal_structure_refuses_complex_matrices(name):
    args = {
        "M": 40.0 * np.eye(2),
        "D": np.zeros((2, 2)),
        "K": 2.5e4 * np.eye(2),
        "Phi_hub": reference.pylon().Phi,
        "gyro": np.array([[0.0, 2.0], [-2.0, 0.0]]),
    }
    args[name] = args[name] + 1e-3j
    with pytest.raises(TypeError, match=_named(name)):
        ModalStructure(**args)


@pytest.mark.parametrize("name", ["A", "B", "C", "D"])
def test_hub_state_space_refuses_complex_matrices(name):
    args = {"A": -np.eye(2), "B": np.zeros((3, 2, 6)), "C": np.zeros((6, 2)), "D": np.zeros((3, 6, 6))}
    args[name] = args[name] + 1j
    with pytest.raises(TypeError, match=_named(name)):
        whirlrom.HubStateSpace(**args)


def test_scalars_refuse_complex():
    with pytest.raises(TypeError, match=_named("rotor_speed")):
        whirlrom.OperatingPoint(airspeed=100.0, rotor_speed=144.0 + 1j)
    with pytest.raises(TypeError, match=_named("rpm")):
        whirlrom.OperatingPoint.from_rpm(100.0, np.complex128(1380.0))
    with pytest.raises(TypeError, match=_named("rotor_speeds")):
        reference.case("rigid").replace(rotor_speeds=(50.0 + 1j, 90.0))


# ---- mass matrices ----------------------------------------------------------------------------
def _modal(M):
    return ModalStructure(M, np.zeros((2, 2)), 2.5e4 * np.eye(2), reference.pylon().Phi)


def test_mass_matrix_must_be_symmetric_positive_definite():
    with pytest.raises(ValueError, match=_named("M")) as err:
        _modal(np.diag([40.0, -1.0]))
    assert "positive definite" in str(err.value)
    with pytest.raises(ValueError, match=_named("M")):
        _modal(np.diag([40.0, 0.0]))
    with pytest.raises(ValueError, match=_named("M")) as err:
        _modal(np.array([[40.0, 5.0], [0.0, 40.0]]))
    assert "symmetric" in str(err.value)


def test_ill_conditioned_mass_is_warned():
    with pytest.warns(ConditioningWarning, match=_named("M")) as rec:
        _modal(np.diag([40.0, 40e-13]))
    assert "1.000e+13" in str(rec[0].message)  # the condition number is reported
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConditioningWarning)
        _modal(np.diag([40.0, 40e-6]))  # 1e6: accurate to 1e-10, no warning


class _UserStructure:
    """A structure of the protocol that is not a whirlrom class (no constructor checks)."""

    def __init__(self, **kw):
        self.M = kw.get("M", 40.0 * np.eye(2))
        self.K = kw.get("K", 2.5e4 * np.eye(2))
        self.Phi = kw.get("Phi", reference.pylon().Phi)
        self._D = kw.get("D", np.zeros((2, 2)))
        self.dofs = ("theta", "psi")

    def D(self, rotor_speed=0.0):
        return self._D


@pytest.mark.parametrize(
    "kw, error, name",
    [
        ({"M": np.diag([40.0, -3.0])}, ValueError, "structure.M"),
        ({"M": np.array([[40.0, 4.0], [0.0, 40.0]])}, ValueError, "structure.M"),
        ({"M": 40.0 * np.eye(2) + 1j}, TypeError, "structure.M"),
        ({"K": np.full((2, 2), np.nan)}, ValueError, "structure.K"),
        ({"Phi": np.full((6, 2), np.inf)}, ValueError, "structure.Phi"),
        ({"D": np.full((2, 2), np.nan)}, ValueError, "structure.D(0)"),
        ({"K": np.eye(3)}, ValueError, "structure.K"),
    ],
)
def test_user_structures_are_checked_like_modal_structures(lin, kw, error, name):
    st = _UserStructure(**kw)
    with pytest.raises(error, match=re.escape(name)):
        CoupledSystem(st, lin, reference.operating_point())
    with pytest.raises(error, match=re.escape(name)):
        whirlrom.pk_solve(st, lin, reference.operating_point())


# ---- NaN and inf --------------------------------------------------------------------------------
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_rotor_speeds_are_refused(bad):
    case = reference.case("rigid", n_speeds=3)
    with pytest.raises(ValueError, match=_named("rotor_speeds")):
        case.replace(rotor_speeds=(50.0, bad, 90.0))
    with pytest.raises(ValueError, match=_named("rotor_speeds")):
        whirlrom.flutter_sweep(case, "exact", [50.0, bad, 90.0])
    with pytest.raises(ValueError, match=_named("rotor_speed")):
        whirlrom.OperatingPoint(airspeed=100.0, rotor_speed=bad)
    with pytest.raises(ValueError, match=_named("rotor_speed")):
        case.airspeed([50.0, bad])
    with pytest.raises(ValueError, match=_named("rotor_speed")):
        reference.pylon().D(bad)


def test_non_finite_grids_and_excitations_are_refused(rigid_model, lin):
    w = np.linspace(0.0, 100.0, 11)
    bad = np.r_[w[:-1], np.nan]
    with pytest.raises(ValueError, match=_named("omega")):
        lin.transfer(bad)
    with pytest.raises(ValueError, match=_named("omega")):
        whirlrom.TransferMatrix(bad, np.zeros((11, 6, 6)))
    with pytest.raises(ValueError, match=_named("omega")):
        whirlrom.identify(rigid_model, reference.operating_point(), omega=bad)
    with pytest.raises(ValueError, match=_named("amplitude")):
        whirlrom.Pulse(amplitude={"y": np.nan})
    with pytest.raises(ValueError, match=_named("f_max_hz")):
        whirlrom.Pulse(f_max_hz=np.inf)
    with pytest.raises(ValueError, match=re.escape("eigenvalues[0]")):
        whirlrom.track_modes([np.array([-1 + 1j, np.nan]), np.array([-1 + 1j, -2 + 2j])])


def test_floquet_refuses_a_nan_tolerance_instead_of_hanging(rigid_model):
    from whirlrom.coupling.nonlinear import CoupledPropellerModel
    from whirlrom.solvers.floquet import floquet_analysis

    coupled = CoupledPropellerModel(reference.pylon(), rigid_model)
    for name in ("rtol", "atol"):
        with pytest.raises(ValueError, match=_named(name)):
            floquet_analysis(coupled, reference.operating_point(), **{name: np.nan})


def test_case_fields_are_checked():
    case = reference.case("rigid", n_speeds=3)
    with pytest.raises(TypeError, match=_named("excitation")):
        case.replace(excitation="pulse")
    with pytest.raises(ValueError, match=_named("identified_dofs")):
        case.replace(identified_dofs=("w",))
    with pytest.raises(TypeError, match=_named("fit_options")):
        case.replace(fit_options=3)
    with pytest.raises(TypeError, match=_named("n_speeds")):
        reference.case("rigid", n_speeds=12.5)
    with pytest.raises(TypeError, match=_named("options")):
        whirlrom.flutter_sweep(case, "exact", options=3)


# ---- what a pulse record can support ------------------------------------------------------------
def test_exponential_window_beyond_the_record_is_refused_with_the_bound(rigid_model):
    # acceptance: identify(..., excitation=Pulse(f_max_hz=90, exponential_window=1000))
    op = reference.operating_point()
    with pytest.raises(ValueError, match=_named("exponential_window")) as err:
        whirlrom.identify(rigid_model, op, excitation=whirlrom.Pulse(f_max_hz=90, exponential_window=1000))
    msg = str(err.value)
    bound = float(re.search(r"exponential_window <= ([0-9.e+]+) 1/s", msg).group(1))
    assert 100 < bound < 1000


@pytest.mark.parametrize("blade", ["rigid", pytest.param("flap", marks=pytest.mark.slow)])
def test_window_error_estimate_brackets_the_measured_error(blade):
    """The estimate of window_error against the identified spectra's error with respect to the
    exact linearisation at s = a + i omega (an independent path): at the window the warning
    recommends the error stays below 1e-4, and at larger windows the estimate is within a
    factor 0.5..30 of the measured error (observed: rigid 10x at a = 300 1/s, flap 0.7x at
    a = 380 1/s)."""
    model = whirlrom.PropellerModel(reference.propeller(blade))
    op = reference.operating_point()
    lin = model.linearize(op)
    omega = np.linspace(0.0, 2 * math.pi * 90.0, 181)

    def measured(a, **kw):
        tm = whirlrom.identify(model, op, excitation=whirlrom.Pulse(exponential_window=a, **kw), omega=omega)
        exact = whirlrom.TransferMatrix.from_function(omega, lambda w: lin.transfer_s(a + 1j * w))
        return tm.relative_error(exact.select(inputs=tm.inputs)).max(ignore_small=1e-6)

    with pytest.warns(IdentificationWarning, match=_named("exponential_window")) as rec:
        e_300 = measured(300.0)
    recommended = float(re.search(r"exponential_window <= ([0-9.e+]+) 1/s", str(rec[0].message)).group(1))
    est_300 = window_error(whirlrom.Pulse(exponential_window=300.0), omega)
    assert est_300 / 30 < e_300 < 2 * est_300
    with warnings.catch_warnings():
        warnings.simplefilter("error", IdentificationWarning)
        e_rec = measured(recommended)
    # observed 8e-6 (rigid), 2e-5 (flap) at ~254 1/s
    assert e_rec < 1e-4


def test_max_duration_is_refused_below_the_shortest_record():
    p = whirlrom.Pulse()
    with pytest.raises(ValueError, match=_named("max_duration")) as err:
        whirlrom.Pulse(max_duration=0.05)
    assert f"{p.min_record + p.step:.6g}" in str(err.value)  # the shortest record it needs
    whirlrom.Pulse(max_duration=p.min_record + p.step)  # exactly enough


def test_max_duration_bounds_the_automatic_record():
    """The flap case's automatic record is about 1.04 s (y) and 1.15 s (theta); with a bound of
    0.4 s the records stop there, and the leakage is reported."""
    model = whirlrom.PropellerModel(reference.propeller("flap"))
    omega = np.linspace(0.0, 2 * math.pi * 90.0, 61)
    with pytest.warns(IdentificationWarning, match=_named("max_duration")):
        tm = whirlrom.identify(
            model, reference.operating_point(), whirlrom.Pulse(max_duration=0.4), omega=omega
        )
    lengths = tm.provenance["diagnostics"]["record_length_s"]
    assert max(lengths.values()) <= 0.4
    assert min(lengths.values()) > 0.4 - 2 * whirlrom.Pulse().step
