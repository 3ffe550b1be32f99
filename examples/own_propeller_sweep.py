"""A propeller of one's own on its own pylon, in Python: the same case as
``own_propeller.toml`` (``whirlrom sweep own_propeller.toml -o own.h5``), built with the API.

    python examples/own_propeller_sweep.py --out results/ [--methods exact,rom] [--n-speeds 9]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

import whirlrom


def build_case(n_speeds: int = 9, aero: str = "wagner") -> whirlrom.WhirlCase:
    """The case of own_propeller.toml: 4 rigid massless blades, R = 1.2 m, on a 4 / 4.5 Hz pylon."""
    propeller = whirlrom.Propeller(
        n_blades=4, tip_radius=1.2, hub_radius=0.25, chord=0.15, n_strips=8,
        design_advance_ratio=0.7, blade=whirlrom.RigidBlade(),
    )
    op = whirlrom.OperatingPoint(airspeed=105.0, rotor_speed=125.0)      # m/s, rad/s
    inertia = 50.0                                                        # kg m^2
    pylon = whirlrom.Pylon2DOF(
        pivot_distance=0.9,
        inertia_pitch=inertia,
        inertia_yaw=inertia,
        stiffness_pitch=inertia * (2 * math.pi * 4.0) ** 2,               # 4.0 Hz uncoupled
        stiffness_yaw=inertia * (2 * math.pi * 4.5) ** 2,                 # 4.5 Hz
        polar_inertia=3.0,                                                # massless blades: the
    )                                                                     # structure carries J_p
    rpm = np.linspace(300.0, 1500.0, n_speeds)
    return whirlrom.WhirlCase(
        propeller=propeller,
        structure=pylon,
        aero=aero,
        advance_ratio=op.airspeed / (op.rotor_speed * propeller.tip_radius),  # held along the sweep
        rotor_speeds=tuple(rpm * math.pi / 30.0),
        fit_options={"tol": 1e-5},
        nominal_rotor_speed=op.rotor_speed,
        name="own_propeller",
    )


def main(argv=None) -> dict:
    """Sweep the case with each method, save the results and the figure; returns the sweeps."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="own_propeller", help="output folder")
    p.add_argument("--methods", default="exact,houbolt_reed", help="comma-separated sweep methods")
    p.add_argument("--n-speeds", type=int, default=9)
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    case = build_case(args.n_speeds)
    context = whirlrom.SweepContext(case)          # spectra shared by the identification methods
    sweeps = {}
    for method in args.methods.split(","):
        sweeps[method] = whirlrom.flutter_sweep(case, method=method, context=context)
        sweeps[method].save(out / f"own_{method}.h5")
        onset = sweeps[method].onset
        print(f"{method:13s}", "no flutter" if onset is None else
              f"flutter at {onset.rotor_speed:.6g} rad/s, V = {onset.airspeed:.5g} m/s, "
              f"f = {onset.frequency_hz:.5g} Hz ({onset.mode})")
    from whirlrom.plotting import plot_sweep

    plot_sweep(list(sweeps.values()), title=case.name).savefig(out / "own.png", dpi=120)
    return {"case": case, "sweeps": sweeps, "figure": out / "own.png"}


if __name__ == "__main__":
    main()
