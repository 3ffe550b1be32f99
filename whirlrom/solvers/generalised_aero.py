"""Generalised aerodynamics of any frequency-response hub model, for the pk-, g- and cFRF solvers.

The frequency-domain solvers need the hub transfer matrix only on the imaginary axis, through
one protocol (:class:`FrequencyResponse`): labels ``inputs``, ``outputs`` and
``transfer(omega) -> H[n_freq, p, m]``. Tabulated spectra (a
:class:`~whirlrom.transfer_matrix.TransferMatrix`, whose ``transfer`` interpolates inside its
band) and models (:class:`~whirlrom.hub_model.HubStateSpace`, a
:class:`~whirlrom.rational.PropellerROM`, the Houbolt-Reed derivatives, a linearised
propeller) are used the same way. A model that also has a sample grid ``omega`` (tabulated
spectra) keeps the solvers on that grid: it bounds the band, is the default frequency grid
of the g-method and the cFRF, and its spacing is the finite-difference step of ``dQ/domega``.
Without ``omega`` the band is unbounded and the derivative uses a relative step.
"""

from __future__ import annotations

import functools
from typing import Protocol, runtime_checkable

import numpy as np

from .. import _validation as v
from ..coupling.coupled_system import connect_hub
from ..propeller import OperatingPoint
from ..structure import check_structure

__all__ = ["FrequencyResponse", "GeneralisedAero", "generalised_aero_matrix", "operating_point_of"]

# Relative finite-difference step of dQ/domega for models without a sample grid: truncation
# ~ step^2 |Q'''| / 6 and round-off ~ eps / step balance near 1e-5 (both ~1e-10 relative).
_FD_STEP = 1e-5


@runtime_checkable
class FrequencyResponse(Protocol):
    """What the frequency-domain solvers need from a hub model.

    Attributes
    ----------
    inputs : tuple of str
        Input labels (hub DOFs are connected to the structure, others are ignored).
    outputs : tuple of str
        Output labels (hub loads load the structure, others are ignored).
    """

    inputs: tuple[str, ...]
    outputs: tuple[str, ...]

    def transfer(self, omega) -> np.ndarray:
        """``H[len(omega), n_out, n_in]`` at angular frequencies ``omega`` (rad/s).

        Parameters
        ----------
        omega : array_like of float, shape (n_freq,)
            Angular frequencies, rad/s.
        """
        ...


def operating_point_of(model, op) -> OperatingPoint:
    """``op``, or the model's own ``operating_point`` (or ``op``) when ``op`` is None.

    Parameters
    ----------
    model : object
        Hub model or spectra, possibly carrying its operating point.
    op : OperatingPoint or None
        Explicit operating point.
    """
    if op is None:
        for name in ("operating_point", "op"):
            op = getattr(model, name, None)
            if op is not None:
                break
        if op is None:
            raise ValueError("op is required: the spectra carry no operating_point")
    if not isinstance(op, OperatingPoint):
        raise TypeError(f"op must be a whirlrom.OperatingPoint, got {type(op).__name__}")
    return op


class GeneralisedAero:
    """Generalised aerodynamic matrix ``Q(i w) = Phi_out^T H(i w) Phi_in`` of a hub model.

    Parameters
    ----------
    structure : Structure
        Provides the hub mode shapes ``Phi[6, n]``; the same label checks as
        :class:`whirlrom.coupling.CoupledSystem` apply (:func:`whirlrom.coupling.connect_hub`).
    spectra : FrequencyResponse
        Hub model with ``inputs``, ``outputs`` and ``transfer(omega)``; an optional sample grid
        ``omega`` (rad/s, strictly increasing, >= 0) sets the band (module notes).
    """

    def __init__(self, structure, spectra):
        check_structure(structure)
        for attr in ("inputs", "outputs", "transfer"):
            if not hasattr(spectra, attr):
                raise TypeError(
                    f"spectra must provide {attr!r} (inputs, outputs, transfer(omega)), "
                    f"got {type(spectra).__name__}"
                )
        if not callable(spectra.transfer):
            raise TypeError(f"spectra.transfer must be callable, got {type(spectra.transfer).__name__}")
        grid = getattr(spectra, "omega", None)
        if grid is not None:
            grid = v.omega_array("spectra.omega", grid)
            if grid.size < 2 or np.any(np.diff(grid) <= 0):
                raise ValueError(
                    "spectra.omega must be strictly increasing with at least 2 samples "
                    f"(rad/s), got {grid.size} samples"
                )
            if grid[0] < 0:
                raise ValueError(f"spectra.omega must be >= 0 rad/s, got omega[0] = {grid[0]}")
        self.structure = structure
        self.spectra = spectra
        self.omega = grid
        self.shape = (len(spectra.outputs), len(spectra.inputs))
        self.connection = connect_hub(
            np.asarray(structure.Phi, float), spectra.inputs, spectra.outputs, model="spectra"
        )

    @property
    def tabulated(self) -> bool:
        """Whether the model has a sample grid ``omega``."""
        return self.omega is not None

    @property
    def band(self) -> tuple[float, float]:
        """Band ``(omega_min, omega_max)``, rad/s: the sample grid's, ``(0, inf)`` without one."""
        if self.omega is None:
            return 0.0, float("inf")
        return float(self.omega[0]), float(self.omega[-1])

    def H(self, omega) -> np.ndarray:
        """The model's ``H[len(omega), p, m]`` at angular frequencies ``omega``, shape-checked.

        Parameters
        ----------
        omega : array_like of float
            Angular frequencies, rad/s (inside the band).
        """
        w = np.atleast_1d(np.asarray(omega, float))
        H = np.asarray(self.spectra.transfer(w))
        if H.shape != (w.size, *self.shape):
            raise ValueError(f"spectra.transfer returned shape {H.shape} for {w.size} frequencies; "
                             f"expected (n_freq, n_out, n_in) = {(w.size, *self.shape)}")
        return H.astype(complex)

    def Q(self, omega) -> np.ndarray:
        """``Q[len(omega), n, n]`` at angular frequencies ``omega``.

        Parameters
        ----------
        omega : array_like of float
            Angular frequencies, rad/s (inside the band).
        """
        return self.connection.generalised(self.H(omega))

    def _step(self, w: np.ndarray) -> np.ndarray:
        """Finite-difference step at ``w`` (rad/s): the local table spacing, or relative."""
        if self.omega is None:
            return _FD_STEP * np.maximum(np.abs(w), self._w_ref)
        idx = np.clip(np.searchsorted(self.omega, w), 1, self.omega.size - 1)
        return self.omega[idx] - self.omega[idx - 1]

    @functools.cached_property
    def _w_ref(self) -> float:
        # frequency scale of a model without a grid: the structure's highest in-vacuo frequency
        M, K = np.asarray(self.structure.M, float), np.asarray(self.structure.K, float)
        lam = np.linalg.eigvals(np.linalg.solve(M, K))
        return max(float(np.sqrt(np.max(np.abs(lam)))), 1e-6)

    def dQ_domega(self, omega) -> np.ndarray:
        """``dQ/dw[len(omega), n, n]`` (per rad/s) by central differences of the model.

        The step is the local table spacing for tabulated spectra (one-sided at the band
        edges; exact for spectra linear in ``w``, e.g. quasi-steady ``K + i w D``), else
        ``1e-5 max(w, w_ref)`` with ``w_ref`` the structure's highest in-vacuo frequency.

        Parameters
        ----------
        omega : array_like of float
            Angular frequencies, rad/s (inside the band).
        """
        w = np.atleast_1d(np.asarray(omega, float))
        h = self._step(w)
        lo, hi = self.band
        wp = np.minimum(w + h, hi)
        wm = w - h
        # A real system has Q(-i w) = conj Q(i w): below a band that starts at 0 the stencil
        # is mirrored, so that dQ/dw(0) = i Im Q(i h) / h is purely imaginary as it must be.
        mirror = (wm < lo) & (lo == 0.0)
        wm = np.where(mirror, wm, np.maximum(wm, lo))
        Qp = self.Q(wp)
        Qm = self.Q(np.abs(wm))
        Qm = np.where(mirror[:, None, None], Qm.conj(), Qm)
        return (Qp - Qm) / (wp - wm)[:, None, None]


def generalised_aero_matrix(structure, spectra, omega=None) -> np.ndarray:
    """``Q[n_freq, n, n] = Phi_out^T H(i w) Phi_in`` (generalised units).

    Parameters
    ----------
    structure : Structure
        Structure with hub mode shapes ``Phi[6, n]``.
    spectra : FrequencyResponse
        Hub model (tabulated spectra or a model).
    omega : array_like, optional
        Angular frequencies, rad/s (default: the sample grid ``spectra.omega``; required for
        a model without one).
    """
    ga = GeneralisedAero(structure, spectra)
    if omega is None:
        if ga.omega is None:
            raise ValueError(f"omega is required: {type(spectra).__name__} has no sample grid")
        return ga.Q(ga.omega)
    return ga.Q(v.omega_array("omega", omega))


class StructuralMatrices:
    """``M``, ``K``, ``D(rotor_speed)`` (float arrays, (n, n)) and the hysteretic ``g`` of a
    structure at one rotor speed (rad/s), with the generalised aerodynamics ``aero``: what the
    frequency-domain solvers (pk, g, cFRF) assemble their matrices from.

    Parameters
    ----------
    structure : Structure
        The structure.
    aero : GeneralisedAero
        Its generalised aerodynamics.
    rotor_speed : float
        Rotor speed, rad/s (gyroscopic matrix).
    """

    def __init__(self, structure, aero: GeneralisedAero, rotor_speed: float):
        self.M = np.asarray(structure.M, float)
        self.K = np.asarray(structure.K, float)
        self.D = np.asarray(structure.D(rotor_speed), float)
        self.g = float(getattr(structure, "structural_damping", 0.0))
        self.aero = aero
        self.n = self.M.shape[0]
