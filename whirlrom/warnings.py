"""Warning categories, so that users can filter whirlrom's advice by kind."""

from __future__ import annotations

__all__ = [
    "WhirlromWarning",
    "IdentificationWarning",
    "FitWarning",
    "StabilityWarning",
    "AssumptionWarning",
    "ConditioningWarning",
]


class WhirlromWarning(UserWarning):
    """Base class of all whirlrom warnings."""


class IdentificationWarning(WhirlromWarning):
    """An identification record is too short, leaks, or is not in the linear range."""


class FitWarning(WhirlromWarning):
    """A rational fit did not reach the requested accuracy."""


class StabilityWarning(WhirlromWarning):
    """An isolated model is unstable where the method assumes stability."""


class AssumptionWarning(WhirlromWarning):
    """A modelling assumption of the method does not hold (e.g. N < 3 blades)."""


class ConditioningWarning(WhirlromWarning):
    """A matrix is so ill-conditioned that results lose many significant digits (e.g. a mass
    matrix with a condition number above 1e8)."""
