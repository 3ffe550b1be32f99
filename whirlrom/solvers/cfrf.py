"""Coupled-FRF (cFRF) solver: every coupled pole the spectra can see.

The coupled frequency response of the structure with the tabulated propeller spectra,

    G(i w) = [-w^2 M + i w D(Omega) + K (1 + i g sign w) - Phi^T H(i w) Phi]^-1,

is computed on the spectrum grid and fitted by vector fitting **without** stability
enforcement (unstable coupled poles stay where they are). The fitted poles are the coupled
eigenvalues, including propeller modes hidden inside ``H`` (cyclic flap modes) that a
structure-only solver such as pk cannot follow. The residue ``R_n`` of a pole is (nearly)
rank one, ``R_n ~ v_n w_n^T``; its dominant left singular vector is the structural mode shape.
"""

from __future__ import annotations

import logging

import numpy as np

from .. import _validation as v
from .._threads import blas_confined
from ..coupling import mode_names
from ..modes import Modes
from ..propeller import OperatingPoint
from .generalised_aero import GeneralisedAero, StructuralMatrices, operating_point_of

__all__ = ["coupled_frf", "cfrf_modes"]

log = logging.getLogger(__name__)


def coupled_frf(structure, spectra, op: OperatingPoint | None = None, omega=None):
    """Coupled frequency response ``G[n_freq, n, n]`` (generalised coordinates per generalised
    force) on ``omega``.

    Parameters
    ----------
    structure : Pylon2DOF or ModalStructure
        The structure.
    spectra : FrequencyResponse
        Hub model at ``op`` (tabulated spectra or a model with ``transfer(omega)``).
    op : OperatingPoint, optional
        Default ``spectra.operating_point`` (or ``spectra.op``).
    omega : array_like, optional
        Frequencies inside the band, rad/s (default: the spectra's sample grid; required for a
        model without one).

    Returns
    -------
    omega : ndarray, shape (n_freq,)
        The frequencies, rad/s.
    G : ndarray, complex, shape (n_freq, n, n)
        The coupled frequency response.
    """
    op = operating_point_of(spectra, op)
    aero = GeneralisedAero(structure, spectra)
    if omega is None:
        if not aero.tabulated:
            raise ValueError(f"omega is required: {type(spectra).__name__} has no sample grid")
        w = aero.omega
    else:
        w = v.omega_array("omega", omega)
    Q = aero.Q(w)
    st = StructuralMatrices(structure, aero, op.rotor_speed)
    s = 1j * w[:, None, None]
    Z = s**2 * st.M + s * st.D + st.K * (1.0 + 1j * st.g * np.sign(w)[:, None, None]) - Q
    return w, np.linalg.inv(Z)


@blas_confined
def cfrf_modes(
    structure,
    spectra,
    op: OperatingPoint | None = None,
    *,
    n_poles: int | str | None = None,
    weighting: str = "sqrt",
    tol: float = 1e-5,
    max_poles: int = 40,
    omega=None,
    **fit_options,
) -> Modes:
    """Coupled poles from vector fitting of the coupled FRF (no stability enforcement).

    Parameters
    ----------
    structure : Pylon2DOF or ModalStructure
        The structure.
    spectra : FrequencyResponse
        Hub model at ``op``: pulse-identified spectra or any model with ``transfer(omega)``.
    op : OperatingPoint, optional
        Default ``spectra.operating_point`` (or ``spectra.op``).
    n_poles : int or 'auto', optional
        Order of the fit. Default ``4 n_dofs + 4`` (12 for the pitch/yaw pylon): two pole
        pairs per structural mode plus two pairs for propeller modes; spurious poles are
        removed by their contribution. ``'auto'`` adds pole pairs until the weighted relative
        error is below ``tol``; with identified spectra this tends to chase their noise with
        spurious pairs next to the lightly damped whirl peaks, hence the fixed default.
    weighting : {'sqrt', 'none', 'relative'}
        Sample weights ``1/sqrt(||G||)`` (default), 1, or ``1/||G||``. The whirl peaks of
        ``G`` are orders of magnitude above the propeller modes; the square-root weighting
        lets the fit see the flap modes without giving the noise between peaks full weight.
    tol : float
        Target weighted relative error of ``n_poles='auto'`` and the threshold of the poor-fit
        note in the log.
    max_poles : int
        Largest order tried by ``n_poles='auto'``.
    omega : array_like, optional
        Frequencies of the coupled FRF, rad/s (default the spectra's sample grid; required
        for a model without one).
    **fit_options
        Further keyword arguments of :func:`whirlrom.rational.vector_fit`.

    Returns
    -------
    Modes
        Every fitted pole (conjugate pairs included, ``method='cfrf'``); ``shapes`` the
        dominant left singular vector of each residue; labels by the rule every method shares
        (:mod:`whirlrom.coupling.mode_names`) on the structural share ``trace(T0' R)`` of each
        fitted residue ``R`` (``'backward whirl'`` / ``'forward whirl'`` for a pylon, the
        dominant DOF otherwise, ``'propeller'`` below a share of 0.5);
        ``participation`` the real part of the share (clipped to 0..1);
        ``diagnostics['structural_share']`` the share itself, ``diagnostics['strength']``
        ``||R_n|| |lambda_n|`` relative to the largest (how strongly a pole shows in ``G``);
        ``details``: ``omega`` (grid of the FRF, rad/s), ``G`` (the fitted FRF), ``fit``
        (the :class:`~whirlrom.rational.VectorFitResult`).
    """
    import warnings

    from ..coupling.coupled_system import whirl_ratio
    from ..rational import vector_fit
    from ..warnings import FitWarning

    op = operating_point_of(spectra, op)
    v.choice("weighting", weighting, ("sqrt", "none", "relative"))
    w, G = coupled_frf(structure, spectra, op, omega)
    n = G.shape[1]
    if n_poles is None:
        n_poles = 4 * n + 4
    nrm = np.linalg.norm(G.reshape(w.size, -1), axis=1)
    nrm = np.where(nrm > 0, nrm, 1.0)
    weights = {"sqrt": 1.0 / np.sqrt(nrm), "none": None, "relative": 1.0 / nrm}[weighting]
    s = 1j * w
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FitWarning)
        fit = vector_fit(
            s, G, n_poles, None, stable=False, weights=weights, tol=tol, max_poles=max_poles, **fit_options
        )
    for wrn in caught:
        log.info("cfrf fit at %s: %s", op, wrn.message)
    lam = np.asarray(fit.poles, complex)
    R = np.asarray(fit.residues, complex)
    shapes = np.zeros((n, lam.size), complex)
    strength = np.zeros(lam.size)
    for i in range(lam.size):
        U, S, _ = np.linalg.svd(R[i])
        shapes[:, i] = U[:, 0] / U[np.argmax(np.abs(U[:, 0])), 0]
        strength[i] = S[0] * abs(lam[i])
    strength = strength / max(float(np.max(strength)), 1e-300)
    st = StructuralMatrices(structure, GeneralisedAero(structure, spectra), op.rotor_speed)
    sigma, dof = mode_names.shares_from_residues(lam, R, lambda p: 2.0 * p * st.M + st.D)
    labels = mode_names.structural_labels(lam, shapes, sigma, dof, structure)
    Phi = np.asarray(structure.Phi, float)
    hub_rot = Phi[[4, 5]] @ shapes
    ratio = whirl_ratio(hub_rot[0], hub_rot[1], lam)
    dofs = tuple(structure.dofs)
    return Modes(
        eigenvalues=lam, shapes=shapes, labels=labels, participation=np.clip(sigma.real, 0.0, 1.0),
        whirl_ratio=ratio, indices=np.arange(lam.size), dofs=dofs, method="cfrf",
        diagnostics={"strength": strength, "structural_share": sigma},
        details={"omega": w, "G": G, "fit": fit},
    )
