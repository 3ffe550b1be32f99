"""Benchmark: whirlrom.rational.vector_fit against scikit-rf's VectorFitting on the same data.

Run::

    PYTHONPATH=. python studies/benchmarks/bench_fit.py [--repeat 5]

Cases
-----
1. The 18-pole scalar test function of Gustavsen & Semlyen (1999) / vectfit3 ex2 (2 real poles,
   8 complex pairs, D = 0.2, E = 2e-5), 200 linear samples 1 Hz..100 kHz.
2. A synthetic 4x4 "hub-like" matrix: 4 lightly damped pairs, 12 real (lag-like) poles in two
   clusters, D0 + D1 s; 1101 samples 0..90 Hz.
3. If the propeller model is available: the exact in-plane 4x4 block (y, z, theta, psi; loads
   Fy, Fz, My, Mz) of the reference flap propeller at the reference operating point, 1101
   samples 0..90 Hz. Skipped gracefully otherwise.

Only the fits are timed (for scikit-rf including the construction of its Network, its input
format); the models are evaluated afterwards. For every case both fits get the same data and
the same number of poles (scikit-rf also the true split into real and complex starting poles
where known); scikit-rf cannot fit an s^2 term, so it gets ``fit_proportional=True``
(D0 + D1 s). Reported: median wall time of ``--repeat`` runs (same process, the two methods
alternating so that both see the same machine load), the worst per-entry max-relative error
``max_k |err_ij| / max_k |F_ij|`` (``docs/verification.md#accuracy-measure``) and the relative
Frobenius error, both computed here from each model's own evaluation, and the speed ratio skrf / whirlrom.

BLAS runs single-threaded (set before numpy is imported) so that the medians on the shared
2-core machine measure the algorithms, not OpenBLAS thread contention; override with
OPENBLAS_NUM_THREADS.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import logging  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402

from whirlrom.rational import vector_fit  # noqa: E402


# --------------------------------------------------------------------------------------------
# data
# --------------------------------------------------------------------------------------------
def gustavsen_semlyen_18():
    """Scalar 18-pole function (poles/residues in Hz times 2 pi), see tests/test_vector_fit.py."""
    up = np.array([-100 + 5e3j, -120 + 15e3j, -3e3 + 35e3j, -200 + 45e3j, -1500 + 45e3j,
                   -500 + 70e3j, -1e3 + 73e3j, -2e3 + 90e3j])
    ur = np.array([-5 + 7e3j, -20 + 18e3j, 6e3 + 45e3j, 40 + 60e3j, 90 + 10e3j, 5e4 + 80e3j,
                   1e3 + 45e3j, -5e3 + 92e3j])
    poles = 2 * np.pi * np.concatenate([[-4500, -41000], np.ravel(np.column_stack([up, up.conj()]))])
    res = 2 * np.pi * np.concatenate([[-3000, -83000], np.ravel(np.column_stack([ur, ur.conj()]))])
    f_hz = np.linspace(1.0, 1e5, 200)
    s = 2j * np.pi * f_hz
    F = (res[None, :] / (s[:, None] - poles[None, :])).sum(axis=1) + 0.2 + 2e-5 * s
    return dict(name="Gustavsen-Semlyen 18 poles (1x1)", f_hz=f_hz, F=F[:, None, None],
                n_poles=18, n_real=2, n_cmplx=8, poly=1)


def synthetic_hub(seed: int = 1):
    rng = np.random.default_rng(seed)
    fz = np.array([7.0, 30.0, 53.0, 75.0])
    zeta = np.array([0.05, 0.02, 0.08, 0.03])
    wn = 2 * np.pi * fz
    up = -zeta * wn + 1j * wn * np.sqrt(1 - zeta**2)
    real = -np.concatenate([np.linspace(45, 70, 6), np.linspace(300, 450, 6)])  # Wagner-like lags
    p = m = 4
    Rc = (rng.standard_normal((4, p, m)) + 1j * rng.standard_normal((4, p, m))) * 50 * wn[:, None, None]
    Rr = rng.standard_normal((12, p, m)) * 20 * np.abs(real)[:, None, None]
    D0 = 100 * rng.standard_normal((p, m))
    D1 = 0.5 * rng.standard_normal((p, m))
    f_hz = np.linspace(0.0, 90.0, 1101)
    s = 2j * np.pi * f_hz
    F = np.einsum("kn,nij->kij", 1 / (s[:, None] - real[None, :]), Rr.astype(complex))
    F += np.einsum("kn,nij->kij", 1 / (s[:, None] - up[None, :]), Rc)
    F += np.einsum("kn,nij->kij", 1 / (s[:, None] - up.conj()[None, :]), Rc.conj())
    F += D0 + s[:, None, None] * D1
    return dict(name="synthetic hub-like 4x4 (20 poles, D0 + D1 s)", f_hz=f_hz, F=F, n_poles=20,
                n_real=12, n_cmplx=4, poly=1)


def reference_propeller():
    """Exact in-plane spectra of the reference flap propeller, or None if not available yet."""
    try:
        import whirlrom
        from whirlrom import reference

        Model = getattr(whirlrom, "PropellerModel", None)
        if Model is None:
            from whirlrom.model import PropellerModel as Model  # not exported at top level yet
        lin = Model(reference.propeller("flap")).linearize(reference.operating_point())
        f_hz = np.linspace(0.0, 90.0, 1101)
        H = np.asarray(lin.transfer(2 * np.pi * f_hz))
        idx = [1, 2, 4, 5]  # y, z, theta, psi -> Fy, Fz, My, Mz
        return H[:, idx][:, :, idx], f_hz
    except Exception as exc:  # the propeller model is another engineer's work in progress
        print(f"[reference propeller skipped: {type(exc).__name__}: {exc}]")
        return None


# --------------------------------------------------------------------------------------------
# the two fitters
# --------------------------------------------------------------------------------------------
def fit_whirlrom(case, poly=None):
    """Timed part: the fit (with entry weights 1/max|F_ij| so every entry counts relatively)."""
    F = case["F"]
    s = 2j * np.pi * case["f_hz"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return vector_fit(s, F, case["n_poles"], case["poly"] if poly is None else poly,
                          entry_weights=1.0 / np.abs(F).max(axis=0))


def eval_whirlrom(case, res):
    return res.evaluate(2j * np.pi * case["f_hz"])


def fit_skrf(case):
    """Timed part: building the Network (skrf's input format) and the fit."""
    import skrf
    from skrf.vectorFitting import VectorFitting

    nw = skrf.Network(frequency=skrf.Frequency.from_f(case["f_hz"], unit="hz"), s=case["F"])
    vf = VectorFitting(nw)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        vf.vector_fit(n_poles_real=case["n_real"], n_poles_cmplx=case["n_cmplx"],
                      init_pole_spacing="lin", fit_constant=True, fit_proportional=True)
    return vf


def eval_skrf(case, vf):
    F = case["F"]
    Fhat = np.empty_like(F)
    for i in range(F.shape[1]):
        for j in range(F.shape[2]):
            Fhat[:, i, j] = vf.get_model_response(i, j, case["f_hz"])
    return Fhat


def errors(F, Fhat):
    emax = np.max(np.abs(Fhat - F), axis=0) / np.max(np.abs(F), axis=0)
    return float(emax.max()), float(np.linalg.norm(Fhat - F) / np.linalg.norm(F))


def median_times(fns, repeat):
    """Median wall time of each callable over ``repeat`` alternating rounds, and last results."""
    times = [[] for _ in fns]
    outs = [None] * len(fns)
    for _ in range(repeat):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            outs[i] = fn()
            times[i].append(time.perf_counter() - t0)
    return [float(np.median(t)) for t in times], outs


def run_case(case, repeat, extra_poly=None):
    print(f"\n== {case['name']}: {case['F'].shape[0]} samples, {case['n_poles']} poles")
    fit_whirlrom(case)  # warm-up (imports, BLAS initialisation), not timed
    fit_skrf(case)
    (t_ours, t_skrf), (res, vf) = median_times([lambda: fit_whirlrom(case),
                                                lambda: fit_skrf(case)], repeat)
    Fo, Fs = eval_whirlrom(case, res), eval_skrf(case, vf)
    eo, fo = errors(case["F"], Fo)
    es, fs = errors(case["F"], Fs)
    label = f"D0..D{case['poly']}"
    print(f"  {'method':34s} {'median [s]':>11s} {'max-rel err':>12s} {'frob-rel err':>13s}")
    print(f"  {'whirlrom vector_fit (' + label + ')':34s} {t_ours:11.4f} {eo:12.3e} {fo:13.3e}"
          f"   ({res.n_iter} it, {res.stop_reason}, {res.n_poles} poles kept)")
    print(f"  {'scikit-rf VectorFitting (D0 + D1 s)':34s} {t_skrf:11.4f} {es:12.3e} {fs:13.3e}"
          f"   ({len(vf.d_res_history)} it, internal wall clock {vf.wall_clock_time:.4f} s)")
    ratio = t_skrf / t_ours
    verdict = "meets" if ratio >= 3 and eo <= es else "MISSES"
    print(f"  speed ratio skrf/whirlrom = {ratio:.1f}x; error ratio whirlrom/skrf = "
          f"{eo / es if es > 0 else float('nan'):.2e} -> {verdict} the target (>= 3x, <= error)")
    if extra_poly is not None:
        (t2,), (res2,) = median_times([lambda: fit_whirlrom(case, poly=extra_poly)], repeat)
        e2, f2 = errors(case["F"], eval_whirlrom(case, res2))
        print(f"  {'whirlrom vector_fit (D0..D' + str(extra_poly) + ')':34s} {t2:11.4f} {e2:12.3e} "
              f"{f2:13.3e}   ({res2.n_iter} it, {res2.stop_reason}, {res2.n_poles} poles kept)")
    return dict(name=case["name"], t_ours=t_ours, t_skrf=t_skrf, err_ours=eo, err_skrf=es)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="timed runs per method (median)")
    args = parser.parse_args()
    logging.getLogger("skrf").setLevel(logging.ERROR)
    print(f"BLAS threads: OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")
    rows = [run_case(gustavsen_semlyen_18(), args.repeat),
            run_case(synthetic_hub(), args.repeat)]
    prop = reference_propeller()
    if prop is not None:
        H, f_hz = prop
        for n_poles in (20, 30):
            case = dict(name=f"reference flap propeller, in-plane 4x4 (exact spectra), {n_poles} poles",
                        f_hz=f_hz, F=H, n_poles=n_poles, n_real=n_poles // 2 - (n_poles // 2) % 2,
                        n_cmplx=(n_poles - (n_poles // 2 - (n_poles // 2) % 2)) // 2, poly=1)
            rows.append(run_case(case, args.repeat, extra_poly=2))
    print("\n== summary (median times, worst per-entry max-relative error)")
    for r in rows:
        print(f"  {r['name'][:60]:60s} whirlrom {r['t_ours']:.4f} s / {r['err_ours']:.1e}   "
              f"skrf {r['t_skrf']:.4f} s / {r['err_skrf']:.1e}   ratio {r['t_skrf'] / r['t_ours']:.1f}x")


if __name__ == "__main__":
    main()
