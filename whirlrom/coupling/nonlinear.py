"""Coupled nonlinear time-domain model: structure DOFs as states driving the propeller hub.

The structure (any object with ``M``, ``D(rotor_speed)``, ``K``, ``Phi`` and ``dofs``, e.g.
:class:`~whirlrom.structure.Pylon2DOF`) obeys

    M q'' + D(Omega) q' + K q = Phi^T F(x_b, X, X', X'', t),     X = Phi q,

with the nonlinear propeller loads ``F`` of :mod:`whirlrom.model.symbolic` (propeller states
``x_b``: the per-blade states in blade coordinates, so the coupled system is periodic in time,
then the aerodynamic model's rotor-level states, which live in the fixed frame). The hub loads
are affine in the hub acceleration (blade inertia), so ``q''`` is solved for exactly.

This is the independent time-domain reference of the coupled stability problem: Floquet
analysis (:mod:`whirlrom.solvers.floquet`) linearises it along its periodic orbit by
integrator sensitivities; its nonlinear simulation gives damping from free decay.

Feedback control
----------------
An optional linear controller closes the loop from measured signals to the propeller's control
inputs (the cyclic pitch ``pitch_1c``, ``pitch_1s``), ``u = K(s) y``::

    x_c' = A_c x_c + B_c y,    u = C_c x_c + D_c y,    y = Y (q - q_0),

with ``y`` named like the outputs of :meth:`whirlrom.coupling.CoupledSystem.to_control`
(structural DOFs ``theta``, ``psi``, ... or hub motions ``hub_x .. hub_psi``) and measured from
the coupled trim's static deflection ``q_0`` (so the trim is unchanged by the controller). The
controller states follow the propeller's in the state vector.
"""

from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .. import _validation as v
from ..hub_model import HubStateSpace
from ..labels import HUB_DOFS
from ..model.propeller_model import PropellerModel
from ..model.symbolic import N_PARAMS
from ..propeller import OperatingPoint
from ..structure import check_structure
from ..warnings import AssumptionWarning

__all__ = ["CoupledPropellerModel", "CoupledTrim", "CoupledSimulation"]

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class CoupledTrim(v.FrozenPickle):
    """Steady state of the coupled system: static structural deflection ``q`` under the steady
    hub loads, blade states of the propeller trim, all in one state vector ``z``.

    Parameters
    ----------
    op : OperatingPoint
        Flight condition trimmed at.
    z : ndarray, shape (2 n_dofs + n_blade_states,)
        Coupled state ``(q, q', x_b)`` with ``q' = 0`` and the propeller trim's states.
    q : ndarray, shape (n_dofs,)
        Static deflection solving ``K q = Phi^T F0`` (least squares if ``K`` is singular).
    hub_loads : ndarray, shape (6,)
        Steady hub loads ``F0`` of the propeller trim ``(Fx, Fy, Fz, Mx, My, Mz)``, N and N m.
    """

    op: OperatingPoint
    z: np.ndarray
    q: np.ndarray
    hub_loads: np.ndarray

    def __post_init__(self):
        for name in ("z", "q", "hub_loads"):
            object.__setattr__(self, name, v.frozen_array(getattr(self, name)))


@dataclass(frozen=True, eq=False)
class CoupledSimulation(v.FrozenPickle):
    """Time histories of the coupled nonlinear model.

    Parameters
    ----------
    t : ndarray, shape (n_t,)
        Time, s.
    q, q_dot : ndarray, shape (n_t, n_dofs)
        Generalised coordinates and rates (deviation-free, absolute values).
    blade_states : ndarray, shape (n_t, n_blade_states)
        Propeller states (per-blade states type-major in blade coordinates, then the
        rotor-level states).
    hub_motion : ndarray, shape (n_t, 6)
        ``X = Phi q`` (m, rad), columns in ``HUB_DOFS`` order.
    dofs : tuple of str
        Names of the generalised coordinates (the columns of ``q``), from the structure.
    controller_states : ndarray, shape (n_t, n_c), optional
        States of the feedback controller (empty without one).
    controls : ndarray, shape (n_t, n_u), optional
        The propeller's control inputs the controller commanded (columns
        ``control_names``, e.g. ``pitch_1c, pitch_1s`` in rad; zeros without a controller).
    control_names : tuple of str
        Names of the columns of ``controls``.
    """

    t: np.ndarray
    q: np.ndarray
    q_dot: np.ndarray
    blade_states: np.ndarray
    hub_motion: np.ndarray
    dofs: tuple[str, ...]
    controller_states: np.ndarray | None = None
    controls: np.ndarray | None = None
    control_names: tuple[str, ...] = ()

    def __post_init__(self):
        for name in ("t", "q", "q_dot", "blade_states", "hub_motion"):
            object.__setattr__(self, name, v.frozen_array(getattr(self, name)))
        object.__setattr__(self, "dofs", tuple(self.dofs))
        n_t = np.shape(self.t)[0]
        xc = np.zeros((n_t, 0)) if self.controller_states is None else self.controller_states
        u = np.zeros((n_t, len(self.control_names))) if self.controls is None else self.controls
        object.__setattr__(self, "controller_states", v.frozen_array(xc))
        object.__setattr__(self, "controls", v.frozen_array(u))
        object.__setattr__(self, "control_names", tuple(self.control_names))


class CoupledPropellerModel:
    """Structure coupled with the nonlinear propeller model (periodic, blade coordinates).

    Parameters
    ----------
    structure : Pylon2DOF or ModalStructure
        Provides ``M``, ``D(rotor_speed)`` (viscous + gyroscopic), ``K`` and ``Phi[6, n]``.
    propeller_model : PropellerModel
        The isolated-propeller model whose loads act on the hub.
    controller : HubStateSpace, optional
        Linear feedback controller ``u = K(s) y`` (module notes): a proper
        :class:`~whirlrom.hub_model.HubStateSpace` (``B[1], B[2], D[1], D[2]`` zero) whose
        inputs are measured signals (structural DOF names such as ``theta``, ``psi``, or
        ``hub_x .. hub_psi``) and whose outputs are control inputs of the propeller model
        (``pitch_1c``, ``pitch_1s``; those not named stay zero). None: no control.

    Notes
    -----
    State vector ``z = (q, q', x_b, x_c)``: ``n`` generalised coordinates, their rates, the
    propeller's states (per-blade states type-major in blade coordinates, then the rotor-level
    states) and the controller's states (none without a controller).
    """

    def __init__(self, structure, propeller_model: PropellerModel, controller: HubStateSpace | None = None):
        check_structure(structure)
        if not isinstance(propeller_model, PropellerModel):
            raise TypeError(f"propeller_model must be a PropellerModel, got {type(propeller_model).__name__}")
        self.structure = structure
        self.propeller_model = propeller_model
        self.controller = None if controller is None else self._check_controller(controller)
        self._cache: dict = {}

    def _check_controller(self, K) -> HubStateSpace:
        if not isinstance(K, HubStateSpace):
            raise TypeError(f"controller must be a whirlrom.HubStateSpace (u = K(s) y) or None, got "
                            f"{type(K).__name__}")
        if np.any(K.B[1:]) or np.any(K.D[1:]):
            raise ValueError("controller must be proper: its B[1], B[2], D[1], D[2] (input-derivative "
                             "terms) must be zero")
        signals = self.measurement_names
        bad_in = [lab for lab in K.inputs if lab not in signals]
        if bad_in:
            raise ValueError(f"controller inputs {bad_in} are not measured signals of the coupled model; "
                             f"valid are {signals}")
        controls = self.propeller_model.equations.controls
        bad_out = [lab for lab in K.outputs if lab not in controls]
        if bad_out:
            raise ValueError(f"controller outputs {bad_out} are not control inputs of the propeller "
                             f"model; valid are {controls}")
        return K

    @property
    def measurement_names(self) -> tuple[str, ...]:
        """Signals a controller may measure: the structural DOFs, then ``hub_x .. hub_psi``."""
        return tuple(self.structure.dofs) + tuple(f"hub_{d}" for d in HUB_DOFS)

    @property
    def n_controller_states(self) -> int:
        """Number of controller states (0 without a controller)."""
        return 0 if self.controller is None else self.controller.n_states

    def _measurement_matrix(self) -> np.ndarray:
        """``Y`` (n_y, n_dofs): the controller's measured signals per unit ``q``."""
        K = self.controller
        rows = np.vstack([np.eye(self.n_dofs), np.asarray(self.structure.Phi, float)])
        names = self.measurement_names
        return rows[[names.index(lab) for lab in K.inputs]]

    @property
    def n_dofs(self) -> int:
        """Number of generalised coordinates of the structure."""
        return np.asarray(self.structure.M).shape[0]

    @property
    def n_states(self) -> int:
        """Length of the coupled state ``(q, q', x_b, x_c)``."""
        return 2 * self.n_dofs + self.propeller_model.n_states + self.n_controller_states

    def _controller_state_names(self) -> tuple[str, ...]:
        return () if self.controller is None else tuple(f"ctrl.{s}" for s in self.controller.states)

    @property
    def state_names(self) -> tuple[str, ...]:
        """``q`` names, ``'<dof>_dot'`` rates, the propeller's states (blade coordinates), then
        the controller's ``'ctrl.<state>'``."""
        dofs = tuple(self.structure.dofs)
        return (dofs + tuple(f"{d}_dot" for d in dofs) + self.propeller_model.state_names
                + self._controller_state_names())

    @property
    def fixed_frame_state_names(self) -> tuple[str, ...]:
        """Names of the states after :meth:`to_fixed_frame`: the propeller's in multi-blade
        coordinates (``'beta_1c'``, ...; rotor-level states as they are), then the controller's."""
        dofs = tuple(self.structure.dofs)
        return (dofs + tuple(f"{d}_dot" for d in dofs) + self.propeller_model.multiblade_state_names
                + self._controller_state_names())

    def to_fixed_frame(self, azimuth: float) -> np.ndarray:
        """Transform of the coupled state to the fixed frame at blade 0's azimuth ``azimuth`` (rad).

        Parameters
        ----------
        azimuth : float
            Azimuth of blade 0, rad.

        Returns
        -------
        ndarray, shape (n_states, n_states)
            Identity on ``q``, ``q'``, the rotor-level and the controller states, the inverse
            multi-blade transform on the per-blade states.
        """
        n = 2 * self.n_dofs
        nb = self.propeller_model.n_states
        T = np.eye(self.n_states)
        T[n:n + nb, n:n + nb] = self.propeller_model.to_multiblade(azimuth)
        return T

    def _structure_matrices(self):
        """``M, D0, G1, K, Phi`` with ``D(Omega) = D0 + Omega G1`` (checked to be affine)."""
        st = self.structure
        M = np.asarray(st.M, float)
        K = np.asarray(st.K, float)
        Phi = np.asarray(st.Phi, float)
        D0 = np.asarray(st.D(0.0), float)
        G1 = np.asarray(st.D(1.0), float) - D0
        D2 = np.asarray(st.D(2.0), float)
        if not np.allclose(D2, D0 + 2.0 * G1, rtol=1e-12, atol=1e-12 * max(1.0, np.max(np.abs(D2)))):
            raise ValueError(
                "structure.D(rotor_speed) must be affine in the rotor speed (viscous + gyroscopic)"
            )
        return M, D0, G1, K, Phi

    def parameters(self, op: OperatingPoint, azimuth: float = 0.0) -> np.ndarray:
        """Parameter vector ``p`` of the :attr:`symbolic` functions at ``op``.

        Parameters
        ----------
        op : OperatingPoint
            Flight condition.
        azimuth : float
            Azimuth origin psi0, rad.

        Returns
        -------
        ndarray
            ``(V, Omega, rho, psi0)``, followed with a controller by the measured signals at the
            coupled trim (the controller acts on their deviation from it).
        """
        p = self.propeller_model._params(op, azimuth)
        if self.controller is None:
            return p
        return np.concatenate([p, self._measurement_matrix() @ self.trim(op).q])

    @property
    def symbolic(self) -> dict[str, ca.Function]:
        """CasADi functions ``ode(z, t, p) -> z'`` and ``jacobian(z, t, p) -> dz'/dz`` with
        ``p`` from :meth:`parameters` (``(V, Omega, rho, psi0)``, with a controller followed by
        the measured signals at the trim); built once per model."""
        if "symbolic" in self._cache:
            return self._cache["symbolic"]
        pm = self.propeller_model
        M, D0, G1, K, Phi = self._structure_matrices()
        n, nb, nc = self.n_dofs, pm.n_states, self.n_controller_states
        z = ca.SX.sym("z", 2 * n + nb + nc)
        t = ca.SX.sym("t")
        Kc = self.controller
        n_y = 0 if Kc is None else len(Kc.inputs)
        p = ca.SX.sym("p", N_PARAMS + n_y)
        q, qd, xb = z[:n], z[n : 2 * n], z[2 * n : 2 * n + nb]
        qdd = ca.SX.sym("qdd", n)
        u = ca.vertcat(Phi @ q, Phi @ qd, Phi @ qdd)
        pp = p[:N_PARAMS]
        if Kc is None:
            F = pm.equations.loads(xb, u, t, pp)
        else:
            xc = z[2 * n + nb :]
            y = ca.DM(self._measurement_matrix()) @ q - p[N_PARAMS:]
            uc = ca.DM(np.array(Kc.C)) @ xc + ca.DM(np.array(Kc.D[0])) @ y
            controls = pm.equations.controls
            c = ca.vertcat(*[uc[Kc.outputs.index(lab)] if lab in Kc.outputs else ca.SX(0.0)
                             for lab in controls])
            F = pm.equations.controlled_loads(xb, u, c, t, pp)
        r = M @ qdd + (D0 + p[1] * G1) @ qd + K @ q - Phi.T @ F
        # the loads are affine in the hub acceleration: r = J qdd + r0 exactly
        J = ca.jacobian(r, qdd)
        r0 = ca.substitute(r, qdd, ca.SX.zeros(n))
        qdd_sol = ca.solve(J, -r0)
        parts = [qd, qdd_sol]
        if nb:
            rates = (pm.equations.ode(xb, u, t, pp) if Kc is None
                     else pm.equations.controlled_ode(xb, u, c, t, pp))
            parts.append(ca.substitute(rates, qdd, qdd_sol))
        if nc:
            parts.append(ca.DM(np.array(Kc.A)) @ xc + ca.DM(np.array(Kc.B[0])) @ y)
        zdot = ca.vertcat(*parts)
        funcs = {
            "ode": ca.Function("coupled_ode", [z, t, p], [zdot], ["z", "t", "p"], ["zdot"]),
            "jacobian": ca.Function("coupled_jac", [z, t, p], [ca.jacobian(zdot, z)], ["z", "t", "p"], ["J"]),
        }
        if Kc is not None:
            funcs["controls"] = ca.Function("coupled_controls", [z, p], [c], ["z", "p"], ["u"])
        self._cache["symbolic"] = funcs
        return funcs

    def ode(self, op: OperatingPoint, azimuth: float = 0.0) -> ca.Function:
        """``(z, t) -> z'`` at ``op`` (flight condition and azimuth origin fixed).

        Parameters
        ----------
        op : OperatingPoint
            Flight condition.
        azimuth : float
            Azimuth origin psi0, rad.

        Returns
        -------
        casadi.Function
        """
        p = self.parameters(op, azimuth)
        z = ca.SX.sym("z", self.n_states)
        t = ca.SX.sym("t")
        return ca.Function("coupled_ode_op", [z, t], [self.symbolic["ode"](z, t, p)], ["z", "t"], ["zdot"])

    def trim(self, op: OperatingPoint) -> CoupledTrim:
        """Propeller trim with the hub at rest plus the static deflection ``K q = Phi^T F0``.

        Parameters
        ----------
        op : OperatingPoint
            Flight condition.

        Returns
        -------
        CoupledTrim

        Warns (AssumptionWarning) if the deflection tilts or displaces the disk in its plane,
        which the periodic-orbit linearisation about a constant state does not cover.
        """
        tr = self.propeller_model.trim(op)
        K = np.asarray(self.structure.K, float)
        Phi = np.asarray(self.structure.Phi, float)
        gen = Phi.T @ tr.hub_loads
        q0 = np.linalg.lstsq(K, gen, rcond=None)[0] if np.any(gen) else np.zeros(self.n_dofs)
        X0 = Phi @ q0
        if np.max(np.abs(X0[[1, 2, 4, 5]]), initial=0.0) > 1e-12 * max(1.0, np.max(np.abs(X0))):
            warnings.warn(
                f"the static deflection under the steady hub loads moves the disk in its plane "
                f"(X0 = {np.round(X0, 8)}); the coupled trim is not a constant state and the "
                "Floquet linearisation about it is approximate",
                AssumptionWarning,
                stacklevel=v.user_stacklevel(),
            )
        z0 = np.concatenate([q0, np.zeros(self.n_dofs), tr.states, np.zeros(self.n_controller_states)])
        return CoupledTrim(op=op, z=z0, q=q0, hub_loads=tr.hub_loads)

    def integrator(self, op: OperatingPoint, grid, *, rtol: float = 1e-10, atol: float = 1e-12, azimuth=0.0):
        """CVODES integrator of the coupled model from ``grid[0]`` with output at ``grid``.

        Parameters
        ----------
        op : OperatingPoint
            Flight condition (fixed during the integration).
        grid : array_like, shape (n_t,)
            Increasing output times, s; the integration starts at ``grid[0]``.
        rtol, atol : float
            CVODES relative and absolute tolerances (on the absolute state ``z``).
        azimuth : float
            Azimuth origin psi0, rad (blade k at ``Omega t + psi0 + 2 pi k / N``).

        Returns
        -------
        casadi.Function
            CasADi integrator; call it with ``x0=z0`` (shape (n_states,)) and read ``"xf"``,
            shape (n_states, n_t).
        """
        grid = np.asarray(grid, float)
        f = self.ode(op, azimuth)
        z = ca.SX.sym("z", self.n_states)
        t = ca.SX.sym("t")
        return ca.integrator(
            "coupled",
            "cvodes",
            {"x": z, "t": t, "ode": f(z, t)},
            float(grid[0]),
            grid,
            {"reltol": rtol, "abstol": atol, "max_num_steps": 200000},
        )

    def simulate(
        self,
        op: OperatingPoint,
        t,
        *,
        q0=None,
        q_dot0=None,
        rtol: float = 1e-10,
        atol: float = 1e-12,
    ) -> CoupledSimulation:
        """Nonlinear coupled response from an initial structural disturbance.

        Parameters
        ----------
        op : OperatingPoint
            Flight condition.
        t : array_like, shape (n_t,)
            Increasing output times, s.
        q0, q_dot0 : array_like, shape (n_dofs,), optional
            Initial generalised coordinates (added to the static trim deflection) and rates.
        rtol, atol : float
            Integrator tolerances (scale ``atol`` with the disturbance size).
        """
        t = v.real_array("t", t, ndim=1)
        if t.size < 2 or np.any(np.diff(t) <= 0):
            raise ValueError("t must be strictly increasing with at least 2 samples")
        n = self.n_dofs
        trim = self.trim(op)
        z0 = trim.z.copy()
        if q0 is not None:
            z0[:n] += v.real_array("q0", q0, shape=(n,))
        if q_dot0 is not None:
            z0[n : 2 * n] += v.real_array("q_dot0", q_dot0, shape=(n,))
        sol = self.integrator(op, t, rtol=rtol, atol=atol)(x0=z0)["xf"].full().T
        if not np.all(np.isfinite(sol)):
            raise FloatingPointError(f"coupled simulation diverged or failed at {op}")
        Phi = np.asarray(self.structure.Phi, float)
        nb = self.propeller_model.n_states
        controls = self.propeller_model.equations.controls
        if self.controller is None:
            u = np.zeros((t.size, len(controls)))
        else:
            fu = self.symbolic["controls"]
            u = np.asarray(fu.map(t.size)(sol.T, np.tile(self.parameters(op)[:, None], (1, t.size))).full()).T
        return CoupledSimulation(
            t=t,
            q=sol[:, :n],
            q_dot=sol[:, n : 2 * n],
            blade_states=sol[:, 2 * n : 2 * n + nb],
            hub_motion=sol[:, :n] @ Phi.T,
            dofs=tuple(self.structure.dofs),
            controller_states=sol[:, 2 * n + nb :],
            controls=u,
            control_names=tuple(controls),
        )
