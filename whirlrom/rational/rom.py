"""State-space reduced-order models (ROMs) of sampled propeller hub spectra.

:func:`fit_rom` turns a sampled hub transfer matrix (:class:`~whirlrom.transfer_matrix.TransferMatrix`,
from pulse identification or any other source) into a :class:`PropellerROM`, the real
state-space model (``docs/rational.md#reduced-order-model``)::

    F = (D0 + D1 s + D2 s^2) X + C x_a,        x_a' = A x_a + B X

with hub motion ``X`` (named hub DOFs), hub loads ``F`` (named loads) and aerodynamic (and
blade) states ``x_a``. The transfer matrix is ``H(s) = C (sI - A)^-1 B + D0 + D1 s + D2 s^2``.

Fitting methods
---------------
``"vf"`` (default)
    Relaxed vector fitting with one pole set common to all entries
    (:func:`~whirlrom.rational.vector_fit`), at the sample points ``tm.s = a + i omega``
    (``a`` = exponential-window rate of windowed identification, 0 normally). With
    ``n_poles="auto"`` the order grows by one pole pair at a time (fresh starting poles over
    the band at every order) until the per-entry error
    (:mod:`whirlrom.rational.accuracy`) is at most ``tol``.
``"roger"``, ``"minimum-state"``
    Roger's and Karpel's RFAs with fixed real lag poles (for comparison: hub spectra have
    lightly damped complex poles shifted by the rotor speed that real lags cannot follow).

Order search
------------
With ``n_poles="auto"`` the orders are tried from the lowest up; the search stops at the
first order whose per-entry error (:mod:`whirlrom.rational.accuracy`) is at most ``tol``, or
after four orders without a 10 % improvement of the best error, and keeps the best fit. The
fit is then realised with its residue ranks reduced in the same metric
(:mod:`whirlrom.rational.rank_truncation`) and its delivered accuracy recorded.

Inputs without derivative terms
-------------------------------
The cyclic-pitch inputs ``pitch_1c``, ``pitch_1s`` act on the loads without ``s`` or ``s^2``
terms (``docs/cyclic_pitch.md#no-pitch-rate-terms``): their columns are fitted with ``D0`` only
(``D1 = D2 = 0`` exactly), the residues and polynomial terms being solved by linear least
squares with the vector-fitting poles fixed (the same step as the rank-truncation refit), so
that the ROM's pitch inputs stay proper and pass through
:meth:`whirlrom.coupling.CoupledSystem.to_control`. The hub-DOF columns are fitted as before
(with pitch columns present they are refitted in that same least-squares step).

Where the parts live
--------------------
:mod:`whirlrom.rational.propeller_rom` holds the ROM value (:class:`PropellerROM`,
:class:`PoleTable`, the file layout), :mod:`whirlrom.rational.accuracy` the error metric
(:func:`error_scales`, :class:`FitAccuracy`), :mod:`whirlrom.rational.rank_truncation` the
minimal realisation with rank reduction; this module fits and re-exports their public names
(``whirlrom.rational.rom.PropellerROM`` and the others keep working).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import numbers
import time
import warnings
from collections.abc import Mapping

import numpy as np

from .. import _validation as v
from .. import io as wio
from .._threads import blas_confined
from ..labels import PITCH_INPUTS
from ..transfer_matrix import TransferMatrix
from ..warnings import FitWarning, StabilityWarning
from .accuracy import FitAccuracy, _accuracy, error_scales
from .minimum_state import minimum_state_fit
from .propeller_rom import KIND, SCHEMA_VERSION, PoleTable, PropellerROM, _unstable
from .rank_truncation import _lstsq_refit, _pole_groups, _realise
from .roger import roger_fit
from .vector_fit import _check_polynomial_order, _n_real_equations, vector_fit

__all__ = [
    "fit_rom", "PropellerROM", "FitAccuracy", "PoleTable",
    "KIND", "SCHEMA_VERSION", "METHODS", "DEFAULT_TOL", "error_scales",
]

logger = logging.getLogger(__name__)


METHODS = ("vf", "roger", "minimum-state")
"""Fitting methods of :func:`fit_rom`."""

DEFAULT_TOL = 1e-4
"""Default target of the per-entry relative error of :func:`fit_rom` on the fitted samples
(a tenth of the 1e-3 of rung 4, ``docs/verification.md#the-ladder``, so that pulse-identified spectra, which
are themselves ~1e-4 from the exact ones, give ROMs within 1e-3 of the exact spectra)."""

# Automatic order: stop after this many orders without a 10 % improvement of the best error.
_PATIENCE = 4
_MAX_LAGS = {"roger": 8, "minimum-state": 16}


def _default_lags(n: int, omega_max: float, time_scale: float) -> np.ndarray:
    # beta_j = 1.7 k_max (j / (n + 1))^2, k_max = omega_max * tau
    # (docs/rational.md#roger-and-minimum-state-approximations)
    k_max = max(omega_max * time_scale, 1e-12)
    return 1.7 * k_max * (np.arange(1, n + 1) / (n + 1)) ** 2


def _entry_weight_array(entry_weights, scale, p, m):
    if isinstance(entry_weights, str):
        mode = v.choice("entry_weights", entry_weights, ("relative", "uniform"))
        return (1.0 / scale if mode == "relative" else np.ones((p, m))), mode
    if entry_weights is None:
        return np.ones((p, m)), "uniform"
    arr = v.real_array("entry_weights", entry_weights)
    if arr.shape != (p, m):
        raise ValueError(f"entry_weights must be 'relative', 'uniform' or an array of shape (p, m) = "
                         f"{(p, m)} (outputs x inputs of tm), got shape {arr.shape}")
    if np.any(arr < 0) or not np.any(arr > 0):
        raise ValueError("entry_weights must be >= 0 and not all zero")
    return arr, "custom"


def _n_poles_arg(n_poles):
    if isinstance(n_poles, str):
        if n_poles != "auto":
            raise ValueError(f"n_poles must be a positive integer or 'auto', got {n_poles!r}")
        return "auto"
    if isinstance(n_poles, bool) or not isinstance(n_poles, numbers.Integral):
        raise TypeError(f"n_poles must be a positive integer or 'auto', got {n_poles!r} "
                        f"({type(n_poles).__name__})")
    if n_poles < 1:
        raise ValueError(f"n_poles must be a positive integer or 'auto', got {n_poles}")
    return int(n_poles)


# --------------------------------------------------------------------------------------------
# the fit
# --------------------------------------------------------------------------------------------
@blas_confined
def fit_rom(
    tm: TransferMatrix,
    method: str = "vf",
    *,
    n_poles="auto",
    polynomial_order: int | None = 2,
    tol: float = DEFAULT_TOL,
    entry_weights="relative",
    stable: bool = False,
    max_poles: int = 60,
    rank_tol="auto",
    lag_poles=None,
    time_scale: float = 1.0,
    fit_options: Mapping | None = None,
) -> PropellerROM:
    """Fit a real state-space ROM to sampled hub spectra.

    Parameters
    ----------
    tm : TransferMatrix
        Sampled hub transfer matrix ``H[n_freq, p, m]`` (any label subset), fitted at its
        sample points ``tm.s = a + i omega`` (``a`` = ``tm.abscissa``, 1/s).
    method : {'vf', 'roger', 'minimum-state'}
        Vector fitting with common poles (default), Roger's RFA (``m`` states per lag),
        or Karpel's minimum-state RFA (one state per lag), see the module notes.
    n_poles : int or 'auto'
        ``'vf'``: number of poles (a pair counts two); ``'auto'`` adds one pair at a time from
        2 poles until the per-entry error is at most ``tol`` (stops after four orders without a
        10 % improvement, or at ``max_poles``). ``'roger'``/``'minimum-state'``: number of
        lags; ``'auto'`` tries 1..8 (Roger) or 2, 4, .., 16 (minimum state) lags the same way.
        Ignored when ``lag_poles`` is given.
    polynomial_order : {2, 1, 0, None}
        Polynomial part ``D0 + D1 s + D2 s^2`` up to this power (``None``: strictly proper).
        Hub spectra need 2: blade inertia (``D2``, mass-like) and aerodynamic damping (``D1``).
        Cyclic-pitch columns get ``D0`` at most (module notes).
    tol : float
        Target of the per-entry relative error ``max_k |err_ij| / scale_ij`` on the samples
        (:mod:`whirlrom.rational.accuracy`), > 0. A :class:`~whirlrom.warnings.FitWarning`
        reports a miss.
    entry_weights : {'relative', 'uniform'} or array_like, shape (p, m)
        Least-squares weights of the entries: ``'relative'`` (default) ``1 / scale_ij`` so that
        every entry counts relatively; ``'uniform'`` (or ``None``) all 1 (entries in their SI
        units); or explicit non-negative weights. The error metric is the same for all.
    stable : bool
        Reflect unstable poles into the left half plane during vector fitting. Off by default
        (``docs/rational.md#vector-fitting``: unstable poles are kept); a fit with unstable poles gives a
        :class:`~whirlrom.warnings.StabilityWarning` (the ROM then predicts an unstable
        isolated propeller).
    max_poles : int
        Largest order tried by ``n_poles='auto'`` with ``'vf'`` (also limited by the data:
        ``2 n_poles + polynomial terms`` must not exceed the real equations per entry).
    rank_tol : 'auto' or float
        ``'auto'``: residue ranks reduced in the error metric with the output side refitted
        (:mod:`whirlrom.rational.rank_truncation`; costs at most a tenth of ``tol`` and never
        pushes the ROM past ``tol``); a float in [0, 1]: relative SVD threshold of
        :func:`~whirlrom.rational.realize` on the raw residues (no refit), e.g. 1e-8 as
        ``realize``.
    lag_poles : array_like of float, optional
        ``'roger'``/``'minimum-state'``: lag roots ``beta_j > 0`` in units of ``1/time_scale``
        (poles ``-beta_j / time_scale``). Default: ``1.7 k_max (j / (n + 1))^2``,
        ``j = 1..n``, with ``k_max = omega_max * time_scale``
        (``docs/rational.md#roger-and-minimum-state-approximations``), i.e.
        quadratically spread over the band up to 1.7 times its top frequency.
    time_scale : float
        ``tau`` (s) of the RFA variable ``p = s tau`` (e.g. ``b/V``), > 0; 1 s by default so
        that the lag roots are in 1/s. Only for ``'roger'``/``'minimum-state'``.
    fit_options : mapping, optional
        Extra keyword arguments of the underlying fit (:func:`~whirlrom.rational.vector_fit`,
        :func:`~whirlrom.rational.roger_fit` or :func:`~whirlrom.rational.minimum_state_fit`),
        e.g. ``{"n_iter_max": 50}`` or ``{"match_steady": True}``.

    Returns
    -------
    PropellerROM
        With labels, operating point, provenance (method, settings, order search, source
        provenance) and ``error`` (the realised ROM's accuracy on the fitted samples).

    Raises
    ------
    TypeError
        ``tm`` is not a TransferMatrix; wrong argument types.
    ValueError
        Unknown ``method``; invalid ``n_poles``, ``tol``, ``polynomial_order``,
        ``entry_weights``, ``lag_poles``, ``time_scale``, ``rank_tol``; more unknowns than
        the samples give equations; ``'roger'``/``'minimum-state'`` on windowed spectra
        (``tm.abscissa != 0``: those fits sample ``s = i omega`` only).

    Warns
    -----
    FitWarning
        The per-entry error exceeds ``tol`` (with the achieved error and advice).
    StabilityWarning
        The ROM has poles with ``Re > 0``.
    """
    t_start = time.perf_counter()
    if not isinstance(tm, TransferMatrix):
        raise TypeError(f"tm must be a whirlrom TransferMatrix, got {type(tm).__name__}")
    method = v.choice("method", method, METHODS)
    n_req = _n_poles_arg(n_poles)
    tol = v.real_scalar("tol", tol, low=0.0, low_open=True)
    if not isinstance(stable, bool | np.bool_):
        raise TypeError(f"stable must be a bool, got {stable!r} ({type(stable).__name__})")
    stable = bool(stable)
    max_poles = v.integer("max_poles", max_poles, low=1)
    # checked whatever the method uses it, so that a bad value never passes unnoticed
    time_scale = v.real_scalar("time_scale", time_scale, low=0.0, low_open=True)
    if isinstance(rank_tol, str):
        v.choice("rank_tol", rank_tol, ("auto",))
    else:
        rank_tol = v.real_scalar("rank_tol", rank_tol, low=0.0, high=1.0)
    if fit_options is not None and not isinstance(fit_options, Mapping):
        raise TypeError(f"fit_options must be a mapping of keyword arguments, got "
                        f"{type(fit_options).__name__}")
    opts = {} if fit_options is None else dict(fit_options)
    s, H = tm.s, np.asarray(tm.H)
    n, p, m = H.shape
    scales = error_scales(H, tm.outputs, tm.inputs)
    ew, ew_mode = _entry_weight_array(entry_weights, scales[0], p, m)

    def fit_error(model) -> float:
        return float(np.max(np.max(np.abs(model.evaluate(s) - H), axis=0) / scales[0]))

    n_poly = _check_polynomial_order(polynomial_order)
    # inputs without derivative terms (cyclic pitch): D1, D2 held at zero in their columns
    proper_cols = [j for j, lab in enumerate(tm.inputs) if lab in PITCH_INPUTS]
    poly_mask = None
    if proper_cols and n_poly > 1:
        poly_mask = np.ones((n_poly, m), bool)
        poly_mask[1:, proper_cols] = False
    if method == "vf":
        if lag_poles is not None:
            raise ValueError("lag_poles applies to method='roger' or 'minimum-state' only; vector "
                             "fitting places its poles itself (use n_poles)")
        fit_one = _vf_fitter(s, H, polynomial_order, stable, ew, opts, poly_mask)
        n_eq = _n_real_equations(s)
        orders = ([n_req] if n_req != "auto" else
                  list(range(2, max(2, min(max_poles, (n_eq - n_poly) // 2)) + 1, 2)))
    else:
        if tm.abscissa != 0.0:
            raise ValueError(
                f"method={method!r} fits spectra on the imaginary axis only, but tm is sampled at "
                f"s = a + i omega with a = tm.abscissa = {tm.abscissa:g} 1/s (exponential window); "
                "use method='vf', which fits any sample points")
        if poly_mask is not None:
            raise ValueError(
                f"method={method!r}: the cyclic-pitch columns {[tm.inputs[j] for j in proper_cols]} "
                "need a fit without s and s^2 terms, which only method='vf' provides (or use "
                "polynomial_order=0, or select the hub-DOF columns with tm.select(inputs=...))")
        if lag_poles is not None:
            beta = v.real_array("lag_poles", np.atleast_1d(lag_poles), ndim=1)
            orders = [beta.size]
        else:
            beta = None
            if n_req == "auto":
                orders = (list(range(1, _MAX_LAGS["roger"] + 1)) if method == "roger"
                          else list(range(2, _MAX_LAGS["minimum-state"] + 1, 2)))
            else:
                orders = [n_req]
        fit_one = _rfa_fitter(method, tm.omega, H, polynomial_order, ew, time_scale, beta, opts)

    best, best_err = None, math.inf
    history = []
    stale = 0
    for N in orders:
        with warnings.catch_warnings():
            # the per-order fits' own advice is replaced by the ROM-level warnings below
            warnings.simplefilter("ignore", FitWarning)
            model = fit_one(N)
        err = fit_error(model)
        history.append((int(N), int(np.asarray(model.poles).size), err))
        logger.info("fit_rom %s: order %d -> %d poles, per-entry error %.3e", method, N,
                    np.asarray(model.poles).size, err)
        stale = 0 if err < 0.9 * best_err else stale + 1
        if err < best_err:
            best, best_err = model, err
        if best_err <= tol or stale >= _PATIENCE:
            break

    model = best
    ss, residues, ranks = _realise(s, H, model, scales, ew, rank_tol=rank_tol, tol=tol, poly_mask=poly_mask)
    # the accuracy of the state space actually delivered (not of the pole-residue fit)
    accuracy = _accuracy(ss.transfer_s(s), H, scales, tm.outputs, tm.inputs, tm.omega,
                         tm.abscissa)
    err = accuracy.max()
    poles = np.asarray(model.poles, complex)
    settings = {
        "n_poles": n_req, "polynomial_order": polynomial_order, "tol": tol,
        "entry_weights": ew_mode, "stable": stable, "max_poles": max_poles,
        "rank_tol": rank_tol, "fit_options": {k: _plain(x) for k, x in opts.items()},
    }
    result = {
        "n_poles": int(poles.size), "n_states": int(ss.n_states), "max_error": err,
        "fit_error": best_err, "worst_entry": accuracy.worst_entry,
        "order_history": tuple(history), "reached_tol": bool(err <= tol),
    }
    if method == "vf":
        result.update(stop_reason=model.stop_reason, n_iter=int(model.n_iter),
                      removed_poles=np.asarray(model.removed_poles))
    else:
        settings.update(time_scale=time_scale, lag_poles=np.asarray(model.lag_poles))
    src_prov = tm.provenance
    prov = {
        "method": method,
        "settings": settings,
        "result": result,
        "source": {"method": src_prov.get("method"), "n_freq": int(n),
                   "band_hz": (float(tm.f_hz[0]), float(tm.f_hz[-1])),
                   "abscissa": float(tm.abscissa), "outputs": tm.outputs, "inputs": tm.inputs,
                   "provenance": src_prov},
        "wall_time_s": time.perf_counter() - t_start,
        "whirlrom_version": wio._package_version(),
    }
    rom = PropellerROM(A=ss.A, B=ss.B[0], C=ss.C, D=ss.D, inputs=tm.inputs, outputs=tm.outputs,
                       poles=poles, residues=residues, pole_states=ranks,
                       operating_point=tm.operating_point, provenance=prov, error=accuracy)

    if err > tol:
        o, i = accuracy.worst_entry
        if method == "vf":
            advice = ("try n_poles='auto' with a larger max_poles, polynomial_order=2, or check the "
                      "spectra for noise (the error may sit at the identification noise floor)"
                      if n_req == "auto" else "try more poles or n_poles='auto'")
        else:
            advice = ("real lag poles cannot follow the lightly damped complex poles of hub "
                      "spectra; use method='vf' for an accurate ROM")
        warnings.warn(
            f"fit_rom({method!r}): per-entry relative error {err:.3g} exceeds tol={tol:g} "
            f"(worst entry {o}/{i}, {poles.size} poles, {ss.n_states} states); {advice}.",
            FitWarning, stacklevel=v.user_stacklevel())
    bad = poles[_unstable(poles)]
    if bad.size:
        far = np.abs(bad) > 10.0 * float(np.max(np.abs(s)))
        hint = (" Poles far outside the band (here |a| > 10 max|s|) usually stand in for a missing "
                "polynomial term: use polynomial_order=2." if far.any() and n_poly < 3 else "")
        warnings.warn(
            f"fit_rom({method!r}): the ROM has {bad.size} unstable pole(s), e.g. {bad[0]:.4g} 1/s: "
            "it predicts an unstable isolated propeller. If the propeller is known to be stable, "
            f"refit with stable=True, fewer poles, or spectra with less noise.{hint}",
            StabilityWarning, stacklevel=v.user_stacklevel())
    return rom


def _plain(x):
    try:
        wio.to_plain(x)
        return x
    except TypeError:
        return repr(x)


def _vf_fitter(s, H, polynomial_order, stable, ew, opts, poly_mask=None):
    def fit(N):
        model = vector_fit(s, H, N, polynomial_order, stable=stable, entry_weights=ew, **opts)
        if poly_mask is None:
            return model
        # residues and polynomial terms again with the poles fixed, the masked terms held at 0
        poles = np.asarray(model.poles, complex)
        groups = _pole_groups(poles)
        m = H.shape[2]
        rights = [np.eye(m, dtype=complex) for _ in groups]
        residues, poly = _lstsq_refit(s, H, poles, groups, rights, poly_mask.shape[0], ew, poly_mask)
        return dataclasses.replace(model, residues=residues, polynomial=poly)
    return fit


def _rfa_fitter(method, omega, H, polynomial_order, ew, time_scale, beta, opts):
    n, p, m = H.shape

    def fit(N):
        lags = beta if beta is not None else _default_lags(N, float(np.max(np.abs(omega))), time_scale)
        if method == "roger":
            # entry weights cancel in Roger's entry-wise least squares; passed for the record
            w = np.broadcast_to(ew, (n, p, m))
            return roger_fit(omega, H, lags, polynomial_order, time_scale=time_scale, weights=w,
                             **opts)
        return minimum_state_fit(omega, H, lags, polynomial_order, time_scale=time_scale,
                                 entry_weights=ew, **opts)
    return fit
