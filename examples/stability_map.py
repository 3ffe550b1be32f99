"""A stability map of one's own propeller over the pylon's uncoupled pitch and yaw frequencies,
at the nominal operating point (the case of own_propeller.toml).

    python examples/stability_map.py --out results/ [--method exact] [--n 21]

The same from the command line: add a [map] table to the TOML file and run
``whirlrom map own_propeller.toml -o map.h5 --plot map.png``.
"""

from __future__ import annotations

import argparse
import importlib.util
from pathlib import Path

import numpy as np

import whirlrom

HERE = Path(__file__).resolve().parent


def _own_case():
    spec = importlib.util.spec_from_file_location("own_propeller_sweep", HERE / "own_propeller_sweep.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.build_case()


def main(argv=None) -> dict:
    """Compute, save and draw the map; returns it."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="own_map", help="output folder")
    p.add_argument("--method", default="exact", help="rom, exact, houbolt_reed, pk or floquet")
    p.add_argument("--n", type=int, default=21, help="grid points per axis")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    case = _own_case()
    f = np.linspace(2.0, 8.0, args.n)   # Hz
    m = whirlrom.stability_map(case, pitch_frequency_hz=f, yaw_frequency_hz=f, method=args.method)
    m.save(out / "map.h5")
    print(m.summary())
    from whirlrom.studies.map_figures import plot_stability_map

    plot_stability_map(m, title=case.name).savefig(out / "map.png", dpi=120)
    return {"case": case, "map": m, "figure": out / "map.png"}


if __name__ == "__main__":
    main()
