"""Coupled eigenproblems of many structures with one hub model, batched.

At one operating point the hub model (``x' = A x + B0 X + B1 X' + B2 X''``,
``F = C x + D0 X + D1 X' + D2 X''``) is shared by every structural variant of a map; only
``M``, ``D``, ``K`` and ``Phi`` change. :func:`coupled_blocks` forms the blocks of the coupled
first-order system of :class:`whirlrom.coupling.CoupledSystem` for all variants at once,

    S = [[0, I, 0], [Aq, Av, Ax], [Bq, Bv, A~]],     z = (q, q', x),
    Aq = -M_eff^-1 K_eff,  Av = -M_eff^-1 D_eff,  Ax = M_eff^-1 Phi_out^T C,
    Bq = B0 Phi_in + B2 Phi_in Aq,  Bv = B1 Phi_in + B2 Phi_in Av,  A~ = A + B2 Phi_in Ax,

and :func:`critical_modes` finds the least damped counted mode of each (the rules of
:mod:`whirlrom.studies.maps.critical`) from one batched eigenvalue call. Eigenvectors are
needed only for the candidates (ascending damping ratio until one counts). For an eigenvalue
``lambda`` of ``S`` they follow from the ``n x n`` characteristic matrix

    T(lambda) = Aq + lambda Av - lambda^2 I - Ax (A~ - lambda I)^-1 (Bq + lambda Bv):

``T q = 0`` gives the right eigenvector ``(q, lambda q, -(A~ - lambda I)^-1 (Bq + lambda Bv) q)``,
``w_v^T T = 0`` the left one (``w_x^T = -w_v^T Ax (A~ - lambda I)^-1``,
``w_q^T = lambda w_v^T - w_v^T Av - w_x^T Bv``). The resolvent of ``A~``, a rank-``n``
update of the hub's ``A``, is applied in the eigenbasis of ``A`` (computed once per hub) with
the Woodbury identity, at ``O(n_x n^2)`` per point instead of an ``N x N`` solve. Where the
hub's eigenvectors are ill-conditioned, or a candidate sits on a hub pole, one step of inverse
iteration on ``S`` itself is used instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import _eigen
from ...labels import HUB_DOFS
from .critical import MIN_PARTICIPATION, counted_modes, name_counted_modes

__all__ = ["CoupledBlocks", "coupled_blocks", "critical_modes", "structural_shares", "MIN_PARTICIPATION"]

# Relative offset of the inverse-iteration shift from the converged eigenvalue: the shifted
# matrix must not be exactly singular (LAPACK would stop), and an offset of 1e-10 |lambda|
# leaves the eigenvector contaminated by the other modes at ~1e-10 / (relative gap), far below
# what the 0.5 participation threshold and the whirl-sense label can notice.
_SHIFT = 1e-10
_RHS_SEED = 20240917
# the hub-eigenbasis route is used when the eigenvectors of A are well conditioned (the same
# bound as the modal evaluation of HubStateSpace.transfer_s) and the candidate is not on a pole
_COND_MAX = 1e6
_POLE_GAP = 1e-8


@dataclass
class CoupledBlocks:
    """Blocks of the coupled first-order system for ``P`` structures and one hub model.

    Parameters
    ----------
    hub : HubStateSpace
        The shared hub model.
    Aq, Av : ndarray, shape (P, n, n)
        ``-M_eff^-1 K_eff`` and ``-M_eff^-1 D_eff``.
    Ax : ndarray, shape (P, n, n_x)
        ``M_eff^-1 Phi_out^T C``.
    BP : ndarray, shape (3, P, n_x, n)
        ``B_k Phi_in`` (k = 0, 1, 2).
    errors : list of (str or None)
        Why a structure cannot be coupled (its blocks are placeholders).
    """

    hub: object
    Aq: np.ndarray
    Av: np.ndarray
    Ax: np.ndarray
    BP: np.ndarray
    errors: list

    @property
    def n(self) -> int:
        return self.Aq.shape[1]

    @property
    def n_x(self) -> int:
        return self.Ax.shape[2]

    @property
    def has_b2(self) -> bool:
        return bool(self.n_x and np.any(self.BP[2]))

    def Bq(self, k=slice(None)) -> np.ndarray:
        """``B0 Phi_in + B2 Phi_in Aq`` of the points ``k``.

        Parameters
        ----------
        k : slice or ndarray of int
            Points (all by default).
        """
        out = self.BP[0][k]
        return out + self.BP[2][k] @ self.Aq[k] if self.has_b2 else out

    def Bv(self, k=slice(None)) -> np.ndarray:
        """``B1 Phi_in + B2 Phi_in Av`` of the points ``k``.

        Parameters
        ----------
        k : slice or ndarray of int
            Points (all by default).
        """
        out = self.BP[1][k]
        return out + self.BP[2][k] @ self.Av[k] if self.has_b2 else out

    def state_matrices(self, k=slice(None)) -> np.ndarray:
        """``S[P, N, N]`` (or the points ``k``), ``N = 2 n + n_x``, states ``(q, q', x)``.

        Parameters
        ----------
        k : slice or array of int
            Points to assemble.
        """
        Aq, Av, Ax = self.Aq[k], self.Av[k], self.Ax[k]
        P, n, nx = Aq.shape[0], self.n, self.n_x
        S = np.zeros((P, 2 * n + nx, 2 * n + nx))
        S[:, :n, n : 2 * n] = np.eye(n)
        S[:, n : 2 * n, :n] = Aq
        S[:, n : 2 * n, n : 2 * n] = Av
        if nx:
            S[:, n : 2 * n, 2 * n :] = Ax
            S[:, 2 * n :, :n] = self.Bq(k)
            S[:, 2 * n :, n : 2 * n] = self.Bv(k)
            S[:, 2 * n :, 2 * n :] = np.asarray(self.hub.A, float)
            if self.has_b2:
                S[:, 2 * n :, 2 * n :] += self.BP[2][k] @ Ax
        return S


def coupled_blocks(hub, M, D, K, Phi) -> CoupledBlocks:
    """Coupled blocks of ``P`` structures with one hub model (``CoupledSystem``'s algebra).

    Parameters
    ----------
    hub : HubStateSpace
        Hub model (``A``, ``B[3]``, ``C``, ``D[3]``, ``inputs``, ``outputs``).
    M, D, K : ndarray, shape (P, n, n)
        Mass, damping (viscous, gyroscopic at the point's rotor speed and hysteretic
        equivalent) and stiffness matrices.
    Phi : ndarray, shape (P, 6, n)
        Hub mode shapes, rows in ``HUB_DOFS`` order.

    Returns
    -------
    CoupledBlocks
        ``errors`` names the structures that cannot be coupled: a hub DOF moved by the
        structure but absent from the model (the message of
        :func:`~whirlrom.coupling.connect_hub`), or a singular coupled mass.
    """
    from ...coupling import LOAD_OF_DOF, connect_hub

    P, n = M.shape[0], M.shape[1]
    dof_of_load = {load: dof for dof, load in LOAD_OF_DOF.items()}
    # channels by label: hub-DOF inputs are driven by the structure, hub-load outputs load it;
    # other signals of a hub model take no part in the free problem
    ins = [k for k, d in enumerate(hub.inputs) if d in HUB_DOFS]
    outs = [k for k, lab in enumerate(hub.outputs) if lab in dof_of_load]
    rows_in = [HUB_DOFS.index(hub.inputs[k]) for k in ins]
    rows_out = [HUB_DOFS.index(dof_of_load[hub.outputs[k]]) for k in outs]
    errors: list = [None] * P
    moved = np.any(Phi != 0.0, axis=2)  # (P, 6)
    connected = np.array([d in hub.inputs and LOAD_OF_DOF[d] in hub.outputs for d in HUB_DOFS])
    for k in np.flatnonzero(np.any(moved & ~connected, axis=1)):
        try:
            connect_hub(Phi[k], hub.inputs, hub.outputs)
        except ValueError as exc:
            errors[k] = str(exc)
    Pi = Phi[:, rows_in, :]  # (P, m, n)
    PoT = Phi[:, rows_out, :].transpose(0, 2, 1)  # (P, n, p)
    D0h, D1h, D2h = (np.asarray(a, float)[np.ix_(outs, ins)] for a in hub.D)
    M_eff = M - PoT @ D2h @ Pi if np.any(D2h) else np.array(M, float)
    D_eff = D - PoT @ D1h @ Pi
    K_eff = K - PoT @ D0h @ Pi
    cond = np.linalg.cond(M_eff)
    for k in np.flatnonzero(~np.isfinite(cond) | (cond > 1e12)):
        errors[k] = errors[k] or (
            f"the coupled mass M - Phi^T D2 Phi is singular (condition number {cond[k]:.3e}): the "
            "propeller model's hub inertia cancels the structure's mass"
        )
    bad = np.array([e is not None for e in errors], bool)
    if np.any(bad):  # keep the batched solves regular; the failed points are reported
        M_eff[bad] = np.eye(n)
    nx = hub.n_states
    rhs = [K_eff, D_eff] + ([PoT @ np.asarray(hub.C, float)[outs]] if nx else [])
    sol = np.linalg.solve(M_eff, np.concatenate(rhs, axis=2))  # (P, n, 2n + nx)
    BP = np.stack([np.asarray(b, float)[:, ins] @ Pi for b in hub.B]) if nx else np.zeros((3, P, 0, n))
    return CoupledBlocks(hub=hub, Aq=-sol[:, :, :n], Av=-sol[:, :, n : 2 * n], Ax=sol[:, :, 2 * n :],
                         BP=BP, errors=errors)


def _null_vectors(T: np.ndarray):
    """Right ``q`` (``T q = 0``) and left ``w`` (``w^T T = 0``) null vectors of nearly singular
    ``T[P, n, n]``: the singular vectors of the smallest singular value."""
    u, _, vh = np.linalg.svd(T)
    return vh[:, -1, :].conj(), u[:, :, -1].conj()


def _inverse_iteration(S: np.ndarray, lam: np.ndarray):
    """Right and left eigenvectors of ``S[k]`` for ``lam[k]`` by one inverse-iteration step."""
    P, N = S.shape[:2]
    rng = np.random.default_rng(_RHS_SEED)  # fixed start vector: deterministic results
    b = rng.standard_normal(N) + 1j * rng.standard_normal(N)
    shift = lam + _SHIFT * (1.0 + np.abs(lam)) * (1.0 + 1.0j)
    A = S.astype(complex)
    A.reshape(P, N * N)[:, :: N + 1] -= shift[:, None]
    rhs = np.broadcast_to(b[None, :, None], (P, N, 1))
    try:
        v = np.linalg.solve(A, rhs)[:, :, 0]
        w = np.linalg.solve(A.transpose(0, 2, 1), rhs)[:, :, 0]
    except np.linalg.LinAlgError:  # an exactly singular shifted matrix: one by one
        v = np.stack([np.linalg.lstsq(a, b, rcond=None)[0] for a in A])
        w = np.stack([np.linalg.lstsq(a.T, b, rcond=None)[0] for a in A])
    return v, w


class _HubBasis:
    """Eigendecomposition of the hub's ``A`` (its poles and eigenvectors)."""

    def __init__(self, hub):
        A = np.asarray(hub.A, float)
        self.ok = False
        self.stable = True
        if A.shape[0] == 0:
            self.ok = True
            return
        mu, V = np.linalg.eig(A)
        self.stable = bool(np.all(mu.real < 0.0))
        if not np.all(np.isfinite(mu)) or np.linalg.cond(V) > _COND_MAX:
            return
        self.mu, self.V, self.Vinv = mu, V, np.linalg.inv(V)
        self.ok = True


def _vectors_in_hub_basis(blocks: CoupledBlocks, basis: _HubBasis, k: np.ndarray, lam: np.ndarray):
    """Right and left eigenvectors of the points ``k`` for ``lam`` from ``T(lambda)``
    (module notes), all points at once. Returns ``(v, w, usable)``."""
    n, nx = blocks.n, blocks.n_x
    Aq, Av, Ax = blocks.Aq[k], blocks.Av[k], blocks.Ax[k]
    lam_ = lam[:, None, None]
    eye = np.eye(n)
    T = Aq + lam_ * Av - lam_**2 * eye
    usable = np.ones(k.size, bool)
    if nx:
        gap = np.min(np.abs(basis.mu[None, :] - lam[:, None]), axis=1)
        usable = gap > _POLE_GAP * (1.0 + np.abs(lam))
        d = 1.0 / np.where(usable[:, None], basis.mu[None, :] - lam[:, None], 1.0)  # (P, nx)
        G = basis.Vinv @ (blocks.Bq(k) + lam_ * blocks.Bv(k))  # (P, nx, n), hub basis
        VT = Ax @ basis.V  # (P, n, nx)
        dG = d[:, :, None] * G
        if blocks.has_b2:
            U = basis.Vinv @ blocks.BP[2][k]  # A~ = V (diag(mu) + U VT) V^-1
            dU = d[:, :, None] * U
            C = eye + VT @ dU
            Y = dG - dU @ np.linalg.solve(C, VT @ dG)
        else:
            Y = dG  # (A~ - lambda)^-1 (Bq + lambda Bv), in the hub basis
        T = T - VT @ Y
    q, wv = _null_vectors(T)
    if nx:
        x = -(Y @ q[:, :, None])[:, :, 0] @ basis.V.T
        r = (wv[:, None, :] @ VT)[:, 0, :] * d  # wv^T VT D
        if blocks.has_b2:
            s = (r[:, None, :] @ U)[:, 0, :]
            sc = np.linalg.solve(C.transpose(0, 2, 1), s[:, :, None])  # (C^-T s^T)
            r = r - (sc.transpose(0, 2, 1) @ (VT * d[:, None, :]))[:, 0, :]
        eta = -r  # wx^T in the hub basis
        wx = eta @ basis.Vinv
        wxBv = (eta[:, None, :] @ (basis.Vinv @ blocks.Bv(k)))[:, 0, :]
    else:
        x = wx = np.zeros((k.size, 0), complex)
        wxBv = 0.0
    wq = lam[:, None] * wv - (wv[:, None, :] @ Av)[:, 0, :] - wxBv
    v = np.concatenate([q, lam[:, None] * q, x], axis=1)
    w = np.concatenate([wq, wv, wx], axis=1)
    return v, w, usable


def structural_shares(blocks: CoupledBlocks, k: np.ndarray, lam: np.ndarray, *, basis=None,
                      method: str = "auto"):
    """Participation factors of the modes ``lam[j]`` of points ``k[j]``.

    Parameters
    ----------
    blocks : CoupledBlocks
        The coupled blocks.
    k : ndarray of int, shape (m,)
        Points.
    lam : ndarray, complex, shape (m,)
        An eigenvalue of each point's state matrix.
    basis : _HubBasis, optional
        Eigendecomposition of the hub's ``A`` (computed when omitted).
    method : {'auto', 'inverse-iteration'}
        ``'auto'``: through ``T(lambda)`` in the hub basis where possible (module notes);
        ``'inverse-iteration'``: one inverse-iteration step on ``S`` for every point.

    Returns
    -------
    P : ndarray, shape (m, N)
        Normalised participation ``|v_i w_i| / sum |v w|`` of each state.
    v : ndarray, complex, shape (m, N)
        Right eigenvectors (arbitrary scale).
    """
    k = np.asarray(k, int)
    lam = np.asarray(lam, complex)
    if basis is None:
        basis = _HubBasis(blocks.hub)
    if method == "auto" and basis.ok:
        v, w, usable = _vectors_in_hub_basis(blocks, basis, k, lam)
    else:
        usable = np.zeros(k.size, bool)
        v = w = None
    if not np.all(usable):
        bad = np.flatnonzero(~usable)
        vb, wb = _inverse_iteration(blocks.state_matrices(k[bad]), lam[bad])
        if v is None:
            v, w = vb, wb
        else:
            v[bad], w[bad] = vb, wb
    p = np.abs(v * w)
    p /= np.maximum(p.sum(axis=1, keepdims=True), np.finfo(float).tiny)
    return p, v


def critical_modes(blocks: CoupledBlocks, dofs, Phi: np.ndarray, *, whirl_labels: bool,
                   min_participation: float = MIN_PARTICIPATION, share_method: str = "auto"):
    """Least damped counted mode of every point (one batched eigenvalue call).

    Which modes count and their names: :mod:`whirlrom.studies.maps.critical` (structure-
    dominated modes, and every unstable mode when the hub model is stable; CoupledSystem's
    labels and the hub model's ``mode_namer``).

    Parameters
    ----------
    blocks : CoupledBlocks
        Coupled blocks of ``P`` points.
    dofs : tuple of str
        Names of the structural coordinates (for the mode names).
    Phi : ndarray, shape (P, 6, n)
        Hub mode shapes (their rotation rows give the whirl sense).
    whirl_labels : bool
        Name oscillatory modes by their whirl sense (pylon structures).
    min_participation : float
        Structural share above which a mode is structure-dominated.
    share_method : {'auto', 'inverse-iteration'}
        How candidate eigenvectors are found (see :func:`structural_shares`).

    Returns
    -------
    damping : ndarray, shape (P,)
        ``-Re lambda / |lambda|`` of the critical mode (aperiodic divergence: -1); NaN where a
        point has no mode that counts or could not be coupled.
    eigenvalue : ndarray, complex, shape (P,)
        Its eigenvalue, 1/s.
    labels : list of str
        Its name.
    errors : list of (str or None)
        Why a point failed.
    """
    from ...coupling.coupled_system import label_modes

    P = blocks.Aq.shape[0]
    errors = list(blocks.errors)
    damping = np.full(P, np.nan)
    eig = np.full(P, np.nan + 0j)
    labels = [""] * P
    good = np.array([e is None for e in errors], bool)
    if not np.any(good):
        return damping, eig, labels, errors
    idx_all = np.flatnonzero(good)
    lam = np.linalg.eigvals(blocks.state_matrices(idx_all))
    zeta = _eigen.damping_ratio(lam)
    key = np.where(lam.imag >= 0, zeta, np.inf)  # one member of each conjugate pair, reals kept
    order = np.argsort(key, axis=1, kind="stable")
    basis = _HubBasis(blocks.hub)
    namer = getattr(blocks.hub, "mode_namer", None)
    pending = np.arange(idx_all.size)
    n, n2 = blocks.n, 2 * blocks.n
    for rank in range(lam.shape[1]):
        if pending.size == 0:
            break
        cols = order[pending, rank]
        finite = np.isfinite(key[pending, cols])
        for j in pending[~finite]:
            errors[idx_all[j]] = ("no structure-dominated mode (every mode has a structural share "
                                  f"below {min_participation})")
        pending = pending[finite]
        cand = lam[pending, order[pending, rank]]
        if pending.size == 0:
            break
        p, v = structural_shares(blocks, idx_all[pending], cand, basis=basis, method=share_method)
        ok = counted_modes(cand, p[:, :n2].sum(axis=1), hub_stable=basis.stable,
                           min_participation=min_participation)
        if np.any(ok):
            pts = idx_all[pending[ok]]
            hub_rot = np.einsum("krn,kn->rk", Phi[pts][:, 4:6, :], v[ok, :n])
            names = label_modes(cand[ok], p[ok].T, tuple(dofs), hub_rot, whirl_labels=whirl_labels)
            if namer is not None:  # CoupledSystem's second step (e.g. flap modes of flap blades)
                names = namer.name_modes(names, cand[ok], p[ok].T, v[ok].T, tuple(blocks.hub.states), n2)
            names = name_counted_modes(names, cand[ok], (p[ok, :n] + p[ok, n:n2]).T, hub_rot, dofs,
                                       whirl_labels=whirl_labels)
            damping[pts] = _eigen.damping_ratio(cand[ok])
            eig[pts] = cand[ok]
            for pt, name in zip(pts, names, strict=True):
                labels[pt] = name
        pending = pending[~ok]
    return damping, eig, labels, errors
