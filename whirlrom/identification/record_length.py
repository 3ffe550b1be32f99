"""The automatic pulse record length predicted from the linearised propeller.

The first guess of an automatic pulse record (:mod:`whirlrom.identification.pulse`, section
*Record length*): the linear model's pulse response, in modal coordinates, tells when the
tail has decayed and how much of each entry's transform a record of a given length cuts off.
The nonlinear record's own tail then decides.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ..labels import HUB_LOADS, entry_scales, vanishes_by_symmetry
from .laplace import laplace_samples

__all__ = ["linear_record_length", "significant_channels", "SIGNIFICANT", "TAIL_FRACTION"]

SIGNIFICANT = 1e-6
"""Load channels below this fraction of the largest peak of the same kind are not used as a
decay criterion (their content is round-off), beyond those that vanish by symmetry."""

TAIL_FRACTION = 0.1
"""The tail of a record is its last 10 %."""

# margin of the predicted record length: the linear prediction's tail sits at 0.7-0.95 of the
# decay level on the reference cases; the nonlinear record must not miss it by a hair
_RECORD_MARGIN = 1.03
_U_ZERO = 1e-12  # |U| below this fraction of its peak: the ratio Y/U is undefined


def significant_channels(peaks: np.ndarray, dof: str) -> np.ndarray:
    """Mask of load channels that respond to ``dof`` at linear order and are not negligible.

    Parameters
    ----------
    peaks : ndarray, shape (6,)
        Peak magnitude of each load channel (rows ``HUB_LOADS``).
    dof : str
        Perturbed hub DOF.

    Returns
    -------
    ndarray of bool, shape (6,)
        Channels that do not vanish by symmetry and reach ``SIGNIFICANT`` of the largest peak
        of their kind (forces, moments).
    """
    mask = np.array([not vanishes_by_symmetry(lab, dof) for lab in HUB_LOADS])
    for group in (slice(0, 3), slice(3, 6)):
        p = np.where(mask[group], peaks[group], 0.0)
        top = p.max()
        mask[group] &= p > SIGNIFICANT * top if top > 0 else False
    return mask


def linear_record_length(linear_model, pulse, dof: str, omega=None) -> float | None:
    """Record length at which the linear model's pulse response has decayed as
    :attr:`~whirlrom.identification.pulse.Pulse.decay_tol` asks, s.

    The response of a state-space model to the pulse ``g`` is, in modal coordinates, the
    feed-through of ``g, g', g''`` plus ``sum_k c_k z_k(t)`` with ``z_k' = p_k z_k + b_k g``:
    integrated exactly over each time step until the pulse has ended and in closed form
    ``z_k(t_e) e^{p_k (t - t_e)}`` after it. The record then ends where the last 10 % of it
    (the tail window) lies below ``decay_tol`` of the peak in every significant load
    channel. After the pulse the channels are bounded by the envelope
    ``sum_k |c_k z_k(t_e)| e^{-(a - Re p_k)(t - t_e)}`` (a slight overestimate, which serves as
    part of the margin, with 3 % more on the length). A first guess only: the nonlinear
    record's own tail decides (``Pulse`` notes, *Record length*).

    Parameters
    ----------
    linear_model : HubStateSpace
        Linearised propeller (inputs include ``dof``, outputs the hub loads).
    pulse : Pulse
        The excitation (shape, window, decay level, time step, ``max_duration``).
    dof : str
        Perturbed hub DOF.
    omega : array_like, optional
        The identification grid, rad/s (default ``pulse.default_omega()``): where the
        leakage budget is checked.

    Returns
    -------
    float or None
        Seconds, at least the pulse's end plus the two tail windows; None when the model
        is unstable (after the window), has no states, or its modes are defective.

    Notes
    -----
    Two criteria, the longer record wins. (1) The tail level
    (``decay_tol``). (2) The leakage budget ``leakage_tol``: the part of the transform cut
    off at ``T``, ``sum_k c_k z_k(t_e) e^{-p_k t_e} e^{(p_k - s) T} / (s - p_k)``, divided by
    the pulse spectrum ``U(s)`` and by the entry's scale (its largest magnitude over the grid,
    see :func:`~whirlrom.labels.entry_scales`), is bounded mode by mode and must stay below
    ``leakage_tol`` at every frequency of the grid and in every entry. The tail level alone
    does not bound the spectrum error: relative to the peak of a response that the pulse's
    acceleration terms dominate it allows errors from 0.3 to 1.2 times ``decay_tol`` on the
    reference cases.
    """
    if linear_model.n_states == 0 or dof not in linear_model.inputs:
        return None
    A, Bp, C, Dp, D1p, D2 = linear_model.proper_part()
    j = linear_model.inputs.index(dof)
    try:
        lam, V = np.linalg.eig(A)
        if np.linalg.cond(V) > 1e10:
            return None
        b = np.linalg.solve(V, Bp[:, j])
    except np.linalg.LinAlgError:
        return None
    a = pulse.exponential_window
    sigma = a - lam.real
    if np.any(sigma <= 0):
        return None
    c = C @ V * b[None, :]  # (p, n): modal output weights for a unit input
    dt = pulse.step
    t_e = pulse.pulse_end
    n_e = int(math.ceil(t_e / dt)) + 1
    horizon = min(pulse.max_duration, t_e + 2.0 * math.log(1.0 / pulse.decay_tol) / float(sigma.min()))
    t = np.arange(n_e) * dt
    ts = ca.SX.sym("t")
    gx = pulse.shape_function(ts)
    gfun = ca.Function("g", [ts], [ca.vertcat(gx, ca.jacobian(gx, ts), ca.jacobian(ca.jacobian(gx, ts), ts))])
    g = np.asarray(gfun.map(n_e)(t[None, :n_e]).full())  # (3, n_e): g, g', g''
    # exact step of z' = p z + g for g linear over the step (first-order hold):
    # z[n+1] = e z[n] + w0 g[n] + w1 g[n+1]
    e = np.exp(lam * dt)
    with np.errstate(divide="ignore", invalid="ignore"):
        small = np.abs(lam * dt) < 1e-8
        phi1 = np.where(small, dt, (e - 1) / lam)
        w1 = np.where(small, dt / 2, (e - 1 - lam * dt) / (lam**2 * dt))
    w0 = phi1 - w1
    z = np.zeros((n_e, lam.size), complex)
    for n in range(n_e - 1):
        z[n + 1] = e * z[n] + w0 * g[0, n] + w1 * g[0, n + 1]
    # during the pulse: the response itself; after it, its first 0.1 s (the peak of a ringing
    # mode comes right after a short pulse) and then the envelope sum_k |c_k z_k| e^{-sigma_k t},
    # an upper bound of every channel that decreases monotonically
    y_pulse = (z @ c.T).real + np.outer(g[0], Dp[:, j]) + np.outer(g[1], D1p[:, j]) + np.outer(g[2], D2[:, j])
    t_ring = np.arange(1, int(math.ceil(0.1 / dt)) + 1) * dt
    y_ring = ((np.exp(np.outer(t_ring, lam)) * z[-1][None, :]) @ c.T).real
    ta = t[:n_e]
    yw = np.abs(np.concatenate([y_pulse * np.exp(-a * ta)[:, None],
                                y_ring * np.exp(-a * (t_e + t_ring))[:, None]]))
    peaks = yw.max(axis=0)
    sig = significant_channels(peaks, dof)
    if not sig.any():
        return None
    amp = np.abs(c[sig] * z[-1][None, :])  # (channels, modes) at the end of the pulse
    tt = t_e + np.linspace(0.0, horizon - t_e, 400)
    env = amp @ np.exp(-np.outer(sigma, tt - t_e)) * np.exp(-a * t_e)  # (channels, 400)
    ratio = (env / (pulse.decay_tol * peaks[sig, None])).max(axis=0)
    above = np.flatnonzero(ratio >= 1.0)
    t_min = pulse.pulse_end / (1.0 - 2.0 * TAIL_FRACTION)
    if above.size == 0:
        return t_min
    k = int(above[-1])
    if k + 1 < tt.size:  # log-linear interpolation to the crossing
        r0, r1 = math.log(ratio[k]), math.log(ratio[k + 1])
        t_cross = tt[k] + (tt[k + 1] - tt[k]) * r0 / (r0 - r1) if r0 > r1 else tt[k]
    else:
        t_cross = tt[k]
    T_tail = _RECORD_MARGIN * t_cross / (1.0 - TAIL_FRACTION)
    T_leak = _leakage_record_length(pulse, lam, c, z[-1], Dp[:, j], D1p[:, j], D2[:, j], dof,
                                    pulse.default_omega() if omega is None else np.asarray(omega, float),
                                    horizon)
    return max(T_tail, T_leak, t_min)


def _leakage_record_length(pulse, lam, c, z_e, d0, d1, d2, dof, omega, horizon) -> float:
    """Shortest record whose predicted leakage (notes of :func:`linear_record_length`) is below
    ``pulse.leakage_tol`` in every entry, s."""
    a = pulse.exponential_window
    s = a + 1j * omega
    sigma = a - lam.real
    t_e = pulse.pulse_end
    # pulse spectrum on the grid (analytic shapes: the rectangle rule is exact to round-off)
    ts = ca.SX.sym("t")
    n_p = int(math.ceil(t_e / pulse.step)) + 1
    tp = np.arange(n_p) * pulse.step
    g = np.asarray(ca.Function("g", [ts], [pulse.shape_function(ts)]).map(n_p)(tp[None, :]).full()).ravel()
    U = np.abs(laplace_samples(g, pulse.step, s))
    U = np.maximum(U, _U_ZERO * U.max())
    # entry scales from the linear model's spectra, floored at 1e-3 of the largest entry of
    # the same kind in the column (exactly vanishing entries carry no leakage to speak of)
    den = s[:, None] - lam[None, :]  # (n_freq, n_modes)
    H = (1.0 / den) @ c.T + d0 + s[:, None] * d1 + (s**2)[:, None] * d2  # (n_freq, 6)
    scale = entry_scales(H[:, :, None], (dof,))[:, 0]
    for grp in (slice(0, 3), slice(3, 6)):
        scale[grp] = np.maximum(scale[grp], 1e-3 * scale[grp].max())
    # B[i, k] = max over the grid of mode k's leakage into entry i at T = t_e
    amp = np.abs(c * z_e[None, :]) * math.exp(-a * t_e)  # (6, n_modes)
    worst = (1.0 / (np.abs(den) * U[:, None])).max(axis=0)  # (n_modes,)
    B = amp * worst[None, :] / scale[:, None]
    tt = t_e + np.linspace(0.0, horizon - t_e, 400)
    f = (B @ np.exp(-np.outer(sigma, tt - t_e))).max(axis=0) / pulse.leakage_tol
    above = np.flatnonzero(f >= 1.0)
    if above.size == 0:
        return t_e
    k = int(above[-1])
    if k + 1 < tt.size and f[k] > f[k + 1] > 0:
        r0, r1 = math.log(f[k]), math.log(f[k + 1])
        return float(tt[k] + (tt[k + 1] - tt[k]) * r0 / (r0 - r1))
    return float(tt[k])
