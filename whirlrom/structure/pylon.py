"""The 2-DOF pitch/yaw pylon (``docs/conventions.md#pylon-model-and-gyroscopic-sign``).

Generalised coordinates ``q = (theta, psi)``: pitch and yaw rotations of a rigid pylon about a
pivot a distance ``a`` behind the hub. The hub moves by ``y = a psi``, ``z = -a theta`` and
rotates with the pylon (hub ``theta``, ``psi`` equal the pylon rotations). A rotor of polar
inertia ``J_p`` spinning at ``Omega`` about ``+x`` adds the gyroscopic matrix
``G = J_p Omega [[0, 1], [-1, 0]]`` on the left-hand side:

    I_theta theta'' + c_theta theta' + J_p Omega psi'   + K_theta theta = M_theta,
    I_psi   psi''   + c_psi   psi'   - J_p Omega theta' + K_psi   psi   = M_psi.

(The spin axis of the tilted rotor is ``(1, psi, -theta)``; its angular momentum changes at
``J_p Omega (0, psi', -theta')``, which the pylon must supply.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .. import _validation as v

__all__ = ["Pylon2DOF"]


@dataclass(frozen=True)
class Pylon2DOF:
    """Rigid pitch/yaw pylon on springs, pivot behind the hub.

    Parameters
    ----------
    pivot_distance : float
        Distance ``a`` from the pivot to the hub centre, m (pivot behind the hub for a > 0;
        negative values put the pivot ahead of the hub; 0 gives pure hub rotation).
    inertia_pitch, inertia_yaw : float
        Pitch and yaw moments of inertia about the pivot, kg m^2 (> 0), including whatever
        part of the propeller the propeller model does not carry.
    stiffness_pitch, stiffness_yaw : float
        Pitch and yaw spring stiffness, N m/rad (>= 0).
    damping_pitch, damping_yaw : float
        Viscous dampers, N m s/rad (>= 0, default 0).
    structural_damping : float
        Hysteretic damping coefficient ``g`` (>= 0, default 0): complex stiffness
        ``K (1 + i g)`` in the pk and g solvers; in the state-space eigenproblem an
        equivalent viscous damping (damping ratio ``g / 2`` in each in-vacuo mode, exact at
        the in-vacuo natural frequencies; see ``CoupledSystem``).
    polar_inertia : float
        Polar moment of inertia ``J_p`` of the rotor carried by the structure, kg m^2 (>= 0);
        it gives the gyroscopic coupling. Set 0 when the propeller model carries the blades'
        inertia (rigid blades with mass, flap blades).
    """

    pivot_distance: float
    inertia_pitch: float
    inertia_yaw: float
    stiffness_pitch: float
    stiffness_yaw: float
    damping_pitch: float = 0.0
    damping_yaw: float = 0.0
    structural_damping: float = 0.0
    polar_inertia: float = 0.0

    # labels of coupled modes use the whirl sense of (theta, psi) (see CoupledSystem)
    whirl_labels = True

    def __post_init__(self):
        checks = {
            "pivot_distance": {},
            "inertia_pitch": {"low": 0.0, "low_open": True},
            "inertia_yaw": {"low": 0.0, "low_open": True},
            "stiffness_pitch": {"low": 0.0},
            "stiffness_yaw": {"low": 0.0},
            "damping_pitch": {"low": 0.0},
            "damping_yaw": {"low": 0.0},
            "structural_damping": {"low": 0.0},
            "polar_inertia": {"low": 0.0},
        }
        for name, kw in checks.items():
            object.__setattr__(self, name, v.real_scalar(name, getattr(self, name), **kw))

    @classmethod
    def from_frequencies(
        cls,
        pivot_distance: float,
        inertia_pitch: float,
        inertia_yaw: float,
        frequency_pitch_hz: float,
        frequency_yaw_hz: float,
        damping_ratio: float = 0.0,
        polar_inertia: float = 0.0,
    ) -> Pylon2DOF:
        """Pylon with the stiffness set by uncoupled natural frequencies.

        Parameters
        ----------
        pivot_distance : float
            Pivot-to-hub distance ``a``, m.
        inertia_pitch, inertia_yaw : float
            Moments of inertia about the pivot, kg m^2 (> 0).
        frequency_pitch_hz, frequency_yaw_hz : float
            Uncoupled, non-rotating natural frequencies, Hz (>= 0):
            ``K = I (2 pi f)^2``.
        damping_ratio : float
            Viscous damping ratio of each uncoupled DOF, ``c = 2 zeta sqrt(K I)`` (0..1).
        polar_inertia : float
            Rotor polar inertia ``J_p``, kg m^2 (>= 0).
        """
        ip = v.real_scalar("inertia_pitch", inertia_pitch, low=0.0, low_open=True)
        iy = v.real_scalar("inertia_yaw", inertia_yaw, low=0.0, low_open=True)
        fp = v.real_scalar("frequency_pitch_hz", frequency_pitch_hz, low=0.0)
        fy = v.real_scalar("frequency_yaw_hz", frequency_yaw_hz, low=0.0)
        zeta = v.real_scalar("damping_ratio", damping_ratio, low=0.0, high=1.0)
        kp = ip * (2.0 * math.pi * fp) ** 2
        ky = iy * (2.0 * math.pi * fy) ** 2
        return cls(
            pivot_distance=pivot_distance, inertia_pitch=ip, inertia_yaw=iy,
            stiffness_pitch=kp, stiffness_yaw=ky,
            damping_pitch=2.0 * zeta * math.sqrt(kp * ip),
            damping_yaw=2.0 * zeta * math.sqrt(ky * iy),
            polar_inertia=polar_inertia,
        )

    @property
    def dofs(self) -> tuple[str, ...]:
        """Generalised coordinates ``('theta', 'psi')`` (pitch, yaw; rad)."""
        return ("theta", "psi")

    @property
    def n_dofs(self) -> int:
        return 2

    @property
    def M(self) -> np.ndarray:
        """Mass matrix ``diag(I_theta, I_psi)``, kg m^2."""
        return np.diag([self.inertia_pitch, self.inertia_yaw])

    @property
    def K(self) -> np.ndarray:
        """Stiffness matrix ``diag(K_theta, K_psi)``, N m/rad."""
        return np.diag([self.stiffness_pitch, self.stiffness_yaw])

    @property
    def gyro(self) -> np.ndarray:
        """Gyroscopic matrix per unit rotor speed, ``J_p [[0, 1], [-1, 0]]``, kg m^2."""
        jp = self.polar_inertia
        return np.array([[0.0, jp], [-jp, 0.0]])

    def G(self, rotor_speed: float) -> np.ndarray:
        """Gyroscopic matrix ``J_p Omega [[0, 1], [-1, 0]]`` on the left-hand side, N m s/rad.

        Parameters
        ----------
        rotor_speed : float
            Rotor speed ``Omega``, rad/s (positive: spin about ``+x``).

        Returns
        -------
        ndarray, shape (2, 2)
            Rows and columns ``(theta, psi)``; zero when ``polar_inertia`` is 0.
        """
        return v.real_scalar("rotor_speed", rotor_speed) * self.gyro

    def D(self, rotor_speed: float = 0.0) -> np.ndarray:
        """Velocity matrix of the equations of motion: viscous dampers plus gyroscopic part.

        ``diag(c_theta, c_psi) + G(rotor_speed)``, N m s/rad (the structural damping ``g`` is
        not in it: the solvers apply it to the stiffness).

        Parameters
        ----------
        rotor_speed : float
            Rotor speed ``Omega``, rad/s; 0 (default) gives the dampers alone.

        Returns
        -------
        ndarray, shape (2, 2)
            Rows and columns ``(theta, psi)``.
        """
        return np.diag([self.damping_pitch, self.damping_yaw]) + self.G(rotor_speed)

    @property
    def Phi(self) -> np.ndarray:
        """Hub mode shapes ``Phi[6, 2]``: rows (x, y, z, phi, theta, psi), columns (theta, psi).

        ``y = a psi``, ``z = -a theta``, hub ``theta`` and ``psi`` equal the pylon rotations.
        """
        a = self.pivot_distance
        P = np.zeros((6, 2))
        P[1, 1] = a  # y = a psi
        P[2, 0] = -a  # z = -a theta
        P[4, 0] = 1.0  # hub pitch = pylon pitch
        P[5, 1] = 1.0  # hub yaw = pylon yaw
        return P

    def natural_frequencies(self) -> np.ndarray:
        """Uncoupled non-rotating natural frequencies ``sqrt(K / I)``, rad/s, shape (2,)."""
        return np.sqrt(np.array([self.stiffness_pitch / self.inertia_pitch,
                                 self.stiffness_yaw / self.inertia_yaw]))

    def replace(self, **changes) -> Pylon2DOF:
        """Copy with some parameters changed (``dataclasses.replace``; validated again).

        Parameters
        ----------
        **changes
            New values by constructor name, e.g. ``stiffness_pitch=...`` (N m/rad) or
            ``pivot_distance=...`` (m); units as in the class docstring.
        """
        return replace(self, **changes)

    def to_modal(self):
        """The same structure as a :class:`~whirlrom.structure.ModalStructure`."""
        from .modal import ModalStructure

        return ModalStructure(self.M, self.D(0.0), self.K, self.Phi, gyro=self.gyro,
                              dofs=self.dofs, structural_damping=self.structural_damping)
