"""Lyapunov LMIs of a parameter box: scaling, the SDP (cvxpy) and the eigenvalue verification.

See :mod:`whirlrom.design.certify` for the conditions (common and affine parameter-dependent
Lyapunov functions, decay rate, damping cone, multi-convexity).
"""

from __future__ import annotations

import logging
import math
import warnings

import numpy as np

logger = logging.getLogger(__name__)

# Round-off allowance of the eigenvalue verification: an LMI block counts as negative
# definite when its largest eigenvalue is below -_ROUNDOFF * n * eps * ||block||_2; eigvalsh's
# backward error is about n eps ||block||, so the margin survives recomputation elsewhere.
_ROUNDOFF = 100.0
_EPS = np.finfo(float).eps


# ---------------------------------------------------------------------------- scaling
def _real_modal_transform(A: np.ndarray) -> np.ndarray:
    """Columns ``Re v, Im v`` (pairs) and ``v`` (real) of unit eigenvectors of ``A``."""
    lam, V = np.linalg.eig(A)
    cols, used = [], np.zeros(lam.size, bool)
    for i in np.argsort(-lam.real, kind="stable"):
        if used[i]:
            continue
        if abs(lam[i].imag) > 1e-9 * max(abs(lam[i]), 1e-300):
            others = np.where(used | (np.arange(lam.size) == i), np.inf, np.abs(lam - np.conj(lam[i])))
            j = int(np.argmin(others))
            used[[i, j]] = True
            vec = V[:, i] if lam[i].imag > 0 else V[:, j]
            vec = vec / np.linalg.norm(vec)
            cols += [vec.real, vec.imag]
        else:
            used[i] = True
            vec = V[:, i].real
            cols.append(vec / np.linalg.norm(vec))
    T = np.column_stack(cols)
    if np.linalg.cond(T) > 1e10:
        raise ValueError(
            "the box centre's state matrix is (nearly) defective: no well-conditioned modal "
            "coordinates for the LMI; move the box or shrink it"
        )
    return T


# ---------------------------------------------------------------------------- LMI blocks
def _sym(X):
    return 0.5 * (X + X.T)


def _decay_block(A, P, alpha):
    return _sym(A.T @ P + P @ A + 2.0 * alpha * P)


def _cone_block(A, P, zeta):
    s, c = math.sqrt(1.0 - zeta**2), zeta
    AP = A.T @ P
    return _sym(np.block([[s * (AP + AP.T), c * (AP - AP.T)], [c * (AP.T - AP), s * (AP + AP.T)]]))


def _curvature_decay(Ai, Pi):
    return _sym(Ai.T @ Pi + Pi @ Ai)


class _LMI:
    """The LMIs of a box in scaled coordinates, built once; ``solve(alpha)`` for the bisection
    (the decay rate is a cvxpy parameter, so the problem is canonicalised once).

    Always-feasible form: minimise ``t`` subject to ``I <= P_v <= kappa I``,
    ``A_v^T P_v + P_v A_v + 2 alpha P_v <= t I`` (and the cone blocks), curvature ``>= 0``; a
    certificate candidate has ``t < 0``. A first-order solver converges on this bounded
    problem where a feasibility problem would need a (slow) infeasibility certificate.
    """

    KAPPA = 1e6  # condition bound of P in the scaled coordinates

    def __init__(self, A_scaled, theta, zeta, lyapunov, solver):
        import cvxpy as cp

        nv, r, _ = A_scaled.shape
        m = theta.shape[1]
        I = np.eye(r)
        self.alpha = cp.Parameter(nonneg=True, value=0.0)
        self.t = cp.Variable()
        self.P0 = cp.Variable((r, r), symmetric=True)
        self.slopes = [cp.Variable((r, r), symmetric=True) for _ in range(m)] if lyapunov == "affine" else []
        self.theta = theta
        Ps = [
            self.P0 + sum(theta[vi, i] * self.slopes[i] for i in range(m)) if self.slopes else self.P0
            for vi in range(nv)
        ]
        cons = []
        for vi in range(nv):
            A, P = A_scaled[vi], Ps[vi]
            cons += [P >> I, P << self.KAPPA * I]
            L = A.T @ P + P @ A + 2.0 * self.alpha * P
            cons.append(0.5 * (L + L.T) << self.t * I)
            if zeta is not None:
                cons.append(_cone_expr(A, P, zeta) << self.t * np.eye(2 * r))
        base = A_scaled[0]
        for i, Pi in enumerate(self.slopes):
            e = np.zeros(m)
            e[i] = 1.0
            Ai = A_scaled[int(np.flatnonzero(np.all(theta == e, axis=1))[0])] - base
            C = Ai.T @ Pi + Pi @ Ai
            cons.append(0.5 * (C + C.T) >> 0)
            if zeta is not None:
                cons.append(_cone_expr(Ai, Pi, zeta) >> 0)
        self.problem = cp.Problem(cp.Minimize(self.t), cons)
        self.order = _solver_order(solver, r)
        self.large = r > 12

    def solve(self, alpha):
        """Vertex P's (scaled coordinates) and the solver's name, or (None, reason)."""
        self.alpha.value = float(alpha)
        last = ""
        for name in self.order:
            kw = {}
            if name == "SCS":
                # a candidate is verified by eigenvalues afterwards, so a coarse first-order
                # solution suffices; large LMIs (~20 ms per iteration) get a tighter budget
                kw = (
                    {"eps_abs": 1e-4, "eps_rel": 1e-4, "max_iters": 2000, "warm_start": True}
                    if self.large
                    else {"eps_abs": 1e-6, "eps_rel": 1e-6, "max_iters": 5000, "warm_start": True}
                )
            try:
                with warnings.catch_warnings():
                    # an inaccurate solution is fine here: every candidate is verified by eigenvalues
                    warnings.filterwarnings("ignore", message="Solution may be inaccurate")
                    self.problem.solve(solver=name, **kw)
            except Exception as exc:  # noqa: BLE001 - a solver failure means "try the next one"
                last = f"{name}: {type(exc).__name__}: {exc}"
                logger.info("LMI solver %s failed: %s", name, exc)
                continue
            if self.problem.status in ("optimal", "optimal_inaccurate") and self.P0.value is not None:
                if not float(self.t.value) < 0.0:
                    return (
                        None,
                        f"{name}: no Lyapunov matrix found (LMI eigenvalue bound {self.t.value:.3g} >= 0)",
                    )
                m = self.theta.shape[1]
                P0 = np.asarray(self.P0.value)
                vals = (
                    [
                        P0 + sum(self.theta[vi, i] * np.asarray(self.slopes[i].value) for i in range(m))
                        for vi in range(self.theta.shape[0])
                    ]
                    if self.slopes
                    else [P0] * self.theta.shape[0]
                )
                return [_sym(P) for P in vals], name
            last = f"{name}: {self.problem.status}"
        return None, last


def _cone_expr(A, P, zeta):
    import cvxpy as cp

    s, c = math.sqrt(1.0 - zeta**2), zeta
    AP, PA = A.T @ P, P @ A
    blk = cp.bmat([[s * (AP + PA), c * (AP - PA)], [c * (PA - AP), s * (AP + PA)]])
    return 0.5 * (blk + blk.T)


def _solver_order(solver, r):
    import cvxpy as cp

    installed = set(cp.installed_solvers())
    if solver == "auto":
        # Clarabel (interior point, direct KKT) is accurate but its cost grows with the cube of
        # the number of PSD-cone entries: above ~12 states SCS is the faster first choice
        order = ["CLARABEL", "SCS"] if r <= 12 else ["SCS", "CLARABEL"]
    else:
        order = [solver] + [s for s in ("CLARABEL", "SCS") if s != solver]
    order = [s for s in order if s in installed]
    if not order:
        raise RuntimeError(f"no LMI solver available (need CLARABEL or SCS; installed: {sorted(installed)})")
    return order


# ---------------------------------------------------------------------------- lift + verify
def _neg_def_margin(X):
    """``-lambda_max(X) / (n eps ||X||)`` (> _ROUNDOFF: negative definite beyond round-off)."""
    ev = np.linalg.eigvalsh(_sym(X))
    scale = X.shape[0] * _EPS * max(np.max(np.abs(ev)), 1e-300)
    return -float(ev.max()) / scale, float(ev.max())


def _verify(A_full, theta, P_full, alpha, zeta):
    """Eigenvalue check of every LMI block in the original coordinates (module notes)."""
    nv = A_full.shape[0]
    m = theta.shape[1]
    worst = {"P_min_eig": np.inf, "decay_max_eig": -np.inf, "cone_max_eig": -np.inf, "curvature_min_eig": 0.0}
    ok = True
    for vi in range(nv):
        ev = np.linalg.eigvalsh(P_full[vi])
        ok &= ev.min() > _ROUNDOFF * ev.size * _EPS * ev.max()
        worst["P_min_eig"] = min(worst["P_min_eig"], float(ev.min()))
        r, top = _neg_def_margin(_decay_block(A_full[vi], P_full[vi], alpha))
        ok &= r > _ROUNDOFF
        worst["decay_max_eig"] = max(worst["decay_max_eig"], top)
        if zeta is not None:
            r, top = _neg_def_margin(_cone_block(A_full[vi], P_full[vi], zeta))
            ok &= r > _ROUNDOFF
            worst["cone_max_eig"] = max(worst["cone_max_eig"], top)
    # multi-convexity: a curvature C_i >= -c_i I adds at most c_i / 4 inside the box
    if any(not np.allclose(P_full[0], P) for P in P_full):
        extra = 0.0
        extra_cone = 0.0
        for i in range(m):
            e = np.zeros(m)
            e[i] = 1.0
            j = int(np.flatnonzero(np.all(theta == e, axis=1))[0])
            Ai, Pi = A_full[j] - A_full[0], P_full[j] - P_full[0]
            cmin = float(np.linalg.eigvalsh(_curvature_decay(Ai, Pi)).min())
            worst["curvature_min_eig"] = min(worst["curvature_min_eig"], cmin)
            extra += max(0.0, -cmin) / 4.0
            if zeta is not None:
                cmin_c = float(np.linalg.eigvalsh(_cone_block(Ai, Pi, zeta)).min())
                extra_cone += max(0.0, -cmin_c) / 4.0
        ok &= worst["decay_max_eig"] + extra < 0
        if zeta is not None:
            ok &= worst["cone_max_eig"] + extra_cone < 0
        worst["curvature_allowance"] = extra
    if zeta is None:
        worst.pop("cone_max_eig")
    return bool(ok), worst
