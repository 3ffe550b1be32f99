"""Roger's rational function approximation of tabulated transfer matrices.

See ``docs/rational.md#roger-and-minimum-state-approximations``.

Form, in dimensional ``s`` (1/s) with a reference time scale ``tau`` (``b/V``; default 1 s, in
which case the lag roots are in 1/s) and ``p = s tau``::

    H(s) ~ A0 + A1 p + A2 p^2 + sum_j A_{j+2} p / (p + beta_j)

The lag roots ``beta_j > 0`` are fixed, so the fit is a linear least-squares problem, separable
per entry. In pole-residue form (:class:`~whirlrom.rational.realization.RationalModel`) each
lag is a real pole ``-beta_j / tau`` with residue ``-(beta_j / tau) A_{j+2}``, and
``D0 = A0 + sum_j A_{j+2}``, ``D1 = tau A1``, ``D2 = tau^2 A2``: the realisation has one
state per lag and per rank of ``A_{j+2}`` (``n_in * n_lags`` for full-rank lag matrices).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from .. import _validation as v
from .realization import PoleResidueMixin, _points
from .vector_fit import (
    _basis_lstsq,
    _check_data,
    _check_polynomial_order,
    _check_weights,
    _error_metrics,
    _n_real_equations,
)

__all__ = ["RogerResult", "roger_fit"]

logger = logging.getLogger(__name__)


class _LagForm(PoleResidueMixin):
    """Poles, residues and evaluation of a fit ``sum_q A_q p^q + sum_j L_j p / (p + beta_j)``,
    ``p = s tau``, shared by the Roger and the minimum-state results: the subclass holds
    ``lag_poles`` (``beta_j``), ``time_scale`` (``tau``, s), ``coefficients`` (``A_q``) and
    defines ``_lag_terms``, the matrices ``L_j`` (n_lags, p, m)."""

    @property
    def poles(self) -> np.ndarray:
        """Real lag poles ``-beta_j / tau``, 1/s (read-only)."""
        return v.frozen_array(-self.lag_poles / self.time_scale, complex, copy=False)

    @property
    def residues(self) -> np.ndarray:
        """``-(beta_j / tau) L_j``, shape (n_lags, p, m) (read-only)."""
        return v.frozen_array(self.poles.real[:, None, None] * self._lag_terms, complex, copy=False)

    def evaluate(self, s) -> np.ndarray:
        """``H[n_s, p, m]`` at complex points ``s`` (1/s), in the lag form itself.

        Parameters
        ----------
        s : array_like of complex
            Laplace variable, 1/s.
        """
        pbar = _points(s) * self.time_scale
        return _rfa_evaluate(pbar, self.coefficients, self.lag_poles, self._lag_terms)


@dataclass(frozen=True, eq=False)
class RogerResult(_LagForm):
    """Roger fit ``H ~ sum_q A_q p^q + sum_j L_j p/(p + beta_j)``, ``p = s tau``.

    Attributes
    ----------
    lag_poles : ndarray, shape (n_lags,)
        ``beta_j > 0`` in units of ``1/tau`` (reduced frequency when ``tau = b/V``).
    time_scale : float
        ``tau``, s.
    coefficients : ndarray, shape (k + 1, p, m)
        ``A0, A1, A2`` (as requested by ``polynomial_order``), multiplying ``p^q``.
    lag_coefficients : ndarray, shape (n_lags, p, m)
        ``A_{j+2}`` multiplying ``p / (p + beta_j)``.
    J : float
        Weighted least-squares cost ``sum W^2 |H_fit - H|^2``.
    relative_error, rms_error : float
        As in :class:`~whirlrom.rational.vector_fit.VectorFitResult`.
    error_per_entry, max_error_per_entry : ndarray, shape (p, m)
        Norm-relative and max-relative error per entry.
    """

    lag_poles: np.ndarray
    time_scale: float
    coefficients: np.ndarray
    lag_coefficients: np.ndarray
    J: float
    rms_error: float
    relative_error: float
    error_per_entry: np.ndarray
    max_error_per_entry: np.ndarray

    def __post_init__(self):
        for name in ("lag_poles", "coefficients", "lag_coefficients", "error_per_entry",
                     "max_error_per_entry"):
            object.__setattr__(self, name, v.frozen_array(getattr(self, name)))

    @property
    def shape(self) -> tuple[int, int]:
        return self.lag_coefficients.shape[1], self.lag_coefficients.shape[2]

    @property
    def _lag_terms(self) -> np.ndarray:
        return self.lag_coefficients

    @property
    def polynomial(self) -> np.ndarray:
        """Dimensional ``D0 = A0 + sum L_j``, ``D1 = tau A1``, ``D2 = tau^2 A2``: (k+1, p, m)."""
        return _dimensional_polynomial(self.coefficients, self.lag_coefficients.sum(axis=0),
                                       self.time_scale)


def _dimensional_polynomial(coefficients: np.ndarray, lag_constant: np.ndarray, tau: float):
    k = max(coefficients.shape[0], 1)
    out = np.zeros((k, *lag_constant.shape))
    out[: coefficients.shape[0]] = coefficients * (tau ** np.arange(coefficients.shape[0]))[:, None, None]
    out[0] += lag_constant
    return v.frozen_array(out, copy=False)


def _rfa_evaluate(pbar, coefficients, lag_poles, lag_terms) -> np.ndarray:
    """``sum_q A_q p^q + sum_j L_j p/(p + beta_j)`` with ``lag_terms (n_lags, p, m)``."""
    p, m = lag_terms.shape[1:]
    G = pbar[:, None] / (pbar[:, None] + lag_poles[None, :])
    H = (G @ lag_terms.reshape(lag_poles.size, p * m)).reshape(pbar.size, p, m)
    for q, Aq in enumerate(coefficients):
        H = H + (pbar**q)[:, None, None] * Aq
    return H


def _check_rfa_inputs(omega, H, lag_poles, polynomial_order, time_scale, match_steady):
    """Shared validation of Roger and minimum-state fits.

    Returns ``(omega, s, H, beta, n_poly, tau, steady)`` with ``steady`` None or the (p, m)
    real matrix ``A0`` is pinned to.
    """
    omega = v.omega_array("omega", omega)
    s, H = _check_data(1j * omega, H, s_name="omega", F_name="H")
    beta = v.real_array("lag_poles", np.atleast_1d(lag_poles), ndim=1)
    if beta.size == 0:
        raise ValueError("lag_poles must contain at least one lag root beta_j > 0")
    if np.any(beta <= 0):
        raise ValueError(
            f"lag_poles must be the positive lag roots beta_j (the poles are -beta_j/time_scale), "
            f"got {beta}")
    if np.unique(beta).size != beta.size:
        raise ValueError(f"lag_poles must be distinct, got {beta}")
    n_poly = _check_polynomial_order(polynomial_order)
    tau = v.real_scalar("time_scale", time_scale, low=0.0, low_open=True)
    steady = None
    if match_steady is not False and match_steady is not None:
        if n_poly == 0:
            raise ValueError("match_steady needs the A0 term: polynomial_order must be 0, 1 or 2")
        if match_steady is True:
            zero = np.flatnonzero(omega == 0.0)
            if zero.size == 0:
                raise ValueError(
                    "match_steady=True needs a sample at omega = 0 (or pass the steady matrix "
                    "H(0) of shape (p, m) as match_steady)")
            steady = H[zero[0]].real
        else:
            steady = v.real_array("match_steady", match_steady, shape=H.shape[1:])
    n_unknown = n_poly - (steady is not None) + beta.size
    n_eq = _n_real_equations(s)
    if n_unknown > n_eq:
        raise ValueError(
            f"{n_unknown} unknowns per entry ({beta.size} lags, {n_poly} polynomial terms) but the "
            f"{omega.size} frequencies give only {n_eq} real equations")
    return omega, s, H, beta, n_poly, tau, steady


def _rfa_bases(s: np.ndarray, beta: np.ndarray, n_poly: int, tau: float, pinned: bool):
    """Complex bases ``P (n, n_poly - pinned)`` (powers of p) and ``G (n, n_lags)`` (lags)."""
    pbar = s * tau
    P = pbar[:, None] ** np.arange(int(pinned), n_poly)[None, :]
    G = pbar[:, None] / (pbar[:, None] + beta[None, :])
    return P, G


def roger_fit(omega, H, lag_poles, polynomial_order: int | None = 2, *, match_steady=False,
              weights=None, time_scale: float = 1.0) -> RogerResult:
    """Least-squares Roger approximation with fixed lag roots.

    Parameters
    ----------
    omega : array_like of float, shape (n,)
        Angular frequencies, rad/s (``s = i omega``).
    H : array_like of complex, shape (n, p, m) or (n,)
        Tabulated transfer ``H[k, i, j]``.
    lag_poles : array_like of float, shape (n_lags,)
        Lag roots ``beta_j > 0`` in units of ``1 / time_scale``; the poles are
        ``-beta_j / time_scale``.
    polynomial_order : {0, 1, 2, None}, optional
        Highest power of ``p`` in the polynomial part (2: ``A0 + A1 p + A2 p^2``, Roger's form).
    match_steady : bool or array_like, shape (p, m), optional
        Pin ``A0`` so that the fit equals ``H`` exactly at ``omega = 0``: ``True`` takes the real
        part of the sample at ``omega = 0`` (which must be present), an array gives ``H(0)``.
    weights : array_like of float, shape (n,) or (n, p, m), optional
        Non-negative least-squares weights ``W``.
    time_scale : float, optional
        ``tau`` in ``p = s tau`` (``b/V``), s.

    Returns
    -------
    RogerResult
    """
    omega, s, H, beta, n_poly, tau, steady = _check_rfa_inputs(
        omega, H, lag_poles, polynomial_order, time_scale, match_steady)
    n, p, m = H.shape
    w, W, _ = _check_weights(weights, None, n, p, m)
    Wf = w[:, None] * np.ones((1, p * m)) if W is None else W
    P, G = _rfa_bases(s, beta, n_poly, tau, steady is not None)
    target = H.reshape(n, p * m)
    if steady is not None:
        target = target - steady.reshape(1, p * m)
    X = _basis_lstsq(np.hstack([P, G]), target, w if W is None else None, Wf)
    coefficients = np.zeros((n_poly, p, m))
    k0 = int(steady is not None)
    coefficients[k0:] = X[: P.shape[1]].reshape(-1, p, m)
    if steady is not None:
        coefficients[0] = steady
    lag = X[P.shape[1]:].reshape(beta.size, p, m)
    Hfit = _rfa_evaluate(s * tau, coefficients, beta, lag)
    Wr = Wf.reshape(n, p, m)
    metrics = _error_metrics(H, Hfit, Wr)
    J = float(np.sum((Wr * np.abs(Hfit - H)) ** 2))
    logger.info("Roger fit, %d lags: relative error %.3e", beta.size, metrics["relative_error"])
    return RogerResult(lag_poles=beta, time_scale=tau, coefficients=coefficients,
                       lag_coefficients=lag, J=J, **metrics)
