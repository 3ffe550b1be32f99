"""Stability of the coupled system at map points: the least damped mode that counts.

For the state-space methods (``rom``, ``exact``, ``houbolt_reed``) one hub model serves every
point of an operating point; only the structure changes. The coupled state matrices of all
those points are assembled with batched array operations (the same algebra as
:class:`whirlrom.coupling.CoupledSystem`) and their eigenvalues come from one batched LAPACK
call; eigenvectors are found only for the candidates of the critical mode (see
:mod:`whirlrom.studies.maps.batched`). Which modes count and their names:
:mod:`whirlrom.studies.maps.critical`.

The per-point methods (``pk``, ``floquet``) return :class:`~whirlrom.modes.Modes`, which
become the same result in one place, :func:`~whirlrom.studies.maps.critical.critical_of_modes`.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ... import _interrupts
from .batched import coupled_blocks, critical_modes
from .critical import MIN_PARTICIPATION, critical_of_modes
from .parameters import OPERATING, check_parameters, on_sweep_line, operating_point_at, structure_at

__all__ = [
    "MapSpec",
    "PointValues",
    "MapEvaluator",
    "critical_of_modes",
    "theodorsen_default",
    "METHODS",
    "BATCHED_METHODS",
    "MIN_PARTICIPATION",
]

log = logging.getLogger(__name__)

#: Methods of :func:`whirlrom.stability_map`.
METHODS = ("rom", "exact", "houbolt_reed", "pk", "floquet")
#: Methods whose points at one operating point are solved in one batched eigenvalue call.
BATCHED_METHODS = ("rom", "exact", "houbolt_reed")
# points per batched eigenvalue call (bounds the memory of the stacked state matrices)
_CHUNK = 2048


@dataclass(frozen=True)
class MapSpec:
    """What a map evaluates, as a plain picklable value (tasks carry it to workers).

    Parameters
    ----------
    case : WhirlCase
        The case.
    method : str
        One of :data:`METHODS`.
    x_name, y_name : str
        Axis parameter names.
    fixed : tuple of (str, float)
        Parameters held at a value (fixed structural parameters, ``rotor_speed``, ...).
    nominal_rotor_speed : float or None
        Rotor speed (rad/s) of points without a ``rotor_speed`` parameter.
    options : tuple of (str, object)
        Method options as sorted pairs (``theodorsen`` for ``houbolt_reed``, ``pk_solve`` or
        ``floquet_analysis`` keywords for ``pk`` and ``floquet``).
    """

    case: object
    method: str
    x_name: str
    y_name: str
    fixed: tuple = ()
    nominal_rotor_speed: float | None = None
    options: tuple = ()

    def values_at(self, x: float, y: float) -> dict[str, float]:
        """All parameter values of the point ``(x, y)``.

        Parameters
        ----------
        x, y : float
            Axis values, in the units of the axis parameters.
        """
        out = dict(self.fixed)
        out[self.x_name] = float(x)
        out[self.y_name] = float(y)
        return out


@dataclass
class PointValues:
    """Critical mode at a set of points (NaN and an error message where a point failed).

    Parameters
    ----------
    damping : ndarray, shape (P,)
        Least damping ratio of the structure-dominated modes (negative: unstable).
    frequency_hz : ndarray, shape (P,)
        Damped frequency of that mode, Hz.
    eigenvalue : ndarray, complex, shape (P,)
        Its eigenvalue, 1/s.
    mode : list of str
        Its name ('' where the point failed).
    error : list of (str or None)
        Why a point failed.
    """

    damping: np.ndarray
    frequency_hz: np.ndarray
    eigenvalue: np.ndarray
    mode: list
    error: list

    @classmethod
    def empty(cls, n: int) -> PointValues:
        """``n`` failed points (NaN, no mode), to be filled.

        Parameters
        ----------
        n : int
            Number of points.
        """
        return cls(np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan + 0j), [""] * n, [None] * n)

    def set(self, k: int, damping: float, eigenvalue: complex, mode: str) -> None:
        """Record the critical mode of point ``k``.

        Parameters
        ----------
        k : int
            Point index.
        damping : float
            Its damping ratio.
        eigenvalue : complex
            Its eigenvalue, 1/s (the frequency follows).
        mode : str
            Its name.
        """
        self.damping[k] = damping
        self.eigenvalue[k] = eigenvalue
        self.frequency_hz[k] = abs(eigenvalue.imag) / (2.0 * math.pi)
        self.mode[k] = mode
        self.error[k] = None

    def fail(self, k: int, message: str) -> None:
        """Mark point ``k`` as failed.

        Parameters
        ----------
        k : int
            Point index.
        message : str
            Why it failed.
        """
        self.damping[k] = self.frequency_hz[k] = np.nan
        self.eigenvalue[k] = np.nan + 0j
        self.mode[k] = ""
        self.error[k] = message


# ------------------------------------------------------------------------------------------
# the evaluator of one map (per process)
# ------------------------------------------------------------------------------------------
@dataclass
class _Matrices:
    M: np.ndarray
    D0: np.ndarray
    G1: np.ndarray
    K: np.ndarray
    Phi: np.ndarray


def _matrices_of(structure) -> _Matrices:
    """Matrices of ``structure`` with ``D(Omega) = D0 + Omega G1`` and the hysteretic damping's
    viscous equivalent in ``D0`` (what :class:`~whirlrom.coupling.CoupledSystem` uses)."""
    from ...structure import equivalent_viscous_damping

    M = np.asarray(structure.M, float)
    K = np.asarray(structure.K, float)
    D0 = np.asarray(structure.D(0.0), float)
    G1 = np.asarray(structure.D(1.0), float) - D0
    g = float(getattr(structure, "structural_damping", 0.0))
    if g > 0:
        D0 = D0 + equivalent_viscous_damping(M, K, g)
    return _Matrices(M, D0, G1, K, np.asarray(structure.Phi, float))


def _op_key(op) -> tuple[float, float, float]:
    return (float(op.airspeed), float(op.rotor_speed), float(op.density))


@dataclass
class MapEvaluator:
    """Solves map points of one :class:`MapSpec`, with per-process caches of hub models,
    spectra and structure matrices.

    Parameters
    ----------
    spec : MapSpec
        What to evaluate.
    context : SweepContext, optional
        Shared propeller model and per-rotor-speed spectra/ROMs (the caller's, so that maps
        and sweeps of one case identify each point once); a new one when omitted.
    """

    spec: MapSpec
    context: object = None
    _aero: dict = field(default_factory=dict, repr=False, init=False)
    _mats: dict = field(default_factory=dict, repr=False, init=False)
    _coupled: dict = field(default_factory=dict, repr=False, init=False)

    def __post_init__(self):
        from ..sweep import SweepContext

        if self.context is None:
            self.context = SweepContext(self.spec.case)
        names = [self.spec.x_name, self.spec.y_name] + [k for k, _ in self.spec.fixed]
        self.parameters = check_parameters(self.spec.case, names)
        self.structural_names = tuple(k for k in names if self.parameters[k].kind != OPERATING)
        self.options = dict(self.spec.options)
        self.timings: dict[str, float] = {}
        self.evaluations = 0  # points solved (for cost reports)

    # ---- models ----------------------------------------------------------------------
    def operating_point(self, values: Mapping[str, float]):
        """The operating point of a map point.

        Parameters
        ----------
        values : Mapping of str -> float
            The point's parameter values by name.
        """
        return operating_point_at(self.spec.case, values, self.spec.nominal_rotor_speed)

    def structure(self, values: Mapping[str, float]):
        """The structure of a map point; with the blades' rigid-body inertia for
        ``houbolt_reed`` (the derivatives carry no blade inertia).

        Parameters
        ----------
        values : Mapping of str -> float
            The point's parameter values by name.
        """
        case = self.spec.case
        st = structure_at(case, {k: values[k] for k in self.structural_names})
        if self.spec.method == "houbolt_reed" and case.propeller.has_mass:
            from ...structure.rigid_rotor import with_rigid_rotor

            st = with_rigid_rotor(st, case.propeller)
        return st

    def _struct_key(self, values: Mapping[str, float]) -> tuple:
        return tuple(float(values[k]) for k in self.structural_names)

    def matrices(self, values: Mapping[str, float]) -> _Matrices:
        """Structure matrices of a map point (cached by its structural parameter values).

        Parameters
        ----------
        values : Mapping of str -> float
            The point's parameter values by name.
        """
        key = self._struct_key(values)
        if key not in self._mats:
            self._mats[key] = _matrices_of(self.structure(values))
        return self._mats[key]

    def prime_grid(self, xs: np.ndarray, ys: np.ndarray) -> None:
        """Fill the structure cache for the grid ``xs`` x ``ys`` from its edges when both axes
        are pylon parameters whose matrices are additively separable (each entry depends on
        one of them): ``len(xs) + len(ys)`` structures instead of ``len(xs) len(ys)``. The
        separation is verified against direct evaluation at two interior points.

        Parameters
        ----------
        xs, ys : ndarray
            The map's grids.
        """
        from ...structure import Pylon2DOF

        sp = self.spec
        if (not isinstance(sp.case.structure, Pylon2DOF) or len(xs) < 2 or len(ys) < 2
                or not {sp.x_name, sp.y_name} <= set(self.structural_names)):
            return
        names = ("M", "D0", "G1", "K", "Phi")
        try:
            ex = [self.matrices(sp.values_at(x, ys[0])) for x in xs]
            ey = [self.matrices(sp.values_at(xs[0], y)) for y in ys]
            probes = [(len(xs) - 1, len(ys) - 1), (len(xs) // 2, len(ys) // 2)]
            direct = [_matrices_of(self.structure(sp.values_at(xs[i], ys[j]))) for i, j in probes]
        except (TypeError, ValueError):
            return  # invalid structures on the edges: the per-point path reports them
        stacked = {}
        for a in names:
            gx = np.stack([getattr(m, a) for m in ex])  # (nx, ...)
            gy = np.stack([getattr(m, a) for m in ey])  # (ny, ...)
            grid = gx[None] + (gy - gy[0])[:, None]  # (ny, nx, ...)
            for (i, j), d in zip(probes, direct, strict=True):
                ref = getattr(d, a)
                if np.max(np.abs(grid[j, i] - ref), initial=0.0) > 1e-13 * max(np.max(np.abs(ref)), 1e-300):
                    return
            stacked[a] = grid
        for j, y in enumerate(ys):
            for i, x in enumerate(xs):
                key = self._struct_key(sp.values_at(x, y))
                self._mats.setdefault(key, _Matrices(*(stacked[a][j, i] for a in names)))

    def aero(self, op):
        """The method's propeller representation at ``op`` (cached): a HubStateSpace for the
        state-space methods, the identified TransferMatrix for ``pk``; for ``floquet`` whether
        the isolated propeller is stable (its exact linearisation's poles).

        Parameters
        ----------
        op : OperatingPoint
            The operating point.
        """
        key = _op_key(op)
        if key in self._aero:
            return self._aero[key]
        import time

        t0 = time.perf_counter()
        case, ctx, method = self.spec.case, self.context, self.spec.method
        from ...coupling import resolve_hub_model

        if method == "exact":
            out = resolve_hub_model(ctx.model.linearize(op))
        elif method == "houbolt_reed":
            from ...identification import houbolt_reed

            theo = self.options.get("theodorsen", theodorsen_default(case))
            out = resolve_hub_model(houbolt_reed(case.propeller, op, theodorsen=theo))
        elif method in ("rom", "pk"):
            if on_sweep_line(case, op):
                tm = ctx.spectra(op.rotor_speed)
                rom = ctx.rom(op.rotor_speed) if method == "rom" else None
            else:
                tm, rom = self._identify(op, fit=method == "rom")
            out = resolve_hub_model(rom) if method == "rom" else tm
        else:  # floquet: the periodic model is built per structure; here only whether the
            # isolated propeller is stable (the rule of counting unstable modes needs it)
            out = ctx.model.linearize(op).is_stable
        self.timings["models"] = self.timings.get("models", 0.0) + time.perf_counter() - t0
        self._aero[key] = out
        return out

    def _identify(self, op, *, fit: bool):
        """Spectra (and ROM) at an operating point off the case's sweep line."""
        from ...identification import Pulse, identify
        from ...rational import fit_rom

        case = self.spec.case
        exc = case.excitation if case.excitation is not None else Pulse(f_max_hz=case.band_hz)
        tm = identify(self.context.model, op, excitation=exc, dofs=case.dofs_to_identify, omega=case.omega)
        return tm, (fit_rom(tm, **dict(case.fit_options)) if fit else None)

    # ---- evaluation ------------------------------------------------------------------
    def evaluate(self, xy) -> PointValues:
        """Critical mode at the points ``xy[P, 2]`` (axis values); failures are recorded, not
        raised.

        Parameters
        ----------
        xy : array_like, shape (P, 2)
            ``(x, y)`` of each point, in the axis parameters' units.
        """
        xy = np.asarray(xy, float).reshape(-1, 2)
        self.evaluations += len(xy)
        out = PointValues.empty(len(xy))
        values = [self.spec.values_at(x, y) for x, y in xy]
        op_names = [k for k in values[0] if self.parameters[k].kind == OPERATING] if values else []
        ops: dict[tuple, object] = {}
        groups: dict[tuple, list[int]] = {}
        for k, val in enumerate(values):
            key = tuple(val[name] for name in op_names)
            if key not in ops:
                try:
                    ops[key] = self.operating_point(val)
                except (TypeError, ValueError) as exc:
                    ops[key] = exc
            if isinstance(ops[key], Exception):
                out.fail(k, f"{type(ops[key]).__name__}: {ops[key]}")
                continue
            groups.setdefault(key, []).append(k)
        for key, idx in groups.items():
            op = ops[key]
            try:
                aero = self.aero(op)
            except Exception as exc:  # noqa: BLE001 - a failing operating point must not lose the map
                _interrupts.raise_if_interrupted()  # a SIGINT that compiled code turned into an error
                for k in idx:
                    out.fail(k, f"{type(exc).__name__}: {exc}")
                continue
            if self.spec.method in BATCHED_METHODS:
                for c in range(0, len(idx), _CHUNK):
                    part = idx[c : c + _CHUNK]
                    self._batched(aero, op, [values[k] for k in part], part, out)
            else:
                for k in idx:
                    try:
                        out.set(k, *self._single(aero, op, values[k]))
                    except Exception as exc:  # noqa: BLE001 - reported per point
                        _interrupts.raise_if_interrupted()
                        out.fail(k, f"{type(exc).__name__}: {exc}")
        return out

    def _batched(self, hub, op, values, idx, out: PointValues) -> None:
        import time

        mats, good = [], []
        for k, val in zip(idx, values, strict=True):
            try:
                mats.append(self.matrices(val))
                good.append(k)
            except (TypeError, ValueError) as exc:
                out.fail(k, f"{type(exc).__name__}: {exc}")
        if not good:
            return
        t0 = time.perf_counter()
        om = op.rotor_speed
        M = np.stack([m.M for m in mats])
        D = np.stack([m.D0 for m in mats]) + om * np.stack([m.G1 for m in mats])
        K = np.stack([m.K for m in mats])
        Phi = np.stack([m.Phi for m in mats])
        blocks = coupled_blocks(hub, M, D, K, Phi)
        st = self.spec.case.structure
        damping, lam, labels, errors = critical_modes(
            blocks, tuple(st.dofs), Phi, whirl_labels=bool(getattr(st, "whirl_labels", False)))
        good = np.asarray(good, int)
        ok = np.array([e is None for e in errors], bool)
        out.damping[good[ok]] = damping[ok]
        out.eigenvalue[good[ok]] = lam[ok]
        out.frequency_hz[good[ok]] = np.abs(lam[ok].imag) / (2.0 * math.pi)
        for j, k in enumerate(good):
            if ok[j]:
                out.mode[k], out.error[k] = labels[j], None
            else:
                out.fail(int(k), errors[j])
        self.timings["eigen"] = self.timings.get("eigen", 0.0) + time.perf_counter() - t0

    def _single(self, aero, op, values) -> tuple[float, complex, str]:
        """One point of a per-point method (``pk``, ``floquet``)."""
        st = self.structure(values)
        if self.spec.method == "pk":
            from ...solvers import pk_solve

            # every pk root is a structural mode (share 1): the propeller's stability is moot
            return critical_of_modes(pk_solve(st, aero, op, **self.options), st)
        from ...solvers.floquet import floquet_analysis

        key = self._struct_key(values)
        if key not in self._coupled:  # one symbolic build per structure (lines along the op)
            if len(self._coupled) > 64:
                self._coupled.clear()
            self._coupled[key] = _coupled_model(st, self.context.model)
        return critical_of_modes(floquet_analysis(self._coupled[key], op, **self.options), st,
                                 hub_stable=bool(aero))


def theodorsen_default(case) -> bool:
    """Whether Houbolt-Reed derivatives of ``case`` carry the Theodorsen correction by default:
    with unsteady strip aerodynamics (``case.aero.unsteady``, e.g. Wagner), as
    :func:`whirlrom.flutter_sweep` does.

    Parameters
    ----------
    case : WhirlCase
        The case.
    """
    return bool(case.aero.unsteady)


def _coupled_model(structure, propeller_model):
    """The structure coupled with the nonlinear propeller model (the periodic system)."""
    from ...coupling.nonlinear import CoupledPropellerModel

    return CoupledPropellerModel(structure, propeller_model)
