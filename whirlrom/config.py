"""Propeller and operating-point definitions from TOML files (for the command line).

Example::

    [propeller]
    n_blades = 3
    tip_radius = 1.0          # m
    hub_radius = 0.2          # m
    chord = 0.2               # m, or one value per strip
    n_strips = 8
    design_advance_ratio = 0.6920   # windmilling twist law V_ref / (Omega_ref R); or pitch_deg = [...]
    incidence_deg = 0.0

    [propeller.blade]
    kind = "flap"             # "rigid" or "flap" (whirlrom.blades.BLADE_KINDS)
    mass_per_length = 2.0     # kg/m (0 for massless rigid blades)
    flap_frequency_hz = 30.0  # or hinge_stiffness (N m/rad)

    [operating_point]
    airspeed = 100.0          # m/s
    rpm = 1380.0              # or rotor_speed (rad/s)
    density = 1.225           # kg/m^3

    [model]
    aero = "wagner"           # or "quasi-steady" (whirlrom.aero.AERO_SHORTHANDS)

A file may instead name the reference case: ``reference = "flap"`` at the top level (with
optional ``incidence_deg``), and override the operating point.

Stability maps (``whirlrom map``) read a ``[map]`` table besides the reference case; the
``[operating_point]`` keys a file gives are held fixed (default: the case's nominal point, on
its constant-advance-ratio line)::

    reference = "rigid"       # the reference case of this blade model (required for a map)
    incidence_deg = 0.0

    [model]
    aero = "wagner"

    [map]
    method = "rom"            # "rom", "exact", "houbolt_reed", "pk" or "floquet"
    x = { name = "pitch_frequency_hz", start = 2.0, stop = 10.0, num = 41 }
    y = { name = "yaw_frequency_hz", values = [2.0, 4.0, 6.0, 8.0] }
    fixed = { pivot_distance = 0.9 }   # optional: other map parameters held at a value
    theodorsen = true         # houbolt_reed only (default: with Wagner aerodynamics)
    bracket = "exact"         # floquet only: the map that brackets the crossings
    rtol = 1e-8               # optional: relative tolerance of the crossings

An axis is ``name`` with either ``values`` (strictly increasing) or ``start``, ``stop`` and
``num`` (evenly spaced, ``num >= 1``); names are those of
:func:`whirlrom.studies.maps.map_parameters` (e.g. ``stiffness``, ``rotor_speed`` in rad/s).
Unknown keys of the ``[map]`` table are refused by name.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path

from . import reference as ref
from .aero.strip import AeroModel, aero_model
from .blades import BLADE_KINDS
from .propeller import OperatingPoint, Propeller

__all__ = ["RunConfig", "load_config", "MapConfig", "MapAxisConfig", "load_map_config", "read_map_table"]

_PROPELLER_KEYS = {
    "n_blades",
    "tip_radius",
    "hub_radius",
    "chord",
    "lift_slope",
    "n_strips",
    "design_advance_ratio",
    "pitch_deg",
    "incidence_deg",
    "drag_coefficient",
    "blade",
}


@dataclass(frozen=True)
class RunConfig:
    """A propeller, an operating point and the aerodynamic model, as read from a file.

    Parameters
    ----------
    propeller : Propeller
        The propeller (from the ``[propeller]`` table or the named reference case).
    operating_point : OperatingPoint
        Flight condition (airspeed m/s, rotor speed rad/s, density kg/m^3).
    aero : AeroModel or str
        Strip aerodynamics of the propeller model (``[model] aero``, a shorthand of
        :func:`whirlrom.aero.aero_model`); stored as the model object.
    """

    propeller: Propeller
    operating_point: OperatingPoint
    aero: AeroModel | str = "wagner"

    def __post_init__(self):
        object.__setattr__(self, "aero", aero_model(self.aero))


def _blade(d: dict, where: str):
    d = dict(d)
    kind = d.pop("kind", "rigid")
    if not isinstance(kind, str) or kind not in BLADE_KINDS:
        raise ValueError(f"{where}.kind must be one of {tuple(BLADE_KINDS)}, got {kind!r}")
    cls = BLADE_KINDS[kind]
    unknown = set(d) - {f.name for f in fields(cls)}
    if unknown:
        raise ValueError(f"{where}: unknown keys {sorted(unknown)} for a {kind} blade")
    return cls(**d)


def _propeller(d: dict) -> Propeller:
    unknown = set(d) - _PROPELLER_KEYS
    if unknown:
        raise ValueError(
            f"[propeller]: unknown keys {sorted(unknown)}; valid keys are {sorted(_PROPELLER_KEYS)}"
        )
    d = dict(d)
    if "blade" in d:
        d["blade"] = _blade(d["blade"], "[propeller.blade]")
    if "incidence_deg" in d:
        d["incidence"] = math.radians(d.pop("incidence_deg"))
    if "pitch_deg" in d:
        d["pitch"] = tuple(math.radians(x) for x in d.pop("pitch_deg"))
    if isinstance(d.get("chord"), list):
        d["chord"] = tuple(d["chord"])
    return Propeller(**d)


def _operating_point(d: dict, default: OperatingPoint | None) -> OperatingPoint:
    d = dict(d)
    unknown = set(d) - {"airspeed", "rpm", "rotor_speed", "density"}
    if unknown:
        raise ValueError(f"[operating_point]: unknown keys {sorted(unknown)}")
    if "rpm" in d and "rotor_speed" in d:
        raise ValueError("[operating_point]: give rpm or rotor_speed, not both")
    base = default or OperatingPoint(airspeed=ref.AIRSPEED, rotor_speed=ref.ROTOR_SPEED)
    if "rpm" in d:
        d["rotor_speed"] = d.pop("rpm") * math.pi / 30.0
    return base.replace(**d)


def load_config(path) -> RunConfig:
    """Read a TOML run definition (see the module notes); errors name the file and the key.

    Parameters
    ----------
    path : str or os.PathLike
        TOML file with a ``[propeller]`` table or ``reference = "<blade>"``, optionally
        ``[operating_point]`` and ``[model]``.

    Returns
    -------
    RunConfig

    Raises
    ------
    ValueError
        For invalid TOML, unknown keys or invalid values, naming the file.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from exc
    try:
        if "reference" in data:
            prop = ref.propeller(data["reference"], incidence_deg=data.get("incidence_deg", 0.0))
            op = _operating_point(data.get("operating_point", {}), ref.operating_point())
        else:
            if "propeller" not in data:
                raise ValueError("needs a [propeller] table or reference = '<blade>'")
            prop = _propeller(data["propeller"])
            op = _operating_point(data.get("operating_point", {}), None)
        aero = aero_model(data.get("model", {}).get("aero", "wagner"))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: {exc}") from exc
    return RunConfig(propeller=prop, operating_point=op, aero=aero)


# ------------------------------------------------------------------------------------------
# [map]: stability maps
# ------------------------------------------------------------------------------------------
_MAP_KEYS = ("method", "x", "y", "fixed", "theodorsen", "bracket", "rtol")
_MAP_METHODS = ("rom", "exact", "houbolt_reed", "pk", "floquet")


@dataclass(frozen=True)
class MapAxisConfig:
    """One axis of a ``[map]`` table.

    Parameters
    ----------
    name : str
        Map parameter name (e.g. ``'pitch_frequency_hz'``).
    values : tuple of float
        Grid values, in the parameter's SI units.
    """

    name: str
    values: tuple[float, ...]


@dataclass(frozen=True)
class MapConfig:
    """A stability map as read from a TOML file (see the module notes).

    Parameters
    ----------
    blade : str
        Reference blade model (``reference = ...``).
    incidence_deg : float
        Blade incidence, deg.
    aero : str
        Strip aerodynamics (``[model] aero``).
    method : str
        Map method.
    x, y : MapAxisConfig
        The axes.
    fixed : dict of str -> float
        Parameters held at a value: ``[map] fixed`` and the ``[operating_point]`` keys given
        (as ``rotor_speed``, ``airspeed``, ``density``).
    options : dict
        Method options (``theodorsen``).
    bracket : str or None
        Bracketing method of ``floquet``.
    rtol : float or None
        Relative tolerance of the crossings.
    """

    blade: str
    incidence_deg: float
    aero: str
    method: str
    x: MapAxisConfig
    y: MapAxisConfig
    fixed: dict
    options: dict
    bracket: str | None = None
    rtol: float | None = None

    def case(self):
        """The reference :class:`~whirlrom.studies.case.WhirlCase` of this configuration."""
        return ref.case(self.blade, self.aero, self.incidence_deg)

    def parameters(self) -> dict:
        """Keyword parameters of :func:`whirlrom.stability_map` (axes first, then fixed)."""
        import numpy as np

        out = {self.x.name: np.asarray(self.x.values, float), self.y.name: np.asarray(self.y.values, float)}
        out.update(self.fixed)
        return out


def _number(where: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{where} must be a number, got {value!r}")
    return float(value)


def _map_axis(d, where: str) -> MapAxisConfig:
    if not isinstance(d, dict):
        raise ValueError(f"{where} must be a table {{ name = ..., values = [...] }} or "
                         f"{{ name = ..., start = ..., stop = ..., num = ... }}, got {d!r}")
    unknown = sorted(set(d) - {"name", "values", "start", "stop", "num"})
    if unknown:
        raise ValueError(f"{where}: unknown keys {unknown}; valid keys are name, values, start, stop, num")
    name = d.get("name")
    if not isinstance(name, str) or not name:
        raise ValueError(f"{where}.name must be a parameter name (string), got {name!r}")
    ranged = [k for k in ("start", "stop", "num") if k in d]
    if ("values" in d) == bool(ranged):
        raise ValueError(f"{where}: give either values = [...] or start, stop and num")
    if "values" in d:
        vals = d["values"]
        if not isinstance(vals, list) or not vals:
            raise ValueError(f"{where}.values must be a non-empty list of numbers, got {vals!r}")
        values = tuple(_number(f"{where}.values[{i}]", x) for i, x in enumerate(vals))
    else:
        missing = sorted({"start", "stop", "num"} - set(ranged))
        if missing:
            raise ValueError(f"{where}: missing {missing} (a range needs start, stop and num)")
        num = d["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise ValueError(f"{where}.num must be an integer >= 1, got {num!r}")
        a, b = _number(f"{where}.start", d["start"]), _number(f"{where}.stop", d["stop"])
        if num == 1:
            values = (a,)
        else:
            if not b > a:
                raise ValueError(f"{where}: stop ({b}) must be > start ({a})")
            values = tuple(a + (b - a) * k / (num - 1) for k in range(num))
    return MapAxisConfig(name=name, values=values)


def read_map_table(data: dict) -> dict:
    """The ``[map]`` table of a parsed TOML document, checked strictly.

    Parameters
    ----------
    data : dict
        The whole document (``tomllib.loads``); its ``[map]`` table is read.

    Returns
    -------
    dict
        ``method``, ``x``, ``y`` (:class:`MapAxisConfig`), ``fixed``, ``options``,
        ``bracket``, ``rtol``.

    Raises
    ------
    ValueError
        No ``[map]`` table, unknown keys (named), wrong types or values.
    """
    if "map" not in data or not isinstance(data["map"], dict):
        raise ValueError("needs a [map] table (axes, ranges and method of the stability map)")
    d = data["map"]
    unknown = sorted(set(d) - set(_MAP_KEYS))
    if unknown:
        raise ValueError(f"[map]: unknown keys {unknown}; valid keys are {list(_MAP_KEYS)}")
    method = d.get("method", "rom")
    if method not in _MAP_METHODS:
        raise ValueError(f"[map].method must be one of {list(_MAP_METHODS)}, got {method!r}")
    for key in ("x", "y"):
        if key not in d:
            raise ValueError(
                f"[map]: missing axis {key} = {{ name = ..., start = ..., stop = ..., num = ... }}")
    x, y = _map_axis(d["x"], "[map].x"), _map_axis(d["y"], "[map].y")
    if x.name == y.name:
        raise ValueError(f"[map]: x and y are both {x.name!r}")
    fixed = d.get("fixed", {})
    if not isinstance(fixed, dict):
        raise ValueError(f"[map].fixed must be a table of parameter = value, got {fixed!r}")
    fixed = {str(k): _number(f"[map].fixed.{k}", val) for k, val in fixed.items()}
    options = {}
    if "theodorsen" in d:
        if method != "houbolt_reed":
            raise ValueError(f"[map].theodorsen applies to method = 'houbolt_reed', not {method!r}")
        if not isinstance(d["theodorsen"], bool):
            raise ValueError(f"[map].theodorsen must be true or false, got {d['theodorsen']!r}")
        options["theodorsen"] = d["theodorsen"]
    bracket = d.get("bracket")
    if bracket is not None:
        if method != "floquet":
            raise ValueError(f"[map].bracket applies to method = 'floquet', not {method!r}")
        if bracket not in ("exact", "rom"):
            raise ValueError(f"[map].bracket must be 'exact' or 'rom', got {bracket!r}")
    rtol = d.get("rtol")
    if rtol is not None:
        rtol = _number("[map].rtol", rtol)
    return {"method": method, "x": x, "y": y, "fixed": fixed, "options": options, "bracket": bracket,
            "rtol": rtol}


def load_map_config(path) -> MapConfig:
    """Read a stability-map definition (reference case, ``[model]``, ``[operating_point]``,
    ``[map]``; see the module notes).

    Parameters
    ----------
    path : str or os.PathLike
        TOML file.

    Returns
    -------
    MapConfig

    Raises
    ------
    ValueError
        Invalid TOML, no ``reference``, or an invalid ``[map]`` or ``[operating_point]``
        table, naming the file and the key.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from exc
    try:
        if "reference" not in data:
            raise ValueError(
                "whirlrom map needs reference = '<blade>' (the reference case and its pylon); a "
                "[propeller] table alone defines no structure"
            )
        blade = data["reference"]
        ref.propeller(blade)  # validates the blade name
        inc = _number("incidence_deg", data.get("incidence_deg", 0.0))
        aero = data.get("model", {}).get("aero", "wagner")
        table = read_map_table(data)
        fixed = dict(table.pop("fixed"))
        opd = dict(data.get("operating_point", {}))
        unknown = set(opd) - {"airspeed", "rpm", "rotor_speed", "density"}
        if unknown:
            raise ValueError(f"[operating_point]: unknown keys {sorted(unknown)}")
        if "rpm" in opd and "rotor_speed" in opd:
            raise ValueError("[operating_point]: give rpm or rotor_speed, not both")
        if "rpm" in opd:
            opd["rotor_speed"] = _number("[operating_point].rpm", opd.pop("rpm")) * math.pi / 30.0
        for k, val in opd.items():
            if k in (table["x"].name, table["y"].name) or k in fixed:
                raise ValueError(f"[operating_point].{k} is also a map axis or a fixed map parameter")
            fixed[k] = _number(f"[operating_point].{k}", val)
        return MapConfig(blade=blade, incidence_deg=inc, aero=aero, fixed=fixed, **table)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: {exc}") from exc
