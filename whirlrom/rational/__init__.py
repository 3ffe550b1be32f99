"""Rational matrix approximation: vector fitting, Roger and minimum-state RFAs, realisation.

All fits share one interface (:class:`RationalModel`): ``poles``, ``residues``,
``polynomial``, ``evaluate(s)`` and ``to_state_space()`` (a real
:class:`~whirlrom.hub_model.HubStateSpace`), so a reduced-order model can be built from any of
them (:func:`to_hub_state_space`).
"""

from __future__ import annotations

from .minimum_state import MinimumStateResult, minimum_state_fit
from .realization import RationalModel, realize, to_hub_state_space
from .roger import RogerResult, roger_fit
from .vector_fit import VectorFitIteration, VectorFitResult, starting_poles, vector_fit

__all__ = [
    "vector_fit", "VectorFitResult", "VectorFitIteration", "starting_poles",
    "roger_fit", "RogerResult", "minimum_state_fit", "MinimumStateResult",
    "realize", "RationalModel", "to_hub_state_space",
]

from .rom import FitAccuracy, PoleTable, PropellerROM, fit_rom  # noqa: E402

__all__ += ["fit_rom", "PropellerROM", "FitAccuracy", "PoleTable"]

from .parametric import (  # noqa: E402
    InterpolatedROM,
    SimilarityROM,
    build_parametric_rom,
    scale_to_speed,
)

__all__ += ["scale_to_speed", "SimilarityROM", "InterpolatedROM", "build_parametric_rom"]
