"""Fig. 6 of the TM-method study: rigid blades (Wagner aerodynamics) at the nominal point,
stability boundary in the plane of the uncoupled pitch and yaw frequencies by the TM method
(ROM of the pulse-identified spectra), Floquet analysis of the periodic coupled model (on the
grid lines, bracketed by the exact linearisation) and Houbolt-Reed derivatives (Theodorsen-
corrected and quasi-steady).

Writes fig6_methods.png, one .h5 file per map and fig6_methods.json (unstable areas, crossing
differences between the methods, timings).

Run: python studies/fig6_methods.py [--out DIR] [--n 25] [--methods rom,floquet,houbolt_reed,houbolt_reed-qs]
"""

from __future__ import annotations


def main(argv=None) -> dict:
    from whirlrom.studies.map_figures import map_script

    return map_script("methods", argv, __doc__)


if __name__ == "__main__":
    main()
