"""LQG output feedback (python-control ``lqr`` and ``lqe``) and its tuning over several plants.

Design plant (``docs/active_suppression.md#design``): a labelled state space, e.g. the
structure coupled with a fitted ROM, ``CoupledSystem(structure, rom, op).to_control()``::

    x' = A x + B_u u + G w,    y = C_y x + D_yu u + v,

``u`` the actuated inputs (cyclic pitch), ``w`` the disturbance inputs (generalised forces
``Q_<dof>``, process noise of intensity ``W``), ``y`` the measured outputs (pylon angles,
measurement noise of intensity ``V``). The LQR gain ``K`` minimises
``int x^T Q x + u^T R u dt`` (``control.lqr``), the Kalman gain ``L`` comes from
``control.lqe(A, G, C_y, W, V)``, and the controller in the convention ``u = K(s) y`` is

    x_c' = (A - B_u K - L (C_y - D_yu K)) x_c + L y,    u = -K x_c.

Roll-off: an LQG controller keeps its gain up to the fastest plant poles (here the fitted
aerodynamic lags, kHz). With ``rolloff_hz`` a first-order low-pass ``F(s) = w_r / (s + w_r)``
on every actuated input is appended to the design plant, the LQG controller ``K_a`` is
designed for ``P F``, and the delivered controller is ``F K_a``: the closed loop with the
plant ``P`` is the one designed, and the controller's gain falls as ``1/s^2`` (instead of the
``1/s`` of a strictly proper LQG controller) beyond the plant's fast poles.

One fixed controller must serve a whole rotor-speed range, where the plant's cyclic-pitch
gain grows with the square of the rotor speed. :func:`tune_lqg` designs on one plant for a
set of candidate weight scalings and keeps the one with the best worst-case closed-loop
damping over a set of check plants, among those that are stable on every check plant and
within a peak-gain limit.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .. import _validation as v
from ..hub_model import HubStateSpace
from .closed_loop import _plant_matrices, close_loop
from .controller import CONTROLLER_INPUTS, CONTROLLER_OUTPUTS, controller_state_space, peak_gain

__all__ = ["lqg_controller", "tune_lqg", "LQGTuning"]

log = logging.getLogger(__name__)


def _square(name: str, value, size: int) -> np.ndarray:
    a = v.real_array(name, np.atleast_2d(value) if np.ndim(value) else value * np.eye(size))
    if a.shape == (size,):
        a = np.diag(a)
    if a.shape != (size, size):
        raise ValueError(f"{name} must be a scalar, a vector of {size} or a ({size}, {size}) matrix, got "
                         f"shape {a.shape}")
    if not np.allclose(a, a.T, rtol=1e-12, atol=0.0):
        raise ValueError(f"{name} must be symmetric")
    return 0.5 * (a + a.T)


def lqg_controller(
    plant,
    state_weight,
    control_weight,
    process_noise,
    measurement_noise,
    *,
    measured: Sequence[str] = CONTROLLER_INPUTS,
    actuated: Sequence[str] = CONTROLLER_OUTPUTS,
    disturbances: Sequence[str] | None = None,
    rolloff_hz: float | None = None,
) -> HubStateSpace:
    """LQG controller ``u = K(s) y`` for a labelled plant (module notes).

    Parameters
    ----------
    plant : control.StateSpace or CoupledSystem
        Design plant with named signals (a ``CoupledSystem`` is converted by ``to_control()``).
    state_weight : array_like, shape (n, n)
        ``Q`` of the LQR cost, symmetric positive semi-definite, in the plant's state units.
    control_weight : float or array_like, shape (n_u, n_u)
        ``R`` (scalar: ``R I``), positive definite, per rad^2 of pitch.
    process_noise : float or array_like, shape (n_w, n_w)
        Intensity ``W`` of the disturbance inputs (scalar: ``W I``).
    measurement_noise : float or array_like, shape (n_y, n_y)
        Intensity ``V`` of the measurement noise (scalar: ``V I``), positive definite.
    measured : sequence of str
        Plant outputs the controller reads (default ``theta, psi``).
    actuated : sequence of str
        Plant inputs the controller drives (default ``pitch_1c, pitch_1s``).
    disturbances : sequence of str, optional
        Plant inputs that carry the process noise; default every input that starts with
        ``Q_`` (the generalised forces of ``CoupledSystem.to_control()``).
    rolloff_hz : float, optional
        Corner frequency of the first-order roll-off filter on each actuated input, Hz (module
        notes); None: none.

    Returns
    -------
    HubStateSpace
        Proper controller, inputs ``measured``, outputs ``actuated``, states ``xhat.<state>``
        (with a roll-off also ``xhat.rolloff.<input>`` and ``rolloff.<input>``).

    Raises
    ------
    ValueError
        Unknown labels, wrong weight shapes, or weights for which the Riccati equations have
        no stabilising solution (python-control's error is passed on).
    """
    import control

    if hasattr(plant, "to_control") and not hasattr(plant, "input_labels"):
        plant = plant.to_control()
    A, B, C, D, ins, outs, states = _plant_matrices(plant)
    measured, actuated = tuple(measured), tuple(actuated)
    if disturbances is None:
        disturbances = tuple(lab for lab in ins if lab.startswith("Q_"))
    disturbances = tuple(disturbances)
    for name, labels, pool in (("measured", measured, outs), ("actuated", actuated, ins),
                               ("disturbances", disturbances, ins)):
        bad = [lab for lab in labels if lab not in pool]
        if bad or not labels:
            raise ValueError(f"{name}: labels {bad or labels} not available; valid are {pool}")
    iu = [ins.index(lab) for lab in actuated]
    iw = [ins.index(lab) for lab in disturbances]
    iy = [outs.index(lab) for lab in measured]
    n = A.shape[0]
    Q = _square("state_weight", state_weight, n)
    R = _square("control_weight", control_weight, len(iu))
    W = _square("process_noise", process_noise, len(iw))
    V = _square("measurement_noise", measurement_noise, len(iy))
    Bu, G, Cy, Dyu = B[:, iu], B[:, iw], C[iy], D[np.ix_(iy, iu)]
    nu, ny = len(iu), len(iy)
    names = tuple(f"xhat.{s}" for s in states)
    if rolloff_hz is not None:
        wr = 2.0 * math.pi * v.real_scalar("rolloff_hz", rolloff_hz, low=0.0, low_open=True)
        # plant with the filter in front of the actuated inputs: states (x, x_f)
        A = np.block([[A, Bu], [np.zeros((nu, n)), -wr * np.eye(nu)]])
        Bu = np.vstack([np.zeros((n, nu)), wr * np.eye(nu)])
        G = np.vstack([G, np.zeros((nu, G.shape[1]))])
        Cy = np.hstack([Cy, Dyu])
        Dyu = np.zeros((ny, nu))
        Q = np.block([[Q, np.zeros((n, nu))], [np.zeros((nu, n)), np.zeros((nu, nu))]])
        names += tuple(f"xhat.rolloff.{lab}" for lab in actuated)
    Klqr, _, _ = control.lqr(A, Bu, Q, R)
    L, _, _ = control.lqe(A, G, Cy, W, V)
    Klqr, L = np.asarray(Klqr), np.asarray(L)
    Ac = A - Bu @ Klqr - L @ (Cy - Dyu @ Klqr)
    Bc, Cc, Dc = L, -Klqr, np.zeros((nu, ny))
    if rolloff_hz is not None:
        # deliver F K_a: the filter states follow the LQG output
        na = Ac.shape[0]
        Ac = np.block([[Ac, np.zeros((na, nu))], [wr * Cc, -wr * np.eye(nu)]])
        Bc = np.vstack([Bc, wr * Dc])
        Cc = np.hstack([np.zeros((nu, na)), np.eye(nu)])
        names += tuple(f"rolloff.{lab}" for lab in actuated)
    return controller_state_space(Ac, Bc, Cc, Dc, inputs=measured, outputs=actuated, states=names)


@dataclass(frozen=True, eq=False)
class LQGTuning(v.FrozenPickle):
    """Result of :func:`tune_lqg`: the chosen controller and every candidate's measures.

    Parameters
    ----------
    controller : HubStateSpace or None
        The chosen controller (None if no candidate met the constraints).
    choice : int
        Index of the chosen candidate (-1 if none).
    candidates : tuple of dict
        The weight scalings tried, in order.
    peak_gain : ndarray, shape (n_cand,)
        Peak singular value of ``K(i omega)`` over the gain band of each candidate.
    spectral_abscissa : ndarray, shape (n_cand, n_plants)
        Largest closed-loop real part on each check plant, 1/s.
    min_damping : ndarray, shape (n_cand, n_plants)
        Smallest closed-loop damping ratio in the damping band on each check plant.
    feasible : ndarray of bool, shape (n_cand,)
        Stable on every check plant, within the gain limit and the damping floor where required.
    """

    controller: HubStateSpace | None
    choice: int
    candidates: tuple
    peak_gain: np.ndarray
    spectral_abscissa: np.ndarray
    min_damping: np.ndarray
    feasible: np.ndarray

    def __post_init__(self):
        for name in ("peak_gain", "spectral_abscissa", "min_damping"):
            object.__setattr__(self, name, v.frozen_array(getattr(self, name)))
        object.__setattr__(self, "feasible", v.frozen_array(self.feasible, bool))
        object.__setattr__(self, "candidates", tuple(dict(c) for c in self.candidates))


def tune_lqg(
    design_plant,
    check_plants: Sequence,
    state_weight,
    *,
    candidates: Sequence[Mapping[str, float]],
    required: Sequence[bool] | None = None,
    min_damping: float = 0.02,
    damping_band_hz: float = 10.0,
    gain_limit: float = 2.0,
    gain_band_hz: float = 20.0,
    **design_options,
) -> LQGTuning:
    """Pick LQG weights for one controller that must serve several plants.

    For every candidate ``{"control_weight": R, "process_noise": W, "measurement_noise": V}``
    (scalars) a controller is designed on ``design_plant`` (:func:`lqg_controller`) and closed
    with every check plant (:func:`~whirlrom.suppression.close_loop`). A candidate is feasible
    when the loop is stable on every check plant, its peak gain over ``0 .. gain_band_hz`` is at
    most ``gain_limit`` and, on the ``required`` plants, every mode below ``damping_band_hz``
    has a damping ratio of at least ``min_damping``. Of the feasible ones the candidate with
    the largest worst-case damping ratio on the required plants is chosen.

    Parameters
    ----------
    design_plant : control.StateSpace or CoupledSystem
        Plant the controllers are designed on.
    check_plants : sequence of control.StateSpace or CoupledSystem
        Plants every candidate is checked on (e.g. the ROM-coupled plants of a speed sweep).
    state_weight : array_like, shape (n, n)
        LQR state weight on the design plant's states.
    candidates : sequence of mapping
        Weight scalings with keys ``control_weight``, ``process_noise``, ``measurement_noise``.
    required : sequence of bool, optional
        Which check plants must meet the damping floor (default: all).
    min_damping : float
        Damping-ratio floor of the modes in the damping band.
    damping_band_hz : float
        Upper end of the band whose modes must meet the floor, Hz.
    gain_limit : float
        Largest allowed peak singular value of ``K(i omega)`` (rad/rad for angle to pitch).
    gain_band_hz : float
        Upper end of the band of the gain limit, Hz.
    **design_options
        Passed to :func:`lqg_controller` (``measured``, ``actuated``, ``disturbances``).

    Returns
    -------
    LQGTuning
    """
    import control

    if not candidates:
        raise ValueError("candidates must hold at least one weight scaling")
    checks = [p.to_control() if hasattr(p, "to_control") and not hasattr(p, "input_labels") else p
              for p in check_plants]
    if not checks:
        raise ValueError("check_plants must hold at least one plant")
    req = np.ones(len(checks), bool) if required is None else np.asarray(required, bool)
    if req.shape != (len(checks),):
        raise ValueError(f"required must have one flag per check plant ({len(checks)}), got {req.shape}")
    n_c = len(candidates)
    peaks = np.full(n_c, np.inf)
    absc = np.full((n_c, len(checks)), np.inf)
    damp = np.full((n_c, len(checks)), -np.inf)
    ok = np.zeros(n_c, bool)
    designed = [None] * n_c
    for i, cand in enumerate(candidates):
        try:
            K = lqg_controller(design_plant, state_weight, cand["control_weight"], cand["process_noise"],
                               cand["measurement_noise"], **design_options)
        except (ValueError, np.linalg.LinAlgError, control.ControlArgument) as exc:
            log.info("LQG candidate %s failed: %s", dict(cand), exc)
            continue
        designed[i] = K
        peaks[i] = peak_gain(K, gain_band_hz)[0]
        for j, P in enumerate(checks):
            cl = close_loop(P, K)
            absc[i, j] = cl.spectral_abscissa
            damp[i, j] = cl.min_damping_ratio(damping_band_hz)
        worst = float(np.min(damp[i, req])) if req.any() else math.inf
        ok[i] = bool(np.all(absc[i] < 0) and peaks[i] <= gain_limit and worst >= min_damping)
        log.info("LQG candidate %s: peak %.3g, worst damping %.4g, stable %s", dict(cand), peaks[i], worst,
                 bool(np.all(absc[i] < 0)))
    if ok.any():
        score = np.where(ok, np.min(np.where(req[None, :], damp, np.inf), axis=1), -np.inf)
        choice = int(np.argmax(score))
        K = designed[choice]
    else:
        choice, K = -1, None
    return LQGTuning(controller=K, choice=choice, candidates=tuple(candidates), peak_gain=peaks,
                     spectral_abscissa=absc, min_damping=damp, feasible=ok)
