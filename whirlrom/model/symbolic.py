"""Symbolic (CasADi) equations of an isolated propeller, assembled from a blade model and an
aerodynamic model. No numbers are evaluated here; :mod:`whirlrom.model.propeller_model` turns
these expressions into trim, linearisation and simulation.

Assembly
--------
For every blade ``k`` the blade model (:class:`whirlrom.blades.BladeModel`) places its strips
as functions of its DOFs; the hub motion moves them; their velocities and accelerations follow
by differentiation. The aerodynamic model (:class:`whirlrom.aero.AeroModel`) gives each strip's
aerodynamic force and the rates of its strip states; the strips' lumped masses add their
d'Alembert loads ``-m a``. The blade's equations (e.g. the hinge moment balance) are affine in
its accelerations and are solved for them; the hub loads are the sums over all strips. Models
with rotor-level states then receive the aerodynamic totals for those states' rates.

Variables
---------
``x``  states: the per-blade block, *type-major* (``x[i * N + k]`` is state type ``i`` of blade
       ``k``; types: the blade's coordinates and rates, e.g. ``beta``, ``beta_dot``, then the
       aerodynamic strip states ``<name>_s<j>`` per strip ``j``, e.g. ``z1_s0, z2_s0, z1_s1, ...``),
       followed by the aerodynamic model's rotor-level (fixed-frame) states. Type-major ordering
       makes the multi-blade transform a Kronecker product.
``u``  hub motion and its derivatives ``(X, X', X'')`` (18), ``X = (x, y, z, phi, theta, psi)``.
``c``  cyclic blade pitch ``(pitch_1c, pitch_1s)`` (2), rad: blade ``k`` pitches by
       ``pitch_1c cos psi_k + pitch_1s sin psi_k`` on top of its built-in pitch (the
       swashplate's cyclic pitch in the hub frame). Only :attr:`PropellerEquations.controlled_ode`
       and :attr:`~PropellerEquations.controlled_loads` take it; ``ode`` and ``loads`` are the
       same expressions at ``c = 0`` (constant-folded, so identical to a model without it).
``t``  time, s.
``p``  ``(V, Omega, rho, psi0)``: airspeed m/s, rotor speed rad/s, density kg/m^3 and the
       azimuth origin rad (blade k sits at ``psi_k = Omega t + psi0 + 2 pi k / N``).

Loads are those the propeller exerts on the hub, in the non-rotating, undeflected hub axes,
moments about the (displaced) hub centre (the conventions of the project's documentation).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..aero.strip import AeroModel, RotorLoads, StripFlow, aero_model
from ..blades import BladeFrame, StripState
from ..labels import PITCH_INPUTS
from ..propeller import Propeller

__all__ = ["PropellerEquations", "build_equations", "rotation_matrix"]

N_PARAMS = 4  # V, Omega, rho, psi0


@dataclass(frozen=True, eq=False)
class PropellerEquations:
    """CasADi functions of one propeller model.

    Parameters
    ----------
    ode : casadi.Function
        ``(x, u, t, p) -> x'``.
    loads : casadi.Function
        ``(x, u, t, p) -> F`` hub loads (6,), N and N m.
    state_types : tuple of str
        Names of the per-blade state types (length ``n_types``): the blade's, then the
        aerodynamic strip states.
    n_blades : int
        Number of blades N.
    rotor_states : tuple of str
        Names of the rotor-level (fixed-frame) states after the per-blade block.
    controlled_ode : casadi.Function, optional
        ``(x, u, c, t, p) -> x'`` with the control inputs ``c`` (:attr:`controls`).
    controlled_loads : casadi.Function, optional
        ``(x, u, c, t, p) -> F``.
    controls : tuple of str
        Names of the control inputs ``c`` (default the cyclic pitch ``pitch_1c, pitch_1s``, rad).
    """

    ode: ca.Function
    loads: ca.Function
    state_types: tuple[str, ...]
    n_blades: int
    rotor_states: tuple[str, ...] = ()
    controlled_ode: ca.Function | None = None
    controlled_loads: ca.Function | None = None
    controls: tuple[str, ...] = PITCH_INPUTS

    @property
    def n_types(self) -> int:
        """Number of per-blade state types."""
        return len(self.state_types)

    @property
    def n_rotor(self) -> int:
        """Number of rotor-level states."""
        return len(self.rotor_states)

    @property
    def n_states(self) -> int:
        """Length of the state vector, ``n_types N + n_rotor``."""
        return len(self.state_types) * self.n_blades + len(self.rotor_states)

    @property
    def state_names(self) -> tuple[str, ...]:
        """``'<type>[<blade>]'`` type-major, then the rotor-level state names."""
        return tuple(f"{s}[{k}]" for s in self.state_types for k in range(self.n_blades)) + self.rotor_states

    def blade_states(self, x, k: int) -> dict[str, float]:
        """The per-blade states of blade ``k`` in the state vector ``x``, by state type.

        Parameters
        ----------
        x : array_like, shape (n_states,)
            A state vector.
        k : int
            Blade number (0..N-1).
        """
        N = self.n_blades
        return {s: x[i * N + k] for i, s in enumerate(self.state_types)}

    def state_vector(self, values: Mapping[str, float]) -> np.ndarray:
        """A state vector from values by per-blade type (same for every blade) or rotor-state name.

        Parameters
        ----------
        values : mapping of str to float
            State types / rotor-state names to values; the others are 0.

        Raises
        ------
        ValueError
            For a name that is neither a state type nor a rotor state.
        """
        unknown = set(values) - set(self.state_types) - set(self.rotor_states)
        if unknown:
            raise ValueError(
                f"unknown state names {sorted(unknown)}; valid are {self.state_types + self.rotor_states}"
            )
        N = self.n_blades
        x = np.zeros(self.n_states)
        for i, s in enumerate(self.state_types):
            x[i * N : (i + 1) * N] = float(values.get(s, 0.0))
        for i, s in enumerate(self.rotor_states):
            x[len(self.state_types) * N + i] = float(values.get(s, 0.0))
        return x


def rotation_matrix(phi, theta, psi):
    """Hub rotation ``Rz(psi) Ry(theta) Rx(phi)`` (exact; the DOFs are small rotations, the
    parametrisation only matters at second order).

    Parameters
    ----------
    phi, theta, psi : casadi.SX
        Hub rotations about x, y and z, rad.
    """
    cph, sph = ca.cos(phi), ca.sin(phi)
    cth, sth = ca.cos(theta), ca.sin(theta)
    cps, sps = ca.cos(psi), ca.sin(psi)
    Rx = ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, cph, -sph), ca.horzcat(0, sph, cph))
    Ry = ca.vertcat(ca.horzcat(cth, 0, sth), ca.horzcat(0, 1, 0), ca.horzcat(-sth, 0, cth))
    Rz = ca.vertcat(ca.horzcat(cps, -sps, 0), ca.horzcat(sps, cps, 0), ca.horzcat(0, 0, 1))
    return Rz @ Ry @ Rx


def build_equations(prop: Propeller, aero: AeroModel | str) -> PropellerEquations:
    """Build the symbolic equations of ``prop`` with the aerodynamic model ``aero``.

    Parameters
    ----------
    prop : Propeller
        Geometry and blade model (``prop.blade``).
    aero : AeroModel or str
        Aerodynamic model, or a shorthand of :func:`whirlrom.aero.aero_model`.

    Returns
    -------
    PropellerEquations
    """
    aero = aero_model(aero)
    blade = prop.blade
    N, Ns = prop.n_blades, prop.n_strips
    n_q = blade.n_dofs

    blade_types = blade.state_types
    aero_types = tuple(f"{s}_s{j}" for j in range(Ns) for s in aero.strip_states)
    types = blade_types + aero_types
    rotor_names = tuple(aero.rotor_states)
    nt, nr = len(types), len(rotor_names)
    if len(set(types)) != nt or len(set(rotor_names)) != nr or set(types) & set(rotor_names):
        raise ValueError(f"state names must be distinct, got per-blade {types} and rotor {rotor_names}")

    x = ca.SX.sym("x", nt * N + nr)
    u = ca.SX.sym("u", 18)
    c_pitch = ca.SX.sym("c", len(PITCH_INPUTS))
    t = ca.SX.sym("t")
    p = ca.SX.sym("p", N_PARAMS)
    V, Om, rho, psi0 = p[0], p[1], p[2], p[3]
    X, Xd, Xdd = u[0:6], u[6:12], u[12:18]
    x_rotor = x[nt * N :]

    def xs(i: int, k: int):
        return x[i * N + k]

    radii = prop.strip_radii
    chords = prop.chords
    pitch = prop.strip_pitch
    masses = prop.strip_masses if prop.has_mass else np.zeros(Ns)
    geometry = dict(
        width=prop.strip_width,
        lift_slope=prop.lift_slope,
        drag_coefficient=prop.drag_coefficient,
        tip_radius=prop.tip_radius,
    )
    e_x = ca.DM([1.0, 0.0, 0.0])
    n_strip_states = len(aero.strip_states)

    R = rotation_matrix(X[3], X[4], X[5])
    Xt = X[0:3]

    # Symbols for the blade accelerations: the blade equations are affine in them; they are
    # solved for below and substituted into the inertial loads.
    qdd_sym = ca.SX.sym("q_ddot", n_q * N)

    F_hub = ca.SX.zeros(3)
    M_hub = ca.SX.zeros(3)
    F_aero = ca.SX.zeros(3)
    M_aero = ca.SX.zeros(3)
    xdot = [None] * (nt * N)
    residuals = []

    for k in range(N):
        psi_k = Om * t + psi0 + 2.0 * math.pi * k / N
        cos_k, sin_k = ca.cos(psi_k), ca.sin(psi_k)
        e_r = ca.vertcat(0, cos_k, sin_k)
        e_t = ca.vertcat(0, -sin_k, cos_k)
        # cyclic pitch of this blade (same on every strip: a rigid pitch change about the
        # blade's axis), added to the built-in pitch in the strip's angle of attack
        pitch_k = c_pitch[0] * cos_k + c_pitch[1] * sin_k
        qb = ca.vertcat(*[xs(i, k) for i in range(n_q)]) if n_q else ca.SX(0, 1)
        qbd = ca.vertcat(*[xs(n_q + i, k) for i in range(n_q)]) if n_q else ca.SX(0, 1)
        qbdd = qdd_sym[k * n_q : (k + 1) * n_q]
        frame = BladeFrame(
            index=k, azimuth=psi_k, e_r=e_r, e_t=e_t, q=qb, q_dot=qbd, q_ddot=qbdd,
            hub_position=Xt, hub_rotation=R,
        )
        if n_q:
            q, qd, qdd = ca.vertcat(X, qb), ca.vertcat(Xd, qbd), ca.vertcat(Xdd, qbdd)
        else:
            q, qd, qdd = X, Xd, Xdd
        poses = blade.strip_poses(prop, frame)
        if len(poses) != Ns:
            raise ValueError(
                f"{type(blade).__name__}.strip_poses returned {len(poses)} strips, expected {Ns}"
            )
        # section axes shared by several strips are rotated once (the poses keep them alive,
        # so their ids stay unique while this blade is assembled)
        rotated: dict[int, ca.SX] = {}
        strips = []
        for j, pose in enumerate(poses):
            for vec in (pose.normal, pose.tangent):
                if id(vec) not in rotated:
                    rotated[id(vec)] = R @ vec
            n_vec, t_vec = rotated[id(pose.normal)], rotated[id(pose.tangent)]
            P = Xt + R @ pose.position
            vel = ca.jtimes(P, q, qd) + ca.jacobian(P, t)
            # relative to the air: the free stream is -V x in the hub frame
            flow = StripFlow(
                velocity=vel + V * e_x, normal=n_vec, tangent=t_vec, azimuth=psi_k,
                airspeed=V, rotor_speed=Om, density=rho, radius=float(radii[j]),
                chord=float(chords[j]), pitch=float(pitch[j]) + pitch_k, **geometry,
            )
            first = len(blade_types) + j * n_strip_states
            z_strip = [xs(first + i, k) for i in range(n_strip_states)]
            out = aero.strip_loads(flow, z_strip, x_rotor)
            if len(out.rates) != n_strip_states:
                raise ValueError(
                    f"{type(aero).__name__}.strip_loads returned {len(out.rates)} rates for the "
                    f"strip states {aero.strip_states}"
                )
            for i, rate in enumerate(out.rates):
                xdot[(first + i) * N + k] = rate
            f = out.force
            if nr:
                F_aero = F_aero + f
                M_aero = M_aero + ca.cross(P - Xt, f)
            if masses[j] > 0:
                acc = ca.jtimes(vel, q, qd) + ca.jtimes(vel, qd, qdd) + ca.jacobian(vel, t)
                f = f - masses[j] * acc
            F_hub = F_hub + f
            M_hub = M_hub + ca.cross(P - Xt, f)
            strips.append(StripState(position=P, normal=n_vec, tangent=t_vec, force=f))
        if n_q:
            res = ca.vertcat(blade.equations(prop, frame, strips))
            if res.numel() != n_q:
                raise ValueError(
                    f"{type(blade).__name__}.equations returned {res.numel()} residuals for the "
                    f"DOFs {blade.dofs}"
                )
            residuals.append(res)
            for i in range(n_q):
                xdot[i * N + k] = qbd[i]

    loads = ca.vertcat(F_hub, M_hub)
    substitute = []
    if n_q:
        qdd_sol = _solve_accelerations(residuals, qdd_sym, n_q)
        substitute = [qdd_sym, qdd_sol]
        loads = ca.substitute(loads, qdd_sym, qdd_sol)
        for k in range(N):
            for i in range(n_q):
                xdot[(n_q + i) * N + k] = qdd_sol[k * n_q + i]
    rates = ca.vertcat(*xdot) if nt else ca.SX(0, 1)
    if nr:
        rotor_loads = RotorLoads(
            force=F_aero, moment=M_aero, hub_rotation=R, airspeed=V, rotor_speed=Om, density=rho,
            tip_radius=prop.tip_radius,
        )
        rotor_rates = ca.vertcat(aero.rotor_rates(rotor_loads, x_rotor))
        if rotor_rates.numel() != nr:
            raise ValueError(
                f"{type(aero).__name__}.rotor_rates returned {rotor_rates.numel()} rates for {rotor_names}"
            )
        rates = ca.vertcat(rates, rotor_rates)
    if substitute and rates.numel() > 2 * n_q * N and ca.depends_on(rates[2 * n_q * N :], qdd_sym):
        # aerodynamic states driven by the blade accelerations (e.g. apparent mass)
        rates = ca.vertcat(rates[: 2 * n_q * N], ca.substitute(rates[2 * n_q * N :], *substitute))

    names_c = ["x", "u", "c", "t", "p"]
    ode_c = ca.Function("propeller_ode_controlled", [x, u, c_pitch, t, p], [rates], names_c, ["xdot"])
    loads_c = ca.Function("propeller_loads_controlled", [x, u, c_pitch, t, p], [loads], names_c, ["F"])
    # Without control input: c = 0 substituted, which constant-folds the pitch terms away (the
    # expressions, and every number computed from them, are those of a model without them).
    zero_c = ca.SX.zeros(c_pitch.numel())
    ode = ca.Function("propeller_ode", [x, u, t, p], [ca.substitute(rates, c_pitch, zero_c)],
                      ["x", "u", "t", "p"], ["xdot"])
    load_fn = ca.Function("propeller_loads", [x, u, t, p], [ca.substitute(loads, c_pitch, zero_c)],
                          ["x", "u", "t", "p"], ["F"])
    return PropellerEquations(
        ode=ode, loads=load_fn, state_types=types, n_blades=N, rotor_states=rotor_names,
        controlled_ode=ode_c, controlled_loads=loads_c, controls=PITCH_INPUTS,
    )


def _solve_accelerations(residuals: list, qdd: ca.SX, n_q: int) -> ca.SX:
    """Blade accelerations from the blade equations, which are affine in them.

    Each blade's equations hold only its own accelerations (the hub motion is prescribed; the
    Jacobian's block-diagonal sparsity checks it), so the solve is blockwise: a division for
    one DOF per blade, a small dense solve per blade otherwise.
    """
    res = ca.vertcat(*residuals)
    n_b = len(residuals)
    J = ca.jacobian(res, qdd)
    if ca.depends_on(J, qdd):
        raise ValueError("the blade equations are not affine in the blade accelerations")
    rows, cols = J.sparsity().get_triplet()
    if any(r // n_q != c // n_q for r, c in zip(rows, cols, strict=True)):
        raise ValueError("the equations of a blade depend on the accelerations of other blades")
    r0 = ca.substitute(res, qdd, ca.SX.zeros(n_q * n_b))
    if n_q == 1:
        return -r0 / ca.diag(J)
    blocks = []
    for k in range(n_b):
        sl = slice(k * n_q, (k + 1) * n_q)
        blocks.append(ca.solve(J[sl, sl], -r0[sl]))
    return ca.vertcat(*blocks)
