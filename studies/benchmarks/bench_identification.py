"""Transfer-matrix identification costs and accuracy: pulse vs harmonic vs exact.

For the rigid and the flap reference propellers (Wagner aerodynamics, nominal point):

- pulse identification of the full in-plane block (y and theta perturbed, z and psi mirrored)
  on the reference grid (1101 samples, 0..90 Hz), median of ``n_runs`` runs;
- the same with a symmetric (+A/-A) pulse;
- harmonic identification: a subset of the grid (every 100th sample, 12 frequencies, both
  perturbed DOFs) is MEASURED and the cost of all 1101 frequencies EXTRAPOLATED linearly
  from the mean time per frequency (the lowest nonzero frequencies, whose whole periods are
  longest, are not in the subset, so the extrapolation underestimates the harmonic cost);
- the exact evaluation ``model.linearize(op).transfer(omega)`` (linearisation included).

Accuracy: the largest entry error over the band against the exact spectra (per entry over its
largest magnitude; entries that vanish by symmetry against their column's largest entry).

Targets (issue "Transfer-matrix identification"): pulse in-plane identification under 2 s for
the flap model; at least 50x faster than harmonic identification.

Run: PYTHONPATH=. python studies/benchmarks/bench_identification.py
"""

from __future__ import annotations

import statistics
import time
import warnings

import numpy as np

from whirlrom import reference as ref
from whirlrom.identification.harmonic import Harmonic
from whirlrom.identification.identify import identify
from whirlrom.identification.pulse import Pulse, entry_scales
from whirlrom.labels import HUB_DOFS
from whirlrom.model import PropellerModel

IN_PLANE = ("y", "z", "theta", "psi")


def timed(fn, n):
    times, out = [], None
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def max_error(H_id, H_ex, H_band, inputs):
    scale = entry_scales(H_band, inputs)
    return float((np.abs(H_id - H_ex).max(axis=0) / scale).max())


def main(n_runs: int = 5, n_harmonic_runs: int = 3) -> dict:
    op = ref.operating_point()
    omega = np.linspace(0.0, 2 * np.pi * ref.BAND_HZ, ref.N_FREQUENCIES)
    subset = np.arange(0, ref.N_FREQUENCIES, 100)
    cols = [HUB_DOFS.index(d) for d in IN_PLANE]
    rows = {}
    for blade in ("rigid", "flap"):
        model = PropellerModel(ref.propeller(blade), "wagner")
        t_exact, H_ex = timed(lambda model=model: model.linearize(op).transfer(omega)[:, :, cols], n_runs)
        t_pulse, tm = timed(lambda model=model: identify(model, op), n_runs)
        t_sym, tm_s = timed(lambda model=model: identify(model, op, Pulse(symmetric=True)), n_runs)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # settling notes are not the point here
            t_sub, tm_h = timed(lambda model=model: identify(model, op, Harmonic(omega=omega[subset])),
                                n_harmonic_runs)
        t_harm = t_sub / subset.size * omega.size
        rows[blade] = dict(
            states=model.n_states, exact=t_exact, pulse=t_pulse, sym=t_sym, harm_sub=t_sub,
            harm=t_harm,
            e_pulse=max_error(tm.H, H_ex, H_ex, IN_PLANE),
            e_sym=max_error(tm_s.H, H_ex, H_ex, IN_PLANE),
            e_harm=max_error(tm_h.H, H_ex[subset], H_ex, IN_PLANE),
            record=max(tm.provenance["diagnostics"]["record_length_s"].values()),
            n_sim=tm.provenance["diagnostics"]["n_simulations"],
        )

    print(f"in-plane block (6 x 4), {omega.size} frequencies 0..{ref.BAND_HZ:g} Hz; "
          f"median of {n_runs} runs (harmonic subset: {n_harmonic_runs})")
    print(f"{'blade':6s} {'states':>6s} {'exact':>9s} {'pulse':>8s} {'pulse+-A':>9s} "
          f"{'harm(12)':>9s} {'harm(1101)*':>12s} {'harm/pulse':>10s} {'pulse/exact':>11s}")
    for blade, r in rows.items():
        print(f"{blade:6s} {r['states']:6d} {r['exact'] * 1e3:7.1f}ms {r['pulse']:7.3f}s {r['sym']:8.3f}s "
              f"{r['harm_sub']:8.2f}s {r['harm']:11.1f}s {r['harm'] / r['pulse']:9.0f}x "
              f"{r['pulse'] / r['exact']:10.0f}x")
    print("* harmonic cost of all 1101 frequencies EXTRAPOLATED from the measured 12-frequency subset "
          "(every 100th sample incl. 0 Hz); the omitted lowest frequencies are the slowest, so the "
          "true cost is higher")
    print()
    print("accuracy: max entry error vs the exact spectra over the band")
    print(f"{'blade':6s} {'pulse':>9s} {'pulse+-A':>9s} {'harmonic(12)':>13s} {'record':>8s} {'runs':>5s}")
    for blade, r in rows.items():
        print(f"{blade:6s} {r['e_pulse']:9.2e} {r['e_sym']:9.2e} {r['e_harm']:13.2e} "
              f"{r['record']:7.3f}s {r['n_sim']:5d}")
    f = rows["flap"]
    print()
    print(f"targets: flap pulse in-plane < 2 s: {f['pulse']:.3f} s "
          f"({'met' if f['pulse'] < 2 else 'MISSED'}); pulse >= 50x faster than harmonic: "
          f"{f['harm'] / f['pulse']:.0f}x flap, {rows['rigid']['harm'] / rows['rigid']['pulse']:.0f}x rigid "
          f"({'met' if min(r['harm'] / r['pulse'] for r in rows.values()) >= 50 else 'MISSED'}); "
          f"accuracy <= 1e-3: {max(r['e_pulse'] for r in rows.values()):.1e}")
    return rows


if __name__ == "__main__":
    from whirlrom import limit_blas_threads

    limit_blas_threads(1)  # the whole run single-threaded, as importing whirlrom used to do
    main()
