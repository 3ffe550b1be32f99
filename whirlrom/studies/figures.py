"""The reference-case comparisons behind the demo and the scripts in ``studies/``.

Each function computes one comparison of the TM-method papers for the reference case and
returns a result object holding the data and a matplotlib figure (not saved, not shown).
"""

from __future__ import annotations

import argparse
import logging
import math
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import reference as ref
from ..transfer_matrix import TransferMatrix

__all__ = [
    "SpectraComparison", "SweepComparison", "spectra_comparison", "sweep_comparison",
    "SWEEP_METHODS", "spectra_script", "sweep_script", "sweep_method_labels",
]

log = logging.getLogger(__name__)

#: Methods of :func:`sweep_comparison` (and of the ``studies/sweep_*.py`` scripts) by default,
#: in drawing order.
SWEEP_METHODS = ("exact", "floquet", "rom", "pk", "g", "cfrf", "houbolt_reed")


@dataclass
class SpectraComparison:
    """Spectra of one blade model at the nominal point from every available path.

    Attributes
    ----------
    blade : str
    spectra : dict of str -> TransferMatrix
        ``'exact'``, ``'pulse'``, and where computed ``'harmonic'``, ``'houbolt_reed'``,
        ``'rom'``.
    errors : dict of str -> float
        Largest per-entry relative error of each source against the exact spectra (entries
        that vanish by symmetry excluded).
    rom : PropellerROM or None
    figure : matplotlib.figure.Figure
    timings : dict of str -> float
        Seconds per stage.
    """

    blade: str
    spectra: dict
    errors: dict
    rom: object
    figure: object
    timings: dict = field(default_factory=dict)


@dataclass
class SweepComparison:
    """Rotor-speed sweeps of one case with several methods.

    Attributes
    ----------
    case : WhirlCase
    sweeps : dict of str -> FlutterSweep
        By method name (methods that failed entirely are absent, see ``errors``).
    errors : dict of str -> str
    figure : matplotlib.figure.Figure
    timings : dict of str -> float
    """

    case: object
    sweeps: dict
    errors: dict
    figure: object
    timings: dict = field(default_factory=dict)


_BLADE_WORDS = {"rigid": "rigid massless blades", "rigid-mass": "rigid blades with mass",
                "flap": "flap-hinged blades"}


def _blade_words(prop) -> str:
    words = _BLADE_WORDS.get(prop.blade_model, f"{prop.blade_model} blades")
    f = getattr(prop.blade, "flap_frequency_hz", None)
    return f"{prop.n_blades} {words}" + (f" ({f:g} Hz non-rotating flap frequency)" if f else "")


def _aero_words(aero) -> str:
    name = getattr(aero, "name", str(aero))
    return {"wagner": "Wagner (unsteady) strip aerodynamics",
            "quasi-steady": "quasi-steady strip aerodynamics"}.get(name, f"{name} aerodynamics")


def sweep_method_labels(propeller) -> dict:
    """Legend names of the sweep methods with the caveats a reader needs for ``propeller``.

    Parameters
    ----------
    propeller : Propeller
        The case's propeller (its blade model decides the Houbolt-Reed caveat).

    Returns
    -------
    dict of str -> str
        Method name -> legend name.
    """
    hr = ("Houbolt-Reed (rigid-blade derivatives: no flap dynamics)" if propeller.blade_model == "flap"
          else "Houbolt-Reed (quasi-steady derivatives)")
    return {"houbolt_reed": hr, "pk": "pk-method (damping approximate away from zero)"}


def _in_plane_error(tm: TransferMatrix, exact: TransferMatrix) -> float:
    err = tm.relative_error(exact.select(inputs=tm.inputs, outputs=tm.outputs))
    rows = [i for i, o in enumerate(err.outputs) if o in ("Fy", "Fz", "My", "Mz")]
    return float(np.max(err.relative[rows]))


def spectra_comparison(
    blade: str = "rigid",
    *,
    n_harmonic: int = 0,
    houbolt_reed: bool = True,
    fit: bool = True,
    entries=(("My", "theta"), ("Mz", "theta"), ("Fy", "theta"), ("Fz", "theta")),
) -> SpectraComparison:
    """Exact, pulse-identified, harmonic, Houbolt-Reed and ROM spectra of the reference
    propeller (Wagner aerodynamics, nominal point), and their amplitude/phase figure.

    Parameters
    ----------
    blade : {'rigid', 'rigid-mass', 'flap'}
    n_harmonic : int
        Frequencies of the harmonic (slow reference) identification, drawn as markers (0:
        none).
    houbolt_reed : bool
        Include the Theodorsen-corrected Houbolt-Reed derivatives.
    fit : bool
        Fit a ROM to the pulse-identified spectra and include it.
    entries : sequence of (output, input)
        Transfer entries drawn.
    """
    from ..identification import Harmonic, identify
    from ..identification.houbolt_reed import houbolt_reed as hr_fn
    from ..plotting import plot_spectra
    from .context import shared_model

    timings = {}
    prop = ref.propeller(blade)
    op = ref.operating_point()
    omega = np.linspace(0.0, 2 * math.pi * ref.BAND_HZ, ref.N_FREQUENCIES)
    t0 = time.perf_counter()
    model = shared_model(prop, "wagner")
    lin = model.linearize(op)
    exact = TransferMatrix(omega, lin.transfer(omega), operating_point=op, provenance={"method": "exact"})
    timings["exact"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    pulse = identify(model, op, omega=omega)
    timings["pulse identification"] = time.perf_counter() - t0
    spectra = {"exact": exact, "pulse": pulse}
    errors = {"pulse": _in_plane_error(pulse, exact)}
    styles = {"exact": None, "pulse": None}
    if n_harmonic:
        # hundreds of seconds of simulated sines: worth waiting for the compiled code if its
        # background build (started by the pulse runs) is still going
        model.compiled_code().wait(timeout=120.0)
        t0 = time.perf_counter()
        w_h = np.linspace(0.0, 2 * math.pi * 80.0, n_harmonic + 1)[1:]
        harm = identify(model, op, excitation=Harmonic(omega=w_h), omega=w_h)
        spectra["harmonic"] = harm
        errors["harmonic"] = _in_plane_error(harm, exact)
        styles["harmonic"] = "markers"
        timings["harmonic identification"] = time.perf_counter() - t0
    if houbolt_reed:
        hr = hr_fn(prop, op, theodorsen=True)
        spectra["houbolt_reed"] = hr.transfer_matrix(omega)
        styles["houbolt_reed"] = None
    rom = None
    if fit:
        from ..rational import fit_rom

        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rom = fit_rom(pulse)
        spectra["rom"] = TransferMatrix(
            omega,
            rom.transfer(omega),
            outputs=rom.outputs,
            inputs=rom.inputs,
            operating_point=op,
            provenance={"method": "rom"},
        )
        errors["rom"] = _in_plane_error(spectra["rom"], exact)
        styles["rom"] = None
        timings["fit"] = time.perf_counter() - t0
    names = {
        "exact": "exact (MBC linearisation)",
        "pulse": "pulse identification",
        "harmonic": "harmonic identification (sampled)",
        "houbolt_reed": ("Houbolt-Reed (Theodorsen; rigid-blade derivatives)" if prop.blade_model == "flap"
                         else "Houbolt-Reed (quasi-steady derivatives, Theodorsen)"),
        "rom": f"ROM ({rom.n_states} states, fitted to the pulse spectra)" if rom is not None else "ROM",
    }
    order = [k for k in ("exact", "pulse", "rom", "houbolt_reed", "harmonic") if k in spectra]
    fig = plot_spectra(
        [spectra[k] for k in order],
        entries=list(entries),
        labels=[names[k] for k in order],
        styles=[styles[k] for k in order],
        reference=0,
        title=(f"Hub transfer spectra of the reference propeller: {_blade_words(prop)},\n"
               f"{_aero_words('wagner')}, {op.rpm:.0f} rpm and {op.airspeed:.0f} m/s "
               "(errors relative to each entry's largest exact magnitude)"),
        figsize=(11.5, 7.6),
    )
    return SpectraComparison(
        blade=blade, spectra=spectra, errors=errors, rom=rom, figure=fig, timings=timings
    )


def sweep_comparison(
    blade: str = "rigid",
    methods=SWEEP_METHODS,
    *,
    n_speeds: int = 12,
    progress: bool = False,
    case=None,
) -> SweepComparison:
    """Rotor-speed sweeps of the reference case with several methods and their frequency and
    damping figure.

    Parameters
    ----------
    blade : {'rigid', 'rigid-mass', 'flap'}
    methods : sequence of str
        Methods of :func:`whirlrom.flutter_sweep`; the identification-based ones share the
        spectra per rotor speed.
    n_speeds : int
        Grid points of the sweep.
    progress : bool
        Progress bars.
    case : WhirlCase, optional
        Overrides the reference case.
    """
    from ..plotting import plot_sweep
    from .methods import get_method, registered_methods
    from .sweep import SweepContext, flutter_sweep

    case = case if case is not None else ref.case(blade, n_speeds=n_speeds)
    ctx = SweepContext(case)
    if any(m in registered_methods() and get_method(m).uses_spectra for m in methods):
        # start the background build of the compiled simulation code now: the methods on the
        # model alone (exact, Floquet) run meanwhile, and the identifications do not start on
        # CasADi's virtual machine (several times slower). Measured, the flap sweep in a fresh
        # process: rom method 20.9 -> 8.0 s, the whole stage 40.6 -> 28.9 s (loaded machine)
        ctx.model.compiled_code()
    sweeps, errors, timings = {}, {}, {}
    for method in methods:
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                sweeps[method] = flutter_sweep(case, method, context=ctx, progress=progress)
        except Exception as exc:  # noqa: BLE001 - one failing method must not lose the others
            log.error("%s sweep failed: %s", method, exc)
            errors[method] = f"{type(exc).__name__}: {exc}"
        timings[method] = time.perf_counter() - t0
    timings.update({f"shared {k}": v for k, v in ctx.timings.items() if k in ("identification", "fit")})
    ordered = [sweeps[m] for m in methods if m in sweeps]
    structure = "pitch/yaw pylon" if hasattr(case.structure, "pivot_distance") else "modal structure"
    title = ("Coupled modes along the rotor-speed sweep at constant advance ratio "
             f"J = {case.advance_ratio:.3f}\n{structure}, {_blade_words(case.propeller)}, "
             f"{_aero_words(case.aero)}")
    labels = sweep_method_labels(case.propeller)
    fig = plot_sweep(ordered, title=title, method_labels=labels) if ordered else None
    return SweepComparison(case=case, sweeps=sweeps, errors=errors, figure=fig, timings=timings)


# --- command-line bodies of the studies/ scripts -------------------------------------------------


def _output_folder(path) -> Path:
    out = Path(path)
    out.mkdir(parents=True, exist_ok=True)
    return out


def spectra_script(
    blade: str,
    argv=None,
    doc: str | None = None,
    *,
    n_harmonic: int | None = None,
    houbolt_reed: bool = True,
) -> dict:
    """Command-line body of ``studies/spectra_<blade>.py``: parse ``argv``, run
    :func:`spectra_comparison`, save ``spectra_<blade>.png`` and print each source's error.

    Options: ``--out DIR`` (default ``study-output``), ``--no-fit`` (skip the ROM), and
    ``--n-harmonic N`` when ``n_harmonic`` is given.

    Parameters
    ----------
    blade : {'rigid', 'rigid-mass', 'flap'}
    argv : sequence of str, optional
        Command-line arguments (default ``sys.argv[1:]``).
    doc : str, optional
        Description shown by ``--help`` (the script's docstring).
    n_harmonic : int, optional
        Default of the ``--n-harmonic`` option (harmonic identification frequencies); None: no
        such option and no harmonic identification.
    houbolt_reed : bool
        Include the Houbolt-Reed spectra.

    Returns
    -------
    dict
        ``'figure'``: path of the saved figure; ``'errors'``: :attr:`SpectraComparison.errors`.
    """
    import matplotlib

    matplotlib.use("Agg")
    parser = argparse.ArgumentParser(description=doc)
    parser.add_argument("--out", default="study-output", help="output folder")
    if n_harmonic is not None:
        parser.add_argument(
            "--n-harmonic", type=int, default=n_harmonic, help="harmonic identification frequencies"
        )
    parser.add_argument("--no-fit", action="store_true", help="skip the ROM")
    args = parser.parse_args(argv)
    out = _output_folder(args.out)
    n_harm = args.n_harmonic if n_harmonic is not None else 0
    sc = spectra_comparison(blade, n_harmonic=n_harm, houbolt_reed=houbolt_reed, fit=not args.no_fit)
    path = out / f"spectra_{blade}.png"
    sc.figure.savefig(path, dpi=130)
    for name, err in sc.errors.items():
        print(f"{name:13s} max in-plane error vs exact: {err:.2e}")
    print(f"figure: {path}")
    return {"figure": path, "errors": sc.errors}


def sweep_script(blade: str, argv=None, doc: str | None = None) -> dict:
    """Command-line body of ``studies/sweep_<blade>.py``: parse ``argv``, run
    :func:`sweep_comparison`, save ``sweep_<blade>.png`` and print each method's flutter onset.

    Options: ``--out DIR`` (default ``study-output``), ``--n-speeds N`` (default 12),
    ``--methods a,b,...`` (default :data:`SWEEP_METHODS`).

    Parameters
    ----------
    blade : {'rigid', 'rigid-mass', 'flap'}
    argv : sequence of str, optional
        Command-line arguments (default ``sys.argv[1:]``).
    doc : str, optional
        Description shown by ``--help`` (the script's docstring).

    Returns
    -------
    dict
        ``'figure'``: path of the saved figure; ``'sweeps'`` and ``'errors'``: those of the
        :class:`SweepComparison`.
    """
    import matplotlib

    matplotlib.use("Agg")
    parser = argparse.ArgumentParser(description=doc)
    parser.add_argument("--out", default="study-output", help="output folder")
    parser.add_argument("--n-speeds", type=int, default=12, help="rotor speeds of the sweep grid")
    parser.add_argument("--methods", default=",".join(SWEEP_METHODS), help="comma-separated methods")
    args = parser.parse_args(argv)
    out = _output_folder(args.out)
    methods = tuple(m.strip() for m in args.methods.split(",") if m.strip())
    cmp_ = sweep_comparison(blade, methods, n_speeds=args.n_speeds, progress=True)
    path = out / f"sweep_{blade}.png"
    cmp_.figure.savefig(path, dpi=130)
    print(f"{'method':13s} {'Omega_F (rad/s)':>16s} {'V_F (m/s)':>10s} {'f_F (Hz)':>9s}  mode")
    for m, sw in cmp_.sweeps.items():
        p = sw.onset
        if p is None:
            print(f"{m:13s} no flutter in the sweep")
        else:
            print(f"{m:13s} {p.rotor_speed:16.4f} {p.airspeed:10.3f} {p.frequency_hz:9.4f}  {p.mode}")
    for m, err in cmp_.errors.items():
        print(f"{m:13s} failed: {err}")
    print(f"figure: {path}")
    return {"figure": path, "sweeps": cmp_.sweeps, "errors": cmp_.errors}
