"""Certified stable box of pylon frequencies for the rigid-blade Wagner reference case.

At the nominal operating point (rotor speed 2 pi 23 rad/s, 100 m/s) the ROM-coupled state
matrix is affine in the pylon stiffnesses, so Lyapunov LMIs at the four vertices of a box of
(pitch, yaw) uncoupled frequencies ``f = sqrt(K / I_total) / 2 pi`` (``I_total`` = 40 kg m^2)
certify every design inside it. The script certifies the 1 Hz x 1 Hz box around a stable design
(default centre 8 Hz, 8 Hz) with the largest decay rate, compares it with dense sampling, and
shows the conservatism of a common (parameter-independent) Lyapunov function: the largest box
it certifies around the same design.

Writes ``DIR/certificate.json`` (the certified box: ``rotor_speed``, ``box``, ``decay_rate``,
``P``, ``vertices`` with ``A``; the parameter-dependent Lyapunov function also stores each
vertex's ``P``), ``DIR/certificate_common.json`` (the largest box a common ``P`` certifies,
one ``P`` for every vertex) and ``DIR/summary.json`` (certified versus sampled numbers).

Run: python studies/certify_pylon.py [--out DIR] [--centre 8 8] [--half-width 0.5] [--quick]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path


def main(argv=None) -> dict:
    import whirlrom
    from whirlrom import reference
    from whirlrom.design import certify_box, largest_certified_box, sample_box
    from whirlrom.design.config import write_json

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="certify-pylon", help="output folder (default certify-pylon)")
    ap.add_argument(
        "--centre",
        type=float,
        nargs=2,
        default=(8.0, 8.0),
        metavar=("PITCH_HZ", "YAW_HZ"),
        help="design at the box centre, Hz (default 8 8)",
    )
    ap.add_argument("--half-width", type=float, default=0.5, help="half width of the box, Hz (default 0.5)")
    ap.add_argument(
        "--samples", type=int, default=41, help="samples per axis of the dense check (default 41)"
    )
    ap.add_argument("--rtol", type=float, default=0.02, help="resolution of the decay-rate bisection")
    ap.add_argument(
        "--cone",
        type=float,
        default=None,
        metavar="ZETA",
        help="also certify the box's damping cone zeta >= ZETA (Chilali-Gahinet LMI region)",
    )
    ap.add_argument("--quick", action="store_true", help="coarse bisections (smoke test)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rtol = 0.25 if args.quick else args.rtol
    samples = min(args.samples, 9) if args.quick else args.samples

    t0 = time.perf_counter()
    case = reference.case("rigid")
    ctx = whirlrom.SweepContext(case)
    om = reference.ROTOR_SPEED
    rom = ctx.rom(om)
    fp, fy = args.centre
    hw = args.half_width
    box = {"pitch_frequency_hz": (fp - hw, fp + hw), "yaw_frequency_hz": (fy - hw, fy + hw)}
    cert = certify_box(case, box, rotor_speed=om, hub=rom, lyapunov="affine", rtol=rtol)
    if not cert.certified:
        raise RuntimeError(f"the box {box} was not certified: {cert.message}")
    write_json(out / "certificate.json", cert.to_json_dict())
    sampled = sample_box(case, box, n=samples, rotor_speed=om, hub=rom)
    t_affine = time.perf_counter() - t0

    t1 = time.perf_counter()
    common_same = certify_box(case, box, rotor_speed=om, hub=rom, lyapunov="common", decay_rate=0.0)
    centre = {"pitch_frequency_hz": fp, "yaw_frequency_hz": fy}
    widths = {"pitch_frequency_hz": hw, "yaw_frequency_hz": hw}
    scale, common = largest_certified_box(
        case,
        centre,
        widths,
        lyapunov="common",
        decay_rate=0.0,
        rotor_speed=om,
        hub=rom,
        rtol=0.25 if args.quick else 0.05,
    )
    write_json(out / "certificate_common.json", common.to_json_dict())
    common_box = {
        n: (float(a), float(b))
        for n, a, b in zip(common.vertices.names, common.vertices.lower, common.vertices.upper, strict=True)
    }
    common_sampled = sample_box(case, common_box, n=samples, rotor_speed=om, hub=rom)
    t_common = time.perf_counter() - t1

    cone = None
    if args.cone is not None:
        t2 = time.perf_counter()
        c = certify_box(
            case, box, rotor_speed=om, hub=rom, lyapunov="affine", decay_rate=0.0, min_damping_ratio=args.cone
        )
        cone = {
            "min_damping_ratio": args.cone,
            "status": c.status,
            "message": c.message,
            "sampled_min_damping": sampled.damping_ratio,
            "seconds": time.perf_counter() - t2,
        }

    def area(b):
        return (b["pitch_frequency_hz"][1] - b["pitch_frequency_hz"][0]) * (
            b["yaw_frequency_hz"][1] - b["yaw_frequency_hz"][0]
        )

    summary = {
        "case": case.name,
        "rotor_speed": om,
        "inertia_total_kg_m2": reference.PYLON_INERTIA,
        "affine": {
            "box": {k: list(b) for k, b in box.items()},
            "area_hz2": area(box),
            "certified": cert.certified,
            "decay_rate": cert.decay_rate,
            "vertex_decay": [float(x) for x in cert.vertex_decay],
            "sampled_decay_rate": sampled.decay_rate,
            "sampled_worst": sampled.worst,
            "samples_per_axis": samples,
            "certified_over_sampled": cert.decay_rate / sampled.decay_rate,
            "lmi_solves": cert.bisections,
            "solver": cert.solver,
            "checks": dict(cert.checks),
            "seconds": t_affine,
        },
        "common": {
            "same_box_status": common_same.status,
            "same_box_message": common_same.message,
            "largest_box": {k: list(b) for k, b in common_box.items()},
            "largest_box_scale": scale,
            "largest_box_area_hz2": area(common_box),
            "decay_rate": common.decay_rate,
            "sampled_decay_rate": common_sampled.decay_rate,
            "seconds": t_common,
        },
        "cone": cone,
        "timings_s": {"total": time.perf_counter() - t0},
    }
    write_json(out / "summary.json", summary)
    print(
        f"affine Lyapunov function: box {box} ({area(box):.3g} Hz^2) certified with decay rate "
        f"{cert.decay_rate:.5g} 1/s; dense sampling ({samples}x{samples}) {sampled.decay_rate:.5g} 1/s "
        f"(ratio {summary['affine']['certified_over_sampled']:.4f})"
    )
    print(
        f"common Lyapunov function on the same box: {common_same.status}; largest common box {common_box} "
        f"({area(common_box):.3g} Hz^2)"
    )
    print(f"written to {out.resolve()}")
    return summary


if __name__ == "__main__":
    main()
