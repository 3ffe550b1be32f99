"""Checked settings of a margin optimisation (:func:`margin_settings`): every argument of
:func:`whirlrom.design.optimize_margins` validated without computing anything, so that the
command line can refuse a bad ``[optimize]`` table before any work."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from .. import _validation as v
from .variables import DesignVariable, design_variables

__all__ = ["MarginSettings", "margin_settings"]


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


@dataclass(frozen=True, eq=False)
class MarginSettings:
    """The checked settings of a margin optimisation (:func:`margin_settings`).

    Parameters
    ----------
    variables : tuple of DesignVariable
        The resolved design variables.
    objective : callable
        ``f(values) -> float``, values in the variables' order and units.
    gradient : callable
        ``grad(values) -> ndarray[n_variables]``.
    max_operating_speed : float
        rad/s.
    max_speed : float
        Upper end of the constrained range, ``speed_margin * max_operating_speed``, rad/s.
    min_speed : float
        Lower end of the constrained range, rad/s.
    min_damping_ratio : float
        Required damping ratio over the range.
    floor : float or None
        Required damping ratio of the damping floor (``g / 2``).
    floor_max_speed : float
        Upper end of the floor, rad/s.
    n_speeds : int
        Speeds of the constraint grid.
    n_modes : int
        Least-margin eigenvalues constrained per speed (before the cap by the coupled system).
    n_modes_given : bool
        Whether ``n_modes`` was given (else it is capped by the number of coupled eigenvalues).
    aggregation : str
        ``'none'`` or ``'ks'``.
    ks_rho : float
        KS parameter.
    hub : str
        ``'rom'`` or ``'exact'``.
    max_exchanges, n_starts, seed : int
        Exchange steps, solver starts, seed of the screen.
    verify : bool
        Run the verification sweep.
    n_verify : int
        Its speeds.
    """

    variables: tuple
    objective: Callable
    gradient: Callable
    max_operating_speed: float
    max_speed: float
    min_speed: float
    min_damping_ratio: float
    floor: float | None
    floor_max_speed: float
    n_speeds: int
    n_modes: int
    n_modes_given: bool
    aggregation: str
    ks_rho: float
    hub: str
    max_exchanges: int
    n_starts: int
    seed: int
    verify: bool
    n_verify: int


def margin_settings(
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
    max_exchanges: int = 3,
    n_starts: int = 1,
    seed: int = 0,
    verify: bool = True,
    n_verify: int = 61,
) -> MarginSettings:
    """Check the settings of :func:`optimize_margins` without computing anything (no hub
    model, no eigenvalue): what the command line checks before any work.

    Parameters
    ----------
    case : WhirlCase
        The case.
    variables : mapping
        Design variables (see :func:`optimize_margins`).
    objective : 'sum', mapping or callable
        The objective (see :func:`optimize_margins`).
    max_operating_speed : float, optional
        rad/s (default: ``case.nominal_rotor_speed``).
    speed_margin : float
        Factor on the maximum operating speed (>= 1).
    min_speed : float, optional
        rad/s, below ``speed_margin * max_operating_speed``.
    min_damping_ratio : float
        In [-1, 1).
    damping_floor_g : float, optional
        In [0, 2).
    floor_max_speed : float, optional
        rad/s, in ``[min_speed, speed_margin * max_operating_speed]``.
    n_speeds : int
        >= 2.
    n_modes : int, optional
        >= 1.
    aggregation : {'none', 'ks'}
        Constraint aggregation.
    ks_rho : float
        > 0.
    hub : {'rom', 'exact'}
        Hub model of the constraints.
    max_exchanges : int
        >= 0.
    n_starts : int
        >= 1.
    seed : int
        >= 0.
    verify : bool
        Run the verification sweep.
    n_verify : int
        >= 3.

    Returns
    -------
    MarginSettings

    Raises
    ------
    ValueError, TypeError
        Naming the argument, its value and the valid range (unknown design parameters list the
        valid names; empty bounds give both bounds).
    """
    from ..studies.case import WhirlCase

    if not isinstance(case, WhirlCase):
        raise TypeError(f"case must be a WhirlCase, got {type(case).__name__}")
    dvs = design_variables(case.structure, variables, case.propeller)
    f_fn, grad_fn = _objective_fn(objective, dvs, case.structure)
    if max_operating_speed is None:
        max_operating_speed = case.nominal_rotor_speed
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
    n_dofs = int(np.asarray(case.structure.M).shape[0])
    if not isinstance(verify, bool):
        raise TypeError(f"verify must be True or False, got {verify!r}")
    return MarginSettings(
        variables=dvs,
        objective=f_fn,
        gradient=grad_fn,
        max_operating_speed=om_max,
        max_speed=upper,
        min_speed=lo_speed,
        min_damping_ratio=zmin,
        floor=floor,
        floor_max_speed=floor_top,
        n_speeds=v.integer("n_speeds", n_speeds, low=2),
        n_modes=2 * n_dofs if n_modes is None else v.integer("n_modes", n_modes, low=1),
        n_modes_given=n_modes is not None,
        aggregation=v.choice("aggregation", aggregation, ("none", "ks")),
        ks_rho=v.real_scalar("ks_rho", ks_rho, low=0.0, low_open=True),
        hub=v.choice("hub", hub, ("rom", "exact")),
        max_exchanges=v.integer("max_exchanges", max_exchanges, low=0),
        n_starts=v.integer("n_starts", n_starts, low=1),
        seed=v.integer("seed", seed, low=0),
        verify=verify,
        n_verify=v.integer("n_verify", n_verify, low=3),
    )

