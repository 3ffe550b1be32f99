"""Cost of stability maps against the limits measured in the same process.

1. A 100 x 100 ROM map of the rigid-blade reference case (pitch and yaw frequencies, spectra and
   ROM identified beforehand) against 10,000 LAPACK eigenvalue solves of its own coupled state
   matrices (the same size), as one stacked call and in the map's chunks, whichever is faster:
   the goal is a map within 1.5x of that limit (grid, candidate eigenvectors, mode names and
   the root finding of every boundary crossing included).
2. The exact map on the same grid (the exact linearised propeller, more states), against its
   own eigenvalue limit.
3. The Floquet boundary (crossings on the grid lines, bracketed by the exact map) against a
   full Floquet grid, extrapolated from the median cost of one Floquet analysis.

Medians of several runs are printed.

Run: python studies/benchmarks/bench_map.py [--runs 5] [--n 100] [--floquet-n 15] [--skip-floquet]
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import numpy as np


def interleaved_medians(fns: dict, n: int) -> tuple[dict, dict]:
    """Median time of each function over ``n`` rounds, the functions alternating within each
    round (on a shared machine every median then sees the same load)."""
    times: dict = {k: [] for k in fns}
    out: dict = {}
    for _ in range(n):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            out[k] = fn()
            times[k].append(time.perf_counter() - t0)
    return {k: statistics.median(v) for k, v in times.items()}, out


def median_time(fn, n: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def state_matrices(case, ctx, method: str, xs, ys) -> np.ndarray:
    """The map's coupled state matrices ``S[len(xs) len(ys), N, N]`` (the limit's input)."""
    from whirlrom.studies.maps.batched import coupled_blocks
    from whirlrom.studies.maps.points import MapEvaluator, MapSpec

    ev = MapEvaluator(MapSpec(case, method, "pitch_frequency_hz", "yaw_frequency_hz",
                              nominal_rotor_speed=case.nominal_rotor_speed), ctx)
    op = case.nominal_operating_point()
    ev.prime_grid(xs, ys)
    mats = [ev.matrices({"pitch_frequency_hz": x, "yaw_frequency_hz": y}) for y in ys for x in xs]
    M, D0, G1, K, Phi = (np.stack([getattr(m, a) for m in mats]) for a in ("M", "D0", "G1", "K", "Phi"))
    return coupled_blocks(ev.aero(op), M, D0 + op.rotor_speed * G1, K, Phi).state_matrices()


def bench_batched(method: str, n: int, runs: int) -> dict:
    import whirlrom
    from whirlrom import reference as ref

    case = ref.case("rigid")
    ctx = whirlrom.SweepContext(case)
    f = np.linspace(2.0, 10.0, n)
    om = case.nominal_rotor_speed
    t0 = time.perf_counter()
    if method == "rom":
        ctx.rom(om)  # spectra and ROM at hand: not part of the map's cost
    else:
        ctx.model.linearize(case.nominal_operating_point())  # builds the CasADi functions
    setup = time.perf_counter() - t0
    from whirlrom.studies.maps.points import _CHUNK

    S = state_matrices(case, ctx, method, f, f)
    med, res = interleaved_medians({
        "stacked": lambda: np.linalg.eigvals(S),
        "chunked": lambda: [np.linalg.eigvals(S[k : k + _CHUNK]) for k in range(0, len(S), _CHUNK)],
        "map": lambda: whirlrom.stability_map(case, pitch_frequency_hz=f, yaw_frequency_hz=f, method=method,
                                              context=ctx),
    }, runs)
    m = res["map"]
    limit = min(med["stacked"], med["chunked"])
    return {"method": method, "n": n, "states": S.shape[1], "setup": setup, **med, "limit": limit,
            "ratio": med["map"] / limit, "timings": dict(m.timings), "evaluations": dict(m.evaluations),
            "crossings": len(m.crossings)}


def bench_floquet(n: int, runs: int) -> dict:
    import whirlrom
    from whirlrom import reference as ref
    from whirlrom.solvers.floquet import floquet_analysis
    from whirlrom.studies.maps.parameters import structure_at
    from whirlrom.studies.maps.points import _coupled_model

    case = ref.case("rigid")
    ctx = whirlrom.SweepContext(case)
    f = np.linspace(2.0, 10.0, n)
    op = case.nominal_operating_point()
    exact = whirlrom.stability_map(case, pitch_frequency_hz=f, yaw_frequency_hz=f, method="exact",
                                   context=ctx)

    def one_point():
        st = structure_at(case, {"pitch_frequency_hz": 5.0, "yaw_frequency_hz": 6.0})
        return floquet_analysis(_coupled_model(st, ctx.model), op)

    t_point, _ = median_time(one_point, runs)
    t_map, m = median_time(
        lambda: whirlrom.stability_map(case, pitch_frequency_hz=f, yaw_frequency_hz=f, method="floquet",
                                       bracket=exact, context=ctx), 1)
    full = t_point * n * n
    return {"n": n, "point": t_point, "boundary": t_map, "bracket map": exact.timings["total"],
            "evaluations": dict(m.evaluations), "crossings": len(m.crossings),
            "full grid (extrapolated)": full,
            "ratio": full / (t_map + exact.timings["total"])}


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=5, help="runs per median")
    parser.add_argument("--n", type=int, default=100, help="grid points per axis of the ROM and exact maps")
    parser.add_argument("--floquet-n", type=int, default=15, help="grid points per axis of the Floquet map")
    parser.add_argument("--skip-floquet", action="store_true")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    out = {}
    for method in ("rom", "exact"):
        r = bench_batched(method, args.n, args.runs)
        out[method] = r
        print(f"\n{method} map {r['n']} x {r['n']} ({r['states']} states per point), "
              f"median of {args.runs} runs")
        print(f"  eigenvalue limit: {r['limit']:.3f} s ({r['n'] ** 2} LAPACK solves; "
              f"stacked {r['stacked']:.3f} s, chunked {r['chunked']:.3f} s)")
        print(f"  map:              {r['map']:.3f} s  = {r['ratio']:.2f} x the limit (goal <= 1.5)")
        print("    stages (last run): " + ", ".join(f"{k} {v:.3f} s" for k, v in r["timings"].items()))
        print(f"    point evaluations: {r['evaluations']}, boundary crossings: {r['crossings']}")
        print(f"  one-off model setup (not in the map): {r['setup']:.2f} s")
    if not args.skip_floquet:
        r = bench_floquet(args.floquet_n, args.runs)
        out["floquet"] = r
        print(f"\nFloquet boundary on a {r['n']} x {r['n']} grid")
        print(f"  one Floquet analysis (median of {args.runs}): {r['point']:.3f} s")
        print(f"  boundary: {r['boundary']:.1f} s for {r['crossings']} crossings "
              f"({r['evaluations']['crossings']} Floquet analyses) + exact bracket map "
              f"{r['bracket map']:.2f} s")
        print(f"  full Floquet grid, extrapolated: {r['full grid (extrapolated)']:.1f} s = "
              f"{r['ratio']:.1f} x the boundary")
        per_crossing = r["evaluations"]["crossings"] / max(r["crossings"], 1)
        n_cross = out["exact"]["crossings"]  # the boundary's crossings on the exact map's grid
        boundary_n = n_cross * per_crossing * r["point"]
        full_n = r["point"] * args.n**2
        print(f"  on the {args.n} x {args.n} grid: full Floquet grid ~{full_n / 3600:.1f} h, "
              f"Floquet boundary ~{boundary_n / 60:.1f} min ({n_cross} crossings x "
              f"{per_crossing:.1f} analyses), {full_n / boundary_n:.0f} x less")
    return out


if __name__ == "__main__":
    from whirlrom import limit_blas_threads

    limit_blas_threads(1)  # the limit and the maps with the same BLAS threads (maps confine themselves)
    main()
