"""Multi-blade (Coleman) coordinate transform.

Blade coordinates ``q_k`` (k = 0..N-1, azimuth ``psi_k = psi + 2 pi k / N``) are written as

    q_k = q_0 + sum_n (q_nc cos n psi_k + q_ns sin n psi_k) + q_d (-1)^k     (q_d: N even)

i.e. ``q_blades = T(psi) q_mbc``. For an isotropic rotor in axisymmetric flow the transformed
linear system is time-invariant when N >= 3 (Bir 2008, "Multi-blade coordinate transformation
and its application to wind turbine analysis", AIAA 2008-1300).

A propeller state vector holds ``n_types`` per-blade state types, type-major
(``x[i * N + k]`` is type ``i`` of blade ``k``), followed by ``n_rotor`` rotor-level states
that already live in the fixed frame (e.g. a dynamic inflow). The full transform is
``T = blkdiag(kron(I_n_types, T1), I_n_rotor)``: the rotor-level states pass unchanged and the
block of ``T'`` that belongs to them is zero.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "coordinate_names",
    "coleman_matrix",
    "coleman_matrix_derivative",
    "state_names",
    "state_transform",
    "transform_linear_system",
]


def coordinate_names(n_blades: int) -> tuple[str, ...]:
    """Names of the multi-blade coordinates: ``'0', '1c', '1s', ..., 'd'`` (d for even N).

    Parameters
    ----------
    n_blades : int
        Number of blades N.
    """
    names = ["0"]
    for n in range(1, (n_blades - 1) // 2 + 1):
        names += [f"{n}c", f"{n}s"]
    if n_blades % 2 == 0:
        names.append("d")
    return tuple(names)


def state_names(state_types, n_blades: int, rotor_states=()) -> tuple[str, ...]:
    """Names of the multi-blade states: ``'<type>_<coord>'`` type-major, then the rotor states.

    Parameters
    ----------
    state_types : sequence of str
        Per-blade state types (e.g. ``'beta'``, ``'z1_s3'``).
    n_blades : int
        Number of blades N.
    rotor_states : sequence of str
        Names of the rotor-level (fixed-frame) states, kept as they are.
    """
    coords = coordinate_names(n_blades)
    return tuple(f"{s}_{c}" for s in state_types for c in coords) + tuple(rotor_states)


def state_transform(n_types: int, n_blades: int, psi: float, n_rotor: int = 0, *, inverse: bool = False):
    """``T(psi) = blkdiag(kron(I, T1(psi)), I)`` (or its inverse), blade states from multi-blade ones.

    Parameters
    ----------
    n_types : int
        Number of per-blade state types.
    n_blades : int
        Number of blades N.
    psi : float
        Azimuth of blade 0, rad.
    n_rotor : int
        Number of rotor-level states (identity block).
    inverse : bool
        Return ``T^-1`` (multi-blade states from blade states).

    Returns
    -------
    ndarray, shape (n_types N + n_rotor, n_types N + n_rotor)
    """
    T1 = coleman_matrix(n_blades, psi)
    if inverse:
        T1 = np.linalg.inv(T1)
    return _blocks(T1, n_types, np.eye(n_rotor))


def _blocks(T1: np.ndarray, n_types: int, rotor: np.ndarray) -> np.ndarray:
    nb = n_types * T1.shape[0]
    nr = rotor.shape[0]
    T = np.zeros((nb + nr, nb + nr))
    T[:nb, :nb] = np.kron(np.eye(n_types), T1)
    T[nb:, nb:] = rotor
    return T


def _harmonics(n_blades: int) -> int:
    return (n_blades - 1) // 2


def coleman_matrix(n_blades: int, psi: float) -> np.ndarray:
    """``T1(psi)`` (N x N), blade coordinates from multi-blade coordinates.

    Parameters
    ----------
    n_blades : int
        Number of blades N.
    psi : float
        Azimuth of blade 0, rad.
    """
    psik = psi + 2.0 * math.pi * np.arange(n_blades) / n_blades
    cols = [np.ones(n_blades)]
    for n in range(1, _harmonics(n_blades) + 1):
        cols += [np.cos(n * psik), np.sin(n * psik)]
    if n_blades % 2 == 0:
        cols.append((-1.0) ** np.arange(n_blades))
    return np.column_stack(cols)


def coleman_matrix_derivative(n_blades: int, psi: float) -> np.ndarray:
    """``dT1/dpsi`` (N x N), 1/rad.

    Parameters
    ----------
    n_blades : int
        Number of blades N.
    psi : float
        Azimuth of blade 0, rad.
    """
    psik = psi + 2.0 * math.pi * np.arange(n_blades) / n_blades
    cols = [np.zeros(n_blades)]
    for n in range(1, _harmonics(n_blades) + 1):
        cols += [-n * np.sin(n * psik), n * np.cos(n * psik)]
    if n_blades % 2 == 0:
        cols.append(np.zeros(n_blades))
    return np.column_stack(cols)


def transform_linear_system(
    A, B, C, n_types: int, n_blades: int, psi: float, rotor_speed: float, n_rotor: int = 0
):
    """Transform a blade-coordinate linear system at azimuth ``psi`` to multi-blade coordinates.

    The blade states are type-major (``x[i * N + k]``), followed by ``n_rotor`` rotor-level
    states. With ``x = T z`` and ``T' = Omega dT/dpsi`` (zero on the rotor-level block):
    ``A_nr = T^-1 (A T - T')``, ``B_nr = T^-1 B``, ``C_nr = C T``.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix in blade coordinates at azimuth ``psi``, 1/s; ``n = n_types N + n_rotor``.
    B : ndarray, shape (n, m)
        Input matrix.
    C : ndarray, shape (p, n)
        Output matrix.
    n_types : int
        Number of per-blade state types.
    n_blades : int
        Number of blades N.
    psi : float
        Azimuth of blade 0 at which the Jacobians were taken, rad.
    rotor_speed : float
        Omega, rad/s.
    n_rotor : int
        Number of rotor-level (fixed-frame) states at the end of the state vector.

    Returns
    -------
    A_nr, B_nr, C_nr : ndarray
    """
    T1 = coleman_matrix(n_blades, psi)
    dT1 = rotor_speed * coleman_matrix_derivative(n_blades, psi)
    rotor = np.eye(n_rotor)
    T = _blocks(T1, n_types, rotor)
    Tinv = _blocks(np.linalg.inv(T1), n_types, rotor)
    Td = _blocks(dT1, n_types, np.zeros((n_rotor, n_rotor)))
    return Tinv @ (A @ T - Td), Tinv @ B, C @ T
