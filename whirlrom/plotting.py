"""Plots of hub transfer spectra: amplitude and phase against frequency, sources overlaid.

The layout follows the way transfer-matrix whirl-flutter studies present identified spectra:
one column per transfer entry (e.g. ``My/theta``), amplitude on top, phase below, frequency in
Hz on a shared axis, and the methods being compared (exact linearisation, pulse
identification, harmonic samples, quasi-steady derivatives, a fitted ROM) overlaid with
distinct colours *and* line styles so that the figure also reads in grey scale. Sampled
references such as harmonic identification points are drawn as open markers.

The functions build a :class:`matplotlib.figure.Figure` without pyplot (no global figure
registry, nothing shown or saved). To display with pyplot, create the figure there and pass
it: ``plot_spectra(tm, fig=plt.figure())``.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MultipleLocator

from . import _validation as v
from .labels import HUB_DOFS, HUB_LOADS, entry_unit
from .transfer_matrix import TransferMatrix

__all__ = ["plot_spectra", "plot_sweep", "spectra_label", "DEFAULT_ENTRIES"]

logger = logging.getLogger(__name__)

DEFAULT_ENTRIES: tuple[tuple[str, str], ...] = (
    ("My", "theta"),
    ("Mz", "theta"),
    ("Fy", "theta"),
    ("Fz", "theta"),
)
"""Entries plotted by default (the in-plane response to hub pitch), where available."""

_LINESTYLES = ("-", "--", ":", "-.", (0, (5, 1.5, 1, 1.5, 1, 1.5)), (0, (1, 2.5)), (0, (8, 3)))
_MARKERS = ("o", "s", "^", "D", "v", "x", "+")
_MAGNITUDES = ("linear", "log", "db")
_PHASE_UNITS = ("deg", "rad")

_TEX_OUTPUT = {"Fx": "F_x", "Fy": "F_y", "Fz": "F_z", "Mx": "M_x", "My": "M_y", "Mz": "M_z"}
_TEX_INPUT = {"x": "x", "y": "y", "z": "z", "phi": r"\phi", "theta": r"\theta", "psi": r"\psi"}


def _entry_name(output: str, inp: str, pretty: bool) -> str:
    if pretty:
        return f"{_TEX_OUTPUT[output]}/{_TEX_INPUT[inp]}"
    return f"{output}/{inp}"


def _amp_label(output: str, inp: str, magnitude: str, pretty: bool) -> str:
    name = _entry_name(output, inp, pretty)
    unit = entry_unit(output, inp)
    core = f"$|{name}|$" if pretty else f"|{name}|"
    if magnitude == "db":
        return f"{core} [dB re 1 {unit}]"
    return f"{core} [{unit}]"


def _phase_label(output: str, inp: str, phase_unit: str, pretty: bool) -> str:
    name = _entry_name(output, inp, pretty)
    core = rf"$\angle\,({name})$" if pretty else f"phase({name})"
    return f"{core} [{phase_unit}]"


def _sources(tm_or_list, labels) -> tuple[list[TransferMatrix], list[str]]:
    if isinstance(tm_or_list, TransferMatrix):
        tms, names = [tm_or_list], None
    elif isinstance(tm_or_list, Mapping):
        tms, names = list(tm_or_list.values()), [str(k) for k in tm_or_list]
    elif isinstance(tm_or_list, Sequence) and not isinstance(tm_or_list, str):
        tms, names = list(tm_or_list), None
    else:
        raise TypeError(
            "tm_or_list must be a TransferMatrix, a sequence of them or a mapping name -> "
            f"TransferMatrix, got {type(tm_or_list).__name__}"
        )
    if not tms:
        raise ValueError("tm_or_list must contain at least one TransferMatrix, got none")
    for k, tm in enumerate(tms):
        if not isinstance(tm, TransferMatrix):
            raise TypeError(f"tm_or_list[{k}] must be a TransferMatrix, got {type(tm).__name__}")
    if labels is not None:
        if isinstance(labels, str):
            labels = [labels]
        labels = [str(s) for s in labels]
        if len(labels) != len(tms):
            raise ValueError(
                f"labels must name each of the {len(tms)} source(s), got {len(labels)}: {labels}"
            )
        names = labels
    if names is None:
        names = []
        for k, tm in enumerate(tms):
            p = tm.provenance
            names.append(str(p.get("label") or p.get("method") or f"source {k + 1}"))
    return tms, names


def _entries(entries, tms) -> list[tuple[str, str]]:
    def available(e):
        return any(e[0] in tm.outputs and e[1] in tm.inputs for tm in tms)

    if entries is None:
        chosen = [e for e in DEFAULT_ENTRIES if available(e)]
        if not chosen:
            chosen = [(o, i) for o in tms[0].outputs for i in tms[0].inputs]
        return chosen
    if isinstance(entries, tuple) and len(entries) == 2 and all(isinstance(s, str) for s in entries):
        entries = [entries]  # a single (output, input) pair
    out = []
    for e in entries:
        if not (isinstance(e, Sequence) and not isinstance(e, str) and len(e) == 2):
            raise TypeError(f"entries: each entry must be an (output, input) label pair, got {e!r}")
        o, i = e
        if o not in HUB_LOADS or i not in HUB_DOFS:
            raise ValueError(
                f"entries: unknown entry {tuple(e)!r}; outputs are {HUB_LOADS}, inputs {HUB_DOFS}"
            )
        if not available((o, i)):
            raise ValueError(f"entries: no source has entry {o}/{i}")
        out.append((o, i))
    if not out:
        raise ValueError("entries must name at least one (output, input) pair")
    return out


def _styles(styles, n: int) -> list[dict[str, Any]]:
    if styles is None:
        styles = [None] * n
    elif isinstance(styles, str | Mapping):
        styles = [styles] * n
    styles = list(styles)
    if len(styles) != n:
        raise ValueError(f"styles must give one style per source ({n}), got {len(styles)}")
    out = []
    n_lines = n_markers = 0
    for k, s in enumerate(styles):
        base: dict[str, Any] = {"color": f"C{k % 10}"}
        if s == "markers" or (isinstance(s, Mapping) and _is_marker_only(s)):
            base.update(
                marker=_MARKERS[n_markers % len(_MARKERS)],
                linestyle="none",
                markersize=4.0,
                markerfacecolor="none",
                markeredgewidth=1.0,
            )
            n_markers += 1
        elif s is None or s == "line" or isinstance(s, Mapping):
            base.update(linestyle=_LINESTYLES[n_lines % len(_LINESTYLES)], linewidth=1.3)
            n_lines += 1
        else:
            raise TypeError(
                f"styles[{k}] must be None, 'line', 'markers' or a dict of Line2D properties, got {s!r}"
            )
        if isinstance(s, Mapping):
            base.update(s)
        out.append(base)
    return out


def _is_marker_only(style: Mapping) -> bool:
    ls = style.get("linestyle", style.get("ls"))
    return style.get("marker") not in (None, "", "None", "none") and ls in ("none", "None", "", " ")


def _break_wraps(f: np.ndarray, ph: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
    # A wrapped phase jumps by about one period; insert a NaN there so that the line is cut
    # instead of drawing a vertical stroke across the axis.
    jumps = np.flatnonzero(np.abs(np.diff(ph)) > 0.5 * period)
    if jumps.size == 0:
        return f, ph
    return np.insert(f, jumps + 1, np.nan), np.insert(ph, jumps + 1, np.nan)


def _reference_index(reference, names) -> int | None:
    if reference is None:
        return None
    if isinstance(reference, bool) or not isinstance(reference, int | str):
        raise TypeError(f"reference must be a source position (int) or legend name (str), got {reference!r}")
    if isinstance(reference, str):
        if reference not in names:
            raise ValueError(f"reference {reference!r} is not a source; sources are {names}")
        return names.index(reference)
    if not 0 <= reference < len(names):
        raise ValueError(f"reference must be a source position 0..{len(names) - 1}, got {reference}")
    return reference


def _continuous_phase(f, ph, amp, first, sampled):
    """Unwrapped phase (rad) shifted by whole turns: the column's first source so that its
    median lies in (-pi, pi], the others (and sampled sources point by point) onto it.
    Returns the phase and the column's first ``(f, phase)``."""
    tau = 2.0 * np.pi
    if first is None:
        cont = np.unwrap(ph) if not sampled else ph
        cont = cont - tau * np.round(np.median(cont) / tau)
        return cont, (f, cont)
    f0, p0 = first
    target = np.interp(f, f0, p0)  # the first source's phase at these frequencies
    if sampled:  # samples may be far apart: each one the turn closest to the first source
        return ph + tau * np.round((target - ph) / tau), first
    cont = np.unwrap(ph)
    inside = (f >= f0.min()) & (f <= f0.max())
    w = amp[inside] if np.any(inside) else np.ones(0)
    if not np.any(inside) or not np.any(w > 0):
        return cont - tau * np.round(np.median(cont) / tau), first
    d = np.average(target[inside] - cont[inside], weights=w)
    return cont + tau * np.round(d / tau), first


def _draw_error(ax, ref: TransferMatrix, out: str, inp: str, f, h, style, name) -> None:
    """Error of one source against the reference in one column (reference interpolated)."""
    r = ref.select(outputs=(out,), inputs=(inp,))
    lo, hi = float(r.f_hz[0]), float(r.f_hz[-1])
    keep = (f >= lo) & (f <= hi)
    if not np.any(keep):
        return
    try:
        h_ref = r.at(2.0 * np.pi * f[keep])[:, 0, 0]
    except ValueError:  # windowed reference spectra cannot be interpolated
        return
    scale = float(np.max(np.abs(r.H[:, 0, 0])))
    err = np.abs(h[keep] - h_ref) / (scale if scale > 0 else 1.0)
    err = np.where(err > 0, err, np.nan)
    ax.plot(f[keep], err, label=name, **style)


def _mark_per_rev(tms, axs, x_lo, x_hi) -> None:
    """A vertical line at the rotor frequency of the sources' common operating point."""
    speeds = {round(tm.operating_point.rotor_speed, 9) for tm in tms if tm.operating_point is not None}
    if len(speeds) != 1:
        return
    f_rev = next(iter(speeds)) / (2.0 * np.pi)
    if not x_lo <= f_rev <= x_hi:
        return
    for ax in axs.ravel():
        ax.axvline(f_rev, color="0.5", linestyle=(0, (4, 3)), linewidth=0.8, zorder=0)
    for ax in axs[0]:
        ax.annotate("1/rev", (f_rev, 1.0), xycoords=("data", "axes fraction"), xytext=(3, -3),
                    textcoords="offset points", ha="left", va="top", fontsize="small", color="0.4")


def spectra_label(tm: TransferMatrix, name: str | None = None) -> str:
    """A legend name that says what a spectrum is: its method, blade model and operating
    point (from the provenance), after ``name`` (e.g. the file it was read from).

    Parameters
    ----------
    tm : TransferMatrix
        The spectra.
    name : str, optional
        Short name to lead with.

    Returns
    -------
    str
        E.g. ``'rom_flap: pulse identification, flap blades, 1380 rpm, 100 m/s'``.
    """
    if not isinstance(tm, TransferMatrix):
        raise TypeError(f"tm must be a TransferMatrix, got {type(tm).__name__}")
    p = tm.provenance
    method = p.get("label") or p.get("method")
    words = {"pulse": "pulse identification", "harmonic": "harmonic identification",
             "exact": "exact linearisation", "PropellerROM.transfer": "ROM",
             "houbolt_reed": "Houbolt-Reed derivatives"}
    parts = [words.get(str(method), str(method))] if method else []
    blade = p.get("blade_model")
    if blade:
        parts.append(f"{blade} blades")
    if p.get("aero"):
        parts.append(str(p.get("aero")))
    op = tm.operating_point
    if op is not None:
        parts.append(f"{op.rpm:.0f} rpm, {op.airspeed:.0f} m/s")
    if tm.abscissa:
        parts.append(f"at s = {tm.abscissa:g} + i omega")
    text = ", ".join(parts) or "spectra"
    return f"{name}: {text}" if name else text


def plot_spectra(
    tm_or_list,
    entries: Sequence[tuple[str, str]] | None = None,
    labels: Sequence[str] | None = None,
    styles: Sequence[Mapping[str, Any] | str | None] | None = None,
    f_max_hz: float | None = None,
    magnitude: str = "linear",
    phase_unit: str = "deg",
    fig: Figure | None = None,
    *,
    f_min_hz: float | None = None,
    unwrap: bool | None = None,
    figsize: tuple[float, float] | None = None,
    title: str | None = None,
    legend: bool = True,
    pretty_labels: bool = True,
    reference: int | str | None = None,
    per_rev: bool = True,
) -> Figure:
    """Amplitude and phase of transfer entries against frequency, several sources overlaid.

    Parameters
    ----------
    tm_or_list : TransferMatrix, sequence of TransferMatrix, or mapping name -> TransferMatrix
        The sources (e.g. exact, pulse-identified, harmonic samples, ROM).
    entries : sequence of (str, str), optional
        ``(output, input)`` label pairs, one column each, e.g. ``[("My", "theta")]``.
        Default: ``My/theta, Mz/theta, Fy/theta, Fz/theta`` where available, else all
        entries of the first source. A source lacking an entry is left out of that column.
    labels : sequence of str, optional
        Legend names, one per source. Default: the mapping keys, else each source's
        provenance ``"label"`` or ``"method"``, else ``"source k"``.
    styles : sequence of (dict, 'line', 'markers' or None), optional
        Per source: ``None`` or ``'line'`` for the next default line style (solid, dashed,
        dotted, dash-dot, ...), ``'markers'`` for open markers only (sampled references such
        as harmonic identification points), or a dict of matplotlib ``Line2D`` properties
        merged onto the default (``{"marker": "o", "linestyle": "none"}`` is marker-only).
        Colours follow the ``C0, C1, ...`` cycle unless given.
    f_max_hz : float, optional
        Upper frequency limit, Hz (data above it are not drawn). Default: the largest
        sampled frequency.
    magnitude : {'linear', 'log', 'db'}
        Amplitude axis: ``|H|`` on a linear or logarithmic scale, or ``20 log10 |H|`` in dB
        relative to one unit of the entry.
    phase_unit : {'deg', 'rad'}
        Unit of the phase axis.
    fig : matplotlib.figure.Figure, optional
        Figure to draw into (its current content is cleared). Default: a new figure.
    f_min_hz : float, optional
        Lower frequency limit, Hz. Default: the smallest sampled frequency.
    unwrap : bool, optional
        Phase display. Default (None): continuous, each source unwrapped along frequency and
        shifted by whole turns, the first source so that its median lies in (-180, 180] deg,
        the others onto the first (so that +175 and -175 deg lie 10 deg apart, and the
        sources agree where their spectra do; sampled sources point by point). ``False``:
        wrapped into (-180, 180] deg, lines cut at the jumps. ``True``: plain
        ``numpy.unwrap`` of each source.
    figsize : (float, float), optional
        Figure size in inches for a new figure. Default: 2.8 in per column by 4.8 in.
    title : str, optional
        Figure title.
    legend : bool
        Draw a legend of the source names above the axes.
    pretty_labels : bool
        Mathtext labels (``|M_y/θ|``); ``False`` gives plain ``|My/theta|``.
    reference : int or str, optional
        A source (its position, or its legend name) to measure the others against: a third
        row shows each other source's error ``|H - H_ref| / max |H_ref|`` (the entry's largest
        reference magnitude in the band), on a logarithmic axis; the reference is interpolated
        onto each source's frequencies.
    per_rev : bool
        Mark the rotor frequency (1/rev) of the sources' operating point with a vertical line
        (when they share one).

    Returns
    -------
    matplotlib.figure.Figure
        With ``2 * n_entries`` axes (``3 * n_entries`` with ``reference``): ``fig.axes[:n]``
        amplitudes, ``fig.axes[n:2n]`` phases, ``fig.axes[2n:]`` errors (column order as
        ``entries``). Not shown, not saved.
    """
    tms, names = _sources(tm_or_list, labels)
    cols = _entries(entries, tms)
    line_styles = _styles(styles, len(tms))
    v.choice("magnitude", magnitude, _MAGNITUDES)
    v.choice("phase_unit", phase_unit, _PHASE_UNITS)
    f_lo = None if f_min_hz is None else v.real_scalar("f_min_hz", f_min_hz)
    f_hi = None if f_max_hz is None else v.real_scalar("f_max_hz", f_max_hz)
    if f_lo is not None and f_hi is not None and f_hi <= f_lo:
        raise ValueError(f"f_max_hz must be > f_min_hz ({f_lo}), got {f_hi}")
    if fig is not None and not isinstance(fig, Figure):
        raise TypeError(f"fig must be a matplotlib Figure, got {type(fig).__name__}")
    if unwrap is not None and not isinstance(unwrap, bool | np.bool_):
        raise TypeError(f"unwrap must be None, True or False, got {unwrap!r}")
    ref_k = _reference_index(reference, names)

    n = len(cols)
    rows = 2 if ref_k is None else 3
    if fig is None:
        size = figsize or (max(3.4, 2.8 * n + 0.4), 4.8 + 2.0 * (rows - 2))
        fig = Figure(figsize=size, layout="constrained")
    else:
        fig.clear()
        fig.set_layout_engine("constrained")
    axs = fig.subplots(rows, n, sharex="col", squeeze=False)
    period = 360.0 if phase_unit == "deg" else 2.0 * np.pi

    data_lo = min(float(tm.f_hz[0]) for tm in tms)
    data_hi = max(float(tm.f_hz[-1]) for tm in tms)
    x_lo = data_lo if f_lo is None else f_lo
    x_hi = data_hi if f_hi is None else f_hi

    handles: dict[int, Any] = {}
    for c, (out, inp) in enumerate(cols):
        ax_a, ax_p = axs[0, c], axs[1, c]
        first_phase = None  # (f, phase in rad) of the first source drawn in this column
        for k, tm in enumerate(tms):
            if out not in tm.outputs or inp not in tm.inputs:
                continue
            f = np.asarray(tm.f_hz)
            h = np.asarray(tm.entry(out, inp))
            keep = np.ones(f.size, bool)
            if f_lo is not None:
                keep &= f >= f_lo
            if f_hi is not None:
                keep &= f <= f_hi
            f, h = f[keep], h[keep]
            if f.size == 0:
                continue
            amp = np.abs(h)
            if magnitude == "db":
                with np.errstate(divide="ignore"):
                    amp = 20.0 * np.log10(amp)
                amp[~np.isfinite(amp)] = np.nan
            elif magnitude == "log":
                amp = np.where(amp > 0, amp, np.nan)
            style = line_styles[k]
            sampled = style.get("linestyle") in ("none", "None", "", " ")
            ph = np.angle(h)
            if unwrap:
                ph = np.unwrap(ph)
            elif unwrap is None:
                ph, first_phase = _continuous_phase(f, ph, np.abs(h), first_phase, sampled)
            if phase_unit == "deg":
                ph = np.degrees(ph)
            (line,) = ax_a.plot(f, amp, label=names[k], **style)
            handles.setdefault(k, line)
            fp, php = (f, ph) if unwrap is not False or sampled else _break_wraps(f, ph, period)
            ax_p.plot(fp, php, label=names[k], **style)
            if ref_k is not None and k != ref_k and out in tms[ref_k].outputs and inp in tms[ref_k].inputs:
                _draw_error(axs[2, c], tms[ref_k], out, inp, f, h, style, names[k])
        ax_a.set_ylabel(_amp_label(out, inp, magnitude, pretty_labels))
        ax_p.set_ylabel(_phase_label(out, inp, phase_unit, pretty_labels))
        axs[-1, c].set_xlabel("Frequency [Hz]")
        if ref_k is not None:
            ax_e = axs[2, c]
            ax_e.set_yscale("log")
            ax_e.set_ylabel(f"error vs {names[ref_k].split(' (')[0]} [-]" if c == 0 else "error [-]")
            ax_e.grid(True, linewidth=0.5, alpha=0.4)
            ax_e.tick_params(direction="in", top=True, right=True, which="both")
            ax_p.tick_params(labelbottom=False)
        if magnitude == "log":
            ax_a.set_yscale("log")
        elif magnitude == "linear":
            ax_a.set_ylim(bottom=0.0)
        ax_p.set_xlim(x_lo, x_hi)
        if phase_unit == "deg":
            if unwrap is False:
                ax_p.set_ylim(-180.0, 180.0)
                ax_p.yaxis.set_major_locator(MultipleLocator(90.0))
            else:
                # round tick steps (5, 10, 15, 30, 45, 90, 180 deg ...): about six ticks
                lo, hi = ax_p.get_ylim()
                want = (hi - lo) / 6.0
                step = next((d for d in (5.0, 10.0, 15.0, 30.0, 45.0, 90.0, 180.0, 360.0) if d >= want),
                            360.0 * np.ceil(want / 360.0))
                ax_p.yaxis.set_major_locator(MultipleLocator(step))
        elif unwrap is False:
            ax_p.set_ylim(-np.pi, np.pi)
        for ax in (ax_a, ax_p):
            ax.grid(True, linewidth=0.5, alpha=0.4)
            ax.tick_params(direction="in", top=True, right=True, which="both")
        ax_a.tick_params(labelbottom=False)
    if per_rev:
        _mark_per_rev(tms, axs, x_lo, x_hi)
    if legend and handles:
        order = sorted(handles)
        # above the axes; below them when a title takes the top (constrained layout does not
        # stack a suptitle and an outside legend)
        loc = "outside lower center" if title is not None else "outside upper center"
        fig.legend(
            [handles[k] for k in order],
            [names[k] for k in order],
            loc=loc,
            # as many columns as the names fit in the figure's width (about 12 characters per inch)
            ncol=max(1, min(len(order), 5, int(12 * fig.get_figwidth()
                                               // max(len(names[k]) + 6 for k in order)))),
            frameon=False,
        )
    if title is not None:
        fig.suptitle(title)
    return fig


# ---------------------------------------------------------------------------------------------
# rotor-speed sweeps
# ---------------------------------------------------------------------------------------------
_METHOD_NAMES = {
    "rom": "ROM eigenproblem", "pk": "pk-method", "g": "g-method", "cfrf": "cFRF fit",
    "exact": "exact linearisation", "floquet": "Floquet", "houbolt_reed": "Houbolt-Reed",
}
_TIME_DOMAIN = ("exact", "floquet")
# a column of its own for the propeller (blade) modes when they reach this many times the
# structural modes' highest frequency: the whirl branches (a few Hz) stay readable
_SPLIT_RATIO = 3.0
_FLUTTER_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*", "h", "<", ">")


def _mode_kind(label: str) -> str:
    from .coupling.mode_names import is_propeller_label

    return "propeller" if is_propeller_label(label) else "structural"


def _speed_ratio(sweeps) -> float | None:
    """``V / Omega`` shared by every point of every sweep (constant advance ratio), else None."""
    ratios = []
    for sw in sweeps:
        om = np.asarray(sw.rotor_speeds, float)
        V = np.asarray(sw.airspeeds, float)
        ok = om > 0
        ratios.append(V[ok] / om[ok])
    r = np.concatenate(ratios) if ratios else np.zeros(0)
    if r.size == 0 or not np.all(np.isfinite(r)) or r.max() <= 0:
        return None
    if np.ptp(r) > 1e-9 * r.max():
        logger.info("plot_sweep: the airspeed does not follow the rotor speed linearly; no airspeed axis")
        return None
    return float(np.median(r))


def _add_speed_axes(ax, x: str, ratio: float | None) -> None:
    """Secondary abscissas on top of ``ax``: rpm, and the airspeed (or the rotor speed)."""
    rpm = 30.0 / np.pi
    if x == "rotor_speed":
        sec = ax.secondary_xaxis("top", functions=(lambda om: om * rpm, lambda n: n / rpm))
        sec.set_xlabel("rotor speed [rpm]")
        if ratio is not None:
            sec2 = ax.secondary_xaxis("top", functions=(lambda om: om * ratio, lambda V: V / ratio))
            sec2.spines["top"].set_position(("outward", 34))
            sec2.set_xlabel("airspeed $V$ [m/s]")
    else:
        sec = ax.secondary_xaxis("top", functions=(lambda V: V / ratio * rpm, lambda n: n / rpm * ratio))
        sec.set_xlabel("rotor speed [rpm]")
    for a in (sec,):
        a.tick_params(direction="in")


def _flutter_label(p) -> str:
    return (f"{_METHOD_NAMES.get(p.method, p.method)}: {p.rotor_speed:.2f} rad/s "
            f"({p.rotor_speed_rpm:.0f} rpm), {p.airspeed:.1f} m/s, {p.frequency_hz:.3f} Hz")


def plot_sweep(sweeps, modes=None, *, fig: Figure | None = None, x: str = "rotor_speed",
               figsize=None, title: str | None = None, legend: bool = True,
               method_labels: Mapping[str, str] | None = None, split: bool | None = None,
               per_rev: bool = True) -> Figure:
    """Frequency and damping of tracked modes against rotor speed, methods overlaid.

    The layout of the frequency/damping figures of whirl-flutter studies: frequency (Hz) on
    top, damping ratio below, against rotor speed (rad/s) or airspeed (m/s), with the rotor
    speed in rpm and the airspeed (constant advance ratio) as secondary axes on top.
    Frequency-domain methods (ROM eigenproblem, pk, g, cFRF, Houbolt-Reed) are drawn as lines,
    the time-domain references (exact coupled linearisation, Floquet) as open markers. The
    structural (whirl) modes and the propeller (blade) modes get columns of their own when
    the blade modes reach :data:`_SPLIT_RATIO` times the whirl frequencies, so that the whirl
    branches keep a readable scale. Each flutter onset is marked on the zero-damping line with
    its method's symbol (symbols of nearly equal speeds are stacked above the line, the speed
    itself is the mark's abscissa) and listed with its value in the legend; the 1/rev line
    ``f = Omega / 2 pi`` is drawn where it falls inside a frequency panel.

    Parameters
    ----------
    sweeps : FlutterSweep or sequence of FlutterSweep
        Results of :func:`whirlrom.flutter_sweep` (one per method).
    modes : sequence of str, optional
        Mode names to draw (default: every mode tracked by any sweep).
    fig : matplotlib.figure.Figure, optional
        Figure to draw into (default: a new one, not registered with pyplot).
    x : {'rotor_speed', 'airspeed'}
        Abscissa: rotor speed in rad/s or airspeed in m/s.
    figsize : tuple of float, optional
        Figure size in inches.
    title : str, optional
        Figure title (a sentence; default none).
    legend : bool
        Draw the legends (modes, methods, flutter onsets with their values).
    method_labels : mapping of str to str, optional
        Legend name of a method (e.g. ``{"houbolt_reed": "Houbolt-Reed (rigid-blade
        derivatives)"}`` to state a caveat); default names otherwise.
    split : bool, optional
        Separate columns for structural and propeller modes; default: automatic (see above).
    per_rev : bool
        Draw the 1/rev line in the frequency panels.

    Returns
    -------
    matplotlib.figure.Figure
        Axes: ``fig.axes[:2]`` frequency and damping of the structural modes, then (split) those
        of the propeller modes, then the secondary axes.
    """
    v.choice("x", x, ("rotor_speed", "airspeed"))
    from .studies.sweep import FlutterSweep

    if isinstance(sweeps, FlutterSweep):
        sweeps = [sweeps]
    if isinstance(sweeps, str) or not isinstance(sweeps, Sequence):
        raise TypeError(f"sweeps must be a FlutterSweep or a sequence of them, got {type(sweeps).__name__}")
    sweeps = list(sweeps)
    if not sweeps:
        raise ValueError("sweeps must hold at least one FlutterSweep")
    for k, sw in enumerate(sweeps):
        if not isinstance(sw, FlutterSweep):
            raise TypeError(f"sweeps[{k}] must be a FlutterSweep, got {type(sw).__name__}")
    if method_labels is not None and not isinstance(method_labels, Mapping):
        raise TypeError(f"method_labels must be a mapping method -> legend name, got {method_labels!r}")
    names = {**_METHOD_NAMES, **dict(method_labels or {})}
    all_modes = list(dict.fromkeys(lab for sw in sweeps for lab in sw.labels))
    modes = all_modes if modes is None else [str(m) for m in modes]
    ratio = _speed_ratio(sweeps)
    if x == "airspeed" and ratio is None:
        raise ValueError("x='airspeed' needs sweeps whose airspeed follows the rotor speed "
                         "(constant advance ratio)")

    def fmax(kind):
        vals = [np.nanmax(sw.frequency_hz[:, j]) for sw in sweeps for j, lab in enumerate(sw.labels)
                if lab in modes and _mode_kind(lab) == kind and np.any(np.isfinite(sw.frequency_hz[:, j]))]
        return max(vals) if vals else 0.0

    f_struct, f_prop = fmax("structural"), fmax("propeller")
    if split is None:
        split = f_struct > 0 and f_prop > _SPLIT_RATIO * f_struct
    kinds = ("structural", "propeller") if split else ("all",)
    ncol = len(kinds)
    fig = fig if fig is not None else Figure(figsize=figsize or (7.2 + 4.6 * (ncol - 1) + 3.4, 8.2),
                                             layout="constrained")
    axs = fig.subplots(2, ncol, sharex=True, squeeze=False)
    colours = {m: f"C{i % 10}" for i, m in enumerate(all_modes)}

    def column(label):
        return 0 if not split or _mode_kind(label) == "structural" else 1

    line_i = 0
    styles = {}
    for sw in sweeps:
        if sw.method in _TIME_DOMAIN:
            marker = _MARKERS[_TIME_DOMAIN.index(sw.method) % len(_MARKERS)]
            styles[sw.method] = {"linestyle": "none", "marker": marker, "markerfacecolor": "none",
                                 "markersize": 6}
        else:
            styles[sw.method] = {"linestyle": _LINESTYLES[line_i % len(_LINESTYLES)], "linewidth": 1.4}
            line_i += 1
        xs = sw.rotor_speeds if x == "rotor_speed" else sw.airspeeds
        for j, lab in enumerate(sw.labels):
            if lab not in modes:
                continue
            c = column(lab)
            kw = dict(styles[sw.method], color=colours[lab])
            axs[0, c].plot(xs, sw.frequency_hz[:, j], **kw)
            axs[1, c].plot(xs, sw.damping_ratio[:, j], **kw)

    # flutter onsets: the method's symbol on the zero line, stacked where speeds nearly agree
    onsets = [p for sw in sweeps for p in sw.flutter_points if p.onset and p.mode in modes]
    fl_marker = {sw.method: _FLUTTER_MARKERS[k % len(_FLUTTER_MARKERS)] for k, sw in enumerate(sweeps)}
    x_all = np.concatenate([np.asarray(sw.rotor_speeds if x == "rotor_speed" else sw.airspeeds)
                            for sw in sweeps])
    span = float(np.nanmax(x_all) - np.nanmin(x_all)) or 1.0
    from matplotlib.transforms import offset_copy

    clusters: list[list] = []  # onsets of one column within 1.5 % of the abscissa span
    for p in sorted(onsets, key=lambda q: q.rotor_speed):
        px = p.rotor_speed if x == "rotor_speed" else p.airspeed
        c = column(p.mode)
        if clusters and clusters[-1][0] == c and px - clusters[-1][-1][0] <= 0.004 * span:
            clusters[-1].append((px, p))
        else:
            clusters.append([c, (px, p)])
    centres = [(c, np.mean([m[0] for m in members])) for c, *members in clusters]

    def side(i):
        """Text alignment of cluster i: away from a neighbour within 10 % of the span."""
        c, xc = centres[i]
        left = i > 0 and centres[i - 1][0] == c and xc - centres[i - 1][1] < 0.1 * span
        right = i + 1 < len(centres) and centres[i + 1][0] == c and centres[i + 1][1] - xc < 0.1 * span
        return "left" if left and not right else ("right" if right and not left else "center")

    for i, (c, *members) in enumerate(clusters):
        ax_d, ax_f = axs[1, c], axs[0, c]
        for level, (px, p) in enumerate(members):
            tr = offset_copy(ax_d.transData, fig=fig, x=0.0, y=7.0 * level, units="points")
            ax_d.plot([px], [0.0], linestyle="none", marker=fl_marker[p.method], markersize=5.5,
                      markerfacecolor="k", markeredgecolor="w", markeredgewidth=0.6, transform=tr, zorder=5)
        xs_c = np.array([m[0] for m in members])
        fs_c = np.array([m[1].frequency_hz for m in members])
        ax_f.plot([np.mean(xs_c)], [np.mean(fs_c)], linestyle="none", marker="o", markersize=9,
                  markerfacecolor="none", markeredgecolor="k", markeredgewidth=1.0, zorder=5)
        unit = "rad/s" if x == "rotor_speed" else "m/s"
        who = (f"{len(members)} methods" if len(members) > 1
               else _METHOD_NAMES.get(members[0][1].method, members[0][1].method))
        same = np.ptp(xs_c) <= 1e-3 * abs(xs_c.mean())
        text = (f"{xs_c.mean():.2f} {unit}" if same else f"{xs_c.min():.2f}-{xs_c.max():.2f} {unit}")
        text += f"\n({who})"
        ha = side(i)
        dx = {"left": 5.0, "right": -5.0, "center": 0.0}[ha]
        tr = offset_copy(ax_d.transData, fig=fig, x=dx, y=7.0 * len(members) + 1.0, units="points")
        ax_d.text(xs_c.mean(), 0.0, text, transform=tr, fontsize="x-small", ha=ha, va="bottom",
                  color="0.15", zorder=6, linespacing=1.1,
                  bbox={"boxstyle": "round,pad=0.15", "facecolor": "white", "edgecolor": "none",
                        "alpha": 0.8})
    titles = {"structural": "structural (whirl) modes", "propeller": "blade and propeller modes",
              "all": None}
    for c, kind in enumerate(kinds):
        ax_f, ax_d = axs[0, c], axs[1, c]
        if per_rev:
            lo, hi = ax_f.get_ylim()
            xl = ax_f.get_xlim()
            xx = np.linspace(*xl, 50)
            om = xx if x == "rotor_speed" else xx / ratio
            ax_f.plot(xx, om / (2 * np.pi), color="0.55", linestyle=(0, (4, 3)), linewidth=0.9, zorder=0)
            f_rev = om / (2 * np.pi)
            inside = (f_rev > lo) & (f_rev < hi)
            if np.any(inside):
                k = int(np.flatnonzero(inside)[-1 if inside[-1] else len(np.flatnonzero(inside)) // 2])
                ax_f.annotate("1/rev", (xx[k], f_rev[k]), xytext=(-4, 4), textcoords="offset points",
                              ha="right", va="bottom", fontsize="small", color="0.4")
            ax_f.set_ylim(lo, hi)
            ax_f.set_xlim(*xl)
        ax_d.axhline(0.0, color="0.3", linewidth=0.8)
        ax_f.set_ylabel("frequency [Hz]")
        ax_d.set_ylabel(r"damping ratio $\zeta$ [-]")
        ax_d.set_xlabel("rotor speed $\\Omega$ [rad/s]" if x == "rotor_speed" else "airspeed $V$ [m/s]")
        if titles[kind]:
            ax_f.set_title(titles[kind], fontsize="medium")
        for ax in (ax_f, ax_d):
            ax.grid(True, alpha=0.3)
            ax.tick_params(direction="in", right=True)
        _add_speed_axes(ax_f, x, ratio)
    if legend:
        from matplotlib.lines import Line2D

        handles = [Line2D([], [], color=colours[m], linewidth=2) for m in modes]
        # a propeller mode that some methods with propeller modes do not show (e.g. the
        # collective flap on a pitch/yaw pylon: the hub does not move) says which do
        with_prop = [sw for sw in sweeps if any(_mode_kind(lab) == "propeller" for lab in sw.labels)]
        labels = []
        for m in modes:
            have = [sw.method for sw in with_prop if m in sw.labels]
            partial = _mode_kind(m) == "propeller" and len(with_prop) > 1 and 0 < len(have) < len(with_prop)
            labels.append(f"{m} ({', '.join(_METHOD_NAMES.get(h, h) for h in have)} only)" if partial else m)
        for sw in sweeps:
            st = styles[sw.method]
            handles.append(Line2D([], [], color="k", **{k: val for k, val in st.items() if k != "color"}))
            labels.append(names.get(sw.method, sw.method))
        # below the panels, so that the title keeps the top of the figure
        fig.legend(handles, labels, loc="outside lower center", fontsize="small", frameon=False,
                   ncol=min(3, len(handles)), title="modes and methods", title_fontsize="small")
        if onsets:
            fh = [Line2D([], [], linestyle="none", marker=fl_marker[p.method], markerfacecolor="k",
                         markeredgecolor="w", color="k") for p in onsets]
            modes_fl = sorted({p.mode for p in onsets})
            one = len(modes_fl) == 1
            fl = [_flutter_label(p) + ("" if one else f", {p.mode}") for p in onsets]
            head = "flutter onset ($\\zeta = 0$" + (f", {modes_fl[0]}" if one else "") + ")"
            fig.legend(fh, fl, loc="outside right center", fontsize="x-small", frameon=False, title=head,
                       title_fontsize="small")
    if title:
        fig.suptitle(title)
    return fig
