"""Fig. 7 of the TM-method study: the effect of thrust. TM maps of the rigid-blade case with
quasi-steady aerodynamics at 0 deg (windmilling) and 5 deg blade incidence (forward thrust),
over the uncoupled pitch and yaw frequencies at the nominal point.

Writes fig7_thrust.png, one .h5 file per map and fig7_thrust.json (unstable areas, thrust,
and with --check-exact the crossing differences against the exact linearisation).

Run: python studies/fig7_thrust.py [--out DIR] [--n 25] [--method rom] [--check-exact]
"""

from __future__ import annotations


def main(argv=None) -> dict:
    from whirlrom.studies.map_figures import map_script

    return map_script("thrust", argv, __doc__)


if __name__ == "__main__":
    main()
