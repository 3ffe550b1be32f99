"""Propeller-model costs: build, trim, linearisation, exact H at 1101 frequencies, and a
2 s nonlinear simulation (median of 5 runs each).

Targets (issue "propeller model"): exact H at 1100 frequencies under 50 ms; simulate 2 s under
1 s for the flap model.

Run: python studies/benchmarks/bench_model.py
"""

from __future__ import annotations

import statistics
import time

import casadi as ca
import numpy as np

from whirlrom import reference as ref
from whirlrom.model import PropellerModel


def median_time(fn, n=5):
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _bench_blade(blade, op, omega, t_sim, pulse, amp, n_runs) -> dict:
    prop = ref.propeller(blade)
    build = median_time(lambda: PropellerModel(prop, "wagner"), n_runs)
    model = PropellerModel(prop, "wagner")
    trim = median_time(lambda: model.trim(op), n_runs)
    lin_t = median_time(lambda: model.linearize(op), n_runs)
    lin = model.linearize(op)
    H_t = median_time(lambda: lin.transfer(omega), n_runs)
    sim_t = median_time(lambda: model.simulate(op, pulse, t_sim, rtol=1e-8, atol=1e-8 * amp), n_runs)
    return dict(states=model.n_states, build=build, trim=trim, linearize=lin_t, H=H_t, simulate=sim_t)


def main(n_runs: int = 5) -> dict:
    op = ref.operating_point()
    omega = np.linspace(0.0, 2 * np.pi * ref.BAND_HZ, ref.N_FREQUENCIES)
    t_sim = np.arange(0.0, 2.0, 1.0 / 1000.0)
    amp = 1e-4

    def pulse(t):
        return [0, 0, 0, 0, amp * ca.exp(-(((t - 0.03) / 0.0054) ** 2) / 2), 0]

    rows = {blade: _bench_blade(blade, op, omega, t_sim, pulse, amp, n_runs) for blade in ("rigid", "flap")}
    head = ("blade", "states", "build", "trim", "linearize", "H(1101)", "sim 2 s")
    print("{:6s} {:>6s} {:>8s} {:>8s} {:>10s} {:>9s} {:>8s}".format(*head))
    for blade, r in rows.items():
        print(
            f"{blade:6s} {r['states']:6d} {r['build'] * 1e3:6.1f}ms {r['trim'] * 1e3:6.2f}ms "
            f"{r['linearize'] * 1e3:8.2f}ms {r['H'] * 1e3:7.2f}ms {r['simulate']:7.3f}s"
        )
    print(
        f"targets: H(1101) < 50 ms (flap {rows['flap']['H'] * 1e3:.1f} ms); "
        f"simulate 2 s < 1 s for flap ({rows['flap']['simulate']:.3f} s)"
    )
    return rows


if __name__ == "__main__":
    from whirlrom import limit_blas_threads

    limit_blas_threads(1)  # the whole run single-threaded, as importing whirlrom used to do
    main()
