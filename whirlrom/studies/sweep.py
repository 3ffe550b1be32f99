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
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from .. import _eigen
from .. import _validation as v
from .._threads import blas_confined
from ..modes import Modes
from ..warnings import WhirlromWarning
from .case import WhirlCase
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
    onset : bool
        True when the mode becomes unstable with increasing rotor speed.
    """

    rotor_speed: float
    airspeed: float
    frequency_hz: float
    mode: str
    method: str
    onset: bool = True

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
            pts = [FlutterPoint(**dict(p)) for p in wio.read_json_attr(f, "flutter_points")]
            fails = [(float(a), str(b)) for a, b in wio.read_json_attr(f, "failures")]
            return cls(
                method=wio.read_json_attr(f, "method"),
                case_name=wio.read_json_attr(f, "case_name"),
                rotor_speeds=speeds,
                airspeeds=air,
                eigenvalues=lam,
                labels=labels,
                flutter_points=pts,
                failures=fails,
                timings=dict(wio.read_json_attr(f, "timings")),
            )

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


class SweepContext:
    """Models and caches shared by sweeps of one case (spectra and ROMs per rotor speed).

    Identification-based methods (``rom``, ``pk``, ``g``, ``cfrf``) share the pulse-identified
    spectra at a rotor speed; pass the same context to several :func:`flutter_sweep` calls to
    identify each point once.

    Parameters
    ----------
    case : WhirlCase
    """

    def __init__(self, case: WhirlCase):
        if not isinstance(case, WhirlCase):
            raise TypeError(f"case must be a WhirlCase, got {type(case).__name__}")
        self.case = case
        self._model = None
        self._coupled = None
        self._spectra: dict[float, object] = {}
        self._roms: dict[float, object] = {}
        self.timings: Counter = Counter()

    @property
    def model(self):
        """The case's :class:`~whirlrom.model.PropellerModel` (built once)."""
        from ..model import PropellerModel

        if self._model is None:
            self._model = PropellerModel(self.case.propeller, self.case.aero)
        return self._model

    @property
    def coupled_model(self):
        """The case's coupled CasADi model (structure + propeller, built once; Floquet)."""
        from ..coupling.nonlinear import CoupledPropellerModel

        if self._coupled is None:
            self._coupled = CoupledPropellerModel(self.case.structure, self.model)
        return self._coupled

    def spectra(self, rotor_speed: float):
        """Pulse-identified :class:`~whirlrom.TransferMatrix` at ``rotor_speed`` (cached).

        Parameters
        ----------
        rotor_speed : float
            Rotor speed, rad/s (the airspeed follows the case's advance ratio).
        """
        key = float(rotor_speed)
        if key not in self._spectra:
            from ..identification import Pulse, identify

            t0 = time.perf_counter()
            exc = (
                self.case.excitation
                if self.case.excitation is not None
                else Pulse(f_max_hz=self.case.band_hz)
            )
            self._spectra[key] = identify(
                self.model,
                self.case.operating_point(key),
                excitation=exc,
                dofs=self.case.dofs_to_identify,
                omega=self.case.omega,
            )
            self.timings["identification"] += time.perf_counter() - t0
        return self._spectra[key]

    def cached_speeds(self) -> list[float]:
        """Rotor speeds (rad/s) whose identified spectra are in the cache."""
        return list(self._spectra)

    def rom(self, rotor_speed: float):
        """ROM fitted to :meth:`spectra` at ``rotor_speed`` (cached).

        Parameters
        ----------
        rotor_speed : float
            Rotor speed, rad/s.
        """
        key = float(rotor_speed)
        if key not in self._roms:
            from ..rational import fit_rom

            tm = self.spectra(key)
            t0 = time.perf_counter()
            self._roms[key] = fit_rom(tm, **dict(self.case.fit_options))
            self.timings["fit"] += time.perf_counter() - t0
        return self._roms[key]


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


_PROPELLER_LABELS = ("propeller", "regressive flap", "progressive flap", "collective flap")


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
    struct_ref = np.array([lab not in _PROPELLER_LABELS for lab in ref_labels])
    struct_c = np.array([lab not in _PROPELLER_LABELS and lab != "lost" for lab in labels])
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

    Returns
    -------
    FlutterSweep
        A failing point is reported in ``failures`` and the rest of the sweep is kept.
    """
    entry = get_method(method)
    ctx = context if context is not None else SweepContext(case)
    if ctx.case is not case:
        raise ValueError("context belongs to another case")
    speeds = np.asarray(case.rotor_speeds if rotor_speeds is None else rotor_speeds, float)
    if speeds.ndim != 1 or speeds.size < 2 or np.any(np.diff(speeds) <= 0) or np.any(speeds <= 0):
        raise ValueError(f"rotor_speeds must be >= 2 positive increasing values (rad/s), got {speeds}")
    damping_max = v.real_scalar("damping_max", damping_max, low=0.0)
    if flutter_rtol is None:
        flutter_rtol = entry.flutter_rtol
    flutter_rtol = v.real_scalar("flutter_rtol", flutter_rtol, low=0.0, low_open=True)
    t_start = time.perf_counter()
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
            log.warning("%s at %.4g rad/s failed: %s", method, om, exc)
            failures.append((float(om), f"{type(exc).__name__}: {exc}"))
            candidates.append(None)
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
    timings = {"solve": time.perf_counter() - t_start}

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
                            narrow=entry.uses_spectra and reuse_identified,
                        )
                    )
                except Exception as exc:  # noqa: BLE001 - keep the sweep, report the failure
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
            stacklevel=2,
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


def _locate_crossing(ctx, method, options, om_a, om_b, lam_a, lam_b, shape, label, rtol, onset, narrow):
    """Root of the damping ratio of the mode continuing (lam_a -> lam_b) between om_a and om_b;
    ``narrow``: first bracket with the speeds whose spectra ``ctx`` has identified."""
    cache: dict[float, complex] = {float(om_a): complex(lam_a), float(om_b): complex(lam_b)}

    def mode_at(om):
        if om in cache:
            return cache[om]
        c = solve_point(ctx, method, om, options)
        frac = (om - om_a) / (om_b - om_a)
        pred = lam_a + frac * (lam_b - lam_a)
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
    if om_a == om_b:
        root = om_a
    else:
        root = brentq(zeta, om_a, om_b, xtol=rtol * om_b, rtol=4 * np.finfo(float).eps, maxiter=60)
    lam = mode_at(root)
    return FlutterPoint(
        rotor_speed=float(root),
        airspeed=float(ctx.case.airspeed(root)),
        frequency_hz=float(_eigen.frequency_hz(lam)),
        mode=label,
        method=method,
        onset=bool(onset),
    )
