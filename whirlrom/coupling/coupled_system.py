"""Structure + propeller hub model: the ROM-augmented standard eigenproblem
(``docs/coupling.md#the-rom-augmented-eigenproblem``).

The structure obeys ``M q'' + (D + G(Omega)) q' + K q = Phi^T F`` with hub motion
``X = Phi q``; the propeller (exact linearisation, fitted ROM or Houbolt-Reed derivatives) is a
:class:`whirlrom.hub_model.HubStateSpace`

    x' = A x + B0 X + B1 X' + B2 X'',     F = C x + D0 X + D1 X' + D2 X''.

Only the hub DOFs the propeller model has are connected, by label (see :func:`connect_hub`);
inputs and outputs with other labels (e.g. a control input ``pitch_1c``) pass through: such an
input is held at zero in the free problem (an input of :meth:`CoupledSystem.to_control`), such
an output loads nothing.
With ``Phi_in`` (rows of Phi for the model's inputs) and ``Phi_out`` (rows for the DOFs
matching the model's outputs, x<->Fx, ..., psi<->Mz), the hub acceleration feed-through is
eliminated exactly:

    M_eff q'' = -(K - Phi_out^T D0 Phi_in) q - (D + G - Phi_out^T D1 Phi_in) q' + Phi_out^T C x,
    M_eff = M - Phi_out^T D2 Phi_in,
    x' = A x + B0 Phi_in q + B1 Phi_in q' + B2 Phi_in q'',

which gives the real first-order system ``z' = S z`` in ``z = (q, q', x)``.
"""

from __future__ import annotations

import logging
import math
import warnings
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.linalg

from .. import _eigen
from .. import _validation as v
from .._eigen import whirl_ratio
from ..hub_model import HubStateSpace
from ..labels import HUB_DOFS, HUB_LOADS
from ..modes import Modes
from ..propeller import OperatingPoint
from ..structure.modal import check_structure, equivalent_viscous_damping
from ..warnings import AssumptionWarning
from . import mode_names

__all__ = [
    "CoupledSystem", "HubConnection", "connect_hub", "resolve_hub_model",
    "LOAD_OF_DOF", "whirl_ratio",
]

logger = logging.getLogger(__name__)

LOAD_OF_DOF: dict[str, str] = dict(zip(HUB_DOFS, HUB_LOADS, strict=True))
"""Work-conjugate hub load of each hub DOF (x<->Fx, y<->Fy, z<->Fz, phi<->Mx, theta<->My,
psi<->Mz)."""
DOF_OF_LOAD: dict[str, str] = {load: dof for dof, load in LOAD_OF_DOF.items()}


@dataclass(frozen=True, eq=False)
class HubConnection:
    """Rows of the hub mode shapes that connect a structure with a hub model.

    Parameters
    ----------
    inputs : tuple of str
        Labels of the model's inputs (``m``).
    outputs : tuple of str
        Labels of the model's outputs (``p``).
    phi_in : ndarray, shape (m, n)
        ``X_in = phi_in q``: the model's input motion per unit generalised coordinate (zero
        rows for inputs that are not hub DOFs: they pass through, held at zero here).
    phi_out : ndarray, shape (p, n)
        Generalised force ``Q = phi_out^T F_out`` (row of the DOF conjugate to each load;
        zero for loads whose DOF the structure does not move and for outputs that are not
        hub loads).
    passthrough_inputs : tuple of str
        Inputs that are not hub DOFs (e.g. control inputs), in model order.
    passthrough_outputs : tuple of str
        Outputs that are not hub loads, in model order.
    """

    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    phi_in: np.ndarray
    phi_out: np.ndarray
    passthrough_inputs: tuple[str, ...] = ()
    passthrough_outputs: tuple[str, ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "phi_in", v.frozen_array(self.phi_in))
        object.__setattr__(self, "phi_out", v.frozen_array(self.phi_out))

    def generalised(self, H: np.ndarray) -> np.ndarray:
        """``Q = phi_out^T H phi_in``.

        Parameters
        ----------
        H : ndarray, shape (..., p, m)
            Transfer matrices of the model.

        Returns
        -------
        ndarray, shape (..., n, n)
            Generalised aerodynamic matrices.
        """
        return np.einsum("pi,...pm,mj->...ij", self.phi_out, H, self.phi_in)


def connect_hub(Phi: np.ndarray, inputs, outputs, *, model: str = "propeller model") -> HubConnection:
    """Check labels and build the connection of hub mode shapes with a hub model.

    Every hub DOF that the structure moves (nonzero row of ``Phi``) must be an input of the
    model, and its conjugate load must be an output. Hub DOFs absent from the model are
    allowed only if the structure does not move them (their rows of ``Phi`` are exactly zero).
    Inputs and outputs with other labels pass through (zero rows of ``phi_in``/``phi_out``).

    Parameters
    ----------
    Phi : ndarray, shape (6, n)
        Hub mode shapes, rows in ``HUB_DOFS`` order.
    inputs : sequence of str
        Labels of the model's inputs.
    outputs : sequence of str
        Labels of the model's outputs.
    model : str
        Name of the model, used in error messages.

    Returns
    -------
    HubConnection

    Raises
    ------
    ValueError
        Naming the missing input and output labels.
    """
    Phi = np.asarray(Phi, dtype=float)
    inputs, outputs = tuple(inputs), tuple(outputs)
    moved = [dof for i, dof in enumerate(HUB_DOFS) if np.any(Phi[i] != 0.0)]
    missing_in = [dof for dof in moved if dof not in inputs]
    missing_out = [LOAD_OF_DOF[dof] for dof in moved if LOAD_OF_DOF[dof] not in outputs]
    if missing_in or missing_out:
        parts = []
        if missing_in:
            parts.append(f"inputs {missing_in} are missing (model inputs: {inputs})")
        if missing_out:
            parts.append(f"outputs {missing_out} are missing (model outputs: {outputs})")
        raise ValueError(
            f"{model} cannot be coupled: the structure moves the hub DOFs {moved} (nonzero rows "
            f"of Phi), but {'; '.join(parts)}. Use a hub model with these labels, or zero the "
            "corresponding rows of Phi if the structure really does not move them."
        )
    row = {dof: i for i, dof in enumerate(HUB_DOFS)}
    n = Phi.shape[1]
    zero = np.zeros(n)
    phi_in = np.array([Phi[row[dof]] if dof in row else zero for dof in inputs]).reshape(len(inputs), n)
    phi_out = np.array([Phi[row[DOF_OF_LOAD[load]]] if load in DOF_OF_LOAD else zero
                        for load in outputs]).reshape(len(outputs), n)
    return HubConnection(inputs=inputs, outputs=outputs, phi_in=phi_in, phi_out=phi_out,
                         passthrough_inputs=tuple(lab for lab in inputs if lab not in row),
                         passthrough_outputs=tuple(lab for lab in outputs if lab not in DOF_OF_LOAD))


def resolve_hub_model(propeller) -> HubStateSpace:
    """The :class:`HubStateSpace` of a hub model.

    Parameters
    ----------
    propeller : HubStateSpace or object
        A ``HubStateSpace`` (also its subclasses, e.g. ``LinearPropeller``) or any object whose
        ``hub_state_space()`` returns one (e.g. ``PropellerROM``, ``HouboltReedDerivatives``).

    Raises
    ------
    TypeError
        For anything else.
    """
    if isinstance(propeller, HubStateSpace):
        return propeller
    method = getattr(propeller, "hub_state_space", None)
    if method is None or not callable(method):
        raise TypeError(
            "propeller must be a whirlrom.hub_model.HubStateSpace or provide a method "
            f"hub_state_space(), got {type(propeller).__name__}"
        )
    hub = method()
    if not isinstance(hub, HubStateSpace):
        raise TypeError(
            f"{type(propeller).__name__}.hub_state_space() must return a HubStateSpace, got "
            f"{type(hub).__name__}"
        )
    return hub


def _own_operating_point(propeller) -> OperatingPoint | None:
    for name in ("op", "operating_point"):
        op = getattr(propeller, name, None)
        if isinstance(op, OperatingPoint):
            return op
    return None


def _same_op(a: OperatingPoint, b: OperatingPoint) -> bool:
    return all(math.isclose(getattr(a, k), getattr(b, k), rel_tol=1e-12, abs_tol=1e-12)
               for k in ("airspeed", "rotor_speed", "density"))


def participation(V: np.ndarray) -> np.ndarray:
    """Normalised participation factors ``|v_ki w_ik|`` of state k in mode i, (N, N).

    Left eigenvectors come from ``V^-1``, which is bi-orthonormal to ``V`` even for repeated
    eigenvalues (LAPACK's separate left solve may pair vectors arbitrarily there). Columns sum
    to 1; the measure is invariant to a diagonal scaling of the states.
    """
    condV = np.linalg.cond(V)
    if not np.isfinite(condV) or condV > 1e12:
        warnings.warn(
            f"the state matrix is (nearly) defective (eigenvector condition number "
            f"{condV:.2e}); participation factors and mode labels are unreliable near this "
            "coalescence.", AssumptionWarning, stacklevel=v.user_stacklevel(),
        )
        W = np.linalg.pinv(V)
    else:
        W = np.linalg.inv(V)
    P = np.abs(V * W.T)
    return P / np.maximum(P.sum(axis=0, keepdims=True), np.finfo(float).tiny)


def label_modes(eigenvalues, P, dofs, hub_rotation, *, whirl_labels: bool) -> tuple[str, ...]:
    """Mode names from participation factors (the rule before the structural share).

    Kept for the stability maps' batched eigenproblems, which name the critical mode of many
    points at once from participation factors; :class:`CoupledSystem` and the solvers name
    modes by :mod:`whirlrom.coupling.mode_names`, whose structural share does not depend on
    the hub model's realisation.

    Parameters
    ----------
    eigenvalues : ndarray, complex, shape (k,)
    P : ndarray, shape (N, k)
        Normalised participation factors; rows ``0..n-1`` are ``q``, ``n..2n-1`` are ``q'``,
        the rest are propeller states.
    dofs : tuple of str
        Structural DOF names (``n``).
    hub_rotation : ndarray, complex, shape (2, k)
        Hub ``(theta, psi)`` of each mode shape.
    whirl_labels : bool
        Name oscillatory structural modes by their whirl sense.
    """
    lam = np.asarray(eigenvalues, complex)
    n = len(dofs)
    share = P[:2 * n].sum(axis=0)
    dof_share = P[:n] + P[n:2 * n]
    ratio = whirl_ratio(hub_rotation[0], hub_rotation[1], lam)
    scale = max(float(np.max(np.abs(lam))) if lam.size else 0.0, 1.0)
    labels = []
    for i, li in enumerate(lam):
        if share[i] < 0.5:
            labels.append("propeller")
            continue
        aperiodic = abs(li.imag) <= 1e-12 * scale
        if whirl_labels and not aperiodic and abs(ratio[i]) >= mode_names.WHIRL_MIN:
            labels.append("forward whirl" if ratio[i] > 0 else "backward whirl")
            continue
        name = dofs[int(np.argmax(dof_share[:, i]))]
        labels.append(f"{name} (aperiodic)" if aperiodic else name)
    return tuple(labels)



@dataclass(frozen=True, eq=False)
class CoupledSystem(_eigen.EigenvalueMeasures):
    """A structure coupled with a linear propeller hub model at one operating point.

    Parameters
    ----------
    structure : Pylon2DOF, ModalStructure or any :class:`whirlrom.structure.Structure`
        Structural model (``M``, ``D(rotor_speed)``, ``K``, ``Phi``, ``dofs``,
        ``structural_damping``).
    propeller : HubStateSpace, object with ``hub_state_space()``, or None
        Linear hub model (exact linearisation, fitted ROM, Houbolt-Reed derivatives); ``None``
        means no propeller loads (structure in vacuo). Its labels are checked against the
        hub DOFs the structure moves (:func:`connect_hub`).
    op : OperatingPoint or None
        Operating point; its ``rotor_speed`` (rad/s) sets the gyroscopic matrix ``G(Omega)``.
        ``None``: the propeller's own ``op`` / ``operating_point`` (e.g. a linearised
        propeller). When both exist and differ, an ``AssumptionWarning`` is issued.
    hysteretic : {'viscous', 'ignore'}
        Treatment of the structure's hysteretic damping ``g`` (``K (1 + i g)`` is not a
        state-space term): ``'viscous'`` (default) adds the equivalent viscous damping of
        :func:`whirlrom.structure.equivalent_viscous_damping` (damping ratio ``g / 2`` in
        every in-vacuo mode, exact at the in-vacuo natural frequencies); ``'ignore'`` drops it
        with an :class:`~whirlrom.warnings.AssumptionWarning` when ``g > 0``.

    Attributes
    ----------
    hub : HubStateSpace or None
        The resolved propeller hub model.
    connection : HubConnection or None
        Rows of ``Phi`` connected to the hub model's inputs and outputs.

    Notes
    -----
    Eigen-solutions are computed on first use and cached (the object is immutable; every
    array it returns is read-only).

    Mode labels (:attr:`mode_labels`), applied to every eigenvalue, follow the rule every
    method shares (:mod:`whirlrom.coupling.mode_names`), on the realisation-independent
    :attr:`structural_share` ``sigma`` of each mode:

    * ``|sigma| < 1e-5`` (the structure does not see the mode) or ``Re sigma < 0.5``:
      ``'propeller'``;
    * otherwise, for structures with ``whirl_labels = True`` (``Pylon2DOF``), oscillatory modes
      are ``'backward whirl'`` / ``'forward whirl'`` by the sign of :func:`whirl_ratio` of the
      hub rotation part ``(theta, psi) = Phi[4:6] q`` of the eigenvector, relative to the rotor
      spin about +x, when ``|ratio| >= 0.05``; else the name of the DOF with the largest share,
      with the suffix ``' (aperiodic)'`` for real eigenvalues;
    * then the hub model's ``mode_namer`` (when it has one that is not None) names propeller
      modes: its ``name_modes_by_hub_motion(labels, eigenvalues, hub_motion, radius,
      damping_max=0.25)`` those the structure sees (from the hub motion ``Phi q``, as for
      methods without propeller states), and its ``name_modes(labels, eigenvalues,
      participation, shapes, state_names, offset)`` those it does not see (every mode when the
      namer has no hub-motion rule), with the participation factors (N, N) and right
      eigenvectors (N, N) of all coupled states (rows ``q``, ``q'``, then the hub model's
      states), ``state_names`` = ``hub.states`` and ``offset = 2 n_dofs``. The exact
      linearised propeller names its flap modes this way (its blade model,
      :meth:`whirlrom.blades.FlapBlade.name_modes`).
    """

    structure: object
    propeller: object
    op: OperatingPoint | None = None
    hysteretic: str = "viscous"
    hub: HubStateSpace | None = field(init=False, repr=False)
    connection: HubConnection | None = field(init=False, repr=False)

    def __post_init__(self):
        st = self.structure
        check_structure(st)
        own = _own_operating_point(self.propeller)
        if self.op is None:
            if own is None:
                raise ValueError("op is required: the propeller model carries no operating point")
            object.__setattr__(self, "op", own)
        if not isinstance(self.op, OperatingPoint):
            raise TypeError(f"op must be a whirlrom.OperatingPoint, got {type(self.op).__name__}")
        if own is not None and not _same_op(own, self.op):
            warnings.warn(
                f"the propeller model was built at {own} but the coupled system uses {self.op} "
                "(gyroscopic matrix and hub model then belong to different flight conditions).",
                AssumptionWarning, stacklevel=v.user_stacklevel(),
            )
        v.choice("hysteretic", self.hysteretic, ("viscous", "ignore"))
        Phi = np.asarray(st.Phi, float)
        n = np.asarray(st.M).shape[0]
        if Phi.shape != (6, n):
            raise ValueError(f"structure.Phi must have shape (6, {n}), got {Phi.shape}")
        if self.propeller is None:
            hub, conn = None, None
        else:
            hub = resolve_hub_model(self.propeller)
            conn = connect_hub(Phi, hub.inputs, hub.outputs)
        object.__setattr__(self, "hub", hub)
        object.__setattr__(self, "connection", conn)
        g = float(getattr(st, "structural_damping", 0.0))
        if g > 0 and self.hysteretic == "ignore":
            warnings.warn(
                f"structural (hysteretic) damping g = {g} is ignored by the state-space "
                "eigenproblem (hysteretic='ignore'); use hysteretic='viscous' for the equivalent "
                "viscous damping, or the pk/g solvers for i g K.",
                AssumptionWarning, stacklevel=v.user_stacklevel(),
            )

    # ------------------------------------------------------------------ assembly
    @property
    def n_dofs(self) -> int:
        """Number of structural DOFs ``n``."""
        return int(np.asarray(self.structure.M).shape[0])

    @property
    def n_states(self) -> int:
        """Size of the augmented state ``(q, q', x)``: ``2 n_dofs + n_propeller_states``."""
        return 2 * self.n_dofs + (self.hub.n_states if self.hub is not None else 0)

    @property
    def dofs(self) -> tuple[str, ...]:
        """Names of the structural DOFs."""
        return tuple(self.structure.dofs)

    @property
    def state_labels(self) -> tuple[str, ...]:
        """Names of the states: dofs, ``<dof>_dot``, ``prop.<state>``."""
        prop = tuple(f"prop.{s}" for s in self.hub.states) if self.hub is not None else ()
        return self.dofs + tuple(f"{d}_dot" for d in self.dofs) + prop

    def _viscous(self) -> np.ndarray:
        st = self.structure
        D = np.asarray(st.D(self.op.rotor_speed), float)
        g = float(getattr(st, "structural_damping", 0.0))
        if g > 0 and self.hysteretic == "viscous":
            D = D + equivalent_viscous_damping(np.asarray(st.M, float), np.asarray(st.K, float), g)
        return D

    @cached_property
    def _blocks(self):
        """(M_eff, K_eff, D_eff, Phi^T C, phi_in, hub) of the coupled second-order form."""
        st = self.structure
        M = np.asarray(st.M, float)
        K = np.asarray(st.K, float)
        D = self._viscous()
        n = M.shape[0]
        hub, conn = self.hub, self.connection
        if hub is None:
            return M, K, D, np.zeros((n, 0)), np.zeros((0, n)), None
        Pi, Po = conn.phi_in, conn.phi_out
        M_eff = M - Po.T @ hub.D[2] @ Pi
        D_eff = D - Po.T @ hub.D[1] @ Pi
        K_eff = K - Po.T @ hub.D[0] @ Pi
        PC = Po.T @ hub.C
        cond = np.linalg.cond(M_eff)
        if not np.isfinite(cond) or cond > 1e12:
            raise ValueError(
                f"the coupled mass M - Phi^T D2 Phi is singular (condition number {cond:.3e}): "
                "the propeller model's hub inertia cancels the structure's mass. Check that the "
                "blade inertia is not counted twice (structure and propeller model)."
            )
        return M_eff, K_eff, D_eff, PC, Pi, hub

    @cached_property
    def state_matrix(self) -> np.ndarray:
        """Real first-order matrix ``S`` of ``z = (q, q', x)``, ``z' = S z``, 1/s, (N, N),
        read-only."""
        M_eff, K_eff, D_eff, PC, Pi, hub = self._blocks
        n = M_eff.shape[0]
        Aq = -np.linalg.solve(M_eff, K_eff)
        Av = -np.linalg.solve(M_eff, D_eff)
        Z, eye = np.zeros((n, n)), np.eye(n)
        if hub is None or hub.n_states == 0:
            return v.frozen_array(np.block([[Z, eye], [Aq, Av]]), copy=False)
        nx = hub.n_states
        Ax = np.linalg.solve(M_eff, PC)
        B0, B1, B2 = (hub.B[k] @ Pi for k in range(3))
        return v.frozen_array(np.block([
            [Z, eye, np.zeros((n, nx))],
            [Aq, Av, Ax],
            [B0 + B2 @ Aq, B1 + B2 @ Av, hub.A + B2 @ Ax],
        ]), copy=False)

    def _input_matrix(self) -> np.ndarray:
        """State derivative per unit external generalised force, (N, n)."""
        M_eff, _, _, _, Pi, hub = self._blocks
        n = M_eff.shape[0]
        Minv = np.linalg.inv(M_eff)
        rows = [np.zeros((n, n)), Minv]
        if hub is not None and hub.n_states:
            rows.append(hub.B[2] @ Pi @ Minv)
        return np.vstack(rows)

    # ------------------------------------------------------------------ eigen
    @cached_property
    def _eig(self):
        S = self.state_matrix
        lam, V = scipy.linalg.eig(S)
        order = np.lexsort((lam.real, -lam.imag, np.abs(lam.imag)))
        lam, V = lam[order], V[:, order]
        P = participation(V)
        return (v.frozen_array(lam, complex, copy=False), v.frozen_array(V, complex, copy=False),
                v.frozen_array(P, float, copy=False))

    @property
    def eigenvalues(self) -> np.ndarray:
        """All eigenvalues of :attr:`state_matrix`, 1/s, complex, shape (N,), read-only.

        Display order: ascending ``|Im|``, the ``Im > 0`` member of each pair first, then
        ascending real part. Do not rely on the order to identify modes across operating
        points; use :func:`whirlrom.solvers.track_modes`.
        """
        return self._eig[0]

    @property
    def eigenvectors(self) -> np.ndarray:
        """Right eigenvectors of the coupled states (columns, unit 2-norm) matching
        :attr:`eigenvalues`, (N, N), read-only."""
        return self._eig[1]

    @property
    def participation_factors(self) -> np.ndarray:
        """Normalised participation factors ``|v_ki w_ik|`` of state k in mode i, (N, N)
        (columns sum to 1), read-only."""
        return self._eig[2]

    @cached_property
    def participation(self) -> np.ndarray:
        """Share of the structural states (q, q') in each mode's participation, shape (N,)."""
        return v.frozen_array(self._eig[2][: 2 * self.n_dofs].sum(axis=0), copy=False)

    @cached_property
    def shapes(self) -> np.ndarray:
        """Structural part ``q`` of each eigenvector, largest component 1, (n_dofs, N)."""
        q = self.eigenvectors[: self.n_dofs]
        k = np.argmax(np.abs(q), axis=0)
        ref = q[k, np.arange(q.shape[1])]
        ref = np.where(np.abs(ref) > 0, ref, 1.0)
        return v.frozen_array(q / ref, complex, copy=False)

    @cached_property
    def hub_shapes(self) -> np.ndarray:
        """Hub motion ``X = Phi q`` of each eigenvector (same scaling as :attr:`shapes`),
        rows in ``HUB_DOFS`` order, (6, N)."""
        return v.frozen_array(np.asarray(self.structure.Phi, float) @ self.shapes, complex, copy=False)

    @cached_property
    def whirl_ratio(self) -> np.ndarray:
        """:func:`whirl_ratio` of the hub rotations of every eigenvector, shape (N,)."""
        X = self.hub_shapes
        return v.frozen_array(whirl_ratio(X[4], X[5], self.eigenvalues), copy=False)

    @cached_property
    def _shares(self):
        """Structural share of every mode and its split over the DOFs
        (:mod:`whirlrom.coupling.mode_names`)."""
        V = self.eigenvectors
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", np.exceptions.ComplexWarning)
            W = np.linalg.pinv(V) if not np.isfinite(np.linalg.cond(V)) else np.linalg.inv(V)
        M = np.asarray(self.structure.M, float)
        D = self._viscous()
        sigma, dof = mode_names.shares_from_state_space(
            self.eigenvalues, V, W, self._input_matrix(), lambda lam: 2.0 * lam * M + D)
        return v.frozen_array(sigma, complex, copy=False), v.frozen_array(dof, complex, copy=False)

    @property
    def structural_share(self) -> np.ndarray:
        """Share ``sigma`` of each mode in the structural receptance, complex, (N,), read-only:
        realisation-independent, 1 for a mode of the structure alone, about 0 for a propeller
        mode (definition in :mod:`whirlrom.coupling.mode_names`); what the mode names use."""
        return self._shares[0]

    @cached_property
    def mode_labels(self) -> tuple[str, ...]:
        """Name of every mode (rule in the class notes), matching :attr:`eigenvalues`."""
        sigma, dof = self._shares
        labels = mode_names.structural_labels(self.eigenvalues, self.shapes, sigma, dof, self.structure)
        namer = getattr(self.hub, "mode_namer", None)
        if namer is None:
            return labels
        radius = float(getattr(getattr(self.hub, "propeller", None), "tip_radius", 1.0))
        states = {"participation": self._eig[2], "shapes": self.eigenvectors, "names": self.hub.states,
                  "offset": 2 * self.n_dofs}
        return mode_names.name_modes(labels, self.eigenvalues, self.shapes, sigma, self.structure,
                                     namer=namer, radius=radius, states=states)

    def modes(self, *, upper: bool = True) -> Modes:
        """All modes as :class:`~whirlrom.modes.Modes` (``method='state space'``).

        Parameters
        ----------
        upper : bool
            Keep only ``Im lambda >= 0`` (one eigenvalue per complex-conjugate pair).
        """
        lam = self.eigenvalues
        idx = np.flatnonzero(lam.imag >= 0) if upper else np.arange(lam.size)
        sigma = self.structural_share[idx]
        return Modes(
            eigenvalues=lam[idx], shapes=self.shapes[:, idx],
            labels=tuple(self.mode_labels[i] for i in idx), participation=np.clip(sigma.real, 0.0, 1.0),
            whirl_ratio=self.whirl_ratio[idx], indices=idx, dofs=self.dofs, method="state space",
            diagnostics={"structural_share": sigma},
        )

    def structural_modes(self, *, upper: bool = True, min_participation: float = 0.5) -> Modes:
        """Structure-dominated modes (``Im lambda >= 0`` with ``upper``).

        Parameters
        ----------
        upper : bool
            Keep one eigenvalue per complex-conjugate pair (``Im >= 0``).
        min_participation : float
            Minimum share of the structural states in the participation factors (0..1).
        """
        return self.modes(upper=upper).structural(min_participation)

    def critical_mode(self) -> Modes:
        """The structural mode with the smallest damping ratio (length-1 :class:`Modes`)."""
        return self.structural_modes().critical()

    # ------------------------------------------------------------------ export
    def to_control(self, *, hub_loads: bool = False):
        """The coupled system as a ``control.StateSpace`` (python-control 0.10).

        Parameters
        ----------
        hub_loads : bool
            Also accept external hub loads ``Fx, Fy, Fz, Mx, My, Mz`` (N, N m) as inputs; they
            enter as generalised forces ``Phi^T F_ext``.

        Returns
        -------
        control.StateSpace
            States ``(q, q', x)`` (:attr:`state_labels`); inputs ``Q_<dof>`` (external
            generalised forces, added to ``Phi^T F`` on the right-hand side), then with
            ``hub_loads`` ``Fx .. Mz``, then the hub model's pass-through inputs (labels that
            are not hub DOFs, e.g. a control input ``pitch_1c``); outputs the generalised
            coordinates ``<dof>`` then the hub motion ``hub_x .. hub_psi`` (m, rad).

        Raises
        ------
        ValueError
            When a pass-through input has derivative terms (``B[1]``, ``B[2]``, ``D[1]`` or
            ``D[2]`` columns not zero): a proper state space cannot take them.
        """
        import control

        B = self._input_matrix()
        inputs = [f"Q_{d}" for d in self.dofs]
        Phi = np.asarray(self.structure.Phi, float)
        N, n = self.n_states, self.n_dofs
        blocks = [B]
        if hub_loads:
            blocks.append(B @ Phi.T)
            inputs += list(HUB_LOADS)
        conn, hub = self.connection, self.hub
        ext = conn.passthrough_inputs if conn is not None else ()
        if ext:
            cols = [hub.inputs.index(lab) for lab in ext]
            if np.any(hub.B[1:][:, :, cols]) or np.any(hub.D[1:][:, :, cols]):
                raise ValueError(
                    f"the pass-through inputs {ext} of the hub model have derivative terms (B[1], "
                    "B[2], D[1] or D[2]); to_control takes only inputs without them")
            Be = B @ (conn.phi_out.T @ hub.D[0][:, cols])
            Be[2 * n:] += hub.B[0][:, cols]
            blocks.append(Be)
            inputs += list(ext)
        B = np.hstack(blocks)
        Cq = np.zeros((n, N))
        Cq[:, :n] = np.eye(n)
        C = np.vstack([Cq, Phi @ Cq])
        outputs = list(self.dofs) + [f"hub_{d}" for d in HUB_DOFS]
        D = np.zeros((C.shape[0], B.shape[1]))
        return control.ss(np.array(self.state_matrix), B, C, D, inputs=inputs, outputs=outputs,
                          states=list(self.state_labels))
