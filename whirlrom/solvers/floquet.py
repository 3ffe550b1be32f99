"""Floquet analysis of the coupled periodic system (the time-domain stability reference).

The coupled model (:class:`~whirlrom.coupling.nonlinear.CoupledPropellerModel`) has blade states in
blade coordinates, so its linearisation along the trim is periodic with the rotor period
``T = 2 pi / Omega``. The monodromy matrix ``Phi(T) = dz(T)/dz(0)`` comes from CVODES forward
sensitivities of the nonlinear model (no linearisation by hand). Its eigenvalues ``mu`` give
the characteristic exponents ``lambda = (ln|mu| + i (arg mu + 2 pi m)) / T``; the integer ``m``
(the frequency ambiguity) is resolved by the dominant harmonic of the Floquet mode (Peters,
Lieb & Ahaus 2011): the periodic part ``p(t) = exp(-lambda_0 t) Phi(t) u`` is sampled over one
period, its blade states are expressed in multi-blade coordinates (fixed frame), and ``m`` is
the harmonic of ``exp(i m Omega t)`` carrying most of its energy.
"""

from __future__ import annotations

import logging
import math
import warnings

import casadi as ca
import numpy as np

from .. import _validation as v
from .._threads import blas_confined
from ..coupling import mode_names
from ..modes import Modes
from ..propeller import OperatingPoint

__all__ = ["floquet_analysis"]

log = logging.getLogger(__name__)


@blas_confined
def floquet_analysis(
    coupled,
    op: OperatingPoint,
    *,
    n_samples: int = 48,
    method: str = "variational",
    rtol: float = 1e-12,
    atol: float = 1e-14,
) -> Modes:
    """Floquet analysis of ``coupled`` at ``op``.

    Parameters
    ----------
    coupled : CoupledPropellerModel
        Structure coupled with the nonlinear propeller model.
    op : OperatingPoint
        Flight condition; ``rotor_speed`` must be > 0 (it sets the period).
    n_samples : int
        Samples of the Floquet modes over one period for the harmonic analysis (even,
        >= 6; resolves harmonics up to ``n_samples / 2``).
    method : {'variational', 'cvodes'}
        How the sensitivities ``Phi(t) = dz(t)/dz(0)`` are integrated. ``'variational'``:
        the forward-sensitivity (variational) equation ``Phi' = J(t) Phi`` with the Jacobian
        ``J(t) = df/dz`` of the nonlinear coupled model from CasADi's automatic
        differentiation along the orbit, represented exactly by its Fourier series in the
        rotor azimuth and integrated with an 8th-order Runge-Kutta method (DOP853, error
        controlled); fast. ``'cvodes'``: CasADi's CVODES forward sensitivities of the
        nonlinear integrator itself; independent but slow (tens of seconds for 58 states),
        kept as a cross-check.
    rtol, atol : float
        Integration tolerances for the sensitivities (the monodromy accuracy sets the
        exponent accuracy: ``d lambda ~ d mu / (|mu| T)``).

    Returns
    -------
    Modes
        Every characteristic exponent (``method='floquet'``): ``eigenvalues`` with the
        resolved frequency (1/s), ``shapes`` the structural part ``q`` of the fixed-frame
        Floquet modes (largest component 1), labels by the rule of
        :class:`~whirlrom.coupling.CoupledSystem` (flap modes named by the propeller's mode
        namer), ``participation`` the structural share. ``diagnostics``: ``multipliers``
        (eigenvalues of the monodromy matrix), ``harmonic`` (the resolved ambiguity ``m``:
        exponent = principal + i m Omega), ``harmonic_share`` (energy share of the dominant
        harmonic in the fixed-frame mode; 1 for a time-invariant equivalent such as an
        isotropic rotor with N >= 3). ``details``: ``op``, ``period`` (``T = 2 pi / Omega``,
        s), ``state_shapes`` (nz, nz) (fixed-frame shapes of all states: structure, then
        multi-blade blade states) and ``state_names``.
    """
    from ..coupling.coupled_system import participation, whirl_ratio
    if not isinstance(op, OperatingPoint):
        raise TypeError(f"op must be a whirlrom.OperatingPoint, got {type(op).__name__}")
    # a NaN tolerance makes the integrator's step control loop forever
    rtol = v.real_scalar("rtol", rtol, low=0.0, low_open=True, high=1e-3)
    atol = v.real_scalar("atol", atol, low=0.0, low_open=True)
    if op.rotor_speed <= 0:
        raise ValueError(
            f"op.rotor_speed must be > 0 for Floquet analysis (period 2 pi/Omega), got {op.rotor_speed}"
        )
    n_samples = v.integer("n_samples", n_samples, low=6)
    n_samples += n_samples % 2
    v.choice("method", method, ("variational", "cvodes"))
    Om = op.rotor_speed
    T = 2.0 * math.pi / Om
    trim = coupled.trim(op)
    nz = coupled.n_states
    grid = np.linspace(0.0, T, n_samples + 1)
    if method == "cvodes":
        S = _sensitivities_cvodes(coupled, op, trim.z, grid, rtol, atol)
    else:
        S = _sensitivities_variational(coupled, op, trim.z, grid, rtol, atol)
    Phi_T = S[-1]
    mu, U = np.linalg.eig(Phi_T)
    lam0 = (np.log(np.abs(mu)) + 1j * np.angle(mu)) / T

    # fixed-frame transform of every sampled mode: structure (and rotor-level) states as they
    # are, blade states in multi-blade coordinates at the sample's azimuth
    n = coupled.n_dofs
    modes_t = S[:-1] @ U  # (n_s, nz, nz): Phi(t_i) u_j
    fixed = np.empty_like(modes_t)
    for i, ti in enumerate(grid[:-1]):
        fixed[i] = coupled.to_fixed_frame(Om * ti) @ modes_t[i]
    periodic = fixed * np.exp(-lam0[None, None, :] * grid[:-1, None, None])
    coeffs = np.fft.fft(periodic, axis=0) / n_samples  # coefficient of exp(+i k Omega t)
    k = np.fft.fftfreq(n_samples, d=1.0 / n_samples).astype(int)
    energy = np.sum(np.abs(coeffs) ** 2, axis=1)  # (n_s, nz)
    dom = np.argmax(energy, axis=0)
    m = k[dom]
    share = energy[dom, np.arange(nz)] / np.maximum(energy.sum(axis=0), np.finfo(float).tiny)
    lam = lam0 + 1j * m * Om
    shapes = coeffs[dom, :, np.arange(nz)].T  # (nz, nz): fixed-frame shape of mode j
    if nz and np.min(share) < 0.99:
        log.info("Floquet: least single-harmonic mode has share %.3f (periodic coefficients)", np.min(share))

    P = participation(shapes)
    Phi = np.asarray(coupled.structure.Phi, float)
    hub_rot = (Phi[[4, 5]] @ shapes[:n]).astype(complex)
    dofs = tuple(coupled.structure.dofs)
    prop_names = coupled.propeller_model.multiblade_state_names
    q = shapes[:n]
    ref = q[np.argmax(np.abs(q), axis=0), np.arange(nz)]
    q = q / np.where(np.abs(ref) > 0, ref, 1.0)
    sigma, dof_share = _structural_shares(coupled, op, lam, shapes)
    labels = mode_names.structural_labels(lam, q, sigma, dof_share, coupled.structure)
    propeller = coupled.propeller_model.propeller
    labels = mode_names.name_modes(
        labels, lam, q, sigma, coupled.structure, namer=propeller.blade, radius=propeller.tip_radius,
        states={"participation": P, "shapes": shapes, "names": prop_names, "offset": 2 * n})
    return Modes(
        eigenvalues=lam, shapes=q, labels=labels, participation=np.clip(sigma.real, 0.0, 1.0),
        whirl_ratio=whirl_ratio(hub_rot[0], hub_rot[1], lam), indices=np.arange(nz),
        dofs=dofs, method="floquet",
        diagnostics={"multipliers": mu, "harmonic": m, "harmonic_share": share, "structural_share": sigma},
        details={"op": op, "period": T, "state_shapes": shapes,
                 "state_names": dofs + tuple(f"{d}_dot" for d in dofs) + prop_names},
    )


def _structural_shares(coupled, op, lam, shapes):
    """Structural shares of the fixed-frame Floquet modes (:mod:`whirlrom.coupling.mode_names`).

    With N >= 3 blades the fixed-frame system is time-invariant and its coordinates are those of
    the exact coupled linearisation, whose input matrix of a generalised force ``B_Q`` gives
    the shares ``(w B_Q) T0' v_q`` with ``W = shapes^-1``. A two-blade rotor has no
    time-invariant form: the share of the structural states in ``sum v_k w_k`` stands in.
    """
    from ..coupling import CoupledSystem

    n = coupled.n_dofs
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", np.exceptions.ComplexWarning)
        W = np.linalg.pinv(shapes) if not np.isfinite(np.linalg.cond(shapes)) else np.linalg.inv(shapes)
    pm = coupled.propeller_model
    if pm.propeller.n_blades >= 3:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the linearisation's own advice is not the point here
            cs = CoupledSystem(coupled.structure, pm.linearize(op), op)
        if cs.state_labels[2 * n:] == tuple(f"prop.{s}" for s in pm.multiblade_state_names):
            M = np.asarray(coupled.structure.M, float)
            D = cs._viscous()
            B_Q = cs._input_matrix()
            # a controller's states follow the propeller's; a structural force does not drive
            # them directly, so their rows of B_Q are zero (the feedback is in the eigenvectors)
            B_Q = np.vstack([B_Q, np.zeros((coupled.n_controller_states, n))])
            return mode_names.shares_from_state_space(lam, shapes, W, B_Q,
                                                      lambda x: 2.0 * x * M + D)
    sigma = np.einsum("ki,ik->i", shapes[: 2 * n], W[:, : 2 * n])
    dof = shapes[:n] * W[:, :n].T + shapes[n: 2 * n] * W[:, n: 2 * n].T
    return sigma, dof


def _sensitivities_cvodes(coupled, op, z_trim, grid, rtol, atol) -> np.ndarray:
    """``Phi(t_i)`` (n_t, nz, nz) from CVODES forward sensitivities of the nonlinear flow."""
    nz = coupled.n_states
    F = coupled.integrator(op, grid, rtol=rtol, atol=atol)
    z0 = ca.MX.sym("z0", nz)
    xf = F(x0=z0)["xf"]
    jac = ca.Function("sens", [z0], [ca.jacobian(ca.vec(xf), z0)])
    # ca.vec stacks the output columns (time samples): rows i*nz..(i+1)*nz-1 are sample i
    return np.asarray(jac(z_trim).full()).reshape(len(grid), nz, nz)


def jacobian_fourier(coupled, op, z_trim, *, tol: float = 1e-11, max_samples: int = 512) -> np.ndarray:
    """Fourier coefficients ``J_k`` of the coupled Jacobian along the (constant) trim orbit,
    ``J(t) = sum_k J_k exp(i k Omega t)``, shape (n_harm, nz, nz) for ``k = 0..n_harm-1``.

    Samples are doubled until the upper half of the harmonics is below ``tol`` relative,
    which makes the series exact to that level (the blade Jacobians are trigonometric
    polynomials of low degree in the azimuth).
    """
    nz = coupled.n_states
    jf = coupled.symbolic["jacobian"]
    p = coupled.parameters(op)
    T = 2.0 * math.pi / op.rotor_speed
    ns = 8
    while True:
        ts = np.arange(ns) * T / ns
        Js = np.asarray(
            jf.map(ns)(np.tile(z_trim[:, None], (1, ns)), ts[None, :], np.tile(p[:, None], (1, ns))).full()
        )
        Js = Js.reshape(nz, ns, nz).transpose(1, 0, 2)  # mapped outputs are concatenated by column
        C = np.fft.fft(Js, axis=0) / ns
        scale = max(float(np.max(np.abs(C))), 1e-300)
        if np.max(np.abs(C[ns // 4 : ns - ns // 4 + 1])) <= tol * scale:
            return C[: ns // 4]
        if ns >= max_samples:
            raise RuntimeError(
                f"the coupled Jacobian is not a short trigonometric series in the azimuth "
                f"(harmonics up to {ns // 2} still {np.max(np.abs(C[ns // 4 : ns // 2])) / scale:.1e} of the "
                "largest); the orbit is not a constant trim state"
            )
        ns *= 2


def _sensitivities_variational(coupled, op, z_trim, grid, rtol, atol) -> np.ndarray:
    """``Phi(t_i)`` (n_t, nz, nz) by integrating the variational equation ``Phi' = J(t) Phi``."""
    from scipy.integrate import solve_ivp

    nz = coupled.n_states
    C = jacobian_fourier(coupled, op, z_trim)
    Om = op.rotor_speed
    kk = np.arange(1, C.shape[0])
    # J(t) = C0 + sum_k 2 Re(C_k) cos(k Omega t) - 2 Im(C_k) sin(k Omega t): the real
    # coefficient matrices stacked, so that J(t) is one matrix-vector product (the RHS is
    # evaluated some 1200 times per period)
    basis = np.concatenate([C[:1].real, 2.0 * C[1:].real, -2.0 * C[1:].imag]).reshape(-1, nz * nz)
    coef = np.empty(basis.shape[0])
    coef[0] = 1.0

    def rhs(t, y):
        ph = kk * (Om * t)
        coef[1:kk.size + 1] = np.cos(ph)
        coef[kk.size + 1:] = np.sin(ph)
        return ((coef @ basis).reshape(nz, nz) @ y.reshape(nz, nz)).ravel()

    sol = solve_ivp(
        rhs,
        (grid[0], grid[-1]),
        np.eye(nz).ravel(),
        method="DOP853",
        t_eval=grid,
        rtol=rtol,
        atol=atol,
    )
    if not sol.success:
        raise RuntimeError(f"Floquet: integration of the variational equation failed: {sol.message}")
    return sol.y.T.reshape(len(grid), nz, nz)
