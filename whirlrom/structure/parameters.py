"""Structural design parameters: their values, how they change a structure, and the exact
derivatives of the structural matrices with respect to them.

A design parameter is a named scalar of a structure. For a :class:`~whirlrom.structure.Pylon2DOF`
the names are its constructor fields (``stiffness_pitch``, ``stiffness_yaw``, ``damping_pitch``,
``damping_yaw``, ``inertia_pitch``, ``inertia_yaw``, ``pivot_distance``, ``polar_inertia``,
``structural_damping``), the isotropic ``stiffness`` (both springs) and the uncoupled
frequencies ``pitch_frequency_hz``, ``yaw_frequency_hz`` and ``frequency_hz`` (both); for a
:class:`~whirlrom.structure.ModalStructure` the diagonal entries ``stiffness[<dof>]``,
``mass[<dof>]``, ``damping[<dof>]``, the uncoupled frequency ``frequency_hz[<dof>]`` and
``structural_damping``. The names are those of the stability maps.

An uncoupled frequency ``f`` of a coordinate sets its stiffness ``K = I_total (2 pi f)^2``,
with ``I_total`` the structure's inertia of that coordinate plus the blades' rigid-body share
when the propeller model carries the blades (``M_b a^2 + J_b / 2`` for the pylon), so that a
frequency names the same pylon whatever blade model is coupled (40 kg m^2 for every reference
case).

:meth:`StructuralParameter.derivative` returns the exact derivatives ``dM``, ``dD`` (viscous
plus gyroscopic at the rotor speed), ``dK``, ``dPhi`` and ``dg`` (hysteretic coefficient) of
the structure's matrices; :mod:`whirlrom.design.sensitivity` turns them into eigenvalue
derivatives of the coupled system. Stability maps (:mod:`whirlrom.studies.maps.parameters`)
vary the same parameters, by the same names, values and rules.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from .. import _validation as v
from .modal import ModalStructure
from .pylon import Pylon2DOF

__all__ = [
    "StructuralParameter",
    "StructureDerivative",
    "describe_parameter",
    "design_parameters",
    "parameter",
    "total_mass",
]

_TWO_PI = 2.0 * math.pi
_MODAL_ENTRY = re.compile(r"^(stiffness|mass|damping|frequency_hz)\[(.+)\]$")

# kinds: the state matrix of the ROM-coupled system is affine in "stiffness" and "damping"
# parameters (they enter K_eff and D_eff linearly and M_eff does not depend on them)
_AFFINE_KINDS = ("stiffness", "damping")


@dataclass(frozen=True)
class StructureDerivative:
    """Derivatives of a structure's matrices with respect to one parameter.

    Parameters
    ----------
    dM : ndarray, shape (n, n)
        Derivative of the mass matrix.
    dD : ndarray, shape (n, n)
        Derivative of the damping matrix ``D(rotor_speed)`` (viscous plus gyroscopic part).
    dK : ndarray, shape (n, n)
        Derivative of the stiffness matrix.
    dPhi : ndarray, shape (6, n)
        Derivative of the hub mode shapes.
    dg : float
        Derivative of the hysteretic damping coefficient ``g``.
    """

    dM: np.ndarray
    dD: np.ndarray
    dK: np.ndarray
    dPhi: np.ndarray
    dg: float = 0.0

    def __post_init__(self):
        for name in ("dM", "dD", "dK", "dPhi"):
            object.__setattr__(self, name, v.frozen_array(getattr(self, name)))
        object.__setattr__(self, "dg", float(self.dg))

    @classmethod
    def zero(cls, n: int) -> StructureDerivative:
        """No change (all derivatives zero) for a structure of ``n`` coordinates.

        Parameters
        ----------
        n : int
            Number of generalised coordinates.
        """
        z = np.zeros((n, n))
        return cls(z, z, z, np.zeros((6, n)), 0.0)

    def __add__(self, other: StructureDerivative) -> StructureDerivative:
        return StructureDerivative(
            self.dM + other.dM,
            self.dD + other.dD,
            self.dK + other.dK,
            self.dPhi + other.dPhi,
            self.dg + other.dg,
        )

    def scaled(self, factor: float) -> StructureDerivative:
        """All derivatives times ``factor`` (chain rule).

        Parameters
        ----------
        factor : float
            Multiplier.
        """
        f = float(factor)
        return StructureDerivative(f * self.dM, f * self.dD, f * self.dK, f * self.dPhi, f * self.dg)


@dataclass(frozen=True)
class StructuralParameter:
    """One scalar design parameter of a structure (module notes).

    Parameters
    ----------
    name : str
        Name, e.g. ``'stiffness_pitch'`` or ``'frequency_hz[q1]'``.
    units : str
        SI units of the value.
    description : str
        Words for tables and axis labels.
    kind : str
        ``'stiffness'``, ``'damping'``, ``'inertia'``, ``'geometry'``, ``'gyroscopic'``,
        ``'hysteretic'`` or ``'frequency'``.
    low : float or None
        Smallest valid value (None: unbounded).
    low_open : bool
        Whether ``low`` itself is excluded.
    dofs : tuple of str
        Coordinates whose stiffness, damping or mass the parameter sets.
    """

    name: str
    units: str
    description: str
    kind: str
    low: float | None = None
    low_open: bool = False
    dofs: tuple[str, ...] = ()

    @property
    def affine(self) -> bool:
        """Whether the ROM-coupled state matrix is affine in this parameter (stiffnesses and
        viscous dampers: they enter ``K_eff`` and ``D_eff`` linearly, ``M_eff`` not at all)."""
        return self.kind in _AFFINE_KINDS

    def check(self, value, name: str | None = None) -> float:
        """``value`` as float after the range check.

        Parameters
        ----------
        value : float
            A value of the parameter, in :attr:`units`.
        name : str, optional
            Name used in the error message (default: the parameter's).
        """
        return v.real_scalar(name or self.name, value, low=self.low, low_open=self.low_open)

    def value(self, structure, propeller=None) -> float:
        """The parameter's value in ``structure``.

        Parameters
        ----------
        structure : Pylon2DOF or ModalStructure
            The structure.
        propeller : Propeller, optional
            The propeller of the case (only frequencies use it: the blades' share of the
            inertia when the propeller model carries the blades); None: no blade share.
        """
        if isinstance(structure, Pylon2DOF):
            return _pylon_value(self.name, structure, propeller)
        return _modal_value(self.name, structure, propeller)

    def apply(self, structure, value, propeller=None):
        """A copy of ``structure`` with the parameter set to ``value`` (validated again).

        Parameters
        ----------
        structure : Pylon2DOF or ModalStructure
            The structure.
        value : float
            New value, in :attr:`units`.
        propeller : Propeller, optional
            As in :meth:`value`.
        """
        x = self.check(value)
        if isinstance(structure, Pylon2DOF):
            return _pylon_apply(self.name, structure, x, propeller)
        return _modal_apply(self.name, structure, x, propeller)

    def derivative(self, structure, rotor_speed: float, propeller=None) -> StructureDerivative:
        """Exact derivatives of ``M``, ``D(rotor_speed)``, ``K``, ``Phi`` and ``g``.

        Parameters
        ----------
        structure : Pylon2DOF or ModalStructure
            The structure at which the derivative is taken.
        rotor_speed : float
            Rotor speed, rad/s (the gyroscopic part of ``D`` scales with it).
        propeller : Propeller, optional
            As in :meth:`value`.
        """
        om = v.real_scalar("rotor_speed", rotor_speed)
        if isinstance(structure, Pylon2DOF):
            return _pylon_derivative(self.name, structure, om, propeller)
        return _modal_derivative(self.name, structure, om, propeller)


# ---------------------------------------------------------------------------- pylon
_PYLON: dict[str, StructuralParameter] = {
    p.name: p
    for p in (
        StructuralParameter(
            "stiffness_pitch", "N m/rad", "pitch stiffness", "stiffness", 0.0, False, ("theta",)
        ),
        StructuralParameter("stiffness_yaw", "N m/rad", "yaw stiffness", "stiffness", 0.0, False, ("psi",)),
        StructuralParameter(
            "stiffness", "N m/rad", "pitch and yaw stiffness", "stiffness", 0.0, False, ("theta", "psi")
        ),
        StructuralParameter("damping_pitch", "N m s/rad", "pitch damper", "damping", 0.0, False, ("theta",)),
        StructuralParameter("damping_yaw", "N m s/rad", "yaw damper", "damping", 0.0, False, ("psi",)),
        StructuralParameter("inertia_pitch", "kg m^2", "pitch inertia", "inertia", 0.0, True, ("theta",)),
        StructuralParameter("inertia_yaw", "kg m^2", "yaw inertia", "inertia", 0.0, True, ("psi",)),
        StructuralParameter("pivot_distance", "m", "pivot distance", "geometry"),
        StructuralParameter("polar_inertia", "kg m^2", "polar inertia", "gyroscopic", 0.0),
        StructuralParameter("structural_damping", "1", "structural damping g", "hysteretic", 0.0),
        StructuralParameter(
            "pitch_frequency_hz", "Hz", "uncoupled pitch frequency", "frequency", 0.0, False, ("theta",)
        ),
        StructuralParameter(
            "yaw_frequency_hz", "Hz", "uncoupled yaw frequency", "frequency", 0.0, False, ("psi",)
        ),
        StructuralParameter(
            "frequency_hz",
            "Hz",
            "uncoupled pitch and yaw frequency",
            "frequency",
            0.0,
            False,
            ("theta", "psi"),
        ),
    )
}
_PYLON_STIFFNESS = {"stiffness_pitch": (1.0, 0.0), "stiffness_yaw": (0.0, 1.0), "stiffness": (1.0, 1.0)}
_PYLON_FREQUENCY = {
    "pitch_frequency_hz": (1.0, 0.0),
    "yaw_frequency_hz": (0.0, 1.0),
    "frequency_hz": (1.0, 1.0),
}


def total_mass(structure, propeller=None) -> np.ndarray:
    """Mass matrix of ``structure`` plus the blades' rigid-body inertia when the propeller
    model carries the blades (the inertia an uncoupled frequency refers to), (n, n).

    Parameters
    ----------
    structure : Pylon2DOF or ModalStructure
        The structure.
    propeller : Propeller, optional
        The case's propeller; None or massless blades: the structure's own mass matrix.
    """
    if propeller is not None and propeller.has_mass:
        from .rigid_rotor import with_rigid_rotor

        structure = with_rigid_rotor(structure, propeller)
    return np.asarray(structure.M, float)


def _one_value(name, values):
    values = np.asarray(values, float)
    if not np.allclose(values, values[0], rtol=1e-12, atol=0.0):
        raise ValueError(
            f"{name} is not defined for an anisotropic pylon (pitch and yaw values "
            f"{values.tolist()}); give the pitch and yaw parameters separately"
        )
    return float(values[0])


def _pylon_value(name, st: Pylon2DOF, propeller) -> float:
    if name in _PYLON_STIFFNESS:
        w = np.asarray(_PYLON_STIFFNESS[name], bool)
        return _one_value(name, np.array([st.stiffness_pitch, st.stiffness_yaw])[w])
    if name in _PYLON_FREQUENCY:
        M = total_mass(st, propeller)
        f = np.sqrt(np.array([st.stiffness_pitch / M[0, 0], st.stiffness_yaw / M[1, 1]])) / _TWO_PI
        return _one_value(name, f[np.asarray(_PYLON_FREQUENCY[name], bool)])
    return float(getattr(st, name))


def _pylon_apply(name, st: Pylon2DOF, x: float, propeller) -> Pylon2DOF:
    if name in _PYLON_STIFFNESS:
        wp, wy = _PYLON_STIFFNESS[name]
        changes = {}
        if wp:
            changes["stiffness_pitch"] = x
        if wy:
            changes["stiffness_yaw"] = x
        return st.replace(**changes)
    if name in _PYLON_FREQUENCY:
        M = total_mass(st, propeller)
        wp, wy = _PYLON_FREQUENCY[name]
        changes = {}
        if wp:
            changes["stiffness_pitch"] = M[0, 0] * (_TWO_PI * x) ** 2
        if wy:
            changes["stiffness_yaw"] = M[1, 1] * (_TWO_PI * x) ** 2
        return st.replace(**changes)
    return st.replace(**{name: x})


def _pylon_derivative(name, st: Pylon2DOF, om: float, propeller) -> StructureDerivative:
    z2, zphi = np.zeros((2, 2)), np.zeros((6, 2))
    dM, dD, dK, dPhi, dg = z2.copy(), z2.copy(), z2.copy(), zphi.copy(), 0.0
    if name in _PYLON_STIFFNESS:
        dK = np.diag(_PYLON_STIFFNESS[name])
    elif name in _PYLON_FREQUENCY:
        M = total_mass(st, propeller)
        wp, wy = _PYLON_FREQUENCY[name]
        f = _pylon_value(name, st, propeller)
        # K_i = I_i (2 pi f)^2  ->  dK_i / df = 2 I_i (2 pi)^2 f
        dK = np.diag([wp * 2.0 * M[0, 0] * _TWO_PI**2 * f, wy * 2.0 * M[1, 1] * _TWO_PI**2 * f])
    elif name == "damping_pitch":
        dD[0, 0] = 1.0
    elif name == "damping_yaw":
        dD[1, 1] = 1.0
    elif name == "inertia_pitch":
        dM[0, 0] = 1.0
    elif name == "inertia_yaw":
        dM[1, 1] = 1.0
    elif name == "pivot_distance":
        dPhi[1, 1] = 1.0  # y = a psi
        dPhi[2, 0] = -1.0  # z = -a theta
    elif name == "polar_inertia":
        dD = om * np.array([[0.0, 1.0], [-1.0, 0.0]])
    elif name == "structural_damping":
        dg = 1.0
    else:  # pragma: no cover - names are checked by parameter()
        raise ValueError(f"unknown pylon parameter {name!r}")
    return StructureDerivative(dM, dD, dK, dPhi, dg)


# ---------------------------------------------------------------------------- modal
def _modal_parameters(st: ModalStructure) -> dict[str, StructuralParameter]:
    out = {}
    for d in st.dofs:
        out[f"stiffness[{d}]"] = StructuralParameter(
            f"stiffness[{d}]", "modal", f"stiffness of {d}", "stiffness", 0.0, False, (d,)
        )
        out[f"mass[{d}]"] = StructuralParameter(
            f"mass[{d}]", "modal", f"mass of {d}", "inertia", 0.0, True, (d,)
        )
        out[f"damping[{d}]"] = StructuralParameter(
            f"damping[{d}]", "modal", f"damping of {d}", "damping", 0.0, False, (d,)
        )
        out[f"frequency_hz[{d}]"] = StructuralParameter(
            f"frequency_hz[{d}]", "Hz", f"uncoupled frequency of {d}", "frequency", 0.0, False, (d,)
        )
    out["structural_damping"] = _PYLON["structural_damping"]
    return out


def _modal_entry(name, st: ModalStructure):
    kind, dof = _MODAL_ENTRY.match(name).groups()
    return kind, st.dofs.index(dof)


def _modal_value(name, st: ModalStructure, propeller) -> float:
    if name == "structural_damping":
        return float(st.structural_damping)
    kind, i = _modal_entry(name, st)
    if kind == "frequency_hz":
        return math.sqrt(st.K[i, i] / total_mass(st, propeller)[i, i]) / _TWO_PI
    return float({"stiffness": st.K, "mass": st.M, "damping": st.D_viscous}[kind][i, i])


def _modal_apply(name, st: ModalStructure, x: float, propeller) -> ModalStructure:
    if name == "structural_damping":
        return st.replace(structural_damping=x)
    kind, i = _modal_entry(name, st)
    if kind == "frequency_hz":
        kind, x = "stiffness", total_mass(st, propeller)[i, i] * (_TWO_PI * x) ** 2
    field_, mat = {"stiffness": ("K", st.K), "mass": ("M", st.M), "damping": ("D", st.D_viscous)}[kind]
    new = np.array(mat, float)
    new[i, i] = x
    return st.replace(**{field_: new})


def _modal_derivative(name, st: ModalStructure, om: float, propeller) -> StructureDerivative:
    n = st.n_dofs
    d = StructureDerivative.zero(n)
    if name == "structural_damping":
        return StructureDerivative(d.dM, d.dD, d.dK, d.dPhi, 1.0)
    kind, i = _modal_entry(name, st)
    E = np.zeros((n, n))
    E[i, i] = 1.0
    if kind == "frequency_hz":
        f = _modal_value(name, st, propeller)
        return StructureDerivative(
            d.dM, d.dD, 2.0 * total_mass(st, propeller)[i, i] * _TWO_PI**2 * f * E, d.dPhi
        )
    return StructureDerivative(
        E if kind == "mass" else d.dM,
        E if kind == "damping" else d.dD,
        E if kind == "stiffness" else d.dK,
        d.dPhi,
    )


# ---------------------------------------------------------------------------- lookup
def design_parameters(structure) -> dict[str, StructuralParameter]:
    """Every design parameter of ``structure``, by name.

    Parameters
    ----------
    structure : Pylon2DOF or ModalStructure
        The structure.

    Raises
    ------
    TypeError
        For other structure types (their parameters are not known here).
    """
    if isinstance(structure, Pylon2DOF):
        return dict(_PYLON)
    if isinstance(structure, ModalStructure):
        return _modal_parameters(structure)
    raise TypeError(
        f"design parameters are defined for Pylon2DOF and ModalStructure, got {type(structure).__name__}"
    )


def describe_parameter(name: str) -> str | None:
    """Words for the parameter called ``name`` of any pylon or modal structure (None for
    other names), e.g. ``'uncoupled pitch frequency'`` or ``'mass of q1'``.

    Parameters
    ----------
    name : str
        A parameter name.
    """
    if name in _PYLON:
        return _PYLON[name].description
    m = _MODAL_ENTRY.match(name)
    if m is None:
        return None
    kind, dof = m.groups()
    return f"uncoupled frequency of {dof}" if kind == "frequency_hz" else f"{kind} of {dof}"


def parameter(structure, name) -> StructuralParameter:
    """The :class:`StructuralParameter` called ``name`` of ``structure``.

    Parameters
    ----------
    structure : Pylon2DOF or ModalStructure
        The structure.
    name : str or StructuralParameter
        A name of :func:`design_parameters` (a parameter object is checked and returned).

    Raises
    ------
    ValueError
        Unknown name (the message lists the valid ones).
    """
    valid = design_parameters(structure)
    key = name.name if isinstance(name, StructuralParameter) else name
    if not isinstance(key, str) or key not in valid:
        raise ValueError(
            f"unknown design parameter {key!r} for a {type(structure).__name__}; valid names "
            f"are {sorted(valid)}"
        )
    return valid[key]
