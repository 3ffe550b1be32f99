"""Damping ratio, damped frequency and whirl sense of eigenvalues, shared by every result object.

The eigenvalues ``lambda`` (1/s) of the coupled solvers, the Floquet exponents, the ROM poles
and the identified poles are all read the same way: ``zeta = -Re lambda / |lambda|``
(positive: stable) and ``f = |Im lambda| / (2 pi)`` (Hz).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["EigenvalueMeasures", "damping_ratio", "frequency_hz", "whirl_ratio"]


def damping_ratio(lam) -> np.ndarray:
    """``zeta = -Re lambda / |lambda|`` (dimensionless; positive = stable), elementwise.

    Parameters
    ----------
    lam : complex or array_like of complex, any shape
        Eigenvalues, 1/s.

    Returns
    -------
    ndarray of float, the shape of ``lam``
        0 where ``lambda = 0`` (the ratio is meaningless there); NaN where ``lambda`` is NaN
        (a lost mode or an unsolved point stays visibly missing).
    """
    lam = np.asarray(lam, complex)
    mag = np.abs(lam)
    # NaN magnitudes fail both tests below: the NaN real part passes through the division
    zeta = -lam.real / np.where(mag > 0, mag, 1.0)
    return np.where(mag == 0, 0.0, zeta)


def frequency_hz(lam) -> np.ndarray:
    """Damped frequency ``|Im lambda| / (2 pi)``, Hz, elementwise (a NaN imaginary part stays NaN).

    Parameters
    ----------
    lam : complex or array_like of complex, any shape
        Eigenvalues, 1/s.
    """
    return np.abs(np.asarray(lam, complex).imag) / (2.0 * math.pi)


def whirl_ratio(theta, psi, eigenvalue) -> np.ndarray:
    """Sense of whirl of hub rotations ``(theta, psi)`` of modes ``exp(eigenvalue t)``.

    The real motion ``Re((theta, psi) e^{lambda t})`` of a mode with ``Im lambda > 0`` splits
    into a circular component turning with the rotor (from +y towards +z, i.e. positive about
    +x), of amplitude ``|theta + i psi|``, and one turning against it, ``|theta - i psi|``;
    for ``Im lambda < 0`` the two swap. The ratio ``(fwd - bwd) / (fwd + bwd)`` is +1 for pure
    forward whirl, -1 for pure backward whirl and 0 for planar motion (or no hub rotation).

    Parameters
    ----------
    theta, psi : array_like, complex, shape (k,)
        Hub pitch and yaw components of the mode shapes.
    eigenvalue : array_like, complex, shape (k,)
        Eigenvalues, 1/s.

    Returns
    -------
    ndarray, shape (k,)
    """
    theta, psi = np.asarray(theta, complex), np.asarray(psi, complex)
    lam = np.asarray(eigenvalue, complex)
    fwd = np.abs(theta + 1j * psi)
    bwd = np.abs(theta - 1j * psi)
    fwd, bwd = np.where(lam.imag < 0, bwd, fwd), np.where(lam.imag < 0, fwd, bwd)
    tot = fwd + bwd
    out = np.zeros(np.broadcast(fwd, lam).shape)
    ok = tot > 0
    out[ok] = (fwd - bwd)[ok] / tot[ok]
    out[lam.imag == 0] = 0.0  # aperiodic motion has no whirl sense
    return out


class EigenvalueMeasures:
    """``frequency_hz`` and ``damping_ratio`` properties of a result that holds ``eigenvalues``
    (complex ndarray, 1/s, any shape): the base of every solver result that stores only its
    eigenvalues."""

    @property
    def frequency_hz(self) -> np.ndarray:
        """Damped frequencies ``|Im lambda| / (2 pi)`` of :attr:`eigenvalues`, Hz, same shape
        (read-only)."""
        return _read_only(frequency_hz(self.eigenvalues))

    @property
    def damping_ratio(self) -> np.ndarray:
        """``zeta = -Re lambda / |lambda|`` of :attr:`eigenvalues` (positive = stable), same
        shape, read-only; 0 where lambda = 0, NaN where lambda is NaN (a lost mode, a failed
        point)."""
        return _read_only(damping_ratio(self.eigenvalues))


def _read_only(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    if a.ndim:
        a.setflags(write=False)
    return a
