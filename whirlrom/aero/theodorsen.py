"""Theodorsen's lift-deficiency function and R. T. Jones's two-state Wagner approximation.

Conventions
-----------
Time dependence ``exp(+i omega t)``; reduced frequency ``k = omega b / W`` with ``b = c / 2``
the semichord and ``W`` the section's relative speed; reduced time ``tau = W t / b = 2 W t / c``.
With this convention the circulatory lift of a harmonically oscillating thin aerofoil is
``C(k)`` times its quasi-steady value, ``C(k) = F(k) + i G(k)`` with ``G <= 0`` (a lag).

Theodorsen (NACA Report 496, 1935)::

    C(k) = H1(k) / (H1(k) + i H0(k)),     Hn = Hankel function of the second kind, order n
         = K1(i k) / (K0(i k) + K1(i k))  (modified Bessel functions; the same function)

with ``C(0) = 1`` and ``C(inf) = 1/2``. Tabulated values (Bisplinghoff, Ashley & Halfman,
*Aeroelasticity*, 1955, table 5-1; Fung, *An Introduction to the Theory of Aeroelasticity*,
1955, ch. 6): ``k = 0.1: F = 0.8319, G = -0.1723``; ``k = 0.5: F = 0.5979, G = -0.1507``;
``k = 1: F = 0.5394, G = -0.1003``.

R. T. Jones's approximation of Wagner's indicial function (the form used by the propeller
model, ``docs/propeller_model.md#aerodynamics``)::

    phi(tau) = 1 - A1 exp(-b1 tau) - A2 exp(-b2 tau),  (A1, A2, b1, b2) = (0.165, 0.335, 0.0455, 0.3)

Its frequency response, the lift-deficiency function of the two Wagner lag states
``z_i' = (2 W / c) b_i (A_i alpha - z_i)``, ``alpha_E = (1 - A1 - A2) alpha + z1 + z2``, is::

    C_J(k) = 1 - A1 i k / (i k + b1) - A2 i k / (i k + b2)

It has the exact limits ``C_J(0) = 1``, ``C_J(inf) = 1/2`` and stays within about 1-2 % of
``C(k)``. (W. P. Jones's constants (0.165, 0.335, 0.041, 0.32), used e.g. in the MSC Nastran
aeroelastic examples, are a different fit; whirlrom uses R. T. Jones's.)

Numerics
--------
``theodorsen`` evaluates the Hankel-function ratio (``scipy.special.hankel2``) for
``1e-12 <= k <= 1e3``. Outside that range the library functions lose accuracy (overflow of
``H1`` as ``k -> 0``, AMOS cancellation for ``k >> 1``), so the two asymptotic forms are used:

- ``k < 1e-12``: ``C = 1 - pi k / 2 + i k (ln(k/2) + gamma) + O(k^2 ln^2 k)`` (small-argument
  Bessel expansions; the neglected term is below 1e-21);
- ``k > 1e3``: ``C = S1 / (S0 + S1)`` with ``Sn`` the Hankel asymptotic series of order n
  (``H_n^(2)(k) ~ sqrt(2/(pi k)) exp(-i(k - n pi/2 - pi/4)) Sn(k)``), summed to 8 terms; the
  truncation error is below 1e-20.
"""

from __future__ import annotations

import logging
import math

import numpy as np
from scipy import special

__all__ = [
    "JONES_A1", "JONES_A2", "JONES_B1", "JONES_B2",
    "theodorsen", "jones_lift_deficiency", "wagner_jones",
]

logger = logging.getLogger(__name__)

JONES_A1 = 0.165
JONES_A2 = 0.335
JONES_B1 = 0.0455
JONES_B2 = 0.3

_K_SMALL = 1e-12
_K_LARGE = 1e3
_N_ASYMPTOTIC = 8


def _reduced_frequency(name: str, k) -> np.ndarray:
    """Validated reduced frequencies as a float array (any shape), k >= 0, inf allowed."""
    if np.iscomplexobj(k):
        raise TypeError(f"{name} must be real (reduced frequency, dimensionless), got complex values")
    try:
        arr = np.asarray(k, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a real number or array of real numbers, got {k!r}") from exc
    if np.any(np.isnan(arr)):
        raise ValueError(f"{name} contains NaN")
    if np.any(arr < 0):
        raise ValueError(
            f"{name} must be >= 0 (reduced frequency omega b / W); got a minimum of {arr.min()!r}. "
            "For negative frequencies use C(-k) = conj(C(k))."
        )
    return arr


def _hankel_series(order: int, k: np.ndarray) -> np.ndarray:
    """Asymptotic series S_n(k) of the Hankel function of the second kind (large k)."""
    mu = 4.0 * order**2
    term = np.ones_like(k, dtype=complex)
    total = term.copy()
    for m in range(1, _N_ASYMPTOTIC):
        # a_m = a_{m-1} (mu - (2m-1)^2) / (8 m), and H^(2) carries (-i)^m / k^m
        term = term * (mu - (2 * m - 1) ** 2) / (8.0 * m) * (-1j) / k
        total = total + term
    return total


def theodorsen(k) -> np.ndarray | complex:
    """Theodorsen's lift-deficiency function ``C(k) = F(k) + i G(k)``.

    Parameters
    ----------
    k : float or array_like
        Reduced frequency ``omega b / W`` (dimensionless), ``>= 0``; ``inf`` allowed.

    Returns
    -------
    complex or ndarray of complex
        ``C(k)``, same shape as ``k`` (a Python complex for scalar input). ``C(0) = 1``,
        ``C(inf) = 1/2``, ``Im C <= 0``.

    Raises
    ------
    TypeError
        If ``k`` is not real.
    ValueError
        If ``k`` is negative or NaN.
    """
    scalar = np.ndim(k) == 0
    kk = _reduced_frequency("k", k)
    out = np.empty(kk.shape, dtype=complex)
    small = kk < _K_SMALL
    large = kk > _K_LARGE
    mid = ~(small | large)
    if np.any(small):
        ks = kk[small]
        with np.errstate(divide="ignore", invalid="ignore"):
            log_term = np.where(ks > 0, ks * (np.log(np.where(ks > 0, ks, 1.0) / 2.0) + np.euler_gamma), 0.0)
        out[small] = 1.0 - 0.5 * math.pi * ks + 1j * log_term
    if np.any(mid):
        km = kk[mid]
        h1 = special.hankel2(1, km)
        h0 = special.hankel2(0, km)
        out[mid] = h1 / (h1 + 1j * h0)
    if np.any(large):
        kl = kk[large]
        finite = np.isfinite(kl)
        val = np.full(kl.shape, 0.5 + 0.0j)
        if np.any(finite):
            s0 = _hankel_series(0, kl[finite])
            s1 = _hankel_series(1, kl[finite])
            val[finite] = s1 / (s0 + s1)
        out[large] = val
    return complex(out) if scalar else out


def jones_lift_deficiency(k) -> np.ndarray | complex:
    """Frequency response of R. T. Jones's two-state Wagner approximation.

    ``C_J(k) = 1 - A1 i k / (i k + b1) - A2 i k / (i k + b2)`` with
    ``(A1, A2, b1, b2) = (0.165, 0.335, 0.0455, 0.3)``: the lift deficiency of the Wagner lag
    states of ``docs/propeller_model.md#aerodynamics``, an approximation of :func:`theodorsen` to about 1-2 %.

    Parameters
    ----------
    k : float or array_like
        Reduced frequency ``omega b / W`` (dimensionless), ``>= 0``; ``inf`` allowed.

    Returns
    -------
    complex or ndarray of complex
        ``C_J(k)``, same shape as ``k``; ``C_J(0) = 1``, ``C_J(inf) = 1 - A1 - A2 = 1/2``.
    """
    scalar = np.ndim(k) == 0
    kk = _reduced_frequency("k", k)
    out = np.empty(kk.shape, dtype=complex)
    inf = np.isinf(kk)
    kf = kk[~inf]
    ik = 1j * kf
    out[~inf] = 1.0 - JONES_A1 * ik / (ik + JONES_B1) - JONES_A2 * ik / (ik + JONES_B2)
    out[inf] = 1.0 - JONES_A1 - JONES_A2
    return complex(out) if scalar else out


def wagner_jones(tau) -> np.ndarray | float:
    """R. T. Jones's approximation of Wagner's indicial lift function.

    ``phi(tau) = 1 - 0.165 exp(-0.0455 tau) - 0.335 exp(-0.3 tau)``: the circulatory lift
    after a unit step in angle of attack at ``tau = 0``, relative to its final value.

    Parameters
    ----------
    tau : float or array_like
        Reduced time ``2 W t / c`` (dimensionless), ``>= 0``.

    Returns
    -------
    float or ndarray
        ``phi(tau)``, same shape as ``tau``; ``phi(0) = 0.5``, ``phi(inf) = 1``.
    """
    scalar = np.ndim(tau) == 0
    if np.iscomplexobj(tau):
        raise TypeError("tau must be real (reduced time 2 W t / c), got complex values")
    try:
        t = np.asarray(tau, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"tau must be a real number or array of real numbers, got {tau!r}") from exc
    if np.any(np.isnan(t)) or np.any(t < 0):
        raise ValueError(
            f"tau must be >= 0 (reduced time after the step) and not NaN, got minimum {np.nanmin(t)!r}"
        )
    out = 1.0 - JONES_A1 * np.exp(-JONES_B1 * t) - JONES_A2 * np.exp(-JONES_B2 * t)
    return float(out) if scalar else out
