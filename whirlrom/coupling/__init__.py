"""Coupling of structures with linear propeller hub models (ROM-augmented eigenproblem)."""

from __future__ import annotations

from .coupled_system import (
    LOAD_OF_DOF,
    CoupledSystem,
    HubConnection,
    connect_hub,
    resolve_hub_model,
    whirl_ratio,
)

__all__ = [
    "CoupledSystem", "HubConnection", "connect_hub", "resolve_hub_model",
    "LOAD_OF_DOF", "whirl_ratio",
]
