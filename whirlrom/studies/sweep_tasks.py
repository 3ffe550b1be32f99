"""The work of a rotor-speed sweep as plain, picklable tasks (for :mod:`whirlrom.parallel`).

* :class:`SweepPointTask` solves one sweep point with one method (returns the modes, and for
  the methods on identified spectra the spectra and ROM it made, so that the caller's
  :class:`~whirlrom.studies.sweep.SweepContext` can reuse them);
* :class:`NodeTask` identifies the spectra of one node of a parametric ROM (on a band
  ``band_factor`` times wider than the case's) and fits its ROM.

Each worker process keeps one :class:`~whirlrom.studies.sweep.SweepContext` per case (models
and compiled code are built once per process); the results do not depend on which process
computed them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..modes import Modes
from .case import WhirlCase

__all__ = [
    "SweepPointTask",
    "SweepPointResult",
    "run_sweep_point",
    "NodeTask",
    "run_node_task",
    "node_excitation",
    "node_omega",
]

_CONTEXTS: dict = {}


def _context(case: WhirlCase):
    """This process's context of ``case`` (identification-only: no parametric model inside a
    worker, which computes exactly what it is asked)."""
    from .sweep import SweepContext

    try:
        ctx = _CONTEXTS.get(case)
    except TypeError:  # an unhashable field: no reuse
        return SweepContext(case, parametric=False)
    if ctx is None:
        if len(_CONTEXTS) > 8:
            _CONTEXTS.clear()
        ctx = _CONTEXTS[case] = SweepContext(case, parametric=False)
    return ctx


@dataclass(frozen=True)
class SweepPointTask:
    """One sweep point.

    Parameters
    ----------
    case : WhirlCase
        The case.
    method : SweepMethod
        The registered method (carried whole, so that a user's method runs in workers too
        when its solve function is importable).
    rotor_speed : float
        rad/s.
    options : tuple of (str, object)
        Method options as sorted item pairs.
    """

    case: WhirlCase
    method: object
    rotor_speed: float
    options: tuple = ()


@dataclass(frozen=True)
class SweepPointResult:
    """What a :class:`SweepPointTask` returns.

    Parameters
    ----------
    modes : Modes
        The ``Im lambda > 0`` modes.
    spectra : TransferMatrix or None
        Identified spectra (methods on identified spectra).
    rom : PropellerROM or None
        The ROM (method ``rom``).
    """

    modes: Modes
    spectra: object = None
    rom: object = None


def run_sweep_point(task: SweepPointTask) -> SweepPointResult:
    """Solve a :class:`SweepPointTask` in this process.

    Parameters
    ----------
    task : SweepPointTask
        The point.
    """
    from .methods import _REGISTRY
    from .sweep import solve_point

    entry = task.method
    if _REGISTRY.get(entry.name) is not entry and entry.name not in _REGISTRY:
        _REGISTRY[entry.name] = entry  # a user's method, registered in the caller's process
    ctx = _context(task.case)
    modes = solve_point(ctx, entry.name, task.rotor_speed, dict(task.options))
    key = float(task.rotor_speed)
    return SweepPointResult(modes=modes, spectra=ctx._spectra.get(key), rom=ctx._roms.get(key))


def node_omega(case: WhirlCase, band_factor: float) -> np.ndarray:
    """Frequency grid of a parametric ROM's node: the case's spacing over ``band_factor``
    times its band, rad/s.

    Parameters
    ----------
    case : WhirlCase
        The case.
    band_factor : float
        Band extension (>= 1).
    """
    n = int(math.ceil((case.n_frequencies - 1) * band_factor - 1e-9)) + 1
    top = 2.0 * math.pi * case.band_hz * (n - 1) / (case.n_frequencies - 1)
    return np.linspace(0.0, top, n)


def node_excitation(case: WhirlCase, band_factor: float):
    """The pulse of a node identification: the case's excitation with the band widened.

    Parameters
    ----------
    case : WhirlCase
        The case.
    band_factor : float
        Band extension (>= 1).
    """
    from dataclasses import replace

    from ..identification import Pulse

    exc = case.excitation if case.excitation is not None else Pulse(f_max_hz=case.band_hz)
    top = float(node_omega(case, band_factor)[-1]) / (2.0 * math.pi)
    return replace(exc, f_max_hz=max(exc.f_max_hz, top))


@dataclass(frozen=True)
class NodeTask:
    """Identify and fit one node of a parametric ROM.

    Parameters
    ----------
    case : WhirlCase
        The case.
    rotor_speed : float
        rad/s.
    band_factor : float
        Band extension of the node's identification.
    n_poles : int, optional
        Order of the fit (None: the case's order search).
    initial_poles : tuple of complex, optional
        Starting poles of the fit, 1/s.
    """

    case: WhirlCase
    rotor_speed: float
    band_factor: float = 1.0
    n_poles: int | None = None
    initial_poles: tuple | None = None


def run_node_task(task: NodeTask):
    """Identify and fit one node (a :class:`~whirlrom.rational.PropellerROM`).

    Parameters
    ----------
    task : NodeTask
        The node.
    """
    ctx = _context(task.case)
    return ctx.node_rom(
        task.rotor_speed, task.band_factor, n_poles=task.n_poles, initial_poles=task.initial_poles
    )
