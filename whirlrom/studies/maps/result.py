"""The result of a stability map: damping over a parameter grid and the traced boundary."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ... import _validation as v
from .boundary import polygon_area, unstable_polygons

__all__ = ["GridCrossing", "StabilityMap"]

_KIND, _SCHEMA = "StabilityMap", 1


@dataclass(frozen=True)
class GridCrossing:
    """A point of the stability boundary on a grid line.

    Parameters
    ----------
    x, y : float
        Coordinates; the one of the grid line (``y`` for a row, ``x`` for a column) is the
        grid value exactly.
    along : {'x', 'y'}
        Direction of the grid line: ``'x'`` on row ``line``, ``'y'`` on column ``line``.
    line : int
        Row index ``j`` (along x) or column index ``i`` (along y).
    segment : int
        Lower node index of the grid edge holding the crossing.
    frequency_hz : float
        Frequency of the mode that crosses, Hz.
    mode : str
        Its name.
    onset : bool
        True when the map turns unstable with the increasing coordinate along the line.
    """

    x: float
    y: float
    along: str
    line: int
    segment: int
    frequency_hz: float
    mode: str
    onset: bool

    @property
    def coordinate(self) -> float:
        """The crossing's coordinate along its grid line (x on a row, y on a column)."""
        return self.x if self.along == "x" else self.y


def _frozen_str(a) -> np.ndarray:
    out = np.array(a, dtype=str)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class StabilityMap(v.FrozenPickle):
    """Least damping of the coupled system over two parameters, and its stability boundary.

    Immutable: read-only arrays, tuples and read-only mappings (also after unpickling).

    Which modes count at a point (``damping``, ``mode``): the modes of the coupled system
    whose structural states ``q, q'`` hold at least half of the participation factors (the
    structure-dominated modes of :class:`~whirlrom.coupling.CoupledSystem`) and, when the
    isolated hub model is stable (every pole of the propeller model in the left half-plane;
    for ``floquet`` its exact linearisation at the point's operating point), also every
    unstable mode whatever its structural share. The share depends on the hub model's
    realisation (a fitted ROM may hold the whirl mode of a soft pylon with flap blades mostly
    in its own states, 0.46 structural against 0.98 with the exact linearisation), while an
    unstable mode of a stable propeller is a coupled instability in every realisation; so a
    negative damping means that the coupled system is unstable, for every method alike. With
    an unstable hub model only structure-dominated modes count. Every pk root is structural.
    The rules: :mod:`whirlrom.studies.maps.critical`.

    Mode names are CoupledSystem's (whirl sense of the hub rotation on pylon structures,
    else the dominant structural DOF with ``' (aperiodic)'`` for real eigenvalues, then the hub
    model's mode namer, e.g. ``'regressive flap'``), except that a mode counted for its
    instability alone that CoupledSystem would call ``'propeller'`` is named as
    CoupledSystem names a structure-dominated mode (e.g. ``'backward whirl'``): the same
    mode then has the same name in the ROM and the exact map.

    Parameters
    ----------
    method : str
        Method that located the crossings (``'rom'``, ``'exact'``, ``'houbolt_reed'``,
        ``'pk'``, ``'floquet'``).
    case_name : str
        Name of the case mapped.
    x_name, y_name : str
        Axis parameters (see :func:`whirlrom.studies.maps.map_parameters`).
    x_units, y_units : str
        Their units.
    x : ndarray, shape (nx,)
        First-axis grid, strictly increasing.
    y : ndarray, shape (ny,)
        Second-axis grid.
    damping : ndarray, shape (ny, nx)
        Least damping ratio ``-Re lambda / |lambda|`` of the modes that count (above; an
        aperiodic divergence counts as -1); negative: the coupled system is unstable. NaN
        where a point failed.
    frequency_hz : ndarray, shape (ny, nx)
        Damped frequency ``|Im lambda| / (2 pi)`` of that critical mode, Hz.
    eigenvalue : ndarray, complex, shape (ny, nx)
        Its eigenvalue, 1/s.
    mode : ndarray of str, shape (ny, nx)
        Its name (above; ``''`` where a point failed).
    crossings : tuple of GridCrossing
        Boundary points on the grid lines, located by root finding along each line.
    boundary : tuple of ndarray, shape (n, 2)
        Polylines in ``(x, y)`` through the crossings (marching squares), the unstable side on
        their left; on a one-row or one-column grid each crossing is a polyline of one point.
    fixed : Mapping of str -> float
        Parameters held constant (including the map's rotor speed when it is not an axis).
    design_point : tuple of float
        The case's own ``(x, y)`` (NaN where the case has no such value).
    damping_method : str
        Method of the damping at the grid nodes (for ``floquet``: the bracketing method;
        the crossings are Floquet's).
    rtol : float
        Relative tolerance of the crossing coordinates.
    options : Mapping
        Method options in effect (e.g. ``{'theodorsen': True}`` for ``houbolt_reed``).
    failures : tuple of (float, float, str)
        ``(x, y, reason)`` of failed points and crossings.
    timings : Mapping of str -> float
        Seconds per stage.
    evaluations : Mapping of str -> int
        Points solved by the map's method: ``'grid'`` (nodes) and ``'crossings'`` (root
        finding, including the bracket search of ``floquet``).
    """

    method: str
    case_name: str
    x_name: str
    y_name: str
    x_units: str
    y_units: str
    x: np.ndarray
    y: np.ndarray
    damping: np.ndarray
    frequency_hz: np.ndarray
    eigenvalue: np.ndarray
    mode: np.ndarray
    crossings: tuple = ()
    boundary: tuple = ()
    fixed: dict = field(default_factory=dict)
    design_point: tuple = (math.nan, math.nan)
    damping_method: str = ""
    rtol: float = 1e-8
    options: dict = field(default_factory=dict)
    failures: tuple = ()
    timings: dict = field(default_factory=dict)
    evaluations: dict = field(default_factory=dict)

    def __post_init__(self):
        x = v.frozen_array(self.x)
        y = v.frozen_array(self.y)
        shape = (y.size, x.size)
        set_ = object.__setattr__
        set_(self, "x", x)
        set_(self, "y", y)
        for name, dtype in (("damping", float), ("frequency_hz", float), ("eigenvalue", complex)):
            a = v.frozen_array(getattr(self, name), dtype)
            if a.shape != shape:
                raise ValueError(f"{name} must have shape (len(y), len(x)) = {shape}, got {a.shape}")
            set_(self, name, a)
        mode = _frozen_str(self.mode)
        if mode.shape != shape:
            raise ValueError(f"mode must have shape {shape}, got {mode.shape}")
        set_(self, "mode", mode)
        set_(self, "crossings", tuple(self.crossings))
        set_(self, "boundary", tuple(v.frozen_array(np.reshape(b, (-1, 2))) for b in self.boundary))
        from ...io import FrozenDict

        set_(self, "fixed", FrozenDict(self.fixed))
        set_(self, "design_point", tuple(float(c) for c in self.design_point))
        set_(self, "failures", tuple((float(a), float(b), str(c)) for a, b, c in self.failures))
        set_(self, "timings", FrozenDict(self.timings))
        set_(self, "options", FrozenDict(self.options))
        set_(self, "evaluations", FrozenDict({k: int(n) for k, n in self.evaluations.items()}))
        set_(self, "damping_method", self.damping_method or self.method)

    # ---- derived -------------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        """``(len(y), len(x))``."""
        return self.damping.shape

    @property
    def is_line(self) -> bool:
        """True for a one-row or one-column grid (a line study)."""
        return 1 in self.shape

    @property
    def stable(self) -> np.ndarray:
        """Boolean ``(ny, nx)``: damping >= 0 (False where a point failed), read-only."""
        with np.errstate(invalid="ignore"):
            return v.frozen_array(np.isfinite(self.damping) & (self.damping >= 0.0), bool, copy=False)

    def crossings_along(self, along: str, line: int) -> np.ndarray:
        """Coordinates of the crossings on one grid line, ascending.

        Parameters
        ----------
        along : {'x', 'y'}
            ``'x'``: row ``line`` (returns x values); ``'y'``: column ``line`` (y values).
        line : int
            Row or column index.
        """
        v.choice("along", along, ("x", "y"))
        return v.frozen_array(np.sort([c.coordinate for c in self.crossings
                                       if c.along == along and c.line == line]), copy=False)

    def _edge_crossings(self):
        ny, nx = self.shape
        hx = np.full((ny, max(nx - 1, 0)), np.nan)
        vy = np.full((max(ny - 1, 0), nx), np.nan)
        for c in self.crossings:
            if c.along == "x":
                hx[c.line, c.segment] = c.x
            else:
                vy[c.segment, c.line] = c.y
        return hx, vy

    def unstable_polygons(self, cells: bool = False) -> list:
        """The unstable region as polygons ``(k, 2)`` in ``(x, y)``, bounded by the crossings
        (see :func:`whirlrom.studies.maps.boundary.unstable_polygons`).

        Parameters
        ----------
        cells : bool
            Return ``(i, j, polygon)`` with the grid cell ``(i, j)`` (lower-left node).
        """
        hx, vy = self._edge_crossings()
        return unstable_polygons(self.x, self.y, self.damping, hx, vy, cells=cells)

    @property
    def unstable_area(self) -> float:
        """Area of the unstable region, in ``x_units * y_units``; for a line study the
        unstable length along the line (between the crossings)."""
        if self.is_line:
            return self._unstable_length()
        return float(sum(polygon_area(p) for p in self.unstable_polygons()))

    @property
    def unstable_fraction(self) -> float:
        """:attr:`unstable_area` over the area (length) of the cells that were solved."""
        d = self.damping
        if self.is_line:
            t = self.x if self.shape[0] == 1 else self.y
            dd = d.ravel()
            ok = np.isfinite(dd[:-1]) & np.isfinite(dd[1:])
            total = float(np.sum(np.diff(t)[ok]))
        else:
            fin = np.isfinite(d)
            ok = fin[:-1, :-1] & fin[1:, :-1] & fin[:-1, 1:] & fin[1:, 1:]
            total = float(np.sum(np.outer(np.diff(self.y), np.diff(self.x))[ok]))
        return self.unstable_area / total if total > 0 else math.nan

    def _unstable_length(self) -> float:
        row = self.shape[0] == 1
        t = self.x if row else self.y
        d = self.damping.ravel()
        hx, vy = self._edge_crossings()
        cr = hx.ravel() if row else vy.ravel()
        total = 0.0
        for k in range(t.size - 1):
            if not (np.isfinite(d[k]) and np.isfinite(d[k + 1])):
                continue
            ua, ub = d[k] < 0, d[k + 1] < 0
            if ua and ub:
                total += t[k + 1] - t[k]
            elif ua != ub:
                c = cr[k] if np.isfinite(cr[k]) else t[k] + d[k] / (d[k] - d[k + 1]) * (t[k + 1] - t[k])
                total += (c - t[k]) if ua else (t[k + 1] - c)
        return float(total)

    def summary(self) -> str:
        """A few lines for the console: method, grid, unstable share, failures."""
        lines = [
            f"stability map of {self.case_name or 'case'} by {self.method} "
            f"(damping: {self.damping_method}), {self.shape[1]} x {self.shape[0]} points "
            f"({self.x_name} [{self.x_units}] x {self.y_name} [{self.y_units}])",
            f"  crossings: {len(self.crossings)}, boundary curves: {len(self.boundary)}, "
            f"unstable fraction: {self.unstable_fraction:.4f}",
        ]
        if self.failures:
            lines.append(f"  {len(self.failures)} failure(s), first: {self.failures[0]}")
        return "\n".join(lines)

    # ---- files ---------------------------------------------------------------------------
    def save(self, path) -> None:
        """Write to an HDF5 file atomically (kind ``StabilityMap``, schema 1).

        Parameters
        ----------
        path : str or os.PathLike
            Destination; an existing file is replaced only if writing succeeds.
        """
        from ... import io as wio

        ny, nx = self.shape
        cr = self.crossings
        with wio.write_file(path, _KIND, _SCHEMA) as f:
            wio.write_array(f, "x", self.x, units=self.x_units)
            wio.write_array(f, "y", self.y, units=self.y_units)
            wio.write_array(f, "damping", self.damping, units="1")
            wio.write_array(f, "frequency_hz", self.frequency_hz, units="Hz")
            wio.write_array(f, "eigenvalue", self.eigenvalue, units="1/s")
            wio.write_strings(f, "mode", [str(s) for s in self.mode.ravel()])
            wio.write_array(f, "crossing_xy", np.array([[c.x, c.y] for c in cr]).reshape(-1, 2),
                            units=np.array([self.x_units, self.y_units]))
            wio.write_array(f, "crossing_index", np.array([[c.line, c.segment, int(c.onset)] for c in cr],
                                                          np.int64).reshape(-1, 3), units="1")
            wio.write_array(f, "crossing_frequency_hz", np.array([c.frequency_hz for c in cr], float),
                            units="Hz")
            wio.write_strings(f, "crossing_along", [c.along for c in cr])
            wio.write_strings(f, "crossing_mode", [c.mode for c in cr])
            pts = (np.concatenate([np.reshape(b, (-1, 2)) for b in self.boundary]) if self.boundary
                   else np.zeros((0, 2)))
            wio.write_array(f, "boundary_xy", pts, units=np.array([self.x_units, self.y_units]))
            wio.write_array(f, "boundary_length", np.array([len(b) for b in self.boundary], np.int64),
                            units="1")
            for name in ("method", "case_name", "x_name", "y_name", "damping_method"):
                wio.write_json_attr(f, name, getattr(self, name))
            wio.write_json_attr(f, "fixed", dict(self.fixed))
            wio.write_json_attr(f, "design_point", list(self.design_point))
            wio.write_json_attr(f, "rtol", self.rtol)
            wio.write_json_attr(f, "options", dict(self.options))
            wio.write_json_attr(f, "failures", [list(x) for x in self.failures])
            wio.write_json_attr(f, "timings", dict(self.timings))
            wio.write_json_attr(f, "evaluations", dict(self.evaluations))
            wio.write_json_attr(f, "grid_shape", [ny, nx])

    @classmethod
    def load(cls, path) -> StabilityMap:
        """Read a file written by :meth:`save`.

        Parameters
        ----------
        path : str or os.PathLike
            HDF5 file of kind ``StabilityMap``, schema 1.

        Raises
        ------
        whirlrom.io.WhirlromFileError
            Missing, malformed or inconsistent content (subclasses name the problem).
        """
        from ... import io as wio

        with wio.open_file(path, _KIND, _SCHEMA) as f:
            x = wio.read_array(f, "x", ndim=1, complex_=False)
            y = wio.read_array(f, "y", ndim=1, complex_=False)
            xu, yu = wio.read_units(f, "x"), wio.read_units(f, "y")
            shape = (y.size, x.size)
            damping = wio.read_array(f, "damping", shape=shape, units="1", complex_=False)
            freq = wio.read_array(f, "frequency_hz", shape=shape, units="Hz", complex_=False)
            lam = wio.read_array(f, "eigenvalue", shape=shape, units="1/s", complex_=True)
            mode = np.array(wio.read_strings(f, "mode", length=x.size * y.size), dtype=str).reshape(shape)
            cxy = wio.read_array(f, "crossing_xy", ndim=2, complex_=False)
            k = cxy.shape[0]
            if cxy.shape[1] != 2:
                raise wio.ShapeMismatchError(f.filename, f"crossing_xy must be (k, 2), got {cxy.shape}")
            cidx = wio.read_array(f, "crossing_index", shape=(k, 3), units="1", complex_=False)
            cf = wio.read_array(f, "crossing_frequency_hz", shape=(k,), units="Hz", complex_=False)
            calong = wio.read_strings(f, "crossing_along", length=k)
            cmode = wio.read_strings(f, "crossing_mode", length=k)
            bxy = wio.read_array(f, "boundary_xy", ndim=2, complex_=False)
            blen = wio.read_array(f, "boundary_length", ndim=1, units="1", complex_=False)
            if bxy.shape[1:] != (2,) or int(np.sum(blen)) != bxy.shape[0] or np.any(blen < 1):
                raise wio.ShapeMismatchError(
                    f.filename, f"boundary_length {blen.tolist()} does not split boundary_xy {bxy.shape}")
            if list(wio.read_json_attr(f, "grid_shape")) != list(shape):
                raise wio.ShapeMismatchError(f.filename, "grid_shape does not match the x and y grids")
            bad_along = [a for a in calong if a not in ("x", "y")]
            if bad_along:
                raise wio.InvalidContentError(
                    f.filename, f"crossing_along must be 'x' or 'y', got {bad_along[0]!r}")
            crossings = tuple(
                GridCrossing(float(p[0]), float(p[1]), a, int(i[0]), int(i[1]), float(fr), m, bool(i[2]))
                for p, i, fr, a, m in zip(cxy, cidx, cf, calong, cmode, strict=True)
            )
            splits = np.cumsum(blen)[:-1]
            boundary = tuple(np.split(bxy, splits)) if blen.size else ()
            attrs = {name: wio.read_json_attr(f, name)
                     for name in ("method", "case_name", "x_name", "y_name", "damping_method")}
            try:
                return cls(
                    x_units=str(xu), y_units=str(yu), x=x, y=y, damping=damping, frequency_hz=freq,
                    eigenvalue=lam, mode=mode, crossings=crossings, boundary=boundary,
                    fixed=dict(wio.read_json_attr(f, "fixed")),
                    design_point=tuple(wio.read_json_attr(f, "design_point")),
                    rtol=float(wio.read_json_attr(f, "rtol")),
                    options=dict(wio.read_json_attr(f, "options")),
                    failures=tuple(tuple(x) for x in wio.read_json_attr(f, "failures")),
                    timings=dict(wio.read_json_attr(f, "timings")),
                    evaluations=dict(wio.read_json_attr(f, "evaluations")),
                    **attrs,
                )
            except (TypeError, ValueError) as exc:
                raise wio.InvalidContentError(f.filename, f"not a valid stability map: {exc}") from exc
