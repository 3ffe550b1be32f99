"""Whirl-flutter stability of one's own propeller with python-control: the ROM and the pylon
connected by ``control.feedback`` (an interconnection built here, independently of whirlrom's
coupled eigenproblem), below and above the flutter speed.

    python examples/control_stability.py [--n-frequencies 1101]

The pylon ``M q'' + (C + Omega G) q' + K q = Q`` takes the ROM's polynomial terms into its
matrices (``M - Phi^T D2 Phi``, ``C + Omega G - Phi^T D1 Phi``, ``K - Phi^T D0 Phi``); the ROM's
strictly proper part ``C_r (sI - A_r)^-1 B_r`` closes the loop ``Q = Phi^T F``, ``X = Phi q``.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
from pathlib import Path

import control
import numpy as np

import whirlrom


def pylon_with_polynomial_terms(pylon, rom, rotor_speed):
    """State space of the pylon (input Q, output the hub DOFs of the ROM) with the ROM's
    polynomial terms D0 + D1 s + D2 s^2 moved into its mass, damping and stiffness."""
    rows = [whirlrom.labels.HUB_DOFS.index(d) for d in rom.inputs]
    Phi = np.asarray(pylon.Phi)[rows]                                   # (n_in, 2)
    sel = [whirlrom.labels.HUB_LOADS.index(o) for o in rom.outputs]
    D0, D1, D2 = (np.asarray(D)[sel] for D in (rom.D0, rom.D1, rom.D2))  # (6, n_in)
    Pf = np.asarray(pylon.Phi).T[:, sel]                               # Phi^T on the load rows
    M = pylon.M - Pf @ D2 @ Phi
    C = pylon.D(rotor_speed) - Pf @ D1 @ Phi
    K = pylon.K - Pf @ D0 @ Phi
    Mi = np.linalg.inv(M)
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
    B = np.vstack([np.zeros((n, n)), Mi])
    Cq = np.hstack([Phi, np.zeros_like(Phi)])
    return control.ss(A, B, Cq, np.zeros((Phi.shape[0], n))), Pf


def closed_loop_poles(pylon, rom, rotor_speed):
    """Poles of the pylon + ROM interconnection (python-control), 1/s."""
    structure, Pf = pylon_with_polynomial_terms(pylon, rom, rotor_speed)
    sys_, _, _ = rom.to_control()
    proper = control.ss(sys_.A, sys_.B, sys_.C, np.zeros_like(sys_.D))
    aero = control.ss(proper.A, proper.B, Pf @ proper.C, np.zeros((Pf.shape[0], proper.B.shape[1])))
    loop = control.feedback(structure, aero, sign=+1)                   # Q = Phi^T F (positive)
    return np.asarray(control.poles(loop))


def main(argv=None) -> dict:
    """ROMs at 0.8 and 1.2 times the exact flutter speed; their closed-loop poles."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n-frequencies", type=int, default=1101)
    args = p.parse_args(argv)
    here = Path(__file__).resolve().parent
    spec = importlib.util.spec_from_file_location("own", here / "own_propeller_sweep.py")
    own = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(own)
    case = own.build_case(n_speeds=9)
    flutter = whirlrom.flutter_sweep(case, method="exact").onset
    print(f"exact flutter speed {flutter.rotor_speed:.6g} rad/s")
    model = whirlrom.PropellerModel(case.propeller, case.aero)
    omega = np.linspace(0.0, 2 * math.pi * 90.0, args.n_frequencies)
    out = {"flutter": flutter, "points": {}}
    for factor in (0.8, 1.2):
        om = factor * flutter.rotor_speed
        op = case.operating_point(om)
        rom = whirlrom.fit_rom(whirlrom.identify(model, op, omega=omega), tol=1e-5)
        poles = closed_loop_poles(case.structure, rom, om)
        coupled = whirlrom.CoupledSystem(case.structure, rom, op)
        stable = bool(np.all(poles.real < 0))
        print(f"{factor:.1f} x flutter speed: largest real part {poles.real.max():+.4f} 1/s -> "
              f"{'stable' if stable else 'UNSTABLE'}")
        out["points"][factor] = {"rotor_speed": om, "poles": poles, "coupled": coupled, "rom": rom,
                                 "stable": stable}
    return out


if __name__ == "__main__":
    main()
