"""The ``[map]`` table: a stability map of the file's case (``whirlrom map``).

The table's keys are those of the schema (:mod:`whirlrom.config.schema`, ``_MAP``): ``method``,
the axes ``x`` and ``y``, ``fixed``, ``theodorsen``, ``bracket``, ``rtol``. The case is the
file's (the reference case, or a propeller of its own with its ``[structure]``); the
``[operating_point]`` keys the file gives are held fixed (as ``rotor_speed``, ``airspeed``,
``density``), otherwise the map is at the case's nominal operating point.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import ConfigError
from .validate import Section, Source

__all__ = ["MapAxisConfig", "MapConfig", "read_map_table", "load_map_config", "build_map"]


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
    """A stability map as read from a file.

    Parameters
    ----------
    method : str
        Map method.
    x, y : MapAxisConfig
        The axes.
    fixed : dict of str -> float
        Parameters held at a value: ``[map] fixed`` and the ``[operating_point]`` keys the
        file gives (as ``rotor_speed``, ``airspeed``, ``density``).
    options : dict
        Method options (``theodorsen``).
    bracket : str or None
        Bracketing method of ``floquet``.
    rtol : float or None
        Relative tolerance of the crossings.
    run : RunConfig, optional
        The file's case (propeller, structure, operating point, models).
    """

    method: str
    x: MapAxisConfig
    y: MapAxisConfig
    fixed: dict
    options: dict
    bracket: str | None = None
    rtol: float | None = None
    run: object = field(default=None, repr=False, compare=False)

    def case(self):
        """The :class:`~whirlrom.studies.case.WhirlCase` of the map (its nominal rotor speed is
        the file's operating point)."""
        if self.run is None:
            raise ValueError("this MapConfig was not read from a file; it has no case")
        return self.run.case()

    def parameters(self) -> dict:
        """Keyword parameters of :func:`whirlrom.stability_map` (axes first, then fixed)."""
        out = {self.x.name: np.asarray(self.x.values, float), self.y.name: np.asarray(self.y.values, float)}
        out.update(self.fixed)
        return out


def build_map(sec: Section, src: Source, case, op_given: dict) -> MapConfig:
    """The checked ``[map]`` section as a :class:`MapConfig` (cross-key rules, parameter
    names against the case).

    Parameters
    ----------
    sec : Section
        The checked table.
    src : Source
        Name and key lines of the document.
    case : WhirlCase
        The file's case (its structure decides the valid parameter names).
    op_given : dict
        ``[operating_point]`` values the file gives, SI (``rotor_speed``, ``airspeed``,
        ``density``), held fixed on the map.

    Returns
    -------
    MapConfig
    """
    from ..studies.maps.parameters import check_parameters

    method = sec.value("method")
    (xn, xv), (yn, yv) = sec.get("x"), sec.get("y")
    if xn == yn:
        raise src.error(("map", "y", "name"), f"x and y are both {xn!r}; a map needs two parameters")
    fixed = dict(sec.get("fixed", {}))
    for k in fixed:
        if k in (xn, yn):
            raise src.error(("map", "fixed", k), f"{k} is a map axis and cannot also be held fixed",
                            table_path="map")
    options = {}
    if "theodorsen" in sec:
        if method != "houbolt_reed":
            raise src.error(("map", "theodorsen"), f"theodorsen applies to method = 'houbolt_reed', not "
                            f"{method!r}", table_path="map", name_key=False)
        options["theodorsen"] = sec.get("theodorsen")
    bracket = sec.get("bracket")
    if bracket is not None and method != "floquet":
        raise src.error(("map", "bracket"), f"bracket applies to method = 'floquet', not {method!r}",
                        table_path="map", name_key=False)
    for k, val in op_given.items():
        if k in (xn, yn) or k in fixed:
            raise src.error(("operating_point", k), f"{k} is also a map axis or a fixed map parameter; "
                            "give it in one place")
        fixed[k] = val
    for path, names in ((("map", "x", "name"), [xn]), (("map", "y", "name"), [yn]),
                        (("map", "fixed"), list(sec.get("fixed", {})))):
        for name in names:
            try:
                check_parameters(case, [name])
            except ValueError as exc:
                where = path if path[-1] != "fixed" else path + (name,)
                raise src.error(where, str(exc), table_path="map") from None
    try:
        params = check_parameters(case, [xn, yn, *fixed])
    except ValueError as exc:
        raise src.error(("map",), str(exc), table_path="map") from None
    checks = [(("map", "x", "values"), xn, xv), (("map", "y", "values"), yn, yv)]
    checks += [(("map", "fixed", k) if k in sec.get("fixed", {}) else ("operating_point", k), k, [val])
               for k, val in fixed.items()]
    for where, name, values in checks:
        try:
            params[name].check(values)
        except ValueError as exc:
            raise src.error(where, str(exc), table_path=where[0]) from None
    return MapConfig(method=method, x=MapAxisConfig(xn, tuple(xv)), y=MapAxisConfig(yn, tuple(yv)),
                     fixed=fixed, options=options, bracket=bracket, rtol=sec.get("rtol"))


def read_map_table(data: dict, source: str = "<map>") -> dict:
    """The ``[map]`` table of a parsed document, checked against the schema alone (no case).

    Parameters
    ----------
    data : dict
        The whole document (``tomllib.loads``); its ``[map]`` table is read.
    source : str
        Name used in messages.

    Returns
    -------
    dict
        ``method``, ``x``, ``y`` (:class:`MapAxisConfig`), ``fixed``, ``options``, ``bracket``,
        ``rtol``.

    Raises
    ------
    ConfigError
        No ``[map]`` table, unknown keys (named), wrong types or values.
    """
    from .schema import table
    from .validate import _check_table

    if "map" not in data:
        raise ConfigError("needs a [map] table (axes, ranges and method of the stability map)", path=source)
    src = Source("", source)
    out: dict[str, Section] = {}
    _check_table(src, table("map"), data["map"], out)
    sec = out["map"]
    (xn, xv), (yn, yv) = sec.get("x"), sec.get("y")
    options = {"theodorsen": sec.get("theodorsen")} if "theodorsen" in sec else {}
    return {"method": sec.value("method"), "x": MapAxisConfig(xn, tuple(xv)),
            "y": MapAxisConfig(yn, tuple(yv)), "fixed": dict(sec.get("fixed", {})), "options": options,
            "bracket": sec.get("bracket"), "rtol": sec.get("rtol")}


def load_map_config(path) -> MapConfig:
    """Read a stability-map definition: the case (``reference = ...`` or a propeller of its
    own with ``[structure]``), ``[model]``, ``[operating_point]`` and ``[map]``.

    Parameters
    ----------
    path : str or os.PathLike
        TOML file (see ``docs/configuration.md``).

    Returns
    -------
    MapConfig

    Raises
    ------
    ConfigError
        Anything :func:`~whirlrom.config.load_config` refuses, no ``[map]`` table, an unknown
        map parameter for the case's structure; naming the file, line and key.
    """
    from .reader import load_config

    cfg = load_config(path)
    if cfg.map is None:
        raise ConfigError("needs a [map] table (axes, ranges and method of the stability map); see "
                          "docs/configuration.md", path=str(path))
    return cfg.map

