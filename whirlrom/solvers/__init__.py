"""Flutter solvers: mode tracking, pk-, g- and cFRF methods on any frequency-response hub model,
Floquet analysis, modal identification. Every modal solver returns :class:`whirlrom.modes.Modes`."""

from __future__ import annotations

from .cfrf import cfrf_modes, coupled_frf
from .g_method import g_method
from .generalised_aero import FrequencyResponse, GeneralisedAero, generalised_aero_matrix
from .modal_id import ModalIdResult, era, matrix_pencil
from .pk import PKSweepResult, in_vacuo_modes, pk_solve, pk_sweep
from .tracking import TrackedModes, assign_modes, assignment_cost, mac, track_modes

__all__ = [
    "mac", "assignment_cost", "assign_modes", "track_modes", "TrackedModes",
    "FrequencyResponse", "GeneralisedAero", "generalised_aero_matrix", "in_vacuo_modes",
    "PKSweepResult", "pk_solve", "pk_sweep",
    "g_method", "coupled_frf", "cfrf_modes",
    "ModalIdResult", "matrix_pencil", "era",
]
