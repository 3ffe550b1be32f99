"""Damping ratio and damped frequency of eigenvalues, shared by every result object.

The eigenvalues ``lambda`` (1/s) of the coupled solvers, the Floquet exponents, the ROM poles
and the identified poles are all read the same way: ``zeta = -Re lambda / |lambda|``
(positive: stable) and ``f = |Im lambda| / (2 pi)`` (Hz).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["EigenvalueMeasures", "damping_ratio", "frequency_hz"]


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
