"""Strip aerodynamic models of the propeller: quasi-steady and Wagner (R. T. Jones) lift, and
the interface a new model implements.

A model is a plain, frozen, picklable value. The symbolic assembly
(:func:`whirlrom.model.symbolic.build_equations`) calls it with CasADi expressions:

- :meth:`AeroModel.strip_loads` once per strip of every blade, with the strip's flow
  (:class:`StripFlow`: relative air velocity, section axes and geometry), the strip's own states
  (``strip_states``, one set per strip and blade, rotating with the blade) and the model's
  rotor-level states (``rotor_states``, one set for the whole rotor, in the fixed frame). It
  returns the aerodynamic force on the strip and the time derivatives of the strip states.
- :meth:`AeroModel.rotor_rates` once, with the aerodynamic totals of all strips
  (:class:`RotorLoads`), for the time derivatives of the rotor-level states (e.g. a dynamic
  inflow driven by thrust and hub moments).

State names: a strip state ``z1`` of strip ``j`` is the per-blade state type ``z1_s<j>``; rotor
states keep their own names. Models are selected by object (``Wagner()``, ``QuasiSteady()``, or
a user's subclass of :class:`AeroModel`); the strings ``'wagner'`` and ``'quasi-steady'`` stay
accepted as shorthands, see :func:`aero_model`.

Forces are those on the strip, in the non-rotating, undeflected hub axes, N; the lift of a
strip of width ``dr`` is ``L = 1/2 rho W^2 c a alpha_E dr``, normal to the relative wind, and
the profile drag ``D = 1/2 rho W^2 c c_d dr`` along it (docs: the propeller model).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import ClassVar

import casadi as ca

from .. import _validation as v
from .theodorsen import JONES_A1, JONES_A2, JONES_B1, JONES_B2

__all__ = [
    "AeroModel",
    "StripFlow",
    "StripLoads",
    "RotorLoads",
    "QuasiSteady",
    "Wagner",
    "AERO_SHORTHANDS",
    "aero_model",
    "strip_force",
    "quasi_steady_angle",
]


@dataclass(frozen=True, eq=False)
class StripFlow:
    """Flow at one strip of one blade (CasADi expressions and the strip's geometry).

    Parameters
    ----------
    velocity : casadi.SX, shape (3,)
        Velocity of the strip relative to the air, m/s, in the hub axes (the free stream
        ``-V e_x`` already included).
    normal, tangent : casadi.SX, shape (3,)
        Unit vectors of the section: ``normal`` along the blade's thrust direction (``e_x``
        for an undeflected blade), ``tangent`` along its motion in the disk plane (``e_t``).
    azimuth : casadi.SX
        Azimuth of the blade ``psi_k = Omega t + psi_0 + 2 pi k / N``, rad.
    airspeed, rotor_speed, density : casadi.SX
        Flight condition V (m/s), Omega (rad/s), rho (kg/m^3).
    radius : float
        Strip midpoint radius r_j, m.
    width : float
        Strip width dr, m.
    chord : float
        Chord c, m.
    pitch : float or casadi.SX
        Blade pitch at the strip (incidence included), rad, from the plane of rotation: the
        built-in pitch plus the blade's cyclic pitch (an expression of the control inputs;
        it constant-folds to the float when they are absent).
    lift_slope : float
        Section lift-curve slope a, 1/rad.
    drag_coefficient : float
        Section profile-drag coefficient c_d (0: no drag).
    tip_radius : float
        Tip radius R, m (to scale fixed-frame distributions over the disk).

    Attributes
    ----------
    normal_velocity, tangential_velocity, speed : casadi.SX
        Derived: ``u_n = velocity . normal``, ``u_t = velocity . tangent`` and
        ``W = sqrt(u_n^2 + u_t^2)``, m/s (formed once, so that every model shares the nodes).
    """

    velocity: ca.SX
    normal: ca.SX
    tangent: ca.SX
    azimuth: ca.SX
    airspeed: ca.SX
    rotor_speed: ca.SX
    density: ca.SX
    radius: float
    width: float
    chord: float
    pitch: float | ca.SX
    lift_slope: float
    drag_coefficient: float
    tip_radius: float
    normal_velocity: ca.SX = field(init=False, repr=False)
    tangential_velocity: ca.SX = field(init=False, repr=False)
    speed: ca.SX = field(init=False, repr=False)

    def __post_init__(self):
        u_n = ca.dot(self.velocity, self.normal)
        u_t = ca.dot(self.velocity, self.tangent)
        object.__setattr__(self, "normal_velocity", u_n)
        object.__setattr__(self, "tangential_velocity", u_t)
        object.__setattr__(self, "speed", ca.sqrt(u_n**2 + u_t**2))

    def with_velocity(self, velocity: ca.SX) -> StripFlow:
        """The same strip with another relative velocity (e.g. induced inflow added).

        Parameters
        ----------
        velocity : casadi.SX, shape (3,)
            New relative velocity of the strip, m/s, hub axes.
        """
        return replace(self, velocity=velocity)


@dataclass(frozen=True, eq=False)
class StripLoads:
    """What a strip model returns for one strip.

    Parameters
    ----------
    force : casadi.SX, shape (3,)
        Aerodynamic force on the strip, N, hub axes.
    rates : tuple of casadi.SX
        Time derivatives of the strip's states, in the order of ``strip_states``, 1/s times
        the state's unit.
    """

    force: ca.SX
    rates: tuple = ()


@dataclass(frozen=True, eq=False)
class RotorLoads:
    """Aerodynamic totals of all strips, handed to models with rotor-level states.

    Parameters
    ----------
    force : casadi.SX, shape (3,)
        Sum of the strips' aerodynamic forces, N, hub axes (``force[0]`` is the aerodynamic
        thrust).
    moment : casadi.SX, shape (3,)
        Their moment about the (displaced) hub centre, N m, hub axes.
    hub_rotation : casadi.SX, shape (3, 3)
        Rotation of the hub axes by the hub motion (disk axes in hub axes).
    airspeed, rotor_speed, density : casadi.SX
        Flight condition V (m/s), Omega (rad/s), rho (kg/m^3).
    tip_radius : float
        Tip radius R, m (e.g. to turn hub moments into forces).
    """

    force: ca.SX
    moment: ca.SX
    hub_rotation: ca.SX
    airspeed: ca.SX
    rotor_speed: ca.SX
    density: ca.SX
    tip_radius: float


def strip_force(flow: StripFlow, alpha) -> ca.SX:
    """Lift at the effective angle of attack ``alpha`` plus profile drag, on one strip.

    ``f = 1/2 rho W c dr (a alpha (u_t n - u_n t) - c_d (u_n n + u_t t))``: the lift
    ``L (cos(phi) n - sin(phi) t)`` with ``cos(phi) = u_t / W``, ``sin(phi) = u_n / W``, written
    without ``1/W`` so that it stays regular as ``W -> 0``.

    Parameters
    ----------
    flow : StripFlow
        The strip's flow and geometry.
    alpha : casadi.SX
        Effective angle of attack of the circulatory lift, rad.

    Returns
    -------
    casadi.SX, shape (3,)
        Force on the strip, N, hub axes.
    """
    u_n, u_t, W = flow.normal_velocity, flow.tangential_velocity, flow.speed
    n_vec, t_vec = flow.normal, flow.tangent
    c, dr, rho = flow.chord, flow.width, flow.density
    f = 0.5 * rho * W * c * dr * (flow.lift_slope * alpha * (u_t * n_vec - u_n * t_vec))
    if flow.drag_coefficient:
        f = f - 0.5 * rho * W * c * dr * flow.drag_coefficient * (u_n * n_vec + u_t * t_vec)
    return f


def quasi_steady_angle(flow: StripFlow) -> ca.SX:
    """Geometric angle of attack ``pitch - atan2(u_n, u_t)`` of a strip, rad.

    Parameters
    ----------
    flow : StripFlow
        The strip's flow and geometry.
    """
    return flow.pitch - ca.atan2(flow.normal_velocity, flow.tangential_velocity)


class AeroModel:
    """Interface of a strip aerodynamic model (subclass it as a frozen dataclass).

    Attributes
    ----------
    name : str
        Short display name (``'wagner'``), used in provenance records and reprs.
    unsteady : bool
        Whether the circulatory lift lags the angle of attack (classical counterparts, e.g. the
        Houbolt-Reed derivatives, then use Theodorsen's function).
    strip_states : tuple of str
        Names of the states of one strip of one blade (rotating frame), e.g. ``('z1', 'z2')``.
    rotor_states : tuple of str
        Names of the rotor-level (fixed-frame) states, e.g. ``('nu_0', 'nu_1c', 'nu_1s')``;
        carried unchanged by the multi-blade transform.
    """

    name: ClassVar[str] = "aero"
    unsteady: ClassVar[bool] = False
    strip_states: ClassVar[tuple[str, ...]] = ()
    rotor_states: ClassVar[tuple[str, ...]] = ()

    def strip_loads(self, flow: StripFlow, states: Sequence, rotor_states: ca.SX) -> StripLoads:
        """Aerodynamic force on one strip and the derivatives of its states.

        Parameters
        ----------
        flow : StripFlow
            The strip's flow and geometry.
        states : sequence of casadi.SX
            The strip's states, in the order of ``strip_states``.
        rotor_states : casadi.SX, shape (n_rotor,)
            The model's rotor-level states.

        Returns
        -------
        StripLoads
        """
        raise NotImplementedError(f"{type(self).__name__} must define strip_loads")

    def rotor_rates(self, loads: RotorLoads, rotor_states: ca.SX) -> ca.SX:
        """Time derivatives of the rotor-level states (models without them return an empty vector).

        Parameters
        ----------
        loads : RotorLoads
            Aerodynamic totals of all strips.
        rotor_states : casadi.SX, shape (n_rotor,)
            The model's rotor-level states.

        Returns
        -------
        casadi.SX, shape (n_rotor,)
        """
        if self.rotor_states:
            raise NotImplementedError(f"{type(self).__name__} has rotor states and must define rotor_rates")
        return ca.SX(0, 1)

    def trim_guess(self, propeller, op) -> dict[str, float]:
        """Initial values of the trim's Newton iteration, by state name (default: none, 0).

        Parameters
        ----------
        propeller : Propeller
            The propeller being trimmed.
        op : OperatingPoint
            The flight condition.

        Returns
        -------
        dict of str to float
            Per-blade state types (``'z1_s3'``) or rotor-state names to their starting value;
            states not named start at 0.
        """
        return {}


@dataclass(frozen=True)
class QuasiSteady(AeroModel):
    """Quasi-steady strip aerodynamics: lift at the instantaneous geometric angle of attack.

    No states. ``alpha = pitch - atan2(u_n, u_t)`` with the strip's relative velocity
    components normal (``u_n``) and tangential (``u_t``) to the disk.
    """

    name: ClassVar[str] = "quasi-steady"
    unsteady: ClassVar[bool] = False

    def strip_loads(self, flow: StripFlow, states: Sequence, rotor_states: ca.SX) -> StripLoads:
        """Force at the quasi-steady angle of attack (see :class:`AeroModel`).

        Parameters
        ----------
        flow : StripFlow
            The strip's flow and geometry.
        states : sequence of casadi.SX
            Empty (no strip states).
        rotor_states : casadi.SX
            Empty (no rotor states).
        """
        return StripLoads(force=strip_force(flow, quasi_steady_angle(flow)))


@dataclass(frozen=True)
class Wagner(AeroModel):
    """Unsteady strip aerodynamics: R. T. Jones's two-state approximation of Wagner's function.

    The indicial lift after a step in angle of attack is
    ``phi(tau) = 1 - A1 exp(-b1 tau) - A2 exp(-b2 tau)`` in the reduced time
    ``tau = 2 W t / c`` (R. T. Jones, NACA Report 681, 1940), realised per strip by two lag
    states with time constants from the local relative speed ``W``::

        z_i' = (2 W / c) b_i (A_i alpha - z_i),    alpha_E = (1 - A1 - A2) alpha + z1 + z2,

    and the lift taken at ``alpha_E`` (``alpha`` the quasi-steady angle of attack). The
    frequency response is :func:`whirlrom.aero.jones_lift_deficiency`.

    Parameters
    ----------
    a1, a2 : float
        Amplitudes A1, A2 of the two lag terms (dimensionless; default R. T. Jones's 0.165,
        0.335, :data:`whirlrom.aero.JONES_A1`, :data:`~whirlrom.aero.JONES_A2`).
    b1, b2 : float
        Their reduced decay rates b1, b2 (dimensionless, > 0; default 0.0455, 0.3).
    """

    a1: float = JONES_A1
    a2: float = JONES_A2
    b1: float = JONES_B1
    b2: float = JONES_B2

    name: ClassVar[str] = "wagner"
    unsteady: ClassVar[bool] = True
    strip_states: ClassVar[tuple[str, ...]] = ("z1", "z2")

    def __post_init__(self):
        for key in ("a1", "a2"):
            object.__setattr__(self, key, v.real_scalar(key, getattr(self, key)))
        for key in ("b1", "b2"):
            object.__setattr__(self, key, v.real_scalar(key, getattr(self, key), low=0.0, low_open=True))

    def strip_loads(self, flow: StripFlow, states: Sequence, rotor_states: ca.SX) -> StripLoads:
        """Force at the lagged effective angle of attack and the two lag-state derivatives.

        Parameters
        ----------
        flow : StripFlow
            The strip's flow and geometry.
        states : sequence of casadi.SX
            The strip's lag states ``(z1, z2)``, rad.
        rotor_states : casadi.SX
            Empty (no rotor states).
        """
        A1, A2, b1, b2 = self.a1, self.a2, self.b1, self.b2
        z1, z2 = states
        alpha_qs = quasi_steady_angle(flow)
        alpha_e = (1.0 - A1 - A2) * alpha_qs + z1 + z2
        rate = 2.0 * flow.speed / flow.chord
        rates = (rate * b1 * (A1 * alpha_qs - z1), rate * b2 * (A2 * alpha_qs - z2))
        return StripLoads(force=strip_force(flow, alpha_e), rates=rates)


_SHORTHANDS: dict[str, type[AeroModel]] = {"wagner": Wagner, "quasi-steady": QuasiSteady}
AERO_SHORTHANDS: tuple[str, ...] = tuple(_SHORTHANDS)
"""The strings accepted in place of an aerodynamic model object."""


def aero_model(spec: AeroModel | str) -> AeroModel:
    """The aerodynamic model object of ``spec``.

    Parameters
    ----------
    spec : AeroModel or str
        A model object (returned as is) or a shorthand: ``'wagner'`` (:class:`Wagner` with
        R. T. Jones's constants) or ``'quasi-steady'`` (:class:`QuasiSteady`).

    Returns
    -------
    AeroModel

    Raises
    ------
    ValueError
        For an unknown shorthand, naming the valid ones.
    TypeError
        For anything else.
    """
    if isinstance(spec, AeroModel):
        return spec
    if isinstance(spec, str):
        if spec not in _SHORTHANDS:
            raise ValueError(
                f"aero must be an AeroModel or one of {AERO_SHORTHANDS}, got {spec!r}"
            )
        return _SHORTHANDS[spec]()
    raise TypeError(
        f"aero must be an AeroModel (e.g. whirlrom.aero.Wagner()) or one of {AERO_SHORTHANDS}, "
        f"got {spec!r} ({type(spec).__name__})"
    )

