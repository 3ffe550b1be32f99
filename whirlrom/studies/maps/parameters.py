"""The quantities a stability map can vary: structural parameters and the operating point.

A map point is a set of parameter values applied to a :class:`~whirlrom.studies.case.WhirlCase`:

* **structural parameters** replace fields of the case's structure. For a
  :class:`~whirlrom.structure.Pylon2DOF` these are its constructor fields (``stiffness_pitch``,
  ``inertia_yaw``, ``pivot_distance``, ``damping_pitch``, ``polar_inertia``,
  ``structural_damping``, ...), the isotropic ``stiffness`` (both springs) and the uncoupled
  frequencies ``pitch_frequency_hz``, ``yaw_frequency_hz`` and ``frequency_hz`` (both); for a
  :class:`~whirlrom.structure.ModalStructure` the diagonal entries ``stiffness[<dof>]``,
  ``mass[<dof>]``, ``damping[<dof>]``, the uncoupled frequency ``frequency_hz[<dof>]`` of a
  coordinate, and ``structural_damping``.
* **operating parameters**: ``rotor_speed`` (rad/s; the airspeed follows the case's constant
  advance ratio unless ``airspeed`` is given too), ``airspeed`` (m/s, at the map's rotor
  speed) and ``density`` (kg/m^3).

The structural parameters, their values and how they change a structure are those of
:mod:`whirlrom.structure.parameters` (the catalogue the design package differentiates): an
uncoupled frequency ``f`` sets the stiffness of its coordinate to ``K = I_total (2 pi f)^2``
with ``I_total`` the structure's inertia plus the blades' rigid-body share when the propeller
model carries the blades (``M_b a^2 + J_b / 2`` for the pitch/yaw pylon: 40 kg m^2 for every
reference case), so that a frequency names the same pylon whatever blade model is coupled.
Frequencies are applied after the other structural parameters of the point (they use the
point's inertia and pivot distance).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ...propeller import OperatingPoint
from ...structure import ModalStructure, Pylon2DOF
from ...structure.parameters import StructuralParameter, describe_parameter, design_parameters

__all__ = [
    "MapParameter",
    "map_parameters",
    "check_parameters",
    "design_value",
    "describe",
    "structure_at",
    "operating_point_at",
    "on_sweep_line",
    "OPERATING",
    "STRUCTURAL",
]

STRUCTURAL = "structure"
OPERATING = "operating"


@dataclass(frozen=True)
class MapParameter:
    """One quantity a stability map can vary.

    Parameters
    ----------
    name : str
        Name used by :func:`whirlrom.stability_map` (e.g. ``'pitch_frequency_hz'``).
    kind : {'structure', 'operating'}
        Whether it changes the structure or the operating point.
    units : str
        SI units of the values (``'Hz'``, ``'N m/rad'``, ``'rad/s'``, ...).
    description : str
        Axis label text (e.g. ``'uncoupled pitch frequency'``).
    low : float or None
        Smallest valid value (None: unbounded).
    low_open : bool
        Whether ``low`` itself is excluded.
    stiffness_of : tuple of str
        Structural coordinates whose stiffness the parameter sets (two parameters that set
        the same stiffness cannot be given together).
    """

    name: str
    kind: str
    units: str
    description: str
    low: float | None = None
    low_open: bool = False
    stiffness_of: tuple[str, ...] = ()

    def check(self, values) -> np.ndarray:
        """``values`` as a float array after the range check (ValueError naming the parameter).

        Parameters
        ----------
        values : float or array_like
            Values of this parameter, in :attr:`units`.
        """
        arr = np.asarray(values, float)
        if self.low is not None:
            bad = arr <= self.low if self.low_open else arr < self.low
            if np.any(bad):
                op = ">" if self.low_open else ">="
                raise ValueError(
                    f"{self.name} must be {op} {self.low:g} {self.units}, got "
                    f"{float(arr[bad].ravel()[0])!r}"
                )
        return arr


_OPERATING = {
    "rotor_speed": MapParameter("rotor_speed", OPERATING, "rad/s", "rotor speed", 0.0, True),
    "airspeed": MapParameter("airspeed", OPERATING, "m/s", "airspeed", 0.0, False),
    "density": MapParameter("density", OPERATING, "kg/m^3", "air density", 0.0, False),
}

# kinds of structural parameter that set a stiffness (two of them on one coordinate conflict)
_SETS_STIFFNESS = ("stiffness", "frequency")


def _from_structure(p: StructuralParameter) -> MapParameter:
    return MapParameter(p.name, STRUCTURAL, p.units, p.description, p.low, p.low_open,
                        p.dofs if p.kind in _SETS_STIFFNESS else ())


def _structural(structure) -> dict[str, StructuralParameter]:
    """The structure catalogue's parameters of ``structure`` (none for other structure types)."""
    if isinstance(structure, Pylon2DOF | ModalStructure):
        return design_parameters(structure)
    return {}


def map_parameters(case) -> dict[str, MapParameter]:
    """Every parameter a stability map of ``case`` can vary, by name.

    Parameters
    ----------
    case : WhirlCase
        The case; its structure type decides the structural parameters (pylon fields and
        frequencies for a :class:`~whirlrom.structure.Pylon2DOF`, diagonal entries for a
        :class:`~whirlrom.structure.ModalStructure`, none for other structures).

    Returns
    -------
    dict of str -> MapParameter
        Structural parameters first, then ``rotor_speed``, ``airspeed``, ``density``.
    """
    out = {name: _from_structure(p) for name, p in _structural(case.structure).items()}
    out.update(_OPERATING)
    return out


def check_parameters(case, names) -> dict[str, MapParameter]:
    """The :class:`MapParameter` of each name, refusing unknown names and conflicting ones.

    Parameters
    ----------
    case : WhirlCase
        The case the names refer to.
    names : sequence of str
        Parameter names (axes and fixed values of a map).

    Raises
    ------
    ValueError
        An unknown name (the message lists the valid ones), or two names that set the same
        stiffness (e.g. ``stiffness_pitch`` and ``pitch_frequency_hz``).
    """
    valid = map_parameters(case)
    out = {}
    for name in names:
        if name not in valid:
            raise ValueError(
                f"unknown stability-map parameter {name!r} for a {type(case.structure).__name__}; "
                f"valid names are {sorted(valid)}"
            )
        out[name] = valid[name]
    owner: dict[str, str] = {}
    for name, p in out.items():
        for dof in p.stiffness_of:
            if dof in owner:
                raise ValueError(
                    f"{owner[dof]!r} and {name!r} both set the stiffness of {dof!r}; give only one of them"
                )
            owner[dof] = name
    return out


def describe(name: str) -> str:
    """Axis-label text of a parameter name (e.g. ``'uncoupled pitch frequency'``).

    Parameters
    ----------
    name : str
        A parameter name of :func:`map_parameters` (any structure type).
    """
    if name in _OPERATING:
        return _OPERATING[name].description
    return describe_parameter(name) or name.replace("_", " ")


def design_value(case, name: str) -> float:
    """The case's own value of parameter ``name`` (its design point; NaN where undefined).

    Parameters
    ----------
    case : WhirlCase
        The case.
    name : str
        A name of :func:`map_parameters`. Isotropic names (``stiffness``, ``frequency_hz``)
        are NaN for an anisotropic pylon; ``rotor_speed`` is the nominal rotor speed (NaN if
        the case has none) and ``airspeed`` the airspeed there.
    """
    check_parameters(case, [name])
    st = case.structure
    if name in _OPERATING:
        om = case.nominal_rotor_speed
        if name == "density":
            return float(case.density)
        if om is None:
            return math.nan
        return float(om) if name == "rotor_speed" else float(case.operating_point(om).airspeed)
    try:
        return _structural(st)[name].value(st, case.propeller)
    except ValueError:  # an isotropic name of an anisotropic pylon
        return math.nan


def structure_at(case, values: Mapping[str, float]):
    """The case's structure with the structural parameters in ``values`` applied.

    Parameters
    ----------
    case : WhirlCase
        The case whose structure is modified.
    values : mapping of str -> float
        Parameter values by name (operating parameters are ignored here); checked by
        :func:`check_parameters` beforehand.

    Returns
    -------
    Pylon2DOF or ModalStructure
        A new structure (the constructor validates it: e.g. a negative stiffness raises
        ValueError).
    """
    st = case.structure
    plain = {k: float(v) for k, v in values.items() if k not in _OPERATING}
    if not plain:
        return st
    catalogue = _structural(st)
    if not catalogue:  # pragma: no cover - names are checked beforehand
        raise ValueError(f"a {type(st).__name__} has no structural map parameters")
    # frequencies last: they use the point's inertia and pivot distance
    order = sorted(plain, key=lambda k: catalogue[k].kind == "frequency")
    for name in order:
        st = catalogue[name].apply(st, plain[name], case.propeller)
    return st


def operating_point_at(
    case, values: Mapping[str, float], nominal_rotor_speed: float | None
) -> OperatingPoint:
    """The operating point of a map point.

    Parameters
    ----------
    case : WhirlCase
        Supplies the advance ratio, tip radius and density.
    values : mapping of str -> float
        Parameter values; ``rotor_speed`` (rad/s), ``airspeed`` (m/s) and ``density``
        (kg/m^3) are read, the others ignored.
    nominal_rotor_speed : float or None
        Rotor speed (rad/s) when ``values`` has none.

    Returns
    -------
    OperatingPoint
        Rotor speed from ``values`` or ``nominal_rotor_speed``; airspeed from ``values`` or
        on the case's constant-advance-ratio line ``V = J Omega R``; density from ``values``
        or the case.
    """
    om = values.get("rotor_speed", nominal_rotor_speed)
    if om is None:
        raise ValueError(
            f"case {case.name or '(unnamed)'} has no nominal_rotor_speed: give rotor_speed= (rad/s) "
            "as a fixed value or an axis of the map"
        )
    om = float(om)
    rho = float(values.get("density", case.density))
    V = float(values["airspeed"]) if "airspeed" in values else float(case.airspeed(om))
    return OperatingPoint(airspeed=V, rotor_speed=om, density=rho)


def on_sweep_line(case, op: OperatingPoint) -> bool:
    """Whether ``op`` lies on the case's constant-advance-ratio line at the case's density
    (where :class:`~whirlrom.SweepContext` caches spectra and ROMs by rotor speed).

    Parameters
    ----------
    case : WhirlCase
        The case.
    op : OperatingPoint
        Flight condition to test.
    """
    return (
        op.rotor_speed > 0
        and math.isclose(op.airspeed, float(case.airspeed(op.rotor_speed)), rel_tol=1e-14, abs_tol=0.0)
        and op.density == case.density
    )
