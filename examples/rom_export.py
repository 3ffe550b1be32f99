"""Identify the hub transfer matrix of one's own propeller, fit a state-space ROM, save it, and
export it for control design: a python-control ``StateSpace`` plus the polynomial terms, and
plain matrices in a NumPy file.

    python examples/rom_export.py --out results/ [--n-frequencies 1101]

The ROM is ``F(s) = (C (sI - A)^-1 B + D0 + D1 s + D2 s^2) X(s)`` with hub motion ``X`` (inputs
``y, z, theta, psi``: m, rad) and hub loads ``F`` (outputs ``Fx .. Mz``: N, N m).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

import whirlrom


def main(argv=None) -> dict:
    """Identify, fit, save, reload and export; returns the ROM, its export and the spectra."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="own_rom", help="output folder")
    p.add_argument("--n-frequencies", type=int, default=1101)
    p.add_argument("--tol", type=float, default=1e-5, help="target relative error of the fit")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    propeller = whirlrom.Propeller(n_blades=4, tip_radius=1.2, hub_radius=0.25, chord=0.15,
                                   design_advance_ratio=0.7)
    op = whirlrom.OperatingPoint(airspeed=105.0, rotor_speed=125.0)
    model = whirlrom.PropellerModel(propeller, aero="wagner")
    omega = np.linspace(0.0, 2 * math.pi * 90.0, args.n_frequencies)    # rad/s, 0..90 Hz
    spectra = whirlrom.identify(model, op, omega=omega)                 # pulse identification
    rom = whirlrom.fit_rom(spectra, tol=args.tol)
    print(rom.fit_report())
    rom.save(out / "rom.h5")
    rom = whirlrom.PropellerROM.load(out / "rom.h5")                    # what a user gets back

    ctrl = rom.to_control()            # ControlStateSpace: sys (python-control), D1, D2
    sys_, D1, D2 = ctrl
    np.savez(out / "rom_statespace.npz", A=sys_.A, B=sys_.B, C=sys_.C, D0=sys_.D, D1=D1, D2=D2)
    (out / "rom_labels.json").write_text(json.dumps({
        "inputs": list(rom.inputs), "outputs": list(rom.outputs),
        "units": {"inputs": "m (y, z), rad (theta, psi)", "outputs": "N (F), N m (M)"},
        "form": "F(s) = (C (sI - A)^-1 B + D0 + D1 s + D2 s^2) X(s)",
    }, indent=2))
    return {"spectra": spectra, "rom": rom, "control": ctrl, "model": model, "op": op, "out": out}


if __name__ == "__main__":
    main()
