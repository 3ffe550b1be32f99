"""pk-method on tabulated hub spectra (dimensional form).

The flutter equation of a structure with hub mode shapes ``Phi`` and the propeller's hub
transfer matrix ``H(s)`` (DESIGN.md Eq. 3) is

    [M p^2 + D(Omega) p + K (1 + i g) - Q(p)] u = 0,   Q(s) = Phi_out^T H(s) Phi_in.

``H`` is known only on the imaginary axis, tabulated. At a trial frequency ``w`` the pk-method
(Hassig 1971; METHODS.md section 3) splits ``Q(i w) = Q_R + i Q_I`` and approximates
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
from typing import Protocol, runtime_checkable

import numpy as np
import scipy.linalg

from .. import _eigen
from .. import _validation as v
from .._threads import blas_confined
from ..coupling.coupled_system import connect_hub, label_modes, participation
from ..propeller import OperatingPoint
from ..structure import check_structure
from ..warnings import AssumptionWarning, WhirlromWarning
from .tracking import assignment_cost, mac

__all__ = [
    "TabulatedSpectra",
    "GeneralisedAero",
    "generalised_aero_matrix",
    "PKResult",
    "PKSweepResult",
    "pk_solve",
    "pk_sweep",
    "in_vacuo_modes",
]

logger = logging.getLogger(__name__)


@runtime_checkable
class TabulatedSpectra(Protocol):
    """What the frequency-domain solvers need from a tabulated hub transfer matrix.

    Attributes
    ----------
    omega : ndarray, shape (n_freq,)
        Angular frequencies, rad/s, increasing.
    H : ndarray, complex, shape (n_freq, n_out, n_in)
        ``H[k, i, j] = dF_i / dX_j`` at ``omega[k]``.
    inputs : tuple of str
        Hub DOF labels of the columns.
    outputs : tuple of str
        Load labels of the rows.
    """

    omega: np.ndarray
    H: np.ndarray
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]

    def at(self, omega) -> np.ndarray:
        """Interpolated ``H[len(omega), n_out, n_in]`` at angular frequencies ``omega``."""
        ...


def operating_point_of(spectra, op) -> OperatingPoint:
    """``op``, or the spectra's own ``operating_point`` when ``op`` is None."""
    if op is None:
        op = getattr(spectra, "operating_point", None)
        if op is None:
            raise ValueError("op is required: the spectra carry no operating_point")
    if not isinstance(op, OperatingPoint):
        raise TypeError(f"op must be a whirlrom.OperatingPoint, got {type(op).__name__}")
    return op


class GeneralisedAero:
    """Generalised aerodynamic matrix ``Q(i w) = Phi_out^T H(i w) Phi_in`` of tabulated spectra.

    Parameters
    ----------
    structure : Structure
        Provides the hub mode shapes ``Phi[6, n]``; the same label checks as
        :class:`whirlrom.coupling.CoupledSystem` apply (:func:`whirlrom.coupling.connect_hub`).
    spectra : TabulatedSpectra
        Tabulated hub transfer matrix (``.omega``, ``.H``, ``.inputs``, ``.outputs``,
        ``.at(omega)``).
    """

    def __init__(self, structure, spectra):
        check_structure(structure)
        for attr in ("omega", "H", "inputs", "outputs", "at"):
            if not hasattr(spectra, attr):
                raise TypeError(
                    f"spectra must provide {attr!r} (omega, H, inputs, outputs, at(omega)), "
                    f"got {type(spectra).__name__}"
                )
        omega = v.omega_array("spectra.omega", spectra.omega)
        if omega.size < 2 or np.any(np.diff(omega) <= 0):
            raise ValueError(
                "spectra.omega must be strictly increasing with at least 2 samples "
                f"(rad/s), got {omega.size} samples"
            )
        if omega[0] < 0:
            raise ValueError(f"spectra.omega must be >= 0 rad/s, got omega[0] = {omega[0]}")
        H = np.asarray(spectra.H)
        shape = (omega.size, len(spectra.outputs), len(spectra.inputs))
        if H.shape != shape:
            raise ValueError(f"spectra.H must have shape (n_freq, n_out, n_in) = {shape}, got {H.shape}")
        self.structure = structure
        self.spectra = spectra
        self.omega = omega
        self.connection = connect_hub(
            np.asarray(structure.Phi, float), spectra.inputs, spectra.outputs, model="spectra"
        )

    @property
    def band(self) -> tuple[float, float]:
        """Tabulated band ``(omega_min, omega_max)``, rad/s."""
        return float(self.omega[0]), float(self.omega[-1])

    def Q(self, omega) -> np.ndarray:
        """``Q[len(omega), n, n]`` at angular frequencies ``omega`` (rad/s, inside the band)."""
        w = np.atleast_1d(np.asarray(omega, float))
        H = np.asarray(self.spectra.at(w))
        if H.shape[0] != w.size:
            raise ValueError(f"spectra.at returned shape {H.shape} for {w.size} frequencies")
        return self.connection.generalised(H.astype(complex))

    def _spacing(self, w: np.ndarray) -> np.ndarray:
        """Local table spacing at ``w`` (rad/s): the finite-difference step."""
        idx = np.clip(np.searchsorted(self.omega, w), 1, self.omega.size - 1)
        return self.omega[idx] - self.omega[idx - 1]

    def dQ_domega(self, omega) -> np.ndarray:
        """``dQ/dw[len(omega), n, n]`` (per rad/s) by central differences of the interpolant.

        The step is the local table spacing, one-sided at the band edges; exact for spectra
        linear in ``w`` (e.g. quasi-steady ``K + i w D``).
        """
        w = np.atleast_1d(np.asarray(omega, float))
        h = self._spacing(w)
        lo, hi = self.band
        wp = np.minimum(w + h, hi)
        wm = w - h
        # A real system has Q(-i w) = conj Q(i w): below a band that starts at 0 the stencil
        # is mirrored, so that dQ/dw(0) = i Im Q(i h) / h is purely imaginary as it must be.
        mirror = (wm < lo) & (lo == 0.0)
        wm = np.where(mirror, wm, np.maximum(wm, lo))
        Qp = self.Q(wp)
        Qm = self.Q(np.abs(wm))
        Qm = np.where(mirror[:, None, None], Qm.conj(), Qm)
        return (Qp - Qm) / (wp - wm)[:, None, None]


def generalised_aero_matrix(structure, spectra, omega=None) -> np.ndarray:
    """``Q[n_freq, n, n] = Phi_out^T H(i w) Phi_in`` (N m/rad-like, generalised units).

    Parameters
    ----------
    structure : Structure
        Structure with hub mode shapes ``Phi[6, n]``.
    spectra : TabulatedSpectra
        Tabulated hub transfer matrix.
    omega : array_like, optional
        Angular frequencies, rad/s (default: the tabulated ``spectra.omega``).
    """
    ga = GeneralisedAero(structure, spectra)
    if omega is None:
        return ga.connection.generalised(np.asarray(spectra.H, complex))
    return ga.Q(v.omega_array("omega", omega))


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


@dataclass(frozen=True, eq=False)
class PKResult:
    """Converged pk roots, one per tracked structural mode.

    Attributes
    ----------
    eigenvalues : ndarray, complex, shape (k,)
        ``p``, 1/s.
    frequency_hz : ndarray, shape (k,)
        ``Im p / (2 pi)``, Hz.
    damping_ratio : ndarray, shape (k,)
        ``-Re p / |p|`` (positive = stable).
    g : ndarray, shape (k,)
        ``2 Re p / |Im p|`` (V-g convention, positive = unstable; +-inf for aperiodic roots).
    iterations : ndarray of int, shape (k,)
    converged : ndarray of bool, shape (k,)
    eigenvectors : ndarray, complex, shape (n, k)
        Mode shapes ``u`` (largest component 1).
    labels : tuple of str
        Mode names (whirl sense for Pylon2DOF, dominant DOF otherwise).
    """

    eigenvalues: np.ndarray
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    g: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray
    eigenvectors: np.ndarray
    labels: tuple[str, ...]

    @property
    def omega(self) -> np.ndarray:
        """``Im p``, rad/s."""
        return self.eigenvalues.imag


def _g_of(p: np.ndarray) -> np.ndarray:
    p = np.asarray(p, complex)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = 2.0 * p.real / np.abs(p.imag)
    g = np.where(np.isnan(g), 0.0, g)
    return g


def _normalise(u: np.ndarray) -> np.ndarray:
    k = np.argmax(np.abs(u), axis=0)
    ref = u[k, np.arange(u.shape[1])]
    return u / np.where(np.abs(ref) > 0, ref, 1.0)


class _StructuralMatrices:
    """``M``, ``K``, ``D(rotor_speed)`` (float arrays, (n, n)) and the hysteretic ``g`` of a
    structure at one rotor speed (rad/s), with the generalised aerodynamics ``aero``: what the
    frequency-domain solvers (pk, g, cFRF) assemble their matrices from."""

    def __init__(self, structure, aero: GeneralisedAero, rotor_speed: float):
        self.M = np.asarray(structure.M, float)
        self.K = np.asarray(structure.K, float)
        self.D = np.asarray(structure.D(rotor_speed), float)
        self.g = float(getattr(structure, "structural_damping", 0.0))
        self.aero = aero
        self.n = self.M.shape[0]


class _PKMatrices(_StructuralMatrices):
    """Builds the pk state matrix at a trial frequency (shared by the iterations)."""

    def __init__(self, structure, aero: GeneralisedAero, rotor_speed: float):
        super().__init__(structure, aero, rotor_speed)
        lo, hi = aero.band
        self.lo, self.hi = lo, hi
        # below this frequency Q_I / w is replaced by its limit dQ_I/dw (w -> 0)
        self.w_tiny = 1e-9 * hi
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
) -> PKResult:
    """pk-method at one operating point, for every structural mode.

    Parameters
    ----------
    structure : Structure
        ``Pylon2DOF``, ``ModalStructure`` or any object of the structure protocol.
    spectra : TabulatedSpectra
        Hub transfer matrix tabulated at this operating point (``omega`` in rad/s).
    op : OperatingPoint, optional
        Operating point of the spectra; ``op.rotor_speed`` (rad/s) sets ``G(Omega)``.
        Default: ``spectra.operating_point`` (as carried by a ``TransferMatrix``).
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
    PKResult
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
                stacklevel=2,
            )
        P[j], U[:, j], its[j], conv[j] = pj, uu, it, ok
    if mats.below_band:
        warnings.warn(
            f"pk: a root fell below the tabulated band (omega_min = {mats.lo:.6g} rad/s); "
            "the spectra were evaluated at the band edge there.",
            AssumptionWarning,
            stacklevel=2,
        )
    _warn_duplicates(P, U, "pk")
    U = _normalise(U)
    labels = _labels(structure, P, U, mats)
    return PKResult(
        eigenvalues=P,
        frequency_hz=_eigen.frequency_hz(P),
        damping_ratio=_eigen.damping_ratio(P),
        g=_g_of(P),
        iterations=its,
        converged=conv,
        eigenvectors=U,
        labels=labels,
    )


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
                    stacklevel=3,
                )


def _labels(structure, P: np.ndarray, U: np.ndarray, mats: _PKMatrices) -> tuple[str, ...]:
    """Labels from the participation factors of each root in its own pk matrix."""
    n = mats.n
    Phi = np.asarray(structure.Phi, float)
    parts = np.empty((2 * n, P.size))
    for j, p in enumerate(P):
        lam, V = scipy.linalg.eig(mats.matrix(max(p.imag, 0.0)))
        # the shape decides between repeated roots (e.g. isotropic pylon at rest)
        i = int(np.argmin(assignment_cost([p], U[:, j : j + 1], lam, V[:n], weight=1.0)[0]))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", AssumptionWarning)
            parts[:, j] = participation(V)[:, i]
    rot = (Phi @ U)[4:6]
    return label_modes(
        P, parts, tuple(structure.dofs), rot, whirl_labels=bool(getattr(structure, "whirl_labels", False))
    )


@dataclass(frozen=True, eq=False)
class PKSweepResult:
    """pk roots along a sequence of operating points, modes in consistent columns.

    Attributes
    ----------
    eigenvalues : ndarray, complex, shape (n_steps, n_modes)
    frequency_hz, damping_ratio, g : ndarray, shape (n_steps, n_modes)
    iterations : ndarray of int, shape (n_steps, n_modes)
    converged : ndarray of bool, shape (n_steps, n_modes)
    eigenvectors : ndarray, complex, shape (n_steps, n, n_modes)
    labels : tuple of tuple of str
        Labels per step.
    """

    eigenvalues: np.ndarray
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    g: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray
    eigenvectors: np.ndarray
    labels: tuple[tuple[str, ...], ...]


def pk_sweep(
    structure, spectra: Sequence, ops: Sequence[OperatingPoint] | None = None, *, initial=None, **kwargs
) -> PKSweepResult:
    """pk-method along a sweep with continuation (previous roots start the next step).

    Parameters
    ----------
    structure : Structure
    spectra : sequence of TabulatedSpectra
        One tabulated hub transfer matrix per operating point.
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
        p0, u0 = r.eigenvalues, r.eigenvectors
    stack = lambda name: np.stack([getattr(r, name) for r in results])  # noqa: E731
    return PKSweepResult(
        eigenvalues=stack("eigenvalues"),
        frequency_hz=stack("frequency_hz"),
        damping_ratio=stack("damping_ratio"),
        g=stack("g"),
        iterations=stack("iterations"),
        converged=stack("converged"),
        eigenvectors=stack("eigenvectors"),
        labels=tuple(r.labels for r in results),
    )
