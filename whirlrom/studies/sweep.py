"""Rotor-speed sweeps at constant advance ratio and flutter points, for every solution method.

Methods (``method=``):

``exact``
    Exact coupled linearisation: the multi-blade linearised propeller coupled with the
    structure (standard eigenproblem).
``floquet``
    Floquet analysis of the coupled nonlinear (periodic) CasADi model.
``rom``
    Pulse-identified spectra -> rational ROM -> ROM-augmented eigenproblem.
``pk``, ``g``
    pk- and g-method on the pulse-identified spectra.
``cfrf``
    Coupled frequency response on the identified spectra, fitted by vector fitting.
``houbolt_reed``
    Classical quasi-steady derivatives coupled with the structure carrying the blades'
    rigid-body inertia; Theodorsen-corrected when the case uses Wagner aerodynamics
    (``options={"theodorsen": False}`` or ``True`` overrides).

The methods live in a registry (:mod:`whirlrom.studies.methods`, :func:`register_method`):
each has a solve function ``solve(ctx, rotor_speed, options) -> Modes`` and its properties
(whether it works on the identified spectra, its default flutter tolerance). A user registers a
method of their own the same way and sweeps with it by name.

Modes are followed from speed to speed by a one-to-one assignment on eigenvalue distance and
MAC of the structural mode shapes; flutter points are found by Brent's method on the damping
ratio of a tracked mode between the grid points that bracket a sign change (each evaluation
solves the method at the new rotor speed).
"""

from __future__ import annotations

import logging
import math
import time
import warnings
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from .. import _eigen, _interrupts
from .. import _validation as v
from .._threads import blas_confined
from ..modes import Modes
from ..parallel import TaskFailure, is_serial, run_tasks
from ..warnings import WhirlromWarning
from .case import WhirlCase
from .context import SweepContext
from .methods import (
    METHODS,
    SweepMethod,
    get_method,
    register_method,
    registered_methods,
    unregister_method,
)

__all__ = [
    "METHODS",
    "FlutterPoint",
    "FlutterSweep",
    "SweepContext",
    "SweepMethod",
    "flutter_sweep",
    "get_method",
    "register_method",
    "registered_methods",
    "solve_point",
    "unregister_method",
]

log = logging.getLogger(__name__)

# |damping ratio| below this is round-off of an undamped mode, not a side of a crossing
_ZETA_TOL = 1e-10
# a confirming identification that moves a flutter point by more than this (relative) means
# the parametric model was poor there: warned (the target of the rom route is 1e-3)
_CONFIRM_WARN = 1e-3
_PARAMETRIC_RTOL = 1e-5  # root of a parametric model before the confirming identification
# relative half-step of the parametric model's slope at a located root (the Newton step of the
# confirmation): wide against the fits' noise (1e-7 in the damping ratio), narrow against the
# curvature (its error is second order in the step)
_NEWTON_STEP = 1e-3


class SweepPointError(RuntimeError):
    """A sweep point could not be solved."""


@dataclass(frozen=True)
class FlutterPoint:
    """A zero crossing of a tracked mode's damping.

    Parameters
    ----------
    rotor_speed : float
        rad/s.
    airspeed : float
        m/s.
    frequency_hz : float
        Frequency of the mode at the crossing, Hz.
    mode : str
        Name of the mode (e.g. ``'backward whirl'``).
    method : str
        The sweep method.
    onset : bool
        True when the mode becomes unstable with increasing rotor speed.
    model_error : float
        ``rom`` on a parametric model: its estimated worst-entry relative error of the
        spectra at the located speed (0 for the exact similarity law); NaN otherwise.
    confirmation_shift : float
        ``rom`` on a parametric model: relative change of the flutter speed made by the one
        identification at the located speed (the Newton step on the damping ratio of the ROM
        identified there, against the root of the parametric model); NaN otherwise.
    """

    rotor_speed: float
    airspeed: float
    frequency_hz: float
    mode: str
    method: str
    onset: bool = True
    model_error: float = math.nan
    confirmation_shift: float = math.nan

    @property
    def rotor_speed_rpm(self) -> float:
        """Rotor speed, rpm."""
        return self.rotor_speed * 30.0 / math.pi


KIND = "FlutterSweep"
"""``whirlrom_kind`` of sweep files."""

SCHEMA_VERSION = 1
"""Newest sweep file layout written and read here.

Version 1: datasets ``rotor_speeds`` (n,) [rad/s], ``airspeeds`` (n,) [m/s], ``eigenvalues``
(n, n_modes) complex [1/s], ``labels`` (n_modes,) strings; root attributes (JSON text)
``method``, ``case_name``, ``flutter_points`` (list of FlutterPoint fields), ``failures``
(list of [rotor speed rad/s, message]) and ``timings`` (stage -> s).
"""


@dataclass(frozen=True, eq=False)
class FlutterSweep(v.FrozenPickle, _eigen.EigenvalueMeasures):
    """Tracked modes over a rotor-speed sweep and the flutter points of one method.

    Immutable: read-only arrays, tuples and a read-only ``timings`` mapping.

    Parameters
    ----------
    method : str
        Sweep method (a name of :func:`registered_methods`).
    case_name : str
        Name of the case swept.
    rotor_speeds : ndarray, shape (n_speeds,)
        rad/s.
    airspeeds : ndarray, shape (n_speeds,)
        m/s.
    eigenvalues : ndarray, complex, shape (n_speeds, n_modes)
        Tracked eigenvalues (NaN where a point failed or a mode was lost), 1/s.
    labels : tuple of str
        Name of each tracked mode (majority along the track).
    flutter_points : tuple of FlutterPoint
        Damping zero crossings, located by root finding (``onset`` marks destabilisation).
    failures : tuple of tuple (float, str)
        Rotor speeds (rad/s) that could not be solved, with the reason.
    timings : mapping
        Seconds spent per stage.
    """

    method: str
    case_name: str
    rotor_speeds: np.ndarray
    airspeeds: np.ndarray
    eigenvalues: np.ndarray
    labels: tuple[str, ...]
    flutter_points: tuple = ()
    failures: tuple = ()
    timings: dict = field(default_factory=dict)

    def __post_init__(self):
        from ..io import FrozenDict

        set_ = object.__setattr__
        set_(self, "rotor_speeds", v.frozen_array(self.rotor_speeds))
        set_(self, "airspeeds", v.frozen_array(self.airspeeds))
        set_(self, "eigenvalues", v.frozen_array(self.eigenvalues, complex))
        set_(self, "labels", tuple(self.labels))
        set_(self, "flutter_points", tuple(self.flutter_points))
        set_(self, "failures", tuple((float(om), str(msg)) for om, msg in self.failures))
        set_(self, "timings", FrozenDict({str(k): float(t) for k, t in dict(self.timings).items()}))

    @property
    def onset(self) -> FlutterPoint | None:
        """The lowest-speed destabilising flutter point, or None."""
        pts = [p for p in self.flutter_points if p.onset]
        return min(pts, key=lambda p: p.rotor_speed) if pts else None

    def to_dict(self) -> dict:
        """Plain summary (JSON-serialisable): flutter points and failures."""
        return {
            "method": self.method,
            "case": self.case_name,
            "flutter_points": [
                {
                    "rotor_speed_rad_s": p.rotor_speed,
                    "rotor_speed_rpm": p.rotor_speed_rpm,
                    "airspeed_m_s": p.airspeed,
                    "frequency_hz": p.frequency_hz,
                    "mode": p.mode,
                    "onset": p.onset,
                    "model_error": p.model_error,
                    "confirmation_shift": p.confirmation_shift,
                }
                for p in self.flutter_points
            ],
            "failures": [{"rotor_speed_rad_s": om, "error": msg} for om, msg in self.failures],
            "timings_s": dict(self.timings),
        }

    def save(self, path) -> None:
        """Write to an HDF5 file atomically (kind ``FlutterSweep``, layout :data:`SCHEMA_VERSION`).

        Parameters
        ----------
        path : str or os.PathLike
            Destination; an existing file is replaced only if writing succeeds.
        """
        from .. import io as wio

        with wio.write_file(path, KIND, SCHEMA_VERSION) as f:
            wio.write_array(f, "rotor_speeds", self.rotor_speeds, units="rad/s")
            wio.write_array(f, "airspeeds", self.airspeeds, units="m/s")
            wio.write_array(f, "eigenvalues", self.eigenvalues, units="1/s")
            wio.write_strings(f, "labels", self.labels)
            wio.write_json_attr(f, "method", self.method)
            wio.write_json_attr(f, "case_name", self.case_name)
            wio.write_json_attr(f, "flutter_points", [p.__dict__ for p in self.flutter_points])
            wio.write_json_attr(f, "failures", [list(x) for x in self.failures])
            wio.write_json_attr(f, "timings", dict(self.timings))

    @classmethod
    def load(cls, path) -> FlutterSweep:
        """Read a file written by :meth:`save` (errors: :class:`whirlrom.io.WhirlromFileError`).

        Parameters
        ----------
        path : str or os.PathLike
            HDF5 file of kind ``FlutterSweep``, layout :data:`SCHEMA_VERSION`.
        """
        from .. import io as wio

        with wio.open_file(path, KIND, SCHEMA_VERSION) as f:
            speeds = wio.read_array(f, "rotor_speeds", ndim=1, units="rad/s", complex_=False)
            air = wio.read_array(f, "airspeeds", ndim=1, units="m/s", complex_=False)
            lam = wio.read_array(f, "eigenvalues", ndim=2, units="1/s", complex_=True)
            labels = wio.read_strings(f, "labels")
            if lam.shape != (speeds.size, len(labels)) or air.shape != speeds.shape:
                raise wio.ShapeMismatchError(
                    f.filename,
                    f"eigenvalues {lam.shape} do not match {speeds.size} speeds x {len(labels)} modes",
                )
            meta = _read_sweep_metadata(f)
            return cls(rotor_speeds=speeds, airspeeds=air, eigenvalues=lam, labels=labels, **meta)

    def mode(self, label: str) -> int:
        """Column of the first tracked mode called ``label``.

        Parameters
        ----------
        label : str
            Mode name, e.g. ``'backward whirl'``.
        """
        if label not in self.labels:
            raise ValueError(f"no tracked mode {label!r}; modes are {self.labels}")
        return self.labels.index(label)


def _read_sweep_metadata(f) -> dict:
    """``method``, ``case_name``, ``flutter_points``, ``failures`` and ``timings`` of a sweep
    file, each checked (:class:`whirlrom.io.InvalidContentError` naming the attribute)."""
    import dataclasses

    from .. import io as wio

    def bad(name, why):
        return wio.InvalidContentError(f.filename, f"attribute {name!r}: {why}")

    out = {}
    for name in ("method", "case_name"):
        val = wio.read_json_attr(f, name)
        if not isinstance(val, str):
            raise bad(name, f"expected a string, got {val!r}")
        out[name] = val
    fields = {fl.name: fl for fl in dataclasses.fields(FlutterPoint)}
    required = {n for n, fl in fields.items() if fl.default is dataclasses.MISSING}
    raw = wio.read_json_attr(f, "flutter_points")
    if not isinstance(raw, list | tuple):
        raise bad("flutter_points", f"expected a list of flutter points, got {raw!r}")
    points = []
    for k, p in enumerate(raw):
        if not isinstance(p, Mapping):
            raise bad("flutter_points", f"entry {k} must be a mapping of {sorted(fields)}, got {p!r}")
        unknown, missing = set(p) - set(fields), required - set(p)
        if unknown or missing:
            raise bad("flutter_points", f"entry {k}: unknown keys {sorted(unknown)}, missing keys "
                                        f"{sorted(missing)}; valid keys are {sorted(fields)}")
        try:
            pt = FlutterPoint(**dict(p))
            numbers = [pt.rotor_speed, pt.airspeed, pt.frequency_hz]
            ok = (all(isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)
                      for x in numbers) and isinstance(pt.mode, str) and isinstance(pt.method, str)
                  and isinstance(pt.onset, bool))
        except TypeError as exc:
            raise bad("flutter_points", f"entry {k}: {exc}") from exc
        if not ok:
            raise bad("flutter_points", f"entry {k} has values of the wrong type: {dict(p)!r} (finite "
                                        "numbers rotor_speed, airspeed, frequency_hz; strings mode, method; "
                                        "bool onset)")
        points.append(pt)
    out["flutter_points"] = points
    raw = wio.read_json_attr(f, "failures")
    if not isinstance(raw, list | tuple) or not all(
            isinstance(x, list | tuple) and len(x) == 2 and isinstance(x[0], int | float)
            and isinstance(x[1], str) for x in raw):
        raise bad("failures", f"expected a list of [rotor speed (rad/s), message] pairs, got {raw!r}")
    out["failures"] = [(float(a), b) for a, b in raw]
    raw = wio.read_json_attr(f, "timings")
    if not isinstance(raw, Mapping) or not all(isinstance(t, int | float) and not isinstance(t, bool)
                                            for t in raw.values()):
        raise bad("timings", f"expected a mapping of stage names to seconds, got {raw!r}")
    out["timings"] = dict(raw)
    return out


def solve_point(
    ctx: SweepContext, method: str, rotor_speed: float, options: dict | None = None
) -> Modes:
    """Oscillatory coupled modes of ``method`` at ``rotor_speed`` (rad/s).

    Parameters
    ----------
    ctx : SweepContext
        Models and per-speed caches of the case (identified spectra, ROMs); the time spent is
        added to ``ctx.timings[method]``.
    method : str
        A registered method (:func:`registered_methods`).
    rotor_speed : float
        Rotor speed Omega, rad/s (> 0); the airspeed follows the case's advance ratio.
    options : dict, optional
        Keyword arguments of the method's solver: :func:`~whirlrom.solvers.floquet.floquet_analysis`
        (``floquet``), ``pk_solve`` (``pk``), ``g_method`` (``g``), ``cfrf_modes`` (``cfrf``);
        for ``houbolt_reed`` only ``theodorsen`` is read; ignored by ``exact`` and ``rom``.

    Returns
    -------
    Modes
        The ``Im lambda > 0`` modes with their structural shapes and labels.
    """
    entry = get_method(method)
    options = dict(options or {})
    t0 = time.perf_counter()
    try:
        out = entry.solve(ctx, rotor_speed, options)
    finally:
        ctx.timings[method] += time.perf_counter() - t0
    if not isinstance(out, Modes):
        raise TypeError(f"sweep method {method!r} returned {type(out).__name__}, expected "
                        "whirlrom.modes.Modes")
    return out.oscillatory()


def _initial_selection(c: Modes, band_omega: float, damping_max: float) -> np.ndarray:
    """Modes followed along the sweep: every structural mode, plus propeller modes that are
    lightly damped (below ``damping_max``) inside the band."""
    keep = []
    for i, (lab, lam) in enumerate(zip(c.labels, c.eigenvalues, strict=True)):
        zeta = c.damping_ratio[i]
        if lab != "propeller" or (zeta < damping_max and 0 < lam.imag <= band_omega):
            keep.append(i)
    return np.asarray(keep, int)


def _pad(c: Modes, k: int):
    """Candidates padded to at least ``k`` with far-away dummies (tracks lost at this step)."""
    lam, shp = c.eigenvalues, c.shapes
    short = k - lam.size
    if short > 0:
        lam = np.concatenate([lam, np.full(short, 1e30 + 1e30j)])
        shp = np.concatenate([shp, np.zeros((shp.shape[0], short))], axis=1)
    return lam, shp


def _is_propeller(label: str) -> bool:
    from ..coupling.mode_names import is_propeller_label

    return is_propeller_label(label)


def _match_cost(ref, ref_shapes, ref_labels, c: Modes) -> np.ndarray:
    """Cost of continuing tracked modes (``ref``: predicted eigenvalues) with candidates:
    relative eigenvalue distance, plus ``1 - MAC`` of the structural shapes where both modes
    are structural (a propeller mode's structural part carries no identity), plus a penalty
    when the names differ."""
    from ..solvers.tracking import mac

    ref = np.asarray(ref, complex)
    cl, cs = _pad(c, ref.size)
    labels = list(c.labels) + ["lost"] * (cl.size - len(c.labels))
    den = np.maximum(np.maximum(np.abs(ref)[:, None], np.abs(cl)[None, :]), 1e-12)
    cost = np.abs(ref[:, None] - cl[None, :]) / den
    struct_ref = np.array([not _is_propeller(lab) for lab in ref_labels])
    struct_c = np.array([not _is_propeller(lab) and lab != "lost" for lab in labels])
    both = struct_ref[:, None] & struct_c[None, :]
    if np.any(both):
        cost = cost + np.where(both, 1.0 - mac(ref_shapes, cs), 0.0)
    cost = cost + 0.5 * (np.asarray(ref_labels)[:, None] != np.asarray(labels)[None, :])
    return cost


def _assign(ref, ref_shapes, ref_labels, c: Modes) -> np.ndarray:
    """One-to-one continuation of the tracked modes (indices into the padded candidates)."""
    from scipy.optimize import linear_sum_assignment

    cost = _match_cost(ref, ref_shapes, ref_labels, c)
    rows, cols = linear_sum_assignment(cost)
    order = np.empty(len(ref), int)
    order[rows] = cols
    return order


@blas_confined
def flutter_sweep(
    case: WhirlCase,
    method: str = "rom",
    rotor_speeds=None,
    *,
    context: SweepContext | None = None,
    options: dict | None = None,
    progress: bool = False,
    damping_max: float = 0.25,
    flutter_rtol: float | None = None,
    find_flutter: bool = True,
    reuse_identified: bool = False,
    executor=None,
) -> FlutterSweep:
    """Sweep the rotor speed at constant advance ratio and locate flutter points.

    Parameters
    ----------
    case : WhirlCase
        E.g. ``whirlrom.reference.case("rigid")``.
    method : str
        A registered method (:func:`registered_methods`): the built-in ``'rom'``, ``'pk'``,
        ``'g'``, ``'cfrf'``, ``'exact'``, ``'floquet'``, ``'houbolt_reed'`` (module notes) or
        one added with :func:`register_method`.
    rotor_speeds : array_like, optional
        Rotor speeds, rad/s, increasing; default ``case.rotor_speeds``.
    context : SweepContext, optional
        Shared models and spectra (reuse across methods of the same case).
    options : dict, optional
        Method options (e.g. ``{"theodorsen": False}`` for ``houbolt_reed``, solver settings
        for ``pk``/``g``/``cfrf``/``floquet``).
    progress : bool
        Show a progress bar (tqdm).
    damping_max : float
        Propeller-dominated modes with a damping ratio below this (and inside the band) are
        tracked too (e.g. flap modes); heavily damped aerodynamic-lag modes are not.
    flutter_rtol : float, optional
        Relative tolerance of the flutter rotor speed (default: the method's, 1e-8 for
        ``exact``, ``floquet`` and ``houbolt_reed``; 1e-6 for the methods on identified
        spectra, whose every root-finding step identifies the spectra at a new speed).
    find_flutter : bool
        Locate damping zero crossings by root finding (set False for a quick look).
    reuse_identified : bool
        Default False: every flutter point is a root find of this method alone, independent
        of what other methods computed on the same context (so the pk, g and cFRF points are
        separate answers, not copies of one bracketing sequence). True, for methods on
        identified spectra: first narrow each bracket with the rotor speeds whose spectra the
        context has identified already (by any method), which saves identifications but can
        make the methods land on the same cached speed.
    executor : None, str or concurrent.futures.Executor
        Where the sweep points run (:mod:`whirlrom.parallel`): ``None`` (serial, default),
        ``"processes"`` (a local pool) or an Executor such as
        ``dask.distributed.Client(...).get_executor()``. The results are bitwise the same.
        For ``rom`` on a parametric model (``SweepContext(parametric=...)``) it runs the node
        identifications; the points themselves then cost milliseconds and run here.

    Returns
    -------
    FlutterSweep
        A failing point is reported in ``failures`` and the rest of the sweep is kept.

    Notes
    -----
    ``rom`` takes its ROMs from the context's parametric model (exact similarity for rigid
    blades, interpolation between identified node speeds otherwise; see
    :class:`SweepContext`): the grid points and the root-finding steps identify nothing, and
    each flutter point is then confirmed by one identification at the located speed: its ROM
    joins the parametric model, and one Newton step on its damping ratio (with the parametric
    model's slope; the error left is second order in the model's) gives the flutter point
    (``FlutterPoint.confirmation_shift`` says how far it moved; a shift over 1e-3 is
    root-found again on the updated model and warned).
    """
    if not isinstance(case, WhirlCase):
        raise TypeError(f"case must be a whirlrom.WhirlCase, got {type(case).__name__}")
    entry = get_method(method)
    ctx = context if context is not None else SweepContext(case)
    if ctx.case is not case:
        raise ValueError("context belongs to another case")
    if options is not None and not isinstance(options, Mapping):
        raise TypeError(f"options must be a mapping of the {method} solver's keyword arguments or None, "
                        f"got {options!r} ({type(options).__name__})")
    speeds = v.increasing_array("rotor_speeds", case.rotor_speeds if rotor_speeds is None else rotor_speeds,
                                low=0.0, low_open=True, min_size=2, units="rad/s")
    damping_max = v.real_scalar("damping_max", damping_max, low=0.0)
    if flutter_rtol is None:
        flutter_rtol = entry.flutter_rtol
    flutter_rtol = v.real_scalar("flutter_rtol", flutter_rtol, low=0.0, low_open=True)
    t_start = time.perf_counter()
    parametric = method == "rom" and ctx.parametric is not None
    timings: dict[str, float] = {}
    if parametric:
        t0 = time.perf_counter()
        ctx.prepare(speeds, executor, progress=progress)
        timings["parametric model"] = time.perf_counter() - t0
    if parametric or is_serial(executor):
        candidates, failures = _solve_serial(ctx, method, speeds, options, progress, case)
    else:
        candidates, failures = _solve_parallel(ctx, entry, speeds, options, progress, case, executor)
    ok = [i for i, c in enumerate(candidates) if c is not None]
    if not ok:
        raise SweepPointError(f"every point of the {method} sweep failed; first error: {failures[0][1]}")
    first = candidates[ok[0]]
    sel = _initial_selection(first, 2 * math.pi * case.band_hz, damping_max)
    k = sel.size
    lam = np.full((speeds.size, k), np.nan + 1j * np.nan)
    label_votes: list[Counter] = [Counter() for _ in range(k)]
    track_shapes: list[np.ndarray] = []
    prev_lam, prev_shape = first.eigenvalues[sel], first.shapes[:, sel]
    prev_lab, prev2 = [first.labels[i] for i in sel], None
    for step, i in enumerate(ok):
        c = candidates[i]
        if step == 0:
            order = sel
        else:
            ref = prev_lam if prev2 is None else 2 * prev_lam - prev2
            order = _assign(ref, prev_shape, prev_lab, c)
        real = order < c.eigenvalues.size
        lam[i, real] = c.eigenvalues[order[real]]
        for j in np.flatnonzero(real):
            label_votes[j][c.labels[order[j]]] += 1
            prev_lab[j] = c.labels[order[j]]
        new_lam = np.where(real, lam[i], prev_lam)
        new_shape = prev_shape.copy()
        new_shape[:, real] = c.shapes[:, order[real]]
        prev2, prev_lam, prev_shape = prev_lam, new_lam, new_shape
        track_shapes.append(new_shape)
    labels = tuple(vt.most_common(1)[0][0] if vt else "lost" for vt in label_votes)
    timings["solve"] = time.perf_counter() - t_start

    points: list[FlutterPoint] = []
    if find_flutter:
        t0 = time.perf_counter()
        zeta = _eigen.damping_ratio(lam)
        for j in range(k):
            for a, b in zip(ok[:-1], ok[1:], strict=True):
                za, zb = zeta[a, j], zeta[b, j]
                # damping within round-off of zero (e.g. no aerodynamics) is not a crossing
                if (
                    not (np.isfinite(za) and np.isfinite(zb))
                    or min(abs(za), abs(zb)) < _ZETA_TOL
                    or za * zb > 0
                ):
                    continue
                try:
                    points.append(
                        _locate_crossing(
                            ctx,
                            method,
                            options,
                            speeds[a],
                            speeds[b],
                            lam[a, j],
                            lam[b, j],
                            track_shapes[ok.index(a)][:, j],
                            labels[j],
                            flutter_rtol,
                            onset=za > 0,
                            narrow=entry.uses_spectra and reuse_identified and not parametric,
                            confirm=parametric,
                        )
                    )
                except Exception as exc:  # noqa: BLE001 - keep the sweep, report the failure
                    _interrupts.raise_if_interrupted()
                    log.warning(
                        "flutter point of %s (%s) between %.4g and %.4g rad/s not found: %s",
                        labels[j],
                        method,
                        speeds[a],
                        speeds[b],
                        exc,
                    )
                    failures.append((float(0.5 * (speeds[a] + speeds[b])), f"flutter point: {exc}"))
        timings["flutter points"] = time.perf_counter() - t0
    if failures:
        warnings.warn(
            f"{method} sweep of {case.name or 'case'}: {len(failures)} point(s) failed and were skipped "
            f"(first: {failures[0][0]:.4g} rad/s, {failures[0][1]})",
            WhirlromWarning,
            stacklevel=v.user_stacklevel(),
        )
    points.sort(key=lambda p: p.rotor_speed)
    return FlutterSweep(
        method=method,
        case_name=case.name,
        rotor_speeds=speeds,
        airspeeds=case.airspeed(speeds),
        eigenvalues=lam,
        labels=labels,
        flutter_points=points,
        failures=failures,
        timings=timings,
    )


def _solve_serial(ctx, method, speeds, options, progress, case):
    candidates: list[Modes | None] = []
    failures: list[tuple[float, str]] = []
    iterator = speeds
    if progress:
        from tqdm.auto import tqdm

        iterator = tqdm(speeds, desc=f"{case.name or 'sweep'}: {method}", unit="pt", leave=False)
    for om in iterator:
        try:
            candidates.append(solve_point(ctx, method, om, options))
        except Exception as exc:  # noqa: BLE001 - a failing point must not lose the sweep
            _interrupts.raise_if_interrupted()  # a SIGINT that compiled code turned into an error
            log.warning("%s at %.4g rad/s failed: %s", method, om, exc)
            failures.append((float(om), f"{type(exc).__name__}: {exc}"))
            candidates.append(None)
        _interrupts.raise_if_interrupted()
    return candidates, failures


def _solve_parallel(ctx, entry, speeds, options, progress, case, executor):
    """The grid points as tasks; the spectra and ROMs they identified warm ``ctx``."""
    from .sweep_tasks import SweepPointTask, run_sweep_point

    opts = tuple(sorted(dict(options or {}).items()))
    tasks = [SweepPointTask(case, entry, float(om), opts) for om in speeds]
    results = run_tasks(run_sweep_point, tasks, executor, progress=progress,
                        desc=f"{case.name or 'sweep'}: {entry.name}")
    candidates: list[Modes | None] = []
    failures: list[tuple[float, str]] = []
    for om, res in zip(speeds, results, strict=True):
        if isinstance(res, TaskFailure):
            log.warning("%s at %.4g rad/s failed: %s", entry.name, om, res.error)
            failures.append((float(om), res.error))
            candidates.append(None)
            continue
        key = float(om)
        if res.spectra is not None:
            ctx._spectra.setdefault(key, res.spectra)
        if res.rom is not None:
            ctx._roms.setdefault(key, res.rom)
        candidates.append(res.modes)
    return candidates, failures


def _confirmed_root(ctx, zeta, mode_at, cache, root, om_a, om_b, xtol, rtol, label):
    """The flutter point from a root ``root`` of the parametric model: one identification
    there (``ctx.confirm``), then one Newton step on its damping ratio with the parametric
    model's slope.

    The confirmed ROM gives the damping ratio ``z_c`` and eigenvalue at ``root`` to the
    accuracy of an identification at that speed; the slopes ``dz/dOmega`` and
    ``dlambda/dOmega`` come from the parametric model at ``root +- h``. The step
    ``-z_c / (dz/dOmega)`` leaves an error of about the step times the slope's relative
    error (second order in the model's error), so no second root find is needed. A step
    larger than ``_CONFIRM_WARN`` (relative) means the model was poor there: then the
    updated model (which holds the confirming node) is root-found again, and a warning says
    so. Returns ``(root, lambda, model_error, shift_rel)``.
    """
    model_error = float(ctx.parametric_model.error_estimate(root))
    h = _NEWTON_STEP * root
    w_lo, w_hi = max(om_a, root - h), min(om_b, root + h)
    lam_lo, lam_hi = mode_at(w_lo), mode_at(w_hi)
    z_slope = float(_eigen.damping_ratio(lam_hi) - _eigen.damping_ratio(lam_lo)) / (w_hi - w_lo)
    lam_slope = (lam_hi - lam_lo) / (w_hi - w_lo)
    # one identification at the located speed joins the parametric model (a similarity
    # model is re-based on it, an interpolated one gains it as a node)
    ctx.confirm(root)
    cache.clear()
    lam_c = mode_at(root)
    z_c = float(_eigen.damping_ratio(lam_c))
    step = 0.0 if z_c == 0.0 or z_slope == 0.0 else -z_c / z_slope
    if abs(step) <= _CONFIRM_WARN * root:
        return root + step, lam_c + lam_slope * step, model_error, step / root
    # a large correction: the root of the updated model, which passes through the
    # identified ROM at ``root``
    half = max(1e-4, 4.0 * xtol) * root
    lo_, hi_ = max(om_a, root - half), min(om_b, root + half)
    for _ in range(12):
        z_lo, z_hi = (z_c if lo_ == root else zeta(lo_)), zeta(hi_)
        if z_lo * z_hi <= 0 or (lo_ <= om_a and hi_ >= om_b):
            break
        half *= 4.0
        lo_, hi_ = max(om_a, root - half), min(om_b, root + half)
    new_root = brentq(zeta, lo_, hi_, xtol=rtol * hi_, rtol=4 * np.finfo(float).eps, maxiter=60)
    shift_rel = (new_root - root) / root
    warnings.warn(
        f"rom flutter point of {label}: the identification at the located speed {root:.6g} rad/s "
        f"moves it by {shift_rel:.2e} (relative); the parametric model is off there (error estimate "
        f"{model_error:.2e}): use a smaller SweepContext(parametric_tol=...) or parametric=False",
        WhirlromWarning, stacklevel=v.user_stacklevel())
    return new_root, mode_at(new_root), model_error, shift_rel


def _locate_crossing(ctx, method, options, om_a, om_b, lam_a, lam_b, shape, label, rtol, onset, narrow,
                     confirm=False):
    """Root of the damping ratio of the mode continuing (lam_a -> lam_b) between om_a and om_b;
    ``narrow``: first bracket with the speeds whose spectra ``ctx`` has identified;
    ``confirm``: the root of a parametric model, confirmed by one identification there."""
    cache: dict[float, complex] = {float(om_a): complex(lam_a), float(om_b): complex(lam_b)}
    om_a0, om_b0, lam_a0, lam_b0 = om_a, om_b, lam_a, lam_b

    def mode_at(om):
        if om in cache:
            return cache[om]
        c = solve_point(ctx, method, om, options)
        frac = (om - om_a0) / (om_b0 - om_a0)
        pred = lam_a0 + frac * (lam_b0 - lam_a0)
        j = int(np.argmin(_match_cost([pred], shape[:, None], [label], c)[0]))
        if j >= c.eigenvalues.size:
            raise SweepPointError(f"mode lost at {om:.6g} rad/s")
        cache[om] = c.eigenvalues[j]
        return cache[om]

    def zeta(om):
        return float(_eigen.damping_ratio(mode_at(om)))

    if narrow:
        # speeds whose spectra are identified already (grid points, other methods' root
        # finding) cost no identification: narrow the bracket with them first
        za = zeta(om_a)
        for om in sorted(k for k in ctx.cached_speeds() if om_a < k < om_b):
            zo = zeta(om)
            if zo == 0.0:
                om_a = om_b = om
                break
            if np.sign(zo) == np.sign(za):
                om_a, za = om, zo
            else:
                om_b = om
                break
    # on a parametric model the confirmation's Newton step fixes the last digits: the first
    # root is needed only to about the model's accuracy
    xtol = max(rtol, _PARAMETRIC_RTOL) if confirm else rtol
    if om_a == om_b:
        root = om_a
    else:
        root = brentq(zeta, om_a, om_b, xtol=xtol * om_b, rtol=4 * np.finfo(float).eps, maxiter=60)
    lam = mode_at(root)
    model_error = shift_rel = math.nan
    if confirm:
        root, lam, model_error, shift_rel = _confirmed_root(
            ctx, zeta, mode_at, cache, root, om_a0, om_b0, xtol, rtol, label)
    return FlutterPoint(
        rotor_speed=float(root),
        airspeed=float(ctx.case.airspeed(root)),
        frequency_hz=float(_eigen.frequency_hz(lam)),
        mode=label,
        method=method,
        onset=bool(onset),
        model_error=model_error,
        confirmation_shift=shift_rel,
    )
