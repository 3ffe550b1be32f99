"""Numerical evaluation of the symbolic propeller model: trim, linearisation (with the
multi-blade transform) and nonlinear time-domain simulation.
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .. import _validation as v
from ..aero.strip import AERO_SHORTHANDS, AeroModel, aero_model
from ..hub_model import HubStateSpace
from ..labels import HUB_DOFS, HUB_LOADS, PITCH_INPUTS
from ..propeller import OperatingPoint, Propeller
from ..warnings import StabilityWarning
from . import mbc
from .compiled import CompiledFunctions
from .hub_motion import FAMILY, FAMILY_PITCH, MOTION_SHAPES, ShapedMotion
from .shaped_simulation import grid_function, shaped_functions
from .symbolic import N_PARAMS, PropellerEquations, build_equations

__all__ = ["PropellerModel", "TrimResult", "LinearPropeller", "SimulationResult", "AERO_MODELS"]

log = logging.getLogger(__name__)

AERO_MODELS = AERO_SHORTHANDS  # the shorthand strings; any whirlrom.aero.AeroModel is accepted
INPUT_NAMES = HUB_DOFS + tuple(f"{d}_dot" for d in HUB_DOFS) + tuple(f"{d}_ddot" for d in HUB_DOFS)
INTEGRATION_METHODS = ("bdf", "adams")
"""CVODES linear multistep methods of :meth:`PropellerModel.simulate_shaped`."""
_TRIM_CACHE_SIZE = 64  # operating points whose trim a model keeps


@dataclass(frozen=True, eq=False)
class TrimResult(v.FrozenPickle):
    """Steady state of the isolated propeller with the hub at rest.

    Parameters
    ----------
    op : OperatingPoint
        Flight condition trimmed at.
    states : ndarray, shape (n_states,)
        Blade states in the model's type-major order (read-only).
    hub_loads : ndarray, shape (6,)
        Steady loads on the hub ``(Fx, Fy, Fz, Mx, My, Mz)``, N and N m (read-only).
    residual : float
        Max-norm of the state derivative at the solution.
    state_names : tuple of str
        Names of ``states`` in the same order, ``"<type>[<blade>]"`` (e.g. ``"beta[0]"``), then
        the rotor-level states; empty if not recorded.
    coning : float
        Steady out-of-plane blade angle reported by the blade model
        (:meth:`whirlrom.blades.BladeModel.coning`), rad; 0 for rigid blades.
    """

    op: OperatingPoint
    states: np.ndarray
    hub_loads: np.ndarray
    residual: float
    state_names: tuple[str, ...] = ()
    coning: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "states", v.frozen_array(self.states))
        object.__setattr__(self, "hub_loads", v.frozen_array(self.hub_loads))
        object.__setattr__(self, "state_names", tuple(self.state_names))

    @property
    def thrust(self) -> float:
        """Thrust ``Fx``, N (positive forward)."""
        return float(self.hub_loads[0])

    @property
    def torque(self) -> float:
        """Aerodynamic torque resisting rotation, ``-Mx``, N m (positive for a driven rotor)."""
        return float(-self.hub_loads[3])

    @property
    def power(self) -> float:
        """Shaft power absorbed, ``torque * Omega``, W."""
        return self.torque * self.op.rotor_speed


@dataclass(frozen=True, eq=False)
class LinearPropeller(HubStateSpace):
    """The linearised isolated propeller in multi-blade coordinates (time-invariant, N >= 3).

    A :class:`~whirlrom.hub_model.HubStateSpace` from the hub motion ``X`` (inputs
    ``x, y, z, phi, theta, psi``, m and rad) and its first two derivatives to the six hub loads
    (outputs ``Fx .. Mz``, N and N m)::

        z' = A z + B[0] X + B[1] X' + B[2] X'',    F = C z + D[0] X + D[1] X' + D[2] X''

    with the multi-blade states ``z`` named in :attr:`states` (e.g. ``beta_1c``, ``z1_s3_0``),
    plus what was linearised. Built by :meth:`PropellerModel.linearize`; with
    ``cyclic_pitch=True`` two more inputs follow the hub DOFs, the cyclic pitch ``pitch_1c``,
    ``pitch_1s`` (rad), whose columns of ``B[1], B[2], D[1], D[2]`` are zero (the strip models
    have no pitch-rate terms; ``docs/cyclic_pitch.md``).

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix, 1/s.
    B : array_like, shape (3, n, m)
        ``B[q]`` multiplies the q-th time derivative of the inputs (``m`` = 6, or 8 with the
        cyclic pitch).
    C : array_like, shape (6, n)
        Output matrix.
    D : array_like, shape (3, 6, m)
        ``D[q]`` multiplies the q-th time derivative of the inputs.
    inputs : sequence of str
        The hub DOFs ``x, y, z, phi, theta, psi``, optionally followed by ``pitch_1c, pitch_1s``.
    outputs : sequence of str
        The hub loads ``Fx, Fy, Fz, Mx, My, Mz``.
    states : sequence of str
        Multi-blade state names.
    mode_namer : object, optional
        Names the propeller modes of coupled systems (the hook of
        :attr:`whirlrom.coupling.CoupledSystem.mode_labels`); default: the blade model
        (:meth:`whirlrom.blades.BladeModel.name_modes`).
    propeller : Propeller
        The propeller linearised (keyword only, as the following).
    aero : str or object
        Aerodynamic model of the linearisation (its name, e.g. ``'wagner'``).
    op : OperatingPoint
        Flight condition.
    trim : TrimResult
        The steady state linearised about.
    azimuth : float
        Azimuth origin (rad) at which the periodic Jacobians were transformed.
    """

    propeller: Propeller = field(kw_only=True)
    aero: object = field(kw_only=True)
    op: OperatingPoint = field(kw_only=True)
    trim: TrimResult = field(kw_only=True)
    azimuth: float = field(default=0.0, kw_only=True)

    def __post_init__(self):
        super().__post_init__()
        if self.mode_namer is None:  # the blade model names the modes its states dominate
            object.__setattr__(self, "mode_namer", self.propeller.blade)

    def jacobian_form(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The matrices with the 18 stacked inputs ``u = (X, X', X'')`` of the Jacobians.

        Returns
        -------
        tuple of ndarray
            ``(A (n, n), B (n, 3 m), C (6, n), D (6, 3 m))`` with ``z' = A z + B u``,
            ``F = C z + D u``; columns ``x, ..., psi, x_dot, ..., psi_dot, x_ddot, ...``
            (:data:`INPUT_NAMES`; with the cyclic pitch each group of ``m = 8`` ends with
            ``pitch_1c, pitch_1s``). The inverse of ``B = Bj.reshape(n, 3, m).transpose(1, 0, 2)``.
        """
        n, m, p = self.n_states, len(self.inputs), len(self.outputs)
        Bj = self.B.transpose(1, 0, 2).reshape(n, 3 * m)
        Dj = self.D.transpose(1, 0, 2).reshape(p, 3 * m)
        return np.array(self.A), Bj, np.array(self.C), Dj


@dataclass(frozen=True, eq=False)
class SimulationResult(v.FrozenPickle):
    """Time histories of a nonlinear propeller simulation (read-only arrays).

    Parameters
    ----------
    t : ndarray, shape (n_t,)
        Time, s.
    hub_loads : ndarray, shape (n_t, 6)
        Loads on the hub (N, N m), including the steady loads.
    steady_loads : ndarray, shape (6,)
        Trim loads (subtract them for the perturbation loads).
    states : ndarray, shape (n_t, n_states)
        Blade states (type-major order); only the final state, shape (1, n_states), from
        ``simulate_shaped(..., states='last')``.
    hub_motion : ndarray, shape (n_t, 6)
        Prescribed hub motion ``X(t)`` (m, rad).
    op : OperatingPoint
        Flight condition simulated.
    state_names : tuple of str
        Names of the columns of ``states``, ``"<type>[<blade>]"``; empty if not recorded.
    pitch : ndarray, shape (n_t, 2), optional
        Prescribed cyclic pitch ``(pitch_1c, pitch_1s)``, rad; zeros when none was given.
    """

    t: np.ndarray
    hub_loads: np.ndarray
    steady_loads: np.ndarray
    states: np.ndarray
    hub_motion: np.ndarray
    op: OperatingPoint
    state_names: tuple[str, ...] = ()
    pitch: np.ndarray | None = None

    def __post_init__(self):
        for name in ("t", "hub_loads", "steady_loads", "states", "hub_motion"):
            object.__setattr__(self, name, v.frozen_array(getattr(self, name)))
        object.__setattr__(self, "state_names", tuple(self.state_names))
        pitch = np.zeros((self.t.size, len(PITCH_INPUTS))) if self.pitch is None else self.pitch
        object.__setattr__(self, "pitch", v.frozen_array(pitch))

    @property
    def perturbation_loads(self) -> np.ndarray:
        """``hub_loads - steady_loads``, shape (n_t, 6) (read-only)."""
        return v.frozen_array(self.hub_loads - self.steady_loads, copy=False)

    def load(self, label: str) -> np.ndarray:
        """One hub-load history by label.

        Parameters
        ----------
        label : str
            ``'Fx'`` ... ``'Mz'``.
        """
        return self.hub_loads[:, HUB_LOADS.index(v.choice("label", label, HUB_LOADS))]


class PropellerModel:
    """Isolated-propeller model, built symbolically with CasADi.

    Parameters
    ----------
    propeller : Propeller
        Geometry, aerodynamics and blade model (``propeller.blade``).
    aero : AeroModel or str
        Strip aerodynamics: an :class:`~whirlrom.aero.AeroModel` such as
        :class:`~whirlrom.aero.Wagner` (R. T. Jones's two-state approximation, two lag states
        per strip, time constants from the local relative speed) or
        :class:`~whirlrom.aero.QuasiSteady`; the strings ``'wagner'`` and ``'quasi-steady'``
        are shorthands for them.

    Attributes
    ----------
    aero : AeroModel
        The aerodynamic model object.

    Notes
    -----
    One symbolic build serves every operating point: airspeed, rotor speed, density and
    azimuth origin are parameters of the CasADi functions.
    """

    def __init__(self, propeller: Propeller, aero: AeroModel | str = "wagner"):
        if not isinstance(propeller, Propeller):
            raise TypeError(f"propeller must be a whirlrom.Propeller, got {type(propeller).__name__}")
        self.propeller = propeller
        self.aero: AeroModel = aero_model(aero)
        self.equations: PropellerEquations = build_equations(propeller, self.aero)
        self._build_numeric()
        # per-model caches (values are immutable, so sharing them is safe): trims by
        # operating point, the compiled simulation functions by motion shape, integrators by
        # time grid and settings
        self._trims: dict = {}
        self._shaped: dict[str, tuple] = {}
        self._integrators: dict = {}

    def __repr__(self) -> str:
        p = self.propeller
        return (
            f"PropellerModel(N={p.n_blades}, strips={p.n_strips}, blade={p.blade_model!r}, "
            f"aero={self.aero!r}, states={self.n_states})"
        )

    def __reduce__(self):
        # CasADi functions are rebuilt on unpickling: the model is defined by its parameters
        return (PropellerModel, (self.propeller, self.aero))

    @property
    def n_states(self) -> int:
        """Length of the state vector (per-blade states of all blades, then rotor states)."""
        return self.equations.n_states

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the states (blade coordinates): ``'<type>[<blade>]'``, then the rotor states."""
        return self.equations.state_names

    @property
    def multiblade_state_names(self) -> tuple[str, ...]:
        """Names of the states in multi-blade coordinates (``'<type>_<coord>'``, then the rotor
        states), the order of :meth:`linearize` and :meth:`to_multiblade`."""
        eq = self.equations
        return mbc.state_names(eq.state_types, eq.n_blades, eq.rotor_states)

    def to_multiblade(self, azimuth: float) -> np.ndarray:
        """``T^-1(psi)``: multi-blade states from blade-coordinate states at blade 0's azimuth.

        Parameters
        ----------
        azimuth : float
            Azimuth of blade 0, rad.

        Returns
        -------
        ndarray, shape (n_states, n_states)
            Identity on the rotor-level states.
        """
        eq = self.equations
        return mbc.state_transform(eq.n_types, eq.n_blades, azimuth, eq.n_rotor, inverse=True)

    def _build_numeric(self):
        eq = self.equations
        x = ca.SX.sym("x", eq.n_states)
        u = ca.SX.sym("u", 18)
        t = ca.SX.sym("t")
        p = ca.SX.sym("p", N_PARAMS)
        f = eq.ode(x, u, t, p)
        g = eq.loads(x, u, t, p)
        self._jac = ca.Function(
            "jacobians",
            [x, u, t, p],
            [ca.jacobian(f, x), ca.jacobian(f, u), ca.jacobian(g, x), ca.jacobian(g, u)],
        )
        # Jacobians in the control inputs (cyclic pitch) at c = 0, built apart from the hub
        # Jacobians above so that those stay exactly what they are without control inputs
        c = ca.SX.sym("c", len(eq.controls))
        fc, gc = eq.controlled_ode(x, u, c, t, p), eq.controlled_loads(x, u, c, t, p)
        zero_c = ca.SX.zeros(c.numel())
        self._jac_controls = ca.Function(
            "control_jacobians",
            [x, u, t, p],
            [ca.substitute(ca.jacobian(fc, c), c, zero_c), ca.substitute(ca.jacobian(gc, c), c, zero_c)],
        )
        if eq.n_states:
            res = ca.Function("trim_residual", [x, p], [eq.ode(x, ca.DM.zeros(18), 0.0, p)])
            self._rootfinder = ca.rootfinder(
                "trim",
                "newton",
                res,
                {"abstol": 1e-13, "abstolStep": 1e-15, "max_iter": 50, "error_on_fail": False},
            )
        else:
            self._rootfinder = None

    # ------------------------------------------------------------------------------------
    def _params(self, op: OperatingPoint, azimuth: float = 0.0) -> np.ndarray:
        if not isinstance(op, OperatingPoint):
            raise TypeError(f"op must be a whirlrom.OperatingPoint, got {type(op).__name__}")
        if op.airspeed == 0.0 and op.rotor_speed == 0.0 and op.density > 0:
            raise ValueError(
                "op: airspeed and rotor_speed are both 0, so the blades see no relative wind; "
                "give airspeed > 0 or rotor_speed > 0 (or density = 0 to switch the aerodynamics off)"
            )
        return np.array([op.airspeed, op.rotor_speed, op.density, azimuth], dtype=float)

    def trim(self, op: OperatingPoint) -> TrimResult:
        """Steady state with the hub at rest, by Newton root finding on the state derivative.

        Parameters
        ----------
        op : OperatingPoint

        Returns
        -------
        TrimResult
            Steady blade states (coning, Wagner lag states) and steady hub loads.
        """
        p = self._params(op)
        key = (op.airspeed, op.rotor_speed, op.density)
        cached = self._trims.get(key)
        if cached is not None:
            return cached
        n = self.n_states
        if n:
            prop = self.propeller
            guess = {**prop.blade.trim_guess(prop, op), **self.aero.trim_guess(prop, op)}
            x0 = self._rootfinder(self.equations.state_vector(guess), p).full().ravel()
            resid = float(np.max(np.abs(self.equations.ode(x0, np.zeros(18), 0.0, p).full())))
            scale = max(1.0, float(np.max(np.abs(x0))))
            if not np.all(np.isfinite(x0)) or resid > 1e-8 * scale * max(1.0, op.rotor_speed):
                raise RuntimeError(
                    f"trim did not converge at {op} (residual {resid:.3e}); the blades may diverge "
                    "statically (check the flap spring)"
                )
        else:
            x0, resid = np.zeros(0), 0.0
        F = self.equations.loads(x0, np.zeros(18), 0.0, p).full().ravel()
        coning = self.propeller.blade.coning(self.equations.blade_states(x0, 0)) if n else 0.0
        result = TrimResult(
            op=op, states=x0, hub_loads=F, residual=resid, state_names=self.state_names, coning=float(coning)
        )
        if len(self._trims) >= _TRIM_CACHE_SIZE:
            self._trims.pop(next(iter(self._trims)))
        self._trims[key] = result
        return result

    def _periodic_jacobians(self, trim: TrimResult, azimuth: float):
        p = self._params(trim.op, azimuth)
        return [m.full() for m in self._jac(trim.states, np.zeros(18), 0.0, p)]

    def linearize(
        self, op: OperatingPoint, azimuth: float = 0.0, check_invariance: bool = True, *,
        cyclic_pitch: bool = False,
    ) -> LinearPropeller:
        """Linearise about the trim and transform to multi-blade coordinates.

        Parameters
        ----------
        op : OperatingPoint
        azimuth : float
            Azimuth origin (rad) at which the periodic blade-coordinate Jacobians are taken;
            the transformed matrices do not depend on it for N >= 3.
        check_invariance : bool
            Repeat the transform at a second azimuth and raise if the matrices differ
            (a modelling assumption check: isotropic rotor, axisymmetric flow, N >= 3).
        cyclic_pitch : bool
            Also expose the cyclic-pitch inputs ``pitch_1c``, ``pitch_1s`` (rad), after the six
            hub DOFs (inputs ``x .. psi, pitch_1c, pitch_1s``). Their columns of ``B[0]``,
            ``D[0]`` are the Jacobians in the pitch (which enters the strips' angle of attack
            only, so ``B[1], B[2], D[1], D[2]`` are zero there); the hub-DOF columns are the
            same numbers as without them.

        Returns
        -------
        LinearPropeller

        Raises
        ------
        ValueError
            For fewer than 3 blades (the transformed system is periodic then).

        Warns
        -----
        StabilityWarning
            When the isolated propeller is unstable (pulse identification assumes stability).
        """
        N = self.propeller.n_blades
        if N < 3:
            raise ValueError(
                f"n_blades = {N}: the multi-blade transform gives a time-invariant system only "
                "for N >= 3; use simulate() (and Floquet analysis) for two-bladed rotors"
            )
        azimuth = v.real_scalar("azimuth", azimuth)
        if not isinstance(cyclic_pitch, bool | np.bool_):
            raise TypeError(f"cyclic_pitch must be a bool, got {cyclic_pitch!r}")
        trim = self.trim(op)
        Anr, Bnr, Cnr, D = self._transformed(trim, azimuth)
        n = Anr.shape[0]
        B3 = Bnr.reshape(n, 3, 6).transpose(1, 0, 2)
        D3 = D.reshape(6, 3, 6).transpose(1, 0, 2)
        inputs = HUB_DOFS
        checks = []
        if cyclic_pitch:
            Bc, Dc = self._control_columns(trim, azimuth)
            B3 = np.concatenate([B3, np.zeros((3, n, Bc.shape[1]))], axis=2)
            D3 = np.concatenate([D3, np.zeros((3, 6, Dc.shape[1]))], axis=2)
            B3[0, :, 6:], D3[0, :, 6:] = Bc, Dc
            inputs = HUB_DOFS + PITCH_INPUTS
            if check_invariance and Anr.size:
                Bc2 = self._control_columns(trim, azimuth + 0.6180339887)[0]
                checks.append(("B (cyclic pitch)", Bc, Bc2))
        if check_invariance and Anr.size:
            A2, B2, C2, _ = self._transformed(trim, azimuth + 0.6180339887)
            for name, M1, M2 in (("A", Anr, A2), ("B", Bnr, B2), ("C", Cnr, C2), *checks):
                scale = max(np.max(np.abs(M1)), 1e-300)
                if np.max(np.abs(M1 - M2)) > 1e-8 * scale:
                    raise RuntimeError(
                        f"multi-blade system matrix {name} depends on the azimuth; the rotor is not "
                        "isotropic in axisymmetric flow, use Floquet analysis"
                    )
        names = self.multiblade_state_names
        lin = LinearPropeller(
            A=Anr,
            B=B3,
            C=Cnr,
            D=D3,
            inputs=inputs,
            outputs=HUB_LOADS,
            states=names,
            propeller=self.propeller,
            aero=self.aero,
            op=op,
            trim=trim,
            azimuth=azimuth,
        )
        if not lin.is_stable:
            poles = lin.poles()
            unstable = poles[poles.real > 0]
            warnings.warn(
                f"the isolated propeller is unstable at {op}: poles {np.round(unstable, 4)} 1/s "
                "have positive real parts; its transfer matrix is not the response of a decaying "
                "pulse (use an exponential window, or check the blade parameters)",
                StabilityWarning,
                stacklevel=v.user_stacklevel(),
            )
        return lin

    def _control_columns(self, trim: TrimResult, azimuth: float):
        """Multi-blade ``B`` (n, 2) and ``D`` (6, 2) columns of the cyclic-pitch inputs.

        The pitch inputs live in the fixed frame already (the azimuth dependence of each
        blade's pitch is inside the equations), so only the states are transformed:
        ``B_nr = T^-1 B`` and no ``T'`` term.
        """
        p = self._params(trim.op, azimuth)
        Bc, Dc = (m.full() for m in self._jac_controls(trim.states, np.zeros(18), 0.0, p))
        eq = self.equations
        Tinv = mbc.state_transform(eq.n_types, eq.n_blades, azimuth, eq.n_rotor, inverse=True)
        return Tinv @ Bc, Dc

    def _transformed(self, trim: TrimResult, azimuth: float):
        A, B, C, D = self._periodic_jacobians(trim, azimuth)
        eq = self.equations
        Anr, Bnr, Cnr = mbc.transform_linear_system(
            A, B, C, eq.n_types, eq.n_blades, azimuth, trim.op.rotor_speed, eq.n_rotor
        )
        return Anr, Bnr, Cnr, D

    # ------------------------------------------------------------------------------------
    def simulate(
        self,
        op: OperatingPoint,
        hub_motion: Callable | None,
        t,
        *,
        pitch: Callable | None = None,
        x0=None,
        azimuth: float = 0.0,
        rtol: float = 1e-10,
        atol: float = 1e-12,
        max_num_steps: int = 100000,
    ) -> SimulationResult:
        """Nonlinear response to a prescribed hub motion (CVODES, no linearisation inside).

        Parameters
        ----------
        op : OperatingPoint
        hub_motion : callable, ShapedMotion or None
            ``X(t)``: a function of the time symbol returning the 6 hub DOFs
            ``(x, y, z, phi, theta, psi)`` (m, rad), written with CasADi (or numpy ufunc)
            operations so that it can be differentiated twice symbolically, e.g.
            ``lambda t: [0, 0, 0, 0, 1e-4 * casadi.sin(20 * t), 0]``; or a
            :class:`~whirlrom.model.hub_motion.ShapedMotion` (pulses, sines, ramps, of the hub
            or of the cyclic pitch), which runs on code compiled once per model
            (:meth:`simulate_shaped`, BDF method) unless ``pitch`` is given too.
            ``None``: hub at rest.
        t : array_like, shape (n_t,)
            Increasing output times, s; integration starts at ``t[0]``.
        pitch : callable or None
            Cyclic pitch ``(pitch_1c(t), pitch_1s(t))``, rad: a function of the time symbol
            returning 2 CasADi expressions, e.g. ``lambda t: [1e-4 * casadi.sin(20 * t), 0]``;
            blade k pitches by ``pitch_1c cos psi_k + pitch_1s sin psi_k``. No derivatives are
            needed, but CVODES resolves a discontinuity poorly: smooth steps (``erf``, ``tanh``)
            integrate best. ``None``: no cyclic pitch (the model's equations without it).
        x0 : array_like, optional
            Initial states (blade coordinates, type-major, then the rotor-level states); the
            trim by default.
        azimuth : float
            Azimuth origin, rad.
        rtol, atol : float
            Integrator tolerances. The integration runs on the deviation from the trim, so
            ``atol`` acts on the perturbation: scale it with the excitation amplitude.
        max_num_steps : int
            CVODES step limit.

        Returns
        -------
        SimulationResult
        """
        if isinstance(hub_motion, ShapedMotion):
            if pitch is None:
                return self.simulate_shaped(op, hub_motion, t, x0=x0, azimuth=azimuth, rtol=rtol, atol=atol,
                                            max_num_steps=max_num_steps)
            if hub_motion.moves_pitch:
                raise ValueError("pitch= is given and the ShapedMotion moves the cyclic pitch too; give "
                                 "the pitch in one place")
        pnum = self._params(op, v.real_scalar("azimuth", azimuth))
        t = _time_grid(t)
        rtol = v.real_scalar("rtol", rtol, low=0.0, low_open=True)
        atol = v.real_scalar("atol", atol, low=0.0, low_open=True)
        ts = ca.SX.sym("t")
        U = hub_motion_inputs(hub_motion, ts)
        P = None if pitch is None else pitch_inputs(pitch, ts)
        trim = self.trim(op)
        n = self.n_states
        x0 = trim.states if x0 is None else v.real_array("x0", x0, shape=(n,))
        eq = self.equations
        u_fun = ca.Function("u_of_t", [ts], [U])
        U_grid = np.asarray(u_fun.map(t.size)(t[None, :]).full()).T  # (n_t, 18)
        if not np.all(np.isfinite(U_grid)):
            raise ValueError("hub_motion is not finite at some of the requested times t")
        P_grid = None
        if P is not None:
            P_grid = np.asarray(ca.Function("c_of_t", [ts], [P]).map(t.size)(t[None, :]).full()).T
            if not np.all(np.isfinite(P_grid)):
                raise ValueError("pitch is not finite at some of the requested times t")
        if n:
            dx = ca.SX.sym("dx", n)
            if P is None:
                ode = eq.ode(ca.DM(trim.states) + dx, U, ts, pnum)
            else:
                ode = eq.controlled_ode(ca.DM(trim.states) + dx, U, P, ts, pnum)
            F = ca.integrator(
                "sim",
                "cvodes",
                {"x": dx, "t": ts, "ode": ode},
                float(t[0]),
                t,
                {"reltol": rtol, "abstol": atol, "max_num_steps": int(max_num_steps)},
            )
            sol = F(x0=x0 - trim.states)
            X_grid = trim.states[:, None] + sol["xf"].full()  # (n, n_t)
        else:
            X_grid = np.zeros((0, t.size))
        p_grid = np.tile(pnum[:, None], (1, t.size))
        if P is None:
            loads = eq.loads.map(t.size)(X_grid, U_grid.T, t[None, :], p_grid)
        else:
            loads = eq.controlled_loads.map(t.size)(X_grid, U_grid.T, P_grid.T, t[None, :], p_grid)
        return self._result(op, t, trim, X_grid, U_grid, np.asarray(loads.full()).T, P_grid)

    def simulate_shaped(
        self,
        op: OperatingPoint,
        motion: ShapedMotion,
        t,
        *,
        x0=None,
        azimuth: float = 0.0,
        rtol: float = 1e-10,
        atol: float = 1e-12,
        max_num_steps: int = 100000,
        method: str = "bdf",
        states: str = "all",
    ) -> SimulationResult:
        """Nonlinear response to a :class:`~whirlrom.model.hub_motion.ShapedMotion`, on
        compiled code.

        The propeller ODE and hub loads with the trim, the operating point and the motion's
        amplitude, direction and shape parameters as inputs are compiled once per model and
        shape (in the background, :mod:`whirlrom.model.compiled`; CasADi's virtual machine
        runs until the compiled code is ready, with identical results). Integrators are kept
        per time grid and settings, trims per operating point.

        Parameters
        ----------
        op : OperatingPoint
            Flight condition (the integration starts from its trim unless ``x0`` is given).
        motion : ShapedMotion
            The hub motion, or the cyclic pitch (``ShapedMotion(..., dof="pitch_1c")``, or
            ``pitch_direction=``): its motions run on a second compiled family with the pitch
            inputs (:data:`whirlrom.model.hub_motion.FAMILY_PITCH`), built on first use.
        t : array_like, shape (n_t,)
            Increasing output times, s; integration starts at ``t[0]``.
        x0 : array_like, optional
            Initial states (blade coordinates); the trim by default.
        azimuth : float
            Azimuth origin, rad.
        rtol : float
            CVODES relative tolerance (on the deviation from the trim).
        atol : float
            CVODES absolute tolerance of the deviation (scale it with the amplitude).
        max_num_steps : int
            CVODES step limit.
        method : {'bdf', 'adams'}
            CVODES linear multistep method: backward differentiation (stiff problems) or
            Adams-Moulton (non-stiff: the propeller at output steps of a pulse record; higher
            order, fewer steps for the same tolerance), both with Newton iterations.
        states : {'all', 'last'}
            Keep the state history (``states`` of shape (n_t, n_states)) or only the final
            state (shape (1, n_states): enough to continue the integration; the history is
            the largest array of a run and costs time to transfer).

        Returns
        -------
        SimulationResult
        """
        if not isinstance(motion, ShapedMotion):
            raise TypeError(f"motion must be a whirlrom.model.hub_motion.ShapedMotion, got "
                            f"{type(motion).__name__}")
        pnum = self._params(op, v.real_scalar("azimuth", azimuth))
        t = _time_grid(t)
        rtol = v.real_scalar("rtol", rtol, low=0.0, low_open=True)
        atol = v.real_scalar("atol", atol, low=0.0, low_open=True)
        method = v.choice("method", method, INTEGRATION_METHODS)
        states = v.choice("states", states, ("all", "last"))
        max_num_steps = v.integer("max_num_steps", max_num_steps, low=1)
        trim = self.trim(op)
        n = self.n_states
        x0 = trim.states if x0 is None else v.real_array("x0", x0, shape=(n,))
        run = grid_function(self, motion.family, t, rtol, atol, max_num_steps, method, states)
        P = np.concatenate([trim.states, pnum, motion.values()])
        out = run(x0 - trim.states, P)
        loads = np.asarray(out[0]).T
        U_grid = np.asarray(out[1]).T
        pitch = np.asarray(out[2]).T
        if not (np.all(np.isfinite(U_grid)) and np.all(np.isfinite(pitch))):
            raise ValueError("the motion is not finite at some of the requested times t")
        X = np.asarray(out[3]) if n else np.zeros((0, t.size if states == "all" else 1))
        return self._result(op, t, trim, X, U_grid, loads, pitch)

    def compiled_code(self, shape: str = "gaussian", *, cyclic_pitch: bool = False) -> CompiledFunctions:
        """The compiled simulation functions of the shaped motions (built on first use; one
        build serves every shape, :data:`whirlrom.model.hub_motion.FAMILY`).

        Parameters
        ----------
        shape : str
            One of :data:`whirlrom.model.hub_motion.MOTION_SHAPES` (all share the build).
        cyclic_pitch : bool
            The build of the motions that move the cyclic pitch
            (:data:`whirlrom.model.hub_motion.FAMILY_PITCH`) instead.

        Returns
        -------
        CompiledFunctions
            ``.wait()`` blocks until the background build is done, ``.compiled`` tells
            whether compiled code is in use, ``.status`` describes it.
        """
        v.choice("shape", shape, tuple(MOTION_SHAPES))
        return shaped_functions(self, FAMILY_PITCH if cyclic_pitch else FAMILY)[0]

    def _result(self, op, t, trim, X_grid, U_grid, loads, pitch=None) -> SimulationResult:
        if not np.all(np.isfinite(loads)):
            raise FloatingPointError(
                f"simulation produced non-finite hub loads at {op}; reduce the excitation amplitude "
                "or check the model parameters"
            )
        return SimulationResult(
            t=t,
            hub_loads=loads,
            steady_loads=trim.hub_loads,
            states=X_grid.T,  # (n_t, n) or, for states='last', (1, n)
            hub_motion=U_grid[:, :6],
            op=op,
            state_names=self.state_names,
            pitch=pitch,
        )


def _time_grid(t) -> np.ndarray:
    t = v.real_array("t", t, ndim=1)
    if t.size < 2 or np.any(np.diff(t) <= 0):
        raise ValueError(f"t must be strictly increasing with at least 2 samples, got {t.size} samples")
    return t


def pitch_inputs(pitch, ts: ca.SX) -> ca.SX:
    """``(pitch_1c, pitch_1s)`` (2 x 1 SX) from a user cyclic-pitch function of the time symbol ``ts``.

    Raises TypeError if the function cannot be evaluated symbolically, ValueError for a wrong
    number of values.
    """
    if not callable(pitch):
        raise TypeError(
            f"pitch must be a callable (pitch_1c(t), pitch_1s(t)) or None, got {type(pitch).__name__}")
    try:
        Ps = pitch(ts)
        if isinstance(Ps, ca.Function):
            raise TypeError
        if isinstance(Ps, list | tuple | np.ndarray):
            Ps = ca.vertcat(*[xi if isinstance(xi, ca.SX) else ca.SX(xi)
                              for xi in np.ravel(np.asarray(Ps, dtype=object))])
        Ps = ca.SX(Ps)
    except Exception as exc:  # noqa: BLE001 - any failure means "not a CasADi expression of t"
        raise TypeError(
            "pitch must be a function of time written with CasADi (or numpy ufunc) operations: it "
            f"is called with a casadi.SX time symbol and must return 2 expressions; calling it failed "
            f"with: {exc!r}"
        ) from exc
    if Ps.numel() != len(PITCH_INPUTS):
        raise ValueError(f"pitch must return {len(PITCH_INPUTS)} values {PITCH_INPUTS}, got {Ps.numel()}")
    Ps = ca.reshape(Ps, len(PITCH_INPUTS), 1)
    probe = np.asarray(ca.Function("probe", [ts], [Ps])(0.1234567).full(), dtype=float)
    if not np.all(np.isfinite(probe)):
        raise TypeError(
            "pitch returned non-finite values for a symbolic time (functions of the math module turn "
            "the symbol into NaN); use casadi or numpy functions (casadi.sin, numpy.exp, ...)"
        )
    return Ps


def hub_motion_inputs(hub_motion, ts: ca.SX) -> ca.SX:
    """``(X, X', X'')`` (18 x 1 SX) from a user hub-motion function of the time symbol ``ts``.

    Raises TypeError if the function cannot be evaluated symbolically or is not smooth.
    """
    if hub_motion is None:
        return ca.SX.zeros(18)
    if not callable(hub_motion):
        raise TypeError(f"hub_motion must be a callable X(t) or None, got {type(hub_motion).__name__}")
    try:
        Xs = hub_motion(ts)
        if isinstance(Xs, ca.Function):
            raise TypeError
        if isinstance(Xs, list | tuple | np.ndarray):
            Xs = ca.vertcat(
                *[
                    ca.SX(xi) if not isinstance(xi, ca.SX) else xi
                    for xi in np.ravel(np.asarray(Xs, dtype=object))
                ]
            )
        Xs = ca.SX(Xs)
    except Exception as exc:  # noqa: BLE001 - any failure means "not symbolic-differentiable"
        raise TypeError(
            "hub_motion must be a CasADi-differentiable function of time: it is called with a "
            "casadi.SX time symbol and must return 6 expressions built with casadi (or numpy "
            f"ufunc) operations, without Python branching on t; calling it failed with: {exc!r}"
        ) from exc
    if Xs.numel() != 6:
        raise ValueError(f"hub_motion must return 6 values (x, y, z, phi, theta, psi), got {Xs.numel()}")
    Xs = ca.reshape(Xs, 6, 1)
    Xd = ca.jacobian(Xs, ts)
    Xdd = ca.jacobian(Xd, ts)
    if not _is_smooth(ca.vertcat(Xs, Xd, Xdd)):
        raise TypeError(
            "hub_motion must be smooth (twice differentiable in t): it uses a non-smooth "
            "operation (if_else, sign, floor, comparisons, ...); write pulses with smooth "
            "functions such as exp, sin, cos"
        )
    U = ca.vertcat(Xs, Xd, Xdd)
    # CasADi converts a symbol to float as NaN, so math.sin(t) and friends silently give NaN
    probe = np.asarray(ca.Function("probe", [ts], [U])(0.1234567).full(), dtype=float)
    if not np.all(np.isfinite(probe)):
        raise TypeError(
            "hub_motion must be a CasADi-differentiable function of time: it returned non-finite "
            "values for a symbolic time (functions of the math module turn the symbol into NaN); "
            "use casadi or numpy functions (casadi.sin, numpy.exp, ...)"
        )
    return U


def _is_smooth(expr: ca.SX) -> bool:
    try:
        return bool(expr.is_smooth())
    except AttributeError:  # older CasADi: accept
        return True
