"""Harmonic (stepped-sine) identification: the slow reference for the pulse method.

One simulation per frequency and perturbed hub DOF, ``X_j(t) = A sin(omega t)`` from the
trim. After the transient has died out (``settle_time``) the complex amplitudes of the hub
motion and of the perturbation loads are projected on ``e^{-i omega t}`` over a whole number
of periods,

    c_x = (1/n) sum_k x(t_k) e^{-i omega t_k},    H[:, i, j] = c_{y_i} / c_u,

with ``n = n_periods * samples_per_period`` uniform samples. Over whole periods the rectangle
rule projects out every harmonic ``k omega`` with ``k = 0, 2, 3, ..., samples_per_period - 2``
exactly, so the static offset and the nonlinear harmonics of the response drop out (unlike a
pulse, where the even-order terms land in the band); combination frequencies with the
N/rev periodicity of the nonlinear terms leak only by their amplitude over the number of
samples. That leakage dominates what remains (proportional to the amplitude, falling with
``n_periods``: on the reference rigid blades 6.7e-6 of each entry's largest magnitude at the
default 1e-6 and 4 periods, 1.7e-6 with 8 periods), before the transient left at
``settle_time`` (``settle_tol``) and the integration error. A second projection over the first and the last
half of the periods checks that the response is periodic (settled).

``omega = 0`` is handled as a static test: the offset ``A (1 - exp(-(t / tau)^2))`` is ramped
in smoothly (``tau = settle_time / 4``) and the loads are averaged after twice the settle
time; the static offset is run as +A and -A and half the difference kept, because the
even-order terms do not average out at zero frequency (two runs).
"""

from __future__ import annotations

import logging
import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .. import _validation as v
from ..io import FrozenDict
from ..labels import PROPELLER_INPUTS, entry_scales
from ..model.hub_motion import ShapedMotion
from ..model.propeller_model import INTEGRATION_METHODS
from ..warnings import IdentificationWarning
from .pulse import _input_history, _normalize_amplitude, _simulate, resolve_amplitude

__all__ = ["Harmonic", "HarmonicColumns", "harmonic_columns", "harmonic_response"]

log = logging.getLogger(__name__)

_FALLBACK_SETTLE_TIME = 2.0  # s, when no decay rate is known
_MIN_SETTLE_TIME = 0.05  # s, models without states
_STATIC_SAMPLES = 16
# Entries below this fraction of their column's largest same-kind entry are judged for settling
# against that level: their content is the round-off of subtracting the trim loads (eps |F_trim| / A),
# which no settling time removes, while a transient shows in the column's large entries.
_NEGLIGIBLE_ENTRY = 1e-3


@dataclass(frozen=True)
class Harmonic:
    """Stepped-sine excitation (one run per frequency and perturbed DOF).

    Parameters
    ----------
    omega : array_like, optional
        Angular frequencies, rad/s (>= 0, strictly increasing). Default: the ``omega`` given
        to :func:`~whirlrom.identification.identify.identify` (its default grid has 1101
        frequencies: expensive).
    amplitude : float or mapping, optional
        Sine amplitude per DOF (m or rad; a number for every DOF or ``{dof: amplitude}``).
        Default as for :class:`~whirlrom.identification.pulse.Pulse`: 1e-6 rad and 1e-6 R m.
    n_periods : int
        Whole periods analysed after the transient (>= 1, default 4; >= 2 enables the
        settling check).
    settle_time : float, optional
        Time discarded before the analysis, s. Default ``ln(1 / settle_tol) / sigma`` with
        ``sigma`` the slowest decay rate of the isolated propeller.
    samples_per_period : int
        Samples per period in the analysis window (>= 4, default 32).
    rtol : float
        CVODES relative tolerance (default 1e-9).
    atol_factor : float
        CVODES absolute tolerance per unit amplitude (``atol = atol_factor * A``).
    integrator : {'adams', 'bdf'}
        CVODES method (see :class:`~whirlrom.identification.pulse.Pulse`). The defaults
        (Adams, ``rtol=1e-9``; before whirlrom 0.2: BDF, ``1e-10``) give the same spectra to
        about 1e-7 on the flap reference (the method's own error there is 1.4e-5) for a
        quarter of the cost.
    settle_tol : float
        Transient level left at ``settle_time`` (default 1e-7) for the automatic settle time.
    periodicity_tol : float
        Warn when the amplitudes over the first and the last half of the analysed periods
        differ by more than this, relative to each entry's largest magnitude over the
        frequencies (default 1e-4, ten times below the 1e-3 acceptance limit of identified
        spectra, ``docs/verification.md#the-ladder``).
    """

    omega: tuple[float, ...] | None = None
    amplitude: float | tuple[tuple[str, float], ...] | None = None
    n_periods: int = 4
    settle_time: float | None = None
    samples_per_period: int = 32
    rtol: float = 1e-9
    atol_factor: float = 1e-10
    integrator: str = "adams"
    settle_tol: float = 1e-7
    periodicity_tol: float = 1e-4

    def __post_init__(self):
        set_ = object.__setattr__
        if self.omega is not None:
            w = v.omega_array("omega", self.omega)
            if np.any(w < 0):
                raise ValueError(f"omega must be >= 0 rad/s, got {w[w < 0][0]!r}")
            if np.any(np.diff(w) <= 0):
                raise ValueError("omega must be strictly increasing (rad/s)")
            set_(self, "omega", tuple(float(x) for x in w))
        set_(self, "amplitude", _normalize_amplitude(self.amplitude))
        set_(self, "n_periods", v.integer("n_periods", self.n_periods, low=1))
        if self.settle_time is not None:
            set_(self, "settle_time", v.real_scalar("settle_time", self.settle_time, low=0.0, low_open=True))
        set_(self, "samples_per_period", v.integer("samples_per_period", self.samples_per_period, low=4))
        set_(self, "rtol", v.real_scalar("rtol", self.rtol, low=0.0, low_open=True, high=1e-3))
        set_(self, "atol_factor", v.real_scalar("atol_factor", self.atol_factor, low=0.0, low_open=True))
        set_(self, "integrator", v.choice("integrator", self.integrator, INTEGRATION_METHODS))
        set_(self, "settle_tol",
             v.real_scalar("settle_tol", self.settle_tol, low=0.0, high=1.0, low_open=True, high_open=True))
        set_(self, "periodicity_tol",
             v.real_scalar("periodicity_tol", self.periodicity_tol, low=0.0, low_open=True))

    def amplitude_for(self, dof: str, tip_radius: float) -> float:
        """Sine amplitude of one hub DOF, m (translations) or rad (rotations).

        Parameters
        ----------
        dof : str
            Input label: a hub DOF (``HUB_DOFS``) or a cyclic-pitch input (``pitch_1c``,
            ``pitch_1s``, rad).
        tip_radius : float
            Tip radius of the propeller, m (the default translation amplitude scales with it).

        Returns
        -------
        float
        """
        v.choice("dof", dof, PROPELLER_INPUTS)
        return resolve_amplitude(self.amplitude, dof, tip_radius)

    def settle(self, decay_rate: float | None) -> float:
        """Settle time, s, from the user value or the slowest decay rate (1/s).

        Parameters
        ----------
        decay_rate : float or None
            Slowest decay rate ``sigma = -max Re(lambda)`` of the model, 1/s (> 0). Gives
            ``ln(1 / settle_tol) / sigma``; inf (no states) gives a short fixed time, None
            (unknown) a conservative fixed time. Ignored when ``settle_time`` is set.
        """
        if self.settle_time is not None:
            return self.settle_time
        if decay_rate is None:
            return _FALLBACK_SETTLE_TIME
        if math.isinf(decay_rate):
            return _MIN_SETTLE_TIME  # no states: no transient, only the static ramp needs time
        return math.log(1.0 / self.settle_tol) / decay_rate

    def settings(self) -> dict:
        """All parameters (for provenance)."""
        return {
            "omega": self.omega,
            "amplitude": None if self.amplitude is None else (
                self.amplitude if isinstance(self.amplitude, float) else dict(self.amplitude)),
            "n_periods": self.n_periods, "settle_time": self.settle_time,
            "samples_per_period": self.samples_per_period, "rtol": self.rtol,
            "atol_factor": self.atol_factor, "integrator": self.integrator, "settle_tol": self.settle_tol,
            "periodicity_tol": self.periodicity_tol,
        }


@dataclass(frozen=True, eq=False)
class HarmonicColumns(v.FrozenPickle):
    """Harmonically identified transfer columns.

    Attributes
    ----------
    omega : ndarray, shape (n_freq,)
        rad/s.
    columns : mapping of str -> ndarray, complex, shape (n_freq, 6)
        ``H[:, :, dof]`` per perturbed DOF.
    settle_error : mapping of str -> ndarray, shape (n_freq,)
        Difference of the first-half and last-half amplitudes, worst entry, relative to the
        entry's largest magnitude over the frequencies (see ``entry_scales``), or to a
        thousandth of the column's largest same-kind entry where the entry is smaller (its content is
        the round-off of the trim-load subtraction); NaN where ``n_periods < 2``.
    settle_time : float
        Discarded transient, s.
    n_simulations : int
        CVODES runs used.
    """

    omega: np.ndarray
    columns: Mapping
    settle_error: Mapping
    settle_time: float
    n_simulations: int

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "omega", v.frozen_array(self.omega))
        set_(self, "columns", FrozenDict({d: v.frozen_array(c, complex) for d, c in self.columns.items()}))
        set_(self, "settle_error", FrozenDict({d: v.frozen_array(e) for d, e in self.settle_error.items()}))


def harmonic_response(model, op, harmonic: Harmonic, dof: str, omega: float, amplitude: float,
                      settle_time: float) -> tuple[np.ndarray, np.ndarray]:
    """Complex transfer column ``H[:, dof]`` (6,) at one frequency, and its settling spread.

    The spread (6,) is ``|H_first - H_last|`` of the projections over the first and the last
    half of the analysed periods (the two halves of the static samples for ``omega = 0``),
    in the entry units; NaN if ``n_periods < 2``.

    Parameters
    ----------
    model : PropellerModel
    op : OperatingPoint
    harmonic : Harmonic
    dof : str
    omega : float
        rad/s (>= 0; 0 is a static ramp test).
    amplitude : float
        m or rad.
    settle_time : float
        s.
    """
    atol = harmonic.atol_factor * amplitude
    label = f"harmonic run on {dof} at omega = {omega:.6g} rad/s"
    if omega == 0.0:
        # static test: the even-order terms do not average out at omega = 0, so the offset is
        # applied as +A and -A and half the difference kept
        tau = settle_time / 4.0
        ta = 2.0 * settle_time + np.arange(_STATIC_SAMPLES) * (settle_time / (4 * _STATIC_SAMPLES))
        runs = []
        for sign in (1.0, -1.0):
            motion = ShapedMotion("ramp", (tau,), sign * amplitude, dof=dof)
            runs.append(_simulate(model, op, motion, np.concatenate([[0.0], ta]), rtol=harmonic.rtol,
                                  atol=atol, label=label, method=harmonic.integrator))
        u = 0.5 * (_input_history(runs[0], dof)[1:] - _input_history(runs[1], dof)[1:])
        y = 0.5 * (runs[0].perturbation_loads[1:] - runs[1].perturbation_loads[1:])
        H = y.mean(axis=0) / u.mean()
        h = _STATIC_SAMPLES // 2
        spread = np.abs(y[:h].mean(axis=0) / u[:h].mean() - y[h:].mean(axis=0) / u[h:].mean())
        return H, spread
    period = 2.0 * math.pi / omega
    spp = harmonic.samples_per_period
    n = harmonic.n_periods * spp
    ta = settle_time + np.arange(n) * (period / spp)
    motion = ShapedMotion("sine", (omega,), amplitude, dof=dof)
    res = _simulate(model, op, motion, np.concatenate([[0.0], ta]), rtol=harmonic.rtol,
                    atol=atol, label=label, method=harmonic.integrator)
    u, y = _input_history(res, dof)[1:], res.perturbation_loads[1:]
    e = np.exp(-1j * omega * ta)

    def project(sel):
        return (y[sel] * e[sel, None]).mean(axis=0) / (u[sel] * e[sel]).mean()

    H = project(slice(None))
    if harmonic.n_periods >= 2:
        m = (harmonic.n_periods // 2) * spp
        spread = np.abs(project(slice(0, m)) - project(slice(n - m, n)))
    else:
        spread = np.full(6, np.nan)
    return H, spread


def harmonic_columns(model, op, harmonic: Harmonic, dofs, omega, *, decay_rate: float | None = None,
                     amplitude_scale: float = 1.0) -> HarmonicColumns:
    """Identify the transfer columns of ``dofs`` at the frequencies ``omega`` by sine runs.

    Parameters
    ----------
    model : PropellerModel
    op : OperatingPoint
    harmonic : Harmonic
    dofs : sequence of str
        Hub DOFs to perturb.
    omega : ndarray, shape (n_freq,)
        rad/s, >= 0.
    decay_rate : float, optional
        Slowest decay rate of the isolated propeller, 1/s (automatic settle time).
    amplitude_scale : float
        Multiplies every amplitude (0.5 for the linearity check).

    Raises
    ------
    ValueError
        If the propeller is unstable (``decay_rate <= 0``): there is no steady state.

    Warns
    -----
    IdentificationWarning
        If the response is not periodic over the analysis window (not settled).
    """
    omega = np.asarray(omega, dtype=float)
    if np.any(omega < 0):
        raise ValueError(f"omega must be >= 0 rad/s for harmonic identification, got {omega[omega < 0][0]!r}")
    if decay_rate is not None and decay_rate <= 0:
        raise ValueError(
            f"harmonic identification needs a stable propeller (slowest decay rate {decay_rate:.4g} "
            "1/s <= 0): the response to a sine has no steady state; use Pulse(exponential_window=a) "
            "with a above the largest real part of the poles"
        )
    if decay_rate is None and harmonic.settle_time is None:
        log.info("no decay rate known: settle time %.3g s", _FALLBACK_SETTLE_TIME)
    settle = harmonic.settle(decay_rate)
    R = model.propeller.tip_radius
    cols, spreads, n_sim = {}, {}, 0
    for dof in dofs:
        amp = amplitude_scale * harmonic.amplitude_for(dof, R)
        col = np.empty((omega.size, 6), dtype=complex)
        spread = np.empty((omega.size, 6))
        for k, w in enumerate(omega):
            col[k], spread[k] = harmonic_response(model, op, harmonic, dof, float(w), amp, settle)
            n_sim += 1
        cols[dof] = col
        # the spread of each entry over its scale in the band (vanishing entries: their column)
        scale = entry_scales(col[:, :, None], (dof,), floor=_NEGLIGIBLE_ENTRY)[:, 0]
        sp = np.max(spread / scale[None, :], axis=1)
        spreads[dof] = sp
        bad = sp > harmonic.periodicity_tol
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            warnings.warn(
                f"harmonic run on {dof}: the response is not periodic over the analysis window at "
                f"omega = {omega[k]:.6g} rad/s (first/last half amplitudes differ by {sp[k]:.2e} > "
                f"periodicity_tol = {harmonic.periodicity_tol:g}); the transient has not died out: "
                f"raise settle_time (now {settle:.4g} s) or n_periods",
                IdentificationWarning, stacklevel=v.user_stacklevel(),
            )
        log.info("harmonic %s: A = %.3g, %d frequencies, settle %.4g s", dof, amp, omega.size, settle)
    return HarmonicColumns(omega=omega, columns=cols, settle_error=spreads, settle_time=settle,
                           n_simulations=n_sim)

