"""Propeller and operating-point parameters (plain, frozen, picklable values).

All quantities are SI: lengths in m, angles in rad, rotor speed in rad/s. Degrees, rpm and Hz
appear only in constructors and properties whose names say so (``incidence_deg``, ``rpm``,
``flap_frequency_hz``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import _validation as v
from .blades import BladeModel, FlapBlade, RigidBlade

__all__ = ["RigidBlade", "FlapBlade", "Propeller", "OperatingPoint"]


def _per_strip(name: str, value, n_strips: int, *, positive: bool) -> tuple[float, ...]:
    arr = np.atleast_1d(v.real_array(name, value, finite=False))
    if arr.ndim != 1 or arr.size not in (1, n_strips):
        raise ValueError(
            f"{name} must be a scalar or have one value per strip ({n_strips}), got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if positive and np.any(arr <= 0):
        raise ValueError(f"{name} must be > 0 everywhere, got {value!r}")
    if arr.size == 1:
        arr = np.full(n_strips, arr[0])
    return tuple(float(a) for a in arr)


@dataclass(frozen=True)
class Propeller:
    """Geometry, aerodynamics and blade model of an isolated propeller.

    The blade is cut into ``n_strips`` equal-width strips from ``hub_radius`` to ``tip_radius``,
    each evaluated at its midpoint (``docs/conventions.md#blade-azimuth-and-section-geometry``).

    Parameters
    ----------
    n_blades : int
        Number of blades N (>= 2; the multi-blade transform and pulse identification need
        N >= 3).
    tip_radius, hub_radius : float
        Radii R and r_h, m, with ``0 <= hub_radius < tip_radius``.
    chord : float or sequence of float
        Chord c, m; a scalar or one value per strip.
    lift_slope : float
        Section lift-curve slope a, 1/rad (default 2 pi).
    n_strips : int
        Number of strips per blade N_s (>= 1).
    design_advance_ratio : float, optional
        ``V_ref / (Omega_ref R)`` of the windmilling twist law
        ``pitch(r) = atan(V_ref / (Omega_ref r)) + incidence``. Give this or ``pitch``.
    pitch : sequence of float, optional
        Explicit blade pitch per strip, rad (measured from the plane of rotation);
        ``incidence`` is added to it.
    incidence : float
        Blade incidence (collective pitch offset), rad.
    blade : BladeModel
        Blade structural model: :class:`~whirlrom.blades.RigidBlade`,
        :class:`~whirlrom.blades.FlapBlade` or a user's :class:`~whirlrom.blades.BladeModel`.
    drag_coefficient : float
        Section profile-drag coefficient (>= 0, default 0: no profile drag).
    """

    n_blades: int
    tip_radius: float
    hub_radius: float
    chord: float | tuple[float, ...]
    lift_slope: float = 2.0 * math.pi
    n_strips: int = 8
    design_advance_ratio: float | None = None
    pitch: tuple[float, ...] | None = None
    incidence: float = 0.0
    blade: BladeModel = field(default_factory=RigidBlade)
    drag_coefficient: float = 0.0

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "n_blades", v.integer("n_blades", self.n_blades, low=2))
        set_(self, "n_strips", v.integer("n_strips", self.n_strips, low=1))
        set_(self, "tip_radius", v.real_scalar("tip_radius", self.tip_radius, low=0.0, low_open=True))
        set_(self, "hub_radius", v.real_scalar("hub_radius", self.hub_radius, low=0.0))
        if self.hub_radius >= self.tip_radius:
            raise ValueError(f"hub_radius must be < tip_radius ({self.tip_radius}), got {self.hub_radius}")
        set_(self, "lift_slope", v.real_scalar("lift_slope", self.lift_slope, low=0.0, low_open=True))
        chord = _per_strip("chord", self.chord, self.n_strips, positive=True)
        set_(self, "chord", chord[0] if len(set(chord)) == 1 else chord)
        set_(
            self, "incidence", v.real_scalar("incidence", self.incidence, low=-math.pi / 2, high=math.pi / 2)
        )
        set_(self, "drag_coefficient", v.real_scalar("drag_coefficient", self.drag_coefficient, low=0.0))
        if (self.design_advance_ratio is None) == (self.pitch is None):
            raise ValueError(
                "Propeller needs exactly one of design_advance_ratio (windmilling twist law) or "
                f"pitch (per strip), got design_advance_ratio={self.design_advance_ratio!r}, "
                f"pitch={self.pitch!r}"
            )
        if self.design_advance_ratio is not None:
            set_(
                self,
                "design_advance_ratio",
                v.real_scalar("design_advance_ratio", self.design_advance_ratio, low=0.0, low_open=True),
            )
        else:
            set_(self, "pitch", _per_strip("pitch", self.pitch, self.n_strips, positive=False))
        if not isinstance(self.blade, BladeModel):
            raise TypeError(
                "blade must be a blade model (RigidBlade, FlapBlade or another whirlrom.blades.BladeModel), "
                f"got {self.blade!r} ({type(self.blade).__name__})"
            )

    # ---- derived geometry (cheap, recomputed on demand so the object stays a plain value) ----
    @property
    def strip_width(self) -> float:
        """Width of each strip, m."""
        return (self.tip_radius - self.hub_radius) / self.n_strips

    @property
    def strip_radii(self) -> np.ndarray:
        """Strip midpoint radii r_j, m, shape (n_strips,)."""
        dr = self.strip_width
        return self.hub_radius + dr * (np.arange(self.n_strips) + 0.5)

    @property
    def chords(self) -> np.ndarray:
        """Chord per strip, m, shape (n_strips,)."""
        return np.array(_per_strip("chord", self.chord, self.n_strips, positive=True))

    @property
    def strip_pitch(self) -> np.ndarray:
        """Blade pitch per strip including the incidence, rad, shape (n_strips,)."""
        if self.design_advance_ratio is not None:
            base = np.arctan(self.design_advance_ratio * self.tip_radius / self.strip_radii)
        else:
            base = np.asarray(self.pitch)
        return base + self.incidence

    @property
    def incidence_deg(self) -> float:
        """Blade incidence, degrees."""
        return math.degrees(self.incidence)

    @property
    def blade_model(self) -> str:
        """Display name of the blade model: ``'rigid'`` (massless), ``'rigid-mass'``, ``'flap'``, ..."""
        return self.blade.kind

    @property
    def has_mass(self) -> bool:
        """Whether the blades carry mass (their inertial loads are in the model)."""
        return self.blade.mass_per_length > 0

    @property
    def strip_masses(self) -> np.ndarray:
        """Lumped mass per strip of one blade, kg, shape (n_strips,)."""
        return np.full(self.n_strips, self.blade.mass_per_length * self.strip_width)

    @property
    def blades_mass(self) -> float:
        """Total mass of all blades M_b, kg."""
        return float(self.n_blades * self.strip_masses.sum())

    @property
    def polar_inertia(self) -> float:
        """Polar moment of inertia of all blades about the spin axis J_b, kg m^2 (lumped)."""
        return float(self.n_blades * np.sum(self.strip_masses * self.strip_radii**2))

    @property
    def flap_inertia(self) -> float:
        """Flap inertia of one blade about its hinge (at the hub radius), kg m^2."""
        return float(np.sum(self.strip_masses * (self.strip_radii - self.hub_radius) ** 2))

    @property
    def flap_static_moment(self) -> float:
        """First moment of one blade's mass about its hinge, kg m."""
        return float(np.sum(self.strip_masses * (self.strip_radii - self.hub_radius)))

    @property
    def hinge_stiffness(self) -> float:
        """Flap-hinge spring, N m/rad (flap blades only)."""
        spring = getattr(self.blade, "spring_stiffness", None)
        if spring is None:
            raise AttributeError("hinge_stiffness is defined for blades with a flap spring (FlapBlade) only")
        return spring(self)

    @property
    def solidity(self) -> float:
        """Blade area over disk area."""
        area = self.n_blades * float(np.sum(self.chords)) * self.strip_width
        return area / (math.pi * self.tip_radius**2)

    @property
    def lock_number(self) -> float:
        """Lock number rho a c R^4 / I_beta at sea-level density (flap blades), for orientation."""
        return 1.225 * self.lift_slope * float(np.mean(self.chords)) * self.tip_radius**4 / self.flap_inertia


@dataclass(frozen=True)
class OperatingPoint:
    """Flight condition of the propeller.

    Parameters
    ----------
    airspeed : float
        Free-stream speed V, m/s (>= 0); the air approaches from ahead.
    rotor_speed : float
        Rotor speed Omega, rad/s (>= 0), positive about +x.
    density : float
        Air density rho, kg/m^3 (>= 0; 0 switches the aerodynamics off).
    """

    airspeed: float
    rotor_speed: float
    density: float = 1.225

    def __post_init__(self):
        object.__setattr__(self, "airspeed", v.real_scalar("airspeed", self.airspeed, low=0.0))
        object.__setattr__(self, "rotor_speed", v.real_scalar("rotor_speed", self.rotor_speed, low=0.0))
        object.__setattr__(self, "density", v.real_scalar("density", self.density, low=0.0))

    @classmethod
    def from_rpm(cls, airspeed: float, rpm: float, density: float = 1.225) -> OperatingPoint:
        """Operating point with the rotor speed given in revolutions per minute.

        Parameters
        ----------
        airspeed : float
            Free-stream speed V, m/s (>= 0).
        rpm : float
            Rotor speed, rev/min (>= 0); converted to rad/s.
        density : float
            Air density rho, kg/m^3 (>= 0).
        """
        rpm = v.real_scalar("rpm", rpm, low=0.0)
        return cls(airspeed=airspeed, rotor_speed=rpm * math.pi / 30.0, density=density)

    @classmethod
    def from_hz(cls, airspeed: float, rotor_speed_hz: float, density: float = 1.225) -> OperatingPoint:
        """Operating point with the rotor speed given in revolutions per second.

        Parameters
        ----------
        airspeed : float
            Free-stream speed V, m/s (>= 0).
        rotor_speed_hz : float
            Rotor speed, Hz (rev/s, >= 0); converted to rad/s.
        density : float
            Air density rho, kg/m^3 (>= 0).
        """
        f = v.real_scalar("rotor_speed_hz", rotor_speed_hz, low=0.0)
        return cls(airspeed=airspeed, rotor_speed=2.0 * math.pi * f, density=density)

    @property
    def rpm(self) -> float:
        """Rotor speed, rev/min."""
        return self.rotor_speed * 30.0 / math.pi

    @property
    def rotor_speed_hz(self) -> float:
        """Rotor speed, Hz (rev/s)."""
        return self.rotor_speed / (2.0 * math.pi)

    @property
    def dynamic_pressure(self) -> float:
        """Free-stream dynamic pressure 1/2 rho V^2, Pa."""
        return 0.5 * self.density * self.airspeed**2

    def advance_ratio(self, tip_radius: float) -> float:
        """Advance ratio ``V / (Omega R)``; inf for a rotor at rest.

        Parameters
        ----------
        tip_radius : float
            Propeller tip radius R, m.
        """
        return self.airspeed / (self.rotor_speed * tip_radius) if self.rotor_speed > 0 else math.inf

    def replace(self, **changes) -> OperatingPoint:
        """Copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            New field values by name: ``airspeed`` (m/s), ``rotor_speed`` (rad/s), ``density``
            (kg/m^3).
        """
        from dataclasses import replace

        return replace(self, **changes)
