r"""Houbolt-Reed quasi-steady whirl-flutter derivatives (the classical baseline).

The hub loads of a propeller with rigid blades in quasi-steady strip aerodynamics, linearised
about the windmilling condition, are ``F = K X + D X'`` (no states): ``H(s) = K + s D``. This
module derives ``K`` and ``D`` in closed form (sums over strips) in whirlrom's conventions,
adds the classical Theodorsen correction, and expresses the in-plane derivatives in the
Rodden-Rose normalisation.

Assumptions
-----------
Rigid blades (any blade model of the :class:`~whirlrom.Propeller` is treated as rigid and
massless: only geometry and aerodynamics are used, no inertial loads), quasi-steady strip
theory with the reference aerodynamic model of ``docs/propeller_model.md#aerodynamics`` (angle of
attack from the relative velocity at the strip's reference point, lift ``1/2 rho W^2 c a alpha`` normal to the
relative wind, no pitch-rate or apparent-mass terms), no induced inflow, no profile drag, and
the *windmilling* trim: zero incidence and zero steady load on every strip. Only perturbation
loads appear; the steady-load (thrust-tilt) terms are absent because there is no steady load.
For ``N >= 3`` blades the sum over blades is time-invariant.

Derivation
----------
Hub frame of ``docs/conventions.md#hub-frame-and-rotation`` (``x`` forward along the spin axis,
``y`` starboard, ``z`` down, spin ``+Omega`` about ``+x``). Blade ``k`` has azimuth
``a_k = Omega t + 2 pi k / N``, span ``e_r = (0, cos a, sin a)``, motion direction
``e_t = x × e_r = (0, -sin a, cos a)`` (and ``e_r × e_t = x``). Hub motion: translation
``X_h = (x, y, z)``, small rotation ``Theta = (phi, theta, psi)``. To first order the strip at
radius ``r`` has

- velocity relative to the air ``v = V x + X_h' + Theta' × r e_r + Omega r (e_t + Theta × e_t)``
  (the free stream ``-V x`` does not turn with the hub);
- section normal ``n = x + Theta × x`` and motion direction ``t = e_t + Theta × e_t``.

Projections (rigid rotation of both ``v`` and the section axes cancels, only the free stream
and the hub velocities remain)::

    du_n = x' + r theta' sin a - r psi' cos a
    du_t = V (theta cos a + psi sin a) + (-y' sin a + z' cos a) + r phi'

The free-stream term ``V Theta . e_r`` is the in-plane wind seen by a tilted disk (a pitch
``theta`` makes the air come from below at ``V theta``). With ``phi_in = atan2(u_n, u_t)``,
``W^2 = V^2 + Omega^2 r^2``, ``alpha = pitch - phi_in`` and the windmilling trim
``alpha_0 = 0``::

    d alpha = (V du_t - Omega r du_n) / W^2
    dL      = 1/2 rho c a W^2 d alpha = 1/2 rho c a l,   l = V du_t - Omega r du_n
            = A cos a + B sin a + l_0
    A   = V^2 theta + V z' + Omega r^2 psi'
    B   = V^2 psi   - V y' - Omega r^2 theta'
    l_0 = V r phi'  - Omega r x'

Because the steady lift is zero, the perturbations of ``W^2`` and of the force direction
multiply zero and drop out at first order: the strip force is ``dL dr (Omega r x - V e_t) / W``
(``cos phi_0 = Omega r / W``, ``sin phi_0 = V / W``) at the steady position ``r e_r``, its moment
about the hub centre ``-dL dr r (V x + Omega r e_t) / W``. With ``g_j = 1/2 rho a c_j dr / W_j``
and the blade sums ``sum cos^2 = sum sin^2 = N / 2`` (first and second harmonics cancel for
``N >= 3``)::

    Fx = N sum_j g_j Omega r_j l_0,j        Mx = -N sum_j g_j V r_j l_0,j
    Fy =  (N/2) sum_j g_j V B_j              My =  (N/2) sum_j g_j Omega r_j^2 B_j
    Fz = -(N/2) sum_j g_j V A_j              Mz = -(N/2) sum_j g_j Omega r_j^2 A_j

so, e.g., ``dFz/dtheta = -(N/2) sum g V^3`` (the disk acts as a fin), ``dMz/dtheta = -(N/2)
sum g Omega r^2 V^2`` (the yaw moment of the descending blade's extra thrust), ``dMy/dtheta'
= -(N/2) sum g Omega^2 r^4`` (pitch damping). Stiffness terms come from the tilt of the disk in
the free stream (``V^2 theta``, ``V^2 psi``), damping terms from hub velocities (``V y'``,
``V z'``, ``Omega r^2 theta'``, ``Omega r^2 psi'``, ``r phi'``, ``x'``). There is no stiffness
in ``x, y, z, phi`` (uniform free stream, no inflow) and no coupling between the axial/roll
pair and the in-plane quadruple. A hub velocity ``y'`` is the same as a yaw ``psi = -y'/V``,
``z'`` the same as a pitch ``theta = z'/V`` (the equivalent angles of attack).

Filled entries: the in-plane block (rows ``Fy, Fz, My, Mz``, columns ``y, z, theta, psi``) and
the axial/roll block (rows ``Fx, Mx``, columns ``x, phi``, damping only); all other entries
are zero by the derivation.

Theodorsen correction
---------------------
A quasi-static tilt or whirl of the hub is seen by every blade as a once-per-revolution
angle of attack (``A cos a + B sin a``): frequency ``Omega`` in the rotating frame, reduced
frequency ``k_j = Omega b_j / W_j`` per strip (``b = c/2``). Its circulatory lift is
``Re[C(k_j) (A - i B) exp(i a)]`` with ``C = F + i G`` (``G < 0``, a lag), i.e.::

    A -> F A + G B,     B -> F B - G A

a rotation of the fixed-frame in-plane vector ``(A, B)`` by ``arg C`` -- the lift peak moves
*with* the rotation by ``|arg C|``. So ``F`` scales the quasi-steady derivatives and ``G`` mixes
pitch and yaw: ``dFy/dtheta = -(N/2) sum g V^3 G`` (zero without lag), ``dFz/dpsi = -(N/2)
sum g V^3 G``, ``dMy/dtheta = -(N/2) sum g Omega r^2 V^2 G``, and likewise for the rates.
The sign was checked against a time-domain computation (tests/test_houbolt_reed.py: a single
blade with the exact Theodorsen response of its 1/rev angle of attack, and the integrated
R. T. Jones Wagner states). The zeroth harmonic ``l_0`` (axial/roll) is steady in the rotating
frame for a quasi-static hub, ``C(0) = 1``: those terms are not corrected.

This is the classical use of the lift deficiency function in whirl-flutter derivatives
(Houbolt & Reed 1962; Reed 1966; Rodden & Rose 1989; Cecrdle 2015, as summarised in the
secondary literature -- the primary texts were not consulted for this module): ``C`` is taken
at the reduced frequency of the rotational speed, independently of the whirl frequency, often
at one representative radius; here strip by strip. The result stays ``K + s D``: exact at zero
whirl frequency only (the blades really see ``Omega +- omega``). With ``theodorsen="jones"``
the R. T. Jones function replaces ``C(k)``; ``K`` then equals the zero-frequency value of the
Wagner-model linearisation exactly.

Rodden-Rose normalisation
-------------------------
Forces over ``q S``, moments over ``q S D``, angular rates times ``D / (2V)``, translational
velocities over ``V`` (``q = rho V^2 / 2``, ``S = pi R^2``, ``D = 2 R``)::

    Fy = q S (Cy_theta theta + Cy_psi psi + Cy_q theta' D/(2V) + Cy_r psi' D/(2V)
              + Cy_v y'/V + Cy_w z'/V)
    My = q S D (Cm_theta theta + ... )          (likewise Fz with Cz_*, Mz with Cn_*)

Axes and signs. The coefficients are returned in whirlrom's hub axes, which are the
aircraft body axes of NACA practice (``x`` forward, ``y`` starboard, ``z`` down; pitch
``theta`` nose up about ``+y``, yaw ``psi`` nose right about ``+z``; moments positive by the
right-hand rule about the same axes), for a rotor turning clockwise seen from behind (``+Omega``
about ``+x``). Houbolt & Reed and Rodden & Rose write the same normalisation in their
propeller axes; their primary texts could not be consulted while this module was written,
so the mapping to their signs is left explicit: :func:`rodden_rose_coefficients` takes a
``signs`` mapping (``+1``/``-1`` per label ``Fy, Fz, My, Mz, y, z, theta, psi``: the factor
that turns a whirlrom quantity into the target system's), with each coefficient multiplied by
``s_out * s_in``. Examples: a system with ``z`` up and yaw positive nose left (a 180-degree
turn about ``y``: ``x`` aft, ``y`` starboard, ``z`` up, Nastran-like aerodynamic axes) is
``{"Fz": -1, "Mz": -1, "z": -1, "psi": -1}``. A rotor turning the other way is the mirror
image of ours in the ``x-z`` plane (``Fy, y`` and the pseudo-vector components ``Mx, phi, Mz,
psi`` change sign), so its coefficients in whirlrom's axes are those of ours with
``{"Fy": -1, "Mz": -1, "y": -1, "psi": -1}``. The axisymmetry relations
``Cz_theta = -Cy_psi``, ``Cy_theta = Cz_psi``, ``Cm_theta = Cn_psi``, ``Cn_theta = -Cm_psi``
(and likewise for the rates) hold in any right-handed system. In whirlrom's axes
``Cz_theta < 0``, ``Cn_theta < 0``, ``Cy_q < 0``, ``Cm_q < 0`` and, with the lag,
``Cy_theta > 0``, ``Cm_theta > 0``, ``Cz_q < 0``.

References
----------
J. C. Houbolt, W. H. Reed, "Propeller-nacelle whirl flutter", J. Aerospace Sci. 29(3), 1962.
W. H. Reed, "Propeller-rotor whirl flutter: a state-of-the-art review", J. Sound Vib. 4(3), 1966.
W. P. Rodden, T. L. Rose, "Propeller/nacelle whirl flutter addition to MSC/Nastran",
MSC World Users' Conference, 1989.
J. Cecrdle, *Whirl Flutter of Turboprop Aircraft Structures*, Woodhead, 2015.
"""

from __future__ import annotations

import functools
import logging
import math
import warnings
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields

import numpy as np

from .. import _validation as v
from ..aero.theodorsen import jones_lift_deficiency
from ..aero.theodorsen import theodorsen as _theodorsen_function
from ..hub_model import HubStateSpace
from ..labels import HUB_DOFS, HUB_LOADS
from ..propeller import OperatingPoint, Propeller
from ..warnings import AssumptionWarning

__all__ = [
    "HouboltReedDerivatives",
    "RoddenRoseCoefficients",
    "houbolt_reed",
    "rodden_rose_coefficients",
    "matrices_from_rodden_rose",
    "LIFT_DEFICIENCY",
]

logger = logging.getLogger(__name__)

LIFT_DEFICIENCY = ("none", "theodorsen", "jones")
"""Names of the lift-deficiency options (``theodorsen=False``, ``True``/``"exact"``, ``"jones"``)."""

_IX, _IY, _IZ, _IPHI, _ITHETA, _IPSI = range(6)
_FX, _FY, _FZ, _MX, _MY, _MZ = range(6)

# Strips whose windmilling incidence exceeds this (rad) break the zero-steady-load assumption;
# on the design advance ratio the incidence is round-off (~1e-16), so 1e-9 rad separates the
# two cases by many orders of magnitude.
_WINDMILL_TOL = 1e-9

_SIGN_LABELS = ("Fy", "Fz", "My", "Mz", "y", "z", "theta", "psi")


@dataclass(frozen=True)
class RoddenRoseCoefficients:
    """In-plane propeller derivatives in the Rodden-Rose normalisation (dimensionless).

    Forces over ``q S``, moments over ``q S D``; ``*_theta``, ``*_psi`` per rad of pitch and
    yaw; ``*_q``, ``*_r`` per unit ``theta' D/(2V)`` and ``psi' D/(2V)``; ``*_v``, ``*_w`` per
    unit ``y'/V`` and ``z'/V`` (hub translation velocities as equivalent angles). ``C{y,z}``
    are side and normal force, ``Cm`` the pitching and ``Cn`` the yawing moment. Axes and signs
    as documented in :mod:`whirlrom.identification.houbolt_reed` (whirlrom hub axes unless a
    ``signs`` mapping was applied). Here ``q = rho V^2 / 2``, ``S = pi R^2``, ``D = 2 R``.

    Attributes
    ----------
    Cy_theta, Cz_theta, Cm_theta, Cn_theta : float
        Side force, normal force, pitching and yawing moment per rad of pitch ``theta``.
    Cy_psi, Cz_psi, Cm_psi, Cn_psi : float
        The same per rad of yaw ``psi``.
    Cy_q, Cz_q, Cm_q, Cn_q : float
        The same per unit pitch rate ``theta' D/(2V)``.
    Cy_r, Cz_r, Cm_r, Cn_r : float
        The same per unit yaw rate ``psi' D/(2V)``.
    Cy_v, Cz_v, Cm_v, Cn_v : float
        The same per unit lateral hub velocity ``y'/V``.
    Cy_w, Cz_w, Cm_w, Cn_w : float
        The same per unit vertical hub velocity ``z'/V``.
    """

    Cy_theta: float
    Cz_theta: float
    Cm_theta: float
    Cn_theta: float
    Cy_psi: float
    Cz_psi: float
    Cm_psi: float
    Cn_psi: float
    Cy_q: float
    Cz_q: float
    Cm_q: float
    Cn_q: float
    Cy_r: float
    Cz_r: float
    Cm_r: float
    Cn_r: float
    Cy_v: float
    Cz_v: float
    Cm_v: float
    Cn_v: float
    Cy_w: float
    Cz_w: float
    Cm_w: float
    Cn_w: float

    def as_dict(self) -> dict[str, float]:
        """The coefficients by name."""
        return asdict(self)


# (coefficient suffix, whirlrom column, matrix "K" or "D") and (coefficient prefix, row)
_RR_COLUMNS = (
    ("theta", _ITHETA, "K"), ("psi", _IPSI, "K"),
    ("q", _ITHETA, "D"), ("r", _IPSI, "D"),
    ("v", _IY, "D"), ("w", _IZ, "D"),
)
_RR_ROWS = (("Cy", _FY), ("Cz", _FZ), ("Cm", _MY), ("Cn", _MZ))
_COLUMN_SIGN_LABEL = {_ITHETA: "theta", _IPSI: "psi", _IY: "y", _IZ: "z"}
_ROW_SIGN_LABEL = {_FY: "Fy", _FZ: "Fz", _MY: "My", _MZ: "Mz"}


def _signs(signs: Mapping[str, int] | None) -> dict[str, int]:
    out = dict.fromkeys(_SIGN_LABELS, 1)
    if signs is None:
        return out
    if not isinstance(signs, Mapping):
        raise TypeError(f"signs must be a mapping label -> +1/-1 or None, got {type(signs).__name__}")
    for key, val in signs.items():
        if key not in _SIGN_LABELS:
            raise ValueError(f"signs: unknown label {key!r}; valid labels are {_SIGN_LABELS}")
        if val not in (1, -1) or isinstance(val, bool):
            raise ValueError(f"signs[{key!r}] must be +1 or -1, got {val!r}")
        out[key] = int(val)
    return out


def _normalisation(dynamic_pressure: float, tip_radius: float, airspeed: float):
    q = v.real_scalar("dynamic_pressure", dynamic_pressure, low=0.0, low_open=True)
    R = v.real_scalar("tip_radius", tip_radius, low=0.0, low_open=True)
    V = v.real_scalar("airspeed", airspeed, low=0.0, low_open=True)
    S, Dia = math.pi * R**2, 2.0 * R
    # factor turning a coefficient into a matrix entry, by row kind and column kind
    row = {_FY: q * S, _FZ: q * S, _MY: q * S * Dia, _MZ: q * S * Dia}
    col = {"theta": 1.0, "psi": 1.0, "q": Dia / (2.0 * V), "r": Dia / (2.0 * V), "v": 1.0 / V, "w": 1.0 / V}
    return row, col


def rodden_rose_coefficients(
    K, D, *, dynamic_pressure: float, tip_radius: float, airspeed: float,
    signs: Mapping[str, int] | None = None,
) -> RoddenRoseCoefficients:
    """In-plane derivatives of ``H(s) = K + s D`` in the Rodden-Rose normalisation.

    Parameters
    ----------
    K, D : array_like, shape (6, 6)
        Stiffness (N/m, N/rad, N m/rad, ...) and damping (per unit rate) matrices in whirlrom
        hub axes, ``H[i, j] = dF_i / dX_j`` with rows ``HUB_LOADS`` and columns ``HUB_DOFS``.
    dynamic_pressure : float
        ``q = rho V^2 / 2``, Pa (> 0).
    tip_radius : float
        Propeller radius R, m (> 0); ``S = pi R^2``, ``D = 2 R``.
    airspeed : float
        V, m/s (> 0).
    signs : mapping, optional
        ``+1``/``-1`` per label of ``Fy, Fz, My, Mz, y, z, theta, psi`` turning whirlrom's
        quantities into those of the target axis system (default: all ``+1``, whirlrom's hub
        axes). Each coefficient is multiplied by ``signs[out] * signs[in]``.

    Returns
    -------
    RoddenRoseCoefficients
    """
    K = v.real_array("K", K, shape=(6, 6))
    D = v.real_array("D", D, shape=(6, 6))
    s = _signs(signs)
    row_f, col_f = _normalisation(dynamic_pressure, tip_radius, airspeed)
    values = {}
    for prefix, i in _RR_ROWS:
        for suffix, j, which in _RR_COLUMNS:
            M = K if which == "K" else D
            sign = s[_ROW_SIGN_LABEL[i]] * s[_COLUMN_SIGN_LABEL[j]]
            values[f"{prefix}_{suffix}"] = float(sign * M[i, j] / (row_f[i] * col_f[suffix]))
    return RoddenRoseCoefficients(**values)


def matrices_from_rodden_rose(
    coefficients: RoddenRoseCoefficients, *, dynamic_pressure: float, tip_radius: float,
    airspeed: float, signs: Mapping[str, int] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """In-plane ``K`` and ``D`` (6 x 6, whirlrom hub axes) from Rodden-Rose coefficients.

    The inverse of :func:`rodden_rose_coefficients`: the rows ``Fx, Mx`` and the columns
    ``x, phi`` are zero (the coefficients do not carry the axial/roll derivatives); when the
    velocity coefficients ``*_v``, ``*_w`` are given they fill the ``y`` and ``z`` damping
    columns.

    Parameters
    ----------
    coefficients : RoddenRoseCoefficients
    dynamic_pressure, tip_radius, airspeed : float
        ``q`` (Pa), ``R`` (m), ``V`` (m/s), all > 0.
    signs : mapping, optional
        As in :func:`rodden_rose_coefficients` (the coefficients' axis system).

    Returns
    -------
    K, D : ndarray, shape (6, 6)
    """
    if not isinstance(coefficients, RoddenRoseCoefficients):
        raise TypeError(
            f"coefficients must be RoddenRoseCoefficients, got {type(coefficients).__name__}"
        )
    s = _signs(signs)
    row_f, col_f = _normalisation(dynamic_pressure, tip_radius, airspeed)
    K, D = np.zeros((6, 6)), np.zeros((6, 6))
    c = coefficients.as_dict()
    for prefix, i in _RR_ROWS:
        for suffix, j, which in _RR_COLUMNS:
            M = K if which == "K" else D
            sign = s[_ROW_SIGN_LABEL[i]] * s[_COLUMN_SIGN_LABEL[j]]
            M[i, j] = sign * c[f"{prefix}_{suffix}"] * row_f[i] * col_f[suffix]
    return K, D


@dataclass(frozen=True, eq=False)
class HouboltReedDerivatives:
    """Houbolt-Reed derivatives of one propeller at one operating point: ``H(s) = K + s D``.

    The transfer is that of :attr:`state_space`, a state-free
    :class:`~whirlrom.hub_model.HubStateSpace` with feed-through ``(K, D, 0)``.

    Parameters
    ----------
    K : ndarray, shape (6, 6)
        Stiffness matrix ``dF_i / dX_j`` (rows ``Fx..Mz``, columns ``x..psi``): N/m, N/rad,
        N m/m, N m/rad.
    D : ndarray, shape (6, 6)
        Damping matrix ``dF_i / dX'_j``: N s/m, N s/rad, N m s/m, N m s/rad.
    coefficients : RoddenRoseCoefficients
        In-plane derivatives in the Rodden-Rose normalisation, whirlrom hub axes.
    propeller : Propeller
        The propeller the derivatives belong to.
    operating_point : OperatingPoint
        Flight condition.
    lift_deficiency : str
        ``'none'`` (quasi-steady), ``'theodorsen'`` or ``'jones'``.
    reduced_frequency : ndarray, shape (n_strips,)
        ``k_j = Omega c_j / (2 W_j)`` of the 1/rev signal per strip.
    lift_deficiency_values : ndarray of complex, shape (n_strips,)
        ``C(k_j)`` used per strip (ones for ``'none'``).
    steady_incidence : ndarray, shape (n_strips,)
        ``pitch_j - atan2(V, Omega r_j)``, rad: zero at the windmilling condition the
        derivation assumes.
    """

    K: np.ndarray
    D: np.ndarray
    coefficients: RoddenRoseCoefficients
    propeller: Propeller
    operating_point: OperatingPoint
    lift_deficiency: str
    reduced_frequency: np.ndarray
    lift_deficiency_values: np.ndarray
    steady_incidence: np.ndarray

    def __post_init__(self):
        for name in ("K", "D", "reduced_frequency", "lift_deficiency_values", "steady_incidence"):
            object.__setattr__(self, name, v.frozen_array(getattr(self, name), None))

    @functools.cached_property
    def state_space(self) -> HubStateSpace:
        """The derivatives as a state-free :class:`~whirlrom.hub_model.HubStateSpace`
        (``D = (K, D, 0)``, hub DOFs in, hub loads out)."""
        return HubStateSpace(
            A=np.zeros((0, 0)), B=np.zeros((3, 0, 6)), C=np.zeros((6, 0)),
            D=np.stack([self.K, self.D, np.zeros((6, 6))]),
            inputs=HUB_DOFS, outputs=HUB_LOADS,
        )

    def hub_state_space(self) -> HubStateSpace:
        """Coupling interface: :attr:`state_space`."""
        return self.state_space

    @property
    def inputs(self) -> tuple[str, ...]:
        """Column labels (hub DOFs) of ``K`` and ``D``."""
        return HUB_DOFS

    @property
    def outputs(self) -> tuple[str, ...]:
        """Row labels (hub loads) of ``K`` and ``D``."""
        return HUB_LOADS

    def transfer(self, omega) -> np.ndarray:
        """``H[n_freq, 6, 6] = K + i omega D`` at angular frequencies ``omega``.

        Parameters
        ----------
        omega : float or array_like of float, shape (n_freq,)
            Angular frequencies, rad/s.
        """
        return self.state_space.transfer(omega)

    def transfer_s(self, s) -> np.ndarray:
        """``H[n_s, 6, 6] = K + s D`` at complex points ``s``.

        Parameters
        ----------
        s : complex or array_like of complex, shape (n_s,)
            Laplace variable, 1/s.
        """
        return self.state_space.transfer_s(s)

    def transfer_matrix(self, omega):
        """Sampled spectra as a :class:`whirlrom.transfer_matrix.TransferMatrix`.

        Parameters
        ----------
        omega : array_like, shape (n_freq,)
            Angular frequencies, rad/s, strictly increasing.
        """
        from ..transfer_matrix import TransferMatrix

        w = v.omega_array("omega", omega)
        return TransferMatrix(
            w, self.transfer(w), outputs=HUB_LOADS, inputs=HUB_DOFS,
            operating_point=self.operating_point,
            provenance={
                "model": self.propeller,
                "method": "houbolt-reed",
                "settings": {
                    "aerodynamics": "quasi-steady strip theory, rigid blades, windmilling",
                    "lift_deficiency": self.lift_deficiency,
                },
            },
        )

    @property
    def dynamic_pressure(self) -> float:
        """``q = rho V^2 / 2``, Pa."""
        return self.operating_point.dynamic_pressure

    @property
    def disk_area(self) -> float:
        """``S = pi R^2``, m^2."""
        return math.pi * self.propeller.tip_radius**2

    @property
    def diameter(self) -> float:
        """``D = 2 R``, m."""
        return 2.0 * self.propeller.tip_radius


def _lift_deficiency_option(theodorsen_opt) -> str:
    if theodorsen_opt is True or theodorsen_opt == "exact" or theodorsen_opt == "theodorsen":
        return "theodorsen"
    if theodorsen_opt is False or theodorsen_opt == "none":
        return "none"
    if theodorsen_opt == "jones":
        return "jones"
    raise ValueError(
        "theodorsen must be True (or 'exact'), False (or 'none') or 'jones', "
        f"got {theodorsen_opt!r}"
    )


def houbolt_reed(
    propeller: Propeller, op: OperatingPoint, theodorsen: bool | str = True
) -> HouboltReedDerivatives:
    """Houbolt-Reed whirl-flutter derivatives ``H(s) = K + s D`` (closed form over strips).

    Rigid blades, quasi-steady strip theory, no induced inflow, no profile drag, windmilling
    trim; see the module docstring for the derivation, the filled entries and the sign
    conventions. With ``theodorsen=False`` the result is the exact linearisation of the
    reference quasi-steady strip model (rigid massless blades) at windmilling.

    Parameters
    ----------
    propeller : Propeller
        Geometry and aerodynamics (any blade model; it is treated as rigid and massless).
        ``n_blades >= 3``.
    op : OperatingPoint
        Flight condition; ``airspeed > 0`` and ``rotor_speed > 0``.
    theodorsen : bool or {'exact', 'jones', 'none'}
        Lift deficiency of the in-plane (1/rev) derivatives, per strip at
        ``k_j = Omega c_j / (2 W_j)``: ``True``/``'exact'`` Theodorsen's ``C(k)``, ``'jones'``
        R. T. Jones's two-state approximation (the Wagner states of the propeller model),
        ``False``/``'none'`` quasi-steady.

    Returns
    -------
    HouboltReedDerivatives

    Raises
    ------
    TypeError
        If ``propeller`` or ``op`` has the wrong type.
    ValueError
        If ``n_blades < 3`` (the blade sums keep 2/rev terms: the loads are periodic), if
        ``op.airspeed <= 0`` or ``op.rotor_speed <= 0``, or for an unknown ``theodorsen``.

    Warns
    -----
    AssumptionWarning
        When a strip is not at zero incidence (not windmilling: the steady-load terms the
        method neglects are present in the real linearisation) or the propeller has profile
        drag (ignored).
    """
    if not isinstance(propeller, Propeller):
        raise TypeError(f"propeller must be a whirlrom.Propeller, got {type(propeller).__name__}")
    if not isinstance(op, OperatingPoint):
        raise TypeError(f"op must be a whirlrom.OperatingPoint, got {type(op).__name__}")
    option = _lift_deficiency_option(theodorsen)
    N = propeller.n_blades
    if N < 3:
        raise ValueError(
            f"n_blades must be >= 3 for the Houbolt-Reed derivatives, got n_blades = {N}: with "
            "two blades the blade sums keep 2/rev terms and the hub loads are periodic, not "
            "K + s D"
        )
    if op.airspeed <= 0.0:
        raise ValueError(
            f"op.airspeed must be > 0 m/s for the Houbolt-Reed derivatives (they are normalised "
            f"by the free stream), got {op.airspeed!r}"
        )
    if op.rotor_speed <= 0.0:
        raise ValueError(
            f"op.rotor_speed must be > 0 rad/s for the Houbolt-Reed derivatives, got "
            f"{op.rotor_speed!r}"
        )
    V, Om, rho = op.airspeed, op.rotor_speed, op.density
    r = propeller.strip_radii
    c = propeller.chords
    dr = propeller.strip_width
    a = propeller.lift_slope

    W = np.hypot(V, Om * r)
    incidence = propeller.strip_pitch - np.arctan2(V, Om * r)
    worst = float(np.max(np.abs(incidence)))
    if worst > _WINDMILL_TOL:
        warnings.warn(
            f"the propeller is not windmilling at {op}: strip incidence up to {worst:.3e} rad "
            "(Houbolt-Reed assumes zero steady load; the steady-load/thrust-tilt terms of the "
            "real linearisation are missing). Use the design advance ratio and zero incidence, "
            "or the PropellerModel linearisation.",
            AssumptionWarning,
            stacklevel=v.user_stacklevel(),
        )
    if propeller.drag_coefficient > 0:
        warnings.warn(
            f"profile drag (drag_coefficient = {propeller.drag_coefficient}) is ignored by the "
            "Houbolt-Reed derivatives",
            AssumptionWarning,
            stacklevel=v.user_stacklevel(),
        )
    if propeller.has_mass or propeller.blade.n_dofs:
        logger.info(
            "houbolt_reed: blade model %r treated as rigid and massless (aerodynamic loads only)",
            propeller.blade_model,
        )

    k_red = Om * c / (2.0 * W)
    if option == "theodorsen":
        Cj = np.asarray(_theodorsen_function(k_red), dtype=complex)
    elif option == "jones":
        Cj = np.asarray(jones_lift_deficiency(k_red), dtype=complex)
    else:
        Cj = np.ones(r.shape, dtype=complex)
    F, G = Cj.real, Cj.imag

    # strip force = g * l * (Omega r x - V e_t) with l = V du_t - Omega r du_n (m^2/s^2)
    g = 0.5 * rho * a * c * dr / W
    K = np.zeros((6, 6))
    Dm = np.zeros((6, 6))

    # Inputs to the 1/rev amplitudes (A, B) per strip: (column, matrix, a_j, b_j)
    ones = np.ones_like(r)
    columns = (
        (_ITHETA, K, V**2 * ones, 0.0 * ones),
        (_IPSI, K, 0.0 * ones, V**2 * ones),
        (_IY, Dm, 0.0 * ones, -V * ones),
        (_IZ, Dm, V * ones, 0.0 * ones),
        (_ITHETA, Dm, 0.0 * ones, -Om * r**2),
        (_IPSI, Dm, Om * r**2, 0.0 * ones),
    )
    half = 0.5 * N
    for j, M, a_in, b_in in columns:
        A_eff = F * a_in + G * b_in  # lagged 1/rev amplitudes (rotation by arg C)
        B_eff = F * b_in - G * a_in
        M[_FY, j] += half * np.sum(g * V * B_eff)
        M[_FZ, j] += -half * np.sum(g * V * A_eff)
        M[_MY, j] += half * np.sum(g * Om * r**2 * B_eff)
        M[_MZ, j] += -half * np.sum(g * Om * r**2 * A_eff)

    # Axial / roll: steady in the rotating frame, l_0 = V r phi' - Omega r x'
    Dm[_FX, _IX] = -N * np.sum(g * Om**2 * r**2)
    Dm[_FX, _IPHI] = N * np.sum(g * Om * V * r**2)
    Dm[_MX, _IX] = N * np.sum(g * V * Om * r**2)
    Dm[_MX, _IPHI] = -N * np.sum(g * V**2 * r**2)

    if rho > 0:
        coeffs = rodden_rose_coefficients(
            K, Dm, dynamic_pressure=op.dynamic_pressure, tip_radius=propeller.tip_radius,
            airspeed=V,
        )
    else:  # no air: every derivative is zero (q = 0 makes the normalisation 0/0)
        coeffs = RoddenRoseCoefficients(**{f.name: 0.0 for f in fields(RoddenRoseCoefficients)})
    logger.debug("houbolt_reed: N=%d, %d strips, %s, k in [%.3g, %.3g]", N, r.size, option,
                 k_red.min(), k_red.max())
    return HouboltReedDerivatives(
        K=K, D=Dm, coefficients=coeffs, propeller=propeller, operating_point=op,
        lift_deficiency=option, reduced_frequency=k_red, lift_deficiency_values=Cj,
        steady_incidence=incidence,
    )

