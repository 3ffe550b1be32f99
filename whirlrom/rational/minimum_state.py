"""Karpel's minimum-state rational approximation.

See ``docs/rational.md#roger-and-minimum-state-approximations``.

Form, in dimensional ``s`` with a reference time scale ``tau`` and ``p = s tau``::

    H(s) ~ A0 + A1 p + A2 p^2 + D (p I - R)^-1 E p,    R = diag(-gamma_l)  (fixed)

so each lag ``l`` contributes the rank-one matrix ``D[:, l] E[l, :] p / (p + gamma_l)`` and the
model needs only ``n_lags`` states (Roger needs ``n_in`` per lag). ``D`` and ``E`` are found by
alternating least squares: with ``D`` fixed, ``E`` (and the ``A_q``) solve a linear problem
column by column; with ``E`` fixed, ``D`` (and the ``A_q``) row by row; repeat until the cost
``J = sum W^2 |H_fit - H|^2`` stops decreasing.

Implementation: for each entry the weighted basis ``[W p^q | W p/(p + gamma_l)]`` is
QR-factored once; the polynomial unknowns are eliminated through the triangular factor, so
every alternating step works on ``n_lags x n_lags`` blocks only (cost independent of the number
of frequencies), and ``J`` is evaluated exactly from the same factors.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from .. import _validation as v
from .roger import _check_rfa_inputs, _dimensional_polynomial, _LagForm, _rfa_bases, _rfa_evaluate, roger_fit
from .vector_fit import _check_weights, _error_metrics, _real_stack

__all__ = ["MinimumStateResult", "minimum_state_fit"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class MinimumStateResult(_LagForm):
    """Minimum-state fit ``H ~ sum_q A_q p^q + D (pI - R)^-1 E p``, ``p = s tau``.

    Attributes
    ----------
    lag_poles : ndarray, shape (n_lags,)
        ``gamma_l > 0`` in units of ``1/tau``; ``R = diag(-gamma_l)``.
    time_scale : float
        ``tau``, s.
    coefficients : ndarray, shape (k + 1, p, m)
        ``A0, A1, A2`` multiplying ``p^q``.
    D : ndarray, shape (p, n_lags)
        Output side of the lag term.
    E : ndarray, shape (n_lags, m)
        Input side of the lag term (the aerodynamic-state equation is
        ``x_a' = (R / tau) x_a + E X'``).
    J_history : ndarray, shape (n_iter + 1,)
        Weighted cost ``J`` after the initialisation and after each alternating iteration.
    n_iter : int
        Number of alternating iterations (one ``E`` step and one ``D`` step each).
    converged : bool
        Whether the relative decrease of ``J`` fell below ``tol``.
    relative_error, rms_error : float
        As in :class:`~whirlrom.rational.vector_fit.VectorFitResult`.
    error_per_entry, max_error_per_entry : ndarray, shape (p, m)
        Norm-relative and max-relative error per entry.
    """

    lag_poles: np.ndarray
    time_scale: float
    coefficients: np.ndarray
    D: np.ndarray
    E: np.ndarray
    J_history: np.ndarray
    n_iter: int
    converged: bool
    rms_error: float
    relative_error: float
    error_per_entry: np.ndarray
    max_error_per_entry: np.ndarray

    def __post_init__(self):
        for name in ("lag_poles", "coefficients", "D", "E", "J_history", "error_per_entry",
                     "max_error_per_entry"):
            object.__setattr__(self, name, v.frozen_array(getattr(self, name)))

    @property
    def J(self) -> float:
        """Final weighted cost."""
        return float(self.J_history[-1])

    @property
    def shape(self) -> tuple[int, int]:
        return self.D.shape[0], self.E.shape[1]

    @property
    def n_states(self) -> int:
        """Aerodynamic states: one per lag."""
        return self.lag_poles.size

    @property
    def _lag_terms(self) -> np.ndarray:
        # the rank-one lag matrices D[:, l] E[l, :], so the residues are -(gamma_l / tau) of them
        return np.einsum("il,lj->lij", self.D, self.E)

    @property
    def polynomial(self) -> np.ndarray:
        """Dimensional ``D0 = A0 + D E``, ``D1 = tau A1``, ``D2 = tau^2 A2``: (k+1, p, m)."""
        return _dimensional_polynomial(self.coefficients, self.D @ self.E, self.time_scale)


def minimum_state_fit(omega, H, lag_poles, polynomial_order: int | None = 2, *,
                      n_iter: int = 500, tol: float = 1e-10, match_steady=False, weights=None,
                      entry_weights=None, time_scale: float = 1.0,
                      initial_D=None) -> MinimumStateResult:
    """Minimum-state approximation with fixed lag roots, by alternating least squares.

    Parameters
    ----------
    omega : array_like of float, shape (n,)
        Angular frequencies, rad/s (``s = i omega``).
    H : array_like of complex, shape (n, p, m) or (n,)
        Tabulated transfer ``H[k, i, j]``.
    lag_poles : array_like of float, shape (n_lags,)
        Lag roots ``gamma_l > 0`` in units of ``1 / time_scale``.
    polynomial_order : {0, 1, 2, None}, optional
        Highest power of ``p`` in the polynomial part.
    n_iter : int, optional
        Maximum number of alternating iterations.
    tol : float, optional
        Stop when ``(J_old - J_new) <= tol * J_old``.
    match_steady : bool or array_like, shape (p, m), optional
        Pin ``A0`` to ``H(0)`` as in :func:`~whirlrom.rational.roger.roger_fit`.
    weights : array_like of float, shape (n,) or (n, p, m), optional
        Non-negative least-squares weights.
    entry_weights : array_like of float, shape (p, m), optional
        Per-entry weights, e.g. ``1 / max_k |H_ij|`` (Karpel's normalisation); unlike in
        Roger's fit they matter, because ``D`` and ``E`` couple the entries.
    time_scale : float, optional
        ``tau`` in ``p = s tau``, s.
    initial_D : array_like of float, shape (p, n_lags), optional
        Starting ``D``; default: the rank-one parts (SVD) of a Roger fit with the same lags.

    Returns
    -------
    MinimumStateResult
    """
    omega, s, H, beta, n_poly, tau, steady = _check_rfa_inputs(
        omega, H, lag_poles, polynomial_order, time_scale, match_steady)
    n, p, m = H.shape
    nL = beta.size
    n_iter = v.integer("n_iter", n_iter, low=0)
    tol = v.real_scalar("tol", tol, low=0.0)
    w, W, c = _check_weights(weights, entry_weights, n, p, m)
    Wf = (w[:, None] if W is None else W) * c[None, :]                # (n, ne)
    P, G = _rfa_bases(s, beta, n_poly, tau, steady is not None)
    K0 = P.shape[1]
    target = H.reshape(n, p * m) - (0.0 if steady is None else steady.reshape(1, p * m))

    # one QR per entry of the weighted basis [P | G]; unknowns z = [a; x], x = D_i o E_j
    M = _real_stack(Wf[:, :, None] * np.hstack([P, G])[:, None, :]).transpose(1, 0, 2)
    h = _real_stack(Wf * target).T[:, :, None]                          # (ne, 2n, 1)
    d = np.linalg.norm(M, axis=1, keepdims=True)
    d[d == 0] = 1.0
    Q, R = np.linalg.qr(M / d, mode="reduced")
    R = R * d          # (M / d) = Q R_s, so M = Q (R_s d): R now acts on the unscaled z
    t = (Q.transpose(0, 2, 1) @ h)[:, :, 0]                             # (ne, K)
    rest = np.sum((h[:, :, 0] - (Q @ t[:, :, None])[:, :, 0]) ** 2, axis=1)  # outside the basis
    R11, R12, R22 = R[:, :K0, :K0], R[:, :K0, K0:], R[:, K0:, K0:]
    t1, t2 = t[:, :K0], t[:, K0:]
    R22 = R22.reshape(p, m, nL, nL)
    t2 = t2.reshape(p, m, nL)
    rest_total = float(rest.sum())

    def cost(D, E) -> float:
        x = D[:, None, :] * E.T[None, :, :]                             # (p, m, nL)
        r = np.einsum("ijab,ijb->ija", R22, x) - t2
        return float(np.sum(r * r) + rest_total)

    def solve_E(D):
        E = np.empty((nL, m))
        for j in range(m):
            A = (R22[:, j] * D[:, None, :]).reshape(p * nL, nL)
            E[:, j] = np.linalg.lstsq(A, t2[:, j].reshape(p * nL), rcond=None)[0]
        return E

    def solve_D(E):
        D = np.empty((p, nL))
        for i in range(p):
            A = (R22[i] * E.T[:, None, :]).reshape(m * nL, nL)
            D[i] = np.linalg.lstsq(A, t2[i].reshape(m * nL), rcond=None)[0]
        return D

    def balance(D, E):
        # D[:, l] E[l, :] is invariant to a scale factor; keep both sides the same size
        nd, ne_ = np.linalg.norm(D, axis=0), np.linalg.norm(E, axis=1)
        ok = (nd > 0) & (ne_ > 0)
        f = np.ones(nL)
        f[ok] = np.sqrt(ne_[ok] / nd[ok])
        return D * f[None, :], E / f[:, None]

    if initial_D is not None:
        D = v.real_array("initial_D", initial_D, shape=(p, nL))
        E = solve_E(D)
    else:
        # per-entry constant factors cancel in Roger's entry-wise fit: the sample weights suffice
        rog = roger_fit(omega, H, beta, polynomial_order, match_steady=match_steady,
                        weights=weights, time_scale=tau)
        D, E = np.zeros((p, nL)), np.zeros((nL, m))
        for ll, L in enumerate(rog.lag_coefficients):
            U, S, Vt = np.linalg.svd(L)
            if S[0] > 0:
                D[:, ll], E[ll] = U[:, 0] * np.sqrt(S[0]), np.sqrt(S[0]) * Vt[0]
            else:
                D[:, ll] = 1.0
                E[ll] = 0.0
    D, E = balance(D, E)
    J = [cost(D, E)]
    converged = False
    # floor: J at the level of double-precision round-off of the data
    J_floor = (1e-15 * np.linalg.norm(h)) ** 2
    for _ in range(n_iter):
        E = solve_E(D)
        D = solve_D(E)
        D, E = balance(D, E)
        J.append(cost(D, E))
        if J[-1] <= J_floor or (J[-2] - J[-1]) <= tol * J[-2]:
            converged = True
            break
    logger.info("minimum-state fit, %d lags: J %.3e -> %.3e in %d iterations", nL, J[0], J[-1],
                len(J) - 1)

    # polynomial coefficients by back-substitution: a = R11^-1 (t1 - R12 x)
    x = (D[:, None, :] * E.T[None, :, :]).reshape(p * m, nL)
    coefficients = np.zeros((n_poly, p, m))
    if K0:
        a = np.linalg.solve(R11, (t1 - np.einsum("eab,eb->ea", R12, x))[:, :, None])[:, :, 0]
        coefficients[n_poly - K0:] = a.T.reshape(K0, p, m)
    if steady is not None:
        coefficients[0] = steady
    lag_terms = np.einsum("il,lj->lij", D, E)
    Hfit = _rfa_evaluate(s * tau, coefficients, beta, lag_terms)
    metrics = _error_metrics(H, Hfit, Wf.reshape(n, p, m))
    return MinimumStateResult(lag_poles=beta, time_scale=tau, coefficients=coefficients, D=D, E=E,
                              J_history=np.array(J), n_iter=len(J) - 1, converged=converged,
                              **metrics)
