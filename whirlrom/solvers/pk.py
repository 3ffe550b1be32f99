"""pk-method on hub spectra or hub models (dimensional form).

The flutter equation of a structure with hub mode shapes ``Phi`` and the propeller's hub
transfer matrix ``H(s)`` (``docs/coupling.md#the-coupling-equation``) is

    [M p^2 + D(Omega) p + K (1 + i g) - Q(p)] u = 0,   Q(s) = Phi_out^T H(s) Phi_in.

``H`` is used only on the imaginary axis (tabulated spectra or any model with ``transfer``,
:mod:`whirlrom.solvers.generalised_aero`). At a trial frequency ``w`` the pk-method
(Hassig 1971; ``docs/solvers.md#pk-method``) splits ``Q(i w) = Q_R + i Q_I`` and approximates
``Q(p) ~ Q_R + (Q_I / w) p`` (exact at ``p = i w``), which gives the real eigenproblem

    [[0, I], [-M^-1 (K - Q_R), -M^-1 (D - Q_I / w + g K / w)]]

(the hysteretic term ``i g K`` is written as ``(g K / w) p``). For each structural mode the
root that continues the mode (MAC + eigenvalue distance) is picked and ``w <- Im p`` is
iterated to a fixed point. The converged root is exact where its damping is zero; elsewhere
it is the classical pk approximation. As ``w -> 0``, ``Q_I / w -> dQ_I/dw (0)``, which is
used at ``w = 0`` (aperiodic roots); the hysteretic term is dropped there.
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .. import _validation as v
from .._threads import blas_confined
from ..coupling import mode_names
from ..coupling.coupled_system import whirl_ratio
from ..modes import Modes
from ..propeller import OperatingPoint
from ..structure import check_structure
from ..warnings import AssumptionWarning, WhirlromWarning
from .generalised_aero import GeneralisedAero, StructuralMatrices, operating_point_of
from .tracking import assignment_cost, mac

__all__ = [
    "PKSweepResult",
    "pk_solve",
    "pk_sweep",
    "in_vacuo_modes",
]

logger = logging.getLogger(__name__)


def in_vacuo_modes(structure, rotor_speed: float) -> tuple[np.ndarray, np.ndarray]:
    """Structural eigenpairs without aerodynamics (viscous + gyroscopic damping).

    Returns the ``n`` roots with the largest imaginary parts (the positive-frequency roots of
    an underdamped structure), sorted by imaginary part, and their ``q`` parts ``(n, n)``.

    Parameters
    ----------
    structure : Structure
    rotor_speed : float
        Rotor speed Omega, rad/s (gyroscopic matrix).
    """
    M = np.asarray(structure.M, float)
    n = M.shape[0]
    A = np.block(
        [
            [np.zeros((n, n)), np.eye(n)],
            [-np.linalg.solve(M, structure.K), -np.linalg.solve(M, structure.D(rotor_speed))],
        ]
    )
    lam, V = scipy.linalg.eig(A)
    order = np.argsort(-lam.imag, kind="stable")[:n]
    order = order[np.argsort(lam.imag[order], kind="stable")]
    return lam[order], V[:n, order]


def _normalise(u: np.ndarray) -> np.ndarray:
    k = np.argmax(np.abs(u), axis=0)
    ref = u[k, np.arange(u.shape[1])]
    return u / np.where(np.abs(ref) > 0, ref, 1.0)


class _PKMatrices(StructuralMatrices):
    """Builds the pk state matrix at a trial frequency (shared by the iterations)."""

    def __init__(self, structure, aero: GeneralisedAero, rotor_speed: float):
        super().__init__(structure, aero, rotor_speed)
        lo, hi = aero.band
        self.lo, self.hi = lo, hi
        # below this frequency Q_I / w is replaced by its limit dQ_I/dw (w -> 0); without a
        # band edge the structure's frequency scale stands in for it
        self.w_tiny = 1e-9 * (hi if aero.tabulated else aero._w_ref)
        self.below_band = False

    def matrix(self, w: float) -> np.ndarray:
        n = self.n
        if w < self.lo:
            self.below_band = True
        we = min(max(w, self.lo), self.hi)
        if we <= self.w_tiny:
            Q = self.aero.Q([we])[0]
            Qd = self.aero.dQ_domega([we])[0].imag
            hyst = 0.0
        else:
            Q = self.aero.Q([we])[0]
            Qd = Q.imag / we
            hyst = self.g / we
        Kt = self.K - Q.real
        Dt = self.D - Qd + hyst * self.K
        return np.block(
            [[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(self.M, Kt), -np.linalg.solve(self.M, Dt)]]
        )


def _iterate_mode(
    mats: _PKMatrices,
    p0: complex,
    u0: np.ndarray,
    *,
    rtol: float,
    atol: float,
    max_iter: int,
    weight: float,
    relaxation: float,
    scale: float,
):
    """pk iteration of one mode; returns (p, u, iterations, converged, reason).

    ``u0 = None``: the first root is picked by eigenvalue distance alone (no shape yet).
    """
    n = mats.n
    p_ref = complex(p0)
    u_ref = np.ones(n, complex) if u0 is None else np.asarray(u0, complex)
    w_mac = 0.0 if u0 is None else weight
    w = max(p_ref.imag, 0.0)
    hist_w: list[float] = []
    hist_f: list[float] = []
    p, u = p_ref, u_ref
    for it in range(1, max_iter + 1):
        if w > mats.hi * (1.0 + 1e-12):
            return p, u, it - 1, False, "above"
        lam, V = scipy.linalg.eig(mats.matrix(w))
        cand = np.flatnonzero(lam.imag >= -1e-12 * scale)
        cost = assignment_cost([p_ref], u_ref[:, None], lam[cand], V[:n, cand], weight=w_mac, scale=scale)[0]
        j = cand[int(np.argmin(cost))]
        p, u = complex(lam[j]), V[:n, j]
        w_new = max(p.imag, 0.0)
        f = w_new - w  # residual of the fixed point w = Im p(w)
        if abs(f) <= atol + rtol * max(abs(w), abs(w_new)):
            return p, u, it, True, "ok"
        hist_w.append(w)
        hist_f.append(f)
        p_ref, u_ref, w_mac = p, u, weight
        step = relaxation * f
        # secant on f(w) = Im p(w) - w when the fixed point contracts slowly
        if len(hist_f) >= 2 and abs(hist_f[-1]) > 0.3 * abs(hist_f[-2]):
            df = hist_f[-1] - hist_f[-2]
            dw = hist_w[-1] - hist_w[-2]
            if df != 0.0 and dw != 0.0:
                sec = -hist_f[-1] * dw / df
                if np.isfinite(sec) and abs(sec) < 10.0 * abs(f) + atol:
                    step = sec
        w = max(w + step, 0.0)
    return p, u, max_iter, False, "max_iter"


@blas_confined
def pk_solve(
    structure,
    spectra,
    op: OperatingPoint | None = None,
    *,
    initial=None,
    initial_shapes=None,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    max_iter: int = 100,
    weight: float = 1.0,
    relaxation: float = 1.0,
) -> Modes:
    """pk-method at one operating point, for every structural mode.

    Parameters
    ----------
    structure : Structure
        ``Pylon2DOF``, ``ModalStructure`` or any object of the structure protocol.
    spectra : FrequencyResponse
        Hub model at this operating point: anything with ``inputs``, ``outputs`` and
        ``transfer(omega)`` (a ``TransferMatrix``, ``PropellerROM``, ``HubStateSpace``,
        ``LinearPropeller``, Houbolt-Reed derivatives); tabulated spectra bound the band.
    op : OperatingPoint, optional
        Operating point of the spectra; ``op.rotor_speed`` (rad/s) sets ``G(Omega)``.
        Default: ``spectra.operating_point`` (or ``spectra.op``).
    initial : array_like, complex, shape (k,), optional
        Starting eigenvalues (1/s) of the modes to follow; default: the ``n`` in-vacuo
        structural roots at this rotor speed (:func:`in_vacuo_modes`).
    initial_shapes : array_like, complex, shape (n, k), optional
        Starting mode shapes for the MAC part of the root selection (default: in-vacuo shapes
        when ``initial`` is None, else the eigenvalue distance alone picks the first root).
    rtol, atol : float
        Convergence when ``|w_new - w| <= atol + rtol |w|`` (atol in rad/s).
    max_iter : int
        Iteration limit per mode.
    weight : float
        Weight of ``1 - MAC`` in the root selection (see
        :func:`whirlrom.solvers.assignment_cost`).
    relaxation : float
        Under-relaxation of the fixed-point update ``w <- w + r (Im p - w)`` (0 < r <= 1);
        a secant step replaces it when the fixed point contracts slowly.

    Returns
    -------
    Modes
        One root per tracked mode (``method='pk'``, structural share 1); ``diagnostics``
        ``iterations`` (int) and ``converged`` (bool) per mode.
    """
    check_structure(structure)
    op = operating_point_of(spectra, op)
    rtol = v.real_scalar("rtol", rtol, low=0.0)
    atol = v.real_scalar("atol", atol, low=0.0)
    if rtol == 0.0 and atol == 0.0:
        raise ValueError("rtol and atol cannot both be 0")
    max_iter = v.integer("max_iter", max_iter, low=1)
    weight = v.real_scalar("weight", weight, low=0.0)
    relaxation = v.real_scalar("relaxation", relaxation, low=0.0, high=1.0, low_open=True)
    aero = GeneralisedAero(structure, spectra)
    mats = _PKMatrices(structure, aero, op.rotor_speed)
    n = mats.n
    if initial is None:
        p0, u0 = in_vacuo_modes(structure, op.rotor_speed)
        p0, u0 = _aero_corrected_start(mats, p0, u0)
    else:
        p0 = np.atleast_1d(np.asarray(initial, complex))
        if p0.ndim != 1 or not np.all(np.isfinite(p0)):
            raise ValueError(f"initial must be a 1-D array of finite eigenvalues, got {initial!r}")
        if initial_shapes is None:
            u0 = None
        else:
            u0 = np.asarray(initial_shapes, complex)
            if u0.shape != (n, p0.size):
                raise ValueError(f"initial_shapes must have shape ({n}, {p0.size}), got {u0.shape}")
    scale = max(float(np.max(np.abs(in_vacuo_modes(structure, op.rotor_speed)[0]))), 1e-6)
    k = p0.size
    P = np.empty(k, complex)
    U = np.empty((n, k), complex)
    its = np.empty(k, int)
    conv = np.empty(k, bool)
    for j in range(k):
        uj = None if u0 is None else u0[:, j]
        pj, uu, it, ok, why = _iterate_mode(
            mats,
            p0[j],
            uj,
            rtol=rtol,
            atol=atol,
            max_iter=max_iter,
            weight=weight,
            relaxation=relaxation,
            scale=scale,
        )
        if not ok:
            msg = (
                "left the tabulated band" if why == "above" else f"did not converge in {max_iter} iterations"
            )
            warnings.warn(
                f"pk: mode {j} (start {p0[j]:.6g} 1/s) {msg}; last root {pj:.6g} 1/s. Widen the "
                "band, give a better initial guess, or use relaxation < 1.",
                WhirlromWarning,
                stacklevel=v.user_stacklevel(),
            )
        P[j], U[:, j], its[j], conv[j] = pj, uu, it, ok
    if mats.below_band:
        warnings.warn(
            f"pk: a root fell below the tabulated band (omega_min = {mats.lo:.6g} rad/s); "
            "the spectra were evaluated at the band edge there.",
            AssumptionWarning,
            stacklevel=v.user_stacklevel(),
        )
    _warn_duplicates(P, U, "pk")
    U = _normalise(U)
    labels, sigma = _labels(structure, P, U, mats)
    return _modes(structure, P, U, labels, "pk", sigma=sigma,
                  diagnostics={"iterations": its, "converged": conv})


def _aero_corrected_start(mats: _PKMatrices, p0: np.ndarray, u0: np.ndarray):
    """Starting roots of the pk iterations: the roots of the pk matrix at the mean in-vacuo
    frequency assigned one-to-one to the in-vacuo roots by eigenvalue distance.

    In vacuo, a pylon whose gyroscopic coupling is carried by the propeller model (blades
    with mass) has two identical roots, so the in-vacuo guesses cannot tell the whirl modes
    apart; one aerodynamic-and-inertial evaluation of the spectra splits them.
    """
    from scipy.optimize import linear_sum_assignment

    w0 = float(np.clip(np.mean(np.abs(p0.imag)), mats.lo, mats.hi))
    lam, V = scipy.linalg.eig(mats.matrix(w0))
    cand = np.flatnonzero(lam.imag >= 0)
    if cand.size < p0.size:
        return p0, u0
    cost = np.abs(p0[:, None] - lam[cand][None, :])
    rows, cols = linear_sum_assignment(cost)
    order = np.empty(p0.size, int)
    order[rows] = cand[cols]
    return lam[order], V[: mats.n, order]


def _warn_duplicates(P: np.ndarray, U: np.ndarray, who: str) -> None:
    """Warn when two modes ended on the same root with the same shape (mode switching);
    repeated roots with different shapes (MAC < 0.99) are legitimate."""
    M = mac(U, U)
    for i in range(P.size):
        for j in range(i + 1, P.size):
            if abs(P[i] - P[j]) <= 1e-6 * max(abs(P[i]), abs(P[j]), 1e-12) and M[i, j] > 0.99:
                warnings.warn(
                    f"{who}: modes {i} and {j} converged to the same root {P[i]:.6g} 1/s "
                    "(mode switching); refine the sweep or pass better initial guesses.",
                    WhirlromWarning,
                    stacklevel=v.user_stacklevel(),
                )


def _modes(structure, P, U, labels, method: str, *, sigma=None, diagnostics=None, details=None) -> Modes:
    """:class:`Modes` of the structural roots ``P`` with shapes ``U`` (pk, g); ``sigma``: their
    structural shares (:mod:`whirlrom.coupling.mode_names`)."""
    rot = (np.asarray(structure.Phi, float) @ U)[4:6]
    sigma = np.ones(P.size, complex) if sigma is None else np.asarray(sigma, complex)
    return Modes(eigenvalues=P, shapes=U, labels=labels, participation=np.clip(sigma.real, 0.0, 1.0),
                 whirl_ratio=whirl_ratio(rot[0], rot[1], P), indices=np.arange(P.size),
                 dofs=tuple(structure.dofs), method=method,
                 diagnostics={**(diagnostics or {}), "structural_share": sigma}, details=details or {})


def _labels(structure, P: np.ndarray, U: np.ndarray, mats: StructuralMatrices):
    """Names of the roots by the rule every method shares, and their structural shares.

    The share of root ``p`` (shape ``r``) is evaluated on the first-order expansion of the
    characteristic matrix about ``i w``, ``w = Im p`` (what the g-method solves exactly and the
    pk root approximates): ``T(p) = M p^2 + D p + K (1 + i g) - Q(w) - (p - i w) Q_s(w)``,
    ``T'(p) = 2 p M + D - Q_s(w)`` with ``Q_s = dQ/ds = -i dQ/dw``.
    """
    M, D, K, g, aero = mats.M, mats.D, mats.K, mats.g, mats.aero
    lo, hi = aero.band

    def at(p):
        w = min(max(abs(p.imag), lo), hi)
        Q = aero.Q([w])[0]
        Qs = -1j * aero.dQ_domega([w])[0]
        return w, Q, Qs

    def T_of(p):
        w, Q, Qs = at(p)
        return M * p**2 + D * p + K * (1.0 + 1j * g * np.sign(p.imag)) - Q - (p - 1j * w) * Qs

    def dT_of(p):
        return 2.0 * p * M + D - at(p)[2]

    sigma, dof = mode_names.shares_from_characteristic(P, U, T_of, dT_of, lambda p: 2.0 * p * M + D)
    return mode_names.structural_labels(P, U, sigma, dof, structure), sigma


@dataclass(frozen=True, eq=False)
class PKSweepResult:
    """pk roots along a sequence of operating points, modes in consistent columns.

    Parameters
    ----------
    steps : sequence of Modes
        The pk result of every step (:func:`pk_solve`), modes in the same order.

    Attributes
    ----------
    eigenvalues : ndarray, complex, shape (n_steps, n_modes)
        Roots, 1/s.
    shapes : ndarray, complex, shape (n_steps, n, n_modes)
        Structural mode shapes.
    labels : tuple of tuple of str
        Labels per step.
    converged : ndarray of bool, shape (n_steps, n_modes)
        Whether each root converged.
    """

    steps: tuple

    def __post_init__(self):
        object.__setattr__(self, "steps", tuple(self.steps))

    @property
    def eigenvalues(self) -> np.ndarray:
        """Roots per step and mode, 1/s, (n_steps, n_modes)."""
        return self._stack(lambda r: r.eigenvalues)

    @property
    def shapes(self) -> np.ndarray:
        """Structural shapes per step, (n_steps, n, n_modes)."""
        return self._stack(lambda r: r.shapes)

    @property
    def frequency_hz(self) -> np.ndarray:
        """Damped frequencies, Hz, (n_steps, n_modes)."""
        return self._stack(lambda r: r.frequency_hz)

    @property
    def damping_ratio(self) -> np.ndarray:
        """Damping ratios, (n_steps, n_modes)."""
        return self._stack(lambda r: r.damping_ratio)

    @property
    def g(self) -> np.ndarray:
        """``2 Re p / |Im p|``, (n_steps, n_modes)."""
        return self._stack(lambda r: r.g)

    @property
    def iterations(self) -> np.ndarray:
        """pk iterations, (n_steps, n_modes)."""
        return self._stack(lambda r: r.diagnostics["iterations"])

    @property
    def converged(self) -> np.ndarray:
        """Convergence flags, (n_steps, n_modes)."""
        return self._stack(lambda r: r.diagnostics["converged"])

    @property
    def labels(self) -> tuple[tuple[str, ...], ...]:
        """Labels per step."""
        return tuple(r.labels for r in self.steps)

    def _stack(self, get) -> np.ndarray:
        return v.frozen_array(np.stack([get(r) for r in self.steps]), None, copy=False)


def pk_sweep(
    structure, spectra: Sequence, ops: Sequence[OperatingPoint] | None = None, *, initial=None, **kwargs
) -> PKSweepResult:
    """pk-method along a sweep with continuation (previous roots start the next step).

    Parameters
    ----------
    structure : Structure
        Structure of every step.
    spectra : sequence of FrequencyResponse
        One hub model (tabulated spectra or model) per operating point.
    ops : sequence of OperatingPoint, optional
        Operating points (same length as ``spectra``); default: each spectrum's own
        ``operating_point``.
    initial : array_like, complex, optional
        Starting eigenvalues at the first step (default: in-vacuo roots).
    **kwargs
        Passed to :func:`pk_solve` (rtol, atol, max_iter, weight, relaxation).

    Returns
    -------
    PKSweepResult
    """
    if ops is None:
        ops = [operating_point_of(tm, None) for tm in spectra]
    if len(spectra) != len(ops) or len(ops) == 0:
        raise ValueError(
            f"spectra and ops must be non-empty and of equal length, got {len(spectra)} and {len(ops)}"
        )
    results = []
    p0, u0 = initial, None
    for tm, op in zip(spectra, ops, strict=True):
        r = pk_solve(structure, tm, op, initial=p0, initial_shapes=u0, **kwargs)
        results.append(r)
        p0, u0 = r.eigenvalues, r.shapes
    return PKSweepResult(steps=tuple(results))
