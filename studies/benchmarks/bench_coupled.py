"""Cost of one coupled solution per method at one rotor speed, and of the whole demo by stage.

Per point (reference case near its flutter speed, spectra identified once beforehand):
ROM-augmented eigenproblem vs pk vs g vs cFRF fit vs Floquet vs exact linearisation vs
Houbolt-Reed, medians of several runs, with ratios to the ROM eigenproblem measured in the same
process. The shared costs (pulse identification, ROM fit) are listed separately.

Run: python studies/benchmarks/bench_coupled.py [--runs 5] [--skip-demo]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
import warnings


def median_time(fn, n: int) -> float:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench_point(blade: str, rotor_speed: float, n_runs: int) -> dict:
    from whirlrom import CoupledSystem, fit_rom, houbolt_reed, identify
    from whirlrom import reference as ref
    from whirlrom.coupling.nonlinear import CoupledPropellerModel
    from whirlrom.model import PropellerModel
    from whirlrom.solvers import g_method, pk_solve
    from whirlrom.solvers.cfrf import cfrf_modes
    from whirlrom.solvers.floquet import floquet_analysis

    case = ref.case(blade)
    op = case.operating_point(rotor_speed)
    model = PropellerModel(case.propeller, case.aero)
    coupled = CoupledPropellerModel(case.structure, model)
    _ = coupled.symbolic  # build once (not part of a point's cost)
    t = {}
    t["pulse identification (shared)"] = median_time(
        lambda: identify(model, op, omega=case.omega), max(1, n_runs // 2)
    )
    tm = identify(model, op, omega=case.omega)
    t["ROM fit (shared)"] = median_time(lambda: fit_rom(tm, tol=1e-5), n_runs)
    rom = fit_rom(tm, tol=1e-5)
    t["rom eigenproblem"] = median_time(
        lambda: CoupledSystem(case.structure, rom, op).eigenvalues, 5 * n_runs
    )
    t["pk point"] = median_time(lambda: pk_solve(case.structure, tm, op), n_runs)
    t["g point"] = median_time(lambda: g_method(case.structure, tm, op), n_runs)
    t["cfrf fit"] = median_time(lambda: cfrf_modes(case.structure, tm, op), n_runs)
    t["floquet point"] = median_time(lambda: floquet_analysis(coupled, op), n_runs)
    t["exact linearisation"] = median_time(
        lambda: CoupledSystem(case.structure, model.linearize(op), op).eigenvalues, n_runs
    )
    t["houbolt_reed"] = median_time(
        lambda: CoupledSystem(case.rigid_structure, houbolt_reed(case.propeller, op), op).eigenvalues,
        5 * n_runs,
    )
    return {"states": rom.n_states, **t}


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--skip-demo", action="store_true", help="only the per-point costs")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    out = {}
    for blade, om in (("rigid", 94.0), ("flap", 117.4)):
        r = bench_point(blade, om, args.runs)
        out[blade] = r
        base = r["rom eigenproblem"]
        print(f"\n{blade} blades at {om} rad/s (ROM: {r['states']} states); median of {args.runs}+ runs")
        for k, val in r.items():
            if k == "states":
                continue
            print(f"  {k:32s} {val * 1e3:10.2f} ms   {val / base:8.1f} x rom eigenproblem")
    if not args.skip_demo:
        from whirlrom.studies.demo import run_demo

        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            res = run_demo(d, progress=False)
            total = time.perf_counter() - t0
        print(f"\nwhole demo: {total:.1f} s (target < 120 s on 2 cores)")
        for k, v in res.summary["timings_s"].items():
            print(f"  {k:20s} {v:7.1f} s")
        for blade, tim in res.summary.get("sweep_timings_s", {}).items():
            print(f"  sweep {blade} by method: " + ", ".join(f"{m} {v:.1f} s" for m, v in tim.items()))
        out["demo"] = res.summary["timings_s"]
    return out


if __name__ == "__main__":
    from whirlrom import limit_blas_threads

    limit_blas_threads(1)  # the whole run single-threaded, as importing whirlrom used to do
    main()
