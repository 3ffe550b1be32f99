"""whirlrom: propeller whirl-flutter analysis with identified hub transfer matrices.

Pipeline: propeller model (:mod:`whirlrom.model`) -> identification
(:mod:`whirlrom.identification`) -> rational approximation (:mod:`whirlrom.rational`) ->
structure and coupling (:mod:`whirlrom.structure`, :mod:`whirlrom.coupling`) -> solvers
(:mod:`whirlrom.solvers`) -> studies (:mod:`whirlrom.studies`).
"""

from __future__ import annotations

from . import reference
from ._threads import limit_blas_threads
from ._version import __version__
from .coupling import CoupledSystem
from .hub_model import ControlStateSpace, HubStateSpace
from .identification import (
    Harmonic,
    HouboltReedDerivatives,
    Pulse,
    RoddenRoseCoefficients,
    houbolt_reed,
    identify,
)
from .io import WhirlromFileError
from .labels import HUB_DOFS, HUB_LOADS
from .model import LinearPropeller, PropellerModel, SimulationResult, TrimResult
from .modes import Modes
from .propeller import FlapBlade, OperatingPoint, Propeller, RigidBlade
from .rational import PropellerROM, fit_rom
from .solvers import era, g_method, mac, matrix_pencil, pk_solve, pk_sweep, track_modes
from .structure import ModalStructure, Pylon2DOF
from .studies.case import WhirlCase
from .studies.maps import StabilityMap, stability_map
from .studies.sweep import (
    FlutterPoint,
    FlutterSweep,
    SweepContext,
    flutter_sweep,
    register_method,
    registered_methods,
)
from .transfer_matrix import SpectrumError, TransferMatrix

__all__ = [
    "__version__",
    "limit_blas_threads",
    "reference",
    "HubStateSpace",
    "ControlStateSpace",
    "Modes",
    "HUB_DOFS",
    "HUB_LOADS",
    "Propeller",
    "RigidBlade",
    "FlapBlade",
    "OperatingPoint",
    "PropellerModel",
    "LinearPropeller",
    "TrimResult",
    "SimulationResult",
    "TransferMatrix",
    "SpectrumError",
    "WhirlromFileError",
    "houbolt_reed",
    "HouboltReedDerivatives",
    "RoddenRoseCoefficients",
    "identify",
    "Pulse",
    "Harmonic",
    "fit_rom",
    "PropellerROM",
    "plot_spectra",
    "plot_sweep",
    "Pylon2DOF",
    "ModalStructure",
    "CoupledSystem",
    "pk_solve",
    "pk_sweep",
    "g_method",
    "track_modes",
    "mac",
    "matrix_pencil",
    "era",
    "WhirlCase",
    "flutter_sweep",
    "FlutterSweep",
    "FlutterPoint",
    "SweepContext",
    "register_method",
    "registered_methods",
    "stability_map",
    "StabilityMap",
]

_LAZY = {
    "plot_spectra": ("whirlrom.plotting", "plot_spectra"),
    "plot_sweep": ("whirlrom.plotting", "plot_sweep"),
}


def __getattr__(name):
    # plotting pulls in matplotlib: import it only when asked for
    if name in _LAZY:
        import importlib

        mod, attr = _LAZY[name]
        return getattr(importlib.import_module(mod), attr)
    raise AttributeError(f"module 'whirlrom' has no attribute {name!r}")
