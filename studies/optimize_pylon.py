"""Minimum pylon stiffness for no whirl flutter up to 1.15 x the nominal rotor speed.

Rigid-blade Wagner reference case (``whirlrom.reference.case("rigid")``), constant advance
ratio, constraint: every coupled mode stable (damping ratio >= 0, no divergence) from a
quarter of the nominal speed up to 1.15 x the nominal rotor speed (2 pi 23 rad/s), evaluated on
the identified ROM. Two problems:

- ``isotropic``: ``stiffness_pitch = stiffness_yaw`` tied, minimise it;
- ``anisotropic``: both free, minimise their sum.

Each optimum is verified by a dense sweep of the exact linearisation; the isotropic one also by
a one-dimensional bisection on the stiffness with the exact linearisation (an independent path:
no ROM, no optimiser, no design-package code). Writes ``DIR/optimum.json``.

Run: python studies/optimize_pylon.py [--out DIR] [--n-speeds 16] [--n-verify 61] [--n-starts 4]
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path


def isotropic_bisection(
    case,
    target_speed: float,
    min_speed: float,
    lower: float,
    upper: float,
    *,
    n_speeds: int = 61,
    rtol: float = 1e-10,
) -> dict:
    """Smallest isotropic stiffness (N m/rad) whose exact coupled model is stable at every
    speed of a dense grid of ``[min_speed, target_speed]``, by bisection (independent path:
    exact linearisations and ``CoupledSystem`` only)."""
    import numpy as np

    from whirlrom import CoupledSystem, SweepContext

    ctx = SweepContext(case)
    speeds = np.linspace(min_speed, target_speed, n_speeds)
    lins = [(case.operating_point(om), ctx.model.linearize(case.operating_point(om))) for om in speeds]

    def stable(K):
        st = case.structure.replace(stiffness_pitch=K, stiffness_yaw=K)
        return all(np.max(np.asarray(CoupledSystem(st, lin, op).eigenvalues).real) <= 0.0 for op, lin in lins)

    if stable(lower) or not stable(upper):
        raise ValueError(
            f"the bisection bracket [{lower}, {upper}] N m/rad does not bracket the stability limit"
        )
    lo, hi, steps = lower, upper, 0
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if stable(mid) else (mid, hi)
        steps += 1
    return {"stiffness": hi, "bracket": [lo, hi], "steps": steps, "n_speeds": n_speeds}


def _entry(res, case, inertia: float) -> dict:
    d = res.to_dict()
    for name, key in (("stiffness_pitch", "pitch_frequency_hz"), ("stiffness_yaw", "yaw_frequency_hz")):
        d[key] = math.sqrt(res.parameters[name] / inertia) / (2 * math.pi)
    d["stiffness_sum"] = res.parameters["stiffness_pitch"] + res.parameters["stiffness_yaw"]
    d["flutter_speed_rom_rad_s"] = res.rom_flutter_speed
    ver = res.verification
    d["flutter_speed_exact_rad_s"] = None if ver is None else ver.onset_speed
    return d


def main(argv=None) -> dict:
    import whirlrom
    from whirlrom import reference
    from whirlrom.design import optimize_margins
    from whirlrom.design.config import write_json

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="optimize-pylon", help="output folder (default optimize-pylon)")
    ap.add_argument("--n-speeds", type=int, default=16, help="constraint speed grid (default 16)")
    ap.add_argument("--n-verify", type=int, default=61, help="speeds of the verification sweeps (default 61)")
    ap.add_argument("--n-starts", type=int, default=4,
                    help="solver starts of the anisotropic problem (default 4: its feasible set has two "
                         "lobes)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    t0 = time.perf_counter()
    case = reference.case("rigid")
    ctx = whirlrom.SweepContext(case)
    nominal = reference.ROTOR_SPEED
    margin = 1.15
    K0 = reference.PYLON_STIFFNESS
    bounds = (0.05 * K0, 10.0 * K0)
    common = dict(
        max_operating_speed=nominal,
        speed_margin=margin,
        context=ctx,
        n_speeds=args.n_speeds,
        n_verify=args.n_verify,
    )
    iso = optimize_margins(case, {"stiffness_pitch": bounds, "stiffness_yaw": "stiffness_pitch"}, **common)
    # the anisotropic feasible set has a soft-pitch and a soft-yaw lobe, and the local solver can
    # stop at the divergence wall from a single start: several starts from the seeded screen
    ani = optimize_margins(case, {"stiffness_pitch": bounds, "stiffness_yaw": bounds}, n_starts=args.n_starts,
                           **common)
    inertia = reference.PYLON_INERTIA
    target = margin * nominal
    min_speed = case.rotor_speeds[0]
    bis = isotropic_bisection(case, target, min_speed, bounds[0], bounds[1], n_speeds=args.n_verify)
    result = {
        "case": case.name,
        "max_operating_speed_rad_s": nominal,
        "speed_margin": margin,
        "constrained_speed_range_rad_s": [min_speed, target],
        "isotropic": _entry(iso, case, inertia),
        "anisotropic": _entry(ani, case, inertia),
    }
    result["isotropic"]["bisection_exact"] = {
        **bis,
        "relative_difference": (iso.parameters["stiffness_pitch"] - bis["stiffness"]) / bis["stiffness"],
    }
    result["anisotropic_sum_over_isotropic_sum"] = (
        result["anisotropic"]["stiffness_sum"] / result["isotropic"]["stiffness_sum"]
    )
    result["timings_s"] = {"total": time.perf_counter() - t0}
    write_json(out / "optimum.json", result)
    for name in ("isotropic", "anisotropic"):
        r = result[name]
        print(
            f"{name:12s} K_pitch {r['stiffness_pitch']:10.1f} K_yaw {r['stiffness_yaw']:10.1f} N m/rad "
            f"({r['pitch_frequency_hz']:.4f}, {r['yaw_frequency_hz']:.4f} Hz), flutter ROM "
            f"{r['flutter_speed_rom_rad_s']:.4f} exact {r['flutter_speed_exact_rad_s']} rad/s, "
            f"verified {r['verification']['passed']}, {r['status']}"
        )
    print(
        f"isotropic bisection (exact) {bis['stiffness']:.3f} N m/rad, optimum differs by "
        f"{result['isotropic']['bisection_exact']['relative_difference']:.2e}"
    )
    print(f"anisotropic / isotropic stiffness sum: {result['anisotropic_sum_over_isotropic_sum']:.4f}")
    print(f"written to {(out / 'optimum.json').resolve()}")
    return result


if __name__ == "__main__":
    main()
