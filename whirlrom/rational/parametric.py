"""Parametric ROMs over the rotor speed on a constant-advance-ratio line.

``docs/parametric.md`` derives the similarity law and the interpolation; in short:

Similarity (exact for rigid blades, massless or with mass)
---------------------------------------------------------
At constant advance ratio ``J = V / (Omega R)`` and constant density, the strip models of
:mod:`whirlrom.model` written in the rotor's time ``tau = Omega t`` do not depend on ``Omega``:
every velocity is ``Omega`` times a function of the geometry, the states and their
``tau``-derivatives; Wagner's time constants ``c / (2 W)`` are ``1 / Omega`` times a constant;
aerodynamic, inertial, centrifugal, Coriolis and gyroscopic loads are all ``Omega^2`` times
``tau``-quantities. Hence ``F(t) = Omega^2 F_hat(tau)`` for hub motion ``X(t) = X_hat(tau)``
and

    H(s; Omega) = k^2 H(s / k; Omega_0),    k = Omega / Omega_0,

which for a state space ``(A, B0, B1, B2, C, D0, D1, D2)`` is the exact map
``A -> k A``, ``B0 -> k^3 B0``, ``B1 -> k^2 B1``, ``B2 -> k B2``, ``D0 -> k^2 D0``,
``D1 -> k D1`` (:func:`scale_to_speed`, :class:`SimilarityROM`). A hinge spring (a moment
that does not grow with ``Omega^2``) or hinge damper breaks it; profile drag with a constant
drag coefficient does not.

Flap blades: rational interpolation in the spring parameter
-----------------------------------------------------------
With a flap spring the ``tau``-frame model depends on one number, ``kappa = (Omega_0 /
Omega)^2`` (the spring's stiffness over the centrifugal one). It enters the ``tau``-frame state
matrix affinely and through the blades' flap coordinates only, so that at a fixed scaled
frequency ``s_hat = s / Omega`` the scaled transfer ``H_hat = H / Omega^2`` is, by the
Sherman-Morrison-Woodbury formula, a rational function of ``kappa`` with a denominator common
to the entries of one symmetry class: of degree 2 for the columns of the cyclic hub DOFs
``y, z, theta, psi`` (the two cyclic flap coordinates), of degree 1 for the collective ones
``x, phi``, about a trim that does not move with ``kappa`` (windmilling).
:class:`InterpolatedROM` evaluates the node ROMs at the target's scaled frequencies and
interpolates ``H_hat`` in ``kappa`` by such a rational function (degree (2, 2) from the five
nearest nodes; lower degrees with fewer), estimates the error by the difference to the
interpolant from another five of the six nearest nodes, and fits a ROM to the interpolated
spectra where a state space is needed (:meth:`InterpolatedROM.at`).
:func:`build_parametric_rom` places the nodes adaptively: a rotor speed is identified only
where the estimate exceeds the tolerance.
"""

from __future__ import annotations

import logging
import math
import warnings
from collections.abc import Callable, Sequence

import numpy as np

from .. import _validation as v
from ..hub_model import HubStateSpace
from ..propeller import OperatingPoint
from ..transfer_matrix import TransferMatrix
from ..warnings import FitWarning, WhirlromWarning
from .propeller_rom import PropellerROM
from .thinning import sample_stride, thinned_fit

__all__ = [
    "scale_to_speed",
    "SimilarityROM",
    "InterpolatedROM",
    "build_parametric_rom",
    "spring_parameter",
    "scaled_operating_point",
    "similarity_powers",
    "SIMILARITY_POWERS",
]

log = logging.getLogger(__name__)

_MAX_NODES_USED = 5  # nodes of one interpolant: degree (2, 2) is exact for the flap spring
_SIGNIFICANT = 1e-6  # entries below this fraction of the largest do not set the denominator
# relative SVD threshold of the residues of :meth:`InterpolatedROM.at`: above the noise of
# interpolated spectra (1e-6..1e-5), whose ranks would otherwise become ghost copies of poles
_REALISATION_RANK_TOL = 1e-5


SIMILARITY_POWERS = {"A": 1, "B": (3, 2, 1), "C": 0, "D": (2, 1, 0)}
"""Powers of ``k = Omega / Omega_0`` in the similarity map of a hub state space
``(A, B0, B1, B2, C, D0, D1, D2)`` (module notes): the one statement of the law that
:func:`scale_to_speed` and the design package's rotor-speed derivative
(``d/dOmega k^n = n k^(n-1) / Omega_0``) both use."""


def similarity_powers(matrix: str) -> np.ndarray:
    """The powers ``SIMILARITY_POWERS[matrix]`` as an array that multiplies the matrix: a
    scalar for ``A``, ``C``; shape (3, 1, 1) for the stacked ``B``, ``D``. The map is
    ``X -> k**powers * X``; its rotor-speed derivative at ``Omega`` is ``powers / Omega * X``.

    Parameters
    ----------
    matrix : {'A', 'B', 'C', 'D'}
        Which matrix.
    """
    powers = np.asarray(SIMILARITY_POWERS[matrix], float)
    return powers[:, None, None] if powers.ndim else powers


def scaled_operating_point(op: OperatingPoint, rotor_speed: float) -> OperatingPoint:
    """The point of ``op``'s constant-advance-ratio line at ``rotor_speed`` (same density).

    Parameters
    ----------
    op : OperatingPoint
        A point of the line (``rotor_speed > 0``).
    rotor_speed : float
        rad/s, > 0.
    """
    if not isinstance(op, OperatingPoint):
        raise TypeError(f"op must be a whirlrom.OperatingPoint, got {type(op).__name__}")
    if op.rotor_speed <= 0:
        raise ValueError(
            f"op.rotor_speed must be > 0 for a constant-advance-ratio line, got {op.rotor_speed!r}"
        )
    om = v.real_scalar("rotor_speed", rotor_speed, low=0.0, low_open=True)
    return OperatingPoint(airspeed=op.airspeed * om / op.rotor_speed, rotor_speed=om, density=op.density)


def _reference_op(model) -> OperatingPoint:
    op = getattr(model, "operating_point", None)
    if op is None:
        op = getattr(model, "op", None)
    if not isinstance(op, OperatingPoint):
        raise ValueError(
            f"{type(model).__name__} has no operating point: similarity scaling needs the "
            "rotor speed it belongs to"
        )
    return op


def scale_to_speed(model, rotor_speed: float):
    """The model at another rotor speed of its constant-advance-ratio line, by similarity.

    Exact for propeller models that the similarity law covers (rigid blades, massless or with
    mass; module notes): ``H(s; Omega) = k^2 H(s / k; Omega_0)``, ``k = Omega / Omega_0``.

    Parameters
    ----------
    model : PropellerROM, HubStateSpace or TransferMatrix
        A hub model with an operating point (``operating_point`` or, for a linearised
        propeller, ``op``) at ``Omega_0 > 0``.
    rotor_speed : float
        Target rotor speed Omega, rad/s (> 0). The airspeed follows at the same advance ratio.

    Returns
    -------
    PropellerROM, HubStateSpace or TransferMatrix
        Same kind (a linearised propeller comes back as a plain :class:`HubStateSpace` with its
        labels). A ROM: ``A -> k A``, ``B -> k^3 B``, ``D0, D1, D2 -> k^2 D0, k D1, D2``,
        poles ``k p``, residues ``k^3 R``. Spectra: the samples move to ``k omega`` (and a
        window ``a`` to ``k a``), the values become ``k^2 H``.
    """
    op0 = _reference_op(model)
    op = scaled_operating_point(op0, rotor_speed)
    k = op.rotor_speed / op0.rotor_speed
    if isinstance(model, PropellerROM):
        # a ROM keeps only B0 (its B1 = B2 = 0): B -> k^3 B
        D = np.asarray(model.D) * k ** similarity_powers("D")
        prov = dict(model.provenance or {})
        prov["similarity"] = {"from_rotor_speed": op0.rotor_speed, "factor": k}
        return PropellerROM(
            A=k ** similarity_powers("A") * np.asarray(model.A),
            B=k ** similarity_powers("B")[0] * np.asarray(model.B),
            C=np.asarray(model.C),
            D=D,
            inputs=model.inputs,
            outputs=model.outputs,
            poles=k * np.asarray(model.poles),
            residues=k**3 * np.asarray(model.residues),
            pole_states=np.asarray(model.pole_states),
            operating_point=op,
            provenance=prov,
            error=None,
        )
    if isinstance(model, TransferMatrix):
        prov = dict(model.provenance or {})
        if "exponential_window" in prov:
            prov["exponential_window"] = k * float(prov["exponential_window"] or 0.0)
        prov["similarity"] = {"from_rotor_speed": op0.rotor_speed, "factor": k}
        return TransferMatrix(
            k * np.asarray(model.omega),
            k**2 * np.asarray(model.H),
            outputs=model.outputs,
            inputs=model.inputs,
            operating_point=op,
            provenance=prov,
        )
    if isinstance(model, HubStateSpace):
        B = np.asarray(model.B) * k ** similarity_powers("B")
        D = np.asarray(model.D) * k ** similarity_powers("D")
        return HubStateSpace(
            k ** similarity_powers("A") * np.asarray(model.A),
            B,
            np.asarray(model.C),
            D,
            inputs=model.inputs,
            outputs=model.outputs,
            states=model.states,
            mode_namer=model.mode_namer,
        )
    raise TypeError(
        f"model must be a PropellerROM, HubStateSpace or TransferMatrix, got {type(model).__name__}"
    )


def _transfer_and_derivative(model, s: np.ndarray):
    """``H(s)`` and ``dH/ds`` (both ``[n_s, p, m]``) of a state-space hub model."""
    if isinstance(model, PropellerROM):
        A, Bp, C = np.asarray(model.A), np.asarray(model.B), np.asarray(model.C)
        Dp, D1p, D2 = np.asarray(model.D)
    else:
        A, Bp, C, Dp, D1p, D2 = model.proper_part()
    n = A.shape[0]
    s = np.atleast_1d(np.asarray(s, complex))
    p, m = C.shape[0], Bp.shape[1]
    if n:
        M = s[:, None, None] * np.eye(n)[None] - A[None]
        X = np.linalg.solve(M, np.broadcast_to(Bp, (s.size, n, m)))  # (sI - A)^-1 B
        Y = np.linalg.solve(M, X)  # (sI - A)^-2 B
        H = C @ X
        dH = -(C @ Y)
    else:
        H = np.zeros((s.size, p, m), complex)
        dH = np.zeros((s.size, p, m), complex)
    H = H + Dp + s[:, None, None] * D1p + (s**2)[:, None, None] * D2
    dH = dH + D1p + 2.0 * s[:, None, None] * D2
    return H, dH


class SimilarityROM:
    """Exact parametric ROM over the rotor speed from one ROM (rigid blades).

    Parameters
    ----------
    rom : PropellerROM
        ROM at ``Omega_0 = rom.operating_point.rotor_speed``; the family is its similarity
        image (module notes) on the constant-advance-ratio line at the same density.

    Notes
    -----
    Identify the reference at the *lowest* rotor speed of interest: ``H(i omega; Omega)``
    needs the reference at ``omega Omega_0 / Omega``, inside its identified band for every
    ``Omega >= Omega_0``.
    """

    def __init__(self, rom: PropellerROM):
        if not isinstance(rom, PropellerROM):
            raise TypeError(f"rom must be a PropellerROM, got {type(rom).__name__}")
        self.reference = rom
        self.operating_point = _reference_op(rom)
        self.inputs, self.outputs = rom.inputs, rom.outputs

    def __repr__(self) -> str:
        return (
            f"SimilarityROM(reference at {self.operating_point.rotor_speed:.6g} rad/s, "
            f"{self.reference.n_states} states)"
        )

    @property
    def rotor_speed_range(self) -> tuple[float, float]:
        """Rotor speeds where the family is valid, rad/s: any (the law is exact)."""
        return (0.0, math.inf)

    def _k(self, rotor_speed) -> float:
        om = v.real_scalar("rotor_speed", rotor_speed, low=0.0, low_open=True)
        return om / self.operating_point.rotor_speed

    def at(self, rotor_speed: float) -> PropellerROM:
        """The ROM at ``rotor_speed`` (rad/s): the exact similarity image of the reference.

        Parameters
        ----------
        rotor_speed : float
            rad/s, > 0.
        """
        return scale_to_speed(self.reference, rotor_speed)

    def transfer_s(self, s, rotor_speed: float) -> np.ndarray:
        """``H[n_s, p, m]`` at complex ``s`` (1/s) and ``rotor_speed`` (rad/s).

        Parameters
        ----------
        s : array_like of complex
            Laplace variable, 1/s.
        rotor_speed : float
            rad/s, > 0.
        """
        k = self._k(rotor_speed)
        return k**2 * self.reference.transfer_s(np.atleast_1d(np.asarray(s, complex)) / k)

    def transfer(self, omega, rotor_speed: float) -> np.ndarray:
        """``H[n_freq, p, m]`` at ``s = i omega`` (``omega`` rad/s).

        Parameters
        ----------
        omega : array_like
            rad/s.
        rotor_speed : float
            rad/s, > 0.
        """
        return self.transfer_s(1j * v.real_array("omega", np.atleast_1d(omega), ndim=1), rotor_speed)

    def dtransfer_ds(self, s, rotor_speed: float) -> np.ndarray:
        """``dH/ds [n_s, p, m]`` (exact).

        Parameters
        ----------
        s : array_like of complex
            Laplace variable, 1/s.
        rotor_speed : float
            rad/s, > 0.
        """
        k = self._k(rotor_speed)
        _, dH = _transfer_and_derivative(self.reference, np.atleast_1d(np.asarray(s, complex)) / k)
        return k * dH

    def dtransfer_drotor_speed(self, s, rotor_speed: float) -> np.ndarray:
        """``dH/dOmega [n_s, p, m]`` at fixed ``s`` along the constant-advance-ratio line (exact):
        ``(2 k H_0(s/k) - s H_0'(s/k)) / Omega_0``.

        Parameters
        ----------
        s : array_like of complex
            Laplace variable, 1/s.
        rotor_speed : float
            rad/s, > 0.
        """
        k = self._k(rotor_speed)
        s = np.atleast_1d(np.asarray(s, complex))
        H0, dH0 = _transfer_and_derivative(self.reference, s / k)
        return (2.0 * k * H0 - s[:, None, None] * dH0) / self.operating_point.rotor_speed

    def error_estimate(self, rotor_speed: float, omega=None) -> float:
        """0: the law is exact for the models it applies to (module notes).

        Parameters
        ----------
        rotor_speed : float
            rad/s.
        omega : array_like, optional
            Ignored.
        """
        self._k(rotor_speed)
        return 0.0


# ------------------------------------------------------------------------------------------
# rational interpolation in the spring parameter
# ------------------------------------------------------------------------------------------
def spring_parameter(rotor_speed, reference_speed: float) -> np.ndarray:
    """``kappa = (Omega_ref / Omega)^2``: a hinge spring's stiffness over the centrifugal one,
    up to a constant (module notes).

    Parameters
    ----------
    rotor_speed : float or array_like
        rad/s.
    reference_speed : float
        rad/s.
    """
    return (reference_speed / np.asarray(rotor_speed, float)) ** 2


def _degrees(n: int) -> tuple[int, int]:
    """(numerator, denominator) degrees of the interpolant of ``n`` nodes."""
    if n <= 1:
        return 0, 0
    dq = min(2, (n - 1) // 2)
    return min(2, n - 1 - dq), dq


def _rational_in_kappa(kn: np.ndarray, Y: np.ndarray, kq: float, degrees=None) -> np.ndarray:
    """Interpolate ``Y[node, freq, entry]`` in ``kappa`` at ``kq``: per frequency a rational
    function with a denominator common to the significant entries (least squares when there
    are more nodes than the degrees need; ``degrees`` (numerator, denominator) overrides
    :func:`_degrees`: (2, 2) from four nodes leaves one equation per entry for the common
    denominator's two coefficients)."""
    n, nf, ne = Y.shape
    dn, dq = _degrees(n) if degrees is None else degrees
    if n == 1:
        return Y[0].copy()
    scale = np.abs(Y).max(axis=(0, 1))
    scale = np.where(scale > 0, scale, 1.0)
    Yn = Y / scale
    sig = scale > _SIGNIFICANT * scale.max()
    V = np.vander(kn, dn + 1, increasing=True).astype(complex)  # (n, dn+1)
    if dq:
        Qf, _ = np.linalg.qr(V, mode="complete")
        Pc = Qf[:, dn + 1 :].conj().T  # (n - dn - 1, n): annihilates the numerator polynomials
        ys = Yn[:, :, sig]  # (n, nf, ns)
        cols = [np.einsum("cn,nfe->fce", Pc, (kn**j)[:, None, None] * ys) for j in range(1, dq + 1)]
        M = np.stack(cols, axis=-1).reshape(nf, -1, dq)  # (nf, rows, dq)
        b = -np.einsum("cn,nfe->fce", Pc, ys).reshape(nf, -1)
        MH = np.conj(np.transpose(M, (0, 2, 1)))
        G = MH @ M
        rhs = (MH @ b[:, :, None])[:, :, 0]
        # a tiny Tikhonov term keeps frequencies where the data carry no kappa dependence solvable
        G = G + 1e-14 * np.trace(G, axis1=1, axis2=2)[:, None, None].real * np.eye(dq)[None] + 1e-300
        q = np.linalg.solve(G, rhs[:, :, None])[:, :, 0]  # (nf, dq)
        Qn = 1.0 + sum(q[:, j - 1][None, :] * (kn**j)[:, None] for j in range(1, dq + 1))  # (n, nf)
        Qq = 1.0 + sum(q[:, j - 1] * kq**j for j in range(1, dq + 1))  # (nf,)
    else:
        Qn = np.ones((n, nf))
        Qq = np.ones(nf)
    # numerators by least squares onto the Vandermonde basis (interpolation when square)
    coef = np.linalg.pinv(V) @ (Yn * Qn[:, :, None]).reshape(n, -1)  # (dn+1, nf*ne)
    num = (kq ** np.arange(dn + 1)) @ coef
    return (num.reshape(nf, ne) / Qq[:, None]) * scale


def _check_nodes(roms) -> tuple[PropellerROM, ...]:
    roms = tuple(roms)
    if not roms:
        raise ValueError("node_roms must hold at least one PropellerROM")
    for r in roms:
        if not isinstance(r, PropellerROM):
            raise TypeError(f"node_roms must be PropellerROMs, got {type(r).__name__}")
        _reference_op(r)
    roms = tuple(sorted(roms, key=lambda r: r.operating_point.rotor_speed))
    first = roms[0]
    for r in roms[1:]:
        if r.inputs != first.inputs or r.outputs != first.outputs:
            raise ValueError("node_roms must share their inputs and outputs")
        a, b = r.operating_point, first.operating_point
        ja, jb = a.airspeed / a.rotor_speed, b.airspeed / b.rotor_speed
        if not math.isclose(ja, jb, rel_tol=1e-9, abs_tol=1e-12):
            raise ValueError(
                "node_roms must lie on one constant-advance-ratio line (V / Omega differs: "
                f"{a.airspeed / a.rotor_speed!r} vs {b.airspeed / b.rotor_speed!r})"
            )
        if not math.isclose(a.density, b.density, rel_tol=1e-12):
            raise ValueError(f"node_roms must share the density, got {a.density!r} and {b.density!r}")
    speeds = [r.operating_point.rotor_speed for r in roms]
    if np.any(np.diff(speeds) <= 1e-12 * max(speeds)):
        raise ValueError(f"node_roms must be at distinct rotor speeds, got {speeds}")
    return roms


class InterpolatedROM:
    """Parametric ROM over the rotor speed from ROMs identified at node speeds (module notes).

    Parameters
    ----------
    node_roms : sequence of PropellerROM
        ROMs at distinct rotor speeds of one constant-advance-ratio line (same density, same
        labels).
    band_factor : float
        How far beyond its identified band a node ROM is trusted (>= 1; default 1: not at
        all). A node at ``Omega_k`` is evaluated up to ``omega_max Omega_k / Omega`` for a
        target at ``Omega`` (``omega_max`` the top of :attr:`omega`); it serves the target
        when its band reaches that far (times ``band_factor``).
        :func:`build_parametric_rom` identifies each node over ``Omega_k / Omega_min``
        times the target band, so that every node serves every target.
    omega : array_like, optional
        The target band's frequency grid, rad/s, used by :meth:`at` and
        :meth:`error_estimate` (default: ``0 .. max node band / band_factor`` with 1101
        samples).
    fit_options : dict, optional
        Keyword arguments of :func:`~whirlrom.rational.fit_rom` for :meth:`at` (default:
        ``tol=1e-5``; the order and the starting poles come from the nearest node).
    """

    def __init__(
        self,
        node_roms: Sequence[PropellerROM],
        *,
        band_factor: float = 1.0,
        omega=None,
        fit_options: dict | None = None,
    ):
        self.nodes = _check_nodes(node_roms)
        self.band_factor = v.real_scalar("band_factor", band_factor, low=1.0)
        self.inputs, self.outputs = self.nodes[0].inputs, self.nodes[0].outputs
        self.speeds = np.array([r.operating_point.rotor_speed for r in self.nodes])
        self.reference_speed = float(self.speeds[-1])
        self._op0 = self.nodes[-1].operating_point
        if omega is None:
            top = min(_band_top(r) for r in self.nodes) / self.band_factor
            omega = np.linspace(0.0, top, 1101)
        self.omega = v.frozen_array(v.real_array("omega", omega, ndim=1))
        self._tops = np.array([_band_top(r) for r in self.nodes])
        self._groups = _entry_groups(self.outputs, self.inputs)
        self.fit_options = dict(fit_options or {"tol": 1e-5})
        self._roms: dict[float, PropellerROM] = {}

    def __repr__(self) -> str:
        return (
            f"InterpolatedROM({len(self.nodes)} nodes at {', '.join(f'{x:.5g}' for x in self.speeds)} rad/s)"
        )

    @property
    def rotor_speed_range(self) -> tuple[float, float]:
        """Rotor speeds covered by the nodes, rad/s (beyond them the rational function in
        ``kappa`` extrapolates; :meth:`error_estimate` tells how well)."""
        return (float(self.speeds[0]), float(self.speeds[-1]))

    def operating_point(self, rotor_speed: float) -> OperatingPoint:
        """The operating point of the line at ``rotor_speed``.

        Parameters
        ----------
        rotor_speed : float
            rad/s, > 0.
        """
        return scaled_operating_point(self._op0, rotor_speed)

    # ---- interpolation -------------------------------------------------------------------
    def _usable(self, rotor_speed: float, n_max: int = _MAX_NODES_USED + 1) -> np.ndarray:
        """Nodes whose band covers the target band in the target's scaled frequency (a node at
        ``Omega_k`` is evaluated up to ``omega_max Omega_k / Omega``), nearest first."""
        need = self.omega[-1] * self.speeds / rotor_speed
        ok = np.flatnonzero(self._tops * self.band_factor >= need * (1 - 1e-9))
        if ok.size == 0:
            ok = np.array([0])  # below every node's reach: the lowest node, extrapolated
        dist = np.abs(np.log(self.speeds[ok] / rotor_speed))
        return ok[np.argsort(dist, kind="stable")[:n_max]]

    def _interpolate(self, s: np.ndarray, rotor_speed: float, idx: np.ndarray, degrees=None) -> np.ndarray:
        om = rotor_speed
        idx = np.sort(np.asarray(idx, int))
        p, m = len(self.outputs), len(self.inputs)
        Y = np.empty((idx.size, s.size, p * m), complex)
        for row, k in enumerate(idx):
            sk = self.speeds[k]
            Y[row] = (self.nodes[k].transfer_s(s * (sk / om)) / sk**2).reshape(s.size, -1)
        kn = spring_parameter(self.speeds[idx], self.reference_speed)
        kq = float(spring_parameter(om, self.reference_speed))
        out = np.empty((s.size, p * m), complex)
        for cols in self._groups:
            out[:, cols] = _rational_in_kappa(kn, Y[:, :, cols], kq, degrees)
        return out.reshape(s.size, p, m) * om**2

    def transfer_s(self, s, rotor_speed: float) -> np.ndarray:
        """Interpolated ``H[n_s, p, m]`` at complex ``s`` (1/s) and ``rotor_speed`` (rad/s).

        Parameters
        ----------
        s : array_like of complex
            Laplace variable, 1/s.
        rotor_speed : float
            rad/s, > 0.
        """
        om = v.real_scalar("rotor_speed", rotor_speed, low=0.0, low_open=True)
        s = np.atleast_1d(np.asarray(s, complex))
        return self._interpolate(s, om, self._usable(om)[:_MAX_NODES_USED])

    def transfer(self, omega, rotor_speed: float) -> np.ndarray:
        """Interpolated ``H[n_freq, p, m]`` at ``s = i omega`` (``omega`` rad/s).

        Parameters
        ----------
        omega : array_like
            rad/s.
        rotor_speed : float
            rad/s, > 0.
        """
        return self.transfer_s(1j * v.real_array("omega", np.atleast_1d(omega), ndim=1), rotor_speed)

    def dtransfer_ds(self, s, rotor_speed: float, *, step: float = 1e-5) -> np.ndarray:
        """``dH/ds`` by a central difference of :meth:`transfer_s` (relative step ``step``).

        Parameters
        ----------
        s : array_like of complex
            Laplace variable, 1/s.
        rotor_speed : float
            rad/s, > 0.
        step : float
            Relative step (of ``|s|``, at least ``step * rotor_speed``).
        """
        s = np.atleast_1d(np.asarray(s, complex))
        h = step * np.maximum(np.abs(s), rotor_speed)
        plus = self.transfer_s(s + h, rotor_speed)
        minus = self.transfer_s(s - h, rotor_speed)
        return (plus - minus) / (2.0 * h)[:, None, None]

    def dtransfer_drotor_speed(self, s, rotor_speed: float, *, step: float = 1e-4) -> np.ndarray:
        """``dH/dOmega`` at fixed ``s`` by a central difference of :meth:`transfer_s` (the same
        nodes on both sides, so the difference differentiates one smooth interpolant).

        Parameters
        ----------
        s : array_like of complex
            Laplace variable, 1/s.
        rotor_speed : float
            rad/s, > 0.
        step : float
            Relative step of the rotor speed.
        """
        om = v.real_scalar("rotor_speed", rotor_speed, low=0.0, low_open=True)
        s = np.atleast_1d(np.asarray(s, complex))
        idx = self._usable(om)[:_MAX_NODES_USED]
        h = step * om
        return (self._interpolate(s, om + h, idx) - self._interpolate(s, om - h, idx)) / (2.0 * h)

    def error_estimate(self, rotor_speed: float, omega=None) -> float:
        """Estimated worst-entry relative error of the interpolated spectra over ``omega``.

        The difference between two interpolants of the full degree (2, 2): from the five
        nearest usable nodes and from the six nearest without the fifth (with exactly five
        usable nodes: from the four nearest, whose common denominator rests on one equation
        per entry, so that the estimate leans to the safe side), per entry over the entry's
        largest magnitude on the grid (the accuracy measure of
        ``docs/verification.md#accuracy-measure``). At a node it is 0 (the interpolants pass
        through the node); with fewer than five usable nodes it is inf.

        Parameters
        ----------
        rotor_speed : float
            rad/s, > 0.
        omega : array_like, optional
            Grid, rad/s (default :attr:`omega`).
        """
        om = v.real_scalar("rotor_speed", rotor_speed, low=0.0, low_open=True)
        w = self.omega if omega is None else v.real_array("omega", omega, ndim=1)
        if np.any(np.isclose(self.speeds, om, rtol=1e-12, atol=0.0)):
            return 0.0
        idx = self._usable(om)
        if idx.size < _MAX_NODES_USED:
            return math.inf  # no second interpolant of full degree to compare with
        s = 1j * np.asarray(w)
        fine = self._interpolate(s, om, idx[:_MAX_NODES_USED])
        if idx.size > _MAX_NODES_USED:
            # the same degree from the other five of the six nearest nodes (the fifth swapped
            # for the sixth): two equally good interpolants, whose difference is the error's size
            coarse = self._interpolate(s, om, np.delete(idx, _MAX_NODES_USED - 1))
        else:
            coarse = self._interpolate(s, om, idx[: _MAX_NODES_USED - 1], degrees=(2, 2))
        from .accuracy import error_scales

        scale = error_scales(fine, self.outputs, self.inputs)[0]
        return float((np.abs(fine - coarse).max(axis=0) / scale).max())

    # ---- state space ---------------------------------------------------------------------
    def spectra(self, rotor_speed: float, omega=None) -> TransferMatrix:
        """Interpolated spectra on ``omega`` (default :attr:`omega`) as a TransferMatrix.

        Parameters
        ----------
        rotor_speed : float
            rad/s, > 0.
        omega : array_like, optional
            rad/s.
        """
        w = self.omega if omega is None else v.real_array("omega", omega, ndim=1)
        om = v.real_scalar("rotor_speed", rotor_speed, low=0.0, low_open=True)
        prov = {
            "method": "interpolated",
            "node_rotor_speeds": tuple(float(x) for x in self.speeds),
            "band_factor": self.band_factor,
        }
        return TransferMatrix(
            w,
            self.transfer(w, om),
            outputs=self.outputs,
            inputs=self.inputs,
            operating_point=self.operating_point(om),
            provenance=prov,
        )

    def at(self, rotor_speed: float) -> PropellerROM:
        """A ROM of the interpolated spectra at ``rotor_speed`` (cached per speed).

        Vector fitting of the interpolated spectra over :attr:`omega` (at a node: of the
        node ROM's spectra; on every few samples, checked between them:
        :func:`~whirlrom.rational.thinning.thinned_fit`), with the nearest node's order and
        its poles (scaled to the target speed) as the start, realised with a relative rank
        threshold of 1e-5 (the residues' noise ranks dropped: no ghost copies of a pole in
        a coupled eigenproblem; the truncation costs about 2e-5 on the reference flap
        spectra, far below the interpolation tolerance), stable poles when the nodes are
        stable.

        Parameters
        ----------
        rotor_speed : float
            rad/s, > 0.
        """
        from .rom import fit_rom

        om = v.real_scalar("rotor_speed", rotor_speed, low=0.0, low_open=True)
        key = float(om)
        rom = self._roms.get(key)
        if rom is None:
            k = int(np.argmin(np.abs(np.log(self.speeds / om))))
            near = self.nodes[k]
            start = np.asarray(near.poles) * (om / self.speeds[k])
            opts = dict(self.fit_options)
            fit_opts = dict(opts.pop("fit_options", {}) or {})
            fit_opts.setdefault("initial_poles", start)
            fit_opts.setdefault("n_iter_max", 8)  # from the neighbour's poles VF settles in a few steps
            opts.setdefault("n_poles", int(near.n_poles))
            opts.setdefault("rank_tol", _REALISATION_RANK_TOL)
            # stable nodes: a pole the fit moves into the right half plane is spurious
            opts.setdefault("stable", all(r.is_stable for r in self.nodes))
            w = self.omega

            def fit(tm):
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", FitWarning)
                    return fit_rom(tm, fit_options=fit_opts, **opts)

            # the interpolated spectra on a thinned grid, checked between (module thinning)
            rom = thinned_fit(lambda idx: self.spectra(om, w[idx]), w.size, sample_stride(w, start), fit)
            self._roms[key] = rom
        return rom

    def with_nodes(self, roms: Sequence[PropellerROM]) -> InterpolatedROM:
        """A new model with ``roms`` added to the nodes (same settings).

        Parameters
        ----------
        roms : sequence of PropellerROM
            Further node ROMs on the same line.
        """
        return InterpolatedROM(
            list(self.nodes) + list(roms),
            band_factor=self.band_factor,
            omega=self.omega,
            fit_options=self.fit_options,
        )


def _entry_groups(outputs, inputs) -> list[np.ndarray]:
    """Flat entry indices (row-major ``(p, m)``) grouped by the kind of their input: cyclic hub
    DOFs (``y, z, theta, psi``: the cyclic flap coordinates, a denominator of degree 2 in
    ``kappa``), collective ones (``x, phi``: the collective flap coordinate) and any other
    input (its own group). Each group gets its own common denominator."""
    kinds = {"y": "cyclic", "z": "cyclic", "theta": "cyclic", "psi": "cyclic", "x": "collective",
             "phi": "collective"}
    p, m = len(outputs), len(inputs)
    groups: dict[str, list[int]] = {}
    for j, dof in enumerate(inputs):
        groups.setdefault(kinds.get(dof, dof), []).extend(i * m + j for i in range(p))
    return [np.asarray(sorted(g), int) for g in groups.values()]


def _band_top(rom: PropellerROM) -> float:
    src = (rom.provenance or {}).get("source", {}) or {}
    band = src.get("band_hz") if hasattr(src, "get") else None
    if band is not None:
        return 2.0 * math.pi * float(band[1])
    return 2.0 * math.pi * 90.0


def build_parametric_rom(
    compute_nodes: Callable[[list[float]], list[PropellerROM]],
    rotor_speeds,
    *,
    tol: float = 1e-3,
    band_factor: float = 1.0,
    omega=None,
    n_initial: int = 5,
    max_nodes: int = 12,
    fit_options: dict | None = None,
    nodes: Sequence[PropellerROM] = (),
) -> InterpolatedROM:
    """An :class:`InterpolatedROM` over ``rotor_speeds`` with nodes placed where needed.

    Starts from ``n_initial`` nodes at the centres of geometric cells over the range of
    ``rotor_speeds`` (five is the least with an error estimate, six give the estimate of two
    equal interpolants; the first is computed alone, so that the others can take its order)
    and any given ``nodes``.
    Then, until the estimate (:meth:`InterpolatedROM.error_estimate`) is below ``tol`` at
    every requested speed and at the geometric midpoints between consecutive nodes, or
    ``max_nodes`` is reached, it adds in each gap between nodes the worst point above ``tol``
    (all of one round together, so that ``compute_nodes`` can identify them in parallel).

    Parameters
    ----------
    compute_nodes : callable
        ``compute_nodes(speeds) -> list of PropellerROM``: ROMs at those rotor speeds (rad/s).
        For every node to serve every target, a node at ``Omega_k`` needs spectra over
        ``Omega_k / min(rotor_speeds)`` times the target band.
    rotor_speeds : array_like
        Speeds where the model will be evaluated, rad/s (> 0).
    tol : float
        Target of the error estimate (worst-entry relative error over the band).
    band_factor : float
        See :class:`InterpolatedROM`.
    omega : array_like, optional
        The target band's grid, rad/s (see :class:`InterpolatedROM`).
    n_initial : int
        Initial nodes (>= 2).
    max_nodes : int
        Upper bound of the node count; a :class:`~whirlrom.warnings.WhirlromWarning` reports
        a tolerance not reached.
    fit_options : dict, optional
        See :class:`InterpolatedROM`.
    nodes : sequence of PropellerROM
        ROMs already at hand (counted among the nodes).

    Returns
    -------
    InterpolatedROM
    """
    speeds = np.unique(v.real_array("rotor_speeds", np.atleast_1d(rotor_speeds), ndim=1))
    if speeds.size == 0 or speeds[0] <= 0:
        raise ValueError(f"rotor_speeds must be positive (rad/s), got {speeds}")
    tol = v.real_scalar("tol", tol, low=0.0, low_open=True)
    n_initial = v.integer("n_initial", n_initial, low=2)
    max_nodes = v.integer("max_nodes", max_nodes, low=n_initial)
    have = list(nodes)
    have_speeds = [r.operating_point.rotor_speed for r in have]
    lo, hi = float(speeds[0]), float(speeds[-1])
    if hi > lo:
        # centres of n geometric cells over [lo, hi]: the ends are reached by half a cell of
        # extrapolation, which the error estimate checks, and the costliest identifications
        # (the lowest speed: the longest record; the highest: the widest band) are avoided
        edges = np.geomspace(lo, hi, n_initial + 1)
        first = np.sqrt(edges[1:] * edges[:-1])
    else:
        first = np.array([lo])
    todo = [float(x) for x in first if not np.any(np.isclose(have_speeds, x, rtol=1e-9))]
    if todo and not have:
        have += list(compute_nodes(todo[:1]))  # the first one alone: it sets the order of the others
        todo = todo[1:]
    if todo:
        have += list(compute_nodes(todo))
    model = InterpolatedROM(have, band_factor=band_factor, omega=omega, fit_options=fit_options)
    while True:
        cand = set(float(x) for x in speeds)
        cand |= set(float(x) for x in np.sqrt(model.speeds[1:] * model.speeds[:-1]))
        cand = sorted(c for c in cand if not np.any(np.isclose(model.speeds, c, rtol=1e-9)))
        # on a thinned grid (samples about a least decay rate apart at the lowest speed: the
        # estimate decides where to refine, its peak needs no finer sampling)
        lowest = min(min(cand, default=lo), lo)
        stride = min(
            sample_stride(model.omega, np.asarray(r.poles) * (lowest / r.operating_point.rotor_speed))
            for r in model.nodes
        )
        w_est = model.omega[::stride]
        est = {c: model.error_estimate(c, w_est) for c in cand}
        worst_overall = max(est.values(), default=0.0)
        log.info(
            "parametric ROM: %d nodes, worst estimate %.3g (tol %.3g)", len(model.nodes), worst_overall, tol
        )
        bad = [c for c in cand if est[c] > tol]
        if not bad:
            break
        if len(model.nodes) >= max_nodes:
            warnings.warn(
                f"parametric ROM: the interpolation error estimate {worst_overall:.3g} still exceeds "
                f"tol = {tol:g} with {len(model.nodes)} nodes (max_nodes = {max_nodes}); raise max_nodes "
                "or tol",
                WhirlromWarning,
                stacklevel=2,
            )
            break
        # the worst point of each gap between nodes
        new = []
        edges = np.concatenate([[0.0], model.speeds, [math.inf]])
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            inside = [c for c in bad if a < c < b]
            if inside:
                new.append(max(inside, key=lambda c: est[c]))
        new = new[: max_nodes - len(model.nodes)]
        model = model.with_nodes(compute_nodes(new))
    return model
