"""Benchmark: fit_rom on the reference hub spectra (vector fitting vs Roger vs minimum state).

Run::

    PYTHONPATH=. python studies/benchmarks/bench_rom.py [--repeat 5]

For the rigid and the flap reference propellers (Wagner aerodynamics, nominal operating
point) the in-plane spectra (inputs y, z, theta, psi; all six loads; 1101 samples 0..90 Hz)
are pulse-identified once (not timed). Then, timed as the median of ``--repeat`` runs in
this process (methods alternating, so that all see the same machine load):

* ``fit_rom(tm)``: vector fitting with automatic order (tol 1e-4) and rank reduction;
* the baseline ``vector_fit`` alone at the order ``fit_rom`` chose (ratio = the cost of the
  order search, the rank reduction and the realisation);
* ``fit_rom(tm, "roger", n_poles=L)`` and ``fit_rom(tm, "minimum-state", n_poles=L)`` with
  the default lag roots and ``L`` chosen so that their state counts are close to the VF ROM's
  (Roger: up to 4 states per lag, minimum state: one).

Reported per method: states, per-entry relative error on the fitted (pulse) samples and
against the exact linearised spectra on the grid and between grid points (max over entries of
``max_k |err_ij| / max_k |H_ij|``, vanishing-by-symmetry entries against their column), and for
the flap blades the relative error of the two cyclic flap poles.

BLAS runs single-threaded (whirlrom's import sets it; also set here before numpy loads).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402

import whirlrom  # noqa: E402, F401  (BLAS thread setting)
from whirlrom import reference as ref  # noqa: E402
from whirlrom.identification.identify import identify  # noqa: E402
from whirlrom.labels import HUB_DOFS  # noqa: E402
from whirlrom.model import PropellerModel  # noqa: E402
from whirlrom.rational import fit_rom, vector_fit  # noqa: E402
from whirlrom.rational.rom import error_scales  # noqa: E402

IN_PLANE = ("y", "z", "theta", "psi")


def median_times(fns, repeat):
    """Median wall time of each callable over ``repeat`` alternating rounds, and last results."""
    times = [[] for _ in fns]
    outs = [None] * len(fns)
    for _ in range(repeat):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                outs[i] = fn()
            times[i].append(time.perf_counter() - t0)
    return [float(np.median(t)) for t in times], outs


def exact_error(rom, lin, omega):
    cols = [HUB_DOFS.index(d) for d in IN_PLANE]
    H_ex = lin.transfer(omega)[:, :, cols]
    H_grid = lin.transfer(np.linspace(0, omega.max(), 1101))[:, :, cols]
    scale, _ = error_scales(H_grid, rom.outputs, rom.inputs)
    return float(np.max(np.abs(rom.transfer(omega) - H_ex).max(axis=0) / scale))


def flap_pole_errors(rom, lin):
    """Relative error of the ROM pole closest to each lightly damped exact pole that the
    in-plane spectra contain (modal residue of the exact model; this drops the collective flap
    pole, which does not reach the cyclic loads)."""
    hub = lin  # the linearised propeller is a HubStateSpace
    lam, V = np.linalg.eig(hub.A)
    W = np.linalg.inv(V)
    cols = [HUB_DOFS.index(d) for d in IN_PLANE]
    peak = np.abs(lin.transfer(np.linspace(0.0, 2 * np.pi * 90.0, 1101))[:, :, cols]).max()
    out = []
    for k in np.flatnonzero((np.abs(lam.real) / np.abs(lam) < 0.2) & (lam.imag > 0)):
        Bk = (hub.B[0] + lam[k] * hub.B[1] + lam[k] ** 2 * hub.B[2])[:, cols]
        R = np.outer(hub.C @ V[:, k], W[k] @ Bk)
        if np.abs(R).max() / abs(lam[k].real) > 1e-3 * peak:
            out.append((lam[k], float(np.min(np.abs(rom.poles - lam[k])) / abs(lam[k]))))
    return out


def run(blade, repeat):
    op = ref.operating_point()
    model = PropellerModel(ref.propeller(blade), "wagner")
    lin = model.linearize(op)
    t0 = time.perf_counter()
    tm = identify(model, op, dofs="in-plane")
    t_id = time.perf_counter() - t0
    omega = tm.omega
    mid = 0.5 * (omega[1:] + omega[:-1])
    print(f"\n== {blade} blades: {tm.n_freq} samples 0..{tm.f_hz[-1]:.0f} Hz, "
          f"{len(tm.outputs)}x{len(tm.inputs)} entries (identification {t_id:.2f} s, not timed); "
          f"exact model {lin.n_states} states")

    fit_rom(tm)  # warm-up (imports, caches), not timed
    (t_vf,), (rom,) = median_times([lambda: fit_rom(tm)], repeat)
    scale, _ = error_scales(tm.H, tm.outputs, tm.inputs)
    N = rom.n_poles
    (t_base,), (_,) = median_times(
        [lambda: vector_fit(tm.s, tm.H, N, 2, entry_weights=1.0 / scale)], repeat)
    L_roger = max(1, round(rom.n_states / 4))
    L_ms = rom.n_states
    (t_rog, t_ms), (rog, ms) = median_times(
        [lambda: fit_rom(tm, "roger", n_poles=L_roger),
         lambda: fit_rom(tm, "minimum-state", n_poles=L_ms)], repeat)

    print(f"  {'method':32s} {'median [s]':>10s} {'ratio':>6s} {'poles':>5s} {'states':>6s} "
          f"{'err data':>9s} {'err exact':>9s} {'exact mid':>9s}")
    rows = [("fit_rom vf (auto order)", t_vf, rom), (f"fit_rom roger ({L_roger} lags)", t_rog, rog),
            (f"fit_rom minimum-state ({L_ms} lags)", t_ms, ms)]
    print(f"  {'baseline vector_fit (' + str(N) + ' poles)':32s} {t_base:10.4f} {1.0:6.2f}")
    for name, t, r in rows:
        print(f"  {name:32s} {t:10.4f} {t / t_base:6.2f} {r.n_poles:5d} {r.n_states:6d} "
              f"{r.error.max():9.2e} {exact_error(r, lin, omega):9.2e} {exact_error(r, lin, mid):9.2e}")
    hist = ", ".join(f"{h[1]}: {h[2]:.1e}" for h in rom.provenance["result"]["order_history"])
    print(f"  vf order search (poles: error): {hist}")
    if blade == "flap":
        errs = flap_pole_errors(rom, lin)
        print("  cyclic flap poles, relative error of the closest ROM pole: "
              + ", ".join(f"{p.real:.3f}{p.imag:+.3f}j: {e:.1e}" for p, e in errs))
    return dict(blade=blade, t=t_vf, states=rom.n_states, poles=rom.n_poles, err=rom.error.max(),
                exact=exact_error(rom, lin, mid))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="timed runs per method (median)")
    args = parser.parse_args()
    print(f"BLAS threads: OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")
    rows = [run(b, args.repeat) for b in ("rigid", "flap")]
    print("\n== summary: fit_rom (vf, auto), median of", args.repeat)
    for r in rows:
        print(f"  {r['blade']:6s} {r['t']:.3f} s, {r['poles']} poles, {r['states']} states, "
              f"error {r['err']:.1e} on the data, {r['exact']:.1e} vs exact (between grid points)")


if __name__ == "__main__":
    main()
