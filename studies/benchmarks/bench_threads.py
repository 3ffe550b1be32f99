"""Cost of whirlrom's BLAS confinement and what it buys (medians of several runs).

1. Per-call overhead: ``threadpoolctl.threadpool_limits`` (a fresh library scan per call)
   against whirlrom's ``blas_confined`` (cached controller) at the outermost entry, nested, and
   when the pools are already limited.
2. A small-matrix workload, ``fit_rom`` on the exact flap spectra (1101 frequencies), run with
   the machine's default BLAS pools without the entry point's confinement (the function
   unwrapped; the vector fit inside keeps its own, so this is a lower bound of the effect),
   with it, and with the whole process limited to one thread; ratios against the unconfined
   run measured in the same process.

Measured on the 2-core development machine (2 BLAS threads by default): threadpool_limits
3.1 ms per call, blas_confined 38 us outermost, 0.7 us nested, 15 us when already limited;
fit_rom 7.3 s unconfined, 0.89 s confined (ratio 0.12), 0.94 s with the process limited.

Run: python studies/benchmarks/bench_threads.py
"""

from __future__ import annotations

import statistics
import time

import numpy as np
from threadpoolctl import threadpool_info, threadpool_limits

import whirlrom
from whirlrom import reference as ref
from whirlrom._threads import blas_confined
from whirlrom.labels import HUB_DOFS
from whirlrom.model import PropellerModel
from whirlrom.rational import fit_rom
from whirlrom.transfer_matrix import TransferMatrix


def median_time(fn, n: int) -> float:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _overheads(n: int) -> dict:
    def tpl():
        with threadpool_limits(limits=1, user_api="blas"):
            pass

    def confined():
        with blas_confined:
            pass

    out = {"threadpool_limits": median_time(tpl, max(n // 10, 5)), "outermost": median_time(confined, n)}
    with blas_confined:
        out["nested"] = median_time(confined, n)
    with threadpool_limits(limits=1, user_api="blas"):
        out["already limited"] = median_time(confined, n)
    return out


def main(n_calls: int = 2000, n_runs: int = 5) -> dict:
    pools = sorted({i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"})
    print(f"BLAS pools at start: {pools} threads")
    over = _overheads(n_calls)
    for name, t in over.items():
        print(f"  {name:18s} {t * 1e6:8.2f} us per enter + exit")

    model = PropellerModel(ref.propeller("flap"), "wagner")
    op = ref.operating_point()
    omega = np.linspace(0.0, 2 * np.pi * ref.BAND_HZ, ref.N_FREQUENCIES)
    in_plane = ("y", "z", "theta", "psi")
    H = model.linearize(op).transfer(omega)[:, :, [HUB_DOFS.index(d) for d in in_plane]]
    tm = TransferMatrix(omega, H, inputs=in_plane, operating_point=op)
    unconfined = fit_rom.__wrapped__
    t_free = median_time(lambda: unconfined(tm), n_runs)
    t_conf = median_time(lambda: fit_rom(tm), n_runs)
    with whirlrom.limit_blas_threads(1):
        t_one = median_time(lambda: unconfined(tm), n_runs)
    print(f"fit_rom on exact flap spectra ({tm.H.shape[0]} frequencies, {tm.H.shape[1]}x{tm.H.shape[2]}):")
    print(f"  default pools, unconfined   {t_free:7.3f} s   ratio 1.00")
    print(f"  entry point confined        {t_conf:7.3f} s   ratio {t_conf / t_free:.2f}")
    print(f"  process limited to 1 thread {t_one:7.3f} s   ratio {t_one / t_free:.2f}")
    return {"overhead": over, "fit_rom": {"unconfined": t_free, "confined": t_conf, "one_thread": t_one}}


if __name__ == "__main__":
    main()
