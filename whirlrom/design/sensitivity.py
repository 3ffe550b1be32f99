"""Eigenvalue sensitivities of the ROM-augmented coupled system.

For a simple eigenvalue ``lambda_i`` of the coupled state matrix ``S(p)`` with right eigenvector
``v_i`` and left eigenvector ``w_i`` (``w_i^H S = lambda_i w_i^H``),

    d lambda_i / d p = w_i^H (dS/dp) v_i / (w_i^H v_i)

(Lancaster 1964; Seyranian & Mailybaev 2003). The left eigenvectors are the rows of ``V^-1``
(bi-orthonormal to ``V``), so that the denominator is 1. ``dS/dp`` is the exact derivative of
the assembly of :class:`whirlrom.coupling.CoupledSystem` (``docs/design.md#eigenvalue-sensitivities``):
with ``M_eff = M - Po^T D2 Pi``, ``K_eff = K - Po^T D0 Pi``, ``D_eff = D - Po^T D1 Pi``,
``Aq = -M_eff^-1 K_eff``, ``Av = -M_eff^-1 D_eff``, ``Ax = M_eff^-1 Po^T C``,

    dAq = -M_eff^-1 (dK_eff + dM_eff Aq),   dAv = -M_eff^-1 (dD_eff + dM_eff Av),
    dAx = M_eff^-1 (d(Po^T C) - dM_eff Ax),

and the hub rows ``B_k Pi + B2 Pi A_*`` by the product rule. Structural parameters change
``M``, ``D``, ``K``, ``Phi`` (and the equivalent viscous damping of hysteretic damping, through
the Frechet derivative of the matrix square root); the rotor speed changes the gyroscopic
matrix and the hub model (:mod:`whirlrom.design.hub_family`).
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .. import _validation as v
from ..coupling.coupled_system import LOAD_OF_DOF, CoupledSystem
from ..labels import HUB_DOFS
from ..structure.parameters import StructuralParameter, StructureDerivative, parameter
from ..warnings import AssumptionWarning
from .hub_family import HubDerivative, similarity_derivative

__all__ = [
    "EigenSensitivity",
    "damping_ratio_derivative",
    "eigenvalue_sensitivity",
    "rotor_speed_sensitivity",
    "speed_sensitivity",
    "state_matrix_derivative",
    "static_stiffness",
]

logger = logging.getLogger(__name__)

# An eigenvalue whose condition number ||w|| ||v|| / |w^H v| exceeds this is close to a
# coalescence (defective pair): its derivative is large and unreliable there.
_CONDITION_WARN = 1e8


def _rows(Phi: np.ndarray, labels, conjugate: bool) -> np.ndarray:
    """Rows of ``Phi`` for hub-model inputs (``conjugate=False``) or for the DOFs conjugate to
    its outputs (``True``), zero rows for pass-through labels (as :func:`connect_hub`)."""
    row = {dof: i for i, dof in enumerate(HUB_DOFS)}
    dof_of = {load: dof for dof, load in LOAD_OF_DOF.items()}
    n = Phi.shape[1]
    out = np.zeros((len(labels), n))
    for k, lab in enumerate(labels):
        dof = dof_of.get(lab) if conjugate else (lab if lab in row else None)
        if dof is not None:
            out[k] = Phi[row[dof]]
    return out


def _sqrtm_of(M: np.ndarray, K: np.ndarray):
    """``X = (M^-1 K)^(1/2)`` from the generalised eigenproblem (``U^T M U = I``)."""
    lam, U = scipy.linalg.eigh(K, M)
    w = np.sqrt(np.clip(lam, 0.0, None))
    return (U * w) @ U.T @ M, w


def _hysteretic_derivative(M, K, g, d: StructureDerivative) -> np.ndarray:
    """Derivative of the equivalent viscous damping ``g M (M^-1 K)^(1/2)``
    (:func:`whirlrom.structure.equivalent_viscous_damping`)."""
    n = M.shape[0]
    if g == 0.0 and d.dg == 0.0:
        return np.zeros((n, n))
    X, w = _sqrtm_of(M, K)
    out = d.dg * (M @ X)
    if g != 0.0 and (np.any(d.dM) or np.any(d.dK)):
        if w.min() <= 1e-8 * max(w.max(), 1.0):
            raise ValueError(
                "the derivative of the equivalent viscous (hysteretic) damping is undefined for a "
                "structure with a rigid-body mode (zero natural frequency): use structural_damping=0 "
                "or hysteretic='ignore'"
            )
        Minv = np.linalg.inv(M)
        dY = Minv @ (d.dK - d.dM @ Minv @ K)
        dX = scipy.linalg.solve_sylvester(X, X, dY)  # X dX + dX X = d(M^-1 K)
        out = out + g * (d.dM @ X + M @ dX)
    return out


def state_matrix_derivative(
    system: CoupledSystem, structure: StructureDerivative | None = None, hub: HubDerivative | None = None
) -> np.ndarray:
    """Exact derivative ``dS/dp`` of the coupled state matrix (module notes).

    Parameters
    ----------
    system : CoupledSystem
        The coupled system at the parameter value.
    structure : StructureDerivative, optional
        Derivatives of the structure's ``M``, ``D(rotor_speed)``, ``K``, ``Phi``, ``g``
        (default: none).
    hub : HubDerivative, optional
        Derivatives of the hub model's matrices (default: none).

    Returns
    -------
    ndarray, shape (N, N)
        ``dS/dp`` in the states ``(q, q', x)`` of :attr:`CoupledSystem.state_matrix`.
    """
    if not isinstance(system, CoupledSystem):
        raise TypeError(f"system must be a CoupledSystem, got {type(system).__name__}")
    st = system.structure
    n = system.n_dofs
    d = structure if structure is not None else StructureDerivative.zero(n)
    M = np.asarray(st.M, float)
    K = np.asarray(st.K, float)
    g = float(getattr(st, "structural_damping", 0.0))
    dD = np.asarray(d.dD, float)
    if system.hysteretic == "viscous":
        dD = dD + _hysteretic_derivative(M, K, g, d)
    D = np.asarray(st.D(system.op.rotor_speed), float)
    if g > 0 and system.hysteretic == "viscous":
        from ..structure import equivalent_viscous_damping

        D = D + equivalent_viscous_damping(M, K, g)
    hubm = system.hub
    if hubm is None:
        Minv = np.linalg.inv(M)
        Aq, Av = -Minv @ K, -Minv @ D
        dAq = -Minv @ (d.dK + d.dM @ Aq)
        dAv = -Minv @ (dD + d.dM @ Av)
        Z = np.zeros((n, n))
        return np.block([[Z, Z], [dAq, dAv]])
    conn = system.connection
    Pi, Po = np.asarray(conn.phi_in), np.asarray(conn.phi_out)
    dPi = _rows(np.asarray(d.dPhi, float), hubm.inputs, conjugate=False)
    dPo = _rows(np.asarray(d.dPhi, float), hubm.outputs, conjugate=True)
    Bh, Dh, Ch, Ah = np.asarray(hubm.B), np.asarray(hubm.D), np.asarray(hubm.C), np.asarray(hubm.A)
    if hub is None:
        dBh, dDh = np.zeros_like(Bh), np.zeros_like(Dh)
        dCh, dAh = np.zeros_like(Ch), np.zeros_like(Ah)
    else:
        dAh, dBh, dCh, dDh = (np.asarray(x, float) for x in (hub.dA, hub.dB, hub.dC, hub.dD))

    def gen(Dk, dDk):  # d(Po^T Dk Pi)
        return dPo.T @ Dk @ Pi + Po.T @ Dk @ dPi + Po.T @ dDk @ Pi

    M_eff = M - Po.T @ Dh[2] @ Pi
    K_eff = K - Po.T @ Dh[0] @ Pi
    D_eff = D - Po.T @ Dh[1] @ Pi
    dM_eff = d.dM - gen(Dh[2], dDh[2])
    dK_eff = d.dK - gen(Dh[0], dDh[0])
    dD_eff = dD - gen(Dh[1], dDh[1])
    PC = Po.T @ Ch
    dPC = dPo.T @ Ch + Po.T @ dCh
    Minv = np.linalg.inv(M_eff)
    Aq, Av, Ax = -Minv @ K_eff, -Minv @ D_eff, Minv @ PC
    dAq = -Minv @ (dK_eff + dM_eff @ Aq)
    dAv = -Minv @ (dD_eff + dM_eff @ Av)
    dAx = Minv @ (dPC - dM_eff @ Ax)
    nx = hubm.n_states
    Z = np.zeros((n, n))
    if nx == 0:
        return np.block([[Z, Z], [dAq, dAv]])
    Bp = [Bh[k] @ Pi for k in range(3)]
    dBp = [dBh[k] @ Pi + Bh[k] @ dPi for k in range(3)]
    return np.block(
        [
            [Z, Z, np.zeros((n, nx))],
            [dAq, dAv, dAx],
            [
                dBp[0] + dBp[2] @ Aq + Bp[2] @ dAq,
                dBp[1] + dBp[2] @ Av + Bp[2] @ dAv,
                dAh + dBp[2] @ Ax + Bp[2] @ dAx,
            ],
        ]
    )


def static_stiffness(system: CoupledSystem, structure: StructureDerivative | None = None):
    """Static stiffness ``K_s = K - Po^T H(0) Pi`` of the coupled system, the effective mass
    ``M_eff`` and, with ``structure``, their derivatives.

    An eigenvalue of the coupled state matrix crosses zero (aperiodic divergence) exactly when
    ``det K_s`` does; ``H(0) = D0 - C A^-1 B0`` is the hub model's static transfer matrix.

    Parameters
    ----------
    system : CoupledSystem
        The coupled system.
    structure : StructureDerivative, optional
        Derivatives of the structure's matrices (the hub model is held fixed).

    Returns
    -------
    tuple
        ``(K_s, M_eff)`` or, with ``structure``, ``(K_s, M_eff, dK_s, dM_eff)``, each (n, n).
    """
    st = system.structure
    n = system.n_dofs
    K = np.asarray(st.K, float)
    M = np.asarray(st.M, float)
    hubm = system.hub
    d = structure
    if hubm is None:
        return (K, M) if d is None else (K, M, np.asarray(d.dK), np.asarray(d.dM))
    conn = system.connection
    Pi, Po = np.asarray(conn.phi_in), np.asarray(conn.phi_out)
    H0 = np.asarray(hubm.D[0], float)
    if hubm.n_states:
        H0 = H0 - np.asarray(hubm.C) @ np.linalg.solve(np.asarray(hubm.A), np.asarray(hubm.B[0]))
    D2 = np.asarray(hubm.D[2], float)
    Ks = K - Po.T @ H0 @ Pi
    Meff = M - Po.T @ D2 @ Pi
    if d is None:
        return Ks, Meff
    dPi = _rows(np.asarray(d.dPhi, float), hubm.inputs, conjugate=False)
    dPo = _rows(np.asarray(d.dPhi, float), hubm.outputs, conjugate=True)
    dKs = np.asarray(d.dK) - dPo.T @ H0 @ Pi - Po.T @ H0 @ dPi
    dMeff = np.asarray(d.dM) - dPo.T @ D2 @ Pi - Po.T @ D2 @ dPi
    assert n == Ks.shape[0]
    return Ks, Meff, dKs, dMeff


@dataclass(frozen=True, eq=False)
class EigenSensitivity(v.FrozenPickle):
    """Derivatives of the coupled eigenvalues with respect to parameters.

    Parameters
    ----------
    eigenvalues : ndarray, complex, shape (N,)
        Eigenvalues of the coupled system (order of :attr:`CoupledSystem.eigenvalues`), 1/s.
    labels : tuple of str
        Mode names (:attr:`CoupledSystem.mode_labels`).
    parameters : tuple of str
        Parameter names (columns).
    derivatives : ndarray, complex, shape (N, n_parameters)
        ``d lambda / d p``, 1/s per unit of each parameter.
    condition : ndarray, shape (N,)
        Eigenvalue condition numbers ``||w|| ||v|| / |w^H v|`` (large near a coalescence).
    error : ndarray or None, shape (N, n_parameters)
        Estimated absolute error of ``derivatives`` where they come from differences (None
        for the analytic derivatives).
    method : str
        ``'analytic'`` (left/right eigenvectors and the exact ``dS/dp``) or ``'difference'``.
    """

    eigenvalues: np.ndarray
    labels: tuple[str, ...]
    parameters: tuple[str, ...]
    derivatives: np.ndarray
    condition: np.ndarray
    error: np.ndarray | None = None
    method: str = "analytic"

    def __post_init__(self):
        object.__setattr__(self, "eigenvalues", v.frozen_array(self.eigenvalues, complex))
        object.__setattr__(self, "derivatives", v.frozen_array(self.derivatives, complex))
        object.__setattr__(self, "condition", v.frozen_array(self.condition))
        if self.error is not None:
            object.__setattr__(self, "error", v.frozen_array(self.error))
        object.__setattr__(self, "labels", tuple(self.labels))
        object.__setattr__(self, "parameters", tuple(self.parameters))

    @property
    def damping_ratio(self) -> np.ndarray:
        """Damping ratios ``zeta = -Re lambda / |lambda|`` of the eigenvalues, (N,)."""
        from .._eigen import damping_ratio

        return v.frozen_array(damping_ratio(self.eigenvalues))

    @property
    def damping_ratio_derivatives(self) -> np.ndarray:
        """``d zeta / d p`` (per unit of each parameter), (N, n_parameters); NaN where
        ``lambda = 0``."""
        return v.frozen_array(damping_ratio_derivative(self.eigenvalues, self.derivatives))

    @property
    def frequency_hz_derivatives(self) -> np.ndarray:
        """``d f / d p`` of the damped frequencies ``|Im lambda| / 2 pi`` (Hz per unit), (N,
        n_parameters)."""
        sign = np.sign(self.eigenvalues.imag)[:, None]
        return v.frozen_array(sign * self.derivatives.imag / (2.0 * np.pi))

    def column(self, name: str) -> np.ndarray:
        """``d lambda / d p`` of every eigenvalue for the parameter ``name``, (N,).

        Parameters
        ----------
        name : str
            One of :attr:`parameters`.
        """
        if name not in self.parameters:
            raise ValueError(f"no parameter {name!r}; parameters are {self.parameters}")
        return self.derivatives[:, self.parameters.index(name)]


def damping_ratio_derivative(lam, dlam) -> np.ndarray:
    """``d zeta`` of ``zeta = -Re lambda / |lambda|`` for eigenvalue changes ``d lambda``.

    Parameters
    ----------
    lam : array_like, complex, shape (N,)
        Eigenvalues, 1/s.
    dlam : array_like, complex, shape (N, k)
        Their derivatives.

    Returns
    -------
    ndarray, shape (N, k)
        NaN where ``lambda = 0``.
    """
    lam = np.asarray(lam, complex)[:, None]
    dlam = np.asarray(dlam, complex)
    mag = np.abs(lam)
    with np.errstate(divide="ignore", invalid="ignore"):
        dmag = (np.conj(lam) * dlam).real / mag
        out = -dlam.real / mag + lam.real * dmag / mag**2
    return np.where(mag > 0, out, np.nan)


def _left_right(system: CoupledSystem):
    V = np.asarray(system.eigenvectors)
    W = np.linalg.inv(V)  # rows: left eigenvectors with w_i^H v_i = 1
    cond = np.linalg.norm(W, axis=1) * np.linalg.norm(V, axis=0)
    bad = cond > _CONDITION_WARN
    if np.any(bad):
        warnings.warn(
            f"{int(bad.sum())} eigenvalue(s) of the coupled system are close to a coalescence "
            f"(condition number up to {cond.max():.2e}); their derivatives are large and unreliable "
            "there.",
            AssumptionWarning,
            stacklevel=3,
        )
    return V, W, cond


def _project(W, V, dS) -> np.ndarray:
    return np.einsum("ij,jk,ki->i", W, dS, V)


def eigenvalue_sensitivity(
    system: CoupledSystem, parameters: Sequence[str | StructuralParameter], *, propeller=None
) -> EigenSensitivity:
    """``d lambda / d p`` of every coupled eigenvalue for structural parameters.

    Parameters
    ----------
    system : CoupledSystem
        The coupled system (structure + hub model at one operating point).
    parameters : sequence of str or StructuralParameter
        Names of :func:`whirlrom.design.design_parameters` (e.g. ``'stiffness_pitch'``,
        ``'pivot_distance'``, ``'frequency_hz[q1]'``).
    propeller : Propeller, optional
        The case's propeller: uncoupled frequencies refer to the structure's inertia plus the
        blades' share when the propeller model carries the blades. None: no blade share.

    Returns
    -------
    EigenSensitivity
        Analytic derivatives (per unit of each parameter) of ``system.eigenvalues``.
    """
    if not isinstance(system, CoupledSystem):
        raise TypeError(f"system must be a CoupledSystem, got {type(system).__name__}")
    if isinstance(parameters, str | StructuralParameter):
        parameters = [parameters]
    params = [parameter(system.structure, p) for p in parameters]
    if not params:
        raise ValueError("parameters must name at least one design parameter")
    V, W, cond = _left_right(system)
    cols = []
    for p in params:
        d = p.derivative(system.structure, system.op.rotor_speed, propeller)
        cols.append(_project(W, V, state_matrix_derivative(system, d)))
    return EigenSensitivity(
        eigenvalues=system.eigenvalues,
        labels=system.mode_labels,
        parameters=tuple(p.name for p in params),
        derivatives=np.column_stack(cols),
        condition=cond,
    )


def rotor_speed_sensitivity(
    system: CoupledSystem, hub_derivative: HubDerivative | None = None
) -> EigenSensitivity:
    """``d lambda / d Omega`` along the constant-advance line, analytic.

    The structure contributes its gyroscopic matrix ``dD/dOmega = D(1) - D(0)``; the hub model
    its derivative ``hub_derivative`` (default: the exact rotor-speed similarity of the hub
    model at ``system.op``, :func:`whirlrom.design.hub_family.similarity_derivative`, valid for
    rigid blades with quasi-steady or Wagner strips at constant advance ratio and density).

    Parameters
    ----------
    system : CoupledSystem
        The coupled system at a point of the constant-advance line.
    hub_derivative : HubDerivative, optional
        Derivative of the hub model's matrices per rad/s.

    Returns
    -------
    EigenSensitivity
        One column, ``'rotor_speed'`` (1/s per rad/s).
    """
    if not isinstance(system, CoupledSystem):
        raise TypeError(f"system must be a CoupledSystem, got {type(system).__name__}")
    st = system.structure
    n = system.n_dofs
    gyro = np.asarray(st.D(1.0), float) - np.asarray(st.D(0.0), float)
    d = StructureDerivative(np.zeros((n, n)), gyro, np.zeros((n, n)), np.zeros((6, n)))
    hd = hub_derivative
    if hd is None and system.hub is not None:
        hd = similarity_derivative(system.hub, system.op.rotor_speed)
    V, W, cond = _left_right(system)
    col = _project(W, V, state_matrix_derivative(system, d, hd))
    return EigenSensitivity(
        eigenvalues=system.eigenvalues,
        labels=system.mode_labels,
        parameters=("rotor_speed",),
        derivatives=col[:, None],
        condition=cond,
    )


def _matched(ref: np.ndarray, other: np.ndarray) -> np.ndarray:
    """``other`` reordered to ``ref`` by a one-to-one nearest-eigenvalue assignment."""
    from scipy.optimize import linear_sum_assignment

    cost = np.abs(ref[:, None] - other[None, :])
    rows, cols = linear_sum_assignment(cost)
    out = np.empty_like(ref)
    out[rows] = other[cols]
    return out


def speed_sensitivity(
    case,
    rotor_speed: float,
    *,
    hub: str = "rom",
    method: str = "auto",
    context=None,
    structure=None,
    step: float = 0.01,
) -> EigenSensitivity:
    """``d lambda / d Omega`` of the coupled modes of ``case`` along its constant-advance line.

    Parameters
    ----------
    case : WhirlCase
        The case (its structure unless ``structure`` is given).
    rotor_speed : float
        Rotor speed, rad/s (> 0).
    hub : {'rom', 'exact'}
        Hub model: identified-and-fitted ROM or exact linearisation.
    method : {'auto', 'similarity', 'difference'}
        ``'similarity'``: analytic, exact for cases that obey the rotor-speed similarity
        (:func:`whirlrom.design.hub_family.obeys_similarity`); ``'difference'``: central
        differences of the coupled eigenvalues with hub models at ``Omega (1 +- step)`` and
        ``Omega (1 +- 2 step)``, error estimated by Richardson's rule
        ``|D(h) - D(2h)| / 3`` (identified hub models also carry their identification error,
        about ``1e-5 |lambda| / (step Omega)``); ``'auto'``: similarity where it holds.
    context : SweepContext, optional
        Shares identified spectra and ROMs.
    structure : Pylon2DOF or ModalStructure, optional
        Structure to couple (default ``case.structure``).
    step : float
        Relative speed step of the differences (0 < step < 0.25).

    Returns
    -------
    EigenSensitivity
        Column ``'rotor_speed'``; ``error`` set for differences.
    """
    from ..studies.sweep import SweepContext
    from .hub_family import obeys_similarity

    om = v.real_scalar("rotor_speed", rotor_speed, low=0.0, low_open=True)
    v.choice("hub", hub, ("rom", "exact"))
    v.choice("method", method, ("auto", "similarity", "difference"))
    h = v.real_scalar("step", step, low=0.0, high=0.25, low_open=True, high_open=True)
    ctx = context if context is not None else SweepContext(case)
    st = case.structure if structure is None else structure

    def hub_at(speed):
        return ctx.rom(speed) if hub == "rom" else ctx.model.linearize(case.operating_point(speed))

    if method == "auto":
        method = "similarity" if obeys_similarity(case) else "difference"
    if method == "similarity" and not obeys_similarity(case):
        raise ValueError(
            f"method='similarity' needs a case that obeys the rotor-speed similarity (rigid blades, "
            f"quasi-steady or Wagner strips); {case.name or 'this case'} does not: use 'difference'"
        )
    system = CoupledSystem(st, hub_at(om), case.operating_point(om))
    if method == "similarity":
        return rotor_speed_sensitivity(system)
    lam0 = np.asarray(system.eigenvalues)

    def lam(speed):
        return _matched(
            lam0, np.asarray(CoupledSystem(st, hub_at(speed), case.operating_point(speed)).eigenvalues)
        )

    d1 = (lam(om * (1 + h)) - lam(om * (1 - h))) / (2 * h * om)
    d2 = (lam(om * (1 + 2 * h)) - lam(om * (1 - 2 * h))) / (4 * h * om)
    err = np.abs(d1 - d2) / 3.0
    _, _, cond = _left_right(system)
    return EigenSensitivity(
        eigenvalues=lam0,
        labels=system.mode_labels,
        parameters=("rotor_speed",),
        derivatives=((4 * d1 - d2) / 3.0)[:, None],
        condition=cond,
        error=err[:, None],
        method="difference",
    )
