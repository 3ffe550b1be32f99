"""A whirl-flutter case: propeller, structure, flight-condition law and analysis settings.

A case is a plain, picklable value, so that sweeps can be distributed and parameter studies
can derive new cases with :meth:`WhirlCase.replace`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from .. import _validation as v
from ..aero.strip import AeroModel, aero_model
from ..propeller import OperatingPoint, Propeller
from ..structure import check_structure

__all__ = ["WhirlCase"]


@dataclass(frozen=True)
class WhirlCase:
    """Everything a rotor-speed sweep needs.

    Parameters
    ----------
    propeller : Propeller
    structure : Pylon2DOF or ModalStructure
        The structure coupled with the propeller model. When the propeller model carries the
        blades' inertia (blades with mass), the structure must not carry it again.
    aero : AeroModel or str
        Strip aerodynamics of the propeller model (stored as the object; the shorthands
        ``'wagner'`` and ``'quasi-steady'`` are accepted, see :func:`whirlrom.aero.aero_model`).
    advance_ratio : float
        ``V / (Omega R)``, constant along the sweep (the airspeed follows the rotor speed).
    density : float
        Air density, kg/m^3.
    rotor_speeds : tuple of float
        Default sweep grid, rad/s (> 0).
    band_hz : float
        Upper end of the spectrum band, Hz (spectra from 0 to ``band_hz``).
    n_frequencies : int
        Samples of the spectra in the band.
    excitation : Pulse, optional
        Identification settings (default ``Pulse(f_max_hz=band_hz)``).
    identified_dofs : tuple of str, optional
        Hub DOFs whose transfer columns are identified; default: the DOFs the structure moves
        (in-plane for a pitch/yaw pylon), completed by axial symmetry.
    fit_options : dict
        Keyword arguments of :func:`whirlrom.fit_rom` (stored as sorted item pairs).
    name : str
    nominal_rotor_speed : float, optional
        Design rotor speed, rad/s (> 0): the flight condition of studies at one operating
        point (e.g. stability maps over structural parameters), on the constant-advance-ratio
        line (:meth:`nominal_operating_point`). None: the case has no nominal point.
    """

    propeller: Propeller
    structure: object
    aero: AeroModel | str = "wagner"
    advance_ratio: float = 0.0
    density: float = 1.225
    rotor_speeds: tuple[float, ...] = ()
    band_hz: float = 90.0
    n_frequencies: int = 1101
    excitation: object = None
    identified_dofs: tuple[str, ...] | None = None
    fit_options: tuple = field(default=())
    name: str = ""
    nominal_rotor_speed: float | None = None

    def __post_init__(self):
        if not isinstance(self.propeller, Propeller):
            raise TypeError(f"propeller must be a Propeller, got {type(self.propeller).__name__}")
        check_structure(self.structure)
        object.__setattr__(self, "aero", aero_model(self.aero))
        object.__setattr__(
            self, "advance_ratio", v.real_scalar("advance_ratio", self.advance_ratio, low=0.0, low_open=True)
        )
        object.__setattr__(self, "density", v.real_scalar("density", self.density, low=0.0))
        raw = self.rotor_speeds
        if raw is None or (not isinstance(raw, str | bytes) and np.size(raw) == 0):
            speeds = ()
        else:
            speeds = tuple(float(x) for x in v.increasing_array(
                "rotor_speeds", raw, low=0.0, low_open=True, units="rad/s"))
        object.__setattr__(self, "rotor_speeds", speeds)
        object.__setattr__(self, "band_hz", v.real_scalar("band_hz", self.band_hz, low=0.0, low_open=True))
        object.__setattr__(self, "n_frequencies", v.integer("n_frequencies", self.n_frequencies, low=16))
        if self.excitation is not None:
            from ..identification import Pulse

            if not isinstance(self.excitation, Pulse):
                raise TypeError("excitation must be a whirlrom.Pulse or None (default "
                                f"Pulse(f_max_hz=band_hz)), got {self.excitation!r} "
                                f"({type(self.excitation).__name__})")
        opts = self.fit_options
        if isinstance(opts, Mapping):
            opts = tuple(sorted(opts.items()))
        try:
            opts = tuple((k, val) for k, val in opts)
        except (TypeError, ValueError):
            raise TypeError(f"fit_options must be a mapping of fit_rom keyword arguments (or their sorted "
                            f"(name, value) pairs), got {self.fit_options!r}") from None
        bad = [k for k, _ in opts if not isinstance(k, str)]
        if bad:
            raise TypeError(f"fit_options: keys must be fit_rom argument names (str), got {bad!r}")
        object.__setattr__(self, "fit_options", opts)
        if self.identified_dofs is not None:
            from ..labels import HUB_DOFS

            object.__setattr__(self, "identified_dofs",
                               v.label_tuple("identified_dofs", self.identified_dofs, HUB_DOFS))
        if self.nominal_rotor_speed is not None:
            object.__setattr__(self, "nominal_rotor_speed", v.real_scalar(
                "nominal_rotor_speed", self.nominal_rotor_speed, low=0.0, low_open=True))

    def operating_point(self, rotor_speed: float) -> OperatingPoint:
        """Point of the constant-advance-ratio line at ``rotor_speed``.

        Parameters
        ----------
        rotor_speed : float
            Rotor speed Omega, rad/s (> 0).
        """
        om = v.real_scalar("rotor_speed", rotor_speed, low=0.0, low_open=True)
        return OperatingPoint(
            airspeed=self.advance_ratio * om * self.propeller.tip_radius, rotor_speed=om, density=self.density
        )

    def nominal_operating_point(self) -> OperatingPoint:
        """The operating point at :attr:`nominal_rotor_speed` (ValueError if the case has none)."""
        if self.nominal_rotor_speed is None:
            raise ValueError(
                f"case {self.name or '(unnamed)'} has no nominal_rotor_speed; set it with "
                "case.replace(nominal_rotor_speed=...) (rad/s) or give the rotor speed explicitly"
            )
        return self.operating_point(self.nominal_rotor_speed)

    def airspeed(self, rotor_speed):
        """Airspeed on the sweep line ``V = J Omega R``, m/s (vectorised).

        Parameters
        ----------
        rotor_speed : float or array_like
            Rotor speed(s) Omega, rad/s; the result has the same shape.
        """
        om = v.real_array("rotor_speed", rotor_speed)
        return self.advance_ratio * om * self.propeller.tip_radius

    @property
    def omega(self) -> np.ndarray:
        """Spectrum grid, rad/s: ``n_frequencies`` points from 0 to ``2 pi band_hz``."""
        return np.linspace(0.0, 2.0 * math.pi * self.band_hz, self.n_frequencies)

    @property
    def hub_dofs(self) -> tuple[str, ...]:
        """Hub DOFs the structure moves (nonzero rows of ``Phi``)."""
        from ..labels import HUB_DOFS

        Phi = np.asarray(self.structure.Phi, float)
        return tuple(d for d, row in zip(HUB_DOFS, Phi, strict=True) if np.any(row))

    @property
    def dofs_to_identify(self):
        """Argument ``dofs`` of :func:`whirlrom.identify` for this structure."""
        if self.identified_dofs is not None:
            return self.identified_dofs
        moved = set(self.hub_dofs)
        return "in-plane" if moved <= {"y", "z", "theta", "psi"} else "all"

    @property
    def rigid_structure(self):
        """The structure with the blades' rigid-body inertia added when the propeller model
        carries it, for propeller representations without blade inertia (Houbolt-Reed)."""
        if not self.propeller.has_mass:
            return self.structure
        from ..structure.rigid_rotor import with_rigid_rotor

        return with_rigid_rotor(self.structure, self.propeller)

    def replace(self, **changes) -> WhirlCase:
        """Copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            New field values by name, e.g. ``advance_ratio=...`` or ``rotor_speeds=...``
            (rad/s); names and units as in the class docstring.
        """
        return replace(self, **changes)
