"""The ``[optimize]`` table of a TOML run file and the function ``whirlrom optimize`` calls.

Layout (every key optional except the variables; rotor speeds in rpm or rad/s, not both)::

    [optimize]
    objective = "sum"              # sum of the design variables; or a table of weights:
    # [optimize.objective]         #   stiffness_pitch = 1.0, stiffness_yaw = 1.0
    max_operating_rpm = 1380.0     # or max_operating_speed (rad/s); default: the case's nominal
    speed_margin = 1.15            # constraints up to speed_margin x the maximum operating speed
    min_rpm = 345.0                # or min_speed (rad/s): lower end of the constrained range
    min_damping_ratio = 0.0        # every coupled mode, over the range
    damping_floor_g = 0.03         # optional: g = 2 zeta required up to floor_max_rpm
    floor_max_rpm = 1380.0         # or floor_max_speed (rad/s); default: the maximum operating speed
    n_speeds = 16                  # constraint grid (located critical speeds are added)
    hub = "rom"                    # or "exact"
    aggregation = "none"           # or "ks" (Kreisselmeier-Steinhauser), with ks_rho
    n_starts = 1                   # local solver starts (Sobol screen of the bounds, seeded)
    seed = 0
    verify = true                  # dense exact-linearisation sweep of the optimum
    n_verify = 61

    [optimize.variables.stiffness_pitch]
    lower = 5.0e3                  # N m/rad (the parameter's units)
    upper = 2.5e5
    initial = 2.5e4                # optional

    [optimize.variables.stiffness_yaw]
    tied_to = "stiffness_pitch"    # isotropic: the same value

Unknown keys are refused by name with the valid ones listed; wrong types name the key and
the expected type. :data:`OPTIMIZE_KEYS` is the schema (one source for the reader and the
documentation).
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

__all__ = [
    "OPTIMIZE_KEYS",
    "OptimizeKey",
    "OptimizeSettings",
    "optimize_command",
    "read_optimize_table",
    "run_optimize",
    "write_json",
]


@dataclass(frozen=True)
class OptimizeKey:
    """One key of the ``[optimize]`` table.

    Parameters
    ----------
    name : str
        Key.
    types : tuple of type
        Accepted TOML value types.
    description : str
        One line for the documentation.
    argument : str
        Keyword of :func:`whirlrom.design.optimize_margins` it sets.
    rpm : bool
        The value is a rotor speed in rpm (converted to rad/s).
    """

    name: str
    types: tuple
    description: str
    argument: str
    rpm: bool = False


_NUM = (int, float)
OPTIMIZE_KEYS: tuple[OptimizeKey, ...] = (
    OptimizeKey(
        "objective",
        (str, dict),
        "'sum' of the design variables, or a table of parameter weights",
        "objective",
    ),
    OptimizeKey("max_operating_rpm", _NUM, "maximum operating rotor speed, rpm", "max_operating_speed", True),
    OptimizeKey("max_operating_speed", _NUM, "maximum operating rotor speed, rad/s", "max_operating_speed"),
    OptimizeKey(
        "speed_margin", _NUM, "factor on the maximum operating speed (1.15: CS 25.629)", "speed_margin"
    ),
    OptimizeKey("min_rpm", _NUM, "lower end of the constrained speed range, rpm", "min_speed", True),
    OptimizeKey("min_speed", _NUM, "lower end of the constrained speed range, rad/s", "min_speed"),
    OptimizeKey("min_damping_ratio", _NUM, "required damping ratio of every mode", "min_damping_ratio"),
    OptimizeKey(
        "damping_floor_g", _NUM, "required g = 2 zeta up to the floor's maximum speed", "damping_floor_g"
    ),
    OptimizeKey("floor_max_rpm", _NUM, "upper end of the damping floor, rpm", "floor_max_speed", True),
    OptimizeKey("floor_max_speed", _NUM, "upper end of the damping floor, rad/s", "floor_max_speed"),
    OptimizeKey("n_speeds", (int,), "speeds of the constraint grid", "n_speeds"),
    OptimizeKey("n_modes", (int,), "least-margin modes constrained per speed", "n_modes"),
    OptimizeKey("hub", (str,), "'rom' or 'exact'", "hub"),
    OptimizeKey("aggregation", (str,), "'none' or 'ks'", "aggregation"),
    OptimizeKey("ks_rho", _NUM, "Kreisselmeier-Steinhauser parameter", "ks_rho"),
    OptimizeKey("n_starts", (int,), "starts of the local solver", "n_starts"),
    OptimizeKey("seed", (int,), "seed of the Sobol screen", "seed"),
    OptimizeKey("max_exchanges", (int,), "exchange steps at most", "max_exchanges"),
    OptimizeKey("verify", (bool,), "dense exact-linearisation sweep of the optimum", "verify"),
    OptimizeKey("n_verify", (int,), "speeds of the verification sweep", "n_verify"),
    OptimizeKey("variables", (dict,), "design variables: one table per parameter", "variables"),
)
_BY_NAME = {k.name: k for k in OPTIMIZE_KEYS}
_VARIABLE_KEYS = ("lower", "upper", "initial", "tied_to")


@dataclass(frozen=True)
class OptimizeSettings:
    """The ``[optimize]`` table, checked: keyword arguments of
    :func:`whirlrom.design.optimize_margins`.

    Parameters
    ----------
    arguments : mapping
        Keyword arguments (rotor speeds in rad/s), including ``variables``.
    source : str
        Where the table came from (for messages).
    """

    arguments: Mapping = field(default_factory=dict)
    source: str = "[optimize]"


def _type_name(types) -> str:
    names = {int: "integer", float: "number", str: "string", dict: "table", bool: "boolean"}
    return " or ".join(dict.fromkeys(names.get(t, t.__name__) for t in types))


def _check_type(where, key, value, types):
    ok = isinstance(value, types) and not (isinstance(value, bool) and bool not in types)
    if not ok:
        raise TypeError(
            f"{where}: {key} must be of type {_type_name(types)}, got {value!r} ({type(value).__name__})"
        )


def read_optimize_table(table: Mapping, *, source: str = "[optimize]") -> OptimizeSettings:
    """Check an ``[optimize]`` table (module notes) and convert it to solver arguments.

    Parameters
    ----------
    table : mapping
        The parsed table (``tomllib`` output).
    source : str
        Name used in messages (e.g. ``"run.toml [optimize]"``).

    Returns
    -------
    OptimizeSettings

    Raises
    ------
    ValueError
        Unknown keys (the valid ones are listed), both the rpm and the rad/s form of a speed,
        no variables, unknown variable keys.
    TypeError
        A value of the wrong type (the key and the expected type are named).
    """
    if not isinstance(table, Mapping):
        raise TypeError(f"{source} must be a table, got {type(table).__name__}")
    unknown = sorted(set(table) - set(_BY_NAME))
    if unknown:
        raise ValueError(f"{source}: unknown key(s) {unknown}; valid keys are {sorted(_BY_NAME)}")
    args: dict = {}
    for name, value in table.items():
        key = _BY_NAME[name]
        _check_type(source, name, value, key.types)
        if key.argument in args and name != "variables":
            other = [k.name for k in OPTIMIZE_KEYS if k.argument == key.argument and k.name in table]
            raise ValueError(f"{source}: give one of {other}, not both")
        if key.rpm:
            value = float(value) * math.pi / 30.0
        elif isinstance(value, int) and not isinstance(value, bool) and float in key.types:
            value = float(value)
        args[key.argument] = value
    if "objective" in args and isinstance(args["objective"], dict):
        for pname, w in args["objective"].items():
            _check_type(f"{source}.objective", pname, w, _NUM)
    if "variables" not in args or not args["variables"]:
        raise ValueError(
            f"{source}: needs design variables, e.g. [optimize.variables.stiffness_pitch] with "
            "lower and upper"
        )
    variables = {}
    for pname, spec in args["variables"].items():
        where = f"{source}.variables.{pname}"
        if not isinstance(spec, dict):
            raise TypeError(f"{where} must be a table (lower, upper, initial or tied_to), got {spec!r}")
        bad = sorted(set(spec) - set(_VARIABLE_KEYS))
        if bad:
            raise ValueError(f"{where}: unknown key(s) {bad}; valid keys are {list(_VARIABLE_KEYS)}")
        if "tied_to" in spec:
            if set(spec) != {"tied_to"}:
                raise ValueError(f"{where}: tied_to takes no other keys, got {sorted(spec)}")
            _check_type(where, "tied_to", spec["tied_to"], (str,))
            variables[pname] = spec["tied_to"]
            continue
        for k in spec:
            _check_type(where, k, spec[k], _NUM)
        if "lower" not in spec or "upper" not in spec:
            raise ValueError(f"{where}: needs lower and upper")
        variables[pname] = {k: float(x) for k, x in spec.items()}
    args["variables"] = variables
    return OptimizeSettings(arguments=args, source=source)


def write_json(path, data) -> None:
    """Write ``data`` as JSON to ``path`` atomically (temporary file in the same folder, then
    :func:`os.replace`); an existing file is replaced only on success.

    Parameters
    ----------
    path : str or os.PathLike
        Destination.
    data : object
        JSON-serialisable value.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=2, allow_nan=True)
            f.write("\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def run_optimize(case, settings: OptimizeSettings | Mapping, *, out=None, context=None):
    """Run :func:`whirlrom.design.optimize_margins` with the settings of an ``[optimize]``
    table; the function ``whirlrom optimize CONFIG.toml`` calls once it has built the case.

    Parameters
    ----------
    case : WhirlCase
        The case (from the file's other tables).
    settings : OptimizeSettings or mapping
        A checked table (:func:`read_optimize_table`) or the raw table.
    out : str or os.PathLike, optional
        JSON file for the result (:meth:`MarginOptimum.to_dict` plus ``"case"``), written
        atomically; its folder must exist.
    context : SweepContext, optional
        Shares identified spectra and ROMs.

    Returns
    -------
    MarginOptimum
    """
    from .optimize import optimize_margins

    if not isinstance(settings, OptimizeSettings):
        settings = read_optimize_table(settings)
    if out is not None:
        out = Path(out)
        if not out.parent.is_dir():
            raise ValueError(f"output folder {out.parent} does not exist")
    result = optimize_margins(case, **dict(settings.arguments), context=context)
    if out is not None:
        write_json(out, {"case": case.name, **result.to_dict()})
    return result


def optimize_command(config, output) -> int:
    """``whirlrom optimize CONFIG.toml -o OUT.json``: a file naming a reference case
    (``reference = "rigid"``, optional ``aero``) and an ``[optimize]`` table.

    A stand-in until the configuration files build any case: it reads only ``reference``,
    ``aero`` and ``[optimize]`` (other tables are refused by name).

    Parameters
    ----------
    config : str or os.PathLike
        TOML file.
    output : str or os.PathLike
        JSON result file.

    Returns
    -------
    int
        0 when the optimum is optimal and verified, 1 otherwise.
    """
    import tomllib

    from .. import reference

    path = Path(config)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from exc
    unknown = sorted(set(data) - {"reference", "aero", "optimize"})
    if unknown:
        raise ValueError(
            f"{path}: unknown table(s) or key(s) {unknown}; this reader takes reference, aero and [optimize]"
        )
    if "optimize" not in data:
        raise ValueError(f"{path}: needs an [optimize] table")
    settings = read_optimize_table(data["optimize"], source=f"{path} [optimize]")
    case = reference.case(data.get("reference", "rigid"), aero=data.get("aero", "wagner"))
    args = dict(settings.arguments)
    args.setdefault("max_operating_speed", reference.ROTOR_SPEED)
    result = run_optimize(case, OptimizeSettings(arguments=args, source=settings.source), out=output)
    ver = result.verification
    return 0 if result.success and (ver is None or ver.passed) else 1
