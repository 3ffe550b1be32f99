"""Compiled simulations of shaped hub (and cyclic-pitch) motions for one propeller model.

:meth:`whirlrom.model.PropellerModel.simulate_shaped` runs on two pieces built here and kept
on the model:

- per compiled-code family (:data:`~whirlrom.model.hub_motion.FAMILY`, and
  :data:`~whirlrom.model.hub_motion.FAMILY_PITCH` for motions that move the cyclic pitch), the
  propeller ODE and hub loads with the trim, the operating point and the motion's values as
  inputs, compiled in the background (:mod:`whirlrom.model.compiled`);
- per time grid and integrator settings, one CasADi function that integrates from the
  deviation from the trim and evaluates the loads and the motion on the grid in one call.

The hub family uses the model's equations without control inputs (``equations.ode``,
``equations.loads``), so its numbers are those of a model without the pitch; the pitch family
uses ``equations.controlled_ode`` / ``controlled_loads``.
"""

from __future__ import annotations

import casadi as ca

from ..labels import PITCH_INPUTS
from .compiled import CompiledFunctions, compiled_functions
from .hub_motion import FAMILY_PITCH, ShapedMotion
from .symbolic import N_PARAMS

__all__ = ["shaped_functions", "grid_function", "INTEGRATOR_CACHE_SIZE"]

INTEGRATOR_CACHE_SIZE = 16
"""Integrators (time grids and settings) a model keeps."""


def _tag(family: str) -> str:
    return family.replace("-", "_").replace("+", "_")


def shaped_functions(model, family: str) -> tuple[CompiledFunctions, ca.Function]:
    """The compiled functions of one family and its motion function, built once per model.

    Parameters
    ----------
    model : PropellerModel
        The model (its ``_shaped`` dictionary keeps the result).
    family : str
        :data:`~whirlrom.model.hub_motion.FAMILY` or :data:`~whirlrom.model.hub_motion.FAMILY_PITCH`.

    Returns
    -------
    (CompiledFunctions, casadi.Function)
        ``dae_<tag>`` and ``loads_<tag>``; the motion ``(t, q) -> (X, X', X''[, pitch])``
        (18 values, 20 with the pitch).
    """
    entry = model._shaped.get(family)
    if entry is not None:
        return entry
    eq = model.equations
    n = eq.n_states
    nq = ShapedMotion.n_values(family)
    tag = _tag(family)
    t = ca.SX.sym("t")
    dx = ca.SX.sym("x", n)
    xt = ca.SX.sym("x_trim", n)
    p = ca.SX.sym("p", N_PARAMS)
    q = ca.SX.sym("q", nq)
    U = ShapedMotion.symbolic_inputs(family, t, q)
    P = ca.vertcat(xt, p, q)
    z, u = ca.SX.sym("z", 0), ca.SX.sym("u", 0)
    empty = ca.SX(0, 1)
    x = ca.SX.sym("x", n)
    if family == FAMILY_PITCH:
        C = ShapedMotion.symbolic_pitch(t, q)
        rates = eq.controlled_ode(xt + dx, U, C, t, p)
        hub_loads = eq.controlled_loads(x, U, C, t, p)
        motion_out = ca.vertcat(U, C)
    else:
        rates = eq.ode(xt + dx, U, t, p)
        hub_loads = eq.loads(x, U, t, p)
        motion_out = U
    # t and the parameters are inputs without derivatives: CVODES needs d ode / d x only
    dae = ca.Function(
        f"dae_{tag}", [t, dx, z, P, u], [rates, empty, empty, empty],
        ["t", "x", "z", "p", "u"], ["ode", "alg", "quad", "zero"],
        {"cse": True, "is_diff_in": [False, True, True, False, True]},
    )
    loads = ca.Function(f"loads_{tag}", [x, t, p, q], [hub_loads], {"cse": True})
    motion = ca.Function(f"motion_{tag}", [t, q], [motion_out])
    funs = compiled_functions({dae.name(): dae, loads.name(): loads}, jacobians=(dae.name(),),
                              label=f"{model!r} ({'shaped motions' if family != FAMILY_PITCH else 'pitch'})")
    entry = (funs, motion)
    model._shaped[family] = entry
    return entry


def grid_function(model, family: str, t, rtol, atol, max_num_steps, method, states) -> ca.Function:
    """One CasADi function per time grid and settings: integration from the deviation ``dx0``
    with the parameters ``P = (trim, p, q)``, then hub loads, hub motion and cyclic pitch on
    the grid (one call; only the arrays needed cross into numpy).

    Parameters
    ----------
    model : PropellerModel
        The model (its ``_integrators`` dictionary keeps the result).
    family : str
        Compiled-code family.
    t : ndarray, shape (n_t,)
        Output times, s.
    rtol, atol : float
        CVODES tolerances.
    max_num_steps : int
        CVODES step limit.
    method : {'bdf', 'adams'}
        CVODES linear multistep method.
    states : {'all', 'last'}
        Which states to return.

    Returns
    -------
    casadi.Function
        ``(dx0, P) -> (loads (6, n_t), hub motion (6, n_t), pitch (2, n_t), states)``.
    """
    funs, motion_fn = shaped_functions(model, family)
    compiled = funs.compiled
    key = (family, compiled, float(t[0]), t.size, hash(t.tobytes()), rtol, atol, max_num_steps, method,
           states)
    G = model._integrators.get(key)
    if G is not None:
        return G
    tag = _tag(family)
    n, nt = model.n_states, t.size
    nq = ShapedMotion.n_values(family)
    dx0 = ca.MX.sym("dx0", n)
    P = ca.MX.sym("P", n + N_PARAMS + nq)
    xt, p, q = P[:n], P[n:n + N_PARAMS], P[n + N_PARAMS:]
    tg = ca.DM(t).T
    if n:
        opts = {"reltol": rtol, "abstol": atol, "max_num_steps": int(max_num_steps),
                "linear_multistep_method": method}
        F = ca.integrator("sim", "cvodes", funs.get(f"dae_{tag}"), float(t[0]), t, opts)
        X = ca.repmat(xt, 1, nt) + F(x0=dx0, p=P)["xf"]
    else:
        X = ca.MX(0, nt)
    loads = funs.get(f"loads_{tag}").map(nt)(X, tg, ca.repmat(p, 1, nt), ca.repmat(q, 1, nt))
    motion = motion_fn.map(nt)(tg, ca.repmat(q, 1, nt))
    n_c = len(PITCH_INPUTS)
    pitch = motion[18:18 + n_c, :] if family == FAMILY_PITCH else ca.MX.zeros(n_c, nt)
    kept = X if states == "all" else X[:, nt - 1]
    G = ca.Function("simulate_grid", [dx0, P], [loads, motion[:6, :], pitch, kept])
    if len(model._integrators) >= INTEGRATOR_CACHE_SIZE:
        model._integrators.pop(next(iter(model._integrators)))
    model._integrators[key] = G
    return G
