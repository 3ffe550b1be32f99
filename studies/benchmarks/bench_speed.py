"""The speed targets, each ratio measured in this run (medians of interleaved runs).

1. Pulse identification of the flap in-plane block (1101 samples, 0..90 Hz) against the exact
   ``H`` of the same model (``linearize(op).transfer(omega)``): target <= 25x, accuracy
   <= 1e-5 against the exact spectra. Warm (compiled code loaded) and the first call of a
   fresh process (the code still compiling: the virtual machine runs meanwhile). The same
   ratio of the code before this work (``--before PATH``: a checkout of it, run in a
   subprocess, also interleaved there).
2. Flap-blade flutter sweep, ROM route (parametric model + one confirming identification)
   against the exact route, both from fresh contexts of one process: target <= 5x, flutter
   point within 1e-3 of exact. Also the interpolation error estimate against the truth (the
   exact linearisation) at the located flutter point.
3. ``whirlrom demo`` in a fresh process (wall time, including the compilation; median of
   ``--runs`` runs, interleaved with the code before when given): target <= 25 s on 2 cores.
4. A sweep on a Dask ``LocalCluster`` with 2 worker processes against the serial sweep:
   equal results, the speed-up reported.

The machine is shared: every ratio is a median over interleaved repetitions, and the load
average is printed beside the numbers.

Run: PYTHONPATH=. python studies/benchmarks/bench_speed.py [--runs 3] [--before /work/main]
     [--skip-demo] [--skip-dask]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import numpy as np

import whirlrom
from whirlrom import reference as ref
from whirlrom.labels import entry_scales
from whirlrom.studies.context import SweepContext
from whirlrom.studies.sweep import flutter_sweep

IN_PLANE = ("y", "z", "theta", "psi")
COLS = [1, 2, 4, 5]


def _load() -> str:
    try:
        return ", ".join(f"{x:.1f}" for x in os.getloadavg())
    except OSError:
        return "n/a"


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


_PULSE_SCRIPT = textwrap.dedent("""
    import json, statistics, sys, time, warnings
    import numpy as np
    import whirlrom
    from whirlrom import reference as ref
    from whirlrom.identification import identify
    from whirlrom.model import PropellerModel
    warnings.simplefilter("ignore")
    whirlrom.limit_blas_threads(1)
    n = int(sys.argv[1])
    op = ref.operating_point()
    omega = np.linspace(0.0, 2 * np.pi * ref.BAND_HZ, ref.N_FREQUENCIES)
    model = PropellerModel(ref.propeller("flap"), "wagner")
    t0 = time.perf_counter(); identify(model, op); first = time.perf_counter() - t0
    code = getattr(model, "compiled_code", None)
    if code is not None:
        code().wait()
    model.linearize(op).transfer(omega)
    te, tp = [], []
    for _ in range(n):
        t0 = time.perf_counter(); H = model.linearize(op).transfer(omega); te.append(time.perf_counter() - t0)
        t0 = time.perf_counter(); tm = identify(model, op); tp.append(time.perf_counter() - t0)
    from whirlrom.labels import entry_scales
    Hx = H[:, :, [1, 2, 4, 5]]
    err = float((np.abs(tm.H - Hx).max(axis=0) / entry_scales(Hx, ("y", "z", "theta", "psi"))).max())
    print(json.dumps({"exact": statistics.median(te), "pulse": statistics.median(tp), "first": first,
                      "error": err}))
""")


def pulse_target(n_runs: int, before: str | None) -> dict:
    out = {}
    for label, path in (("after", str(Path(__file__).resolve().parents[2])), ("before", before)):
        if path is None:
            continue
        env = {**os.environ, "PYTHONPATH": path}
        # run in the checkout (python -c puts the working directory first on sys.path)
        res = subprocess.run([sys.executable, "-c", _PULSE_SCRIPT, str(n_runs)], env=env, capture_output=True,
                             text=True, check=True, timeout=3600, cwd=path)
        out[label] = json.loads(res.stdout.strip().splitlines()[-1])
    return out


_SWEEP_BEFORE_SCRIPT = textwrap.dedent("""
    import json, time, warnings
    from whirlrom import reference as ref
    from whirlrom.studies.sweep import SweepContext, flutter_sweep
    warnings.simplefilter("ignore")
    case = ref.case("flap")
    flutter_sweep(case, "exact", context=SweepContext(case))
    # as in sweep_target: the compiled code loaded, so that both codes run on it
    SweepContext(case).model.compiled_code().wait()
    t0 = time.perf_counter()
    ex = flutter_sweep(case, "exact", context=SweepContext(case))
    te = time.perf_counter() - t0
    t0 = time.perf_counter()
    rs = flutter_sweep(case, "rom", context=SweepContext(case))
    tr = time.perf_counter() - t0
    print(json.dumps({"exact": te, "rom": tr, "flutter_exact": ex.onset.rotor_speed,
                      "flutter_rom": rs.onset.rotor_speed}))
""")


def sweep_before(path: str) -> dict:
    """The ROM and exact routes of the code before (one run each, in a subprocess)."""
    env = {**os.environ, "PYTHONPATH": path}
    res = subprocess.run([sys.executable, "-c", _SWEEP_BEFORE_SCRIPT], env=env, capture_output=True,
                         text=True, check=True, timeout=3600, cwd=path)
    out = json.loads(res.stdout.strip().splitlines()[-1])
    out["flutter_rel_error"] = (out["flutter_rom"] - out["flutter_exact"]) / out["flutter_exact"]
    return out


def sweep_target(n_runs: int) -> dict:
    case = ref.case("flap")
    flutter_sweep(case, "exact", context=SweepContext(case))  # builds the model and the compiled code
    SweepContext(case).model.compiled_code().wait()
    t_exact, t_rom, last = [], [], None
    for _ in range(n_runs):
        dt, ex = _timed(lambda: flutter_sweep(case, "exact", context=SweepContext(case)))
        t_exact.append(dt)
        ctx = SweepContext(case)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            dt, rs = _timed(lambda ctx=ctx: flutter_sweep(case, "rom", context=ctx))
        t_rom.append(dt)
        last = (ex, rs, ctx)
    ex, rs, ctx = last
    pe, pr = ex.onset, rs.onset
    om = pr.rotor_speed
    P = ctx.parametric_model
    exact_H = ctx.model.linearize(case.operating_point(om)).transfer(case.omega)[:, :, COLS]
    true_err = float((np.abs(P.transfer(case.omega, om) - exact_H).max(axis=0)
                      / entry_scales(exact_H, IN_PLANE)).max())
    return {
        "exact": statistics.median(t_exact), "rom": statistics.median(t_rom),
        "flutter_exact": pe.rotor_speed, "flutter_rom": pr.rotor_speed,
        "flutter_rel_error": (pr.rotor_speed - pe.rotor_speed) / pe.rotor_speed,
        "frequency_rel_error": (pr.frequency_hz - pe.frequency_hz) / pe.frequency_hz,
        "estimate_at_flutter": float(P.error_estimate(om)), "true_error_at_flutter": true_err,
        "estimate_before_confirmation": pr.model_error, "confirmation_shift": pr.confirmation_shift,
        "nodes": [float(x) for x in P.speeds], "timings": dict(ctx.timings),
    }


def demo_target(out_dir: str, path: str | None = None) -> dict:
    env = {**os.environ} if path is None else {**os.environ, "PYTHONPATH": path}
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "whirlrom.cli", "demo", "--out", out_dir], env=env, check=True,
                   capture_output=True, timeout=3600, cwd=path)
    wall = time.perf_counter() - t0
    summary = json.loads((Path(out_dir) / "summary.json").read_text())
    return {"wall": wall, "stages": summary.get("timings_s", {})}


def dask_target(n_runs: int) -> dict:
    from dask.distributed import Client, LocalCluster

    case = ref.case("flap")
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)
    try:
        ex = client.get_executor()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            flutter_sweep(case, "pk", context=SweepContext(case), executor=ex, find_flutter=False)  # warm-up
            SweepContext(case).model.compiled_code().wait()
            t_serial, t_dask, same = [], [], True
            speeds = np.asarray(case.rotor_speeds)
            for r in range(n_runs):
                # speeds moved by 1e-9 per repetition: the workers keep the spectra of the cases
                # they have seen, and a repetition must identify anew, as the serial run does
                case_r = case.replace(rotor_speeds=tuple(speeds * (1.0 + 1e-9 * (r + 1))))
                dt, a = _timed(lambda c=case_r: flutter_sweep(c, "pk", context=SweepContext(c)))
                t_serial.append(dt)
                dt, b = _timed(lambda c=case_r: flutter_sweep(c, "pk", context=SweepContext(c), executor=ex))
                t_dask.append(dt)
                points_equal = ([p.__dict__ for p in a.flutter_points]
                                == [p.__dict__ for p in b.flutter_points])
                same &= bool(np.array_equal(a.eigenvalues, b.eigenvalues, equal_nan=True) and points_equal)
    finally:
        client.close()
        cluster.close()
    return {"serial": statistics.median(t_serial), "dask": statistics.median(t_dask), "equal": same}


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--before", default=None, help="checkout of the code before (e.g. /work/main)")
    parser.add_argument("--skip-demo", action="store_true")
    parser.add_argument("--skip-dask", action="store_true")
    parser.add_argument("--demo-out", default="/tmp/whirlrom-bench-demo")
    args = parser.parse_args(argv)
    whirlrom.limit_blas_threads(1)
    rows = {"load_start": _load()}
    rows["pulse"] = pulse_target(args.runs, args.before)
    rows["sweep"] = sweep_target(args.runs)
    if args.before:
        rows["sweep_before"] = sweep_before(args.before)
    if not args.skip_demo:
        # interleaved runs (after, before, after, ...): the median of each and of the pair ratios
        runs, before_runs = [], []
        for _ in range(args.runs):
            runs.append(demo_target(args.demo_out))
            if args.before:
                before_runs.append(demo_target(args.demo_out + "-before", args.before))
        rows["demo"] = {"wall": statistics.median(r["wall"] for r in runs), "stages": runs[-1]["stages"],
                        "walls": [r["wall"] for r in runs]}
        if args.before:
            rows["demo_before"] = {
                "wall": statistics.median(r["wall"] for r in before_runs),
                "ratio": statistics.median(
                    a["wall"] / b["wall"] for a, b in zip(runs, before_runs, strict=True)
                ),
            }
    if not args.skip_dask:
        rows["dask"] = dask_target(args.runs)
    rows["load_end"] = _load()

    print(f"load average at start {rows['load_start']}, at end {rows['load_end']} (2 cores, shared)")
    for label, r in rows["pulse"].items():
        print(f"pulse identification, flap in-plane, 1101 samples ({label}): median {r['pulse']:.3f} s "
              f"vs exact H {r['exact'] * 1e3:.1f} ms = {r['pulse'] / r['exact']:.1f}x (target <= 25x); "
              f"error vs exact {r['error']:.2e} (target <= 1e-5); first call of a fresh process "
              f"{r['first']:.2f} s")
    s = rows["sweep"]
    print(f"flap flutter sweep: ROM route {s['rom']:.2f} s vs exact route {s['exact']:.2f} s = "
          f"{s['rom'] / s['exact']:.1f}x (target <= 5x); flutter point {s['flutter_rom']:.6f} vs "
          f"{s['flutter_exact']:.6f} rad/s: {s['flutter_rel_error']:.2e} (target 1e-3), frequency "
          f"{s['frequency_rel_error']:.2e}; nodes {len(s['nodes'])} at "
          + ", ".join(f"{x:.1f}" for x in s["nodes"]) + " rad/s")
    print(f"  interpolation at the located flutter point: estimate {s['estimate_at_flutter']:.2e} vs "
          f"true error {s['true_error_at_flutter']:.2e} (exact linearisation); before the confirming node "
          f"{s['estimate_before_confirmation']:.2e}; confirmation shift {s['confirmation_shift']:.2e}")
    print("  ROM route's work (s): " + ", ".join(f"{k} {v:.2f}" for k, v in s["timings"].items()))
    if "sweep_before" in rows:
        b = rows["sweep_before"]
        print(f"  before: ROM route {b['rom']:.2f} s vs exact route {b['exact']:.2f} s = "
              f"{b['rom'] / b['exact']:.1f}x; flutter point {b['flutter_rel_error']:.2e} off the exact")
    if "demo" in rows:
        d = rows["demo"]
        print(f"whirlrom demo (fresh process, incl. compilation): median {d['wall']:.1f} s of "
              f"{len(d['walls'])} ({min(d['walls']):.1f}..{max(d['walls']):.1f}; target <= 25 s); stages "
              + json.dumps({k: round(v, 1) for k, v in d["stages"].items()}))
    if "demo_before" in rows:
        print(f"  before: median {rows['demo_before']['wall']:.1f} s; paired ratio now/before "
              f"{rows['demo_before']['ratio']:.3f}")
    if "dask" in rows:
        d = rows["dask"]
        print(f"flap pk sweep: serial {d['serial']:.2f} s, Dask LocalCluster 2 workers {d['dask']:.2f} s: "
              f"speed-up {d['serial'] / d['dask']:.2f}x; results equal: {d['equal']}")
    return rows


if __name__ == "__main__":
    main()
