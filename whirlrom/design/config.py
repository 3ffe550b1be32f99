"""The margin optimisation of a run file (what ``whirlrom optimize CONFIG.toml`` calls) and the
atomic JSON writer of the design results.

The ``[optimize]`` table itself belongs to the file format: its keys, types and defaults are
in the one schema of :mod:`whirlrom.config` (``docs/configuration.md``), which reads it into an
:class:`~whirlrom.config.OptimizeConfig` (keyword arguments of
:func:`whirlrom.design.optimize_margins`, checked against the case). In Python::

    from whirlrom.config import load_config
    from whirlrom.design import run_optimize

    cfg = load_config("optimize.toml")
    result = run_optimize(cfg.optimize.case(), cfg.optimize, out="optimum.json")
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

__all__ = ["run_optimize", "write_json"]


def write_json(path, data) -> None:
    """Write ``data`` as JSON to ``path`` atomically (:func:`whirlrom.io.files.write_text`); an
    existing file is replaced only on success.

    Parameters
    ----------
    path : str or os.PathLike
        Destination.
    data : object
        JSON-serialisable value.
    """
    from ..io.files import write_text

    write_text(path, json.dumps(data, indent=2, allow_nan=True) + "\n")


def run_optimize(case, settings, *, out=None, context=None, progress: bool = False):
    """Run :func:`whirlrom.design.optimize_margins` with the settings of an ``[optimize]``
    table: the function ``whirlrom optimize CONFIG.toml`` calls once it has read the file.

    Parameters
    ----------
    case : WhirlCase
        The case (``cfg.optimize.case()``: the file's propeller, operating point, structure).
    settings : OptimizeConfig or mapping
        The table as read by :func:`whirlrom.config.load_config` (``cfg.optimize``), or a raw
        ``[optimize]`` table (``tomllib`` output), checked against the schema by
        :func:`whirlrom.config.read_optimize_table`.
    out : str or os.PathLike, optional
        JSON file for the result, written atomically (its folder must exist): the header of
        whirlrom's files (``whirlrom_kind`` ``"MarginOptimum"``, ``schema_version``,
        ``whirlrom_version``, ``created``), ``"case"``, then :meth:`MarginOptimum.to_dict`
        (parameters in SI units).
    context : SweepContext, optional
        Shares identified spectra and ROMs.
    progress : bool
        Progress bar of the verification sweep (stderr).

    Returns
    -------
    MarginOptimum
        Also when infeasible (``status`` says so; the file is written either way).

    Raises
    ------
    ValueError
        A missing output folder (before any work), or invalid settings (naming the key).
    """
    from ..config import OptimizeConfig, read_optimize_table
    from .optimize import optimize_margins

    if isinstance(settings, OptimizeConfig):
        arguments = dict(settings.arguments)
    elif isinstance(settings, Mapping):
        arguments = read_optimize_table({"optimize": dict(settings)}, "[optimize]")
    else:
        raise TypeError(
            f"settings must be an OptimizeConfig or an [optimize] table, got {type(settings).__name__}"
        )
    if out is not None:
        out = Path(out)
        if not out.parent.is_dir():
            raise ValueError(f"out: the output folder {str(out.parent)!r} does not exist")
    result = optimize_margins(case, **arguments, context=context, progress=progress)
    if out is not None:
        write_json(out, {**_header("MarginOptimum"), "case": case.name, **result.to_dict()})
    return result


# version of the layout of the JSON results written here (raise it when a key changes meaning)
_SCHEMA_VERSION = 1


def _header(kind: str) -> dict:
    """The header keys of whirlrom's files (as the HDF5 root attributes of :mod:`whirlrom.io`)."""
    import datetime as dt

    from .._version import __version__

    return {"whirlrom_kind": kind, "schema_version": _SCHEMA_VERSION, "whirlrom_version": __version__,
            "created": dt.datetime.now(dt.UTC).isoformat(timespec="seconds")}
