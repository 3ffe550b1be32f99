"""Command-line interface (the ``whirlrom`` command).

``whirlrom demo``          the reference case end to end (spectra, ROMs, sweeps, figures)
``whirlrom identify``      pulse- or harmonic-identified hub spectra -> .h5
``whirlrom plot-spectra``  amplitude/phase figure of one or more spectrum files
``whirlrom fit``           ROM of a spectrum file -> .h5, with a fit report
``whirlrom sweep``         rotor-speed sweep and flutter points of a TOML definition -> .h5
``whirlrom map``           stability map of a TOML definition ([map] table) -> .h5 [and figure]
``whirlrom report``        readable summary of any whirlrom result file

Run definitions are TOML files (docs/configuration.md). Every command reads and checks its
inputs and output paths before it computes anything. Progress bars go to stderr, only on a
terminal and not with ``--quiet``.

Exit status: 0 done; 1 the computation failed; 2 usage or configuration error (bad argument,
invalid TOML file, unwritable output path, unreadable input file); 130 interrupted (Ctrl-C:
nothing half-written is left behind).
"""

from __future__ import annotations

import argparse
import logging
import sys
import traceback

from .. import _interrupts
from .._threads import blas_confined
from .._version import __version__
from .output import UsageError

__all__ = ["main", "build_parser", "UsageError", "EXIT_OK", "EXIT_FAILED", "EXIT_USAGE",
           "EXIT_INTERRUPTED"]

EXIT_OK = 0
"""The command did what it was asked."""
EXIT_FAILED = 1
"""The computation failed (or, for the demo, a stage failed)."""
EXIT_USAGE = 2
"""Usage or configuration error, found before any work."""
EXIT_INTERRUPTED = 130
"""Interrupted (SIGINT, 128 + 2 as shells report it)."""

log = logging.getLogger(__name__)


def _common() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-q", "--quiet", action="store_true",
                        help="no progress bars or stage messages (bars are off anyway when stderr "
                             "is not a terminal)")
    common.add_argument("--no-progress", action="store_true", help="as --quiet")
    common.add_argument("-v", "--verbose", action="store_true", help="log progress details, "
                        "tracebacks of failures")
    return common


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``whirlrom`` command (subcommands and their options).

    Returns
    -------
    argparse.ArgumentParser
    """
    from .. import reference as ref
    from ..aero.strip import AERO_SHORTHANDS
    from . import commands, report

    common = _common()
    parser = argparse.ArgumentParser(
        prog="whirlrom", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--version", action="version", version=f"whirlrom {__version__}")
    parser.add_argument("-v", "--verbose", dest="verbose_top", action="store_true",
                        help="log progress details (also accepted after the subcommand)")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    demo = sub.add_parser("demo", parents=[common], help="run the reference case end to end")
    demo.add_argument("--out", default="whirlrom-demo", help="output folder (default: whirlrom-demo)")
    demo.add_argument("--quick", action="store_true", help="coarse sweeps, no harmonic samples (smoke test)")
    demo.set_defaults(func=commands.demo)

    ident = sub.add_parser("identify", parents=[common],
                           help="identify hub spectra of the reference case or a TOML file")
    ident.add_argument("config", nargs="?", help="TOML run definition (default: the reference case)")
    ident.add_argument("-o", "--output", default="spectra.h5", help="output file .h5 (default: spectra.h5)")
    ident.add_argument("--blade", default=None, choices=ref.BLADE_VARIANTS,
                       help="reference blade model (default rigid; not with a TOML file, which "
                            "defines its blade in [propeller.blade])")
    ident.add_argument("--aero", default=None, choices=AERO_SHORTHANDS,
                       help="aerodynamics of the reference case (default wagner; not with a TOML "
                            "file: [model] aero)")
    ident.add_argument("--incidence-deg", type=float, default=None,
                       help="reference blade incidence, deg (not with a TOML file)")
    ident.add_argument("--rotor-speed", type=float, default=None,
                       help="rotor speed, rad/s; the airspeed follows the advance ratio unless --airspeed")
    ident.add_argument("--rpm", type=float, default=None,
                       help="rotor speed, rpm; the airspeed follows the advance ratio unless --airspeed")
    ident.add_argument("--airspeed", type=float, default=None, help="airspeed, m/s")
    ident.add_argument("--method", default="pulse", choices=("pulse", "harmonic"),
                       help="excitation (harmonic: the slow reference; its duration is estimated first)")
    ident.add_argument("--dofs", default="in-plane", choices=("in-plane", "all"), help="identified columns")
    ident.add_argument("--f-max-hz", type=float, default=None,
                       help="band upper end, Hz (default: [model] band_hz, 90)")
    ident.add_argument("--n-frequencies", type=int, default=None,
                       help="samples in the band (default: [model] n_frequencies, 1101)")
    ident.set_defaults(func=commands.identify)

    plot = sub.add_parser("plot-spectra", parents=[common], help="amplitude/phase figure of spectrum files")
    plot.add_argument("files", nargs="+", help="TransferMatrix .h5 files")
    plot.add_argument("-o", "--output", default="spectra.png", help="figure file (default: spectra.png)")
    plot.add_argument("--entries", default=None,
                      help="comma-separated OUTPUT/INPUT pairs, e.g. My/theta,Mz/theta")
    plot.add_argument("--magnitude", default="linear", choices=("linear", "log", "db"),
                      help="amplitude scale")
    plot.add_argument("--dpi", type=int, default=120)
    plot.set_defaults(func=commands.plot_spectra)

    fit = sub.add_parser("fit", parents=[common], help="fit a state-space ROM to a spectrum file")
    fit.add_argument("spectra", help="TransferMatrix .h5 file")
    fit.add_argument("-o", "--output", default="rom.h5", help="ROM file .h5 (default: rom.h5)")
    fit.add_argument("--method", default="vf", choices=("vf", "roger", "minimum-state"))
    fit.add_argument("--tol", type=float, default=1e-4, help="target per-entry relative error")
    fit.add_argument("--polynomial-order", type=int, default=2, choices=(0, 1, 2))
    fit.set_defaults(func=commands.fit)

    sweep = sub.add_parser("sweep", parents=[common],
                           help="rotor-speed sweep and flutter points of a TOML definition")
    sweep.add_argument("config",
                       help="TOML run definition with [sweep] (and [structure], or reference = ...)")
    sweep.add_argument("-o", "--output", required=True,
                       help="result file .h5 (FlutterSweep); with several methods one file per "
                            "method, OUT_<method>.h5")
    sweep.add_argument("--plot", default=None, help="also draw frequency and damping into this figure file")
    sweep.add_argument("--method", default=None,
                       help="sweep method, overriding [sweep] method/methods")
    sweep.set_defaults(func=commands.sweep)

    smap = sub.add_parser("map", parents=[common],
                          help="stability map of a TOML definition with a [map] table")
    smap.add_argument("config", help="TOML run definition with [map] (and [structure], or reference = ...)")
    smap.add_argument("-o", "--output", default="map.h5", help="map file .h5 (default: map.h5)")
    smap.add_argument("--plot", default=None, help="also draw the map into this figure file")
    smap.set_defaults(func=commands.stability_map)

    rep = sub.add_parser("report", parents=[common], help="readable summary of whirlrom result files")
    rep.add_argument("files", nargs="+", help="whirlrom .h5 files (spectra, ROMs, sweeps, maps, ...)")
    rep.set_defaults(func=report.report)
    return parser


def main(argv=None) -> int:
    """Entry point of the ``whirlrom`` command.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: :data:`EXIT_OK`, :data:`EXIT_FAILED`, :data:`EXIT_USAGE` or
        :data:`EXIT_INTERRUPTED`.
    """
    command = "?"
    verbose = False
    try:
        parser = build_parser()
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:  # argparse: --help, --version (0) or a usage error (2)
            return int(exc.code or 0) if isinstance(exc.code, int | None) else EXIT_USAGE
        command = args.command
        verbose = args.verbose or args.verbose_top
        logging.basicConfig(level=logging.INFO if verbose else logging.WARNING,
                            format="%(levelname)s %(name)s: %(message)s")
        # the whole command with whirlrom's BLAS limit, and SIGINT remembered even where
        # compiled code swallows the KeyboardInterrupt (whirlrom._interrupts)
        with blas_confined, _interrupts.recording():
            status = args.func(args)
            _interrupts.raise_if_interrupted()
            return status
    except KeyboardInterrupt:
        sys.stderr.write(f"\nwhirlrom {command}: interrupted\n")
        return EXIT_INTERRUPTED
    except UsageError as exc:
        print(f"whirlrom {command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except Exception as exc:  # noqa: BLE001 - reported as a failure with its type and message
        if verbose:
            traceback.print_exc()
        print(f"whirlrom {command}: failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_FAILED
