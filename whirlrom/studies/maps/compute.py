"""Stability maps: the coupled system's least damping over two parameters, with the boundary
located exactly on the grid lines."""

from __future__ import annotations

import inspect
import logging
import math
import numbers
import time
import warnings
from collections.abc import Mapping

import numpy as np

from ... import _validation as v
from ..._threads import blas_confined
from ...parallel import TaskFailure, is_serial, run_tasks
from ...warnings import WhirlromWarning
from ..case import WhirlCase
from .boundary import grid_segments, trace_boundary
from .parameters import OPERATING, check_parameters, design_value
from .points import BATCHED_METHODS, METHODS, MapSpec, theodorsen_default
from .result import GridCrossing, StabilityMap
from .tasks import CrossingTask, GridTask, evaluator_for, run_crossing_tasks, run_task

__all__ = ["stability_map"]

log = logging.getLogger(__name__)

# Relative tolerance of the crossing coordinates: the 1e-8 for models without
# identification (exact linearisation, Houbolt-Reed, Floquet); 1e-6 on identified spectra,
# whose own accuracy (~1e-5 relative) bounds what a tighter root could mean.
_RTOL = {"rom": 1e-6, "pk": 1e-6}
_RTOL_DEFAULT = 1e-8
# Half-width (relative) of the first Floquet bracket around the bracketing method's crossing:
# the exact linearisation and Floquet analysis describe the same linear system (they agree to
# ~1e-9), a ROM only to its fit (~1e-4); the bracket widens tenfold until Floquet brackets.
_FLOQUET_WIDEN = {"exact": 1e-6, "rom": 1e-3}
_RESERVED = ("method", "context", "options", "parameters", "bracket", "rtol", "progress")


def _is_scalar(value) -> bool:
    return isinstance(value, numbers.Real) or (isinstance(value, np.ndarray) and value.ndim == 0)


def _grid(name: str, values, param) -> np.ndarray:
    """A map axis: 1-D, non-empty, finite, strictly increasing, in the parameter's range."""
    try:
        arr = np.asarray(values, float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a 1-D array of numbers, got {values!r}") from exc
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a 1-D grid, got shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} must contain at least one value, got an empty grid")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    if np.any(np.diff(arr) <= 0):
        k = int(np.flatnonzero(np.diff(arr) <= 0)[0])
        raise ValueError(
            f"{name} must be strictly increasing, got {arr[k]!r} followed by {arr[k + 1]!r} (position {k})"
        )
    return param.check(arr)


def _check_options(method: str, options: dict) -> dict:
    if method in ("rom", "exact"):
        allowed: tuple = ()
    elif method == "houbolt_reed":
        allowed = ("theodorsen",)
    elif method == "pk":
        from ...solvers import pk_solve

        allowed = tuple(p for p in inspect.signature(pk_solve).parameters
                        if p not in ("structure", "spectra", "op"))
    else:
        from ...solvers.floquet import floquet_analysis

        allowed = tuple(p for p in inspect.signature(floquet_analysis).parameters
                        if p not in ("coupled", "op"))
    bad = sorted(set(options) - set(allowed))
    if bad:
        raise ValueError(f"options {bad} are not options of method {method!r}; valid: {list(allowed)}")
    return options


def _xtol(segments, rtol: float) -> np.ndarray:
    return np.array([rtol * (max(abs(s.a), abs(s.b)) or abs(s.b - s.a)) for s in segments])


@blas_confined
def stability_map(
    case: WhirlCase,
    *,
    method: str = "rom",
    context=None,
    options: dict | None = None,
    parameters: Mapping | None = None,
    bracket=None,
    rtol: float | None = None,
    progress: bool = False,
    executor=None,
    **values,
) -> StabilityMap:
    """Least damping of the coupled system over two parameters, and the stability boundary
    located by root finding on every grid line it crosses.

    Parameters
    ----------
    case : WhirlCase
        E.g. ``whirlrom.reference.case("rigid")``.
    method : {'rom', 'exact', 'houbolt_reed', 'pk', 'floquet'}
        ``rom``: identified spectra -> ROM -> coupled eigenproblem; ``exact``: the exact
        linearised (multi-blade) propeller; ``houbolt_reed``: quasi-steady derivatives with the
        structure carrying the blades' inertia, Theodorsen-corrected when the case uses Wagner
        aerodynamics (``options={"theodorsen": False}`` or ``True`` overrides); ``pk``: the
        pk-method on the identified spectra; ``floquet``: the periodic coupled model, on the
        grid lines only (the nodes' damping comes from the ``bracket`` map, each crossing the
        bracket map finds is then located by Floquet analysis). ``rom``, ``exact`` and
        ``houbolt_reed`` solve all points of one operating point in one batched eigenvalue
        call.
    context : SweepContext, optional
        Shared propeller model, spectra and ROMs of ``case`` (reuse it across maps and sweeps).
    options : dict, optional
        Method options: ``theodorsen`` (``houbolt_reed``), keywords of
        :func:`~whirlrom.solvers.pk_solve` (``pk``) or of
        :func:`~whirlrom.solvers.floquet.floquet_analysis` (``floquet``).
    parameters : mapping of str -> float or array_like, optional
        Parameters by name, for names that are not Python identifiers (e.g.
        ``"frequency_hz[q1]"`` of a modal structure); same meaning as ``**values``, listed
        before them.
    bracket : str or StabilityMap, optional
        ``floquet`` only: the map whose sign changes bracket the crossings, or the method to
        compute it with (``'exact'`` by default, or ``'rom'``); a given map must have the same
        axes, grids and fixed values.
    rtol : float, optional
        Relative tolerance of the crossing coordinates (default 1e-8; 1e-6 for ``rom`` and
        ``pk``, whose spectra are identified).
    progress : bool
        Show progress bars (tqdm).
    executor : None, str or concurrent.futures.Executor
        Where the grid blocks and the grid lines' crossings run (:mod:`whirlrom.parallel`):
        None (serial, default), ``"processes"`` or an Executor such as
        ``dask.distributed.Client(...).get_executor()``; the map is bitwise the same. Each
        worker builds its own hub models (identified spectra for ``rom``/``pk``).
    **values : float or array_like
        The map's parameters (names: :func:`~whirlrom.studies.maps.map_parameters`, e.g.
        ``pitch_frequency_hz``, ``yaw_frequency_hz``, ``stiffness``, ``pivot_distance``,
        ``rotor_speed``, ``airspeed``, ``density``). Exactly two are 1-D grids (strictly
        increasing, finite, non-empty; one value makes a line study): the first is the x axis,
        the second the y axis. Scalars are held fixed. Without ``rotor_speed`` the map is at
        the case's nominal rotor speed; the airspeed follows the case's constant advance ratio
        unless ``airspeed`` is given.

    Returns
    -------
    StabilityMap
        ``damping[len(y), len(x)]``: least damping ratio of the modes that count, i.e. the
        structure-dominated modes (structural share of the participation >= 0.5, the rule of
        :class:`~whirlrom.coupling.CoupledSystem`) and, when the isolated propeller model is
        stable, every unstable mode whatever its share (the share depends on the hub model's
        realisation; see :class:`StabilityMap` for the rule and the mode names), and the
        boundary. Points that fail are NaN and listed in ``failures`` (with a
        :class:`~whirlrom.warnings.WhirlromWarning`); the rest is kept.

    Raises
    ------
    ValueError
        Unknown parameter names (the message lists the valid ones), not exactly two axes, bad
        grids, values out of range, unknown options, or a case without nominal rotor speed and
        no ``rotor_speed``.

    Examples
    --------
    >>> case = whirlrom.reference.case("rigid")  # doctest: +SKIP
    >>> m = whirlrom.stability_map(case, pitch_frequency_hz=np.linspace(3, 9, 25),
    ...                            yaw_frequency_hz=np.linspace(3, 9, 25), method="exact")
    """
    from ..sweep import SweepContext

    t_start = time.perf_counter()
    if not isinstance(case, WhirlCase):
        raise TypeError(f"case must be a WhirlCase, got {type(case).__name__}")
    v.choice("method", method, METHODS)
    given: dict = {}
    for src in (dict(parameters or {}), values):
        for name, val in src.items():
            if name in given:
                raise ValueError(f"parameter {name!r} is given twice")
            given[name] = val
    specs = check_parameters(case, list(given))
    axes = [k for k, val in given.items() if not _is_scalar(val)]
    if len(axes) != 2:
        raise ValueError(
            f"stability_map needs exactly two grid parameters (1-D arrays: x axis then y axis), got "
            f"{axes or 'none'}; scalars are held fixed"
        )
    x_name, y_name = axes
    xs = _grid(x_name, given[x_name], specs[x_name])
    ys = _grid(y_name, given[y_name], specs[y_name])
    fixed = {}
    for name in given:
        if name not in axes:
            fixed[name] = float(specs[name].check(v.real_scalar(name, given[name])))
    nominal = case.nominal_rotor_speed
    if "rotor_speed" not in given:
        if nominal is None:
            raise ValueError(
                f"case {case.name or '(unnamed)'} has no nominal_rotor_speed: give rotor_speed= (rad/s), "
                "fixed or as an axis"
            )
    fixed_all = dict(fixed) if "rotor_speed" in given else {**fixed, "rotor_speed": float(nominal)}
    opts = _check_options(method, dict(options or {}))
    if bracket is not None and method != "floquet":
        raise ValueError(f"bracket is a floquet option, got method={method!r}")
    rtol = v.real_scalar("rtol", _RTOL.get(method, _RTOL_DEFAULT) if rtol is None else rtol,
                         low=0.0, high=1e-2, low_open=True)
    ctx = context if context is not None else SweepContext(case)
    if getattr(ctx, "case", None) is not case:
        raise ValueError("context belongs to another case (create it with SweepContext(case))")
    spec = MapSpec(case=case, method=method, x_name=x_name, y_name=y_name,
                   fixed=tuple(sorted(fixed.items())), nominal_rotor_speed=nominal,
                   options=tuple(sorted(opts.items())))
    ev = evaluator_for(spec, ctx)
    timings: dict[str, float] = {}
    failures: list = []
    shape = (ys.size, xs.size)

    if method == "floquet":
        bmap = _bracket_map(case, bracket, ctx, given, xs, ys, x_name, y_name, fixed_all, progress, executor)
        damping, freq, lam, mode = bmap.damping, bmap.frequency_hz, bmap.eigenvalue, bmap.mode
        failures += [f for f in bmap.failures if not f[2].startswith("crossing:")]
        damping_method = bmap.method
        timings["bracket map"] = bmap.timings.get("total", math.nan)
        # every edge the bracket grid brackets; the estimate is the bracket map's crossing (or,
        # where its root finding failed, the linear interpolation of the damping)
        segments = grid_segments(xs, ys, damping)
        found = {(c.along, c.line, c.segment): c.coordinate for c in bmap.crossings}
        guess = [found.get((s.along, s.line, s.index), s.a + s.fa / (s.fa - s.fb) * (s.b - s.a))
                 for s in segments]
        widen = _FLOQUET_WIDEN.get(bmap.method, 1e-3)
    else:
        t0 = time.perf_counter()
        damping, freq, lam, mode = (np.full(shape, np.nan), np.full(shape, np.nan),
                                    np.full(shape, np.nan + 0j), np.full(shape, "", dtype=object))
        tasks = _grid_tasks(spec, specs, xs, ys)
        if is_serial(executor):
            ev.prime_grid(xs, ys)
            results = [task.run(ev) for task in _progress(tasks, progress, f"map: {method}")]
        else:
            results = _checked(run_tasks(run_task, tasks, executor, progress=progress, desc=f"map: {method}"))
        for task, res in zip(tasks, results, strict=True):
            for k, (i, j) in enumerate(task.index):
                damping[j, i], freq[j, i], lam[j, i], mode[j, i] = (
                    res.damping[k], res.frequency_hz[k], res.eigenvalue[k], res.mode[k])
                if res.error[k] is not None:
                    failures.append((xs[i], ys[j], res.error[k]))
        timings["grid"] = time.perf_counter() - t0
        damping_method = method
        segments = grid_segments(xs, ys, damping)
        guess, widen = None, 0.0

    n_grid = ev.evaluations
    t0 = time.perf_counter()
    roots = _crossings(spec, ev, segments, rtol, guess, widen, progress, executor)
    timings["crossings"] = time.perf_counter() - t0
    crossings = []
    ny, nx = shape
    hx = np.full((ny, max(nx - 1, 0)), np.nan)
    vy = np.full((max(ny - 1, 0), nx), np.nan)
    for seg, r in zip(segments, roots, strict=True):
        if r.error is not None or not np.isfinite(r.t):
            mid = seg.point(0.5 * (seg.a + seg.b))
            failures.append((mid[0], mid[1], f"crossing: {r.error}"))
            continue
        px, py = seg.point(r.t)
        crossings.append(GridCrossing(px, py, seg.along, seg.line, seg.index, r.frequency_hz, r.mode,
                                      seg.onset))
        if seg.along == "x":
            hx[seg.line, seg.index] = r.t
        else:
            vy[seg.index, seg.line] = r.t
    boundary = trace_boundary(xs, ys, damping, hx, vy)
    for name, val in ev.timings.items():
        timings[name] = timings.get(name, 0.0) + val
    timings["total"] = time.perf_counter() - t_start
    if failures:
        warnings.warn(
            f"stability map ({method}) of {case.name or 'case'}: {len(failures)} point(s) or "
            f"crossing(s) failed and were left out (first at ({failures[0][0]:.6g}, "
            f"{failures[0][1]:.6g}): {failures[0][2]})",
            WhirlromWarning, stacklevel=v.user_stacklevel(),  # the caller, past the blas_confined wrapper
        )
    return StabilityMap(
        method=method, case_name=case.name, x_name=x_name, y_name=y_name,
        x_units=specs[x_name].units, y_units=specs[y_name].units, x=xs, y=ys,
        damping=damping, frequency_hz=freq, eigenvalue=lam, mode=np.asarray(mode, dtype=str),
        crossings=tuple(crossings), boundary=tuple(boundary), fixed=fixed_all,
        design_point=(design_value(case, x_name), design_value(case, y_name)),
        damping_method=damping_method, rtol=rtol, options=_effective_options(case, method, opts),
        failures=tuple(failures), timings=timings,
        evaluations={"grid": n_grid, "crossings": ev.evaluations - n_grid},
    )


def _effective_options(case, method: str, opts: dict) -> dict:
    if method == "houbolt_reed":
        return {"theodorsen": opts.get("theodorsen", theodorsen_default(case))}
    return dict(opts)


def _grid_tasks(spec: MapSpec, specs, xs, ys) -> list[GridTask]:
    """Blocks of grid points, one operating point per block for the state-space methods: the
    whole grid when no axis changes the operating point, else one row (one column when only x
    is an operating parameter). Per-point methods get one task per row."""
    op_x = specs[spec.x_name].kind == OPERATING
    op_y = specs[spec.y_name].kind == OPERATING
    if op_x and not op_y:
        blocks = [[(i, j) for j in range(ys.size)] for i in range(xs.size)]
    elif op_y or spec.method not in BATCHED_METHODS:
        blocks = [[(i, j) for i in range(xs.size)] for j in range(ys.size)]
    else:
        blocks = [[(i, j) for j in range(ys.size) for i in range(xs.size)]]
    return [GridTask(spec, tuple((xs[i], ys[j]) for i, j in b), tuple(b)) for b in blocks]


def _progress(items, progress: bool, desc: str):
    if progress and len(items) > 1:
        from tqdm.auto import tqdm

        return tqdm(items, desc=desc, unit="task", leave=False)
    return items


def _checked(results: list) -> list:
    """Task results, with a worker's failure (not a point's: those are values) raised."""
    for r in results:
        if isinstance(r, TaskFailure):
            raise RuntimeError(f"stability map task failed in its worker: {r.error}")
    return results


def _crossings(spec, ev, segments, rtol, guess, widen, progress, executor=None):
    """Root finding on every segment, grouped into one task per grid line; the tasks of one
    map run together (lock-step), which batches the state-space methods' eigenproblems."""
    if not segments:
        return []
    xtol = _xtol(segments, rtol)
    lines: dict = {}
    for k, s in enumerate(segments):
        lines.setdefault((s.along, s.line), []).append(k)
    tasks, order = [], []
    for idx in lines.values():
        tasks.append(CrossingTask(
            spec, tuple(segments[k] for k in idx), tuple(float(xtol[k]) for k in idx),
            None if guess is None else tuple(float(guess[k]) for k in idx), widen))
        order.extend(idx)
    if not is_serial(executor):
        results = _checked(run_tasks(run_task, tasks, executor, progress=progress,
                                     desc=f"crossings: {spec.method}"))
    elif spec.method not in BATCHED_METHODS and progress:
        results = [t.run(ev) for t in _progress(tasks, True, f"crossings: {spec.method}")]
    else:
        results = run_crossing_tasks(tasks, ev)
    flat = [r for res in results for r in res]
    out = [None] * len(segments)
    for k, r in zip(order, flat, strict=True):
        out[k] = r
    return out


def _bracket_map(case, bracket, ctx, given, xs, ys, x_name, y_name, fixed, progress,
                 executor=None) -> StabilityMap:
    """The map whose crossings bracket the Floquet ones: given, or computed."""
    if isinstance(bracket, StabilityMap):
        same = (
            bracket.x_name == x_name and bracket.y_name == y_name
            and bracket.x.shape == xs.shape and bracket.y.shape == ys.shape
            and np.array_equal(bracket.x, xs) and np.array_equal(bracket.y, ys)
            and dict(bracket.fixed) == fixed
            and bracket.case_name == case.name
        )
        if not same:
            raise ValueError(
                "bracket map must have the same case, axes, grids and fixed values as the Floquet map")
        if bracket.method not in ("exact", "rom"):
            raise ValueError(f"bracket map must be an 'exact' or 'rom' map, got {bracket.method!r}")
        return bracket
    name = "exact" if bracket is None else v.choice("bracket", bracket, ("exact", "rom"))
    return stability_map(case, method=name, context=ctx, parameters=given, progress=progress,
                         executor=executor)
