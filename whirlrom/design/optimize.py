"""Stability-margin optimisation of structural parameters on the ROM-coupled model.

Problem (``docs/design.md#margin-optimisation``): find design variables ``x`` (structural
parameters, bounded, optionally tied) that minimise an objective subject to

    zeta_k(x, Omega) >= zeta_req(Omega)   for every coupled mode k and rotor speed
    Omega in [min_speed, speed_margin * max_operating_speed] on the constant-advance line,

with ``zeta_req = min_damping_ratio`` (0: no flutter, no divergence) and, optionally, a
damping floor ``g / 2`` up to ``floor_max_speed`` (``V_D``). Each condition is written as
``c = -Re lambda - zeta_req |lambda| >= 0`` (the same set; smooth through an aperiodic
divergence, where ``zeta`` jumps from +1 to -1), scaled by a fixed rate. The semi-infinite
speed condition is imposed on a speed grid, one constraint per speed and per least-margin mode
(or aggregated by Kreisselmeier-Steinhauser), with analytic gradients from
:mod:`whirlrom.design.sensitivity`; after each solve the margin is searched on a fine grid and
its minimiser (the located critical speeds) is added to the grid when it is violated, and the
problem is solved again (an exchange method). The solver is IPOPT through CasADi, the
constraints entering as a :class:`casadi.Callback` with its Jacobian.

The optimum is verified independently by a dense :func:`whirlrom.flutter_sweep` of the exact
linearisation with the optimum structure.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from .. import _validation as v
from .._eigen import damping_ratio
from .._threads import blas_confined
from ..coupling.coupled_system import CoupledSystem
from .hub_family import HubFamily, hub_family
from .parameters import StructuralParameter, design_parameters, parameter
from .sensitivity import state_matrix_derivative, static_stiffness

__all__ = [
    "ActiveConstraint",
    "DesignVariable",
    "MarginOptimum",
    "MarginProblem",
    "Verification",
    "design_variables",
    "optimize_margins",
    "verify_design",
]

logger = logging.getLogger(__name__)

# A constraint counts as active when its margin (damping-ratio units) is below this or its
# multiplier is positive: 1e-6 is far below the ROM's damping accuracy (~1e-5) and far above
# IPOPT's converged feasibility (~1e-10 with the tolerances set here).
_ACTIVE_TOL = 1e-6
# largest violation (scaled margin, damping-ratio-like units) accepted at a converged optimum
# and below which no exchange step is taken: a tenth of the ROM's damping accuracy (~1e-5)
_FEASIBLE_TOL = 1e-6


@dataclass(frozen=True)
class DesignVariable:
    """A bounded design variable that sets one or more structural parameters (tied).

    Parameters
    ----------
    name : str
        Name of the variable (its first parameter).
    lower, upper : float
        Bounds, in the parameter's units (``lower < upper``).
    initial : float
        Starting value (within the bounds).
    parameters : tuple of str
        Structural parameters set to the variable's value (more than one: tied, e.g. the
        pitch and yaw stiffness of an isotropic pylon).
    units : str
        Units of the value.
    log_scale : bool
        The optimiser works on ``log(value)`` (positive bounds whose ratio exceeds 10: a
        stiffness or an inertia spanning decades), so that its steps are relative.
    """

    name: str
    lower: float
    upper: float
    initial: float
    parameters: tuple[str, ...]
    units: str = ""
    log_scale: bool = False

    def scaled(self, x: float) -> float:
        """The optimiser's variable in [0, 1]: ``(x - lower) / (upper - lower)``, or
        ``log(x / lower) / log(upper / lower)`` with :attr:`log_scale`.

        Parameters
        ----------
        x : float
            Value in the variable's units.
        """
        if self.log_scale:
            return math.log(x / self.lower) / math.log(self.upper / self.lower)
        return (x - self.lower) / (self.upper - self.lower)

    def unscaled(self, s: float) -> float:
        """Value of the scaled variable ``s`` (inverse of :meth:`scaled`).

        Parameters
        ----------
        s : float
            Scaled value (0 at ``lower``, 1 at ``upper``).
        """
        if self.log_scale:
            return self.lower * (self.upper / self.lower) ** s
        return self.lower + s * (self.upper - self.lower)

    def slope(self, s: float) -> float:
        """``d value / d s`` at the scaled value ``s``.

        Parameters
        ----------
        s : float
            Scaled value.
        """
        if self.log_scale:
            return self.unscaled(s) * math.log(self.upper / self.lower)
        return self.upper - self.lower


def _bounds_of(name, spec, p: StructuralParameter, default: float):
    if isinstance(spec, Mapping):
        unknown = set(spec) - {"lower", "upper", "initial"}
        if unknown:
            raise ValueError(
                f"variables[{name!r}]: unknown keys {sorted(unknown)}; valid keys are "
                "['initial', 'lower', 'upper'] (or 'tied_to' alone)"
            )
        if "lower" not in spec or "upper" not in spec:
            raise ValueError(f"variables[{name!r}] needs 'lower' and 'upper', got {dict(spec)}")
        lo, hi, x0 = spec["lower"], spec["upper"], spec.get("initial")
    else:
        try:
            items = tuple(spec)
        except TypeError:
            raise TypeError(
                f"variables[{name!r}] must be (lower, upper), (lower, upper, initial), a mapping "
                f"or the name of the variable it is tied to; got {spec!r}"
            ) from None
        if len(items) not in (2, 3):
            raise ValueError(
                f"variables[{name!r}] must be (lower, upper) or (lower, upper, initial), got {spec!r}"
            )
        lo, hi = items[:2]
        x0 = items[2] if len(items) == 3 else None
    lo = p.check(lo, f"variables[{name!r}] lower bound")
    hi = p.check(hi, f"variables[{name!r}] upper bound")
    if not hi > lo:
        raise ValueError(f"variables[{name!r}]: empty bounds, lower {lo!r} must be < upper {hi!r} {p.units}")
    if x0 is None:
        x0 = min(max(default, lo), hi) if math.isfinite(default) else 0.5 * (lo + hi)
    x0 = v.real_scalar(f"variables[{name!r}] initial", x0, low=lo, high=hi)
    return lo, hi, x0


def design_variables(structure, variables: Mapping, propeller=None) -> tuple[DesignVariable, ...]:
    """Check and resolve a ``variables`` specification (see :func:`optimize_margins`).

    Parameters
    ----------
    structure : Pylon2DOF or ModalStructure
        The structure whose parameters are varied.
    variables : mapping
        ``{name: (lower, upper)}``, ``{name: (lower, upper, initial)}``,
        ``{name: {"lower": ..., "upper": ..., "initial": ...}}``, or ``{name: "other"}`` /
        ``{name: {"tied_to": "other"}}`` to tie ``name`` to the variable ``other``.
    propeller : Propeller, optional
        The case's propeller (frequencies refer to the inertia with the blades' share).

    Returns
    -------
    tuple of DesignVariable

    Raises
    ------
    ValueError
        Empty specification, unknown names (listing the valid ones), empty bounds, a tie to
        an unknown or a tied variable, two parameters that set the same stiffness, or an
        uncoupled frequency varied together with the inertia of its coordinate.
    """
    if not isinstance(variables, Mapping):
        raise TypeError(
            f"variables must be a mapping of parameter names to bounds, got {type(variables).__name__}"
        )
    if not variables:
        raise ValueError(
            "variables must name at least one design parameter with its bounds, e.g. "
            "{'stiffness_pitch': (1e4, 1e5)}; valid names: "
            f"{sorted(design_parameters(structure))}"
        )
    ties, free = {}, {}
    for name, spec in variables.items():
        parameter(structure, name)
        if isinstance(spec, Mapping) and "tied_to" in spec:
            if set(spec) != {"tied_to"}:
                raise ValueError(f"variables[{name!r}]: 'tied_to' takes no other keys, got {sorted(spec)}")
            spec = spec["tied_to"]
        if isinstance(spec, str):
            ties[name] = spec
        else:
            free[name] = spec
    out = []
    for name, spec in free.items():
        p = parameter(structure, name)
        lo, hi, x0 = _bounds_of(name, spec, p, _safe_value(p, structure, propeller))
        tied = tuple(t for t, target in ties.items() if target == name)
        for t in tied:
            if parameter(structure, t).units != p.units:
                raise ValueError(
                    f"variables[{t!r}] is tied to {name!r} but their units differ "
                    f"({parameter(structure, t).units} and {p.units})"
                )
        out.append(
            DesignVariable(
                name=name,
                lower=lo,
                upper=hi,
                initial=x0,
                parameters=(name, *tied),
                units=p.units,
                log_scale=bool(lo > 0 and hi / lo > 10.0),
            )
        )
    for t, target in ties.items():
        if target not in free:
            raise ValueError(
                f"variables[{t!r}] is tied to {target!r}, which is not a free design variable "
                f"(free: {sorted(free)})"
            )
    _check_conflicts(structure, [p for dv in out for p in dv.parameters])
    return tuple(out)


def _safe_value(p, structure, propeller) -> float:
    try:
        return p.value(structure, propeller)
    except ValueError:
        return math.nan


def _check_conflicts(structure, names):
    stiff: dict[str, str] = {}
    inertia_dofs = set()
    freq_dofs = {}
    for name in names:
        p = parameter(structure, name)
        if p.kind in ("stiffness", "frequency"):
            for d in p.dofs:
                if d in stiff:
                    raise ValueError(
                        f"{stiff[d]!r} and {name!r} both set the stiffness of {d!r}; vary only one"
                    )
                stiff[d] = name
        if p.kind == "frequency":
            freq_dofs.update(dict.fromkeys(p.dofs, name))
        if p.kind == "inertia":
            inertia_dofs.update(p.dofs)
    both = sorted(inertia_dofs & set(freq_dofs))
    if both:
        raise ValueError(
            f"the uncoupled frequency {freq_dofs[both[0]]!r} and the inertia of {both[0]!r} are both "
            "varied: vary the stiffness instead of the frequency"
        )


def _ordered(structure, dvs):
    """(parameter, variable index) pairs, frequencies last (they use the point's inertia)."""
    pairs = [(parameter(structure, n), j) for j, dv in enumerate(dvs) for n in dv.parameters]
    return sorted(pairs, key=lambda pj: pj[0].kind == "frequency")


def _adjugate(X: np.ndarray) -> np.ndarray:
    """Adjugate ``adj(X)`` (``d det X = tr(adj(X) dX)``), exact also for a singular ``X``."""
    n = X.shape[0]
    if n == 1:
        return np.ones((1, 1))
    C = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            minor = np.delete(np.delete(X, i, axis=0), j, axis=1)
            C[i, j] = (-1) ** (i + j) * np.linalg.det(minor)
    return C.T


class MarginProblem:
    """The constraint functions of :func:`optimize_margins` (values and Jacobians).

    Parameters
    ----------
    case : WhirlCase
        The case (structure, propeller, constant-advance line).
    dvs : tuple of DesignVariable
        Design variables.
    family : HubFamily
        Hub models along the line.
    speeds : array_like
        Rotor speeds of the constraints, rad/s.
    required : array_like
        Required damping ratio at each speed.
    n_modes : int
        Least-margin modes constrained per speed.
    rate : float
        Scale of the margins ``-Re lambda - zeta_req |lambda|``, 1/s (a typical structural
        frequency, so that the scaled margin reads like a damping ratio).
    """

    def __init__(self, case, dvs, family: HubFamily, speeds, required, n_modes: int, rate: float):
        self.case, self.dvs, self.family = case, tuple(dvs), family
        self.speeds = np.asarray(speeds, float)
        self.required = np.asarray(required, float)
        self.n_modes, self.rate = int(n_modes), float(rate)
        self.order = _ordered(case.structure, self.dvs)
        self._last = None
        self.evaluations = 0

    @property
    def per_speed(self) -> int:
        """Constraints per speed: ``n_modes`` oscillatory margins and the static condition."""
        return self.n_modes + 1

    @property
    def n_constraints(self) -> int:
        """Number of constraint values (speeds x (modes + 1))."""
        return self.speeds.size * self.per_speed

    def structure(self, values) -> object:
        """The case's structure with the design variables set to ``values`` (physical units).

        Parameters
        ----------
        values : array_like, shape (n_variables,)
            Values of the design variables.
        """
        st = self.case.structure
        for p, j in self.order:
            st = p.apply(st, float(values[j]), self.case.propeller)
        return st

    def system(self, values, rotor_speed: float) -> CoupledSystem:
        """The coupled system of the design ``values`` at ``rotor_speed`` (rad/s).

        Parameters
        ----------
        values : array_like, shape (n_variables,)
            Values of the design variables.
        rotor_speed : float
            Rotor speed on the constant-advance line, rad/s.
        """
        return CoupledSystem(
            self.structure(values), self.family.at(rotor_speed), self.case.operating_point(rotor_speed)
        )

    def evaluate(self, values, *, gradients: bool = True):
        """Margins and their Jacobian at the design ``values`` (cached for the last design).

        Per speed: the ``n_modes`` least margins ``(-Re lambda - zeta_req |lambda|) / rate`` of
        the eigenvalues with ``Im lambda >= 0``, then the static condition
        ``det(K_s) / det(M_eff) / rate^(2 n)`` (:func:`~whirlrom.design.sensitivity.static_stiffness`),
        which changes sign exactly when a real eigenvalue crosses zero. The static condition
        is smooth where the margin of a mode approaching divergence is not: its complex pair
        splits into two real roots just before, where the larger root's slope is infinite, and
        on the stable side of the split the pair's margin does not change at all, so without
        the static condition the solver would not see the divergence coming.

        Parameters
        ----------
        values : array_like, shape (n_variables,)
            Values of the design variables (physical units).
        gradients : bool
            Also compute the Jacobian.

        Returns
        -------
        dict
            ``g`` (n_constraints,) scaled margins (>= 0 feasible), ``jac`` (n_constraints,
            n_variables) per physical unit (None without gradients), ``eigenvalues`` (NaN for
            the static conditions), ``labels`` (``'static'`` for them), ``speeds``,
            ``required`` (per constraint).
        """
        x = np.asarray(values, float)
        key = x.tobytes()
        if (
            self._last is not None
            and self._last[0] == key
            and (self._last[1]["jac"] is not None or not gradients)
        ):
            return self._last[1]
        self.evaluations += 1
        k, per = self.n_modes, self.per_speed
        n_dofs = int(np.asarray(self.case.structure.M).shape[0])
        g = np.empty(self.n_constraints)
        jac = np.zeros((self.n_constraints, x.size)) if gradients else None
        lams = np.full(self.n_constraints, np.nan + 0j)
        labels = []
        st = self.structure(x)
        for i, om in enumerate(self.speeds):
            cs = CoupledSystem(st, self.family.at(om), self.case.operating_point(om))
            lam = np.asarray(cs.eigenvalues)
            zr = self.required[i]
            cand = np.flatnonzero(lam.imag >= 0)
            if cand.size < k:
                raise ValueError(
                    f"n_modes={k} exceeds the {cand.size} modes of the coupled system at {om:.6g} rad/s"
                )
            margin = -lam.real[cand] - zr * np.abs(lam[cand])
            pick = cand[np.argsort(margin, kind="stable")[:k]]
            rows = slice(i * per, i * per + k)
            lams[rows] = lam[pick]
            g[rows] = (-lam.real[pick] - zr * np.abs(lam[pick])) / self.rate
            labels.extend(cs.mode_labels[j] for j in pick)
            labels.append("static")
            Ks, Meff = static_stiffness(cs)
            det_m = float(np.linalg.det(Meff))
            scale = det_m * self.rate ** (2 * n_dofs)
            g[i * per + k] = float(np.linalg.det(Ks)) / scale
            if gradients:
                V = np.asarray(cs.eigenvectors)
                W = np.linalg.inv(V)[pick]
                Vp = V[:, pick]
                lp = lam[pick]
                mag = np.abs(lp)
                adj = _adjugate(Ks)
                Minv = np.linalg.inv(Meff)
                for p, j in self.order:
                    d_om = p.derivative(st, om, self.case.propeller)
                    dS = state_matrix_derivative(cs, d_om)
                    dl = np.einsum("ij,jk,ki->i", W, dS, Vp)
                    dmag = (np.conj(lp) * dl).real / mag
                    jac[rows, j] += (-dl.real - zr * dmag) / self.rate
                    _, _, dKs, dMeff = static_stiffness(cs, d_om)
                    ddet = float(np.sum(adj.T * dKs)) - float(np.linalg.det(Ks)) * float(
                        np.sum(Minv.T * dMeff)
                    )
                    jac[i * per + k, j] += ddet / scale
        out = {
            "g": g,
            "jac": jac,
            "eigenvalues": lams,
            "labels": tuple(labels),
            "speeds": np.repeat(self.speeds, per),
            "required": np.repeat(self.required, per),
        }
        self._last = (key, out)
        return out

    def margin_profile(self, values, speeds, required) -> np.ndarray:
        """Least scaled margin over all modes at each rotor speed (no gradients).

        Parameters
        ----------
        values : array_like, shape (n_variables,)
            Values of the design variables.
        speeds : array_like, shape (n,)
            Rotor speeds, rad/s.
        required : array_like, shape (n,)
            Required damping ratios.
        """
        st = self.structure(values)
        out = np.empty(len(speeds))
        for i, (om, zr) in enumerate(zip(speeds, required, strict=True)):
            lam = np.linalg.eigvals(
                CoupledSystem(st, self.family.at(om), self.case.operating_point(om)).state_matrix
            )
            lam = lam[lam.imag >= 0]
            out[i] = float(np.min(-lam.real - zr * np.abs(lam))) / self.rate
        return out


@dataclass(frozen=True)
class ActiveConstraint:
    """A constraint that is active (or nearly so) at the optimum.

    Parameters
    ----------
    rotor_speed : float
        rad/s.
    mode : str
        Name of the coupled mode.
    frequency_hz : float
        Its frequency, Hz.
    damping_ratio : float
        Its damping ratio.
    required : float
        The required damping ratio there.
    multiplier : float
        IPOPT's Lagrange multiplier of the (scaled) constraint (0 for a constraint of the
        verification grid).
    """

    rotor_speed: float
    mode: str
    frequency_hz: float
    damping_ratio: float
    required: float
    multiplier: float


@dataclass(frozen=True, eq=False)
class Verification:
    """Independent check of a design by a dense exact-linearisation sweep.

    Parameters
    ----------
    sweep : FlutterSweep
        ``flutter_sweep(case.replace(structure=...), method="exact", rotor_speeds=...)``.
    max_speed : float
        Upper end of the constrained speed range, rad/s.
    min_margin : float
        Least scaled margin ``(-Re lambda - zeta_req |lambda|) / rate`` of every eigenvalue
        of the exact coupled system over the sweep speeds up to ``max_speed`` (negative:
        violated; reads like a damping-ratio shortfall for modes near the structural frequency).
    onset_speed : float or None
        The exact sweep's lowest flutter onset (rad/s), None if none in the swept range.
    passed : bool
        ``min_margin >= -damping_tol`` and no onset below ``max_speed (1 - speed_rtol)``.
    damping_tol : float
        Tolerance of the least margin (the ROM's accuracy).
    speed_rtol : float
        Relative tolerance on the onset speed.
    """

    sweep: object
    max_speed: float
    min_margin: float
    onset_speed: float | None
    passed: bool
    damping_tol: float
    speed_rtol: float

    def to_dict(self) -> dict:
        """Plain summary (JSON-serialisable)."""
        return {
            "method": "exact",
            "n_speeds": int(self.sweep.rotor_speeds.size),
            "speed_range_rad_s": [float(self.sweep.rotor_speeds[0]), float(self.sweep.rotor_speeds[-1])],
            "max_speed_rad_s": self.max_speed,
            "min_damping_margin": self.min_margin,
            "onset_speed_rad_s": self.onset_speed,
            "passed": self.passed,
            "damping_tol": self.damping_tol,
            "speed_rtol": self.speed_rtol,
        }


@dataclass(frozen=True, eq=False)
class MarginOptimum:
    """Result of :func:`optimize_margins`.

    Parameters
    ----------
    status : str
        ``'optimal'``, ``'infeasible'`` (no design in the bounds meets the constraints) or
        ``'failed'`` (the solver stopped otherwise; see ``message``).
    message : str
        IPOPT's return status and notes.
    variables : tuple of DesignVariable
        The design variables.
    values : mapping
        Optimum value of each design variable.
    parameters : mapping
        Value of every structural parameter the variables set.
    structure : object
        The optimum structure.
    objective : float
        Objective at the optimum.
    initial_objective : float
        Objective at the initial design.
    speeds : ndarray
        Rotor speeds of the constraints of the final solve (grid plus located critical
        speeds), rad/s.
    max_violation : float
        Largest constraint violation at the optimum (damping-ratio units; 0 if feasible).
    active : tuple of ActiveConstraint
        Active constraints.
    critical_speeds : tuple of float
        Speeds added by the exchange steps (minimisers of the margin between grid points).
    rom_flutter_speed : float or None
        Lowest rotor speed at which the optimum's ROM-coupled model loses stability (searched
        up to twice the constrained range), rad/s.
    iterations : int
        IPOPT iterations over all solves.
    evaluations : int
        Constraint evaluations.
    verification : Verification or None
        Dense exact sweep of the optimum.
    timings : mapping
        Seconds per stage.
    """

    status: str
    message: str
    variables: tuple
    values: Mapping
    parameters: Mapping
    structure: object
    objective: float
    initial_objective: float
    speeds: np.ndarray
    max_violation: float
    active: tuple = ()
    critical_speeds: tuple = ()
    rom_flutter_speed: float | None = None
    iterations: int = 0
    evaluations: int = 0
    verification: Verification | None = None
    timings: Mapping = field(default_factory=dict)

    def __post_init__(self):
        from ..io import FrozenDict

        object.__setattr__(self, "speeds", v.frozen_array(self.speeds))
        object.__setattr__(
            self, "values", FrozenDict({str(k): float(x) for k, x in dict(self.values).items()})
        )
        object.__setattr__(
            self, "parameters", FrozenDict({str(k): float(x) for k, x in dict(self.parameters).items()})
        )
        object.__setattr__(
            self, "timings", FrozenDict({str(k): float(x) for k, x in dict(self.timings).items()})
        )
        object.__setattr__(self, "active", tuple(self.active))
        object.__setattr__(self, "critical_speeds", tuple(float(s) for s in self.critical_speeds))

    @property
    def success(self) -> bool:
        """True for an optimal, feasible design."""
        return self.status == "optimal"

    def to_dict(self) -> dict:
        """Plain summary (JSON-serialisable): parameter values first (SI units), then the
        optimisation record."""
        out = {k: float(x) for k, x in self.parameters.items()}
        out.update(
            {
                "status": self.status,
                "message": self.message,
                "objective": self.objective,
                "initial_objective": self.initial_objective,
                "variables": [
                    {
                        "name": dv.name,
                        "units": dv.units,
                        "lower": dv.lower,
                        "upper": dv.upper,
                        "initial": dv.initial,
                        "parameters": list(dv.parameters),
                        "value": self.values[dv.name],
                    }
                    for dv in self.variables
                ],
                "max_violation": self.max_violation,
                "rom_flutter_speed_rad_s": self.rom_flutter_speed,
                "constraint_speeds_rad_s": [float(s) for s in self.speeds],
                "critical_speeds_rad_s": list(self.critical_speeds),
                "active_constraints": [a.__dict__ for a in self.active],
                "iterations": self.iterations,
                "evaluations": self.evaluations,
                "verification": None if self.verification is None else self.verification.to_dict(),
                "timings_s": dict(self.timings),
            }
        )
        return out


# ---------------------------------------------------------------------------- CasADi glue
def _callbacks(fun, jac, nx: int, ng: int, name: str):
    """A casadi.Callback ``x -> fun(x)`` (ng values) whose Jacobian is ``jac(x)`` (ng x nx)."""
    import casadi as ca

    class _Jacobian(ca.Callback):
        def __init__(self, cb_name, opts):
            ca.Callback.__init__(self)
            self.construct(cb_name, opts)

        def get_n_in(self):
            return 2

        def get_n_out(self):
            return 1

        def get_sparsity_in(self, i):
            return ca.Sparsity.dense(nx, 1) if i == 0 else ca.Sparsity(ng, 1)

        def get_sparsity_out(self, i):
            return ca.Sparsity.dense(ng, nx)

        def eval(self, arg):
            return [ca.DM(jac(np.asarray(arg[0]).ravel()))]

    class _Values(ca.Callback):
        def __init__(self, cb_name, opts):
            ca.Callback.__init__(self)
            self.construct(cb_name, opts)

        def get_n_in(self):
            return 1

        def get_n_out(self):
            return 1

        def get_sparsity_in(self, i):
            return ca.Sparsity.dense(nx, 1)

        def get_sparsity_out(self, i):
            return ca.Sparsity.dense(ng, 1)

        def eval(self, arg):
            return [ca.DM(fun(np.asarray(arg[0]).ravel()))]

        def has_jacobian(self):
            return True

        def get_jacobian(self, jac_name, inames, onames, opts):
            self._jac = _Jacobian(jac_name, {})  # CasADi keeps no reference to Python callbacks
            return self._jac

    return _Values(name, {"enable_fd": False})


def _ks(g: np.ndarray, rho: float):
    """Kreisselmeier-Steinhauser lower envelope of ``g`` (>= 0 feasible) and its weights:
    ``KS = -(1/rho) log sum exp(-rho g)``, so that ``min g - ln(n)/rho <= KS <= min g``."""
    m = float(np.min(g))
    e = np.exp(-rho * (g - m))
    s = float(e.sum())
    return m - math.log(s) / rho, e / s


def _objective_fn(objective, dvs: tuple[DesignVariable, ...], structure):
    """(f(values), grad(values)) in physical units."""
    names = [dv.name for dv in dvs]
    if isinstance(objective, str):
        v.choice("objective", objective, ("sum",))
        return (lambda x: float(np.sum(x))), (lambda x: np.ones(len(names)))
    if isinstance(objective, Mapping):
        if not objective:
            raise ValueError("objective weights must name at least one parameter")
        w = np.zeros(len(names))
        owner = {p: j for j, dv in enumerate(dvs) for p in dv.parameters}
        for pname, weight in objective.items():
            if pname not in owner:
                raise ValueError(
                    f"objective weight for {pname!r}, which no design variable sets (parameters: "
                    f"{sorted(owner)})"
                )
            w[owner[pname]] += v.real_scalar(f"objective[{pname!r}]", weight)
        return (lambda x: float(w @ x)), (lambda x: w.copy())
    if callable(objective):

        def f(x):
            val, _ = objective(dict(zip(names, map(float, x), strict=True)))
            return float(val)

        def grad(x):
            _, gr = objective(dict(zip(names, map(float, x), strict=True)))
            missing = set(names) - set(gr)
            if missing:
                raise ValueError(f"the objective's gradient misses the variables {sorted(missing)}")
            return np.array([float(gr[n]) for n in names])

        return f, grad
    raise TypeError(
        "objective must be 'sum', a mapping of parameter weights, or a callable "
        f"values -> (value, gradient mapping); got {objective!r}"
    )


def _run_ipopt(problem: MarginProblem, dvs, f_fn, grad_fn, x0, *, aggregation, ks_rho, ipopt_options):
    import casadi as ca

    nx = len(dvs)

    def phys(s):
        return np.array([dv.unscaled(si) for dv, si in zip(dvs, np.asarray(s, float), strict=True)])

    def slope(s):
        return np.array([dv.slope(si) for dv, si in zip(dvs, np.asarray(s, float), strict=True)])

    f0 = abs(f_fn(phys(x0))) or 1.0
    ng = 1 if aggregation == "ks" else problem.n_constraints

    def gvals(s):
        out = problem.evaluate(phys(s), gradients=False)["g"]
        return np.array([_ks(out, ks_rho)[0]]) if aggregation == "ks" else out

    def gjac(s):
        out = problem.evaluate(phys(s), gradients=True)
        J = out["jac"] * slope(s)[None, :]
        if aggregation == "ks":
            _, w = _ks(out["g"], ks_rho)
            return (w @ J)[None, :]
        return J

    def fval(s):
        return np.array([f_fn(phys(s)) / f0])

    def fgrad(s):
        return (grad_fn(phys(s)) * slope(s) / f0)[None, :]

    g_cb = _callbacks(gvals, gjac, nx, ng, "margins")
    f_cb = _callbacks(fval, fgrad, nx, 1, "objective")
    x = ca.MX.sym("x", nx)
    opts = {
        "print_time": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.hessian_approximation": "limited-memory",
        "ipopt.tol": 1e-9,
        "ipopt.constr_viol_tol": 1e-10,
        "ipopt.acceptable_tol": 1e-7,
        "ipopt.max_iter": 200,
        "ipopt.mu_strategy": "adaptive",
    }
    opts.update(
        {f"ipopt.{k}" if not k.startswith("ipopt.") else k: val for k, val in (ipopt_options or {}).items()}
    )
    solver = ca.nlpsol("margin_optimisation", "ipopt", {"x": x, "f": f_cb(x), "g": g_cb(x)}, opts)
    sol = solver(x0=ca.DM(x0), lbx=0.0, ubx=1.0, lbg=0.0, ubg=ca.inf)
    stats = solver.stats()
    s = np.clip(np.asarray(sol["x"]).ravel(), 0.0, 1.0)
    lam_g = np.asarray(sol["lam_g"]).ravel()
    # keep the callbacks alive until the solver is done with them
    del g_cb, f_cb
    return s, lam_g, stats


def _fine_minimum(problem, values, lo, hi, req_fn, n):
    """Minimiser and value of the least margin over [lo, hi] (grid, then bounded Brent)."""
    from scipy.optimize import minimize_scalar

    grid = np.linspace(lo, hi, n)
    prof = problem.margin_profile(values, grid, req_fn(grid))
    i = int(np.argmin(prof))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, n - 1)]
    if i in (0, n - 1):
        return float(grid[i]), float(prof[i])
    res = minimize_scalar(
        lambda om: float(problem.margin_profile(values, [om], req_fn(np.array([om])))[0]),
        bounds=(a, b),
        method="bounded",
        options={"xatol": 1e-6 * hi},
    )
    if res.fun < prof[i]:
        return float(res.x), float(res.fun)
    return float(grid[i]), float(prof[i])


def _screen_starts(case, dvs, family, speeds, required, k, rate, f_fn, n, seed):
    """``n`` starting points (scaled) from a seeded Sobol screen of the bounds."""
    from scipy.stats import qmc

    m = max(int(math.ceil(math.log2(max(16 * n * len(dvs), 8)))), 3)
    samples = qmc.Sobol(d=len(dvs), scramble=True, seed=seed).random_base2(m)
    problem = MarginProblem(case, dvs, family, speeds, required, k, rate)
    scored = []
    for smp in samples:
        x = np.array([dv.unscaled(si) for dv, si in zip(dvs, smp, strict=True)])
        viol = max(0.0, -float(np.min(problem.evaluate(x, gradients=False)["g"])))
        scored.append((viol > 0.0, viol if viol > 0 else f_fn(x), tuple(smp)))
    scored.sort()
    return [np.array(t[2]) for t in scored[:n]]


def _rom_flutter_speed(problem, values, lo, hi, n):
    """Lowest speed in [lo, hi] where the ROM-coupled model of ``values`` loses stability."""
    from scipy.optimize import brentq

    grid = np.linspace(lo, hi, n)
    zeros = np.zeros(n)
    prof = problem.margin_profile(values, grid, zeros)
    bad = np.flatnonzero(prof < 0)
    if bad.size == 0:
        return None
    i = int(bad[0])
    if i == 0:
        return float(grid[0])

    def f(om):
        return float(problem.margin_profile(values, [om], [0.0])[0])

    return float(brentq(f, grid[i - 1], grid[i], xtol=1e-10 * hi))


def verify_design(
    case,
    structure,
    *,
    min_speed: float,
    max_speed: float,
    min_damping_ratio: float = 0.0,
    damping_floor: float | None = None,
    floor_max_speed: float | None = None,
    n_speeds: int = 61,
    extend: float = 1.3,
    rate: float | None = None,
    margin_tol: float = 1e-4,
    speed_rtol: float = 1e-3,
) -> Verification:
    """Check a design with a dense sweep of the exact linearisation (independent of the ROM).

    Two checks on the same speed grid: :func:`whirlrom.flutter_sweep` with ``method="exact"``
    (tracked oscillatory modes and located flutter points), and the whole spectrum of the exact
    coupled system at every speed (which also sees an aperiodic divergence: a real eigenvalue).

    Parameters
    ----------
    case : WhirlCase
        The case.
    structure : Pylon2DOF or ModalStructure
        The design to check (``case.replace(structure=structure)`` is swept).
    min_speed, max_speed : float
        Constrained speed range, rad/s.
    min_damping_ratio : float
        Required damping ratio over the range.
    damping_floor : float, optional
        Required damping ratio up to ``floor_max_speed``.
    floor_max_speed : float, optional
        Upper end of the floor, rad/s.
    n_speeds : int
        Speeds of the sweep in ``[min_speed, extend * max_speed]`` (the extension locates the
        flutter point above the range).
    extend : float
        Sweep end relative to ``max_speed`` (>= 1).
    rate : float, optional
        Scale of the margins, 1/s (default: the median in-vacuo natural frequency of the
        structure); ``(-Re lambda - zeta_req |lambda|) / rate`` reads like a damping ratio for
        modes near that frequency and stays meaningful for eigenvalues near zero, where the
        damping ratio itself is ill-defined.
    margin_tol : float
        Tolerance of the least margin (the ROM's accuracy: the ROM-based optimum may sit this
        far inside the exact model's boundary).
    speed_rtol : float
        Relative tolerance of the onset speed against ``max_speed``.

    Returns
    -------
    Verification
    """
    from ..studies.sweep import SweepContext, flutter_sweep

    ext = v.real_scalar("extend", extend, low=1.0)
    speeds = np.linspace(min_speed, ext * max_speed, v.integer("n_speeds", n_speeds, low=3))
    speeds = np.unique(np.append(speeds, max_speed))
    checked = case.replace(structure=structure)
    ctx = SweepContext(checked)
    sweep = flutter_sweep(checked, method="exact", rotor_speeds=speeds, context=ctx)
    if rate is None:
        rate = _rate_of(structure)
    req = np.full(speeds.size, float(min_damping_ratio))
    if damping_floor is not None:
        req = np.where(speeds <= floor_max_speed * (1 + 1e-12), np.maximum(req, damping_floor), req)
    inside = np.flatnonzero(speeds <= max_speed * (1 + 1e-12))
    worst = np.inf
    for i in inside:
        op = checked.operating_point(speeds[i])
        lam = np.asarray(CoupledSystem(structure, ctx.model.linearize(op), op).eigenvalues)
        lam = lam[lam.imag >= 0]
        worst = min(worst, float(np.min(-lam.real - req[i] * np.abs(lam))) / rate)
    onset = sweep.onset.rotor_speed if sweep.onset is not None else None
    passed = worst >= -margin_tol and (onset is None or onset >= max_speed * (1 - speed_rtol))
    return Verification(
        sweep=sweep,
        max_speed=float(max_speed),
        min_margin=worst,
        onset_speed=onset,
        passed=bool(passed),
        damping_tol=float(margin_tol),
        speed_rtol=float(speed_rtol),
    )


def _rate_of(structure) -> float:
    """Median positive in-vacuo natural frequency of ``structure``, rad/s (1 if none)."""
    M = np.asarray(structure.M, float)
    K = np.asarray(structure.K, float)
    import scipy.linalg

    w = np.sqrt(np.clip(scipy.linalg.eigh(K, M, eigvals_only=True), 0.0, None))
    w = w[w > 0]
    return float(np.median(w)) if w.size else 1.0


@blas_confined
def optimize_margins(
    case,
    variables: Mapping,
    objective: str | Mapping | Callable = "sum",
    *,
    max_operating_speed: float | None = None,
    speed_margin: float = 1.15,
    min_speed: float | None = None,
    min_damping_ratio: float = 0.0,
    damping_floor_g: float | None = None,
    floor_max_speed: float | None = None,
    n_speeds: int = 16,
    n_modes: int | None = None,
    aggregation: str = "none",
    ks_rho: float = 2000.0,
    hub: str = "rom",
    context=None,
    family: HubFamily | None = None,
    max_exchanges: int = 3,
    n_starts: int = 1,
    seed: int = 0,
    ipopt_options: Mapping | None = None,
    verify: bool = True,
    n_verify: int = 61,
    verify_margin_tol: float = 1e-4,
    verify_speed_rtol: float = 1e-3,
) -> MarginOptimum:
    """Minimise an objective of structural parameters subject to stability margins.

    Parameters
    ----------
    case : WhirlCase
        E.g. ``whirlrom.reference.case("rigid")``; its structure is the starting design.
    variables : mapping
        Design variables and bounds: ``{"stiffness_pitch": (1e4, 1e5), "stiffness_yaw": (1e4,
        1e5)}``; ``(lower, upper, initial)`` or ``{"lower":, "upper":, "initial":}`` give a
        starting value (default: the case's value, clipped to the bounds); a string (or
        ``{"tied_to": name}``) ties a parameter to another variable, e.g. ``{"stiffness_pitch":
        (1e4, 1e5), "stiffness_yaw": "stiffness_pitch"}`` (isotropic). Names:
        :func:`whirlrom.design.design_parameters`.
    objective : 'sum', mapping or callable
        ``'sum'``: sum of the design variables; a mapping ``{parameter: weight}``: weighted sum
        of the parameters (tied ones included); a callable ``values -> (value,
        {variable: derivative})`` (``values`` a dict of the variables).
    max_operating_speed : float, optional
        Maximum operating rotor speed, rad/s (default: the case's ``nominal_rotor_speed`` when
        it has one). The constraints hold up to ``speed_margin`` times it.
    speed_margin : float
        Factor on the maximum operating speed (1.15: the 1.15 V_D of CS 25.629).
    min_speed : float, optional
        Lower end of the constrained range, rad/s (default: the case's lowest sweep speed,
        else a quarter of the maximum operating speed; the aerodynamic damping vanishes at
        zero speed, where every undamped structure is neutral).
    min_damping_ratio : float
        Required damping ratio of every coupled mode over the range (0: no flutter, no
        divergence).
    damping_floor_g : float, optional
        Required structural-damping coefficient ``g = 2 zeta`` (e.g. 0.03) up to
        ``floor_max_speed``.
    floor_max_speed : float, optional
        Upper end of the damping floor, rad/s (default: the maximum operating speed, V_D).
    n_speeds : int
        Speeds of the constraint grid over the range (>= 2); located critical speeds are added.
    n_modes : int, optional
        Least-margin eigenvalues constrained per speed (one per complex pair, real ones each;
        default ``2 n_dofs``: every structural eigenvalue, also when pairs have split into the
        real roots of an aperiodic divergence). A static condition per speed adds a smooth
        guard against divergence (see :meth:`MarginProblem.evaluate`).
    aggregation : {'none', 'ks'}
        ``'none'``: one constraint per (speed, mode); ``'ks'``: one Kreisselmeier-Steinhauser
        constraint (conservative by at most ``ln(n) / ks_rho`` in scaled margin).
    ks_rho : float
        KS aggregation parameter (> 0).
    hub : {'rom', 'exact'}
        Hub model of the constraints: identified ROM (the transfer-matrix method) or exact
        linearisation.
    context : SweepContext, optional
        Shares identified spectra and ROMs.
    family : HubFamily, optional
        Hub models along the line (default :func:`whirlrom.design.hub_family`: one model at the
        upper end of the range scaled by the rotor-speed similarity where it holds, else one per
        speed).
    max_exchanges : int
        Exchange steps (re-solves with added critical speeds) at most.
    n_starts : int
        Starts of the local solver: the initial design, then the best ``n_starts - 1`` designs
        of a scrambled Sobol screen of the bounds (feasible ones by objective first, then by
        violation); the best optimum is kept. The feasible set of a margin problem is often
        not connected (e.g. soft-pitch and soft-yaw lobes of an anisotropic pylon).
    seed : int
        Seed of the Sobol screen.
    ipopt_options : mapping, optional
        IPOPT options (names without the ``ipopt.`` prefix), e.g. ``{"max_iter": 100}``.
    verify : bool
        Run the independent dense exact sweep of the optimum.
    n_verify : int
        Speeds of the verification sweep.
    verify_margin_tol : float
        Tolerance of the verification's least scaled margin (damping-ratio-like units).
    verify_speed_rtol : float
        Relative onset-speed tolerance of the verification.

    Returns
    -------
    MarginOptimum
        ``status`` ``'optimal'``, ``'infeasible'`` or ``'failed'`` (never an unflagged
        violation: ``max_violation`` and the verification are reported either way).
    """
    from ..studies.case import WhirlCase

    t_start = time.perf_counter()
    if not isinstance(case, WhirlCase):
        raise TypeError(f"case must be a WhirlCase, got {type(case).__name__}")
    dvs = design_variables(case.structure, variables, case.propeller)
    f_fn, grad_fn = _objective_fn(objective, dvs, case.structure)
    if max_operating_speed is None:
        max_operating_speed = getattr(case, "nominal_rotor_speed", None)
        if max_operating_speed is None:
            raise ValueError("max_operating_speed (rad/s) is required: the case has no nominal_rotor_speed")
    om_max = v.real_scalar("max_operating_speed", max_operating_speed, low=0.0, low_open=True)
    margin = v.real_scalar("speed_margin", speed_margin, low=1.0)
    upper = margin * om_max
    if min_speed is None:
        min_speed = case.rotor_speeds[0] if case.rotor_speeds else 0.25 * om_max
    lo_speed = v.real_scalar("min_speed", min_speed, low=0.0, low_open=True, high=upper, high_open=True)
    zmin = v.real_scalar("min_damping_ratio", min_damping_ratio, low=-1.0, high=1.0, high_open=True)
    floor = None
    floor_top = (
        om_max
        if floor_max_speed is None
        else v.real_scalar("floor_max_speed", floor_max_speed, low=lo_speed, high=upper)
    )
    if damping_floor_g is not None:
        floor = 0.5 * v.real_scalar("damping_floor_g", damping_floor_g, low=0.0, high=2.0, high_open=True)
    n_speeds = v.integer("n_speeds", n_speeds, low=2)
    n_dofs = int(np.asarray(case.structure.M).shape[0])
    k = 2 * n_dofs if n_modes is None else v.integer("n_modes", n_modes, low=1)
    v.choice("aggregation", aggregation, ("none", "ks"))
    rho = v.real_scalar("ks_rho", ks_rho, low=0.0, low_open=True)
    max_exchanges = v.integer("max_exchanges", max_exchanges, low=0)
    n_starts = v.integer("n_starts", n_starts, low=1)
    seed = v.integer("seed", seed, low=0)

    if family is None:
        family = hub_family(case, hub, context=context, reference_speed=upper)

    def req_fn(speeds):
        speeds = np.asarray(speeds, float)
        r = np.full(speeds.shape, zmin)
        if floor is not None:
            r = np.where(speeds <= floor_top * (1 + 1e-12), np.maximum(r, floor), r)
        return r

    grid = np.linspace(lo_speed, upper, n_speeds)
    if floor is not None and lo_speed < floor_top < upper:
        grid = np.unique(np.append(grid, floor_top))
    rate = _rate_of(case.structure)
    x_phys = np.array([dv.initial for dv in dvs])
    s = np.array([dv.scaled(x) for dv, x in zip(dvs, x_phys, strict=True)])
    initial_objective = f_fn(x_phys)
    t0 = time.perf_counter()

    def solve_from(s_start):
        critical: list[float] = []
        run = {"iterations": 0, "evaluations": 0, "messages": []}
        s_cur = s_start
        for step in range(max_exchanges + 1):
            speeds = np.unique(np.concatenate([grid, critical]))
            problem = MarginProblem(case, dvs, family, speeds, req_fn(speeds), k, rate)
            s_cur, lam_g, stats = _run_ipopt(
                problem,
                dvs,
                f_fn,
                grad_fn,
                s_cur,
                aggregation=aggregation,
                ks_rho=rho,
                ipopt_options=ipopt_options,
            )
            run["iterations"] += int(stats.get("iter_count", 0))
            run["evaluations"] += problem.evaluations
            run["messages"].append(str(stats.get("return_status", "")))
            x_cur = np.array([dv.unscaled(si) for dv, si in zip(dvs, s_cur, strict=True)])
            om_c, m_c = _fine_minimum(problem, x_cur, lo_speed, upper, req_fn, 8 * n_speeds)
            if floor is not None and floor_top < upper:
                om_f, m_f = _fine_minimum(problem, x_cur, lo_speed, floor_top, req_fn, 8 * n_speeds)
                if m_f < m_c:
                    om_c, m_c = om_f, m_f
            logger.info(
                "exchange %d: %s, least margin %.3e at %.6g rad/s", step, run["messages"][-1], m_c, om_c
            )
            if (
                m_c >= -_FEASIBLE_TOL
                or step == max_exchanges
                or any(abs(om_c - c) <= 1e-9 * upper for c in critical)
            ):
                break
            critical.append(om_c)
        final = problem.evaluate(x_cur, gradients=False)
        violation = max(0.0, -min(float(np.min(final["g"])), m_c))
        ret = run["messages"][-1]
        ok = violation <= _FEASIBLE_TOL and ret in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
        run.update(
            x=x_cur,
            lam_g=lam_g,
            problem=problem,
            final=final,
            violation=violation,
            critical=critical,
            ok=ok,
            objective=f_fn(x_cur),
        )
        return run

    starts = [s]
    if n_starts > 1:
        starts += _screen_starts(case, dvs, family, grid, req_fn(grid), k, rate, f_fn, n_starts - 1, seed)
    runs = []
    for j, s_start in enumerate(starts):
        runs.append(solve_from(s_start))
        logger.info(
            "start %d: %s, objective %.6g, violation %.3e",
            j,
            runs[-1]["messages"],
            runs[-1]["objective"],
            runs[-1]["violation"],
        )
    good = [r for r in runs if r["ok"]]
    best = min(good, key=lambda r: r["objective"]) if good else min(runs, key=lambda r: r["violation"])
    t_opt = time.perf_counter() - t0
    x_phys, lam_g, problem, final = best["x"], best["lam_g"], best["problem"], best["final"]
    critical, messages = best["critical"], best["messages"]
    iterations = sum(r["iterations"] for r in runs)
    evaluations = sum(r["evaluations"] for r in runs)
    g = final["g"]
    max_violation = best["violation"]
    ret = messages[-1]
    if best["ok"]:
        status = "optimal"
    elif (
        ret
        in (
            "Infeasible_Problem_Detected",
            "Restoration_Failed",
            "Solve_Succeeded",
            "Solved_To_Acceptable_Level",
        )
        and max_violation > _FEASIBLE_TOL
    ):
        status = "infeasible"
    else:
        status = "failed"
    if aggregation == "ks":
        lam_full = np.zeros(g.size)
    else:
        lam_full = lam_g
    active = []
    # an interior-point solver leaves multipliers ~1e-9 on inactive constraints: count a
    # multiplier only when it is a sizeable fraction of the largest one
    lam_abs = np.abs(lam_full)
    big = lam_abs > 1e-4 * lam_abs.max() if lam_abs.size and lam_abs.max() > 0 else np.zeros(g.size, bool)
    for i in np.flatnonzero((g <= _ACTIVE_TOL) | big):
        lam_i = final["eigenvalues"][i]
        active.append(
            ActiveConstraint(
                rotor_speed=float(final["speeds"][i]),
                mode=final["labels"][i],
                frequency_hz=float(abs(lam_i.imag) / (2 * math.pi)),
                damping_ratio=float(damping_ratio(lam_i)),
                required=float(final["required"][i]),
                multiplier=float(abs(lam_full[i])),
            )
        )
    structure = problem.structure(x_phys)
    params = {}
    for dv, x in zip(dvs, x_phys, strict=True):
        for p in dv.parameters:
            params[p] = float(x)
    rom_flutter = _rom_flutter_speed(problem, x_phys, lo_speed, 2.0 * upper, 16 * n_speeds)
    verification = None
    t_ver = 0.0
    if verify:
        t1 = time.perf_counter()
        verification = verify_design(
            case,
            structure,
            min_speed=lo_speed,
            max_speed=upper,
            min_damping_ratio=zmin,
            damping_floor=floor,
            floor_max_speed=floor_top,
            n_speeds=n_verify,
            rate=rate,
            margin_tol=verify_margin_tol,
            speed_rtol=verify_speed_rtol,
        )
        t_ver = time.perf_counter() - t1
    msg = "; ".join(f"solve {i}: {m}" for i, m in enumerate(messages))
    if len(runs) > 1:
        msg += f" (best of {len(runs)} starts, {len(good)} optimal)"
    if status == "infeasible":
        msg += (
            f"; no design within the bounds meets the constraints (largest violation {max_violation:.3e} in "
            "damping ratio): widen the bounds or relax the requirement"
        )
    return MarginOptimum(
        status=status,
        message=msg,
        variables=dvs,
        values={dv.name: float(x) for dv, x in zip(dvs, x_phys, strict=True)},
        parameters=params,
        structure=structure,
        objective=float(f_fn(x_phys)),
        initial_objective=float(initial_objective),
        speeds=problem.speeds,
        max_violation=float(max_violation),
        active=tuple(active),
        critical_speeds=tuple(critical),
        rom_flutter_speed=rom_flutter,
        iterations=iterations,
        evaluations=evaluations,
        verification=verification,
        timings={"optimisation": t_opt, "verification": t_ver, "total": time.perf_counter() - t_start},
    )
