"""Active whirl suppression of the rigid-blade Wagner reference case (``docs/active_suppression.md``).

The pipeline, one fixed controller for the whole reference sweep:

1. at every sweep speed, pulse-identify the in-plane hub columns and the cyclic-pitch columns
   (:func:`whirlrom.identify` with ``dofs="in-plane+pitch"``), fit a ROM that keeps them
   (:func:`whirlrom.fit_rom`) and couple it with the pylon:
   ``CoupledSystem(pylon, rom, op).to_control()`` (inputs ``Q_theta, Q_psi, pitch_1c,
   pitch_1s``; outputs ``theta, psi, ...``);
2. design LQG controllers on the ROM-coupled plant at the design speed (top of the sweep, where
   the open loop is the most unstable) for a range of measurement-noise intensities and keep
   the one with the best worst-case whirl-band damping over all ROM plants from
   ``required_from`` x nominal upwards, stable at every speed and within the gain limit
   (:func:`whirlrom.suppression.tune_lqg`);
3. verify the closed loop on the exact linearisation at every sweep point (no ROM involved),
   and in the nonlinear coupled simulation (free decay from a pylon pitch of
   ``decay_amplitude_deg``), against the linear closed loop's prediction.
"""

from __future__ import annotations

import json
import logging
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .. import reference as ref
from ..coupling import CoupledSystem
from ..coupling.nonlinear import CoupledPropellerModel
from ..identification import identify
from ..io.files import write_text
from ..model import PropellerModel
from ..rational import fit_rom
from ..solvers.modal_id import matrix_pencil
from ..suppression import close_loop, peak_gain, save_controller, tune_lqg

__all__ = ["SuppressionSettings", "run_active_suppression", "main"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SuppressionSettings:
    """Settings of :func:`run_active_suppression` (defaults: the reference study).

    Parameters
    ----------
    n_speeds : int
        Points of the reference sweep, 0.25 to 1.2 x the nominal rotor speed.
    measurement_noise : tuple of float
        Measurement-noise intensities tried by the tuning (rad^2 s), the one design knob.
    control_weight : float
        LQR weight of the pitch, 1/rad^2 (relative to the pylon energy weight).
    process_noise : float
        Intensity of the generalised-force disturbance, (N m)^2 s.
    rolloff_hz : float or None
        Corner of the controller's first-order roll-off, Hz.
    gain_limit : float
        Largest allowed peak gain ``|K(i omega)|`` (largest singular value), rad/rad.
    gain_band_hz : float
        Band of the gain limit, Hz.
    min_damping : float
        Damping-ratio floor of the closed-loop modes in the whirl band.
    damping_band_hz : float
        Upper end of the whirl band, Hz.
    required_from : float
        The floor applies from this multiple of the nominal rotor speed upwards.
    decay_speed_factors : tuple of float
        Rotor speeds (multiples of the nominal) of the nonlinear free decays.
    decay_amplitude_deg : float
        Initial pylon pitch of the free decays, deg.
    decay_duration : float
        Length of the free-decay simulations, s (also simulated without control, for the
        figure).
    decay_samples : int
        Output samples of each free decay.
    fit_tol : float
        ``tol`` of :func:`whirlrom.fit_rom`.
    """

    n_speeds: int = 12
    measurement_noise: tuple = tuple(float(x) for x in np.logspace(-10.0, -6.0, 9))
    control_weight: float = 1e-2
    process_noise: float = 1.0
    rolloff_hz: float | None = 25.0
    gain_limit: float = 2.0
    gain_band_hz: float = 20.0
    min_damping: float = 0.02
    damping_band_hz: float = 10.0
    required_from: float = 0.5
    decay_speed_factors: tuple = (1.0, 1.2)
    decay_amplitude_deg: float = 1.0
    decay_duration: float = 2.0
    decay_samples: int = 2001
    fit_tol: float = 1e-5


@dataclass
class _Point:
    rotor_speed: float
    op: object
    rom: object = None
    plant: object = None
    exact: object = None
    timings: dict = field(default_factory=dict)


def _state_weight(structure, n_states: int) -> np.ndarray:
    """LQR weight on the pylon's energy ``q^T K q + q'^T M q'`` (no weight on aerodynamic states)."""
    n = np.asarray(structure.M).shape[0]
    Q = np.zeros((n_states, n_states))
    Q[:n, :n] = np.asarray(structure.K, float)
    Q[n:2 * n, n:2 * n] = np.asarray(structure.M, float)
    return Q


def _open_loop_damping(cs: CoupledSystem, band_hz: float) -> float:
    lam = cs.eigenvalues
    keep = (lam.imag >= 0) & (np.abs(lam.imag) < 2 * math.pi * band_hz)
    lam = lam[keep]
    return float(np.min(-lam.real / np.abs(lam)))


def _linear_free_decay(cl, n_dofs: int, q0: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Closed-loop linear response ``(q(t), u(t))`` from ``q(0) = q0`` (all other states 0)."""
    lam, V = np.linalg.eig(np.asarray(cl.A))
    x0 = np.zeros(cl.A.shape[0])
    x0[:n_dofs] = q0
    c = np.linalg.solve(V, x0)
    X = (V[None, :, :] * np.exp(np.outer(t, lam))[:, None, :]) @ c
    return np.real(X)


def _free_decay(model, structure, controller, op, s: SuppressionSettings, exact_plant) -> dict:
    """Nonlinear closed-loop free decay against the linear closed loop on the exact linearisation."""
    q0 = np.array([math.radians(s.decay_amplitude_deg), 0.0])
    t = np.linspace(0.0, s.decay_duration, s.decay_samples)
    t0 = time.perf_counter()
    coupled = CoupledPropellerModel(structure, model, controller)
    sim = coupled.simulate(op, t, q0=q0, rtol=1e-9, atol=1e-10)
    wall = time.perf_counter() - t0
    open_loop = CoupledPropellerModel(structure, model).simulate(op, t, q0=q0, rtol=1e-9, atol=1e-10)
    cl = close_loop(exact_plant, controller)
    X = _linear_free_decay(cl, 2, q0, t)
    n_plant = exact_plant.nstates
    q_lin = X[:, :2]
    xc = X[:, n_plant:]
    u_lin = xc @ np.asarray(controller.C).T
    dev = float(np.max(np.abs(sim.q - q_lin)) / np.max(np.abs(q_lin)))
    dev_u = float(np.max(np.abs(sim.controls - u_lin)) / np.max(np.abs(u_lin)))
    # decay rate and frequency of the free decay: matrix pencil on theta, psi from 0.25 s on
    # (after the fast aerodynamic transients), against the least-damped closed-loop whirl mode
    dt = float(t[1] - t[0])
    band = cl.band(s.damping_band_hz)
    osc = band[np.abs(band.imag) > 1.0]
    # the record ends where the slowest predicted whirl mode has decayed to 1e-7 (beyond that
    # the samples hold integration noise only)
    t_end = 0.25 + math.log(1e7) / max(-float(np.max(osc.real)), 1e-9)
    sel = (t >= 0.25) & (t <= t_end)
    # the oscillatory modes of the band plus room for four real (aerodynamic-lag) poles
    mp = matrix_pencil(sim.q[sel], dt, order=2 * osc.size + 4)
    lam_id = np.asarray(mp.poles)
    amp = np.abs(np.asarray(mp.amplitudes)).max(axis=0)
    # the slowest identified oscillation that carries more than 1 % of the largest amplitude
    live = (lam_id.imag > 1.0) & (amp > 1e-2 * amp.max())
    dominant = lam_id[live][int(np.argmax(lam_id[live].real))]
    predicted = osc[int(np.argmin(np.abs(osc - dominant)))]
    late = t >= 0.05  # after the controller's first response to the initial offset
    return {
        "rotor_speed": float(op.rotor_speed),
        "initial_pitch_deg": s.decay_amplitude_deg,
        "max_cyclic_pitch_deg": float(np.degrees(np.max(np.abs(sim.controls)))),
        "max_cyclic_pitch_deg_linear": float(np.degrees(np.max(np.abs(u_lin)))),
        "max_cyclic_pitch_deg_after_50ms": float(np.degrees(np.max(np.abs(sim.controls[late])))),
        "open_loop_amplitude_ratio_at_end": float(np.max(np.abs(open_loop.q[-50:])) / q0[0]),
        "identified_eigenvalue": [float(dominant.real), float(dominant.imag)],
        "predicted_eigenvalue": [float(predicted.real), float(predicted.imag)],
        "decay_rate": float(-dominant.real),
        "predicted_decay_rate": float(-predicted.real),
        "decay_rate_error": float(abs(dominant.real - predicted.real) / abs(predicted.real)),
        "deviation_from_linear": dev,
        "pitch_deviation_from_linear": dev_u,
        "final_amplitude_ratio": float(np.max(np.abs(sim.q[-50:])) / q0[0]),
        "wall_time_s": wall,
        "_t": t, "_q": sim.q, "_u": sim.controls, "_q_lin": q_lin, "_u_lin": u_lin,
        "_q_open": open_loop.q,
    }


def run_active_suppression(out, settings: SuppressionSettings | None = None, *,
                           progress: bool = False) -> dict:
    """Design, verify and document one fixed controller for the reference sweep (module notes).

    Parameters
    ----------
    out : str or os.PathLike
        Output folder: ``controller.json``, ``summary.json`` and the figures
        ``closed_loop_damping.png``, ``controller_gain.png``, ``free_decay.png``.
    settings : SuppressionSettings, optional
        Defaults: the reference study.
    progress : bool
        Print one line per stage.

    Returns
    -------
    dict
        The summary written to ``summary.json`` plus ``"controller"`` (the HubStateSpace).
    """
    s = SuppressionSettings() if settings is None else settings
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    say = print if progress else log.info
    case = ref.case("rigid", n_speeds=s.n_speeds)
    model = PropellerModel(case.propeller, case.aero)
    structure = case.structure
    nominal = ref.ROTOR_SPEED
    points = []
    t_all = time.perf_counter()
    for om in case.rotor_speeds:
        op = case.operating_point(om)
        pt = _Point(rotor_speed=om, op=op)
        t0 = time.perf_counter()
        tm = identify(model, op, dofs="in-plane+pitch", omega=case.omega)
        pt.timings["identify"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        pt.rom = fit_rom(tm, tol=s.fit_tol)
        pt.timings["fit"] = time.perf_counter() - t0
        pt.plant = CoupledSystem(structure, pt.rom, op).to_control()
        lin = model.linearize(op, cyclic_pitch=True)
        pt.exact = CoupledSystem(structure, lin, op)
        points.append(pt)
        say(f"{om:8.2f} rad/s: ROM {pt.rom.n_states} states, fit error {pt.rom.error.max():.2e}, "
            f"identify {pt.timings['identify']:.1f} s, fit {pt.timings['fit']:.1f} s")
    speeds = np.array([p.rotor_speed for p in points])
    design_index = int(np.argmax(speeds))
    design_plant = points[design_index].plant
    required = speeds >= s.required_from * nominal * (1 - 1e-12)
    candidates = [{"control_weight": s.control_weight, "process_noise": s.process_noise,
                   "measurement_noise": float(vn)} for vn in s.measurement_noise]
    t0 = time.perf_counter()
    tuning = tune_lqg(design_plant, [p.plant for p in points], _state_weight(structure, design_plant.nstates),
                      candidates=candidates, required=required, min_damping=s.min_damping,
                      damping_band_hz=s.damping_band_hz, gain_limit=s.gain_limit,
                      gain_band_hz=s.gain_band_hz, rolloff_hz=s.rolloff_hz)
    t_design = time.perf_counter() - t0
    if tuning.controller is None:
        raise RuntimeError("no LQG candidate met the requirements on the ROM plants; tuning table: "
                           f"peak {tuning.peak_gain.tolist()}, worst damping "
                           f"{np.min(np.where(required, tuning.min_damping, np.inf), axis=1).tolist()}")
    K = tuning.controller
    say(f"design: {K.n_states}-state controller, candidate {tuning.candidates[tuning.choice]}, "
        f"{t_design:.1f} s")
    save_controller(out / "controller.json", K)
    peak, f_peak = peak_gain(K, s.gain_band_hz)

    table = []
    for p in points:
        cl_exact = close_loop(p.exact, K)
        cl_rom = close_loop(p.plant, K)
        table.append({
            "rotor_speed": p.rotor_speed,
            "speed_factor": p.rotor_speed / nominal,
            "open_loop_min_damping": _open_loop_damping(p.exact, s.damping_band_hz),
            "closed_loop_min_damping_exact": cl_exact.min_damping_ratio(s.damping_band_hz),
            "closed_loop_min_damping_rom": cl_rom.min_damping_ratio(s.damping_band_hz),
            "closed_loop_spectral_abscissa_exact": cl_exact.spectral_abscissa,
            "stable_exact": cl_exact.is_stable,
            "required": bool(p.rotor_speed >= s.required_from * nominal * (1 - 1e-12)),
            "rom_states": int(p.rom.n_states),
            "rom_fit_error": float(p.rom.error.max()),
        })
    decays = []
    for f in s.decay_speed_factors:
        om = f * nominal
        op = case.operating_point(om)
        exact = CoupledSystem(structure, model.linearize(op, cyclic_pitch=True), op).to_control()
        d = _free_decay(model, structure, K, op, s, exact)
        decays.append(d)
        say(f"free decay at {f:g} x nominal: decay rate {d['decay_rate']:.4f} 1/s (linear "
            f"{d['predicted_decay_rate']:.4f}), max cyclic pitch {d['max_cyclic_pitch_deg']:.3f} deg "
            f"({d['max_cyclic_pitch_deg_after_50ms']:.3f} deg after 50 ms)")
    req_rows = [r for r in table if r["required"]]
    summary = {
        "case": case.name,
        "settings": asdict(s),
        "controller": {"n_states": K.n_states, "inputs": list(K.inputs), "outputs": list(K.outputs),
                       "candidate": tuning.candidates[tuning.choice], "peak_gain": peak,
                       "peak_gain_frequency_hz": f_peak, "stable": bool(K.is_stable)},
        "tuning": [{"measurement_noise": c["measurement_noise"], "peak_gain": float(tuning.peak_gain[i]),
                    "worst_required_damping": float(np.min(tuning.min_damping[i][required]))
                    if required.any() else None,
                    "stable_everywhere": bool(np.all(tuning.spectral_abscissa[i] < 0)),
                    "feasible": bool(tuning.feasible[i])} for i, c in enumerate(tuning.candidates)],
        "sweep": table,
        "checks": {
            "stable_at_every_speed_exact": all(r["stable_exact"] for r in table),
            "min_required_damping_exact": min(r["closed_loop_min_damping_exact"] for r in req_rows),
            "peak_gain_within_limit": bool(peak <= s.gain_limit),
        },
        "free_decay": [{k: v for k, v in d.items() if not k.startswith("_")} for d in decays],
        "wall_time_s": time.perf_counter() - t_all,
    }
    write_text(out / "summary.json", json.dumps(summary, indent=1))
    _figures(out, table, K, decays, s)
    summary["controller_model"] = K
    return summary


def _figures(out: Path, table, K, decays, s: SuppressionSettings) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    f = np.array([r["speed_factor"] for r in table])
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.plot(f, [r["open_loop_min_damping"] for r in table], "o-", color="0.4", label="open loop (exact)")
    ax.plot(f, [r["closed_loop_min_damping_exact"] for r in table], "s-", color="C0",
            label="closed loop, exact linearisation")
    ax.plot(f, [r["closed_loop_min_damping_rom"] for r in table], "x--", color="C1",
            label="closed loop, ROM (design plant)")
    ax.axhline(s.min_damping, color="C3", lw=1, ls=":", label=f"requirement {s.min_damping:g}")
    ax.axvline(s.required_from, color="C3", lw=0.8, ls=":")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("rotor speed / nominal (constant advance ratio)")
    ax.set_ylabel(f"least damping ratio below {s.damping_band_hz:g} Hz")
    ax.set_title("Whirl suppression by cyclic pitch: one fixed LQG controller")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "closed_loop_damping.png", dpi=130)
    plt.close(fig)

    fh = np.linspace(0.0, 5 * s.gain_band_hz, 1001)
    G = K.transfer(2 * math.pi * fh)
    sv = np.linalg.svd(G, compute_uv=False)
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.plot(fh, sv[:, 0], color="k", lw=1.6, label="largest singular value")
    for i, o in enumerate(K.outputs):
        for j, inp in enumerate(K.inputs):
            # the near-axisymmetric design gives |K_11| ~ |K_22|, |K_12| ~ |K_21|: dashes show both
            ax.plot(fh, np.abs(G[:, i, j]), lw=2.2 if i == 0 else 0.9, ls="-" if i == 0 else "--",
                    label=f"|{o} / {inp}|")
    ax.axhline(s.gain_limit, color="C3", ls=":",
               label=f"limit {s.gain_limit:g} rad/rad (0-{s.gain_band_hz:g} Hz)")
    ax.axvspan(0, s.gain_band_hz, color="C3", alpha=0.06)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("|K(i omega)| (rad/rad)")
    ax.set_title("Controller gain, pylon angles to cyclic pitch")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "controller_gain.png", dpi=130)
    plt.close(fig)

    fig, axes = plt.subplots(2, len(decays), figsize=(6 * len(decays), 6), squeeze=False, sharex=True)
    for k, d in enumerate(decays):
        t = d["_t"]
        a0, a1 = axes[0, k], axes[1, k]
        a0.plot(t, np.degrees(d["_q_open"][:, 0]), color="0.7", lw=0.8, label="theta without control")
        for j, name in enumerate(("theta", "psi")):
            a0.plot(t, np.degrees(d["_q"][:, j]), color=f"C{j}", label=f"{name} nonlinear")
            a0.plot(t, np.degrees(d["_q_lin"][:, j]), color="k", ls=":", lw=0.9,
                    label="linear (exact lin.)" if j == 0 else None)
        for j, name in enumerate(K.outputs):
            a1.plot(t, np.degrees(d["_u"][:, j]), color=f"C{j + 2}", label=f"{name} nonlinear")
            a1.plot(t, np.degrees(d["_u_lin"][:, j]), color="k", ls=":", lw=0.9,
                    label="linear" if j == 0 else None)
        a0.set_title(f"free decay at {d['rotor_speed'] / ref.ROTOR_SPEED:g} x nominal: decay rate "
                     f"{d['decay_rate']:.3f} 1/s (linear {d['predicted_decay_rate']:.3f})", fontsize=9)
        a0.set_ylabel("pylon angle (deg)")
        lim = 1.6 * s.decay_amplitude_deg
        a0.set_ylim(-lim, lim)
        a1.set_ylabel("cyclic pitch (deg)")
        a1.set_xlabel("time (s)")
        for a in (a0, a1):
            a.grid(alpha=0.3)
            a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "free_decay.png", dpi=130)
    plt.close(fig)


def main(argv=None) -> dict:
    """Command-line body of ``studies/active_suppression.py`` (``--out DIR``, ``--n-speeds N``,
    ``--decay-duration T``, ``--measurement-noise a,b,...``).

    Parameters
    ----------
    argv : sequence of str, optional
        Command-line arguments (default ``sys.argv[1:]``).

    Returns
    -------
    dict
        The summary of :func:`run_active_suppression`.
    """
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="study-output/active_suppression", help="output folder")
    parser.add_argument("--n-speeds", type=int, default=12, help="points of the reference sweep")
    parser.add_argument("--decay-duration", type=float, default=2.0, help="free-decay length, s")
    parser.add_argument("--measurement-noise", default=None,
                        help="comma-separated measurement-noise intensities the tuning tries "
                             "(default 1e-10 .. 1e-6, nine values)")
    args = parser.parse_args(argv)
    extra = {}
    if args.measurement_noise:
        extra["measurement_noise"] = tuple(float(x) for x in args.measurement_noise.split(",") if x.strip())
    s = SuppressionSettings(n_speeds=args.n_speeds, decay_duration=args.decay_duration, **extra)
    summary = run_active_suppression(args.out, s, progress=True)
    print(f"{'Omega/nominal':>13s} {'open loop':>10s} {'closed (exact)':>15s} {'closed (ROM)':>13s}")
    for r in summary["sweep"]:
        print(f"{r['speed_factor']:13.3f} {r['open_loop_min_damping']:10.4f} "
              f"{r['closed_loop_min_damping_exact']:15.4f} {r['closed_loop_min_damping_rom']:13.4f}")
    c = summary["controller"]
    print(f"controller: {c['n_states']} states, peak gain {c['peak_gain']:.3f} rad/rad at "
          f"{c['peak_gain_frequency_hz']:.2f} Hz; files in {args.out}")
    return summary
