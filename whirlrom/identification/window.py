"""What a pulse record can support: the exponential window against the records' error floor.

Multiplying the input and the output records by ``e^{-a t}`` evaluates their transforms at
``s = a + i omega`` (:mod:`whirlrom.identification.pulse`). The window scales the input's
transform down to ``|U(a + i omega)|``, but not the error floor of the simulated records, so
the identified ratio ``Y / U`` carries an error of about ``floor |U(0)| / |U(a + i omega)|``.
:func:`window_error` estimates it, :func:`check_window` refuses a window whose estimate
reaches 1 % and warns above 1e-4, naming the largest window the record supports; the pulse
identification calls it before any simulation. The estimate grows with ``a`` and with the
pulse length: a shorter pulse (higher ``f_max_hz``) supports a larger window.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from .. import _validation as v
from ..warnings import IdentificationWarning
from .pulse import Pulse, _pulse_samples, laplace_samples

__all__ = ["window_error", "check_window"]

# Exponential window: the simulated records carry an error floor relative to their own scale
# (the integrator's absolute tolerance per unit amplitude, atol_factor, and the loads' round-off:
# measured 5e-11..7e-11 on the reference flap case and 1e-12..1e-11 on the rigid one at the
# default amplitude, whatever atol_factor below 1e-10), which the window does not scale down
# while it scales the signal's transform down to |U(a + i omega)| / |U(0)|. The spectra then
# carry an error of about floor / that ratio: with floor = max(atol_factor, 1e-10) the measured
# errors (reference cases, a = 300..1000 1/s) are 0.5 to 30 times the estimate. Refuse a window
# whose estimate reaches 1 %, warn above 1e-4 (the accuracy the rational fits are asked for).
_WINDOW_ERROR_MAX = 1e-2
_WINDOW_ERROR_WARN = 1e-4
_RECORD_FLOOR = 1e-10


def window_error(pulse: Pulse, omega, a: float | None = None, *, samples=None) -> float:
    """Estimated relative error that the exponential window adds to identified spectra.

    The window ``e^{-a t}`` scales the transform of the input down to ``|U(a + i omega)|``
    while the error floor of the simulated records (relative to their scale: ``atol_factor``,
    and the loads' round-off, taken as 1e-10) stays: the ratio ``Y / U`` then carries an error
    of about ``floor * |U(0)| / |U(a + i omega)|`` (``U(0)``: the unwindowed transform at
    zero frequency, the input's own scale). On the reference cases the measured error is 0.5
    to 30 times this estimate. It grows with ``a`` and with the pulse length: a shorter pulse
    (higher ``f_max_hz``) supports a larger window.

    Parameters
    ----------
    pulse : Pulse
        The excitation (shape, width, time step, ``atol_factor``).
    omega : array_like, shape (n_freq,)
        Angular frequencies of the grid, rad/s.
    a : float, optional
        Window, 1/s (default ``pulse.exponential_window``).
    samples : ndarray, optional
        The pulse samples (internal reuse).

    Returns
    -------
    float
        Largest estimated relative error over the grid (dimensionless).
    """
    a = pulse.exponential_window if a is None else a
    g = _pulse_samples(pulse) if samples is None else samples
    w = np.asarray(omega, float)
    scale = abs(laplace_samples(g, pulse.step, np.array([0.0]))[0])
    U = np.abs(laplace_samples(g, pulse.step, a + 1j * w))
    floor = max(pulse.atol_factor, _RECORD_FLOOR)
    with np.errstate(divide="ignore"):
        return float(floor * scale / max(float(U.min()), np.finfo(float).tiny))


def _window_bound(pulse: Pulse, omega, target: float, samples) -> float:
    """Largest window (1/s) below ``pulse.exponential_window`` whose error estimate is at most
    ``target`` (to 0.1 %; 0 if even a = 0 does not reach it)."""
    def err(a):
        return window_error(pulse, omega, a, samples=samples)

    hi = pulse.exponential_window
    lo = hi / 2.0
    while err(lo) > target:
        hi, lo = lo, lo / 2.0
        if lo < 1e-6:
            return 0.0
    while hi - lo > 1e-3 * hi:  # the estimate grows monotonically with a below the bound
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if err(mid) <= target else (lo, mid)
    return lo


def check_window(pulse: Pulse, omega, *, samples=None) -> float:
    """Check the exponential window against what the pulse record can support.

    Parameters
    ----------
    pulse : Pulse
        The excitation; its ``exponential_window`` is checked.
    omega : array_like, shape (n_freq,)
        Angular frequencies of the grid, rad/s.
    samples : ndarray, optional
        The pulse samples (internal reuse).

    Returns
    -------
    float
        The error estimate of :func:`window_error`.

    Raises
    ------
    ValueError
        If the estimate reaches 1e-2: the message gives the largest window the record supports.

    Warns
    -----
    IdentificationWarning
        If the estimate exceeds 1e-4, with the window that keeps it below.
    """
    g = _pulse_samples(pulse) if samples is None else samples
    a = pulse.exponential_window
    err = window_error(pulse, omega, samples=g)
    if err <= _WINDOW_ERROR_WARN:
        return err
    eps = np.finfo(float).eps
    t_round = math.log(1.0 / eps) / a
    why = (f"the window scales the pulse transform |U(a + i omega)| down to "
           f"{max(pulse.atol_factor, _RECORD_FLOOR) / err:.2e} of its unwindowed scale, while the error "
           f"floor of the simulated records stays at about {max(pulse.atol_factor, _RECORD_FLOOR):.0e} of it")
    if t_round < pulse.pulse_end:
        why += (f"; e^(-a t) falls below double-precision round-off ({eps:.1e}) after {t_round:.3g} s, "
                f"before the pulse ends at {pulse.pulse_end:.3g} s")
    a_ok = _window_bound(pulse, omega, _WINDOW_ERROR_WARN, g)
    advice = (f"use exponential_window <= {a_ok:.3g} 1/s (estimated error <= {_WINDOW_ERROR_WARN:g}), "
              "or a shorter pulse, which supports a larger window (higher f_max_hz, now "
              f"{pulse.f_max_hz:g} Hz)")
    if err >= _WINDOW_ERROR_MAX:
        a_max = _window_bound(pulse, omega, _WINDOW_ERROR_MAX, g)
        raise ValueError(
            f"exponential_window = {a:g} 1/s is more than this pulse record can support: {why}, so the "
            f"spectra would be wrong by about {err:.2g} (relative). The largest window with an estimated "
            f"error below {_WINDOW_ERROR_MAX:g} is about {a_max:.3g} 1/s; {advice}"
        )
    warnings.warn(
        f"exponential_window = {a:g} 1/s: {why}; the spectra carry an estimated relative error of "
        f"{err:.2g}; {advice}",
        IdentificationWarning, stacklevel=v.user_stacklevel(),
    )
    return err
