"""One naming rule for coupled modes, shared by every method (exact, Floquet, ROM, pk, g, cFRF,
Houbolt-Reed).

A name must not depend on how a method represents the propeller: the exact linearisation
has blade and inflow states, a fitted ROM has states of its own realisation, pk/g/cFRF have
none. So the rule reads only what every method can compute for a mode ``lambda``: its
structural shape ``r`` (the null vector of the structure's characteristic matrix
``T(lambda) = M lambda^2 + D lambda + K - Phi^T H(lambda) Phi``) and its **structural share**

    sigma = l^T T0'(lambda) r / l^T T'(lambda) r = trace(T0'(lambda) R),

with ``l`` the left null vector, ``T0' = 2 lambda M + D`` the derivative of the structure's
own part and ``R = r l^T / (l^T T' r)`` the mode's residue in the structural receptance
``G(s) = T(s)^-1``. ``sigma`` depends on ``H`` only, not on a realisation of it: the exact
linearisation and a ROM fitted to it give the same value (to the fit's accuracy), where the
participation factors of their states differ (0.99 against 0.84 for the backward whirl of a
4-blade flap case). It is 1 for a mode of the structure alone, tends to 0 for a propeller
mode, and the shares of all eigenvalues add up to ``2 trace(M M_eff^-1)`` (``2 n`` when the hub
model carries no mass). Per state-space model it is ``(w B_Q) T0' v_q`` (left eigenvector
``w``, input matrix of a generalised force ``B_Q``, structural part ``v_q`` of the right
eigenvector); the pk and g methods evaluate it on their own matrix, cFRF on the fitted
residue.

The rule (:func:`name_modes`):

1. A mode with ``|sigma| < 1e-5`` is not seen by the structure (no residue in ``G``: the
   collective and differential flap modes of a rotor on a pitch/yaw pylon, a pole of a ROM's
   realisation that the structure neither excites nor sees). It is ``'propeller'``; a method
   with blade states lets the blade model name it from them
   (:meth:`whirlrom.blades.BladeModel.name_modes`); methods without such states drop it
   (their sweep methods report only modes the structure sees).
2. ``Re sigma >= 0.5``: a structural mode, named by the whirl sense of the hub rotation
   ``(theta, psi) = Phi[4:6] r`` for structures with ``whirl_labels`` (``'backward whirl'`` /
   ``'forward whirl'`` when ``|whirl ratio| >= 0.05``), else by the DOF with the largest
   share ``Re(r_i (l^T T0')_i) / (l^T T' r)``; real eigenvalues get ``' (aperiodic)'``.
3. Otherwise a propeller mode: the blade model names it from the hub motion ``Phi r``
   (:meth:`whirlrom.blades.BladeModel.name_modes_by_hub_motion`: a lightly damped flap mode
   by its axial or in-plane motion and whirl sense), the same call for every method.

The threshold 1e-5 is the accuracy of identified spectra: a residue below it cannot be told
from zero by the methods on identified spectra.
"""

from __future__ import annotations

import numpy as np

from .._eigen import whirl_ratio

__all__ = [
    "SHARE_MIN", "VISIBLE_MIN", "WHIRL_MIN", "DAMPING_MAX", "PROPELLER_LABELS",
    "shares_from_state_space", "shares_from_characteristic", "shares_from_residues",
    "structural_labels", "name_modes", "is_propeller_label",
]

SHARE_MIN = 0.5
"""``Re sigma`` at or above which a mode is structural."""

VISIBLE_MIN = 1e-5
"""``|sigma|`` below which the structure does not see a mode (module notes)."""

WHIRL_MIN = 0.05
"""``|whirl ratio|`` below which a structural mode is planar and named by its dominant DOF (a
circular whirl has 1, a planar oscillation 0; 0.05 only rejects round-off and nearly planar
motion)."""

DAMPING_MAX = 0.25
"""Damping ratio at or above which a propeller mode keeps the name ``'propeller'``."""

PROPELLER_LABELS = ("propeller", "regressive flap", "progressive flap", "collective flap",
                    "differential flap", "reactionless flap")
"""Names of propeller-dominated modes given by the reference blade models."""


def is_propeller_label(label: str) -> bool:
    """Whether ``label`` names a propeller-dominated mode (not a structural one).

    Parameters
    ----------
    label : str
        A mode name.
    """
    return label in PROPELLER_LABELS


def _normalised(sigma_num, den):
    den = np.where(np.abs(den) > 0, den, 1.0)
    return sigma_num / den


def shares_from_state_space(eigenvalues, V, W, B_Q, T0_prime):
    """Structural shares of the modes of a first-order coupled model.

    Parameters
    ----------
    eigenvalues : ndarray, complex, shape (k,)
        Eigenvalues, 1/s.
    V : ndarray, complex, shape (N, k)
        Right eigenvectors; rows ``0..n-1`` are the generalised coordinates ``q``.
    W : ndarray, complex, shape (k, N)
        Left eigenvectors normalised with ``W V = I`` (rows).
    B_Q : ndarray, shape (N, n)
        State derivative per unit generalised force on the structure.
    T0_prime : callable
        ``T0_prime(lam) -> (n, n)``: ``2 lam M + D``.

    Returns
    -------
    sigma : ndarray, complex, shape (k,)
        Structural share of each mode.
    dof_share : ndarray, complex, shape (n, k)
        Its split over the generalised coordinates (columns sum to ``sigma``).
    """
    lam = np.asarray(eigenvalues, complex)
    n = B_Q.shape[1]
    left = W @ B_Q  # (k, n): l^T of each mode, scaled so that R = v_q l^T
    dof = np.empty((n, lam.size), complex)
    for i, li in enumerate(lam):
        dof[:, i] = V[:n, i] * (left[i] @ T0_prime(li))
    return dof.sum(axis=0), dof


def _left_null(T: np.ndarray, r: np.ndarray, dT: np.ndarray, scale: float) -> np.ndarray:
    """Left null vector ``l`` (``l^T T = 0``) of a (nearly) singular ``T`` paired with ``r``:
    within a numerically repeated null space the combination that maximises ``|l^T T' r|``.
    ``scale``: size of the terms of ``T`` (a singular value below 1e-8 of it is zero; ``T``
    itself may vanish, e.g. an isotropic structure without aerodynamics)."""
    U, S, _ = np.linalg.svd(T)
    tol = 1e-8 * max(float(S[0]), scale, np.finfo(float).tiny)
    k = max(int(np.sum(S <= tol)), 1)
    N = U[:, -k:].conj()  # columns span {l : T^T l = 0}
    c = (N.T @ dT @ r).conj()
    if not np.any(c):
        c = np.eye(k)[0]
    return N @ (c / np.linalg.norm(c))


def shares_from_characteristic(eigenvalues, shapes, T_of, dT_of, T0_prime):
    """Structural shares from the characteristic matrix (pk and g methods).

    Parameters
    ----------
    eigenvalues : ndarray, complex, shape (k,)
        Roots, 1/s.
    shapes : ndarray, complex, shape (n, k)
        Right null vectors ``r`` (structural shapes).
    T_of, dT_of : callable
        ``T_of(lam)``, ``dT_of(lam)`` -> (n, n): the method's characteristic matrix at the root
        and its derivative with respect to ``lam``.
    T0_prime : callable
        ``T0_prime(lam) -> (n, n)``: ``2 lam M + D``.

    Returns
    -------
    sigma : ndarray, complex, shape (k,)
    dof_share : ndarray, complex, shape (n, k)
    """
    lam = np.asarray(eigenvalues, complex)
    U = np.asarray(shapes, complex)
    n = U.shape[0]
    dof = np.zeros((n, lam.size), complex)
    for i, li in enumerate(lam):
        r = U[:, i]
        dT = dT_of(li)
        ell = _left_null(T_of(li), r, dT, float(np.linalg.norm(dT, 2)) * abs(li))
        den = ell @ dT @ r
        dof[:, i] = _normalised(r * (ell @ T0_prime(li)), den)
    return dof.sum(axis=0), dof


def shares_from_residues(eigenvalues, residues, T0_prime):
    """Structural shares from residues of the structural receptance (cFRF fits).

    Parameters
    ----------
    eigenvalues : ndarray, complex, shape (k,)
        Poles, 1/s.
    residues : ndarray, complex, shape (k, n, n)
        Residues ``R`` of ``G(s) = sum R / (s - lam)``.
    T0_prime : callable
        ``T0_prime(lam) -> (n, n)``: ``2 lam M + D``.

    Returns
    -------
    sigma : ndarray, complex, shape (k,)
    dof_share : ndarray, complex, shape (n, k)
        ``diag(R T0')`` of each pole.
    """
    lam = np.asarray(eigenvalues, complex)
    R = np.asarray(residues, complex)
    dof = np.stack([np.diag(R[i] @ T0_prime(li)) for i, li in enumerate(lam)], axis=1) if lam.size \
        else np.zeros((R.shape[1] if R.ndim == 3 else 0, 0), complex)
    return dof.sum(axis=0), dof


def structural_labels(eigenvalues, shapes, sigma, dof_share, structure) -> tuple[str, ...]:
    """Names by steps 1 and 2 of the rule: structural names, ``'propeller'`` otherwise.

    Parameters
    ----------
    eigenvalues : ndarray, complex, shape (k,)
        1/s.
    shapes : ndarray, complex, shape (n, k)
        Structural shapes ``r``.
    sigma : ndarray, complex, shape (k,)
        Structural shares.
    dof_share : ndarray, complex, shape (n, k)
        Shares per generalised coordinate.
    structure : Structure
        ``Phi``, ``dofs``, optional ``whirl_labels``.
    """
    lam = np.asarray(eigenvalues, complex)
    sigma = np.asarray(sigma, complex)
    Phi = np.asarray(structure.Phi, float)
    rot = Phi[4:6] @ np.asarray(shapes, complex)
    ratio = whirl_ratio(rot[0], rot[1], lam)
    dofs = tuple(structure.dofs)
    whirl = bool(getattr(structure, "whirl_labels", False))
    scale = max(float(np.max(np.abs(lam))) if lam.size else 0.0, 1.0)
    out = []
    for i, li in enumerate(lam):
        if abs(sigma[i]) < VISIBLE_MIN or sigma[i].real < SHARE_MIN:
            out.append("propeller")
            continue
        aperiodic = abs(li.imag) <= 1e-12 * scale
        if whirl and not aperiodic and abs(ratio[i]) >= WHIRL_MIN:
            out.append("forward whirl" if ratio[i] > 0 else "backward whirl")
            continue
        name = dofs[int(np.argmax(np.asarray(dof_share)[:, i].real))]
        out.append(f"{name} (aperiodic)" if aperiodic else name)
    return tuple(out)


def name_modes(labels, eigenvalues, shapes, sigma, structure, *, namer=None, radius: float = 1.0,
               damping_max: float = DAMPING_MAX, states=None) -> tuple[str, ...]:
    """Steps 1 and 3 of the rule: the blade model names the propeller modes.

    Parameters
    ----------
    labels : sequence of str
        Names by :func:`structural_labels` (k).
    eigenvalues : ndarray, complex, shape (k,)
        1/s.
    shapes : ndarray, complex, shape (n, k)
        Structural shapes ``r``.
    sigma : ndarray, complex, shape (k,)
        Structural shares.
    structure : Structure
        The structure (``Phi``).
    namer : object, optional
        The blade model (or any mode namer): its ``name_modes_by_hub_motion`` names the
        propeller modes the structure sees; its ``name_modes`` names from the method's
        propeller states (``states``) those the structure does not see, or every mode when
        it has no hub-motion rule.
    radius : float
        Length that turns hub rotations into displacements for the hub-motion rule, m (the
        tip radius).
    damping_max : float
        Propeller modes at or above this damping ratio stay ``'propeller'`` in the hub-motion
        rule.
    states : mapping, optional
        Methods with propeller states only: ``participation`` (N, k), ``shapes`` (N, k),
        ``names`` (tuple of str) and ``offset`` (int), the arguments of ``namer.name_modes``.

    Returns
    -------
    tuple of str
        The names (k).
    """
    lam = np.asarray(eigenvalues, complex)
    base = tuple(labels)
    seen = np.abs(np.asarray(sigma, complex)) >= VISIBLE_MIN
    out = list(base)
    by_motion = getattr(namer, "name_modes_by_hub_motion", None)
    if by_motion is not None:
        X = np.asarray(structure.Phi, float) @ np.asarray(shapes, complex)
        moved = tuple(by_motion(base, lam, X, radius, damping_max=damping_max))
        out = [m if s else b for m, b, s in zip(moved, base, seen, strict=True)]
    by_states = getattr(namer, "name_modes", None)
    if by_states is not None and states is not None:
        named = tuple(by_states(base, lam, states["participation"], states["shapes"], tuple(states["names"]),
                                states["offset"]))
        if len(named) != lam.size:
            raise ValueError(f"{type(namer).__name__}.name_modes returned {len(named)} labels for "
                             f"{lam.size} modes")
        # with a hub-motion rule the blade's states name only what the structure does not see
        out = [n if (by_motion is None or not s) else o for n, o, s in zip(named, out, seen, strict=True)]
    return tuple(out)
