"""The constraint functions of a margin optimisation: scaled stability margins of the coupled
modes on a speed grid, with their exact Jacobian (``docs/design.md#margin-optimisation``).
"""

from __future__ import annotations

import math

import numpy as np

from ..coupling.coupled_system import CoupledSystem
from .hub_family import HubFamily
from .sensitivity import state_matrix_derivative, static_stiffness
from .variables import _ordered

__all__ = ["MarginProblem"]


def _adjugate(X: np.ndarray) -> np.ndarray:
    """Adjugate ``adj(X)`` (``d det X = tr(adj(X) dX)``), exact also for a singular ``X``."""
    n = X.shape[0]
    if n == 1:
        return np.ones((1, 1))
    C = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            minor = np.delete(np.delete(X, i, axis=0), j, axis=1)
            C[i, j] = (-1) ** (i + j) * np.linalg.det(minor)
    return C.T


class MarginProblem:
    """The constraint functions of :func:`optimize_margins` (values and Jacobians).

    Parameters
    ----------
    case : WhirlCase
        The case (structure, propeller, constant-advance line).
    dvs : tuple of DesignVariable
        Design variables.
    family : HubFamily
        Hub models along the line.
    speeds : array_like
        Rotor speeds of the constraints, rad/s.
    required : array_like
        Required damping ratio at each speed.
    n_modes : int
        Least-margin modes constrained per speed.
    rate : float
        Scale of the margins ``-Re lambda - zeta_req |lambda|``, 1/s (a typical structural
        frequency, so that the scaled margin reads like a damping ratio).
    """

    def __init__(self, case, dvs, family: HubFamily, speeds, required, n_modes: int, rate: float):
        self.case, self.dvs, self.family = case, tuple(dvs), family
        self.speeds = np.asarray(speeds, float)
        self.required = np.asarray(required, float)
        self.n_modes, self.rate = int(n_modes), float(rate)
        self.order = _ordered(case.structure, self.dvs)
        self._last = None
        self.evaluations = 0

    @property
    def per_speed(self) -> int:
        """Constraints per speed: ``n_modes`` oscillatory margins and the static condition."""
        return self.n_modes + 1

    @property
    def n_constraints(self) -> int:
        """Number of constraint values (speeds x (modes + 1))."""
        return self.speeds.size * self.per_speed

    def structure(self, values) -> object:
        """The case's structure with the design variables set to ``values`` (physical units).

        Parameters
        ----------
        values : array_like, shape (n_variables,)
            Values of the design variables.
        """
        st = self.case.structure
        for p, j in self.order:
            st = p.apply(st, float(values[j]), self.case.propeller)
        return st

    def system(self, values, rotor_speed: float) -> CoupledSystem:
        """The coupled system of the design ``values`` at ``rotor_speed`` (rad/s).

        Parameters
        ----------
        values : array_like, shape (n_variables,)
            Values of the design variables.
        rotor_speed : float
            Rotor speed on the constant-advance line, rad/s.
        """
        return CoupledSystem(
            self.structure(values), self.family.at(rotor_speed), self.case.operating_point(rotor_speed)
        )

    def evaluate(self, values, *, gradients: bool = True):
        """Margins and their Jacobian at the design ``values`` (cached for the last design).

        Per speed: the ``n_modes`` least margins ``(-Re lambda - zeta_req |lambda|) / rate`` of
        the eigenvalues with ``Im lambda >= 0``, then the static condition
        ``det(K_s) / det(M_eff) / rate^(2 n)`` (:func:`~whirlrom.design.sensitivity.static_stiffness`),
        which changes sign exactly when a real eigenvalue crosses zero. The static condition
        is smooth where the margin of a mode approaching divergence is not: its complex pair
        splits into two real roots just before, where the larger root's slope is infinite, and
        on the stable side of the split the pair's margin does not change at all, so without
        the static condition the solver would not see the divergence coming.

        Parameters
        ----------
        values : array_like, shape (n_variables,)
            Values of the design variables (physical units).
        gradients : bool
            Also compute the Jacobian.

        Returns
        -------
        dict
            ``g`` (n_constraints,) scaled margins (>= 0 feasible), ``jac`` (n_constraints,
            n_variables) per physical unit (None without gradients), ``eigenvalues`` (NaN for
            the static conditions), ``labels`` (``'static'`` for them), ``speeds``,
            ``required`` (per constraint).
        """
        x = np.asarray(values, float)
        key = x.tobytes()
        if (
            self._last is not None
            and self._last[0] == key
            and (self._last[1]["jac"] is not None or not gradients)
        ):
            return self._last[1]
        self.evaluations += 1
        k, per = self.n_modes, self.per_speed
        n_dofs = int(np.asarray(self.case.structure.M).shape[0])
        g = np.empty(self.n_constraints)
        jac = np.zeros((self.n_constraints, x.size)) if gradients else None
        lams = np.full(self.n_constraints, np.nan + 0j)
        labels = []
        st = self.structure(x)
        for i, om in enumerate(self.speeds):
            cs = CoupledSystem(st, self.family.at(om), self.case.operating_point(om))
            lam = np.asarray(cs.eigenvalues)
            zr = self.required[i]
            cand = np.flatnonzero(lam.imag >= 0)
            if cand.size < k:
                raise ValueError(
                    f"n_modes={k} exceeds the {cand.size} modes of the coupled system at {om:.6g} rad/s"
                )
            margin = -lam.real[cand] - zr * np.abs(lam[cand])
            pick = cand[np.argsort(margin, kind="stable")[:k]]
            rows = slice(i * per, i * per + k)
            lams[rows] = lam[pick]
            g[rows] = (-lam.real[pick] - zr * np.abs(lam[pick])) / self.rate
            labels.extend(cs.mode_labels[j] for j in pick)
            labels.append("static")
            Ks, Meff = static_stiffness(cs)
            det_m = float(np.linalg.det(Meff))
            scale = det_m * self.rate ** (2 * n_dofs)
            g[i * per + k] = float(np.linalg.det(Ks)) / scale
            if gradients:
                V = np.asarray(cs.eigenvectors)
                W = np.linalg.inv(V)[pick]
                Vp = V[:, pick]
                lp = lam[pick]
                mag = np.abs(lp)
                adj = _adjugate(Ks)
                Minv = np.linalg.inv(Meff)
                for p, j in self.order:
                    d_om = p.derivative(st, om, self.case.propeller)
                    dS = state_matrix_derivative(cs, d_om)
                    dl = np.einsum("ij,jk,ki->i", W, dS, Vp)
                    dmag = (np.conj(lp) * dl).real / mag
                    jac[rows, j] += (-dl.real - zr * dmag) / self.rate
                    _, _, dKs, dMeff = static_stiffness(cs, d_om)
                    ddet = float(np.sum(adj.T * dKs)) - float(np.linalg.det(Ks)) * float(
                        np.sum(Minv.T * dMeff)
                    )
                    jac[i * per + k, j] += ddet / scale
        out = {
            "g": g,
            "jac": jac,
            "eigenvalues": lams,
            "labels": tuple(labels),
            "speeds": np.repeat(self.speeds, per),
            "required": np.repeat(self.required, per),
        }
        self._last = (key, out)
        return out

    def margin_profile(self, values, speeds, required) -> np.ndarray:
        """Least scaled margin over all modes at each rotor speed (no gradients).

        Parameters
        ----------
        values : array_like, shape (n_variables,)
            Values of the design variables.
        speeds : array_like, shape (n,)
            Rotor speeds, rad/s.
        required : array_like, shape (n,)
            Required damping ratios.
        """
        st = self.structure(values)
        out = np.empty(len(speeds))
        for i, (om, zr) in enumerate(zip(speeds, required, strict=True)):
            lam = np.linalg.eigvals(
                CoupledSystem(st, self.family.at(om), self.case.operating_point(om)).state_matrix
            )
            lam = lam[lam.imag >= 0]
            out[i] = float(np.min(-lam.real - zr * np.abs(lam))) / self.rate
        return out


def _fine_minimum(problem, values, lo, hi, req_fn, n):
    """Minimiser and value of the least margin over [lo, hi] (grid, then bounded Brent)."""
    from scipy.optimize import minimize_scalar

    grid = np.linspace(lo, hi, n)
    prof = problem.margin_profile(values, grid, req_fn(grid))
    i = int(np.argmin(prof))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, n - 1)]
    if i in (0, n - 1):
        return float(grid[i]), float(prof[i])
    res = minimize_scalar(
        lambda om: float(problem.margin_profile(values, [om], req_fn(np.array([om])))[0]),
        bounds=(a, b),
        method="bounded",
        options={"xatol": 1e-6 * hi},
    )
    if res.fun < prof[i]:
        return float(res.x), float(res.fun)
    return float(grid[i]), float(prof[i])


def _screen_starts(case, dvs, family, speeds, required, k, rate, f_fn, n, seed):
    """``n`` starting points (scaled) from a seeded Sobol screen of the bounds."""
    from scipy.stats import qmc

    m = max(int(math.ceil(math.log2(max(16 * n * len(dvs), 8)))), 3)
    samples = qmc.Sobol(d=len(dvs), scramble=True, seed=seed).random_base2(m)
    problem = MarginProblem(case, dvs, family, speeds, required, k, rate)
    scored = []
    for smp in samples:
        x = np.array([dv.unscaled(si) for dv, si in zip(dvs, smp, strict=True)])
        viol = max(0.0, -float(np.min(problem.evaluate(x, gradients=False)["g"])))
        scored.append((viol > 0.0, viol if viol > 0 else f_fn(x), tuple(smp)))
    scored.sort()
    return [np.array(t[2]) for t in scored[:n]]


def _rom_flutter_speed(problem, values, lo, hi, n):
    """Lowest speed in [lo, hi] where the ROM-coupled model of ``values`` loses stability."""
    from scipy.optimize import brentq

    grid = np.linspace(lo, hi, n)
    zeros = np.zeros(n)
    prof = problem.margin_profile(values, grid, zeros)
    bad = np.flatnonzero(prof < 0)
    if bad.size == 0:
        return None
    i = int(bad[0])
    if i == 0:
        return float(grid[0])

    def f(om):
        return float(problem.margin_profile(values, [om], [0.0])[0])

    return float(brentq(f, grid[i - 1], grid[i], xtol=1e-10 * hi))
