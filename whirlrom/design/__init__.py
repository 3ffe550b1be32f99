"""Design on the coupled model: eigenvalue sensitivities, stability-margin optimisation and
certified stable regions (``docs/design.md``).

Modules
-------
parameters
    Structural design parameters (names, values, exact derivatives of the structural matrices).
hub_family
    Hub models along the constant-advance line: the exact rotor-speed similarity of rigid
    blades, or one model per speed.
sensitivity
    ``d lambda / d p`` from left and right eigenvectors of the ROM-augmented state matrix, and
    ``d lambda / d Omega`` along the constant-advance line.
"""

from __future__ import annotations

from .hub_family import HubDerivative, PerSpeedHubs, ScaledHub, hub_family, obeys_similarity
from .parameters import StructuralParameter, StructureDerivative, design_parameters, parameter
from .sensitivity import (
    EigenSensitivity,
    eigenvalue_sensitivity,
    rotor_speed_sensitivity,
    speed_sensitivity,
    state_matrix_derivative,
)

__all__ = [
    "EigenSensitivity",
    "HubDerivative",
    "PerSpeedHubs",
    "ScaledHub",
    "StructuralParameter",
    "StructureDerivative",
    "design_parameters",
    "eigenvalue_sensitivity",
    "hub_family",
    "obeys_similarity",
    "parameter",
    "rotor_speed_sensitivity",
    "speed_sensitivity",
    "state_matrix_derivative",
]
