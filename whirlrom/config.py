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

__all__ = ["RunConfig", "load_config"]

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
