"""State-space ROMs of hub spectra (fit_rom / PropellerROM) against independent paths.

Rung 4 of ``docs/verification.md#the-ladder``: a ROM fitted to *pulse-identified* spectra
(nonlinear CVODES runs, Laplace-transform ratio) is compared with the *exact* linearised spectra
``lin.transfer`` (MBC Jacobians, no simulation, no fit), on the grid and between grid points;
its poles with the exact eigenvalues; its time response with the nonlinear simulation; its
python-control export with python-control's own frequency evaluation and interconnection;
its coupled eigenvalues with the exact coupled system. Known rational functions check the
fit and the minimal realisation where the truth is known in closed form.

Error metric (``docs/verification.md#accuracy-measure``): per entry, ``max_k |H_rom - H_exact|``
over that entry's largest exact magnitude. Entries that vanish by axial symmetry (collective
loads Fx, Mx under cyclic hub motion) are compared against the largest exact entry of the same kind (force or
moment) in their column, as in tests/test_identification.py.
"""

from __future__ import annotations

import functools
import math
import warnings

import casadi
import h5py
import numpy as np
import pytest
import scipy.integrate
from reference_functions import rational  # tests/ is on sys.path (pytest prepend import mode)
from scipy.optimize import linear_sum_assignment

import whirlrom
from whirlrom import reference as ref
from whirlrom.coupling import CoupledSystem
from whirlrom.hub_model import HubStateSpace
from whirlrom.identification.identify import identify
from whirlrom.io import CorruptFileError, FileKindError, MissingDataError, WhirlromFileError
from whirlrom.labels import HUB_DOFS, HUB_LOADS
from whirlrom.model import PropellerModel
from whirlrom.rational import PropellerROM, fit_rom
from whirlrom.transfer_matrix import TransferMatrix
from whirlrom.warnings import FitWarning, StabilityWarning

IN_PLANE = ("y", "z", "theta", "psi")
OMEGA = np.linspace(0.0, 2.0 * math.pi * ref.BAND_HZ, ref.N_FREQUENCIES)
# Midpoints of the grid: between the fitted samples (interpolation by the ROM itself).
OMEGA_MID = 0.5 * (OMEGA[1:] + OMEGA[:-1])
# ROM vs exact spectra: the acceptance limit 1e-3 is the ceiling. A ROM of pulse-identified
# spectra sits within the fit tolerance (default 1e-4, on the fitted data) plus the
# identification error (<= 3e-6) of the exact spectra: observed 1.8e-5 (rigid), 3.4e-5 (flap)
# and 3.2e-5 (windowed samples), between the grid points as on it.
TOL_ROM = 1e-4


# ------------------------------------------------------------------------------------------
# reference data (module-level caches: one identification and one fit per blade model)
# ------------------------------------------------------------------------------------------
@functools.cache
def _model(blade: str) -> PropellerModel:
    return PropellerModel(ref.propeller(blade), "wagner")


@functools.cache
def _linear(blade: str):
    return _model(blade).linearize(ref.operating_point())


@functools.cache
def _identified(blade: str) -> TransferMatrix:
    return identify(_model(blade), ref.operating_point(), dofs="in-plane")


@functools.cache
def _rom(blade: str) -> PropellerROM:
    return fit_rom(_identified(blade))


def _vanishes(load: str, dof: str) -> bool:
    """Zero at linear order by axial symmetry (collective/cyclic decoupling, N >= 3)."""
    return (load in ("Fx", "Mx")) != (dof in ("x", "phi"))


def _scales(H_ex: np.ndarray, outputs, inputs) -> np.ndarray:
    """Per-entry reference magnitudes of the module docstring, from the exact spectra."""
    peak = np.abs(H_ex).max(axis=0)
    scale = peak.copy()
    for j, dof in enumerate(inputs):
        for rows in (range(0, 3), range(3, 6)):
            live = [i for i in rows if not _vanishes(outputs[i], dof)]
            for i in rows:
                if _vanishes(outputs[i], dof):
                    scale[i, j] = max(peak[k, j] for k in live)
    return scale


def _rel_errors(H: np.ndarray, H_ex: np.ndarray, scale: np.ndarray) -> np.ndarray:
    return np.abs(H - H_ex).max(axis=0) / scale


def _exact_in_plane(blade: str, omega) -> np.ndarray:
    cols = [HUB_DOFS.index(d) for d in IN_PLANE]
    return _linear(blade).transfer(omega)[:, :, cols]


def _known_model(seed=3, unstable=False):
    """Known 4x4 (Fy, Fz, My, Mz) x (y, z, theta, psi) rational model with rank-1/2 residues.

    Returns (poles, residues, poly, states): states = sum of residue ranks (pairs twice).
    """
    rng = np.random.default_rng(seed)
    p = m = 4
    up = np.array([-3.0 + 60j, -8.0 + 150j, -20.0 + 300j, (4.0 if unstable else -5.0) + 420j])
    rank = [1, 2, 1, 2]
    real = np.array([-80.0, -250.0])
    rank_r = [1, 3]
    poles, residues, states = [], [], 0
    for a, rk in zip(up, rank, strict=True):
        R = sum(np.outer(rng.standard_normal(p) + 1j * rng.standard_normal(p),
                         rng.standard_normal(m) + 1j * rng.standard_normal(m)) for _ in range(rk))
        R = R * abs(a) * 50
        poles += [a, np.conj(a)]
        residues += [R, np.conj(R)]
        states += 2 * rk
    for a, rk in zip(real, rank_r, strict=True):
        R = sum(np.outer(rng.standard_normal(p), rng.standard_normal(m)) for _ in range(rk))
        poles.append(complex(a))
        residues.append(R.astype(complex) * abs(a) * 50)
        states += rk
    poly = (rng.standard_normal((p, m)) * 1e3, rng.standard_normal((p, m)) * 10,
            rng.standard_normal((p, m)) * 0.5)
    return np.array(poles), np.array(residues), poly, states


def _known_tm(omega=OMEGA, abscissa=0.0, **kw):
    poles, residues, poly, states = _known_model(**kw)
    H = rational(abscissa + 1j * omega, poles, residues, poly)
    prov = {"method": "synthetic"}
    if abscissa:
        prov["exponential_window"] = abscissa
    tm = TransferMatrix(omega, H, outputs=("Fy", "Fz", "My", "Mz"), inputs=IN_PLANE,
                        operating_point=ref.operating_point(), provenance=prov)
    return tm, (poles, residues, poly, states)


def _pole_errors(fitted, true):
    cost = np.abs(fitted[None, :] - true[:, None]) / np.abs(true)[:, None]
    r, c = linear_sum_assignment(cost)
    assert len(r) == len(true)
    return cost[r, c]


# ------------------------------------------------------------------------------------------
# 4. ROM of the reference spectra vs the exact spectra
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("blade", ["rigid", "flap"])
def test_rom_of_pulse_spectra_matches_exact_spectra(blade):
    rom = _rom(blade)
    tm = _identified(blade)
    assert rom.inputs == IN_PLANE and rom.outputs == HUB_LOADS == tm.outputs
    assert rom.operating_point == ref.operating_point()
    assert rom.error.max() <= 1e-4                      # the default tol, on the fitted data
    for omega in (OMEGA, OMEGA_MID):
        H_ex = _exact_in_plane(blade, omega)
        # the vanishing entries must vanish in the exact H (else the column scale is wrong):
        # round-off, observed 6.5e-16; 1e-14
        assert np.abs(H_ex[:, [0, 3], :]).max() < 1e-14 * np.abs(H_ex).max()
        scale = _scales(_exact_in_plane(blade, OMEGA), HUB_LOADS, IN_PLANE)
        err = _rel_errors(rom.transfer(omega), H_ex, scale)
        assert err.max() <= TOL_ROM, f"{blade}: ROM vs exact {err.max():.3e}\n{err}"
    # the fit's own metric measures exactly the vanishing entries against their column
    vanish = np.array([[_vanishes(o, i) for i in IN_PLANE] for o in HUB_LOADS])
    assert np.array_equal(rom.error.column_scaled, vanish)
    # compare() against the exact spectra gives the same number as computed here
    exact_tm = TransferMatrix(OMEGA, _exact_in_plane(blade, OMEGA), inputs=IN_PLANE)
    grid_err = _rel_errors(rom.transfer(OMEGA), exact_tm.H, scale)
    assert rom.compare(exact_tm).relative == pytest.approx(grid_err, rel=1e-14, abs=0)  # observed 0
    # number of states: reported; small compared with the exact model's
    assert rom.n_states <= _linear(blade).n_states
    print(f"{blade}: {rom.n_poles} poles, {rom.n_states} states, ROM vs exact "
          f"{err.max():.2e} (between grid points)")


def test_flap_rom_poles_include_the_exact_cyclic_flap_poles():
    lin = _linear("flap")
    lam = lin.poles()
    light = lam[(np.abs(lam.real) / np.abs(lam) < 0.2) & (lam.imag > 0)]
    # Which of them the in-plane spectra contain: modal residues of the exact model
    # (eigenvectors of A, B = B0 + lambda B1 + lambda^2 B2), independent of the fit.
    hub = lin  # the linearised propeller is a HubStateSpace
    w, V = np.linalg.eig(hub.A)
    W = np.linalg.inv(V)
    cols = [HUB_DOFS.index(d) for d in IN_PLANE]
    H_ex = _exact_in_plane("flap", OMEGA)
    peak = np.abs(H_ex).max()
    excited = []
    for p in light:
        k = int(np.argmin(np.abs(w - p)))
        Bk = (hub.B[0] + p * hub.B[1] + p**2 * hub.B[2])[:, cols]
        R = np.outer(hub.C @ V[:, k], W[k] @ Bk)
        if np.abs(R).max() / abs(p.real) > 1e-3 * peak:   # visible at its resonance
            excited.append(p)
    # the cyclic flap modes (regressing and advancing) are excited; the collective one
    # (omega_beta, between them) does not reach the cyclic loads
    assert len(excited) == 2
    rom = _rom("flap")
    for p in excited:
        rel = np.min(np.abs(rom.poles - p)) / abs(p)
        # observed 3.1e-6; 1.5e-5 = 5x
        assert rel <= 1.5e-5, f"exact flap pole {p} not in the ROM (closest {rel:.2e})"
        print(f"flap pole {p:.4f}: ROM pole error {rel:.2e}")
    table = rom.pole_table()
    k = int(np.argmin(np.abs(table.poles - excited[0])))
    # observed 3.0e-6 (frequency) and 9.7e-6 (damping ratio); 5x
    assert table.frequency_hz[k] == pytest.approx(excited[0].imag / (2 * math.pi), rel=1.5e-5, abs=0)
    assert table.damping_ratio[k] == pytest.approx(-excited[0].real / abs(excited[0]), rel=5e-5, abs=0)
    # a single whirl mode: rank-one residue, one state pair
    assert table.n_states[k] == 2


# ------------------------------------------------------------------------------------------
# 5. time domain: ROM driven by hub pulses vs the nonlinear simulation
# ------------------------------------------------------------------------------------------
TAU, T0 = 0.012, 0.08   # Gaussian width (s): |X(i w)| < 1e-10 of its peak beyond 90 Hz
AMPS = {"y": 1e-5, "z": -0.6e-5, "theta": 1e-5, "psi": 0.7e-5}   # small: linear range
DELAYS = {"y": 0.0, "z": 0.013, "theta": 0.027, "psi": 0.041}


def _gaussians(t):
    """Hub motion X and its analytic first and second derivatives, (3, 4) for IN_PLANE."""
    X = np.zeros((3, len(IN_PLANE)))
    for k, d in enumerate(IN_PLANE):
        u = (t - T0 - DELAYS[d]) / TAU
        g = AMPS[d] * math.exp(-u * u / 2)
        X[:, k] = g, -u / TAU * g, (u * u - 1) / TAU**2 * g
    return X


@pytest.mark.parametrize("blade", ["rigid", "flap"])
def test_rom_time_response_matches_nonlinear_simulation(blade):
    def motion(t):
        X = [0] * 6
        for d, amp in AMPS.items():
            X[HUB_DOFS.index(d)] = amp * casadi.exp(-((t - T0 - DELAYS[d]) / TAU) ** 2 / 2)
        return X

    t = np.arange(0.0, 0.4, 2e-4)
    sim = _model(blade).simulate(ref.operating_point(), motion, t, rtol=1e-10, atol=1e-16)
    F_sim = sim.perturbation_loads
    rom = _rom(blade)
    # the ROM integrated independently of its frequency response: explicit RK, tight tolerances
    sol = scipy.integrate.solve_ivp(lambda tt, x: rom.A @ x + rom.B @ _gaussians(tt)[0],
                                    (t[0], t[-1]), np.zeros(rom.n_states), t_eval=t,
                                    method="DOP853", rtol=1e-11, atol=1e-16)
    assert sol.success
    Xs = np.array([_gaussians(tt) for tt in t])                  # (n_t, 3, 4)
    F_rom = sol.y.T @ rom.C.T + np.einsum("qpm,tqm->tp", rom.D, Xs)
    err = np.abs(F_rom - F_sim).max(axis=0)
    peak = np.abs(F_sim).max(axis=0)
    # forces against the largest force, moments against the largest moment (Fx, Mx vanish at
    # linear order: their peaks are second-order effects)
    rel = np.concatenate([err[:3] / peak[:3].max(), err[3:] / peak[3:].max()])
    # the acceptance limit is 1e-3; observed 3.7e-5 (rigid) and 1.2e-4 (flap): the ROM's fit
    # error and the nonlinearity of the simulation at 1e-5 hub motion
    tol = {"rigid": 2e-4, "flap": 5e-4}[blade]
    assert rel.max() <= tol, f"{blade}: time-domain error / peak {rel}"
    print(f"{blade}: time-domain error {rel.max():.2e} of the peak")


# ------------------------------------------------------------------------------------------
# 6. python-control export
# ------------------------------------------------------------------------------------------
def test_to_control_frequency_response_and_closed_loop():
    import control

    rom = _rom("flap")
    sys, D1, D2 = rom.to_control()
    assert isinstance(sys, control.StateSpace)
    assert list(sys.input_labels) == list(rom.inputs)
    assert list(sys.output_labels) == list(rom.outputs)
    assert sys.nstates == rom.n_states
    w = np.linspace(1.0, 560.0, 97)
    resp = control.frequency_response(sys, w)
    G = np.moveaxis(np.asarray(resp.complex).reshape(len(rom.outputs), len(rom.inputs), w.size), -1, 0)
    H = G + (1j * w)[:, None, None] * D1 + (1j * w)[:, None, None] ** 2 * D2
    ref_H = rom.transfer(w)
    # two evaluation algorithms (python-control vs modal evaluation): round-off agreement,
    # observed 4.6e-16; 5e-15
    assert np.abs(H - ref_H).max() <= 5e-15 * np.abs(ref_H).max()
    # the docstring's recipe: D2 into the mass, D1 into the damping, sys in positive feedback,
    # gives the eigenvalues of CoupledSystem (its own assembly of the same equations)
    pyl = ref.pylon("flap")
    op = ref.operating_point()
    Phi = pyl.Phi
    Pi = Phi[[HUB_DOFS.index(d) for d in rom.inputs]]
    Po = Phi[[HUB_LOADS.index(o) for o in rom.outputs]]
    M = pyl.M - Po.T @ D2 @ Pi
    Dm = pyl.D(op.rotor_speed) - Po.T @ D1 @ Pi
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A_s = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ pyl.K, -Minv @ Dm]])
    B_s = np.vstack([np.zeros((n, len(rom.outputs))), Minv @ Po.T])
    C_s = np.hstack([Pi, np.zeros((len(rom.inputs), n))])
    struct = control.ss(A_s, B_s, C_s, 0)
    loop = control.feedback(struct, sys, sign=1)
    lam_ctrl = np.linalg.eigvals(loop.A)
    lam_cs = CoupledSystem(pyl, rom, op).eigenvalues
    # observed 9.1e-15 (two assemblies of the same equations); 1e-13
    assert _pole_errors(lam_ctrl, lam_cs).max() <= 1e-13


def test_to_control_of_a_model_with_input_derivative_terms():
    """The exact flap linearisation has B1, B2 != 0 (hub velocity and acceleration drive the
    blade states): its python-control form folds them into the proper part; python-control's
    own frequency response plus D1 s + D2 s^2 reproduces the modal evaluation of transfer()."""
    import control

    lin = _linear("flap")
    assert np.any(lin.B[1]) and np.any(lin.B[2])
    ctl = lin.to_control()
    assert isinstance(ctl.sys, control.StateSpace)
    assert ctl.inputs == lin.inputs and ctl.outputs == lin.outputs
    w = np.linspace(0.0, 560.0, 57)
    H, ref_H = ctl.transfer(w), lin.transfer(w)
    # two evaluation algorithms on a 54-state model: observed 9e-15 of the peak
    assert np.abs(H - ref_H).max() <= 1e-13 * np.abs(ref_H).max()


# ------------------------------------------------------------------------------------------
# coupling: ROM in the coupled eigenproblem vs the exact coupled system
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("blade", ["rigid", "flap"])
def test_coupled_whirl_eigenvalues_match_exact_coupled_system(blade):
    op = ref.operating_point()
    pyl = ref.pylon(blade)
    rom = _rom(blade)
    assert isinstance(rom.hub_state_space(), HubStateSpace)
    a = CoupledSystem(pyl, rom, op).structural_modes().eigenvalues
    e = CoupledSystem(pyl, _linear(blade), op).structural_modes().eigenvalues
    assert a.size == e.size == 2            # backward and forward whirl
    err = _pole_errors(a, e)
    # the flutter point's acceptance limit is 0.1 %; observed 5.2e-6 (rigid) and 3.9e-5 (flap)
    tol = {"rigid": 3e-5, "flap": 1e-4}[blade]
    assert err.max() <= tol, f"{blade}: coupled eigenvalue errors {err}"
    print(f"{blade}: whirl eigenvalue error {err.max():.2e}")


# ------------------------------------------------------------------------------------------
# known rational models: recovery, minimal realisation, windowed samples, unstable poles
# ------------------------------------------------------------------------------------------
def test_known_model_recovered_with_minimal_states():
    tm, (poles, residues, poly, states) = _known_tm()
    rom = fit_rom(tm, n_poles=poles.size)
    # exact data of the model's own form: poles and spectra to near round-off (observed
    # 2.3e-12 and 3.3e-15 of the largest value)
    assert _pole_errors(rom.poles, poles).max() <= 2e-11
    H_true = rational(1j * OMEGA_MID, poles, residues, poly)
    assert np.abs(rom.transfer(OMEGA_MID) - H_true).max() <= 3e-14 * np.abs(H_true).max()
    # minimal per pole: the states are the residue ranks of the construction (pairs twice)
    assert rom.n_states == states
    # observed 1.6e-13 of the largest D0 entry
    assert np.allclose(rom.D, np.array(poly), rtol=1e-12, atol=1e-12 * np.abs(poly[0]).max())
    # and "auto" finds that order by itself, with either entry weighting
    for weights in ("relative", "uniform"):
        auto = fit_rom(tm, tol=1e-8, entry_weights=weights)
        assert auto.n_poles == poles.size and auto.n_states == states
        assert auto.error.max() <= 1e-8


def test_windowed_samples_fit_the_model_itself():
    # samples at s = a + i omega (exponential window) determine H(i omega) as well
    tm, (poles, residues, poly, _) = _known_tm(abscissa=15.0)
    assert tm.abscissa == 15.0
    rom = fit_rom(tm, n_poles=poles.size)
    H_true = rational(1j * OMEGA, poles, residues, poly)
    # observed 1.5e-14 of the largest value; 1.5e-13
    assert np.abs(rom.transfer(OMEGA) - H_true).max() <= 1.5e-13 * np.abs(H_true).max()
    assert rom.error.abscissa == 15.0
    with pytest.raises(ValueError, match="abscissa"):
        fit_rom(tm, "roger")


def test_rom_of_windowed_pulse_spectra_matches_exact_spectra_on_the_axis():
    # exponentially windowed identification samples H(a + i omega); the ROM fitted there is
    # compared with the exact H(i omega) (a different contour and a different path)
    from whirlrom.identification.pulse import Pulse

    tm = identify(_model("rigid"), ref.operating_point(), excitation=Pulse(exponential_window=20.0))
    assert tm.abscissa == 20.0
    rom = fit_rom(tm)
    H_ex = _exact_in_plane("rigid", OMEGA_MID)
    scale = _scales(_exact_in_plane("rigid", OMEGA), HUB_LOADS, IN_PLANE)
    assert _rel_errors(rom.transfer(OMEGA_MID), H_ex, scale).max() <= TOL_ROM


def test_unstable_poles_are_kept_and_reported():
    tm, (poles, residues, poly, _) = _known_tm(unstable=True)
    with pytest.warns(StabilityWarning, match="unstable"):
        rom = fit_rom(tm, n_poles=poles.size)
    assert not rom.is_stable
    unstable = poles[poles.real > 0]
    assert _pole_errors(rom.poles, unstable).max() <= 1e-14  # observed 8.4e-16
    assert "UNSTABLE" in rom.fit_report()


# ------------------------------------------------------------------------------------------
# 7. ill-posed requests and poor fits
# ------------------------------------------------------------------------------------------
def test_ill_posed_requests_raise_clear_errors():
    tm, _ = _known_tm()
    with pytest.raises(TypeError, match="TransferMatrix"):
        fit_rom(tm.H)
    with pytest.raises(ValueError, match="method"):
        fit_rom(tm, "pade")
    with pytest.raises(ValueError, match="n_poles"):
        fit_rom(tm, n_poles=0)
    with pytest.raises(TypeError, match="n_poles"):
        fit_rom(tm, n_poles=2.5)
    with pytest.raises(ValueError, match="n_poles"):
        fit_rom(tm, n_poles="many")
    with pytest.raises(ValueError, match="tol"):
        fit_rom(tm, tol=0.0)
    with pytest.raises(ValueError, match="polynomial_order"):
        fit_rom(tm, polynomial_order=3)
    with pytest.raises(ValueError, match="entry_weights"):
        fit_rom(tm, entry_weights=np.ones((3, 3)))
    with pytest.raises(ValueError, match="entry_weights"):
        fit_rom(tm, entry_weights="log")
    with pytest.raises(ValueError, match="rank_tol"):
        fit_rom(tm, rank_tol=2.0)
    with pytest.raises(ValueError, match="lag_poles"):
        fit_rom(tm, "roger", lag_poles=[-1.0, 2.0])
    with pytest.raises(ValueError, match="lag_poles"):
        fit_rom(tm, "vf", lag_poles=[1.0, 2.0])
    with pytest.raises(ValueError, match="time_scale"):
        fit_rom(tm, "minimum-state", time_scale=-1.0)
    with pytest.raises(TypeError, match="fit_options"):
        fit_rom(tm, fit_options=[1, 2])
    # more poles than the samples determine
    few = TransferMatrix(OMEGA[:5], tm.H[:5], outputs=tm.outputs, inputs=tm.inputs)
    with pytest.raises(ValueError, match="n_poles"):
        fit_rom(few, n_poles=8)
    # NaN and empty grids cannot even form spectra (the container refuses them)
    bad = np.array(tm.H)
    bad[3, 1, 2] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        TransferMatrix(OMEGA, bad, outputs=tm.outputs, inputs=tm.inputs)
    with pytest.raises(ValueError, match="frequency"):
        TransferMatrix(np.zeros(0), np.zeros((0, 4, 4)), outputs=tm.outputs, inputs=tm.inputs)


def test_poor_fit_warns_with_the_achieved_error():
    tm, _ = _known_tm()
    with pytest.warns(FitWarning, match="exceeds tol") as rec:
        rom = fit_rom(tm, n_poles=2)
    # the error the warning quotes is the ROM's own, recomputed here from its spectra
    scale = np.abs(tm.H).max(axis=0)
    achieved = _rel_errors(rom.transfer(OMEGA), tm.H, scale).max()
    assert f"{achieved:.3g}" in str(rec[0].message)
    assert rom.error.max() == pytest.approx(achieved, rel=1e-14, abs=0)  # observed 0
    # Roger and minimum state with real lags: poor on whirl-shifted complex poles, and say so
    for method in ("roger", "minimum-state"):
        with pytest.warns(FitWarning, match=method):
            fit_rom(tm, method, n_poles=3)


def test_roger_and_minimum_state_roms_are_consistent_models():
    tm, _ = _known_tm()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        # a numeric rank_tol: the plain realisation (numerical rank, no refit)
        rog = fit_rom(tm, "roger", n_poles=3, rank_tol=1e-8)
        ms = fit_rom(tm, "minimum-state", n_poles=6, rank_tol=1e-8)
        rog_auto = fit_rom(tm, "roger", n_poles=3)
    # Roger: one state per lag and rank of its lag matrix (full, 4, here); minimum state: one
    # per lag (rank-one lag terms by construction)
    assert rog.n_states == 3 * 4 and ms.n_states == 6
    # rank reduction of a fit that missed tol never makes it worse
    assert rog_auto.n_states <= rog.n_states and rog_auto.error.max() <= rog.error.max()
    # default lag roots 1.7 omega_max (j/(n+1))^2 (tau = 1 s): the poles -beta_j
    beta = 1.7 * OMEGA[-1] * (np.arange(1, 4) / 4) ** 2
    assert np.allclose(np.sort(-rog.poles.real), beta, rtol=1e-14, atol=0)  # observed 0
    for rom in (rog, ms, rog_auto):
        # the realised state space reproduces the reported error on the grid
        scale = np.abs(tm.H).max(axis=0)
        # observed 4.2e-15; 5e-14
        assert _rel_errors(rom.transfer(OMEGA), tm.H, scale).max() == pytest.approx(
            rom.error.max(), rel=5e-14, abs=0)
        assert np.all(rom.poles.real < 0)


# ------------------------------------------------------------------------------------------
# files and report
# ------------------------------------------------------------------------------------------
def test_hdf5_round_trip_is_exact(tmp_path):
    rom = _rom("flap")
    path = tmp_path / "rom.h5"
    rom.save(path)
    back = PropellerROM.load(path)
    for name in ("A", "B", "C", "D", "poles", "residues", "pole_states"):
        a, b = getattr(rom, name), getattr(back, name)
        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), name
    assert back.inputs == rom.inputs and back.outputs == rom.outputs
    assert back.operating_point == rom.operating_point
    assert back.provenance == rom.provenance
    for name in ("relative", "absolute", "scale", "column_scaled", "omega"):
        assert getattr(back.error, name).tobytes() == getattr(rom.error, name).tobytes()
    assert np.array_equal(back.transfer(OMEGA_MID[:50]), rom.transfer(OMEGA_MID[:50]))
    assert back.fit_report() == rom.fit_report()
    with h5py.File(path, "r") as f:
        assert f.attrs["whirlrom_kind"] == "PropellerROM" and int(f.attrs["schema_version"]) == 1
        assert f["A"].attrs["units"] == "1/s"
        assert f["D"].attrs["units"][2, 1, 2] == "N s^2/rad"       # D2, Fy/theta


def test_bad_files_raise_file_errors(tmp_path):
    garbage = tmp_path / "garbage.h5"
    garbage.write_bytes(b"not an HDF5 file at all" * 10)
    with pytest.raises(CorruptFileError):
        PropellerROM.load(garbage)
    tm_file = tmp_path / "tm.h5"
    _identified("rigid").save(tm_file)
    with pytest.raises(FileKindError, match="TransferMatrix"):
        PropellerROM.load(tm_file)
    good = tmp_path / "rom.h5"
    _rom("rigid").save(good)
    truncated = tmp_path / "truncated.h5"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 3])
    with pytest.raises(WhirlromFileError):
        PropellerROM.load(truncated)
    with h5py.File(good, "a") as f:
        del f["C"]
    with pytest.raises(MissingDataError, match="C"):
        PropellerROM.load(good)
    with pytest.raises(FileNotFoundError):
        PropellerROM.load(tmp_path / "absent.h5")


def test_fit_report_and_accessors():
    rom = _rom("flap")
    text = rom.fit_report()
    assert f"{rom.n_states} states" in text and "vector fitting" in text
    assert "Fy" in text and "theta" in text and "zeta" in text
    ss = rom.to_statespace()
    assert ss.A.shape == (rom.n_states, rom.n_states) and ss.D[2].shape == (6, 4)
    assert ss is rom.state_space and np.all(ss.B[1:] == 0) and np.array_equal(ss.B[0], rom.B)
    assert ss.inputs == IN_PLANE
    # pole table: one row per pair / real pole, states add up
    table = rom.pole_table()
    assert int(table.n_states.sum()) == rom.n_states
    assert np.all(table.poles.imag >= 0)
    spectra = rom.spectra()
    assert isinstance(spectra, TransferMatrix) and np.array_equal(spectra.omega, OMEGA)
    assert np.array_equal(spectra.H, rom.transfer(OMEGA))
    prov = rom.provenance
    assert prov["method"] == "vf" and prov["source"]["method"] == "pulse"
    assert prov["source"]["provenance"] == _identified("flap").provenance
    assert prov["whirlrom_version"] == whirlrom.__version__
    # the flap blades' inertia appears as D2: -M_b on the in-plane forces (d'Alembert)
    blade_mass = ref.propeller("flap").blades_mass
    assert rom.D2[1, 0] == pytest.approx(-blade_mass, rel=5e-5, abs=0)  # observed 9.2e-6
    with pytest.raises(AttributeError):
        rom.A = rom.A                                           # frozen
    with pytest.raises(ValueError):
        rom.A[0, 0] = 1.0                                       # read-only arrays
