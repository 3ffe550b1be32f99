"""Transfer-matrix identification of the isolated propeller from time-domain runs.

:func:`identify` perturbs hub DOFs of the nonlinear propeller model about its trim
(:class:`~whirlrom.identification.pulse.Pulse`: one pulse per DOF, or
:class:`~whirlrom.identification.harmonic.Harmonic`: one sine per DOF and frequency) and
returns the sampled hub transfer matrix as a :class:`~whirlrom.transfer_matrix.TransferMatrix`
(the identification step of the transfer-matrix method, ``docs/identification.md``).

Axial symmetry
--------------
An isotropic rotor (N >= 3 identical blades) in axisymmetric inflow commutes with a rotation
of the hub frame about the spin axis. With the +90 deg rotation ``R`` of
:data:`whirlrom.labels.ROTATION_90` (``y -> z``, ``z -> -y``, ``theta -> psi``,
``psi -> -theta``; the loads likewise) ``R_F H = H R_X``, so

    H[:, :, z] = R_F H[:, :, y],      H[:, :, psi] = R_F H[:, :, theta]

(for instance ``Fz/z = Fy/y`` and ``Fy/z = -Fz/y``): perturbing ``y`` and ``theta`` gives the
whole in-plane block. The cyclic-pitch inputs rotate like ``(y, z)`` (``pitch_1c -> pitch_1s``,
``pitch_1s -> -pitch_1c``, ``docs/cyclic_pitch.md``), so
``H[:, :, pitch_1s] = R_F H[:, :, pitch_1c]``. With fewer than 3 blades the multi-blade system
is periodic and a time-invariant ``H`` does not exist; :func:`identify` refuses such rotors.

What the linearisation is used for
----------------------------------
The exact linearisation (``model.linearize``) is *never* used for the spectra. Its poles are
used only for (a) the stability check (with advice on the exponential window) and (b) the
first guess of the pulse record length or the harmonic settle time; the pulse record is
then extended from the simulated tail until it has decayed.
"""

from __future__ import annotations

import logging
import math
import time
import warnings

import numpy as np

from .. import _validation as v
from .._threads import blas_confined
from ..labels import (
    HUB_DOFS,
    HUB_LOADS,
    IN_PLANE_DOFS,
    PITCH_INPUTS,
    PROPELLER_INPUTS,
    ROTATION_90,
    entry_scales,
)
from ..propeller import OperatingPoint
from ..transfer_matrix import TransferMatrix
from ..warnings import IdentificationWarning, StabilityWarning
from .harmonic import Harmonic, harmonic_columns
from .pulse import DEFAULT_BAND_HZ, Pulse, band_grid, pulse_columns

__all__ = ["identify", "rotation_matrix", "mirror_column", "DOF_SETS"]

log = logging.getLogger(__name__)

DOF_SETS = {
    "in-plane": IN_PLANE_DOFS,
    "all": HUB_DOFS,
    "in-plane+pitch": IN_PLANE_DOFS + PITCH_INPUTS,
    "all+pitch": PROPELLER_INPUTS,
}
"""Named input selections of :func:`identify`."""

# The column each mirrored input is obtained from: R_X e_y = e_z, R_X e_theta = e_psi, and the
# cyclic pitch pattern rotated by +90 deg takes pitch_1c to pitch_1s.
_MIRROR_SOURCE = {"z": "y", "psi": "theta", "pitch_1s": "pitch_1c"}
# Growth factor of an unstable response inside the record above which the pulse leaves the
# linear range (amplitude 1e-6 -> 1e-3).
_MAX_GROWTH = 1e3
_STABILITY_TOL = 1e-9


def rotation_matrix(labels) -> np.ndarray:
    """Matrix of the +90 deg rotation about the spin axis on a label set.

    ``(R v)[k'] = sign * v[k]`` for every ``k -> (k', sign)`` of
    :data:`whirlrom.labels.ROTATION_90`.

    Parameters
    ----------
    labels : sequence of str
        ``HUB_LOADS`` or ``HUB_DOFS`` (any set closed under the rotation).

    Returns
    -------
    ndarray, shape (n, n)
    """
    labels = tuple(labels)
    R = np.zeros((len(labels), len(labels)))
    for k, lab in enumerate(labels):
        image, sign = ROTATION_90[lab]
        if image not in labels:
            raise ValueError(f"labels: {labels} is not closed under ROTATION_90 ({lab} -> {image})")
        R[labels.index(image), k] = sign
    return R


def mirror_column(column: np.ndarray, source: str) -> tuple[str, np.ndarray]:
    """Column of the rotated DOF from an identified column (axisymmetric rotor).

    Parameters
    ----------
    column : ndarray, shape (n_freq, 6)
        ``H[:, :, source]`` with rows ``HUB_LOADS``.
    source : str
        Identified input (hub DOF or cyclic-pitch input).

    Returns
    -------
    (str, ndarray)
        The rotated DOF ``R(source)`` and ``H[:, :, R(source)] = sign R_F H[:, :, source]``,
        shape (n_freq, 6).
    """
    image, sign = ROTATION_90[v.choice("source", source, PROPELLER_INPUTS)]
    R_F = rotation_matrix(HUB_LOADS)
    return image, sign * (np.asarray(column) @ R_F.T)


def _resolve_dofs(dofs, mirror: bool) -> tuple[tuple[str, ...], tuple[str, ...], dict]:
    """(requested columns, perturbed DOFs, {mirrored DOF: source DOF})."""
    if isinstance(dofs, str):
        if dofs not in DOF_SETS:
            raise ValueError(f"dofs must be one of {tuple(DOF_SETS)} or a tuple of input labels from "
                             f"{PROPELLER_INPUTS}, got {dofs!r}")
        wanted = DOF_SETS[dofs]
    else:
        wanted = v.label_tuple("dofs", dofs, PROPELLER_INPUTS)
    if not isinstance(mirror, bool | np.bool_):
        raise TypeError(f"mirror must be a bool, got {mirror!r}")
    mirrored = {}
    if mirror:
        for d in wanted:
            if d in _MIRROR_SOURCE:
                mirrored[d] = _MIRROR_SOURCE[d]
    perturbed = []
    for d in PROPELLER_INPUTS:
        if (d in wanted and d not in mirrored) or d in mirrored.values():
            perturbed.append(d)
    return tuple(wanted), tuple(perturbed), mirrored


def _default_omega(excitation: Pulse | Harmonic) -> np.ndarray:
    """Grid used when ``identify`` is given none: the band the excitation is made for.

    A pulse covers ``0 .. f_max_hz``; a stepped sine has no band of its own and takes the
    default pulse band. Either way :data:`~whirlrom.identification.pulse.DEFAULT_N_FREQUENCIES`
    samples (0..90 Hz with 1101 samples for the defaults, the reference grid).
    """
    if isinstance(excitation, Pulse):
        return excitation.default_omega()
    return band_grid(DEFAULT_BAND_HZ)


def _linearisation(model, op):
    """The exact linearisation (record length and stability check only, never the spectra)."""
    with warnings.catch_warnings():
        # identify() reports instability itself, with identification-specific advice
        warnings.simplefilter("ignore", StabilityWarning)
        return model.linearize(op)


@blas_confined
def identify(
    model,
    op: OperatingPoint,
    excitation: Pulse | Harmonic | None = None,
    dofs="in-plane",
    omega=None,
    mirror: bool = True,
    *,
    check_linearity: bool = False,
    linearity_tol: float = 1e-3,
    cache_dir=None,
) -> TransferMatrix:
    """Identify the hub transfer matrix of the isolated propeller from nonlinear simulations.

    Parameters
    ----------
    model : PropellerModel
        The nonlinear propeller model (``whirlrom.model.PropellerModel``), N >= 3 blades.
    op : OperatingPoint
        Flight condition; the runs start from its trim.
    excitation : Pulse or Harmonic, optional
        ``Pulse()`` (default): one pulse run per perturbed DOF, spectra by the ratio of
        Laplace transforms at ``s = a + i omega``. ``Harmonic(...)``: one sine run per DOF
        and frequency (the slow reference).
    dofs : {'in-plane', 'all', 'in-plane+pitch', 'all+pitch'} or sequence of str
        Columns to return: ``'in-plane'`` = ``(y, z, theta, psi)``, ``'all'`` = all six in
        ``HUB_DOFS`` order, the same followed by the cyclic-pitch inputs
        ``(pitch_1c, pitch_1s)`` with ``'+pitch'``, or input labels in the order wanted.
    omega : array_like, optional
        Angular frequencies, rad/s, strictly increasing. Default: the band of the excitation,
        ``0 .. Pulse.f_max_hz`` with 1101 samples (0..90 Hz for the default pulse, the grid of
        the reference case); a ``Harmonic`` without its own ``omega`` uses the default pulse
        band. For ``Harmonic`` with its own ``omega`` leave this ``None`` (or give the same
        values).
    mirror : bool
        Obtain the ``z``, ``psi`` and ``pitch_1s`` columns from the ``y``, ``theta`` and
        ``pitch_1c`` runs by the 90 deg rotation (axisymmetric rotor) instead of perturbing them.
    check_linearity : bool
        Repeat every run at half the amplitude and warn if the spectra differ by more than
        ``linearity_tol`` (estimated nonlinearity error of the full-amplitude result: twice
        the difference, 4/3 of it for a symmetric pulse). Doubles the cost.
    linearity_tol : float
        Threshold of the linearity check (relative error per entry, see
        :func:`~whirlrom.labels.entry_scales`: entries judged against their own
        largest magnitude, or against their column's largest entry of the same kind when they
        vanish by symmetry).
    cache_dir : str, os.PathLike or False, optional
        On-disk cache of identified spectra (:mod:`whirlrom.cache`): a directory, None (the
        default: ``WHIRLROM_CACHE`` if set, else no cache) or False (off). The key is a hash
        of the propeller and aerodynamic model, the operating point, every argument above
        and the whirlrom and CasADi versions; a hit returns the stored spectra (bitwise the
        computed ones; warnings of the original run are not repeated).

    Returns
    -------
    TransferMatrix
        ``H[n_freq, 6, n_in]``: rows ``Fx..Mz``, columns the requested DOFs; samples at
        ``s = a + i omega`` with ``a = excitation.exponential_window`` (0 unless windowed; the
        provenance records it as ``exponential_window``). Provenance: model, method, settings
        (all excitation parameters, tolerances, record lengths, amplitudes, window),
        diagnostics (tail levels, input-spectrum ratio, number of simulations, wall time,
        linearity error) and the package version.

    Raises
    ------
    ValueError
        Fewer than 3 blades; bad DOF labels; a grid beyond the sampling limit or where the
        pulse spectrum vanishes; a Harmonic run on an unstable propeller.
    FloatingPointError
        A simulation produced non-finite loads.

    Warns
    -----
    StabilityWarning
        The isolated propeller is unstable and the exponential window does not make the pulse
        response decay (advice on the window).
    IdentificationWarning
        Weak pulse spectrum on the grid, response not decayed at the end of the record
        (leakage), nonlinear amplitude (``check_linearity``), harmonic response not settled.
    """
    from ..cache import cache_key, result_cache

    store = result_cache(cache_dir)
    if store is not None:
        for attr in ("simulate", "linearize", "propeller", "aero"):
            if not hasattr(model, attr):
                raise TypeError(f"model must be a whirlrom PropellerModel, got {type(model).__name__}")
        key = cache_key("spectra", model.propeller, model.aero, op, excitation,
                        dofs if isinstance(dofs, str) else tuple(dofs),
                        None if omega is None else np.asarray(omega, float), bool(mirror),
                        bool(check_linearity), float(linearity_tol))
        return store.get_or_compute(
            TransferMatrix, "spectra", key,
            lambda: identify(model, op, excitation, dofs, omega, mirror, check_linearity=check_linearity,
                             linearity_tol=linearity_tol, cache_dir=False))
    t_start = time.perf_counter()
    for attr in ("simulate", "linearize", "propeller"):
        if not hasattr(model, attr):
            raise TypeError(f"model must be a whirlrom PropellerModel, got {type(model).__name__}")
    if not isinstance(op, OperatingPoint):
        raise TypeError(f"op must be a whirlrom.OperatingPoint, got {type(op).__name__}")
    if excitation is None:
        excitation = Pulse()
    if not isinstance(excitation, Pulse | Harmonic):
        raise TypeError(f"excitation must be a Pulse or a Harmonic, got {type(excitation).__name__}")
    N = model.propeller.n_blades
    if N < 3:
        raise ValueError(
            f"n_blades = {N}: transfer-matrix identification needs N >= 3 blades; with fewer the "
            "linearised propeller is periodic (no time-invariant H exists, and the 90 deg "
            "mirroring is invalid); use Floquet analysis of the periodic system instead"
        )
    wanted, perturbed, mirrored = _resolve_dofs(dofs, mirror)
    check_linearity = bool(check_linearity)
    linearity_tol = v.real_scalar("linearity_tol", linearity_tol, low=0.0, low_open=True)

    is_pulse = isinstance(excitation, Pulse)
    if is_pulse:
        w = _default_omega(excitation) if omega is None else v.omega_array("omega", omega)
    else:
        if excitation.omega is not None and omega is not None:
            w_arg = v.omega_array("omega", omega)
            same = w_arg.shape == (len(excitation.omega),) and np.allclose(
                w_arg, excitation.omega, rtol=0, atol=1e-12)
            if not same:
                raise ValueError("omega: give the harmonic frequencies either in Harmonic(omega=...) or "
                                 "as identify(omega=...), not two different grids")
        if excitation.omega is not None:
            w = np.asarray(excitation.omega, dtype=float)
        else:
            w = _default_omega(excitation) if omega is None else v.omega_array("omega", omega)
            if omega is None:
                log.warning("harmonic identification on the default %d-frequency grid: %d simulations",
                            w.size, w.size * len(perturbed))
    if np.any(np.diff(w) <= 0):
        raise ValueError("omega must be strictly increasing (rad/s)")

    # ---- stability and the slowest decay (record length / settle time only) ----
    a = excitation.exponential_window if is_pulse else 0.0
    lin = _linearisation(model, op)
    poles = np.asarray(lin.poles())
    decay_rate = None
    p_max = None
    if poles is not None and poles.size:
        p_max = float(poles.real.max())
        decay_rate = float(np.min(a - poles.real))  # slowest decay of e^{-a t} y(t)
    elif poles is not None:
        decay_rate = math.inf  # no states: the loads follow the hub motion instantly
    # the model's own stability criterion: Re p above 1e-9 of the spectral radius
    if p_max is not None and p_max > _STABILITY_TOL * max(1.0, float(np.abs(poles).max())):
        unstable = poles[poles.real > 0]
        where = f"poles {np.round(unstable, 3)} 1/s with positive real parts"
        if not is_pulse:
            raise ValueError(
                f"the isolated propeller is unstable at {op} ({where}): a sine response has no "
                f"steady state; use Pulse(exponential_window=a) with a > {3 * p_max:.3g} 1/s"
            )
        if a <= p_max:
            warnings.warn(
                f"the isolated propeller is unstable at {op} ({where}); the pulse response grows "
                f"and cannot be transformed: use Pulse(exponential_window=a) with a > max Re p = "
                f"{p_max:.4g} 1/s (a ~ {3 * p_max:.3g} keeps the growth inside the record small); "
                "the spectra are then H(a + i omega)",
                StabilityWarning, stacklevel=v.user_stacklevel(),
            )
        else:
            growth = p_max * math.log(1.0 / excitation.decay_tol) / (a - p_max)
            if growth > math.log(_MAX_GROWTH):
                warnings.warn(
                    f"the isolated propeller is unstable at {op} ({where}); with exponential_window = "
                    f"{a:g} 1/s the unwindowed response grows by e^{growth:.1f} before the windowed "
                    f"one decays, leaving the linear range: raise the window to a > {3 * p_max:.3g} 1/s",
                    StabilityWarning, stacklevel=v.user_stacklevel(),
                )
            else:
                log.info("unstable propeller (max Re p = %.4g 1/s) identified through the window a = %g",
                         p_max, a)

    # ---- runs ----
    if is_pulse:
        res = pulse_columns(model, op, excitation, perturbed, w, decay_rate=decay_rate, linear_model=lin)
        cols = res.columns
        durations = {d: r.duration for d, r in res.records.items()}
        n_sim = sum(r.n_simulations for r in res.records.values())
        diagnostics = {
            "tail": {d: r.tail for d, r in res.records.items()},
            "record_length_s": durations,
            "n_samples": {d: int(r.t.size) for d, r in res.records.items()},
            "min_input_ratio": min(res.input_ratio.values()) if res.input_ratio else None,
        }
        R = model.propeller.tip_radius
        amplitudes = {d: excitation.amplitude_for(d, R) for d in perturbed}
    else:
        res = harmonic_columns(model, op, excitation, perturbed, w, decay_rate=decay_rate)
        cols = res.columns
        n_sim = res.n_simulations
        durations = None
        diagnostics = {
            "settle_time_s": res.settle_time,
            "settle_error": {d: float(np.nanmax(e)) if np.isfinite(e).any() else None
                             for d, e in res.settle_error.items()},
        }
        R = model.propeller.tip_radius
        amplitudes = {d: excitation.amplitude_for(d, R) for d in perturbed}

    # ---- linearity check: the same runs at half amplitude ----
    lin_err = None
    if check_linearity:
        if is_pulse:
            res_half = pulse_columns(model, op, excitation, perturbed, w, decay_rate=decay_rate,
                                     amplitude_scale=0.5, durations=durations)
            n_sim += sum(r.n_simulations for r in res_half.records.values())
            factor = 4.0 / 3.0 if excitation.symmetric else 2.0  # error O(A^2) or O(A)
        else:
            res_half = harmonic_columns(model, op, excitation, perturbed, w, decay_rate=decay_rate,
                                        amplitude_scale=0.5)
            n_sim += res_half.n_simulations
            factor = 2.0
        half = res_half.columns
        lin_err = {}
        for d in perturbed:
            Hc = cols[d][:, :, None]
            scale = entry_scales(Hc, (d,))[:, 0]
            err = factor * np.abs(cols[d] - half[d]).max(axis=0) / scale
            lin_err[d] = float(err.max())
            if lin_err[d] > linearity_tol:
                i = int(np.argmax(err))
                warnings.warn(
                    f"{d} excitation (amplitude {amplitudes[d]:.3g}) is not in the linear range: the "
                    f"spectra at full and half amplitude differ, estimated nonlinearity error "
                    f"{lin_err[d]:.2e} (entry {HUB_LOADS[i]}/{d}) > linearity_tol = {linearity_tol:g}; "
                    "reduce the amplitude or use a symmetric pulse (Pulse(symmetric=True))",
                    IdentificationWarning, stacklevel=v.user_stacklevel(),
                )
        diagnostics["linearity_error"] = lin_err

    # ---- assemble, mirroring the rotated columns ----
    H = np.empty((w.size, 6, len(wanted)), dtype=complex)
    for k, d in enumerate(wanted):
        if d in mirrored:
            _, H[:, :, k] = mirror_column(cols[mirrored[d]], mirrored[d])
        else:
            H[:, :, k] = cols[d]
    if not np.all(np.isfinite(H)):
        raise FloatingPointError("identified spectra contain non-finite values; check the excitation")

    settings = excitation.settings()
    settings.update({
        "perturbed": perturbed,
        "mirrored": dict(mirrored),
        "amplitudes": amplitudes,
        "atol": {d: excitation.atol_factor * amplitudes[d] for d in perturbed},
        "window": (f"exponential e^(-{a:g} t) on input and output: samples at s = {a:g} + i omega"
                   if a > 0 else "none (rectangular record)") if is_pulse else "none",
        "transform": ("direct DFT-matrix product dt * sum_n x_n exp(-s t_n) on the requested grid"
                      if is_pulse else "projection on exp(-i omega t) over whole periods"),
        "check_linearity": check_linearity,
        "linearity_tol": linearity_tol,
    })
    if is_pulse:
        settings["record_length_s"] = durations
    diagnostics.update({
        "n_simulations": n_sim,
        "slowest_decay_rate": decay_rate,
        "max_pole_real_part": p_max,
        "wall_time_s": time.perf_counter() - t_start,
    })
    provenance = {
        "method": "pulse" if is_pulse else "harmonic",
        "model": model.propeller,
        "model_repr": repr(model),
        "blade_model": model.propeller.blade_model,
        "aero": model.aero.name,
        "excitation": excitation,
        "exponential_window": a,
        "settings": settings,
        "diagnostics": diagnostics,
    }
    log.info("identified %s columns %s (%d simulations, %.3g s)", provenance["method"], wanted, n_sim,
             diagnostics["wall_time_s"])
    return TransferMatrix(w, H, outputs=HUB_LOADS, inputs=wanted, operating_point=op,
                          provenance=provenance)
