"""Active whirl suppression of the rigid-blade Wagner reference case by cyclic blade pitch: one
fixed LQG controller (pylon angles theta, psi -> cyclic pitch pitch_1c, pitch_1s) designed on the
ROM-coupled plant, verified on the exact linearisation at every sweep point and in nonlinear
coupled free decay (docs/active_suppression.md).

Run: python studies/active_suppression.py --out DIR [--n-speeds 12] [--decay-duration 4]
Writes DIR/controller.json, DIR/summary.json, DIR/closed_loop_damping.png,
DIR/controller_gain.png and DIR/free_decay.png.
"""

from __future__ import annotations


def main(argv=None) -> dict:
    from whirlrom.studies.suppression import main as run

    return run(argv)


if __name__ == "__main__":
    main()
