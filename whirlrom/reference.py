"""The reference case (``docs/conventions.md#reference-case``): one definition for examples,
tests and studies.

Values are exactly those of the design table: 3 blades, 8 strips, R = 1 m, r_h = 0.2 m,
c = 0.2 m, a = 2 pi, nominal 23 Hz (1380 rpm) at 100 m/s and 1.225 kg/m^3, windmilling twist
at the nominal advance ratio, blades of 2 kg/m when they carry mass, flap hinge at the hub
radius tuned to a 30 Hz non-rotating flap frequency, and the 2-DOF pitch/yaw pylon.
"""

from __future__ import annotations

import math

import numpy as np

from . import _validation as v
from .aero.strip import AeroModel, aero_model
from .propeller import FlapBlade, OperatingPoint, Propeller, RigidBlade

__all__ = [
    "N_BLADES",
    "TIP_RADIUS",
    "HUB_RADIUS",
    "CHORD",
    "LIFT_SLOPE",
    "N_STRIPS",
    "ROTOR_SPEED",
    "AIRSPEED",
    "DENSITY",
    "ADVANCE_RATIO",
    "BLADE_MASS_PER_LENGTH",
    "FLAP_FREQUENCY_HZ",
    "PIVOT_DISTANCE",
    "PYLON_INERTIA",
    "PYLON_FREQUENCY_HZ",
    "PYLON_STIFFNESS",
    "POLAR_INERTIA",
    "BAND_HZ",
    "N_FREQUENCIES",
    "propeller",
    "operating_point",
    "pylon",
    "sweep_rotor_speeds",
    "BLADE_VARIANTS",
]

N_BLADES = 3
TIP_RADIUS = 1.0  # m
HUB_RADIUS = 0.2  # m
CHORD = 0.2  # m
LIFT_SLOPE = 2.0 * math.pi  # 1/rad
N_STRIPS = 8
ROTOR_SPEED = 2.0 * math.pi * 23.0  # rad/s, nominal (1380 rpm)
AIRSPEED = 100.0  # m/s, nominal
DENSITY = 1.225  # kg/m^3
ADVANCE_RATIO = AIRSPEED / (ROTOR_SPEED * TIP_RADIUS)  # V / (Omega R), constant on the sweep line
BLADE_MASS_PER_LENGTH = 2.0  # kg/m
FLAP_FREQUENCY_HZ = 30.0  # non-rotating
PIVOT_DISTANCE = 0.8  # m, pivot behind the hub
PYLON_INERTIA = 40.0  # kg m^2, total pitch/yaw inertia about the pivot
PYLON_FREQUENCY_HZ = 4.0  # uncoupled, with the total inertia
PYLON_STIFFNESS = PYLON_INERTIA * (2.0 * math.pi * PYLON_FREQUENCY_HZ) ** 2  # N m/rad
POLAR_INERTIA = 2.0  # kg m^2, carried by the structure when the blades are massless
BAND_HZ = 90.0  # identification band 0..90 Hz
N_FREQUENCIES = 1101  # samples in the band (>= 1100), 0.082 Hz spacing
SWEEP_MAX_FACTOR = 1.2  # sweeps run up to 1.2x the nominal rotor speed

BLADE_VARIANTS = ("rigid", "rigid-mass", "flap")
"""Names of the reference blade variants (arguments ``blade`` of :func:`propeller`, :func:`pylon`)."""


def propeller(
    blade: str = "rigid", incidence_deg: float = 0.0, flap_frequency_hz: float = FLAP_FREQUENCY_HZ
) -> Propeller:
    """The reference propeller.

    Parameters
    ----------
    blade : {'rigid', 'rigid-mass', 'flap'}
        Rigid massless blades, rigid blades of 2 kg/m, or flap-hinged blades of 2 kg/m with
        the hinge at the hub radius.
    incidence_deg : float
        Blade incidence added to the windmilling twist law, degrees (0: windmilling, no steady
        loads; 5: forward thrust).
    flap_frequency_hz : float
        Non-rotating flap frequency of the flap blades, Hz (30 by default; 15 and 60 for the
        flap study). Ignored for rigid blades.
    """
    v.choice("blade", blade, BLADE_VARIANTS)
    inc = math.radians(v.real_scalar("incidence_deg", incidence_deg, low=-60.0, high=60.0))
    b = {
        "rigid": RigidBlade,
        "rigid-mass": lambda: RigidBlade(mass_per_length=BLADE_MASS_PER_LENGTH),
        "flap": lambda: FlapBlade(mass_per_length=BLADE_MASS_PER_LENGTH, flap_frequency_hz=flap_frequency_hz),
    }[blade]()
    return Propeller(
        n_blades=N_BLADES,
        tip_radius=TIP_RADIUS,
        hub_radius=HUB_RADIUS,
        chord=CHORD,
        lift_slope=LIFT_SLOPE,
        n_strips=N_STRIPS,
        design_advance_ratio=ADVANCE_RATIO,
        incidence=inc,
        blade=b,
    )


def operating_point(rotor_speed: float | None = None, density: float = DENSITY) -> OperatingPoint:
    """Nominal operating point, or the point on the constant-advance-ratio line.

    Parameters
    ----------
    rotor_speed : float, optional
        Rotor speed Omega, rad/s. ``None`` gives the nominal point (23 Hz, 100 m/s); otherwise
        the airspeed is ``ADVANCE_RATIO * Omega * R``.
    density : float
        Air density, kg/m^3.
    """
    if rotor_speed is None:
        return OperatingPoint(airspeed=AIRSPEED, rotor_speed=ROTOR_SPEED, density=density)
    om = v.real_scalar("rotor_speed", rotor_speed, low=0.0)
    return OperatingPoint(airspeed=ADVANCE_RATIO * om * TIP_RADIUS, rotor_speed=om, density=density)


def sweep_rotor_speeds(
    n: int = 25, start_factor: float = 0.1, stop_factor: float = SWEEP_MAX_FACTOR
) -> np.ndarray:
    """Rotor speeds of the reference sweep, rad/s: ``n`` points from ``start_factor`` to
    ``stop_factor`` times the nominal speed (the aerodynamics vanish at Omega = 0).

    Parameters
    ----------
    n : int
        Number of points (>= 2).
    start_factor, stop_factor : float
        First and last speed as multiples of the nominal rotor speed (``0 <= start < stop``).
    """
    n = v.integer("n", n, low=2)
    a = v.real_scalar("start_factor", start_factor, low=0.0)
    b = v.real_scalar("stop_factor", stop_factor, low=a, low_open=True)
    return np.linspace(a, b, n) * ROTOR_SPEED


def pylon(blade: str = "rigid", damping_ratio: float = 0.0):
    """The reference 2-DOF pitch/yaw pylon (pivot 0.8 m behind the hub, 4.0 Hz uncoupled).

    With massless blades (``'rigid'``) the structure carries the propeller's rigid-body
    inertia: I = 40 kg m^2 and the gyroscopic polar inertia J_p = 2.0 kg m^2. With blades that
    carry mass (``'rigid-mass'``, ``'flap'``) the propeller model holds the blades' inertia,
    so the structure keeps only the rest: J_p = 0 and ``I = 40 - (M_b a^2 + J_b / 2)``.

    Parameters
    ----------
    blade : {'rigid', 'rigid-mass', 'flap'}
        Blade model of the propeller this pylon is to be coupled with.
    damping_ratio : float
        Viscous damping ratio of both pylon DOFs at their uncoupled frequency (default 0:
        no structural damping, as in ``docs/conventions.md#reference-case``).
    """
    from .structure import Pylon2DOF

    v.choice("blade", blade, BLADE_VARIANTS)
    prop = propeller(blade)
    if not prop.has_mass:
        inertia, jp = PYLON_INERTIA, POLAR_INERTIA
    else:
        inertia = PYLON_INERTIA - (prop.blades_mass * PIVOT_DISTANCE**2 + prop.polar_inertia / 2.0)
        jp = 0.0
    zeta = v.real_scalar("damping_ratio", damping_ratio, low=0.0, high=1.0)
    c = 2.0 * zeta * math.sqrt(PYLON_STIFFNESS * inertia)
    return Pylon2DOF(
        pivot_distance=PIVOT_DISTANCE,
        inertia_pitch=inertia,
        inertia_yaw=inertia,
        stiffness_pitch=PYLON_STIFFNESS,
        stiffness_yaw=PYLON_STIFFNESS,
        damping_pitch=c,
        damping_yaw=c,
        polar_inertia=jp,
    )


def case(
    blade: str = "rigid",
    aero: AeroModel | str = "wagner",
    incidence_deg: float = 0.0,
    *,
    n_speeds: int = 12,
    density: float = DENSITY,
    flap_frequency_hz: float = FLAP_FREQUENCY_HZ,
):
    """The reference whirl-flutter case: propeller, matching pylon and rotor-speed sweep.

    Parameters
    ----------
    blade : {'rigid', 'rigid-mass', 'flap'}
        Blade model; the pylon carries the blades' rigid-body inertia only for massless blades.
    aero : AeroModel or str
        Strip aerodynamics: an :class:`~whirlrom.aero.AeroModel` or a shorthand
        (``'wagner'``, ``'quasi-steady'``).
    incidence_deg : float
        Blade incidence, degrees (0: windmilling; 5: thrust case).
    n_speeds : int
        Points of the sweep grid, 0.25 to 1.2 times the nominal rotor speed (below a quarter
        of the nominal speed the flap modes are so lightly damped that a pulse record must be
        tens of seconds long, and nothing whirls there).
    density : float
        Air density, kg/m^3.
    flap_frequency_hz : float
        Non-rotating flap frequency of flap blades, Hz.

    Returns
    -------
    WhirlCase
    """
    from .studies.case import WhirlCase

    aero = aero_model(aero)
    n_speeds = v.integer("n_speeds", n_speeds, low=2)
    return WhirlCase(
        propeller=propeller(blade, incidence_deg=incidence_deg, flap_frequency_hz=flap_frequency_hz),
        structure=pylon(blade),
        aero=aero,
        advance_ratio=ADVANCE_RATIO,
        density=density,
        rotor_speeds=tuple(sweep_rotor_speeds(n_speeds, start_factor=0.25)),
        band_hz=BAND_HZ,
        n_frequencies=N_FREQUENCIES,
        fit_options={"tol": 1e-5},
        nominal_rotor_speed=ROTOR_SPEED,
        name=f"reference {blade}, {aero.name}" + (f", {incidence_deg:g} deg" if incidence_deg else ""),
    )
