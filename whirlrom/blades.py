"""Blade structural models: rigid blades and flap-hinged blades, and the interface a new blade
model implements.

A blade model is a plain, frozen, picklable value that owns

- its degrees of freedom per blade (``dofs``; the states are the coordinates then their rates,
  :attr:`BladeModel.state_types`);
- the kinematics of its strips as functions of those DOFs (:meth:`BladeModel.strip_poses`:
  position and section axes of every strip in the hub axes before the hub's own motion);
- its equations of motion (:meth:`BladeModel.equations`: residuals that vanish, affine in the
  blade accelerations, e.g. the moment balance about a hinge);
- its trim contributions (:meth:`BladeModel.trim_guess`, :meth:`BladeModel.coning`);
- optionally the names of its coupled modes (``name_modes``, see :class:`FlapBlade`).

The symbolic assembly (:func:`whirlrom.model.symbolic.build_equations`) calls these with CasADi
expressions for one blade at a time (a :class:`BladeFrame`); it applies the hub motion, forms
velocities and accelerations by differentiation, adds the strips' inertial loads and solves the
blade accelerations. Axes: the non-rotating, undeflected hub axes (``x`` forward along the spin
axis); a blade at azimuth ``psi`` points along ``e_r = (0, cos psi, sin psi)`` and moves along
``e_t = (0, -sin psi, cos psi)``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np

from . import _eigen
from . import _validation as v

__all__ = [
    "BladeModel",
    "BladeFrame",
    "StripPose",
    "StripState",
    "RigidBlade",
    "FlapBlade",
    "BLADE_KINDS",
    "blade_class",
]

_E_X = ca.DM([1.0, 0.0, 0.0])


@dataclass(frozen=True, eq=False)
class BladeFrame:
    """Symbols of one blade handed to the blade model by the assembly.

    Parameters
    ----------
    index : int
        Blade number k (0..N-1).
    azimuth : casadi.SX
        ``psi_k = Omega t + psi_0 + 2 pi k / N``, rad.
    e_r, e_t : casadi.SX, shape (3,)
        Radial and tangential unit vectors of the undeflected blade, hub axes.
    q, q_dot, q_ddot : casadi.SX, shape (n_dofs,)
        The blade's DOFs (rad or m), their rates and accelerations (symbols the assembly
        solves for).
    hub_position : casadi.SX, shape (3,)
        Hub translation ``(x, y, z)``, m.
    hub_rotation : casadi.SX, shape (3, 3)
        Hub rotation matrix (rotates hub-fixed vectors into the undeflected hub axes).
    """

    index: int
    azimuth: ca.SX
    e_r: ca.SX
    e_t: ca.SX
    q: ca.SX
    q_dot: ca.SX
    q_ddot: ca.SX
    hub_position: ca.SX
    hub_rotation: ca.SX

    def point(self, position) -> ca.SX:
        """A hub-fixed point moved with the hub: ``X_t + R position``, m.

        Parameters
        ----------
        position : casadi.SX, shape (3,)
            Point in the hub-fixed axes, m.
        """
        return self.hub_position + self.hub_rotation @ position


@dataclass(frozen=True, eq=False)
class StripPose:
    """Position and section axes of one strip, in the hub-fixed axes (before the hub motion).

    Parameters
    ----------
    position : casadi.SX, shape (3,)
        Strip midpoint (aerodynamic centre and lumped mass), m.
    normal : casadi.SX or casadi.DM, shape (3,)
        Section normal (thrust direction) unit vector.
    tangent : casadi.SX or casadi.DM, shape (3,)
        Section tangent (direction of rotation) unit vector.
    """

    position: ca.SX
    normal: ca.SX
    tangent: ca.SX


@dataclass(frozen=True, eq=False)
class StripState:
    """One strip after the hub motion, as the blade equations see it.

    Parameters
    ----------
    position : casadi.SX, shape (3,)
        Strip midpoint in the hub axes (hub motion applied), m.
    normal, tangent : casadi.SX, shape (3,)
        Section axes in the hub axes.
    force : casadi.SX, shape (3,)
        Total external force on the strip: aerodynamic plus d'Alembert inertial load
        ``-m a``, N, hub axes (affine in the accelerations).
    """

    position: ca.SX
    normal: ca.SX
    tangent: ca.SX
    force: ca.SX


class BladeModel:
    """Interface of a blade structural model (subclass it as a frozen dataclass).

    Subclasses define ``mass_per_length`` (kg/m), the class attribute ``dofs`` (names of the
    generalised coordinates of one blade, e.g. ``('beta',)``) and the methods below; the
    defaults describe a blade without DOFs.
    """

    # no ``mass_per_length`` here: a class attribute would become the default of the
    # subclasses' dataclass field
    dofs: ClassVar[tuple[str, ...]] = ()

    @property
    def kind(self) -> str:
        """Display name of the blade model (e.g. ``'flap'``)."""
        return type(self).__name__

    @property
    def n_dofs(self) -> int:
        """Number of generalised coordinates of one blade."""
        return len(self.dofs)

    @property
    def state_types(self) -> tuple[str, ...]:
        """Per-blade state types: the coordinates, then their rates (``'<dof>_dot'``)."""
        return self.dofs + tuple(f"{d}_dot" for d in self.dofs)

    def strip_poses(self, propeller, frame: BladeFrame) -> list[StripPose]:
        """Strip positions and section axes of one blade as functions of its DOFs.

        Parameters
        ----------
        propeller : Propeller
            Geometry (radii, hub radius).
        frame : BladeFrame
            The blade's symbols.

        Returns
        -------
        list of StripPose
            One per strip, in the hub-fixed axes. Strips that share a section axis should
            share the expression object (the assembly rotates each distinct one once).
        """
        raise NotImplementedError(f"{type(self).__name__} must define strip_poses")

    def equations(self, propeller, frame: BladeFrame, strips: Sequence[StripState]) -> ca.SX:
        """Residuals of the blade's equations of motion (zero on the solution).

        Parameters
        ----------
        propeller : Propeller
            Geometry and mass distribution.
        frame : BladeFrame
            The blade's symbols.
        strips : sequence of StripState
            The strips with their total external forces (affine in ``frame.q_ddot``).

        Returns
        -------
        casadi.SX, shape (n_dofs,)
            Affine in ``frame.q_ddot``, with a nonsingular Jacobian in it.
        """
        if self.dofs:
            raise NotImplementedError(f"{type(self).__name__} has DOFs and must define equations")
        return ca.SX(0, 1)

    def trim_guess(self, propeller, op) -> dict[str, float]:
        """Initial values of the trim's Newton iteration, by state type (default: none, 0).

        Parameters
        ----------
        propeller : Propeller
            The propeller being trimmed.
        op : OperatingPoint
            The flight condition.

        Returns
        -------
        dict of str to float
            Per-blade state types (e.g. ``'beta'``) to their starting value (the same for every
            blade); types not named start at 0.
        """
        return {}

    def coning(self, states: Mapping[str, float]) -> float:
        """Steady out-of-plane angle of the blade in a trim (default 0: the blade cannot cone).

        Parameters
        ----------
        states : mapping of str to float
            One blade's trim states by state type.

        Returns
        -------
        float
            Coning angle, rad (positive forward, along +x).
        """
        return 0.0

    def name_modes(self, labels, eigenvalues, participation, shapes, state_names, offset: int):
        """Names of coupled modes from their state content (default: unchanged).

        The mode-namer hook of :attr:`whirlrom.coupling.CoupledSystem.mode_labels`: a blade
        model with states of its own may rename the ``'propeller'`` modes its states dominate.

        Parameters
        ----------
        labels : sequence of str
            Current mode labels (k).
        eigenvalues : ndarray, complex, shape (k,)
            Eigenvalues of the modes, 1/s.
        participation : ndarray, shape (n_states, k)
            Normalised participation factors of the coupled states in each mode.
        shapes : ndarray, complex, shape (n_states, k)
            Coupled mode shapes (right eigenvectors) in the same state order.
        state_names : sequence of str
            Names of the propeller's multi-blade states, which start at row ``offset``.
        offset : int
            Row of the first propeller state in ``participation`` and ``shapes``.

        Returns
        -------
        tuple of str
            The labels (k).
        """
        return tuple(labels)

    def name_modes_by_hub_motion(
        self, labels, eigenvalues, hub_motion, radius: float, *, damping_max: float = 0.25
    ) -> tuple[str, ...]:
        """Names of modes of hub models without blade states, from the hub motion (default:
        unchanged).

        Parameters
        ----------
        labels : sequence of str
            Current mode labels (k).
        eigenvalues : ndarray, complex, shape (k,)
            Eigenvalues of the modes, 1/s.
        hub_motion : ndarray, complex, shape (6, k)
            Hub motion ``(x, y, z, phi, theta, psi)`` of each mode (m, rad).
        radius : float
            Length that turns rotations into displacements, m (the tip radius).
        damping_max : float
            Modes with a damping ratio at or above it keep their name (dimensionless).

        Returns
        -------
        tuple of str
            The labels (k).
        """
        return tuple(labels)


def _azimuth_poses(propeller, frame: BladeFrame) -> list[StripPose]:
    """Poses of an undeflected rigid blade along ``e_r``."""
    return [StripPose(r * frame.e_r, _E_X, frame.e_t) for r in propeller.strip_radii]


@dataclass(frozen=True)
class RigidBlade(BladeModel):
    """Rigid blade, massless (``mass_per_length=0``) or with mass lumped at the strip midpoints.

    Parameters
    ----------
    mass_per_length : float
        Blade mass per unit span, kg/m (>= 0). With mass, the blade's inertial
        (d'Alembert) loads appear in the hub transfer matrix.
    """

    mass_per_length: float = 0.0

    def __post_init__(self):
        object.__setattr__(
            self, "mass_per_length", v.real_scalar("mass_per_length", self.mass_per_length, low=0.0)
        )

    @property
    def kind(self) -> str:
        """``'rigid-mass'`` with mass, ``'rigid'`` without."""
        return "rigid-mass" if self.mass_per_length > 0 else "rigid"

    def strip_poses(self, propeller, frame: BladeFrame) -> list[StripPose]:
        """Strips along ``e_r`` at their midpoint radii, section normal ``e_x``, tangent ``e_t``.

        Parameters
        ----------
        propeller : Propeller
            Geometry (strip radii).
        frame : BladeFrame
            The blade's symbols.
        """
        return _azimuth_poses(propeller, frame)


@dataclass(frozen=True)
class FlapBlade(BladeModel):
    """Rigid blade on a flap hinge at the hub radius, with a root spring.

    Give exactly one of ``flap_frequency_hz`` (non-rotating flap frequency, Hz, > 0) or
    ``hinge_stiffness`` (N m/rad, any sign; a negative spring is accepted so that unstable
    blades can be studied, and is reported by ``PropellerModel.linearize``).

    One DOF per blade, the flap angle ``beta`` (rad, positive forward: the blade tilts towards
    +x); states ``beta``, ``beta_dot``. The span turns to ``cos(beta) e_r + sin(beta) e_x`` about
    the hinge at ``r_h e_r`` and the section normal to ``-sin(beta) e_r + cos(beta) e_x``. The
    equation of motion is the moment balance about the hinge axis ``-e_t`` (strip forces,
    inertial loads included, against the spring and the damper).

    Parameters
    ----------
    mass_per_length : float
        Blade mass per unit span, kg/m (> 0), lumped at the strip midpoints.
    flap_frequency_hz : float, optional
        Non-rotating flap frequency, Hz; the spring is ``(2 pi f)^2 I_beta``.
    hinge_stiffness : float, optional
        Flap-hinge spring stiffness, N m/rad.
    hinge_damping : float
        Viscous flap-hinge damping, N m s/rad (>= 0, default 0).
    """

    mass_per_length: float
    flap_frequency_hz: float | None = None
    hinge_stiffness: float | None = None
    hinge_damping: float = 0.0

    dofs: ClassVar[tuple[str, ...]] = ("beta",)

    def __post_init__(self):
        object.__setattr__(
            self,
            "mass_per_length",
            v.real_scalar("mass_per_length", self.mass_per_length, low=0.0, low_open=True),
        )
        if (self.flap_frequency_hz is None) == (self.hinge_stiffness is None):
            raise ValueError(
                "FlapBlade needs exactly one of flap_frequency_hz or hinge_stiffness, got "
                f"flap_frequency_hz={self.flap_frequency_hz!r}, hinge_stiffness={self.hinge_stiffness!r}"
            )
        if self.flap_frequency_hz is not None:
            object.__setattr__(
                self,
                "flap_frequency_hz",
                v.real_scalar("flap_frequency_hz", self.flap_frequency_hz, low=0.0, low_open=True),
            )
        else:
            object.__setattr__(
                self, "hinge_stiffness", v.real_scalar("hinge_stiffness", self.hinge_stiffness)
            )
        object.__setattr__(self, "hinge_damping", v.real_scalar("hinge_damping", self.hinge_damping, low=0.0))

    @property
    def kind(self) -> str:
        """``'flap'``."""
        return "flap"

    def spring_stiffness(self, propeller) -> float:
        """The hinge spring of this blade on ``propeller``, N m/rad.

        Parameters
        ----------
        propeller : Propeller
            Supplies the flap inertia when the blade is given by its flap frequency.
        """
        if self.hinge_stiffness is not None:
            return self.hinge_stiffness
        return (2.0 * math.pi * self.flap_frequency_hz) ** 2 * propeller.flap_inertia

    def strip_poses(self, propeller, frame: BladeFrame) -> list[StripPose]:
        """Strips on the flapped span ``r_h e_r + (r_j - r_h) (cos(beta) e_r + sin(beta) e_x)``.

        Parameters
        ----------
        propeller : Propeller
            Geometry (strip and hub radii).
        frame : BladeFrame
            The blade's symbols (``q = (beta,)``).
        """
        beta = frame.q[0]
        e_r, r_h = frame.e_r, propeller.hub_radius
        span = ca.cos(beta) * e_r + ca.sin(beta) * _E_X
        normal = -ca.sin(beta) * e_r + ca.cos(beta) * _E_X
        return [
            StripPose(r_h * e_r + (r - r_h) * span, normal, frame.e_t) for r in propeller.strip_radii
        ]

    def equations(self, propeller, frame: BladeFrame, strips: Sequence[StripState]) -> ca.SX:
        """Moment balance about the hinge axis ``-e_t`` (positive flap forward).

        ``sum_j ((P_j - P_h) x f_j) . (-t) - k beta - c beta' = 0`` with ``P_h`` the hinge point
        ``r_h e_r`` moved with the hub, ``f_j`` the strips' total forces and ``t`` the rotated
        ``e_t``.

        Parameters
        ----------
        propeller : Propeller
            Geometry and mass distribution (the spring when given by frequency).
        frame : BladeFrame
            The blade's symbols.
        strips : sequence of StripState
            The strips with their total external forces.
        """
        hinge = frame.point(propeller.hub_radius * frame.e_r)
        moment = 0
        for s in strips:
            moment = moment + ca.dot(ca.cross(s.position - hinge, s.force), -s.tangent)
        return moment - self.spring_stiffness(propeller) * frame.q[0] - self.hinge_damping * frame.q_dot[0]

    def coning(self, states: Mapping[str, float]) -> float:
        """The trim flap angle ``beta``, rad.

        Parameters
        ----------
        states : mapping of str to float
            One blade's trim states by state type (``'beta'``, ``'beta_dot'``, ...).
        """
        return float(states["beta"])

    # ---- mode names ---------------------------------------------------------------------
    def name_modes(self, labels, eigenvalues, participation, shapes, state_names, offset: int, *,
                   damping_max: float = 0.25):
        """Rename lightly damped coupled ``'propeller'`` modes dominated by multi-blade flap states.

        The flap states are grouped by multi-blade coordinate: ``beta_0`` (and its rate)
        ``'collective flap'``, ``beta_d`` ``'differential flap'`` (even N), ``beta_kc, beta_ks``
        with ``k >= 2`` ``'reactionless flap'`` (like the differential mode they load neither
        the hub forces nor the hub moments), and the cyclic ``(beta_1c, beta_1s)``:
        ``'regressive flap'`` / ``'progressive flap'`` when the tip-path plane whirls against /
        with the rotor. A cyclic mode whose blades share a phase pattern
        ``beta_k = cos(w_beta t + e 2 pi k / N)`` has the fixed-frame frequency
        ``w_beta - e Omega`` and a tip-path plane turning backward for ``e = +1`` (the
        low-frequency, regressive mode when ``w_beta > Omega``) and forward for ``e = -1`` (the
        progressive mode at ``w_beta + Omega``).

        A mode is renamed when one group holds at least half of its participation, it
        oscillates and its damping ratio is below ``damping_max``. Modes with the same
        eigenvalue (the collective and differential modes of a 4-blade rotor coincide) are
        given distinct groups by a one-to-one assignment, since any combination of their
        eigenvectors is an eigenvector. The coupling applies this rule only to modes the
        structure does not see (:mod:`whirlrom.coupling.mode_names`); the others are named by
        :meth:`name_modes_by_hub_motion`, as for methods without blade states.

        Parameters
        ----------
        labels : sequence of str
            Current mode labels (k).
        eigenvalues : ndarray, complex, shape (k,)
            Eigenvalues of the modes, 1/s.
        participation : ndarray, shape (n_states, k)
            Normalised participation factors of the coupled states in each mode.
        shapes : ndarray, complex, shape (n_states, k)
            Coupled mode shapes (right eigenvectors) in the same state order.
        state_names : sequence of str
            Names of the propeller's multi-blade states, which start at row ``offset``.
        offset : int
            Row of the first propeller state in ``participation`` and ``shapes``.
        damping_max : float
            Modes at or above this damping ratio keep their name (dimensionless).

        Returns
        -------
        tuple of str
            The new labels (k); the arguments are not modified.
        """
        from scipy.optimize import linear_sum_assignment

        rows = {name: offset + i for i, name in enumerate(state_names)}
        groups: dict[str, list[int]] = {}
        for name, row in rows.items():
            for prefix in ("beta_dot_", "beta_"):
                if name.startswith(prefix):
                    coord = name[len(prefix):]
                    k = coord[:-1] if coord[-1:] in ("c", "s") else coord
                    group = {"0": "collective flap", "d": "differential flap", "1": "cyclic"}.get(
                        k, "reactionless flap" if k.isdigit() else None)
                    if group is not None:
                        groups.setdefault(group, []).append(row)
                    break
        if not groups:
            return tuple(labels)
        P = np.asarray(participation)
        lam = np.asarray(eigenvalues, complex)
        zeta = _eigen.damping_ratio(lam)
        names = list(groups)
        cand = [j for j, lab in enumerate(labels)
                if lab == "propeller" and lam[j].imag != 0 and zeta[j] < damping_max]
        out = list(labels)
        done: set[int] = set()
        for j in cand:
            if j in done:
                continue
            # modes with (numerically) the same eigenvalue share one eigenspace
            cluster = [i for i in cand if i not in done
                       and abs(lam[i] - lam[j]) <= 1e-8 * max(abs(lam[j]), 1.0)]
            done.update(cluster)
            share = _cluster_shares(P, np.asarray(shapes), cluster, [groups[g] for g in names])
            mode_i, group_i = linear_sum_assignment(-share)
            for a, b in zip(mode_i, group_i, strict=True):
                i, g = cluster[a], names[b]
                if share[a, b] < 0.5:
                    continue
                if g == "cyclic":
                    ratio = _eigen.whirl_ratio(shapes[rows["beta_1c"], i], shapes[rows["beta_1s"], i], lam[i])
                    g = "progressive flap" if float(ratio) > 0 else "regressive flap"
                out[i] = g
        return tuple(out)

    def name_modes_by_hub_motion(
        self, labels, eigenvalues, hub_motion, radius: float, *, damping_max: float = 0.25
    ) -> tuple[str, ...]:
        """Name the lightly damped ``'propeller'`` modes of hub models without blade states.

        For representations that only carry the hub motion (rational ROMs, cFRF), the flap
        modes are recognised by it: the collective mode moves the hub only along and about the
        spin axis (``x``, ``phi``); a cyclic flap mode tilts and displaces it in its plane, in
        the whirl sense of its tip-path plane (regressive: backward, progressive: forward; see
        :meth:`name_modes`). Modes with a whirl ratio within 0.05 of zero keep their name.

        Parameters
        ----------
        labels : sequence of str
            Current mode labels (k).
        eigenvalues : ndarray, complex, shape (k,)
            Eigenvalues of the modes, 1/s.
        hub_motion : ndarray, complex, shape (6, k)
            Hub motion ``(x, y, z, phi, theta, psi)`` of each mode (m, rad).
        radius : float
            Length that turns rotations into displacements when axial and in-plane motion are
            compared, m (the tip radius).
        damping_max : float
            Modes with a damping ratio at or above it keep their name (dimensionless).

        Returns
        -------
        tuple of str
            The new labels (k).
        """
        X = np.asarray(hub_motion)
        lam = np.asarray(eigenvalues, complex)
        scale = np.array([1.0, 1.0, 1.0, radius, radius, radius])[:, None]
        Xs = np.abs(X) * scale
        axial = np.linalg.norm(Xs[[0, 3]], axis=0)
        in_plane = np.linalg.norm(Xs[[1, 2, 4, 5]], axis=0)
        ratio = _eigen.whirl_ratio(X[4], X[5], lam)
        zeta = _eigen.damping_ratio(lam)
        out = list(labels)
        for i, lab in enumerate(out):
            if lab == "propeller" and zeta[i] < damping_max:
                if axial[i] >= in_plane[i]:
                    out[i] = "collective flap"
                elif ratio[i] <= -0.05:
                    out[i] = "regressive flap"
                elif ratio[i] >= 0.05:
                    out[i] = "progressive flap"
        return tuple(out)


def _cluster_shares(P: np.ndarray, shapes: np.ndarray, cluster: list[int],
                    groups: list[list[int]]) -> np.ndarray:
    """Share of each state group in each mode of a cluster of equal eigenvalues, (k, n_groups).

    One mode: its participation factors. Several: the eigenvectors of a repeated eigenvalue
    are any basis of its eigenspace (LAPACK may return half-and-half mixtures of, say, the
    collective and the differential flap mode), so the basis is first rotated to the one that
    separates the groups best (eigenvectors of the groups' weighted Gram matrix in the metric
    of their total), and the shares are the rotated vectors' energies in each group.
    """
    import scipy.linalg

    if len(cluster) == 1:
        return np.array([[P[g, cluster[0]].sum() for g in groups]])
    rows = [r for g in groups for r in g]
    V = shapes[np.ix_(rows, cluster)]
    pos = np.cumsum([0] + [len(g) for g in groups])
    gram = [V[a:b].conj().T @ V[a:b] for a, b in zip(pos[:-1], pos[1:], strict=True)]
    total = sum(gram)
    try:
        _, X = scipy.linalg.eigh(sum((k + 1.0) * G for k, G in enumerate(gram)), total)
    except np.linalg.LinAlgError:  # no flap content in some direction: the plain factors
        return np.array([[P[g, i].sum() for g in groups] for i in cluster])
    R = V @ X
    energy = np.array([np.sum(np.abs(R[a:b]) ** 2, axis=0) for a, b in zip(pos[:-1], pos[1:], strict=True)]).T
    return energy / np.maximum(energy.sum(axis=1, keepdims=True), np.finfo(float).tiny)


BLADE_KINDS: dict[str, type[BladeModel]] = {"rigid": RigidBlade, "flap": FlapBlade}
"""Blade classes by the ``kind`` names of run-definition files."""


def blade_class(kind: str) -> type[BladeModel]:
    """The blade class of a run-definition ``kind``.

    Parameters
    ----------
    kind : str
        One of :data:`BLADE_KINDS` (``'rigid'``, ``'flap'``).

    Raises
    ------
    ValueError
        For an unknown kind, naming the valid ones.
    """
    if not isinstance(kind, str) or kind not in BLADE_KINDS:
        raise ValueError(f"kind must be one of {tuple(BLADE_KINDS)}, got {kind!r}")
    return BLADE_KINDS[kind]
