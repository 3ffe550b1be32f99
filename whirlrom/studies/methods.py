"""The registry of sweep methods: how each method solves the coupled modes at one rotor speed.

A sweep method is a function ``solve(ctx, rotor_speed, options) -> Modes`` with properties
(:class:`SweepMethod`): whether it works on the context's identified spectra and its default
flutter-speed tolerance. :func:`whirlrom.flutter_sweep` and :func:`whirlrom.studies.sweep.solve_point`
look methods up by name here; the built-in ones are registered on import, a user adds one with
:func:`register_method`.

Built-in methods (see :mod:`whirlrom.studies.sweep`): ``rom``, ``pk``, ``g``, ``cfrf`` (on the
identified spectra), ``exact``, ``floquet``, ``houbolt_reed``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import _validation as v
from ..modes import Modes

__all__ = [
    "METHODS", "SweepMethod", "register_method", "unregister_method", "registered_methods",
    "get_method",
]

METHODS = ("rom", "pk", "g", "cfrf", "exact", "floquet", "houbolt_reed")
"""The built-in sweep methods (all registered methods: :func:`registered_methods`)."""
# default relative tolerance of flutter rotor speeds: each step of an identification-based
# method identifies the spectra anew, and their accuracy (~1e-5) bounds what a tighter
# tolerance could mean
_SPECTRA_RTOL = 1e-6
_MODEL_RTOL = 1e-8


@dataclass(frozen=True)
class SweepMethod:
    """A registered sweep method.

    Parameters
    ----------
    name : str
        Name used in ``flutter_sweep(case, name)``.
    solve : callable
        ``solve(ctx, rotor_speed, options) -> Modes``: the coupled modes at one rotor speed
        (rad/s) of ``ctx.case``, with the method's keyword ``options`` (a dict, possibly empty).
    uses_spectra : bool
        Whether the method works on the identified spectra of the context (``ctx.spectra``):
        its flutter points then default to the looser tolerance of identified spectra, and
        ``flutter_sweep(..., reuse_identified=True)`` may narrow their brackets with rotor
        speeds whose spectra are identified already.
    flutter_rtol : float
        Default relative tolerance of its flutter rotor speeds.
    description : str
        One line for listings.
    """

    name: str
    solve: Callable
    uses_spectra: bool = False
    flutter_rtol: float = _MODEL_RTOL
    description: str = ""


_REGISTRY: dict[str, SweepMethod] = {}


def register_method(name: str, solve: Callable, *, uses_spectra: bool = False,
                    flutter_rtol: float | None = None, description: str = "",
                    replace: bool = False) -> SweepMethod:
    """Register a sweep method under ``name`` (usable by :func:`whirlrom.flutter_sweep` and
    :func:`whirlrom.studies.sweep.solve_point`).

    Parameters
    ----------
    name : str
        Method name (non-empty).
    solve : callable
        ``solve(ctx, rotor_speed, options) -> whirlrom.modes.Modes``: the coupled modes of
        ``ctx.case`` at ``rotor_speed`` (rad/s; the airspeed follows the case's advance ratio,
        ``ctx.case.operating_point(rotor_speed)``), with the method's keyword ``options``
        (dict). It may return every root; the sweep keeps those with ``Im lambda > 0``. Use
        ``ctx.model``, ``ctx.spectra(rotor_speed)``, ``ctx.rom(rotor_speed)`` for shared,
        cached models.
    uses_spectra : bool
        The method works on ``ctx.spectra`` (identified spectra): its flutter points use the
        default tolerance 1e-6 (and, with ``flutter_sweep(..., reuse_identified=True)``,
        bracket with already identified speeds).
    flutter_rtol : float, optional
        Default relative tolerance of its flutter rotor speeds (default 1e-6 with
        ``uses_spectra``, else 1e-8).
    description : str
        One line for listings.
    replace : bool
        Allow replacing a registered method of the same name.

    Returns
    -------
    SweepMethod

    Raises
    ------
    ValueError
        ``name`` is registered already (and not ``replace``) or empty.
    TypeError
        ``solve`` is not callable.

    Examples
    --------
    A method that reuses the exact path but keeps only the structural modes::

        def structural_exact(ctx, rotor_speed, options):
            return get_method("exact").solve(ctx, rotor_speed, options).structural()

        register_method("exact-structural", structural_exact)
        sweep = whirlrom.flutter_sweep(case, "exact-structural")
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"name must be a non-empty string, got {name!r}")
    if not callable(solve):
        raise TypeError(f"solve must be callable (ctx, rotor_speed, options) -> Modes, got {solve!r}")
    if name in _REGISTRY and not replace:
        raise ValueError(f"a sweep method {name!r} is registered already; pass replace=True to replace it")
    rtol = (_SPECTRA_RTOL if uses_spectra else _MODEL_RTOL) if flutter_rtol is None else flutter_rtol
    rtol = v.real_scalar("flutter_rtol", rtol, low=0.0, low_open=True)
    entry = SweepMethod(name=name, solve=solve, uses_spectra=bool(uses_spectra), flutter_rtol=rtol,
                        description=str(description))
    _REGISTRY[name] = entry
    return entry


def unregister_method(name: str) -> None:
    """Remove a user method from the registry (built-in methods cannot be removed).

    Parameters
    ----------
    name : str
        A registered method name.
    """
    get_method(name)
    if name in METHODS:
        raise ValueError(f"{name!r} is a built-in method and cannot be removed")
    del _REGISTRY[name]


def registered_methods() -> tuple[str, ...]:
    """Names of the registered sweep methods (built-in ones first)."""
    return tuple(_REGISTRY)


def get_method(name: str) -> SweepMethod:
    """The registered method ``name``.

    Parameters
    ----------
    name : str
        Method name.

    Raises
    ------
    ValueError
        Unknown name (the message lists the registered methods).
    """
    if not isinstance(name, str) or name not in _REGISTRY:
        raise ValueError(f"method must be one of the registered sweep methods {registered_methods()}, "
                         f"got {name!r} (add one with whirlrom.studies.sweep.register_method)")
    return _REGISTRY[name]


def _solve_exact(ctx, rotor_speed, options) -> Modes:
    from ..coupling import CoupledSystem

    op = ctx.case.operating_point(rotor_speed)
    # the linearised propeller names its flap modes itself (mode-namer hook)
    return CoupledSystem(ctx.case.structure, ctx.model.linearize(op), op).modes()


def _solve_floquet(ctx, rotor_speed, options) -> Modes:
    from ..solvers.floquet import floquet_analysis

    return floquet_analysis(ctx.coupled_model, ctx.case.operating_point(rotor_speed), **options)


def _solve_houbolt_reed(ctx, rotor_speed, options) -> Modes:
    from ..coupling import CoupledSystem
    from ..identification.houbolt_reed import houbolt_reed

    case = ctx.case
    op = case.operating_point(rotor_speed)
    # the classical counterpart of the case's aerodynamics: Theodorsen-corrected for Wagner,
    # plain quasi-steady for a quasi-steady case (unless asked otherwise)
    hr = houbolt_reed(case.propeller, op, theodorsen=options.get("theodorsen", case.aero.unsteady))
    # rigid-blade derivatives: no blade modes to name, only what the structure sees is kept
    return _seen_by_structure(CoupledSystem(case.rigid_structure, hr, op).modes(), case, blade=False)


def _solve_rom(ctx, rotor_speed, options) -> Modes:
    from ..coupling import CoupledSystem

    case = ctx.case
    op = case.operating_point(rotor_speed)
    ms = CoupledSystem(case.structure, ctx.parametric_rom(rotor_speed), op).modes()
    return _seen_by_structure(ms, case)


def _solve_pk(ctx, rotor_speed, options) -> Modes:
    from ..solvers.pk import pk_solve

    case = ctx.case
    op = case.operating_point(rotor_speed)
    return _seen_by_structure(pk_solve(case.structure, ctx.spectra(rotor_speed), op, **options), case)


def _solve_g(ctx, rotor_speed, options) -> Modes:
    from ..solvers.g_method import g_method

    case = ctx.case
    opts = dict(options)
    tm = ctx.spectra(rotor_speed)
    if "omega" not in opts:
        # structural roots only: sweep up to 2.5x the highest in-vacuo frequency (the
        # first-order expansion locks on to the propeller poles inside H above that;
        # those modes are the cFRF method's)
        from ..solvers.pk import in_vacuo_modes

        w_max = min(2.5 * float(np.max(np.abs(in_vacuo_modes(case.structure, rotor_speed)[0]))), tm.omega[-1])
        opts["omega"] = tm.omega[tm.omega <= w_max]
    return _seen_by_structure(g_method(case.structure, tm, case.operating_point(rotor_speed), **opts), case)


def _solve_cfrf(ctx, rotor_speed, options) -> Modes:
    from ..solvers.cfrf import cfrf_modes

    case = ctx.case
    ms = cfrf_modes(case.structure, ctx.spectra(rotor_speed), case.operating_point(rotor_speed), **options)
    return _seen_by_structure(ms.oscillatory(), case)


register_method("rom", _solve_rom, uses_spectra=True,
                description="identified spectra -> rational ROM -> ROM-augmented eigenproblem")
register_method("pk", _solve_pk, uses_spectra=True, description="pk-method on the identified spectra")
register_method("g", _solve_g, uses_spectra=True, description="g-method on the identified spectra")
register_method("cfrf", _solve_cfrf, uses_spectra=True,
                description="vector fit of the coupled FRF on the identified spectra")
register_method("exact", _solve_exact, description="exact coupled linearisation (eigenproblem)")
register_method("floquet", _solve_floquet, description="Floquet analysis of the periodic coupled model")
register_method("houbolt_reed", _solve_houbolt_reed,
                description="Houbolt-Reed derivatives with the blades' inertia on the structure")


def _seen_by_structure(c: Modes, case, *, blade: bool = True) -> Modes:
    """Methods without blade states: the modes the structure sees, their propeller modes named
    by the blade from the hub motion (the rule every method shares,
    :mod:`whirlrom.coupling.mode_names`; the exact and Floquet methods apply it themselves).

    A mode the structure does not see (no residue in the structural receptance) is a pole of
    the method's own realisation, e.g. a ROM pole the structure neither excites nor sees: it is
    dropped (it would otherwise be listed twice next to the coupled copy of the same pole)."""
    from ..coupling import mode_names

    sigma = np.asarray(c.diagnostics["structural_share"], complex)
    c = c.take(np.flatnonzero(np.abs(sigma) >= mode_names.VISIBLE_MIN))
    if not blade:
        return c
    p = case.propeller
    return c.replace_labels(mode_names.name_modes(
        c.labels, c.eigenvalues, c.shapes, c.diagnostics["structural_share"], case.structure,
        namer=p.blade, radius=p.tip_radius))
