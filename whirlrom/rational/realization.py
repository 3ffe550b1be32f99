"""Real state-space realisation of pole-residue models, and the interface all fits share.

Every rational fit in :mod:`whirlrom.rational` (vector fitting, Roger, minimum state) can be
written in one pole-residue form with dimensional ``s`` (1/s)::

    H(s) = sum_n R_n / (s - a_n) + D0 + D1 s + D2 s^2

with poles ``a_n`` closed under complex conjugation and ``R_n`` conjugate where ``a_n`` is
(a real system, ``H(conj s) = conj H(s)``). :class:`RationalModel` is that common interface:

``poles``
    ``(n_poles,)`` complex, conjugate pairs adjacent with the positive imaginary part first.
``residues``
    ``(n_poles, p, m)`` complex, one matrix per pole.
``polynomial``
    ``(k + 1, p, m)`` real, the terms ``D0 [, D1 [, D2]]`` (``k + 1 = 0`` when strictly proper).
``evaluate(s)``
    ``H[n_s, p, m]`` at complex points ``s``.
``to_state_space(rank_tol=...)``
    a :class:`~whirlrom.hub_model.HubStateSpace` ``(A, B, C, D)``, real, minimal per pole
    (Gilbert), driven by the input alone (``B[1] = B[2] = 0``).

The realisation (:func:`realize`) is Gilbert's: each residue is factored by its SVD,
``R_n = U S V^H``, truncated to its numerical rank ``rho_n`` (singular values below
``rank_tol`` times the largest singular value of that residue are dropped), so a real pole
contributes ``rho_n`` states and a complex pair ``2 rho_n`` states in the real block form

    A_n = [[sigma I, -omega I], [omega I, sigma I]],  B_n = [Re V^H; Im V^H],
    C_n = [2 Re(U S), -2 Im(U S)]                      (a_n = sigma + i omega)

which reproduces ``R_n/(s - a_n) + conj(R_n)/(s - conj(a_n))`` exactly.
"""

from __future__ import annotations

import logging
from typing import Protocol, runtime_checkable

import numpy as np

from .. import _validation as v
from ..hub_model import HubStateSpace

__all__ = ["RationalModel", "realize", "to_hub_state_space", "pole_residue_evaluate"]

logger = logging.getLogger(__name__)

DEFAULT_RANK_TOL = 1e-8
"""Relative singular-value threshold of the Gilbert realisation (see :func:`realize`)."""


@runtime_checkable
class RationalModel(Protocol):
    """Minimal interface of every rational fit (see the module docstring)."""

    @property
    def poles(self) -> np.ndarray:
        """Poles ``(n_poles,)``, complex, 1/s, conjugate pairs adjacent."""
        ...

    @property
    def residues(self) -> np.ndarray:
        """Residues ``(n_poles, p, m)``, complex."""
        ...

    @property
    def polynomial(self) -> np.ndarray:
        """Polynomial terms ``(k + 1, p, m)``, real: ``D0 [, D1 [, D2]]``."""
        ...

    def evaluate(self, s) -> np.ndarray:
        """Transfer matrix ``H[n_s, p, m]`` of the fit at complex points.

        Parameters
        ----------
        s : complex or array_like, shape (n_s,)
            Laplace variable, 1/s (``s = i omega`` with ``omega`` in rad/s on the axis).
        """
        ...

    def to_state_space(self, rank_tol: float = DEFAULT_RANK_TOL) -> HubStateSpace:
        """Real Gilbert realisation of the fit (see :func:`realize`).

        Parameters
        ----------
        rank_tol : float
            Relative singular-value threshold: singular values of a residue below ``rank_tol``
            times its largest are dropped (fewer states, error of that relative size).
        """
        ...


def _points(s) -> np.ndarray:
    s = np.atleast_1d(np.asarray(s))
    if s.ndim != 1:
        raise ValueError(f"s must be a 1-D array of complex points (1/s), got shape {s.shape}")
    if not np.issubdtype(s.dtype, np.number):
        raise TypeError(f"s must be numeric (complex, 1/s), got dtype {s.dtype}")
    s = s.astype(complex)
    if not np.all(np.isfinite(s)):
        raise ValueError("s contains non-finite values (NaN or inf)")
    return s


def pole_residue_evaluate(s, poles, residues, polynomial) -> np.ndarray:
    """``sum_n R_n/(s - a_n) + sum_q D_q s^q`` at points ``s``, vectorised: ``H[n_s, p, m]``.

    Parameters
    ----------
    s : array_like of complex, shape (n_s,)
        Evaluation points, 1/s.
    poles : ndarray, shape (n_poles,)
        Poles ``a_n``, 1/s.
    residues : ndarray, shape (n_poles, p, m)
        Residue matrices.
    polynomial : ndarray, shape (k + 1, p, m)
        Polynomial terms ``D_q`` multiplying ``s^q``.
    """
    s = _points(s)
    p, m = residues.shape[1:]
    H = np.zeros((s.size, p, m), complex)
    if len(poles):
        H += ((1.0 / (s[:, None] - poles[None, :])) @ residues.reshape(len(poles), p * m)).reshape(
            s.size, p, m)
    for q, Dq in enumerate(polynomial):
        H += (s**q)[:, None, None] * Dq
    return H


class PoleResidueMixin:
    """``evaluate`` and ``to_state_space`` for result classes exposing poles/residues/polynomial."""

    def evaluate(self, s) -> np.ndarray:
        """Fitted transfer ``H[n_s, p, m]`` at complex points ``s``.

        Parameters
        ----------
        s : complex or array_like of complex, shape (n_s,)
            Laplace variable, 1/s.
        """
        return pole_residue_evaluate(s, self.poles, self.residues, self.polynomial)

    def to_state_space(self, rank_tol: float = DEFAULT_RANK_TOL) -> HubStateSpace:
        """Real minimal (per pole) realisation with generic labels, see :func:`realize`.

        Parameters
        ----------
        rank_tol : float
            Relative singular-value threshold of the residues.
        """
        return realize(self.poles, self.residues, self.polynomial, rank_tol=rank_tol)


def _pair_up(poles: np.ndarray, residues: np.ndarray):
    """Split poles into real ones and one representative (Im > 0) per conjugate pair.

    Returns ``(real_idx, pair_idx)`` of indices into ``poles``. Raises ValueError when the set is
    not closed under conjugation or the residues of a pair are not conjugate (not a real system).
    """
    scale = max(float(np.max(np.abs(poles))), np.finfo(float).tiny)
    # a pole whose imaginary part is at round-off level is real (tolerance relative to the set)
    is_real = np.abs(poles.imag) <= 1e-13 * scale
    real_idx = np.flatnonzero(is_real)
    upper = np.flatnonzero(~is_real & (poles.imag > 0))
    lower = list(np.flatnonzero(~is_real & (poles.imag < 0)))
    if len(upper) != len(lower):
        raise ValueError(
            f"poles must be closed under complex conjugation (real system); got {len(upper)} poles "
            f"with Im > 0 and {len(lower)} with Im < 0")
    rnorm = max(float(np.max(np.abs(residues))), np.finfo(float).tiny) if residues.size else 1.0
    for i in upper:
        j = min(lower, key=lambda k: abs(poles[k] - np.conj(poles[i])))
        if abs(poles[j] - np.conj(poles[i])) > 1e-8 * scale:
            raise ValueError(f"pole {poles[i]!r} has no complex-conjugate partner in poles")
        if np.max(np.abs(residues[j] - np.conj(residues[i]))) > 1e-8 * rnorm:
            raise ValueError(
                f"residues of the conjugate poles {poles[i]!r} and {poles[j]!r} are not conjugate "
                "(the model is not a real system)")
        lower.remove(j)
    return real_idx, upper


def realize(poles, residues, polynomial=None, *, rank_tol: float = DEFAULT_RANK_TOL,
            inputs=None, outputs=None) -> HubStateSpace:
    """Real state-space realisation of a pole-residue model, minimal per pole (Gilbert).

    Parameters
    ----------
    poles : array_like of complex, shape (n_poles,)
        Poles, 1/s, closed under complex conjugation (any order).
    residues : array_like of complex, shape (n_poles, p, m)
        Residue matrices; conjugate for conjugate poles, real (to round-off) for real poles.
    polynomial : array_like of real, shape (k + 1, p, m), optional
        Terms ``D0, D1, D2`` (``k <= 2``); missing terms are zero.
    rank_tol : float, optional
        Relative SVD threshold: singular values of ``R_n`` below ``rank_tol * max(sv(R_n))``
        are dropped. The dropped part changes the transfer by at most
        ``rank_tol * ||R_n|| / |s - a_n|``.
    inputs : sequence of str, optional
        Labels of the ``m`` inputs (default ``u0, u1, ...``).
    outputs : sequence of str, optional
        Labels of the ``p`` outputs (default ``y0, y1, ...``).

    Returns
    -------
    HubStateSpace
        ``A (n, n)``, ``B (3, n, m)`` with ``B[1] = B[2] = 0``, ``C (p, n)``, ``D (3, p, m)``
        with ``n = sum rho_n`` over real poles plus ``2 rho_n`` over complex pairs.
    """
    poles = np.atleast_1d(np.asarray(poles, dtype=complex))
    residues = np.asarray(residues, dtype=complex)
    if poles.ndim != 1:
        raise ValueError(f"poles must be 1-D, got shape {poles.shape}")
    if residues.ndim != 3 or residues.shape[0] != poles.size:
        raise ValueError(
            f"residues must have shape (n_poles={poles.size}, p, m), got {residues.shape}")
    if not (np.all(np.isfinite(poles)) and np.all(np.isfinite(residues))):
        raise ValueError("poles and residues must be finite (no NaN or inf)")
    rank_tol = v.real_scalar("rank_tol", rank_tol, low=0.0, high=1.0)
    p, m = residues.shape[1:]
    D = np.zeros((3, p, m))
    if polynomial is not None:
        poly = np.asarray(polynomial)
        if np.iscomplexobj(poly):
            if np.any(np.abs(poly.imag) > 1e-12 * max(np.max(np.abs(poly)), 1e-300)):
                raise ValueError("polynomial terms must be real (real system)")
            poly = poly.real
        poly = v.real_array("polynomial", poly)
        if poly.ndim != 3 or poly.shape[1:] != (p, m) or poly.shape[0] > 3:
            raise ValueError(f"polynomial must have shape (k+1 <= 3, p={p}, m={m}), got {poly.shape}")
        D[: poly.shape[0]] = poly

    real_idx, pair_idx = _pair_up(poles, residues) if poles.size else ([], [])
    A_blocks, B_blocks, C_blocks = [], [], []
    rscale = max(float(np.max(np.abs(residues))), np.finfo(float).tiny) if residues.size else 1.0
    for i in real_idx:
        if np.max(np.abs(residues[i].imag)) > 1e-8 * rscale:
            raise ValueError(f"the residue of the real pole {poles[i].real!r} is not real "
                             "(the model is not a real system)")
        U, S, Vh = np.linalg.svd(residues[i].real)
        rho = _rank(S, rank_tol)
        if rho:
            A_blocks.append(poles[i].real * np.eye(rho))
            B_blocks.append(Vh[:rho])
            C_blocks.append(U[:, :rho] * S[:rho])
    for i in pair_idx:
        U, S, Vh = np.linalg.svd(residues[i])
        rho = _rank(S, rank_tol)
        if rho:
            sig, om = poles[i].real, poles[i].imag
            eye = np.eye(rho)
            A_blocks.append(np.block([[sig * eye, -om * eye], [om * eye, sig * eye]]))
            Bc, Cc = Vh[:rho], U[:, :rho] * S[:rho]
            B_blocks.append(np.vstack([Bc.real, Bc.imag]))
            C_blocks.append(np.hstack([2 * Cc.real, -2 * Cc.imag]))
    n = sum(a.shape[0] for a in A_blocks)
    A = np.zeros((n, n))
    k = 0
    for blk in A_blocks:
        A[k:k + blk.shape[0], k:k + blk.shape[0]] = blk
        k += blk.shape[0]
    B = np.zeros((3, n, m))
    if B_blocks:
        B[0] = np.vstack(B_blocks)
    C = np.hstack(C_blocks) if C_blocks else np.zeros((p, 0))
    logger.debug("realised %d poles into %d states", poles.size, n)
    inputs = tuple(f"u{j}" for j in range(m)) if inputs is None else inputs
    outputs = tuple(f"y{i}" for i in range(p)) if outputs is None else outputs
    return HubStateSpace(A, B, C, D, inputs=inputs, outputs=outputs)


def _rank(S: np.ndarray, rank_tol: float) -> int:
    if S.size == 0 or S[0] == 0.0:
        return 0
    return int(np.count_nonzero(S > rank_tol * S[0]))


def to_hub_state_space(result, inputs, outputs, *, rank_tol: float = DEFAULT_RANK_TOL) -> HubStateSpace:
    """:class:`whirlrom.hub_model.HubStateSpace` of a rational fit with named inputs and outputs.

    Parameters
    ----------
    result : RationalModel or HubStateSpace
        A fit (vector fitting, Roger, minimum state) or an already realised model.
    inputs : sequence of str
        Labels of the ``m`` fitted inputs (columns), e.g. ``("y", "z", "theta", "psi")``.
    outputs : sequence of str
        Labels of the ``p`` fitted outputs (rows), e.g. ``("Fy", "Fz", "My", "Mz")``.
    rank_tol : float, optional
        Relative SVD threshold of the realisation (:func:`realize`).

    Returns
    -------
    HubStateSpace
        The realisation (``B = (B0, 0, 0)``, ``D = (D0, D1, D2)``) with the given labels.
    """
    if isinstance(result, HubStateSpace):
        ss = result
    elif hasattr(result, "to_state_space"):
        ss = result.to_state_space(rank_tol=rank_tol)
    else:
        raise TypeError(
            f"result must be a rational fit (with to_state_space) or a HubStateSpace, got "
            f"{type(result).__name__}")
    inputs, outputs = tuple(inputs), tuple(outputs)
    p, m = ss.shape
    if len(inputs) != m or len(outputs) != p:
        raise ValueError(
            f"the fit maps {m} inputs to {p} outputs; got {len(inputs)} input labels {inputs} and "
            f"{len(outputs)} output labels {outputs}")
    return HubStateSpace(ss.A, ss.B, ss.C, ss.D, inputs=inputs, outputs=outputs, states=ss.states)
