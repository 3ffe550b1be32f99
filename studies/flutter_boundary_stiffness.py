"""Flutter boundary of the rigid-blade reference case in the plane (isotropic pylon
stiffness, rotor speed) at constant advance ratio, by the exact linearisation, Houbolt-Reed
derivatives and the TM method (the ROM is identified and fitted at every rotor speed the grid
and the root finding visit).

Writes stiffness_rotor_speed.png, one .h5 file per map and stiffness_rotor_speed.json.

Run: python studies/flutter_boundary_stiffness.py [--out DIR] [--n 21] [--methods exact,houbolt_reed,rom]
"""

from __future__ import annotations


def main(argv=None) -> dict:
    from whirlrom.studies.map_figures import map_script

    return map_script("stiffness", argv, __doc__)


if __name__ == "__main__":
    main()
