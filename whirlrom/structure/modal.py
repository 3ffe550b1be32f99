"""General modal structure: mass, damping, stiffness, gyroscopic matrices and hub mode shapes.

The equations of motion of every whirlrom structure are (``docs/coupling.md#the-coupling-equation``)

    M q'' + (D + Omega * gyro) q' + K q = Phi^T F,      X = Phi q,

with generalised coordinates ``q`` (n), hub motion ``X`` in ``HUB_DOFS`` order
(x, y, z, phi, theta, psi) and hub loads ``F`` in ``HUB_LOADS`` order. Hysteretic structural
damping ``g`` enters the frequency-domain solvers (pk, g) as ``i g K`` (sign of the frequency);
the state-space eigenproblem (:class:`whirlrom.coupling.CoupledSystem`) cannot hold it exactly
and replaces it by an equivalent viscous damping (see ``CoupledSystem``).
"""

from __future__ import annotations

import logging
import math
import warnings
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from .. import _validation as v
from ..labels import HUB_DOFS
from ..warnings import AssumptionWarning, ConditioningWarning

__all__ = ["ModalStructure", "Structure", "check_structure", "equivalent_viscous_damping"]

logger = logging.getLogger(__name__)

# Relative tolerance of the symmetry and definiteness checks: matrices assembled by a finite
# element code or by hand in double precision are symmetric to ~1e-14 of their norm; 1e-10
# leaves room for round-off in the user's assembly while catching real asymmetry.
_SYM_RTOL = 1e-10
# Condition number of a mass matrix above which results are warned about: M^-1 K then loses
# half of the 16 significant digits of double precision (1e-8 relative accuracy is left).
_MASS_COND_WARN = 1e8


@runtime_checkable
class Structure(Protocol):
    """What the coupling and the solvers need from a structural model.

    Attributes
    ----------
    dofs : tuple of str
        Names of the ``n`` generalised coordinates.
    M, K : ndarray, shape (n, n)
        Mass (kg, kg m^2 or modal units) and stiffness matrices.
    Phi : ndarray, shape (6, n)
        Hub mode shapes, rows in ``HUB_DOFS`` order (m or rad per unit ``q``).
    structural_damping : float
        Hysteretic damping coefficient ``g`` (complex stiffness ``K (1 + i g)``).
    n_dofs : int
    """

    dofs: tuple[str, ...]
    structural_damping: float

    @property
    def M(self) -> np.ndarray: ...

    @property
    def K(self) -> np.ndarray: ...

    @property
    def Phi(self) -> np.ndarray: ...

    @property
    def n_dofs(self) -> int: ...

    def D(self, rotor_speed: float = 0.0) -> np.ndarray:
        """Damping matrix at a rotor speed: viscous plus gyroscopic part, shape (n, n).

        Parameters
        ----------
        rotor_speed : float
            Rotor speed Omega, rad/s (the gyroscopic part scales with it).
        """
        ...


# What the coupling and the solvers read from a structure; ``structural_damping`` is optional
# (taken as 0 when absent) and ``n_dofs`` follows from ``M``.
_REQUIRED = ("M", "K", "Phi", "D", "dofs")


def check_structure(structure, name: str = "structure") -> None:
    """Raise unless ``structure`` provides what the :class:`Structure` protocol requires of a
    coupled structure: ``M``, ``D(rotor_speed)``, ``K``, ``Phi`` and ``dofs``, with valid
    values.

    The values are checked as :class:`ModalStructure` checks its arguments, so that a user's
    own structure class is held to the same rules: ``M`` real, finite and symmetric positive
    definite (a :class:`~whirlrom.warnings.ConditioningWarning` when ill-conditioned), ``K``
    real, finite, symmetric positive semi-definite, ``Phi`` real and finite of shape (6, n),
    ``D(0)`` real and finite of shape (n, n), ``n`` distinct ``dofs`` and a real
    ``structural_damping >= 0`` when present.

    Parameters
    ----------
    structure : object
        The structural model to check (e.g. :class:`Pylon2DOF` or :class:`ModalStructure`).
    name : str
        Parameter name used in the error message.

    Raises
    ------
    TypeError
        Naming the first missing attribute and the type of ``structure``, or a complex or
        non-numeric matrix (``<name>.M`` ...).
    ValueError
        A matrix with NaN/inf, of the wrong shape, or without the definiteness above.
    """
    for attr in _REQUIRED:
        if not hasattr(structure, attr):
            raise TypeError(
                f"{name} must provide {attr!r} (M, D(rotor_speed), K, Phi and dofs: Pylon2DOF, "
                f"ModalStructure or the Structure protocol), got {type(structure).__name__}"
            )
    if isinstance(structure, _checked_types()):
        return  # validated by their constructors
    M = v.real_array(f"{name}.M", structure.M, ndim=2)
    n = M.shape[0]
    if M.shape != (n, n) or n == 0:
        raise ValueError(f"{name}.M must be square (n, n) with n >= 1, got shape {M.shape}")
    K = v.real_array(f"{name}.K", structure.K, shape=(n, n))
    Phi = v.real_array(f"{name}.Phi", structure.Phi, ndim=2)
    check_phi(Phi, n, f"{name}.Phi")
    if not callable(structure.D):
        raise TypeError(f"{name}.D must be a method D(rotor_speed) returning the (n, n) damping matrix, "
                        f"got {type(structure.D).__name__}")
    v.real_array(f"{name}.D(0)", structure.D(0.0), shape=(n, n))
    dofs = structure.dofs
    if isinstance(dofs, str) or len(tuple(dofs)) != n or len(set(dofs)) != n:
        raise ValueError(f"{name}.dofs must be {n} distinct names (one per row of M), got {dofs!r}")
    v.real_scalar(f"{name}.structural_damping", getattr(structure, "structural_damping", 0.0), low=0.0)
    check_mass(M, f"{name}.M")
    check_stiffness(K, f"{name}.K")


def _check_symmetric(A: np.ndarray, name: str, advice: str = "") -> None:
    """Raise ValueError unless ``A`` is symmetric to ``_SYM_RTOL`` of its largest entry."""
    scale = max(float(np.max(np.abs(A))), np.finfo(float).tiny)
    asym = float(np.max(np.abs(A - A.T)))
    if asym > _SYM_RTOL * scale:
        raise ValueError(
            f"{name} must be symmetric; max |{name} - {name}^T| = {asym:.3e} exceeds "
            f"{_SYM_RTOL:g} x max|{name}| = {_SYM_RTOL * scale:.3e}{advice}"
        )


def check_mass(M: np.ndarray, name: str = "M") -> None:
    """Raise ValueError unless ``M`` is symmetric positive definite; warn
    (:class:`~whirlrom.warnings.ConditioningWarning`) when its condition number exceeds
    1e8."""
    _check_symmetric(M, name)
    lam = np.linalg.eigvalsh(0.5 * (M + M.T))
    # eigvalsh is accurate to ~eps * max|lam|: a smallest eigenvalue below that is zero
    tiny = 16 * np.finfo(float).eps * max(float(np.max(np.abs(lam))), np.finfo(float).tiny)
    if lam.min() <= tiny:
        raise ValueError(
            f"{name} must be positive definite (every mode must carry mass); its smallest "
            f"eigenvalue is {lam.min():.6e}, valid range > 0"
        )
    cond = float(lam.max() / lam.min())
    if cond > _MASS_COND_WARN:
        warnings.warn(
            f"{name} is ill-conditioned (condition number {cond:.3e} > {_MASS_COND_WARN:.0e}, eigenvalues "
            f"from {lam.min():.3e} to {lam.max():.3e}): the coupled eigenproblem loses about "
            f"{math.log10(cond):.0f} of the 16 significant digits. Check the units of the coordinates, "
            "or mass-normalise the modes",
            ConditioningWarning, stacklevel=v.user_stacklevel(),
        )


def check_stiffness(K: np.ndarray, name: str = "K") -> None:
    """Raise ValueError unless ``K`` is symmetric positive semi-definite."""
    _check_symmetric(K, name, " (put circulatory terms in the propeller model, not in the structure)")
    lam = np.linalg.eigvalsh(0.5 * (K + K.T))
    # zero eigenvalues (rigid-body modes) are legal; round-off may make them slightly negative
    if lam.size and lam.min() < -1e-12 * max(float(np.max(np.abs(lam))), 1.0):
        raise ValueError(
            f"{name} must be positive semi-definite (negative stiffness is not a structure); "
            f"its smallest eigenvalue is {lam.min():.6e}, valid range >= 0"
        )


def check_phi(Phi: np.ndarray, n: int, name: str = "Phi_hub") -> None:
    if Phi.shape != (len(HUB_DOFS), n):
        raise ValueError(
            f"{name} must have shape (6, n={n}) with rows in HUB_DOFS order {HUB_DOFS}, "
            f"got shape {Phi.shape}"
        )


def equivalent_viscous_damping(M: np.ndarray, K: np.ndarray, g: float) -> np.ndarray:
    """Viscous matrix equivalent to hysteretic damping ``i g K`` at each in-vacuo frequency.

    With the undamped modes ``U`` (``U^T M U = I``, ``U^T K U = diag(w_r^2)``), the hysteretic
    term ``i g w_r^2`` of mode r equals the viscous term ``i w c_r`` at ``w = w_r`` when
    ``c_r = g w_r``, i.e. a damping ratio ``g / 2`` in every elastic mode; rigid-body modes
    (``w_r = 0``) get none. Hence ``D_eq = M U diag(g w_r) U^T M``.

    Parameters
    ----------
    M, K : ndarray, shape (n, n)
        Symmetric positive definite mass and positive semi-definite stiffness.
    g : float
        Hysteretic damping coefficient (>= 0).

    Returns
    -------
    ndarray, shape (n, n)
        Symmetric equivalent viscous damping matrix, N m s/rad (or modal units).
    """
    g = v.real_scalar("g", g, low=0.0)
    n = M.shape[0]
    if g == 0.0 or n == 0:
        return np.zeros((n, n))
    import scipy.linalg

    lam, U = scipy.linalg.eigh(K, M)  # U^T M U = I
    w = np.sqrt(np.clip(lam, 0.0, None))
    MU = M @ U
    return (MU * (g * w)) @ MU.T


@dataclass(frozen=True, init=False, eq=False)
class ModalStructure:
    """Any linear structural model in generalised (e.g. modal) coordinates.

    ``M q'' + (D + Omega gyro) q' + K q = Phi_hub^T F``, ``X_hub = Phi_hub q``.

    Parameters
    ----------
    M : array_like, shape (n, n)
        Mass matrix (symmetric positive definite), in the units of ``q`` (kg, kg m^2, or 1 for
        mass-normalised modes).
    D : array_like, shape (n, n)
        Viscous damping matrix at rest (no gyroscopic part), N s/m-like units.
    K : array_like, shape (n, n)
        Stiffness matrix (symmetric positive semi-definite).
    Phi_hub : array_like, shape (6, n)
        Hub motion per unit ``q``, rows in ``HUB_DOFS`` order (x, y, z in m; phi, theta, psi
        in rad).
    gyro : array_like, shape (n, n), optional
        Gyroscopic matrix per unit rotor speed (``G(Omega) = Omega * gyro``, on the left-hand
        side), kg m^2-like units; skew-symmetric for a true gyroscopic coupling. ``None``: no
        gyroscopic terms.
    dofs : sequence of str, optional
        Names of the ``n`` coordinates (distinct); ``('q1', ..., 'qn')`` by default.
    structural_damping : float
        Hysteretic damping coefficient ``g`` (>= 0): complex stiffness ``K (1 + i g)`` in the
        frequency-domain solvers; equivalent viscous damping in the eigenproblem.

    Attributes
    ----------
    D_viscous : ndarray, shape (n, n)
        The constructor's ``D`` (viscous damping at rest, read-only), in the units of ``D``.

    Notes
    -----
    The constructor arguments are stored under the same names except ``D``, which is kept as
    :attr:`D_viscous` because :meth:`D` is the method every structure exposes
    (``D(rotor_speed) = D_viscous + rotor_speed * gyro``). Use :meth:`replace` (not
    ``dataclasses.replace``) to build a modified copy for sweeps.
    """

    M: np.ndarray
    D_viscous: np.ndarray
    K: np.ndarray
    Phi_hub: np.ndarray
    gyro: np.ndarray | None
    dofs: tuple[str, ...]
    structural_damping: float = field(default=0.0)

    # labels of coupled modes use the dominant DOF, not the whirl sense (see CoupledSystem)
    whirl_labels = False

    def __init__(self, M, D, K, Phi_hub, gyro=None, dofs=None, structural_damping: float = 0.0):
        M = v.real_array("M", M, ndim=2)
        n = M.shape[0]
        if M.shape != (n, n) or n == 0:
            raise ValueError(f"M must be square (n, n) with n >= 1, got shape {M.shape}")
        D = v.real_array("D", D)
        K = v.real_array("K", K)
        for name, arr in (("D", D), ("K", K)):
            if arr.shape != (n, n):
                raise ValueError(f"{name} must have shape {(n, n)} (that of M), got {arr.shape}")
        Phi_hub = v.real_array("Phi_hub", Phi_hub, ndim=2)
        check_phi(Phi_hub, n, "Phi_hub")
        check_mass(M, "M")
        check_stiffness(K, "K")
        if gyro is not None:
            gyro = v.real_array("gyro", gyro, shape=(n, n))
            scale = max(float(np.max(np.abs(gyro))), np.finfo(float).tiny)
            if np.max(np.abs(gyro + gyro.T)) > _SYM_RTOL * scale:
                warnings.warn(
                    "gyro is not skew-symmetric: its symmetric part acts as rotor-speed-"
                    "dependent viscous damping, not as a gyroscopic (energy-neutral) coupling. "
                    "Check the sign convention G = Omega * gyro on the left-hand side.",
                    AssumptionWarning, stacklevel=v.user_stacklevel(),
                )
            gyro = v.frozen_array(gyro)
        if dofs is None:
            dofs = tuple(f"q{i + 1}" for i in range(n))
        else:
            if isinstance(dofs, str):
                raise TypeError(f"dofs must be a sequence of {n} strings, got the string {dofs!r}")
            dofs = tuple(dofs)
            if len(dofs) != n or len(set(dofs)) != n or not all(isinstance(d, str) for d in dofs):
                raise ValueError(f"dofs must be {n} distinct strings, got {dofs!r}")
        g = v.real_scalar("structural_damping", structural_damping, low=0.0)
        object.__setattr__(self, "M", v.frozen_array(M))
        object.__setattr__(self, "D_viscous", v.frozen_array(D))
        object.__setattr__(self, "K", v.frozen_array(K))
        object.__setattr__(self, "Phi_hub", v.frozen_array(Phi_hub))
        object.__setattr__(self, "gyro", gyro)
        object.__setattr__(self, "dofs", dofs)
        object.__setattr__(self, "structural_damping", g)

    @property
    def n_dofs(self) -> int:
        """Number of generalised coordinates ``n``."""
        return self.M.shape[0]

    @property
    def Phi(self) -> np.ndarray:
        """Hub mode shapes ``Phi[6, n]`` (rows x, y, z, phi, theta, psi)."""
        return self.Phi_hub

    def G(self, rotor_speed: float) -> np.ndarray:
        """Gyroscopic matrix ``Omega * gyro`` (left-hand side), in the units of :attr:`D_viscous`.

        Parameters
        ----------
        rotor_speed : float
            Rotor speed ``Omega``, rad/s (positive: spin about ``+x``).

        Returns
        -------
        ndarray, shape (n, n)
            Zero when the structure has no ``gyro``.
        """
        om = v.real_scalar("rotor_speed", rotor_speed)
        if self.gyro is None:
            return np.zeros((self.n_dofs, self.n_dofs))
        return om * self.gyro

    def D(self, rotor_speed: float = 0.0) -> np.ndarray:
        """Viscous plus gyroscopic matrix ``D_viscous + Omega * gyro``, (n, n).

        Parameters
        ----------
        rotor_speed : float
            Rotor speed Omega, rad/s.
        """
        return self.D_viscous + self.G(rotor_speed)

    def replace(self, **changes) -> ModalStructure:
        """Copy with some constructor arguments changed (validated again).

        Parameters
        ----------
        **changes
            New values by constructor name: ``M``, ``D`` (viscous part), ``K``, ``Phi_hub``,
            ``gyro``, ``dofs``, ``structural_damping``; any other name raises TypeError.
        """
        args = dict(M=self.M, D=self.D_viscous, K=self.K, Phi_hub=self.Phi_hub, gyro=self.gyro,
                    dofs=self.dofs, structural_damping=self.structural_damping)
        bad = set(changes) - set(args)
        if bad:
            raise TypeError(f"replace got unknown argument(s) {sorted(bad)}; valid: {sorted(args)}")
        args.update(changes)
        return ModalStructure(**args)

    def natural_frequencies(self) -> np.ndarray:
        """Undamped in-vacuo natural frequencies at rest, rad/s, ascending, shape (n,)."""
        import scipy.linalg

        lam = scipy.linalg.eigh(self.K, self.M, eigvals_only=True)
        return np.sqrt(np.clip(lam, 0.0, None))

    def __repr__(self) -> str:
        return (f"ModalStructure(n_dofs={self.n_dofs}, dofs={self.dofs}, "
                f"gyro={'yes' if self.gyro is not None else 'no'}, "
                f"structural_damping={self.structural_damping})")


def _checked_types():
    from .pylon import Pylon2DOF

    return (ModalStructure, Pylon2DOF)
