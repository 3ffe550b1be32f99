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
config
    The ``[optimize]`` table of a TOML run file and the function the command line calls.
"""

from __future__ import annotations

from .certify import BoxCertificate, SampledBox, certify_box, largest_certified_box, sample_box, vertex_set
from .config import read_optimize_table, run_optimize
from .hub_family import HubDerivative, PerSpeedHubs, ScaledHub, hub_family, obeys_similarity
from .optimize import MarginOptimum, Verification, optimize_margins, verify_design
from .parameters import StructuralParameter, StructureDerivative, design_parameters, parameter
from .sensitivity import (
    EigenSensitivity,
    eigenvalue_sensitivity,
    rotor_speed_sensitivity,
    speed_sensitivity,
    state_matrix_derivative,
)

__all__ = [
    "BoxCertificate",
    "EigenSensitivity",
    "MarginOptimum",
    "SampledBox",
    "Verification",
    "certify_box",
    "largest_certified_box",
    "optimize_margins",
    "read_optimize_table",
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
