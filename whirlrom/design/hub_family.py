"""Hub models along the constant-advance-ratio line: rotor-speed similarity and per-speed models.

For rigid blades (with or without mass) and strip aerodynamics whose time scales are set by the
flow (quasi-steady, Wagner), the hub transfer matrix at constant advance ratio and density obeys
the exact similarity (``docs/design.md#rotor-speed-similarity``)

    H(s; Omega) = r^2 H(s / r; Omega_0),    r = Omega / Omega_0.

A state-space hub model ``x' = A x + B0 u + B1 u' + B2 u''``, ``y = C x + D0 u + D1 u' + D2 u''``
at ``Omega_0`` then gives the model at ``Omega`` as

    A -> r A,   B0, B1, B2 -> r^3 B0, r^2 B1, r B2,   C -> C,   D0, D1, D2 -> r^2 D0, r D1, D2,

(one realisation of ``r^2 H(s / r)``; :func:`whirlrom.rational.scale_to_speed`, the package's
one implementation of the law, does the scaling here), and its rotor-speed derivative at ``r = 1`` is
``dA = A / Omega``, ``dB = (3 B0, 2 B1, B2) / Omega``, ``dD = (2 D0, D1, 0) / Omega``.

A :class:`HubFamily` hands out the hub model at any rotor speed of the line and, where it is
exact, its derivative: :class:`ScaledHub` from one model by similarity, :class:`PerSpeedHubs`
from a model per speed (identified ROMs or exact linearisations) whose speed derivative is
taken by differences of the coupled eigenvalues (:func:`whirlrom.design.speed_sensitivity`).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import _validation as v
from ..hub_model import HubStateSpace
from ..propeller import OperatingPoint

__all__ = [
    "HubDerivative",
    "HubFamily",
    "ScaledHub",
    "PerSpeedHubs",
    "hub_family",
    "obeys_similarity",
    "scale_hub",
    "similarity_derivative",
]

logger = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class HubDerivative:
    """Derivative of a hub model's matrices with respect to one scalar (e.g. the rotor speed).

    Parameters
    ----------
    dA : ndarray, shape (n, n)
        Derivative of the state matrix.
    dB : ndarray, shape (3, n, m)
        Derivatives of ``B0, B1, B2``.
    dC : ndarray, shape (p, n)
        Derivative of the output matrix.
    dD : ndarray, shape (3, p, m)
        Derivatives of ``D0, D1, D2``.
    """

    dA: np.ndarray
    dB: np.ndarray
    dC: np.ndarray
    dD: np.ndarray

    def __post_init__(self):
        for name in ("dA", "dB", "dC", "dD"):
            object.__setattr__(self, name, v.frozen_array(getattr(self, name)))


@dataclass(frozen=True, eq=False)
class _ReferencedHub(HubStateSpace):
    """A hub state space with the operating point it belongs to: what
    :func:`whirlrom.rational.scale_to_speed` reads the reference rotor speed from."""

    operating_point: OperatingPoint | None = None


def _referenced(hub, rotor_speed: float) -> _ReferencedHub:
    """``hub``'s state space referenced to ``rotor_speed`` (rad/s; the airspeed does not enter
    the scaling of a state space)."""
    from ..coupling.coupled_system import resolve_hub_model

    hs = resolve_hub_model(hub)
    return _ReferencedHub(
        hs.A, hs.B, hs.C, hs.D, inputs=hs.inputs, outputs=hs.outputs, states=hs.states,
        mode_namer=hs.mode_namer, operating_point=OperatingPoint(airspeed=0.0, rotor_speed=rotor_speed),
    )


def scale_hub(hub, ratio: float) -> HubStateSpace:
    """The similarity-scaled model ``r^2 H(s / r)`` of ``hub`` (module notes), by
    :func:`whirlrom.rational.scale_to_speed`, the package's one implementation of the law.

    Parameters
    ----------
    hub : HubStateSpace or object with ``hub_state_space()``
        Hub model at the reference speed ``Omega_0``.
    ratio : float
        ``r = Omega / Omega_0`` (> 0).

    Returns
    -------
    HubStateSpace
        Same labels, states and mode namer.
    """
    from ..rational import scale_to_speed

    r = v.real_scalar("ratio", ratio, low=0.0, low_open=True)
    # referenced to 1 rad/s, the target speed is the ratio
    return scale_to_speed(_referenced(hub, 1.0), r)


def similarity_derivative(hub: HubStateSpace, rotor_speed: float) -> HubDerivative:
    """Rotor-speed derivative of ``hub`` along the constant-advance line by similarity.

    Parameters
    ----------
    hub : HubStateSpace
        Hub model at ``rotor_speed``.
    rotor_speed : float
        Its rotor speed, rad/s (> 0).

    Returns
    -------
    HubDerivative
        ``dA = A / Omega``, ``dB = (3 B0, 2 B1, B2) / Omega``, ``dC = 0``,
        ``dD = (2 D0, D1, 0) / Omega`` (per rad/s).
    """
    from ..rational.parametric import similarity_powers

    om = v.real_scalar("rotor_speed", rotor_speed, low=0.0, low_open=True)
    # d/dOmega (Omega / Omega_0)^n X_0 at Omega = Omega_0: n X / Omega
    dA, dB, dC, dD = (similarity_powers(m) / om * np.asarray(x)
                      for m, x in (("A", hub.A), ("B", hub.B), ("C", hub.C), ("D", hub.D)))
    return HubDerivative(dA, dB, dC, dD)


def obeys_similarity(case) -> bool:
    """Whether the rotor-speed similarity holds exactly for ``case``'s propeller model: rigid
    blades (with or without mass) and the built-in strip aerodynamics (quasi-steady or Wagner),
    whose time scales follow the flow. Flap blades (a non-rotating spring) and aerodynamic
    models of other types (e.g. a dynamic-inflow lag with a fixed time constant) do not.

    Parameters
    ----------
    case : WhirlCase
        The case.
    """
    from ..aero.strip import QuasiSteady, Wagner
    from ..blades import RigidBlade

    return type(case.propeller.blade) is RigidBlade and type(case.aero) in (QuasiSteady, Wagner)


class HubFamily:
    """Hub models along a case's constant-advance line (base class).

    Subclasses provide :meth:`at` and, where exact, :meth:`speed_derivative`.
    """

    #: whether :meth:`speed_derivative` is exact (similarity) rather than unavailable
    analytic_speed_derivative: bool = False

    def at(self, rotor_speed: float) -> HubStateSpace:
        """The hub model at ``rotor_speed``.

        Parameters
        ----------
        rotor_speed : float
            Rotor speed, rad/s (> 0).
        """
        raise NotImplementedError

    def speed_derivative(self, rotor_speed: float) -> HubDerivative | None:
        """Derivative of :meth:`at` with respect to the rotor speed, or None if not available.

        Parameters
        ----------
        rotor_speed : float
            Rotor speed, rad/s (> 0).
        """
        return None


class ScaledHub(HubFamily):
    """Hub models at every rotor speed from one model by the exact similarity (module notes).

    Parameters
    ----------
    hub : HubStateSpace or object with ``hub_state_space()``
        The model at ``rotor_speed`` (a ROM or an exact linearisation).
    rotor_speed : float
        Its rotor speed ``Omega_0``, rad/s.
    """

    analytic_speed_derivative = True

    def __init__(self, hub, rotor_speed: float):
        from ..coupling.coupled_system import resolve_hub_model

        self.hub = resolve_hub_model(hub)
        self.rotor_speed = v.real_scalar("rotor_speed", rotor_speed, low=0.0, low_open=True)
        self._reference = _referenced(hub, self.rotor_speed)
        self._cache: dict[float, HubStateSpace] = {}

    def at(self, rotor_speed: float) -> HubStateSpace:
        """The similarity-scaled model at ``rotor_speed`` (cached per speed).

        Parameters
        ----------
        rotor_speed : float
            Rotor speed, rad/s (> 0).
        """
        om = v.real_scalar("rotor_speed", rotor_speed, low=0.0, low_open=True)
        if om not in self._cache:
            from ..rational import scale_to_speed

            self._cache[om] = self.hub if om == self.rotor_speed else scale_to_speed(self._reference, om)
        return self._cache[om]

    def speed_derivative(self, rotor_speed: float) -> HubDerivative:
        """Exact rotor-speed derivative of :meth:`at` (similarity).

        Parameters
        ----------
        rotor_speed : float
            Rotor speed, rad/s (> 0).
        """
        return similarity_derivative(self.at(rotor_speed), rotor_speed)


class PerSpeedHubs(HubFamily):
    """One hub model per rotor speed from a factory (identified ROMs, exact linearisations).

    Parameters
    ----------
    factory : callable
        ``factory(rotor_speed) -> hub model`` (a HubStateSpace or an object with
        ``hub_state_space()``), e.g. ``SweepContext(case).rom``.
    """

    def __init__(self, factory: Callable):
        if not callable(factory):
            raise TypeError(f"factory must be callable (rotor_speed -> hub model), got {factory!r}")
        self.factory = factory
        self._cache: dict[float, HubStateSpace] = {}

    def at(self, rotor_speed: float) -> HubStateSpace:
        """The factory's model at ``rotor_speed`` (cached per speed).

        Parameters
        ----------
        rotor_speed : float
            Rotor speed, rad/s (> 0).
        """
        from ..coupling.coupled_system import resolve_hub_model

        om = v.real_scalar("rotor_speed", rotor_speed, low=0.0, low_open=True)
        if om not in self._cache:
            self._cache[om] = resolve_hub_model(self.factory(om))
        return self._cache[om]


def hub_family(
    case,
    hub: str = "rom",
    *,
    context=None,
    reference_speed: float | None = None,
    similarity: bool | None = None,
) -> HubFamily:
    """The hub models of ``case`` along its constant-advance line.

    Parameters
    ----------
    case : WhirlCase
        The case.
    hub : {'rom', 'exact'}
        Identified-and-fitted ROM (``context.rom``) or exact linearisation (``context.model``).
    context : SweepContext, optional
        Shares identified spectra and ROMs with sweeps of the same case.
    reference_speed : float, optional
        Rotor speed (rad/s) of the one model the similarity scales; required with similarity.
    similarity : bool, optional
        Use the similarity (one model for every speed); default :func:`obeys_similarity`.
        ``True`` for a case that does not obey it raises ValueError.

    Returns
    -------
    HubFamily
        :class:`ScaledHub` with similarity, otherwise :class:`PerSpeedHubs` (an identification
        or linearisation per speed).
    """
    from ..studies.sweep import SweepContext

    v.choice("hub", hub, ("rom", "exact"))
    ctx = context if context is not None else SweepContext(case)
    if ctx.case is not case:
        raise ValueError("context belongs to another case")
    ok = obeys_similarity(case)
    if similarity is None:
        similarity = ok
    if similarity and not ok:
        raise ValueError(
            f"similarity=True, but the rotor-speed similarity does not hold for {case.name or 'this case'} "
            f"(blade {type(case.propeller.blade).__name__}, aerodynamics {type(case.aero).__name__}); it "
            "holds for rigid blades with quasi-steady or Wagner strips. Use similarity=False."
        )

    def model_at(om):
        return ctx.rom(om) if hub == "rom" else ctx.model.linearize(case.operating_point(om))

    if similarity:
        if reference_speed is None:
            raise ValueError(
                "reference_speed (rad/s) is required with similarity: the rotor speed of the "
                "one hub model that is scaled"
            )
        om0 = v.real_scalar("reference_speed", reference_speed, low=0.0, low_open=True)
        return ScaledHub(model_at(om0), om0)
    return PerSpeedHubs(model_at)
