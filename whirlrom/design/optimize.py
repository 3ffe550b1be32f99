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
from .margins import MarginProblem, _fine_minimum, _rom_flutter_speed, _screen_starts
from .settings import MarginSettings, margin_settings
from .variables import DesignVariable, design_variables
from .verification import Verification, _rate_of, verify_design

__all__ = [
    "ActiveConstraint",
    "DesignVariable",
    "MarginOptimum",
    "MarginProblem",
    "MarginSettings",
    "Verification",
    "design_variables",
    "margin_settings",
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
    progress: bool = False,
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
        default ``2 n_dofs``, at most the number of such eigenvalues: every structural
        eigenvalue, also when pairs have split into the real roots of an aperiodic divergence).
        A static condition per speed adds a smooth guard against divergence (see
        :meth:`MarginProblem.evaluate`).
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
    progress : bool
        Progress bar of the verification sweep (stderr).

    Returns
    -------
    MarginOptimum
        ``status`` ``'optimal'``, ``'infeasible'`` or ``'failed'`` (never an unflagged
        violation: ``max_violation`` and the verification are reported either way).
    """
    t_start = time.perf_counter()
    st = margin_settings(
        case,
        variables,
        objective,
        max_operating_speed=max_operating_speed,
        speed_margin=speed_margin,
        min_speed=min_speed,
        min_damping_ratio=min_damping_ratio,
        damping_floor_g=damping_floor_g,
        floor_max_speed=floor_max_speed,
        n_speeds=n_speeds,
        n_modes=n_modes,
        aggregation=aggregation,
        ks_rho=ks_rho,
        hub=hub,
        max_exchanges=max_exchanges,
        n_starts=n_starts,
        seed=seed,
        verify=verify,
        n_verify=n_verify,
    )
    dvs, f_fn, grad_fn = st.variables, st.objective, st.gradient
    upper, lo_speed, zmin = st.max_speed, st.min_speed, st.min_damping_ratio
    floor, floor_top = st.floor, st.floor_max_speed
    n_speeds, k, rho = st.n_speeds, st.n_modes, st.ks_rho
    max_exchanges, n_starts, seed = st.max_exchanges, st.n_starts, st.seed

    if family is None:
        family = hub_family(case, hub, context=context, reference_speed=upper)
    if not st.n_modes_given:
        # every structural eigenvalue, but no more than the coupled system has (Im >= 0)
        lam0 = np.asarray(
            CoupledSystem(case.structure, family.at(upper), case.operating_point(upper)).eigenvalues
        )
        k = min(k, int(np.count_nonzero(lam0.imag >= 0)))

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
            progress=progress,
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
