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
optimize
    Stability-margin optimisation (IPOPT through CasADi) with an independent verification.
certify
    Certified stable regions: Lyapunov LMIs (cvxpy) on the vertices of a stiffness box.
settings
    The checked settings of a margin optimisation (what the command line checks before work).
config
    The optimisation of a TOML run file's ``[optimize]`` table (what ``whirlrom optimize``
    calls); the table's schema is :mod:`whirlrom.config`'s.
"""

from __future__ import annotations

from ..structure.parameters import StructuralParameter, StructureDerivative, design_parameters, parameter
from .certify import BoxCertificate, SampledBox, certify_box, largest_certified_box, sample_box, vertex_set
from .config import run_optimize
from .hub_family import HubDerivative, PerSpeedHubs, ScaledHub, hub_family, obeys_similarity
from .optimize import MarginOptimum, Verification, optimize_margins, verify_design
from .sensitivity import (
    EigenSensitivity,
    eigenvalue_sensitivity,
    rotor_speed_sensitivity,
    speed_sensitivity,
    state_matrix_derivative,
)
from .settings import MarginSettings, margin_settings

__all__ = [
    "BoxCertificate",
    "EigenSensitivity",
    "MarginOptimum",
    "MarginSettings",
    "SampledBox",
    "Verification",
    "certify_box",
    "largest_certified_box",
    "margin_settings",
    "optimize_margins",
    "run_optimize",
    "sample_box",
    "verify_design",
    "vertex_set",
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
