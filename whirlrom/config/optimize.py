"""The ``[optimize]`` table: a stability-margin optimisation of the file's case
(``whirlrom optimize``).

The keys are those of the schema (:mod:`whirlrom.config.schema`, ``_OPTIMIZE``). The case is
the file's (the reference case, or a propeller of its own with its ``[structure]``, which is the
starting design); the maximum operating speed defaults to the file's operating point. The table
becomes the keyword arguments of :func:`whirlrom.design.optimize_margins` (rotor speeds in
rad/s), checked against the case by :func:`whirlrom.design.margin_settings` before any work:
unknown design parameters, empty bounds, ties to unknown variables, speed ranges that do not
fit, each named with the key and its line.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field

from .errors import ConfigError
from .validate import Section, Source

__all__ = ["OptimizeConfig", "build_optimize", "read_optimize_table"]

# rotor speeds of the table: (key in rpm, key in rad/s, keyword of optimize_margins)
_SPEEDS = (
    ("max_operating_rpm", "max_operating_speed", "max_operating_speed"),
    ("min_rpm", "min_speed", "min_speed"),
    ("floor_max_rpm", "floor_max_speed", "floor_max_speed"),
)
# keys passed on under their own name
_PLAIN = ("objective", "speed_margin", "min_damping_ratio", "damping_floor_g", "n_speeds", "n_modes", "hub",
          "aggregation", "ks_rho", "n_starts", "seed", "max_exchanges", "verify", "n_verify")


@dataclass(frozen=True)
class OptimizeConfig:
    """A margin optimisation as read from a file.

    Parameters
    ----------
    arguments : mapping
        Keyword arguments of :func:`whirlrom.design.optimize_margins` given by the table
        (``variables`` always; rotor speeds in rad/s); absent keys take the function's defaults.
    run : RunConfig, optional
        The file's case (propeller, operating point, structure, models).
    """

    arguments: Mapping = field(default_factory=dict)
    run: object = field(default=None, repr=False, compare=False)

    def case(self):
        """The :class:`~whirlrom.studies.case.WhirlCase` to optimise (its structure is the
        starting design; its nominal rotor speed is the file's operating point)."""
        if self.run is None:
            raise ValueError("this OptimizeConfig was not read from a file; it has no case")
        return self.run.case()


def _arguments(sec: Section) -> dict:
    args = {}
    for rpm_key, rad_key, argument in _SPEEDS:
        if rpm_key in sec:
            args[argument] = sec.get(rpm_key) * math.pi / 30.0
        elif rad_key in sec:
            args[argument] = sec.get(rad_key)
    for k in _PLAIN:
        if k in sec:
            args[k] = sec.get(k)
    args["variables"] = dict(sec.get("variables"))
    return args


def _place(message: str, sec: Section) -> tuple[tuple[str, ...], bool]:
    """Key path of the table an error of ``margin_settings`` is about, and whether the message
    already names it."""
    variables = sec.get("variables") or {}
    m = re.search(r"variables\[['\"]([^'\"]+)['\"]\]", message) or re.search(
        r"design parameter ['\"]([^'\"]+)['\"]", message)
    if m and m.group(1) in variables:
        name = m.group(1)
        words = (("lower bound", "lower"), ("upper bound", "upper"), ("initial", "initial"),
                 ("empty bounds", "upper"))
        sub = next((k for word, k in words if word in message), None)
        return ("variables", name) + ((sub,) if sub else ()), False
    m = re.search(r"objective weight for ['\"]([^'\"]+)['\"]", message)
    if m:
        return ("objective", m.group(1)), False
    for name in variables:  # a conflict or a tie naming a variable
        if re.search(rf"['\"]{re.escape(name)}['\"]", message):
            return ("variables", name), False
    for rpm_key, rad_key, argument in _SPEEDS:
        if re.match(rf"{argument}\b", message):
            return ((rpm_key if rpm_key in sec else rad_key),), False
    for k in _PLAIN:
        if re.match(rf"{k}\b", message):
            return (k,), True
    return (), False


def build_optimize(sec: Section, src: Source, case) -> OptimizeConfig:
    """The checked ``[optimize]`` section as an :class:`OptimizeConfig`, its arguments checked
    against the case (parameter names, bounds, ties, speed ranges) by
    :func:`whirlrom.design.margin_settings`.

    Parameters
    ----------
    sec : Section
        The checked table.
    src : Source
        Name and key lines of the document.
    case : WhirlCase
        The file's case.

    Returns
    -------
    OptimizeConfig

    Raises
    ------
    ConfigError
        Naming the file, the line and the key (e.g. ``[optimize] variables.stiffnes_pitch``
        with the valid parameter names).
    """
    from ..design.settings import margin_settings

    args = _arguments(sec)
    try:
        margin_settings(case, **args)
    except (ValueError, TypeError) as exc:
        msg = str(exc)
        path, named = _place(msg, sec)
        if path and path[0] in ("max_operating_rpm", "min_rpm", "floor_max_rpm"):
            msg += " (in rad/s: the table's rpm x pi/30)"
        raise src.error(("optimize",) + path, msg, is_type=isinstance(exc, TypeError), table_path="optimize",
                        name_key=bool(path) and not named) from None
    return OptimizeConfig(arguments=args)


def read_optimize_table(data: dict, source: str = "<optimize>") -> dict:
    """The ``[optimize]`` table of a parsed document, checked against the schema alone (no
    case: parameter names are not checked), as keyword arguments of
    :func:`whirlrom.design.optimize_margins`.

    Parameters
    ----------
    data : dict
        The whole document (``tomllib.loads``); its ``[optimize]`` table is read.
    source : str
        Name used in messages.

    Returns
    -------
    dict
        ``variables`` and the keys given (rotor speeds in rad/s).

    Raises
    ------
    ConfigError
        No ``[optimize]`` table, unknown keys (named, with the valid ones), wrong types or
        values.
    """
    from .schema import table
    from .validate import _check_table

    if "optimize" not in data:
        raise ConfigError("needs an [optimize] table (design variables and margins)", path=source)
    src = Source("", source)
    out: dict[str, Section] = {}
    _check_table(src, table("optimize"), data["optimize"], out)
    return _arguments(out["optimize"])
