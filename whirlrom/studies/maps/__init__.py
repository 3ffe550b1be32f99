"""Stability maps over structural and operating parameters (the transfer-matrix method's
parameter studies): :func:`stability_map` and its result :class:`StabilityMap`
(``docs/maps.md``)."""

from __future__ import annotations

from .compute import stability_map
from .parameters import MapParameter, design_value, map_parameters
from .points import METHODS
from .result import GridCrossing, StabilityMap

__all__ = ["stability_map", "StabilityMap", "GridCrossing", "MapParameter", "map_parameters", "design_value",
           "METHODS"]
