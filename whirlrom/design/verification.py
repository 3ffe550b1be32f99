"""Independent verification of a design by a dense sweep of the exact linearisation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validation as v
from ..coupling.coupled_system import CoupledSystem

__all__ = ["Verification", "verify_design"]


@dataclass(frozen=True, eq=False)
class Verification:
    """Independent check of a design by a dense exact-linearisation sweep.

    Parameters
    ----------
    sweep : FlutterSweep
        ``flutter_sweep(case.replace(structure=...), method="exact", rotor_speeds=...)``.
    max_speed : float
        Upper end of the constrained speed range, rad/s.
    min_margin : float
        Least scaled margin ``(-Re lambda - zeta_req |lambda|) / rate`` of every eigenvalue
        of the exact coupled system over the sweep speeds up to ``max_speed`` (negative:
        violated; reads like a damping-ratio shortfall for modes near the structural frequency).
    onset_speed : float or None
        The exact sweep's lowest flutter onset (rad/s), None if none in the swept range.
    passed : bool
        ``min_margin >= -damping_tol`` and no onset below ``max_speed (1 - speed_rtol)``.
    damping_tol : float
        Tolerance of the least margin (the ROM's accuracy).
    speed_rtol : float
        Relative tolerance on the onset speed.
    """

    sweep: object
    max_speed: float
    min_margin: float
    onset_speed: float | None
    passed: bool
    damping_tol: float
    speed_rtol: float

    def to_dict(self) -> dict:
        """Plain summary (JSON-serialisable)."""
        return {
            "method": "exact",
            "n_speeds": int(self.sweep.rotor_speeds.size),
            "speed_range_rad_s": [float(self.sweep.rotor_speeds[0]), float(self.sweep.rotor_speeds[-1])],
            "max_speed_rad_s": self.max_speed,
            "min_damping_margin": self.min_margin,
            "onset_speed_rad_s": self.onset_speed,
            "passed": self.passed,
            "damping_tol": self.damping_tol,
            "speed_rtol": self.speed_rtol,
        }


def verify_design(
    case,
    structure,
    *,
    min_speed: float,
    max_speed: float,
    min_damping_ratio: float = 0.0,
    damping_floor: float | None = None,
    floor_max_speed: float | None = None,
    n_speeds: int = 61,
    extend: float = 1.3,
    rate: float | None = None,
    margin_tol: float = 1e-4,
    speed_rtol: float = 1e-3,
    progress: bool = False,
) -> Verification:
    """Check a design with a dense sweep of the exact linearisation (independent of the ROM).

    Two checks on the same speed grid: :func:`whirlrom.flutter_sweep` with ``method="exact"``
    (tracked oscillatory modes and located flutter points), and the whole spectrum of the exact
    coupled system at every speed (which also sees an aperiodic divergence: a real eigenvalue).

    Parameters
    ----------
    case : WhirlCase
        The case.
    structure : Pylon2DOF or ModalStructure
        The design to check (``case.replace(structure=structure)`` is swept).
    min_speed, max_speed : float
        Constrained speed range, rad/s.
    min_damping_ratio : float
        Required damping ratio over the range.
    damping_floor : float, optional
        Required damping ratio up to ``floor_max_speed``.
    floor_max_speed : float, optional
        Upper end of the floor, rad/s.
    n_speeds : int
        Speeds of the sweep in ``[min_speed, extend * max_speed]`` (the extension locates the
        flutter point above the range).
    extend : float
        Sweep end relative to ``max_speed`` (>= 1).
    rate : float, optional
        Scale of the margins, 1/s (default: the median in-vacuo natural frequency of the
        structure); ``(-Re lambda - zeta_req |lambda|) / rate`` reads like a damping ratio for
        modes near that frequency and stays meaningful for eigenvalues near zero, where the
        damping ratio itself is ill-defined.
    margin_tol : float
        Tolerance of the least margin (the ROM's accuracy: the ROM-based optimum may sit this
        far inside the exact model's boundary).
    speed_rtol : float
        Relative tolerance of the onset speed against ``max_speed``.
    progress : bool
        Progress bar of the sweep (stderr).

    Returns
    -------
    Verification
    """
    from ..studies.sweep import SweepContext, flutter_sweep

    ext = v.real_scalar("extend", extend, low=1.0)
    speeds = np.linspace(min_speed, ext * max_speed, v.integer("n_speeds", n_speeds, low=3))
    speeds = np.unique(np.append(speeds, max_speed))
    checked = case.replace(structure=structure)
    ctx = SweepContext(checked)
    sweep = flutter_sweep(checked, method="exact", rotor_speeds=speeds, context=ctx, progress=progress)
    if rate is None:
        rate = _rate_of(structure)
    req = np.full(speeds.size, float(min_damping_ratio))
    if damping_floor is not None:
        req = np.where(speeds <= floor_max_speed * (1 + 1e-12), np.maximum(req, damping_floor), req)
    inside = np.flatnonzero(speeds <= max_speed * (1 + 1e-12))
    worst = np.inf
    for i in inside:
        op = checked.operating_point(speeds[i])
        lam = np.asarray(CoupledSystem(structure, ctx.model.linearize(op), op).eigenvalues)
        lam = lam[lam.imag >= 0]
        worst = min(worst, float(np.min(-lam.real - req[i] * np.abs(lam))) / rate)
    onset = sweep.onset.rotor_speed if sweep.onset is not None else None
    passed = worst >= -margin_tol and (onset is None or onset >= max_speed * (1 - speed_rtol))
    return Verification(
        sweep=sweep,
        max_speed=float(max_speed),
        min_margin=worst,
        onset_speed=onset,
        passed=bool(passed),
        damping_tol=float(margin_tol),
        speed_rtol=float(speed_rtol),
    )


def _rate_of(structure) -> float:
    """Median positive in-vacuo natural frequency of ``structure``, rad/s (1 if none)."""
    M = np.asarray(structure.M, float)
    K = np.asarray(structure.K, float)
    import scipy.linalg

    w = np.sqrt(np.clip(scipy.linalg.eigh(K, M, eigvals_only=True), 0.0, None))
    w = w[w > 0]
    return float(np.median(w)) if w.size else 1.0
