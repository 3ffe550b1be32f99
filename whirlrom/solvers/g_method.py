"""g-method (Chen 2000) on tabulated hub spectra, in dimensional form.

Derivation (our own, in dimensional form; Chen 2000 writes it non-dimensionally;
``docs/solvers.md#g-method``). The flutter
equation is ``[M s^2 + D s + K_c - Q(s)] u = 0`` with ``D = D(Omega)`` (viscous +
gyroscopic), ``K_c = K (1 + i g sign w)`` (hysteretic damping, frequency independent) and
``Q(s) = Phi_out^T H(s) Phi_in``. Write ``s = sigma + i w`` with ``w`` real (a point of the
tabulated axis) and ``sigma`` complex, and expand the aerodynamics to first order in sigma:

    Q(i w + sigma) ~ Q(i w) + sigma Q'(i w),   Q' = dQ/ds = dQ/d(i w) = -i dQ/dw

(``Q`` is analytic, so its derivative along the imaginary axis gives ``dQ/ds``). With
``s^2 = sigma^2 + 2 i w sigma - w^2`` the flutter equation becomes the quadratic eigenproblem

    sigma^2 M + sigma (2 i w M + D - Q') + (K_c - w^2 M + i w D - Q(i w)) = 0,

i.e. ``C2 = M``, ``C1 = 2 i w M + D - Q'``, ``C0 = K_c - w^2 M + i w D - Q(i w)``, solved as
the companion ``[[0, I], [-M^-1 C0, -M^-1 C1]]`` for 2n roots ``sigma_j(w)``. (The sign of the
``D`` term in ``C1`` is ``+``: it comes from ``D s = D sigma + i w D``.) A root is consistent,
i.e. a root of the flutter equation with frequency ``w``, where ``Im sigma_j(w) = 0``: the
branches are followed in ``w`` by MAC + eigenvalue assignment, sign changes of ``Im sigma_j``
are bracketed on the table and refined by Brent's method, and the root is
``s = Re sigma + i w``. The result is exact where the expansion is (``Q`` linear in ``s``) and
at zero damping (``sigma = 0``, where the expansion term vanishes); it reduces to the k-method
at ``sigma = 0``. Dimensional ``sigma`` relates to Chen's ``g`` by ``g_Chen / k = sigma / w``;
the reported ``g`` is ``2 sigma / w`` as in the pk-method.

If the table starts at ``w = 0``, real roots of the ``w = 0`` problem (where the companion is
real) are reported as aperiodic roots.
"""

from __future__ import annotations

import logging
import warnings

import numpy as np
from scipy.optimize import brentq

from .. import _validation as v
from .._threads import blas_confined
from ..modes import Modes
from ..propeller import OperatingPoint
from ..structure import check_structure
from ..warnings import WhirlromWarning
from .generalised_aero import GeneralisedAero, StructuralMatrices, operating_point_of
from .pk import _labels, _modes, _normalise, _PKMatrices, in_vacuo_modes
from .tracking import assignment_cost, track_modes

__all__ = ["g_method"]

logger = logging.getLogger(__name__)


class _GCompanion(StructuralMatrices):
    """Companion matrices of the sigma problem at real frequencies (module notes)."""

    def __init__(self, structure, aero: GeneralisedAero, rotor_speed: float):
        super().__init__(structure, aero, rotor_speed)
        self.Minv = np.linalg.inv(self.M)

    def companion(self, w: np.ndarray) -> np.ndarray:
        """Companion matrices ``Z[len(w), 2n, 2n]`` of the sigma problem."""
        w = np.atleast_1d(np.asarray(w, float))
        n = self.n
        Q = self.aero.Q(w)
        Qs = -1j * self.aero.dQ_domega(w)  # dQ/ds along the imaginary axis
        wq = w[:, None, None]
        Kc = self.K * (1.0 + 1j * self.g * np.sign(wq))
        C0 = Kc - wq**2 * self.M + 1j * wq * self.D - Q
        C1 = 2j * wq * self.M + self.D - Qs
        Z = np.zeros((w.size, 2 * n, 2 * n), complex)
        Z[:, :n, n:] = np.eye(n)
        Z[:, n:, :n] = -self.Minv @ C0
        Z[:, n:, n:] = -self.Minv @ C1
        return Z

    def roots(self, w: np.ndarray):
        lam, V = np.linalg.eig(self.companion(w))
        return lam, V[:, : self.n, :]


@blas_confined
def g_method(structure, spectra, op: OperatingPoint | None = None, *, omega=None,
             weight: float = 1.0,
             xtol: float = 1e-12, refine: bool = True) -> Modes:
    """g-method at one operating point: all consistent roots in the frequency band.

    Parameters
    ----------
    structure : Structure
        ``Pylon2DOF``, ``ModalStructure`` or any object of the structure protocol.
    spectra : FrequencyResponse
        Hub model at this operating point (``inputs``, ``outputs``, ``transfer(omega)``):
        tabulated spectra or a model (:mod:`whirlrom.solvers.generalised_aero`).
    op : OperatingPoint, optional
        Operating point; ``op.rotor_speed`` (rad/s) sets ``G(Omega)``. Default:
        ``spectra.operating_point`` (or ``spectra.op``).
    omega : array_like, optional
        Increasing frequencies of the sweep, rad/s, inside the band (default: the table's own
        frequencies; required for a model without a sample grid). Roots are bracketed
        between consecutive points, so the grid must be fine enough to separate roots of
        close frequency.
    weight : float
        Weight of ``1 - MAC`` in the branch tracking.
    xtol : float
        Relative frequency tolerance of the root refinement.
    refine : bool
        Refine each bracketed root by Brent's method (otherwise linear interpolation).

    Returns
    -------
    Modes
        The consistent roots ``s = Re sigma + i w`` sorted by frequency (``method='g'``,
        structural share 1); ``diagnostics``: ``branch`` (column of ``sigma`` the root lies
        on) and ``crossing`` (-1 when ``Im sigma`` falls through zero with increasing ``w``,
        the regular case; +1 when it rises; 0 for aperiodic roots at ``w = 0``);
        ``details``: ``omega`` (the sweep grid, rad/s) and ``sigma`` (n_w, 2n) (the tracked
        branches ``sigma_j(w)``, 1/s, a V-g-like diagnostic).
    """
    check_structure(structure)
    op = operating_point_of(spectra, op)
    weight = v.real_scalar("weight", weight, low=0.0)
    xtol = v.real_scalar("xtol", xtol, low=0.0, low_open=True)
    aero = GeneralisedAero(structure, spectra)
    lo, hi = aero.band
    if omega is None:
        if not aero.tabulated:
            raise ValueError(f"omega is required: {type(spectra).__name__} has no sample grid "
                             "(give the frequencies of the g-method sweep, rad/s)")
        grid = aero.omega.copy()
    else:
        grid = v.omega_array("omega", omega)
        if np.any(np.diff(grid) <= 0) or grid.size < 2:
            raise ValueError("omega must be strictly increasing with at least 2 points (rad/s)")
        if grid[0] < lo or grid[-1] > hi:
            raise ValueError(f"omega must lie in the tabulated band [{lo}, {hi}] rad/s, got "
                             f"[{grid[0]}, {grid[-1]}]")
    comp = _GCompanion(structure, aero, op.rotor_speed)
    n = comp.n
    lam, U = comp.roots(grid)  # (n_w, 2n), (n_w, n, 2n)
    # absolute scale of the branch distance: the structure's frequency scale, since sigma
    # itself passes through 0 at every root (a relative distance would be meaningless there)
    top = hi if aero.tabulated else float(grid[-1])
    scale = max(float(np.max(np.abs(in_vacuo_modes(structure, op.rotor_speed)[0]))), top * 1e-3)
    tr = track_modes(list(lam), list(U), weight=weight, predict=True, scale=scale)
    sig, shapes = tr.eigenvalues, tr.shapes
    im = sig.imag

    roots, vecs, branches, cross = [], [], [], []
    aperiodic = np.zeros(2 * n, bool)
    if grid[0] == 0.0:
        aperiodic = np.abs(im[0]) <= 1e-9 * scale
        for b in np.flatnonzero(aperiodic):
            roots.append(complex(sig[0, b].real, 0.0))
            vecs.append(shapes[0, :, b])
            branches.append(b)
            cross.append(0)

    def pick(w, ref, uref):
        lam_w, U_w = comp.roots([w])
        c = assignment_cost([ref], uref[:, None], lam_w[0], U_w[0], weight=weight, scale=scale)[0]
        j = int(np.argmin(c))
        return lam_w[0, j], U_w[0, :, j]

    for b in range(2 * n):
        y = im[:, b]
        for k in range(grid.size - 1):
            if k == 0 and aperiodic[b]:
                continue
            if not ((y[k] > 0 >= y[k + 1]) or (y[k] < 0 <= y[k + 1])):
                continue
            w0, w1 = grid[k], grid[k + 1]
            t = y[k] / (y[k] - y[k + 1])
            ws = w0 + t * (w1 - w0)
            s_lin = sig[k, b] + t * (sig[k + 1, b] - sig[k, b])
            u_lin = shapes[k, :, b]
            if refine and y[k + 1] != 0.0:

                def f(w, b=b, k=k):
                    tt = (w - grid[k]) / (grid[k + 1] - grid[k])
                    ref = sig[k, b] + tt * (sig[k + 1, b] - sig[k, b])
                    return pick(w, ref, shapes[k, :, b])[0].imag

                fa, fb = f(w0), f(w1)
                if fa * fb < 0:
                    ws = brentq(f, w0, w1, xtol=xtol * max(abs(ws), 1e-300), rtol=4 * np.finfo(float).eps)
                    tt = (ws - w0) / (w1 - w0)
                    s_lin, u_lin = pick(ws, sig[k, b] + tt * (sig[k + 1, b] - sig[k, b]), u_lin)
                else:
                    warnings.warn(
                        f"g-method: branch {b} between {w0:.6g} and {w1:.6g} rad/s could not be "
                        "refined (branch switching inside the bracket); linear interpolation "
                        "kept. Use a finer omega grid.", WhirlromWarning, stacklevel=v.user_stacklevel(),
                    )
            roots.append(complex(s_lin.real, ws))
            vecs.append(u_lin)
            branches.append(b)
            cross.append(-1 if y[k] > 0 else 1)

    if roots:
        P = np.array(roots, complex)
        order = np.lexsort((P.real, P.imag))
        P = P[order]
        Uv = _normalise(np.array(vecs, complex).T[:, order])
        br = np.array(branches, int)[order]
        cr = np.array(cross, int)[order]
        mats = _PKMatrices(structure, aero, op.rotor_speed)
        labels, sigma = _labels(structure, P, Uv, mats)
    else:
        P = np.zeros(0, complex)
        Uv = np.zeros((n, 0), complex)
        br = cr = np.zeros(0, int)
        labels, sigma = (), np.zeros(0, complex)
    if np.any(cr == 1):
        logger.info("g-method: %d root(s) with rising Im(sigma) crossing", int(np.sum(cr == 1)))
    return _modes(structure, P, Uv, labels, "g", sigma=sigma, diagnostics={"branch": br, "crossing": cr},
                  details={"omega": grid, "sigma": sig})
