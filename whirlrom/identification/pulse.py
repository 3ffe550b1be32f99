"""Pulse identification of hub transfer-matrix columns from nonlinear time-domain runs.

One simulation of the isolated propeller per perturbed hub DOF, started at the trim: a smooth
pulse ``X_j(t) = A g(t)`` of one hub DOF, the other five at rest. The steady (trim) loads are
subtracted and column ``j`` of the transfer matrix is the ratio of Laplace transforms

    H[:, i, j](s) = Y_i(s) / U(s),    Y_i(s) = int y_i(t) e^{-s t} dt,  U(s) = int u(t) e^{-s t} dt,

evaluated at ``s = a + i omega`` on the requested grid (``a`` the exponential window, 0 by
default). ``docs/identification.md#pulse-identification`` gives the background.

Transform
---------
The response must have decayed inside the record; then the rectangle rule on the uniform
samples, ``dt sum_n x_n e^{-s t_n}``, equals the transform of the whole response at *any*
``s`` up to aliasing from beyond the Nyquist frequency ``1 / (2 dt)`` (the pulse spectrum is
negligible there: both shapes are analytic, so their spectra decay faster than any power).
No bins and no interpolation are involved. On a uniform grid whose spacing divides the
sampling frequency (the default grid: ``N = 1100 * samples_per_period`` steps per period of
the spacing) the sum is one FFT of length ``N`` per channel (a real FFT, the record folded
modulo ``N`` when longer); on any other grid (non-uniform, any ``s``) it is a direct
DFT-matrix product ``E[n_omega, n_t] @ x[n_t, 7 n_dof]`` with ``E = dt e^{-s t_n}``, in time
blocks (a block of ``e^{-s m dt}`` built once by doubling and shifted by ``e^{-s t_block}``)
so that memory stays bounded. Both equal the sum to round-off (about 1e-14 apart); the FFT
takes about 5 ms for the flap model's records on the reference grid, the product ~50 ms.

Simulation and error budget
---------------------------
The runs use :meth:`~whirlrom.model.PropellerModel.simulate_shaped`: the propeller's ODE and
loads are compiled once per model and pulse shape (trim, operating point, amplitude and pulse
parameters are inputs of the compiled code), integrators are kept per time grid, and the trim
per operating point. The target is a worst-entry error of 1e-5 against the exact spectra
(``docs/verification.md#the-ladder``), shared out as follows, measured on the reference
propellers (rigid, rigid with mass, flap; 0 and 5 deg; 0.25 to 1.2 times the nominal speed):

- nonlinearity: the symmetric +A/-A pair, below 1e-6 (the one-sided pulse costs 7e-5 to
  1.3e-4, see *Amplitude*);
- leakage: the record's first guess keeps the predicted truncation error below
  ``leakage_tol = 1e-6`` (next section);
- integration: CVODES's Adams-Moulton method at ``rtol = 3e-8`` leaves 1e-6 to 3.5e-6; the
  propeller is not stiff at the step sizes an accurate pulse record needs, so the Adams
  method's higher order takes fewer steps than BDF: it is several times cheaper than the
  former BDF at ``rtol = 1e-9`` for the same or a smaller error.

Record length
-------------
Automatic by default (``docs/identification.md#record-length``): a first guess from the exact
linearisation's pulse response (:func:`linear_record_length`: tail below ``decay_tol`` and
cut-off transform below ``leakage_tol``), then extended in chunks from the simulated tail up to
``max_duration``; a record that has not decayed is reported (``IdentificationWarning``).

Exponential window
------------------
Multiplying both ``u`` and ``y`` by ``e^{-a t}`` before the transform is the same as
evaluating their Laplace transforms at ``s = a + i omega``; the ratio is then exactly
``H(a + i omega)`` (not a biased ``H(i omega)``). A window ``a > max Re p`` makes the windowed
response of a mildly unstable propeller decay inside the record, as long as the unwindowed
growth ``e^{max Re p T}`` stays in the linear range (``a`` of a few times ``max Re p``).

Amplitude
---------
The pulse trades nonlinearity against integration and round-off error. Measured on the
reference case (Wagner aerodynamics, relative error of each entry over its largest magnitude
in 0..90 Hz, rtol 1e-10, atol 1e-10 A):

- flap blades, pitch pulse: the force entries carry an even-order (quadratic) error of
  about 128 A (A in rad): 1.3e-3 at 1e-5 rad, 1.3e-4 at 1e-6 rad, 1.5e-5 at 1e-7 rad;
- rigid blades, lateral pulse: about 75 A (A in m, R = 1 m) at 0 deg incidence, 80 A at 5 deg;
- below about 1e-7 the loads' round-off floor (the blades' centrifugal forces, ~1e4 N each,
  cancel in the hub sum to about 1e-10 N) takes over: 2e-5 at 1e-7 m (flap, Fz/y).

The default amplitude is therefore 1e-6 rad for rotations and 1e-6 R (tip radius) for
translations. ``symmetric=True`` (the default, twice the simulations) runs +A and -A and keeps
half the difference: the even-order terms cancel, and what is left is set by the integration
and record tolerances, not by the amplitude (*Simulation and error budget*; whirlrom 0.1's
BDF at rtol 1e-9 left 9.6e-7 rigid, 3.0e-6 flap). The one-sided pulse leaves 7.3e-5 (rigid,
rigid with mass), 8.6e-5 (rigid, 5 deg), 9.9e-5 (flap, 5 deg), 1.1e-4 (flap, quasi-steady) and
1.3e-4 (flap): even-order terms matter on every reference propeller, so the pair stays the
default; ``symmetric=False`` halves the cost where a 1e-4 error is acceptable.
"""

from __future__ import annotations

import logging
import math
import numbers
import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .. import _interrupts
from .. import _validation as v
from ..io import FrozenDict
from ..labels import (  # entry_scales, vanishes_by_symmetry: re-exported
    HUB_DOFS,
    PITCH_INPUTS,
    PROPELLER_INPUTS,
    entry_scales,
    vanishes_by_symmetry,
)
from ..model.hub_motion import COS_EDGE_FRACTION, ShapedMotion, shape_expression
from ..model.propeller_model import INTEGRATION_METHODS
from ..warnings import IdentificationWarning
from .laplace import laplace_samples
from .record_length import SIGNIFICANT, TAIL_FRACTION, linear_record_length, significant_channels

__all__ = [
    "Pulse", "PulseColumns", "PulseRecord", "pulse_columns", "pulse_record", "laplace_samples",
    "check_band", "entry_scales", "vanishes_by_symmetry", "resolve_amplitude",
    "DEFAULT_ROTATION_AMPLITUDE", "DEFAULT_TRANSLATION_AMPLITUDE", "PULSE_SHAPES",
    "DEFAULT_SAMPLES_PER_PERIOD",
    "DEFAULT_BAND_HZ", "DEFAULT_N_FREQUENCIES", "band_grid", "linear_record_length",
]

log = logging.getLogger(__name__)

PULSE_SHAPES = ("gaussian", "one-minus-cosine")

DEFAULT_SAMPLES_PER_PERIOD = {"gaussian": 8.0, "one-minus-cosine": 20.0}
"""Default output samples per period at ``f_max`` per unwindowed pulse shape (windowed: 20);
``docs/identification.md#pulse-identification`` gives the aliasing argument and the measurements."""

DEFAULT_ROTATION_AMPLITUDE = 1e-6
"""Default pulse amplitude of hub rotations (phi, theta, psi) and of the cyclic pitch
(pitch_1c, pitch_1s), rad (see the module notes)."""

DEFAULT_TRANSLATION_AMPLITUDE = 1e-6
"""Default pulse amplitude of hub translations (x, y, z) in units of the tip radius R."""

DEFAULT_BAND_HZ = 90.0
"""Default upper end of the identification band, Hz (``Pulse.f_max_hz``)."""

DEFAULT_N_FREQUENCIES = 1101
"""Samples of the default spectrum grid over the band: 1100 intervals (0.082 Hz at 90 Hz)."""

_TRANSLATIONS = ("x", "y", "z")
# The pulse starts from rest: its value at t = 0 is 1e-12 of the peak, far below every
# error source, so the simulated input equals the transformed one.
_START_LEVEL = 1e-12
# 1-cos pulse: erf edges of width sigma = T_p / 20 keep the motion analytic (the model needs
# a smooth X(t)); at 19 f_max (the first alias for 20 samples per period) they suppress the
# spectrum by exp(-2 pi^2 (19/20)^2) ~ 1e-8.
_COS_EDGE_FRACTION = COS_EDGE_FRACTION
_COS_EDGE_SIGMAS = 8.0  # erfc(8 / sqrt 2) / 2 ~ 6e-16
_SIGNIFICANT = SIGNIFICANT
_TAIL_FRACTION = TAIL_FRACTION
_MIN_TAIL_SAMPLES = 8
_FALLBACK_DECAY_TIME = 0.5  # s, first record beyond the pulse when no decay rate is known
_MAX_EXTENSIONS = 12
_U_ZERO = 1e-12  # |U| below this fraction of its peak: the ratio Y/U is undefined


# ----------------------------------------------------------------------------------------
# amplitudes
# ----------------------------------------------------------------------------------------
def _normalize_amplitude(value):
    """None, a positive float, or a tuple of (dof, amplitude) pairs in HUB_DOFS order."""
    if value is None:
        return None
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return v.real_scalar("amplitude", value, low=0.0, low_open=True)
    if isinstance(value, Mapping):
        items = list(value.items())
    elif isinstance(value, tuple | list) and all(isinstance(p, tuple | list) and len(p) == 2 for p in value):
        items = [tuple(p) for p in value]
    else:
        raise TypeError(
            "amplitude must be None (defaults), a positive number (m or rad, every DOF) or a "
            f"mapping {{dof: amplitude}} with dofs from {PROPELLER_INPUTS}; got {value!r}"
        )
    out = {}
    for dof, amp in items:
        if dof not in PROPELLER_INPUTS:
            raise ValueError(f"amplitude: unknown DOF {dof!r}; valid DOFs are {PROPELLER_INPUTS}")
        out[dof] = v.real_scalar(f"amplitude[{dof!r}]", amp, low=0.0, low_open=True)
    return tuple((d, out[d]) for d in PROPELLER_INPUTS if d in out)


def resolve_amplitude(spec, dof: str, tip_radius: float) -> float:
    """Excitation amplitude of ``dof`` (m or rad) from an amplitude specification.

    Parameters
    ----------
    spec : None, float or tuple of (dof, float)
        Normalised amplitude field of :class:`Pulse` or :class:`~whirlrom.identification.harmonic.Harmonic`.
    dof : str
        Input label: a hub DOF or a cyclic-pitch input (``pitch_1c``, ``pitch_1s``: rad, with
        the rotations' default).
    tip_radius : float
        Tip radius R of the propeller, m (scales the default translation amplitude).
    """
    if isinstance(spec, float):
        return spec
    if isinstance(spec, tuple):
        d = dict(spec)
        if dof in d:
            return d[dof]
    if dof in _TRANSLATIONS:
        return DEFAULT_TRANSLATION_AMPLITUDE * tip_radius
    return DEFAULT_ROTATION_AMPLITUDE


# ----------------------------------------------------------------------------------------
# the excitation
# ----------------------------------------------------------------------------------------
def band_grid(f_max_hz: float, n_frequencies: int = DEFAULT_N_FREQUENCIES) -> np.ndarray:
    """Uniform angular-frequency grid over the band ``0 .. f_max_hz``.

    Parameters
    ----------
    f_max_hz : float
        Upper end of the band, Hz (> 0).
    n_frequencies : int
        Number of samples, end points included (>= 2; default 1101).

    Returns
    -------
    ndarray, shape (n_frequencies,)
        ``omega`` in rad/s, from 0 to ``2 pi f_max_hz``.
    """
    f_max_hz = v.real_scalar("f_max_hz", f_max_hz, low=0.0, low_open=True)
    n_frequencies = v.integer("n_frequencies", n_frequencies, low=2)
    return np.linspace(0.0, 2.0 * math.pi * f_max_hz, n_frequencies)


@dataclass(frozen=True)
class Pulse:
    """Pulse excitation for transfer-matrix identification (one run per perturbed hub DOF).

    Parameters
    ----------
    f_max_hz : float
        Upper end of the band the pulse must cover, Hz (> 0).
    shape : {'gaussian', 'one-minus-cosine'}
        ``'gaussian'``: ``g(t) = exp(-(t - t0)^2 / (2 tau^2))`` with
        ``tau = sqrt(ln(1/r) / (2 pi^2)) / f_max`` so that ``|U(f_max)| = r |U(0)|``
        (``r = band_ratio``; ``tau ~ 0.483 / f_max`` for r = 0.01) and ``t0 ~ 7.4 tau``.
        ``'one-minus-cosine'``: ``(1 - cos(2 pi t / T_p)) / 2`` over ``T_p = 1 / f_max``
        (-6 dB at f_max, first null at 2 f_max), with erf-smoothed ends of width ``T_p / 20``
        (an exactly compact pulse is not analytic, and the model needs a smooth ``X(t)``).
    amplitude : float or mapping, optional
        Pulse peak per DOF: a number (m for translations, rad for rotations, every DOF) or
        ``{dof: amplitude}``. Default: ``DEFAULT_ROTATION_AMPLITUDE`` (1e-6 rad) and
        ``DEFAULT_TRANSLATION_AMPLITUDE * R`` (1e-6 R m); see the module notes.
    width : float, optional
        Pulse width, s: Gaussian ``tau`` or 1-cos ``T_p``. Default from ``f_max_hz``.
    duration : float, optional
        Record length, s. Default (``None``): automatic, long enough for the windowed
        response to decay to ``decay_tol`` of its peak (first guess from the slowest decay
        rate, then extended in chunks from the simulated tail, up to ``max_duration``).
        A given duration is used as is and checked.
    exponential_window : float
        ``a`` >= 0, 1/s: the spectra are ``H(a + i omega)`` (window ``e^{-a t}`` on input and
        output). Use ``a > max Re p`` for an unstable propeller.
    symmetric : bool
        Run +A and -A and keep half the difference (default True): the even-order
        nonlinearity cancels, which lowers the identification error from ~1e-4..1e-3 to
        ~1e-6..1e-5 on the reference case for twice the simulations.
    samples_per_period : float, optional
        Output samples per period at ``f_max`` (> 2); sets the time step
        ``dt = 1 / (samples_per_period f_max)`` unless ``time_step`` is given. Default
        (``None``): 8 for the Gaussian (its spectrum beyond the Nyquist frequency ``4 f_max``
        is below ``r^16`` of its peak) and 20 for the one-minus-cosine (``f^-3`` only) and for
        windowed pulses (``DEFAULT_SAMPLES_PER_PERIOD``).
    time_step : float, optional
        Output time step, s; must give a Nyquist frequency above ``f_max_hz``.
    rtol : float
        CVODES relative tolerance (default 3e-8 with the Adams method; see the module notes
        on the error budget).
    atol_factor : float
        CVODES absolute tolerance per unit amplitude: ``atol = atol_factor * A`` (the
        integration runs on the deviation from the trim, whose size scales with A).
    integrator : {'adams', 'bdf'}
        CVODES method (:meth:`whirlrom.model.PropellerModel.simulate_shaped`): Adams-Moulton
        (default; the propeller is not stiff at the output step of a pulse record, and the
        higher order takes fewer steps at a tight tolerance) or BDF (the default before
        whirlrom 0.2, with ``rtol=1e-9``).
    decay_tol : float
        Tail level below which the response counts as decayed: max over the last 10 % of the
        record over the peak, per load channel that responds at linear order (see
        ``vanishes_by_symmetry``), after the window. Default 1e-5; the leakage error of an
        entry is of that order or below (a tighter level meets the round-off floor of the
        small-amplitude response and only lengthens the record).
    leakage_tol : float
        Budget of the leakage error of the automatic record: its first guess is long enough
        that the part of every entry's transform cut off at its end, as the linearised model
        predicts it, stays below this (relative to the entry's scale; see
        :func:`linear_record_length`). Default 1e-6, a tenth of the spectra's 1e-5 error
        target.
    max_duration : float
        Upper bound of the automatic record length, s.
    band_ratio : float
        Gaussian only: ``|U(f_max)| / |U(0)|`` (0 < r < 1, default 0.01).
    min_input_ratio : float
        Warn when ``|U(s)|`` on the requested grid falls below this fraction of its peak
        (the identified entries there amplify every error by the inverse ratio).
    """

    f_max_hz: float = DEFAULT_BAND_HZ
    shape: str = "gaussian"
    amplitude: float | tuple[tuple[str, float], ...] | None = None
    width: float | None = None
    duration: float | None = None
    exponential_window: float = 0.0
    symmetric: bool = True
    samples_per_period: float | None = None
    time_step: float | None = None
    rtol: float = 3e-8
    atol_factor: float = 1e-10
    integrator: str = "adams"
    decay_tol: float = 1e-5
    leakage_tol: float = 1e-6
    max_duration: float = 30.0
    band_ratio: float = 0.01
    min_input_ratio: float = 1e-3

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "f_max_hz", v.real_scalar("f_max_hz", self.f_max_hz, low=0.0, low_open=True))
        set_(self, "shape", v.choice("shape", self.shape, PULSE_SHAPES))
        set_(self, "amplitude", _normalize_amplitude(self.amplitude))
        if self.width is not None:
            set_(self, "width", v.real_scalar("width", self.width, low=0.0, low_open=True))
        if self.duration is not None:
            set_(self, "duration", v.real_scalar("duration", self.duration, low=0.0, low_open=True))
        set_(self, "exponential_window",
             v.real_scalar("exponential_window", self.exponential_window, low=0.0))
        if not isinstance(self.symmetric, bool | np.bool_):
            raise TypeError(f"symmetric must be a bool, got {self.symmetric!r}")
        set_(self, "symmetric", bool(self.symmetric))
        if self.samples_per_period is None:
            # window_error's bounds are calibrated at 20 samples (docs/identification.md)
            spp = 20.0 if self.exponential_window > 0 else DEFAULT_SAMPLES_PER_PERIOD[self.shape]
            set_(self, "samples_per_period", spp)
        set_(self, "samples_per_period",
             v.real_scalar("samples_per_period", self.samples_per_period, low=0.0, low_open=True))
        if self.time_step is not None:
            set_(self, "time_step", v.real_scalar("time_step", self.time_step, low=0.0, low_open=True))
        set_(self, "rtol", v.real_scalar("rtol", self.rtol, low=0.0, low_open=True, high=1e-3))
        set_(self, "atol_factor", v.real_scalar("atol_factor", self.atol_factor, low=0.0, low_open=True))
        set_(self, "integrator", v.choice("integrator", self.integrator, INTEGRATION_METHODS))
        set_(self, "decay_tol", v.real_scalar("decay_tol", self.decay_tol, low=0.0, low_open=True, high=1.0))
        set_(self, "leakage_tol",
             v.real_scalar("leakage_tol", self.leakage_tol, low=0.0, low_open=True, high=1.0))
        set_(self, "max_duration", v.real_scalar("max_duration", self.max_duration, low=0.0, low_open=True))
        set_(self, "band_ratio",
             v.real_scalar("band_ratio", self.band_ratio, low=0.0, high=1.0, low_open=True, high_open=True))
        set_(self, "min_input_ratio",
             v.real_scalar("min_input_ratio", self.min_input_ratio, low=0.0, high=1.0, high_open=True))
        nyquist = 0.5 / self.step
        if self.f_max_hz >= nyquist:
            given = (f"time_step = {self.time_step!r} s" if self.time_step is not None
                     else f"samples_per_period = {self.samples_per_period!r}")
            raise ValueError(
                f"f_max_hz = {self.f_max_hz!r} Hz is at or beyond the Nyquist frequency "
                f"{nyquist:.6g} Hz of the output step ({given}); use samples_per_period >= 10 "
                "(default 20) or a time_step below 1 / (10 f_max)"
            )
        if self.duration is not None and self.duration <= self.pulse_end:
            raise ValueError(
                f"duration = {self.duration!r} s must exceed the pulse itself, which ends at "
                f"{self.pulse_end:.6g} s (give a longer record, or None for automatic)"
            )
        if self.duration is None and self.max_duration < self.min_record + self.step:
            raise ValueError(
                f"max_duration = {self.max_duration!r} s is shorter than the shortest automatic record "
                f"of this pulse, {self.min_record + self.step:.6g} s (the pulse ends at "
                f"{self.pulse_end:.6g} s; the last {2 * _TAIL_FRACTION:.0%} of the record are the decay "
                "check): raise max_duration, or shorten the pulse (a higher f_max_hz or a smaller width)"
            )

    # ---- derived quantities ------------------------------------------------------------
    def default_omega(self) -> np.ndarray:
        """The spectrum grid this pulse is made for: :func:`band_grid` of ``f_max_hz``, rad/s.

        Returns
        -------
        ndarray, shape (DEFAULT_N_FREQUENCIES,)
        """
        return band_grid(self.f_max_hz)

    @property
    def step(self) -> float:
        """Output time step ``dt``, s."""
        if self.time_step is not None:
            return self.time_step
        return 1.0 / (self.samples_per_period * self.f_max_hz)

    @property
    def pulse_width(self) -> float:
        """Gaussian ``tau`` or 1-cos ``T_p``, s."""
        if self.width is not None:
            return self.width
        if self.shape == "gaussian":
            return math.sqrt(math.log(1.0 / self.band_ratio) / (2.0 * math.pi**2)) / self.f_max_hz
        return 1.0 / self.f_max_hz

    @property
    def pulse_start(self) -> float:
        """Time of the pulse centre (Gaussian) or of the start of the 1-cos, s."""
        w = self.pulse_width
        if self.shape == "gaussian":
            return w * math.sqrt(2.0 * math.log(1.0 / _START_LEVEL))
        return _COS_EDGE_SIGMAS * _COS_EDGE_FRACTION * w

    @property
    def pulse_end(self) -> float:
        """Time after which the pulse is below 1e-12 of its peak, s."""
        w = self.pulse_width
        if self.shape == "gaussian":
            return 2.0 * self.pulse_start
        return self.pulse_start + w + _COS_EDGE_SIGMAS * _COS_EDGE_FRACTION * w

    @property
    def min_record(self) -> float:
        """Shortest automatic record, s: the pulse plus two tail windows (the last 20 % of the
        record), ``pulse_end / 0.8``."""
        return self.pulse_end / (1.0 - 2.0 * _TAIL_FRACTION)

    def shape_function(self, t):
        """Unit-peak pulse shape ``g(t)`` as a CasADi expression.

        Parameters
        ----------
        t : casadi.SX, casadi.MX or float
            Time, s.

        Returns
        -------
        casadi expression (or float for a float ``t``)
        """
        return shape_expression(self.shape, t, self.shape_parameters)

    @property
    def shape_parameters(self) -> tuple[float, float]:
        """Parameters of :func:`whirlrom.model.hub_motion.shape_expression`: ``(centre, width)``
        of the Gaussian or ``(start, width)`` of the 1-cos pulse, s."""
        return (self.pulse_start, self.pulse_width)

    def amplitude_for(self, dof: str, tip_radius: float) -> float:
        """Pulse amplitude of one hub DOF, m (translations) or rad (rotations).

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

    def settings(self) -> dict:
        """All parameters and the derived time step, width and pulse end (for provenance)."""
        return {
            "f_max_hz": self.f_max_hz, "shape": self.shape,
            "amplitude": None if self.amplitude is None else (
                self.amplitude if isinstance(self.amplitude, float) else dict(self.amplitude)),
            "width": self.width, "duration": self.duration,
            "exponential_window": self.exponential_window, "symmetric": self.symmetric,
            "samples_per_period": self.samples_per_period, "time_step": self.time_step,
            "rtol": self.rtol, "atol_factor": self.atol_factor, "integrator": self.integrator,
            "decay_tol": self.decay_tol, "leakage_tol": self.leakage_tol,
            "max_duration": self.max_duration, "band_ratio": self.band_ratio,
            "min_input_ratio": self.min_input_ratio,
            "derived": {"dt": self.step, "pulse_width": self.pulse_width,
                        "pulse_start": self.pulse_start, "pulse_end": self.pulse_end},
        }


# ----------------------------------------------------------------------------------------
# simulation helpers (shared with the harmonic method)
# ----------------------------------------------------------------------------------------
def _input_history(res, dof: str) -> np.ndarray:
    """The simulated history of the excited input ``dof`` (m or rad), shape (n_t,)."""
    if dof in PITCH_INPUTS:
        return res.pitch[:, PITCH_INPUTS.index(dof)]
    return res.hub_motion[:, HUB_DOFS.index(dof)]


def _simulate(model, op, motion, t, *, rtol, atol, x0=None, label="", method="bdf"):
    """:func:`_run_simulation`; an interrupt stays a KeyboardInterrupt (CasADi reports a SIGINT
    inside CVODES as a failed integration, see :mod:`whirlrom._interrupts`)."""
    with _interrupts.recording():
        try:
            res = _run_simulation(model, op, motion, t, rtol=rtol, atol=atol, x0=x0, label=label,
                                  method=method)
        except Exception:
            _interrupts.raise_if_interrupted()
            raise
        _interrupts.raise_if_interrupted()
    return res


def _run_simulation(model, op, motion, t, *, rtol, atol, x0=None, label="", method="bdf"):
    """``model.simulate`` (``simulate_shaped`` for a :class:`ShapedMotion`, when the model has
    it: compiled code, cached integrators) with failures turned into errors that name the run."""
    span = float(t[-1] - t[0])
    max_steps = int(max(100_000, 200 * t.size, 20_000 * span))
    shaped = isinstance(motion, ShapedMotion)
    try:
        if shaped and hasattr(model, "simulate_shaped"):
            res = model.simulate_shaped(op, motion, t, x0=x0, rtol=rtol, atol=atol, max_num_steps=max_steps,
                                        method=method, states="last")
        else:
            # a model of its own without compiled simulations: the motion as CasADi callables
            extra = {"pitch": motion.pitch} if shaped and motion.moves_pitch else {}
            res = model.simulate(op, motion, t, x0=x0, rtol=rtol, atol=atol, max_num_steps=max_steps, **extra)
    except FloatingPointError as exc:
        raise FloatingPointError(
            f"{label}: the simulation produced non-finite hub loads ({exc}); reduce the "
            "excitation amplitude or check the propeller parameters"
        ) from exc
    except RuntimeError as exc:
        msg = str(exc)
        if "RHSFUNC" in msg:
            raise FloatingPointError(
                f"{label}: the right-hand side of the propeller ODE became non-finite during the "
                "integration; reduce the excitation amplitude or check the propeller parameters"
            ) from exc
        if "CV" in msg or "cvodes" in msg.lower():
            raise RuntimeError(
                f"{label}: the CVODES integration failed ({msg.splitlines()[-1][:200]}); loosen "
                "rtol, shorten the record, or check that the propeller is stable"
            ) from exc
        raise
    if not (np.all(np.isfinite(res.hub_loads)) and np.all(np.isfinite(res.states))):
        raise FloatingPointError(
            f"{label}: the simulation produced non-finite states or hub loads; reduce the "
            "excitation amplitude or check the propeller parameters"
        )
    return res


def _tail_levels(t, y, a, dof):
    """(tail, previous) levels: max |e^{-a t} y| over the last and the last-but-one tail
    window over the peak, worst significant channel; and the window length (s)."""
    w = np.exp(-a * t) if a > 0 else np.ones_like(t)
    yw = np.abs(y) * w[:, None]
    peaks = yw.max(axis=0)
    sig = significant_channels(peaks, dof)
    n = t.size
    nt = max(_MIN_TAIL_SAMPLES, int(_TAIL_FRACTION * n))
    if not sig.any() or 2 * nt > n:
        return 1.0, 1.0, 0.0
    last = yw[-nt:, sig].max(axis=0) / peaks[sig]
    prev = yw[-2 * nt:-nt, sig].max(axis=0) / peaks[sig]
    return float(last.max()), float(prev.max()), float(t[-1] - t[-nt])


# ----------------------------------------------------------------------------------------
# one pulse record
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class PulseRecord(v.FrozenPickle):
    """Time histories of one perturbed DOF (after the +A/-A combination if symmetric).

    Attributes
    ----------
    dof : str
        The perturbed input (a hub DOF or a cyclic-pitch input).
    amplitude : float
        Pulse peak, m or rad.
    t : ndarray, shape (n_t,)
        Uniform time grid from 0, s.
    u : ndarray, shape (n_t,)
        Hub motion of the perturbed DOF as simulated, m or rad.
    y : ndarray, shape (n_t, 6)
        Perturbation hub loads (steady loads subtracted), N and N m.
    tail : float
        Tail level of the windowed loads (see ``Pulse.decay_tol``).
    n_simulations : int
        CVODES runs used (chunks and the -A run).
    """

    dof: str
    amplitude: float
    t: np.ndarray
    u: np.ndarray
    y: np.ndarray
    tail: float
    n_simulations: int

    def __post_init__(self):
        for name in ("t", "u", "y"):
            object.__setattr__(self, name, v.frozen_array(getattr(self, name)))

    @property
    def duration(self) -> float:
        return float(self.t[-1])


def pulse_record(model, op, pulse: Pulse, dof: str, amplitude: float, *,
                 duration: float | None = None, decay_rate: float | None = None,
                 duration_guess: float | None = None) -> PulseRecord:
    """Simulate the pulse response of one hub DOF about the trim.

    Parameters
    ----------
    model : PropellerModel
    op : OperatingPoint
    pulse : Pulse
    dof : str
        Perturbed input: a hub DOF or a cyclic-pitch input.
    amplitude : float
        Pulse peak, m or rad.
    duration : float, optional
        Fixed record length, s (overrides ``pulse.duration``; used to repeat a run on the
        same grid, e.g. for the linearity check).
    decay_rate : float, optional
        Slowest decay rate of the windowed response, 1/s (first guess of the automatic
        record length when no ``duration_guess`` is given; the simulated tail decides).
    duration_guess : float, optional
        First guess of the automatic record length, s (e.g. :func:`linear_record_length`);
        the simulated tail decides.

    Returns
    -------
    PulseRecord
    """
    dt = pulse.step
    a = pulse.exponential_window
    fixed = duration if duration is not None else pulse.duration
    # the two tail windows (last 20 % of the record) must lie beyond the pulse
    t_min = pulse.pulse_end / (1.0 - 2.0 * _TAIL_FRACTION)
    if fixed is not None:
        T = fixed
    elif duration_guess is not None:
        T = duration_guess
    elif decay_rate is not None and math.isinf(decay_rate):
        T = t_min  # no states (quasi-steady rigid blades): the loads follow the motion instantly
    elif decay_rate is not None and decay_rate > 0:
        T = pulse.pulse_end + 1.1 * math.log(1.0 / pulse.decay_tol) / decay_rate
    else:
        T = pulse.pulse_end + _FALLBACK_DECAY_TIME
    if fixed is None:
        T = min(max(T, t_min), pulse.max_duration)
    n = int(math.ceil(T / dt - 1e-9)) + 1
    if fixed is None:
        n = min(n, int(math.floor(pulse.max_duration / dt + 1e-9)) + 1)  # never beyond max_duration
    atol = pulse.atol_factor * amplitude
    label = f"pulse on {dof} (amplitude {amplitude:.3g})"

    def run(sign, t, x0=None):
        motion = ShapedMotion(pulse.shape, pulse.shape_parameters, sign * amplitude, dof=dof)
        return _simulate(model, op, motion, t, rtol=pulse.rtol, atol=atol, x0=x0, label=label,
                         method=pulse.integrator)

    t = np.arange(n) * dt
    res = run(1.0, t)
    u, y, x_last = _input_history(res, dof).copy(), res.perturbation_loads.copy(), res.states[-1]
    n_sim = 1
    tail, prev, win = _tail_levels(t, y, a, dof)
    # Extension in chunks (automatic record only), continuing the integration from the last
    # state. A known growing response (decay_rate <= 0) is not chased.
    extend = fixed is None and not (decay_rate is not None and decay_rate <= 0)
    ext = stalls = 0
    while (extend and tail > pulse.decay_tol and t[-1] < pulse.max_duration * (1 - 1e-12)
           and ext < _MAX_EXTENSIONS):
        # decay rate measured on the record itself, between the last two tail windows
        rate = math.log(prev / tail) / win if (win > 0 and prev > tail > 0) else 0.0
        if rate > 0.0:
            dT = max(1.2 * math.log(tail / pulse.decay_tol) / rate, 0.1 * t[-1])
        else:
            # no decay visible (beating, a zero crossing, growth or the noise floor): double
            # the record once more, then give up (the caller warns about leakage)
            stalls += 1
            if stalls > 1:
                log.info("%s: tail %.3g is not decaying; record not extended further", label, tail)
                break
            dT = t[-1]
        dT = min(dT, pulse.max_duration - t[-1])
        m = min(max(int(math.ceil(dT / dt - 1e-9)), 1),
                int(math.floor((pulse.max_duration - t[-1]) / dt + 1e-9)))
        if m < 1:
            break  # max_duration reached (to within one step)
        n0 = t.size - 1
        t_new = (n0 + np.arange(m + 1)) * dt
        res = run(1.0, t_new, x0=x_last)
        n_sim += 1
        ext += 1
        t = np.concatenate([t, t_new[1:]])
        u = np.concatenate([u, _input_history(res, dof)[1:]])
        y = np.concatenate([y, res.perturbation_loads[1:]])
        x_last = res.states[-1]
        tail, prev, win = _tail_levels(t, y, a, dof)
        log.debug("%s: extended to %.4g s, tail %.3g", label, t[-1], tail)
    if pulse.symmetric:
        res_m = run(-1.0, t)
        n_sim += 1
        u = 0.5 * (u - _input_history(res_m, dof))
        y = 0.5 * (y - res_m.perturbation_loads)
        tail, prev, win = _tail_levels(t, y, a, dof)
    return PulseRecord(dof=dof, amplitude=amplitude, t=t, u=u, y=y, tail=tail, n_simulations=n_sim)


# ----------------------------------------------------------------------------------------
# columns of H
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class PulseColumns(v.FrozenPickle):
    """Identified transfer columns of the perturbed DOFs.

    Attributes
    ----------
    omega : ndarray, shape (n_freq,)
        rad/s.
    s : ndarray, complex, shape (n_freq,)
        Laplace samples ``a + i omega``, 1/s.
    columns : mapping of str -> ndarray, complex, shape (n_freq, 6)
        ``H[:, :, dof]`` per perturbed DOF (rows ``Fx..Mz``).
    records : mapping of str -> PulseRecord
        The time histories behind each column.
    input_ratio : mapping of str -> float
        Smallest ``|U(s)| / max |U|`` over the grid per DOF.
    """

    omega: np.ndarray
    s: np.ndarray
    columns: Mapping
    records: Mapping
    input_ratio: Mapping

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "omega", v.frozen_array(self.omega))
        set_(self, "s", v.frozen_array(self.s, complex))
        set_(self, "columns", FrozenDict({d: v.frozen_array(c, complex) for d, c in self.columns.items()}))
        set_(self, "records", FrozenDict(self.records))
        set_(self, "input_ratio", FrozenDict({d: float(r) for d, r in self.input_ratio.items()}))


def check_band(pulse: Pulse, omega: np.ndarray) -> float:
    """Check that the pulse spectrum covers the grid; return min ``|U(s)| / max |U|``.

    Parameters
    ----------
    pulse : Pulse
        The excitation (its shape, width, time step and window).
    omega : ndarray, shape (n_freq,)
        Angular frequencies of the grid, rad/s.

    Returns
    -------
    float
        Smallest ratio of the pulse spectrum on the grid to its peak.

    Raises
    ------
    ValueError
        If a frequency lies beyond the Nyquist frequency of the output step, or where the
        pulse spectrum vanishes (``|U| < 1e-12`` of its peak: ``Y / U`` undefined).

    Warns
    -----
    IdentificationWarning
        Where ``|U|`` is below ``pulse.min_input_ratio`` of its peak.
    """
    dt = pulse.step
    w_nyq = math.pi / dt
    beyond = np.abs(omega) > w_nyq
    if beyond.any():
        bad = float(omega[beyond][0])
        raise ValueError(
            f"omega = {bad!r} rad/s ({bad / (2 * math.pi):.6g} Hz) lies beyond the Nyquist "
            f"frequency {w_nyq / (2 * math.pi):.6g} Hz of the pulse output step {dt:.4g} s; "
            "raise f_max_hz or samples_per_period (or lower time_step)"
        )
    a = pulse.exponential_window
    g = _pulse_samples(pulse)
    U = np.abs(laplace_samples(g, dt, a + 1j * omega))
    U0 = abs(laplace_samples(g, dt, np.array([a]))[0])
    if a > 0:
        from .window import check_window  # what the record supports (its own module)

        check_window(pulse, omega, samples=g)
    ratio = U / max(U.max(), U0)
    k = int(np.argmin(ratio))
    if ratio[k] < _U_ZERO:
        raise ValueError(
            f"omega = {float(omega[k])!r} rad/s ({omega[k] / (2 * math.pi):.6g} Hz): the {pulse.shape} "
            f"pulse spectrum vanishes there (|U| = {ratio[k]:.2e} of its peak), so H = Y / U is "
            f"undefined; the pulse covers up to about f_max_hz = {pulse.f_max_hz:g} Hz: raise it"
        )
    low = ratio < pulse.min_input_ratio
    if low.any():
        first = float(omega[low][0])
        warnings.warn(
            f"the pulse spectrum is weak on part of the grid: from omega = {first:.6g} rad/s "
            f"({first / (2 * math.pi):.4g} Hz) |U| falls to {ratio[low].min():.2e} of its peak "
            f"(below min_input_ratio = {pulse.min_input_ratio:g}); errors there are amplified by "
            f"the inverse ratio. Raise f_max_hz (now {pulse.f_max_hz:g} Hz) to cover the grid",
            IdentificationWarning, stacklevel=v.user_stacklevel(),
        )
    return float(ratio.min())


def _pulse_samples(pulse: Pulse) -> np.ndarray:
    """Unit-peak pulse ``g(t_n)`` on the output grid up to the pulse end."""
    dt = pulse.step
    t = np.arange(int(math.ceil(pulse.pulse_end / dt)) + 1) * dt
    ts = ca.SX.sym("t")
    return np.asarray(ca.Function("g", [ts], [pulse.shape_function(ts)]).map(t.size)(t[None, :])).ravel()


def pulse_columns(model, op, pulse: Pulse, dofs, omega, *, decay_rate: float | None = None,
                  amplitude_scale: float = 1.0, durations: Mapping[str, float] | None = None,
                  linear_model=None) -> PulseColumns:
    """Pulse-identify the transfer columns of ``dofs`` on the grid ``omega``.

    Parameters
    ----------
    model : PropellerModel
    op : OperatingPoint
    pulse : Pulse
    dofs : sequence of str
        Inputs to perturb (hub DOFs or cyclic-pitch inputs), one simulation (two if
        symmetric) each.
    omega : ndarray, shape (n_freq,)
        Angular frequencies, rad/s.
    decay_rate : float, optional
        Slowest decay rate of the windowed response (1/s), first guess of the record length.
    amplitude_scale : float
        Multiplies every amplitude (0.5 for the linearity check).
    durations : mapping, optional
        Fixed record length per DOF, s (repeat runs on the same grid).
    linear_model : HubStateSpace, optional
        Linearisation of the propeller at ``op``: the first guess of each automatic record
        length is its predicted response's decay (:func:`linear_record_length`); never used
        for the spectra.

    Returns
    -------
    PulseColumns

    Warns
    -----
    IdentificationWarning
        Weak pulse spectrum on the grid; response not decayed at the end of the record.
    """
    omega = np.asarray(omega, dtype=float)
    ratio = check_band(pulse, omega)
    s = pulse.exponential_window + 1j * omega
    R = model.propeller.tip_radius
    recs = {}
    for dof in dofs:
        amp = amplitude_scale * pulse.amplitude_for(dof, R)
        T = None if durations is None else durations[dof]
        guess = None
        if T is None and pulse.duration is None and linear_model is not None:
            guess = linear_record_length(linear_model, pulse, dof, omega)
        rec = pulse_record(model, op, pulse, dof, amp, duration=T, decay_rate=decay_rate,
                           duration_guess=guess)
        if rec.tail > pulse.decay_tol:
            _warn_leakage(pulse, rec, decay_rate)
        recs[dof] = rec
        log.info("pulse %s: A = %.3g, record %.4g s (%d samples, %d runs), tail %.2e",
                 dof, amp, rec.duration, rec.t.size, rec.n_simulations, rec.tail)
    # one transform for all records; zero-padding a record beyond its end does not change it
    n_t = max(r.t.size for r in recs.values())
    X = np.zeros((n_t, 7 * len(recs)))
    for k, rec in enumerate(recs.values()):
        X[: rec.t.size, 7 * k] = rec.u
        X[: rec.t.size, 7 * k + 1: 7 * k + 7] = rec.y
    L = laplace_samples(X, pulse.step, s)
    cols, ratios = {}, {}
    for k, dof in enumerate(recs):
        cols[dof] = L[:, 7 * k + 1: 7 * k + 7] / L[:, 7 * k, None]
        ratios[dof] = ratio
    return PulseColumns(omega=omega, s=s, columns=cols, records=recs, input_ratio=ratios)


def _warn_leakage(pulse: Pulse, rec: PulseRecord, decay_rate):
    a = pulse.exponential_window
    if pulse.duration is not None:
        advice = "give a longer duration (or duration=None for the automatic record length)"
    elif rec.duration >= pulse.max_duration - pulse.step * (1 + 1e-9):
        advice = f"raise max_duration (now {pulse.max_duration:g} s)"
    else:
        advice = "the response is not decaying"
    if decay_rate is not None and decay_rate <= 0:
        advice += (f"; the propeller is unstable: use exponential_window > max Re p "
                   f"(now {a:g} 1/s, needs > {a - decay_rate:.4g} 1/s, a few times more is safer)")
    else:
        advice += "; or use exponential_window > 0 to shorten the decay (spectra then at a + i omega)"
    warnings.warn(
        f"pulse on {rec.dof}: the response has not decayed by the end of the {rec.duration:.4g} s "
        f"record (tail level {rec.tail:.2e} of the peak > decay_tol = {pulse.decay_tol:g}); the "
        f"spectra carry leakage errors of about that size: {advice}",
        IdentificationWarning, stacklevel=v.user_stacklevel(),
    )
