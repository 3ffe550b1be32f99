"""Command-line interface.

``whirlrom demo``          the reference case end to end (spectra, ROMs, sweeps, figures)
``whirlrom identify``      pulse- or harmonic-identified hub spectra -> .h5
``whirlrom plot-spectra``  amplitude/phase figure of one or more spectrum files
``whirlrom fit``           ROM of a spectrum file -> .h5, with a fit report
``whirlrom map``           stability map of a TOML definition ([map] table) -> .h5 [and figure]
"""

from __future__ import annotations

import argparse
import logging
import math
import sys
from pathlib import Path

from ._threads import blas_confined

__all__ = ["main", "build_parser"]


def _demo(args) -> int:
    from .studies.demo import run_demo

    result = run_demo(Path(args.out), quick=args.quick, progress=not args.no_progress)
    print(result.summary_text())
    print(f"results written to {Path(args.out).resolve()}")
    return 1 if result.summary.get("errors") else 0


def _run_config(args):
    from . import reference as ref
    from .config import RunConfig, load_config

    if args.config:
        cfg = load_config(args.config)
    else:
        prop = ref.propeller(args.blade, incidence_deg=args.incidence_deg)
        cfg = RunConfig(propeller=prop, operating_point=ref.operating_point(), aero=args.aero)
    op = cfg.operating_point
    if args.rpm is not None or args.rotor_speed is not None:
        if args.rpm is not None and args.rotor_speed is not None:
            raise ValueError("give --rpm or --rotor-speed, not both")
        om = args.rotor_speed if args.rotor_speed is not None else args.rpm * math.pi / 30.0
        if args.config:
            op = op.replace(rotor_speed=om)
        else:  # the reference case follows its constant-advance-ratio line
            op = ref.operating_point(om, density=op.density)
    return cfg, op


def _identify(args) -> int:
    import numpy as np

    from .identification import Harmonic, Pulse, identify
    from .model import PropellerModel

    cfg, op = _run_config(args)
    model = PropellerModel(cfg.propeller, cfg.aero)
    omega = np.linspace(0.0, 2 * math.pi * args.f_max_hz, args.n_frequencies)
    if args.method == "pulse":
        exc, grid = Pulse(f_max_hz=args.f_max_hz), omega
    else:
        grid = np.linspace(0.0, 2 * math.pi * args.f_max_hz, args.n_frequencies)
        exc = Harmonic(omega=grid)
    tm = identify(model, op, excitation=exc, dofs=args.dofs, omega=grid)
    tm.save(args.output)
    print(f"{tm!r}\nwritten to {Path(args.output).resolve()}")
    return 0


def _plot_spectra(args) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from .plotting import plot_spectra
    from .transfer_matrix import TransferMatrix

    tms = [TransferMatrix.load(p) for p in args.files]
    entries = None
    if args.entries:
        entries = []
        for e in args.entries.split(","):
            if "/" not in e:
                raise ValueError(f"--entries: expected OUTPUT/INPUT pairs such as My/theta, got {e!r}")
            o, i = e.split("/", 1)
            entries.append((o.strip(), i.strip()))
    labels = [Path(p).stem for p in args.files]
    fig = plot_spectra(tms, entries=entries, labels=labels, magnitude=args.magnitude)
    fig.savefig(args.output, dpi=args.dpi)
    print(f"written to {Path(args.output).resolve()}")
    return 0


def _fit(args) -> int:
    from .rational import fit_rom
    from .transfer_matrix import TransferMatrix

    tm = TransferMatrix.load(args.spectra)
    rom = fit_rom(tm, method=args.method, tol=args.tol, polynomial_order=args.polynomial_order)
    rom.save(args.output)
    print(rom.fit_report())
    print(f"written to {Path(args.output).resolve()}")
    return 0


def _map(args) -> int:
    from .studies.maps.cli import run_map

    return run_map(args.config, args.output, plot=args.plot, progress=not args.no_progress)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``whirlrom`` command, one sub-command per task.

    Sub-commands ``demo``, ``identify``, ``plot-spectra`` and ``fit`` (module notes); each
    stores its handler as ``args.func``, called by :func:`main` with the parsed arguments.
    Exposed so that the options can be inspected or documented (``build_parser().format_help()``).

    Returns
    -------
    argparse.ArgumentParser
        A fresh parser (nothing is parsed yet).
    """
    from . import reference as ref
    from .aero.strip import AERO_SHORTHANDS

    parser = argparse.ArgumentParser(
        prog="whirlrom", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress details")
    sub = parser.add_subparsers(dest="command", required=True)

    demo = sub.add_parser("demo", help="run the reference case end to end")
    demo.add_argument("--out", default="whirlrom-demo", help="output folder (default: whirlrom-demo)")
    demo.add_argument("--quick", action="store_true", help="coarse sweeps, no harmonic samples (smoke test)")
    demo.add_argument("--no-progress", action="store_true", help="no progress bars")
    demo.set_defaults(func=_demo)

    ident = sub.add_parser("identify", help="identify hub spectra of the reference case or a TOML file")
    ident.add_argument("config", nargs="?", help="TOML run definition (default: the reference case)")
    ident.add_argument("-o", "--output", default="spectra.h5", help="output file (default: spectra.h5)")
    ident.add_argument(
        "--blade",
        default="rigid",
        choices=ref.BLADE_VARIANTS,
        help="reference blade model (without a TOML file)",
    )
    ident.add_argument(
        "--aero",
        default="wagner",
        choices=AERO_SHORTHANDS,
        help="aerodynamics of the reference case (without a TOML file)",
    )
    ident.add_argument("--incidence-deg", type=float, default=0.0, help="reference blade incidence, deg")
    ident.add_argument("--rotor-speed", type=float, default=None, help="rotor speed, rad/s")
    ident.add_argument("--rpm", type=float, default=None, help="rotor speed, rpm")
    ident.add_argument("--method", default="pulse", choices=("pulse", "harmonic"), help="excitation")
    ident.add_argument("--dofs", default="in-plane", choices=("in-plane", "all"), help="identified columns")
    ident.add_argument("--f-max-hz", type=float, default=90.0, help="band upper end, Hz")
    ident.add_argument("--n-frequencies", type=int, default=1101, help="samples in the band")
    ident.set_defaults(func=_identify)

    plot = sub.add_parser("plot-spectra", help="amplitude/phase figure of spectrum files")
    plot.add_argument("files", nargs="+", help="TransferMatrix .h5 files")
    plot.add_argument("-o", "--output", default="spectra.png", help="figure file (default: spectra.png)")
    plot.add_argument(
        "--entries", default=None, help="comma-separated OUTPUT/INPUT pairs, e.g. My/theta,Mz/theta"
    )
    plot.add_argument(
        "--magnitude", default="linear", choices=("linear", "log", "db"), help="amplitude scale"
    )
    plot.add_argument("--dpi", type=int, default=120)
    plot.set_defaults(func=_plot_spectra)

    fit = sub.add_parser("fit", help="fit a state-space ROM to a spectrum file")
    fit.add_argument("spectra", help="TransferMatrix .h5 file")
    fit.add_argument("-o", "--output", default="rom.h5", help="ROM file (default: rom.h5)")
    fit.add_argument("--method", default="vf", choices=("vf", "roger", "minimum-state"))
    fit.add_argument("--tol", type=float, default=1e-4, help="target per-entry relative error")
    fit.add_argument("--polynomial-order", type=int, default=2, choices=(0, 1, 2))
    fit.set_defaults(func=_fit)

    smap = sub.add_parser("map", help="stability map of a TOML definition with a [map] table")
    smap.add_argument("config", help="TOML file: reference case, [model], [operating_point], [map]")
    smap.add_argument("-o", "--output", default="map.h5", help="map file (default: map.h5)")
    smap.add_argument("--plot", default=None, help="also draw the map into this figure file")
    smap.add_argument("--no-progress", action="store_true", help="no progress bars")
    smap.set_defaults(func=_map)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``whirlrom`` command.

    The command runs with whirlrom's BLAS thread limit (:data:`whirlrom._threads.blas_confined`),
    restored when it returns. Invalid input (``ValueError``, ``TypeError``) and file errors
    (``OSError``) are reported on stderr as ``whirlrom <command>: error: ...`` instead of a
    traceback.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments without the program name, e.g.
        ``["demo", "--out", "results", "--quick"]``; default ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status: 0 on success, 1 when ``demo`` finished with failed steps (listed in its
        summary), 2 on invalid input or a file error. ``argparse`` exits by itself (status 2)
        on unknown options.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING, format="%(levelname)s %(name)s: %(message)s"
    )
    try:
        with blas_confined:  # the whole command with whirlrom's BLAS limit, restored at the end
            return args.func(args)
    except (ValueError, TypeError, OSError) as exc:
        print(f"whirlrom {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
