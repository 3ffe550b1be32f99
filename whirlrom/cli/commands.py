"""The subcommands: read and check everything first (errors: exit 2), then compute.

Each function takes the parsed arguments and returns the exit status. The first phase runs
inside :func:`usage`, which turns the ValueError/TypeError/OSError of reading arguments, run
definitions and input files into :class:`~whirlrom.cli.output.UsageError`; what fails after
it is a failed computation (exit 1). KeyboardInterrupt is never caught here.
"""

from __future__ import annotations

import contextlib
import math
import sys
import time
from pathlib import Path

import numpy as np

from .. import _interrupts
from .output import OutputSet, UsageError, check_output, check_output_dir, note, progress_wanted, save_figure

__all__ = ["usage", "demo", "identify", "plot_spectra", "fit", "sweep", "sweep_outputs", "stability_map",
           "optimize"]


@contextlib.contextmanager
def usage():
    """Errors inside are usage or input errors (exit status 2), with their message."""
    try:
        yield
    except UsageError:
        raise
    except (ValueError, TypeError, OSError) as exc:
        raise UsageError(str(exc)) from exc


def _quiet(args) -> bool:
    return bool(getattr(args, "quiet", False) or getattr(args, "no_progress", False))


# ---------------------------------------------------------------------------------------------
# demo
# ---------------------------------------------------------------------------------------------
def demo(args) -> int:
    """``whirlrom demo``: the reference case end to end.

    Parameters
    ----------
    args : argparse.Namespace
        ``out``, ``quick``, ``quiet``/``no_progress``.
    """
    from ..studies.demo import run_demo

    with usage():
        out = check_output_dir(args.out, "--out")
    try:
        # the two blade models in two worker processes on a machine with two cores or more
        result = run_demo(out, quick=args.quick, progress=progress_wanted(_quiet(args)), executor="auto")
    except KeyboardInterrupt:
        note("demo", f"interrupted; the stages done so far are in {out.resolve()} (summary.json: "
             "\"complete\": false)")
        raise
    print(result.summary_text())
    print(f"results written to {out.resolve()}")
    return 1 if result.summary.get("errors") else 0


# ---------------------------------------------------------------------------------------------
# identify
# ---------------------------------------------------------------------------------------------
def _run_config(args):
    """The run definition: the TOML file, or the reference case of ``--blade``/``--aero``."""
    from .. import reference as ref
    from ..config import RunConfig, load_config

    if args.config:
        given = [opt for opt, val in (("--blade", args.blade), ("--aero", args.aero),
                                      ("--incidence-deg", args.incidence_deg)) if val is not None]
        if given:
            raise UsageError(
                f"{', '.join(given)} describe{'s' if len(given) == 1 else ''} the reference case and "
                f"cannot be combined with the TOML file {args.config!r}, which defines the propeller "
                "([propeller], [propeller.blade], [model] aero; or reference = ... and incidence_deg)")
        return load_config(args.config)
    prop = ref.propeller(args.blade or "rigid", incidence_deg=args.incidence_deg or 0.0)
    return RunConfig(propeller=prop, operating_point=ref.operating_point(), aero=args.aero or "wagner",
                     reference=args.blade or "rigid")


def _operating_point(args, cfg, command: str):
    """The operating point of the run, with ``--rpm``/``--rotor-speed``/``--airspeed``
    applied; a rotor speed without ``--airspeed`` moves along the advance ratio, and says so."""
    from ..propeller import OperatingPoint

    op = cfg.operating_point
    if args.rpm is not None and args.rotor_speed is not None:
        raise UsageError("give --rpm or --rotor-speed, not both")
    om = op.rotor_speed
    if args.rpm is not None:
        if not (math.isfinite(args.rpm) and args.rpm > 0):
            raise UsageError(f"--rpm must be a finite number > 0, got {args.rpm!r}")
        om = args.rpm * math.pi / 30.0
    elif args.rotor_speed is not None:
        if not (math.isfinite(args.rotor_speed) and args.rotor_speed > 0):
            raise UsageError(f"--rotor-speed must be a finite number > 0 (rad/s), got {args.rotor_speed!r}")
        om = args.rotor_speed
    airspeed = op.airspeed
    if args.airspeed is not None:
        if not (math.isfinite(args.airspeed) and args.airspeed >= 0):
            raise UsageError(f"--airspeed must be a finite number >= 0 (m/s), got {args.airspeed!r}")
        airspeed = args.airspeed
    elif om != op.rotor_speed:
        if op.rotor_speed <= 0:
            raise UsageError("cannot move along the advance ratio from a rotor speed of 0; give --airspeed")
        J = op.airspeed / (op.rotor_speed * cfg.propeller.tip_radius)
        airspeed = J * om * cfg.propeller.tip_radius
        flag = "--rpm" if args.rpm is not None else "--rotor-speed"
        note(command, f"{flag} sets the rotor speed to {om:.6g} rad/s ({om * 30 / math.pi:.6g} rpm); the "
             f"airspeed follows the advance ratio J = V/(Omega R) = {J:.6g}: {airspeed:.6g} m/s (was "
             f"{op.airspeed:.6g} m/s). Give --airspeed to set it instead.")
    return OperatingPoint(airspeed=airspeed, rotor_speed=om, density=op.density)


def _harmonic_duration(settle: float, n_periods: int, omega: np.ndarray) -> np.ndarray:
    """Simulated time of one harmonic run per frequency, s (the static run: two ramps)."""
    with np.errstate(divide="ignore"):
        t = settle + n_periods * 2.0 * math.pi / omega
    return np.where(omega > 0, t, 4.5 * settle)


def _identify_harmonic(model, op, dofs, grid, *, quiet: bool, progress: bool):
    """Harmonic identification in chunks of frequencies with a progress bar, after one timed
    run that gives the duration estimate (each frequency's runs are independent, so the
    result equals one ``identify`` call on the whole grid)."""
    from tqdm.auto import tqdm

    from ..identification import Harmonic, identify
    from ..transfer_matrix import TransferMatrix

    k_mid = int(np.flatnonzero(grid > 0)[len(np.flatnonzero(grid > 0)) // 2]) if np.any(grid > 0) else 0
    t0 = time.perf_counter()
    first = identify(model, op, excitation=Harmonic(omega=[float(grid[k_mid])]), dofs=dofs)
    wall = time.perf_counter() - t0
    prov = first.provenance
    settle = float(prov["diagnostics"]["settle_time_s"])
    perturbed = tuple(prov["settings"]["perturbed"])
    durations = _harmonic_duration(settle, Harmonic().n_periods, grid)
    estimate = wall * float(durations.sum()) / float(durations[k_mid])
    note("identify", f"harmonic identification: {grid.size} frequencies x {len(perturbed)} perturbed DOFs "
         f"({', '.join(perturbed)}) = {grid.size * len(perturbed)} simulations; one frequency at "
         f"{grid[k_mid] / (2 * math.pi):.4g} Hz took {wall:.3g} s, so this takes about "
         f"{_duration(estimate)} (the pulse method gives the same spectra in seconds)", quiet=quiet)
    rest = [k for k in range(grid.size) if k != k_mid]
    size = max(1, math.ceil(len(rest) / 100))
    chunks = [rest[i:i + size] for i in range(0, len(rest), size)]
    H = np.empty((grid.size, 6, first.n_inputs), dtype=complex)
    H[k_mid] = first.H[0]
    n_sim = int(prov["diagnostics"]["n_simulations"])
    total_wall = wall
    settle_err = {d: prov["diagnostics"]["settle_error"].get(d) for d in perturbed}
    bar = tqdm(total=grid.size, initial=1, desc="harmonic identification", unit="freq", disable=not progress,
               leave=False)
    try:
        for idx in chunks:
            t1 = time.perf_counter()
            part = identify(model, op, excitation=Harmonic(omega=[float(grid[k]) for k in idx]), dofs=dofs)
            total_wall += time.perf_counter() - t1
            H[idx] = part.H
            d = part.provenance["diagnostics"]
            n_sim += int(d["n_simulations"])
            for dof in perturbed:
                e = d["settle_error"].get(dof)
                if e is not None:
                    settle_err[dof] = e if settle_err[dof] is None else max(settle_err[dof], e)
            bar.update(len(idx))
    finally:
        bar.close()
    excitation = Harmonic(omega=tuple(float(w) for w in grid))
    settings = dict(prov["settings"])
    settings.update(excitation.settings())
    diagnostics = dict(prov["diagnostics"])
    diagnostics.update({"n_simulations": n_sim, "wall_time_s": total_wall, "settle_error": settle_err,
                        "command_line_chunks": len(chunks) + 1})
    provenance = dict(prov)
    provenance.update({"excitation": excitation, "settings": settings, "diagnostics": diagnostics})
    return TransferMatrix(grid, H, outputs=first.outputs, inputs=first.inputs, operating_point=op,
                          provenance=provenance)


def _duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def identify(args) -> int:
    """``whirlrom identify``: hub spectra by pulse or harmonic identification.

    Parameters
    ----------
    args : argparse.Namespace
        See ``whirlrom identify --help``.
    """
    from ..identification import Pulse
    from ..identification import identify as identify_fn
    from ..model import PropellerModel

    quiet = _quiet(args)
    with usage():
        cfg = _run_config(args)
        op = _operating_point(args, cfg, "identify")
        out = check_output(args.output, "-o/--output", (".h5",))
        band = cfg.band_hz if args.f_max_hz is None else args.f_max_hz
        n = cfg.n_frequencies if args.n_frequencies is None else args.n_frequencies
        if not (math.isfinite(band) and band > 0):
            raise UsageError(f"--f-max-hz must be a finite number > 0 (Hz), got {band!r}")
        if n < 2:
            raise UsageError(f"--n-frequencies must be >= 2, got {n}")
        grid = np.linspace(0.0, 2 * math.pi * band, n)
        model = PropellerModel(cfg.propeller, cfg.aero)
        excitation = Pulse(f_max_hz=band) if args.method == "pulse" else None
    note("identify", f"{args.method} identification of {cfg.propeller.n_blades} blades "
         f"({cfg.propeller.blade_model}, {cfg.aero.name}) at {op.rotor_speed:.6g} rad/s, "
         f"{op.airspeed:.6g} m/s, "
         f"0..{band:g} Hz ({n} samples)", quiet=quiet)
    if args.method == "pulse":
        tm = identify_fn(model, op, excitation=excitation, dofs=args.dofs, omega=grid)
    else:
        tm = _identify_harmonic(model, op, args.dofs, grid, quiet=quiet, progress=progress_wanted(quiet))
    _interrupts.raise_if_interrupted()
    tm.save(out)
    print(f"{tm!r}\nwritten to {out.resolve()}")
    return 0


# ---------------------------------------------------------------------------------------------
# plot-spectra, fit
# ---------------------------------------------------------------------------------------------
def plot_spectra(args) -> int:
    """``whirlrom plot-spectra``: amplitude/phase figure of spectrum files.

    Parameters
    ----------
    args : argparse.Namespace
        ``files``, ``output``, ``entries``, ``magnitude``, ``dpi``.
    """
    import matplotlib

    matplotlib.use("Agg")
    from ..plotting import plot_spectra as plot_fn
    from ..transfer_matrix import TransferMatrix

    with usage():
        out = check_output(args.output, "-o/--output")
        tms = [TransferMatrix.load(p) for p in args.files]
        entries = None
        if args.entries:
            entries = []
            for e in args.entries.split(","):
                if "/" not in e:
                    raise UsageError(f"--entries: expected OUTPUT/INPUT pairs such as My/theta, got {e!r}")
                o, i = e.split("/", 1)
                entries.append((o.strip(), i.strip()))
        if args.dpi <= 0:
            raise UsageError(f"--dpi must be > 0, got {args.dpi}")
    labels = [Path(p).stem for p in args.files]
    fig = plot_fn(tms, entries=entries, labels=labels, magnitude=args.magnitude)
    save_figure(fig, out, dpi=args.dpi)
    print(f"written to {out.resolve()}")
    return 0


def fit(args) -> int:
    """``whirlrom fit``: a ROM of a spectrum file, with its fit report.

    Parameters
    ----------
    args : argparse.Namespace
        ``spectra``, ``output``, ``method``, ``tol``, ``polynomial_order``.
    """
    from ..rational import fit_rom
    from ..transfer_matrix import TransferMatrix

    with usage():
        out = check_output(args.output, "-o/--output", (".h5",))
        if not (math.isfinite(args.tol) and args.tol > 0):
            raise UsageError(f"--tol must be a finite number > 0, got {args.tol!r}")
        tm = TransferMatrix.load(args.spectra)
    note("fit", f"{args.method} fit of {args.spectra} ({tm.n_freq} samples, {tm.n_inputs} columns)",
         quiet=_quiet(args))
    rom = fit_rom(tm, method=args.method, tol=args.tol, polynomial_order=args.polynomial_order)
    _interrupts.raise_if_interrupted()
    rom.save(out)
    print(rom.fit_report())
    print(f"written to {out.resolve()}")
    return 0


# ---------------------------------------------------------------------------------------------
# sweep
# ---------------------------------------------------------------------------------------------
def sweep_outputs(output, methods) -> dict[str, Path]:
    """Result file of each method: ``output`` itself for one method, ``<stem>_<method>.h5``
    beside it for several.

    Parameters
    ----------
    output : str or os.PathLike
        The ``-o`` argument.
    methods : sequence of str
        Sweep methods.
    """
    out = check_output(output, "-o/--output", (".h5",))
    if len(methods) == 1:
        return {methods[0]: out}
    return {m: check_output(out.with_name(f"{out.stem}_{m}{out.suffix}"), "-o/--output", (".h5",))
            for m in methods}


def sweep(args) -> int:
    """``whirlrom sweep``: rotor-speed sweep and flutter points of a TOML definition.

    Parameters
    ----------
    args : argparse.Namespace
        ``config``, ``output``, ``plot``, ``method``, ``quiet``.
    """
    from ..studies.methods import registered_methods
    from ..studies.sweep import SweepContext, flutter_sweep

    quiet = _quiet(args)
    with usage():
        from ..config import load_config

        cfg = load_config(args.config)
        if cfg.sweep is None and cfg.reference is None:
            raise UsageError(f"{args.config}: needs a [sweep] table (method, rpm = [...]); see "
                             "docs/configuration.md")
        if args.method is not None:
            if args.method not in registered_methods():
                raise UsageError(f"--method must be one of {', '.join(registered_methods())}, got "
                                 f"{args.method!r}")
            methods = (args.method,)
        else:
            methods = cfg.sweep.methods if cfg.sweep is not None else ("rom",)
        case = cfg.case() if cfg.sweep is not None else cfg.case(rotor_speeds=_reference_speeds(cfg))
        outputs = sweep_outputs(args.output, methods)
        figure = check_output(args.plot, "--plot") if args.plot else None
        if figure is not None and any(figure.resolve() == p.resolve() for p in outputs.values()):
            raise UsageError("--plot and -o/--output name the same file")
    speeds = np.asarray(case.rotor_speeds)
    note("sweep", f"{case.name}: {', '.join(methods)} over {speeds.size} rotor speeds "
         f"{speeds[0]:.4g}..{speeds[-1]:.4g} rad/s ({speeds[0] * 30 / math.pi:.4g}.."
         f"{speeds[-1] * 30 / math.pi:.4g} rpm), airspeed V = J Omega R with J = {case.advance_ratio:.6g}",
         quiet=quiet)
    find = cfg.sweep.find_flutter if cfg.sweep is not None else True
    rtol = cfg.sweep.flutter_rtol if cfg.sweep is not None else None
    ctx = SweepContext(case)
    results = {}
    for m in methods:
        note("sweep", f"method {m} ...", quiet=quiet)
        results[m] = flutter_sweep(case, m, context=ctx, progress=progress_wanted(quiet), find_flutter=find,
                                   flutter_rtol=rtol)
    # all results are published together at the end: an interrupted sweep leaves no file
    _interrupts.raise_if_interrupted()
    with OutputSet() as files:
        for m, sw in results.items():
            sw.save(files.path(outputs[m]))
        if figure is not None:
            import matplotlib

            matplotlib.use("Agg")
            from ..plotting import plot_sweep

            save_figure(plot_sweep(list(results.values()), title=case.name), files.path(figure), dpi=150)
        _interrupts.raise_if_interrupted()
    for m, sw in results.items():
        p = sw.onset
        if p is None:
            print(f"{m:13s} no flutter onset in {speeds[0]:.4g}..{speeds[-1]:.4g} rad/s")
        else:
            print(f"{m:13s} flutter at {p.rotor_speed:.6g} rad/s ({p.rotor_speed_rpm:.6g} rpm), "
                  f"V = {p.airspeed:.5g} m/s, f = {p.frequency_hz:.5g} Hz, {p.mode}")
        if sw.failures:
            print(f"{'':13s} {len(sw.failures)} point(s) failed, first: {sw.failures[0][1]}", file=sys.stderr)
        print(f"{'':13s} written to {outputs[m].resolve()}")
    if figure is not None:
        print(f"figure: {figure.resolve()}")
    return 0


def _reference_speeds(cfg):
    from .. import reference as ref

    return ref.case(cfg.reference).rotor_speeds


# ---------------------------------------------------------------------------------------------
# map
# ---------------------------------------------------------------------------------------------
def stability_map(args) -> int:
    """``whirlrom map``: a stability map of the file's case over the ``[map]`` axes.

    Parameters
    ----------
    args : argparse.Namespace
        ``config``, ``output``, ``plot``, ``quiet``.
    """
    from ..studies.maps import stability_map as map_fn

    quiet = _quiet(args)
    with usage():
        from ..config import load_config

        cfg = load_config(args.config)
        if cfg.map is None:
            raise UsageError(f"{args.config}: needs a [map] table (method, x, y); see docs/configuration.md")
        out = check_output(args.output, "-o/--output", (".h5",))
        figure = check_output(args.plot, "--plot") if args.plot else None
        if figure is not None and figure.resolve() == out.resolve():
            raise UsageError("--plot and -o/--output name the same file")
        mc = cfg.map
        case = mc.case()
    note("map", f"{case.name}: {mc.method} map over {mc.x.name} ({len(mc.x.values)}) x {mc.y.name} "
         f"({len(mc.y.values)})" + (f", fixed {mc.fixed}" if mc.fixed else ""), quiet=quiet)
    kw = {"bracket": mc.bracket} if mc.bracket is not None else {}
    m = map_fn(case, method=mc.method, parameters=mc.parameters(), options=mc.options or None, rtol=mc.rtol,
               progress=progress_wanted(quiet), **kw)
    _interrupts.raise_if_interrupted()
    with OutputSet() as files:
        m.save(files.path(out))
        if figure is not None:
            import matplotlib

            matplotlib.use("Agg")
            from ..studies.map_figures import plot_stability_map

            save_figure(plot_stability_map(m, title=case.name), files.path(figure), dpi=150)
        _interrupts.raise_if_interrupted()
    print(m.summary())
    print(f"written to {out.resolve()}")
    if figure is not None:
        print(f"figure: {figure.resolve()}")
    return 0


# ---------------------------------------------------------------------------------------------
# optimize
# ---------------------------------------------------------------------------------------------
def optimize(args) -> int:
    """``whirlrom optimize``: a stability-margin optimisation of the file's case (``[optimize]``).

    The result file is written whatever the outcome (``"status"``: optimal, infeasible or
    failed); the exit status is 0 only for an optimal design that passed its verification.

    Parameters
    ----------
    args : argparse.Namespace
        ``config``, ``output``, ``quiet``.
    """
    from ..design import run_optimize

    quiet = _quiet(args)
    with usage():
        from ..config import load_config

        cfg = load_config(args.config)
        if cfg.optimize is None:
            raise UsageError(f"{args.config}: needs an [optimize] table (design variables, margins); see "
                             "docs/configuration.md")
        out = check_output(args.output, "-o/--output", (".json",))
        opt = cfg.optimize
        case = opt.case()
    a = opt.arguments
    om = a.get("max_operating_speed", case.nominal_rotor_speed)
    names = ", ".join(f"{n} (tied: {spec['tied_to']})" if "tied_to" in spec else n
                      for n, spec in a["variables"].items())
    note("optimize", f"{case.name}: {a.get('objective', 'sum')} of {names}; stable up to "
         f"{a.get('speed_margin', 1.15):g} x {om:.6g} rad/s ({om * 30 / math.pi:.6g} rpm) on the "
         f"{a.get('hub', 'rom')} hub model" + (", then an exact verification sweep" if a.get("verify", True)
                                               else ""), quiet=quiet)
    # the result is published only when the whole run completes (Ctrl-C leaves no file)
    with OutputSet() as files:
        res = run_optimize(case, opt, out=files.path(out), progress=progress_wanted(quiet))
        _interrupts.raise_if_interrupted()
    for name, x in res.parameters.items():
        print(f"{name:24s} {x:.8g}")
    print(f"status {res.status}, objective {res.objective:.8g} (initial {res.initial_objective:.8g})")
    if res.rom_flutter_speed is not None:
        print(f"flutter speed of the optimum (ROM) {res.rom_flutter_speed:.6g} rad/s")
    ver = res.verification
    if ver is not None:
        onset = "none in the swept range" if ver.onset_speed is None else f"{ver.onset_speed:.6g} rad/s"
        print(f"exact verification: {'passed' if ver.passed else 'FAILED'} (least margin "
              f"{ver.min_margin:.3e}, flutter onset {onset})")
    print(f"written to {out.resolve()}")
    if not res.success:
        note("optimize", f"{res.status}: {res.message}")
        return 1
    if ver is not None and not ver.passed:
        note("optimize", "the optimum failed its exact verification (least margin "
             f"{ver.min_margin:.3e} < -{ver.damping_tol:g}); try hub = \"exact\" or a finer n_speeds")
        return 1
    return 0
