"""Rigid-rotor inertia of the blades, moved from the propeller model into a structure.

A propeller model with massless blades carries no inertia; the structure must then hold the
blades' rigid-body inertia: translational mass ``M_b`` at the hub, diametral inertia ``J/2``
and the gyroscopic coupling of the polar inertia ``J`` spinning at ``Omega`` (isotropic rotor,
N >= 3). At the hub, in the hub frame, the loads of that rigid rotor on the hub are

    F = -M_b X''_t,   Mx = -J phi'',   My = -J/2 theta'' - J Omega psi',
    Mz = -J/2 psi'' + J Omega theta',

so the structure gains ``Phi^T M6 Phi`` in its mass and ``Omega Phi^T G6 Phi`` in its damping
matrix, with ``M6 = diag(M_b, M_b, M_b, J, J/2, J/2)`` and ``G6[theta, psi] = J``,
``G6[psi, theta] = -J`` (for the pitch/yaw pylon this is the ``J_p Omega [[0, 1], [-1, 0]]`` of
``docs/conventions.md#pylon-model-and-gyroscopic-sign``).
"""

from __future__ import annotations

import numpy as np

from ..propeller import Propeller

__all__ = ["rigid_rotor_matrices", "with_rigid_rotor"]


def rigid_rotor_matrices(mass: float, polar_inertia: float) -> tuple[np.ndarray, np.ndarray]:
    """Hub mass matrix ``M6`` and gyroscopic matrix per unit rotor speed ``G6`` of a rigid rotor.

    The rotor is isotropic and centred on the hub (module notes): ``M6 = diag(M_b, M_b, M_b,
    J, J/2, J/2)``, ``G6[theta, psi] = J``, ``G6[psi, theta] = -J``, on the left-hand side of
    the hub equations (``M6 X'' + Omega G6 X' + ...``).

    Parameters
    ----------
    mass : float
        Translational mass ``M_b`` of the rotor (all blades), kg.
    polar_inertia : float
        Polar moment of inertia ``J`` about the spin axis, kg m^2 (the diametral inertia is
        ``J/2``, that of a thin isotropic rotor).

    Returns
    -------
    M6 : ndarray, shape (6, 6)
        Mass matrix in hub DOF order ``x, y, z, phi, theta, psi`` (kg for translations,
        kg m^2 for rotations).
    G6 : ndarray, shape (6, 6)
        Gyroscopic matrix per unit rotor speed (multiplied by ``Omega`` in rad/s), kg m^2,
        skew-symmetric.
    """
    J = float(polar_inertia)
    M6 = np.diag([mass, mass, mass, J, J / 2.0, J / 2.0])
    G6 = np.zeros((6, 6))
    G6[4, 5] = J
    G6[5, 4] = -J
    return M6, G6


def with_rigid_rotor(structure, propeller: Propeller | None = None, *, mass: float | None = None,
                     polar_inertia: float | None = None):
    """The structure plus the rigid-rotor inertia of the blades at the hub.

    Use it to couple a model without blade inertia (massless blades, Houbolt-Reed derivatives)
    with a structure that was set up for a propeller model that carries the blades. The added
    matrices are those of :func:`rigid_rotor_matrices`, brought to the structure's
    coordinates by its hub mode shapes: mass ``Phi^T M6 Phi``, gyroscopic part
    ``Omega Phi^T G6 Phi``.

    Parameters
    ----------
    structure : Pylon2DOF or structure
        A :class:`~whirlrom.structure.Pylon2DOF`, or any structure with ``M``, ``K``,
        ``Phi[6, n]``, ``D(rotor_speed)`` and ``dofs`` (e.g. a
        :class:`~whirlrom.structure.ModalStructure`).
    propeller : Propeller, optional
        Takes the mass and polar inertia of its blades (``blades_mass``, kg;
        ``polar_inertia``, kg m^2); overrides ``mass`` and ``polar_inertia``.
    mass : float, optional
        Rotor mass ``M_b``, kg, when no ``propeller`` is given.
    polar_inertia : float, optional
        Rotor polar inertia ``J``, kg m^2, when no ``propeller`` is given.

    Returns
    -------
    Pylon2DOF or ModalStructure
        A pylon stays a :class:`~whirlrom.structure.Pylon2DOF` (inertias increased by
        ``M_b a^2 + J/2``, polar inertia by ``J``; same matrices as the general route, and the
        whirl-sense mode names kept); any other structure becomes a
        :class:`~whirlrom.structure.ModalStructure` with the same DOF names and structural
        damping.

    Raises
    ------
    ValueError
        If neither ``propeller`` nor both ``mass`` and ``polar_inertia`` are given.
    """
    from .modal import ModalStructure

    if propeller is not None:
        mass, polar_inertia = propeller.blades_mass, propeller.polar_inertia
    if mass is None or polar_inertia is None:
        raise ValueError("with_rigid_rotor needs a propeller or both mass and polar_inertia")
    from .pylon import Pylon2DOF

    if isinstance(structure, Pylon2DOF):
        # same matrices as the general route below, kept as a pylon (whirl-sense mode names)
        extra = mass * structure.pivot_distance**2 + polar_inertia / 2.0
        return structure.replace(
            inertia_pitch=structure.inertia_pitch + extra,
            inertia_yaw=structure.inertia_yaw + extra,
            polar_inertia=structure.polar_inertia + polar_inertia,
        )
    M6, G6 = rigid_rotor_matrices(mass, polar_inertia)
    Phi = np.asarray(structure.Phi, float)
    D0 = np.asarray(structure.D(0.0), float)
    gyro = np.asarray(structure.D(1.0), float) - D0 + Phi.T @ G6 @ Phi
    return ModalStructure(
        np.asarray(structure.M, float) + Phi.T @ M6 @ Phi,
        D0,
        np.asarray(structure.K, float),
        Phi,
        gyro=gyro,
        dofs=tuple(structure.dofs),
        structural_damping=getattr(structure, "structural_damping", 0.0),
    )
