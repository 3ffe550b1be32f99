"""Design variables of a margin optimisation: bounded structural parameters, optionally tied.

A variable sets one structural parameter (:mod:`whirlrom.structure.parameters`) or several to the
same value (tied, e.g. the pitch and yaw stiffness of an isotropic pylon). The optimiser works
on a scaled variable in [0, 1], logarithmic for positive bounds spanning more than a decade.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from .. import _validation as v
from ..structure.parameters import StructuralParameter, design_parameters, parameter

__all__ = ["DesignVariable", "design_variables"]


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
