"""Fig. 8 of the TM-method study: the effect of blade flapping. TM maps of rigid blades and
of flap-hinged blades with non-rotating flap frequencies of 15, 30 and 60 Hz (Wagner
aerodynamics), over the uncoupled pitch and yaw frequencies at the nominal point (the total
pitch and yaw inertia is 40 kg m^2 in every case).

Writes fig8_flapping.png, one .h5 file per map and fig8_flapping.json.

Run: python studies/fig8_flapping.py [--out DIR] [--n 25] [--method rom] [--check-exact] [--flap-hz 15,30,60]
"""

from __future__ import annotations


def main(argv=None) -> dict:
    from whirlrom.studies.map_figures import map_script

    return map_script("flapping", argv, __doc__)


if __name__ == "__main__":
    main()
