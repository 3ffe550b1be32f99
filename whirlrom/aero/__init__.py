"""Aerodynamics of the propeller strips: the strip models (:mod:`whirlrom.aero.strip`:
:class:`Wagner`, :class:`QuasiSteady` and the :class:`AeroModel` interface) and the
two-dimensional unsteady functions they rest on, Theodorsen's function and R. T. Jones's
approximation of Wagner's function (:mod:`whirlrom.aero.theodorsen`)."""

from .strip import (
    AERO_SHORTHANDS,
    AeroModel,
    QuasiSteady,
    RotorLoads,
    StripFlow,
    StripLoads,
    Wagner,
    aero_model,
    quasi_steady_angle,
    strip_force,
)
from .theodorsen import (
    JONES_A1,
    JONES_A2,
    JONES_B1,
    JONES_B2,
    jones_lift_deficiency,
    theodorsen,
    wagner_jones,
)

__all__ = [
    "theodorsen", "jones_lift_deficiency", "wagner_jones",
    "JONES_A1", "JONES_A2", "JONES_B1", "JONES_B2",
    "AeroModel", "Wagner", "QuasiSteady", "aero_model", "AERO_SHORTHANDS",
    "StripFlow", "StripLoads", "RotorLoads", "strip_force", "quasi_steady_angle",
]
