"""Stability-map figures and the parameter studies of the transfer-matrix method's paper.

:func:`plot_stability_map` draws maps as the field does: boundary curves (ticks on the unstable
side), the unstable region of the first map shaded, the reference design point marked, a
legend naming method and case, axes with units. The study functions compute one comparison
each for the reference case and return the maps, the numbers and the figure:

* :func:`methods_study` (Fig. 6): rigid blades, boundary by Houbolt-Reed, Floquet and the TM
  method (ROM) in the plane of the uncoupled pitch and yaw frequencies;
* :func:`thrust_study` (Fig. 7): TM maps at 0 and 5 deg blade incidence;
* :func:`flapping_study` (Fig. 8): rigid blades and flap blades at 15, 30 and 60 Hz;
* :func:`stiffness_study`: the flutter boundary in (isotropic stiffness, rotor speed) at
  constant advance ratio.

:func:`map_script` is the command-line body shared by the ``studies/fig*.py`` scripts.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import reference as ref
from ..io.files import write_text
from .maps import StabilityMap, stability_map
from .maps.parameters import describe

__all__ = [
    "MapStudy",
    "plot_stability_map",
    "method_label",
    "crossing_differences",
    "unstable_area_by_kind",
    "methods_study",
    "thrust_study",
    "flapping_study",
    "stiffness_study",
    "map_script",
]

log = logging.getLogger(__name__)

_STYLE = {
    "rom": dict(color="C0", lw=2.0, ls="-"),
    "exact": dict(color="C2", lw=1.4, ls="-."),
    "floquet": dict(color="k", lw=0.0, ls="none", marker="o", ms=4.0, mfc="none"),
    "pk": dict(color="C4", lw=1.4, ls=(0, (5, 2, 1, 2))),
    "houbolt_reed": dict(color="C1", lw=1.5, ls="--"),
    "houbolt_reed-qs": dict(color="C3", lw=1.5, ls=":"),
}
_AXIS_SYMBOL = {
    "pitch_frequency_hz": r"$f_\theta$", "yaw_frequency_hz": r"$f_\psi$", "frequency_hz": "$f$",
    "rotor_speed": r"$\Omega$", "stiffness": "$K$", "airspeed": "$V$", "density": r"$\rho$",
}


def method_label(m: StabilityMap) -> str:
    """Legend text of a map's method (Houbolt-Reed says whether it is Theodorsen-corrected).

    Parameters
    ----------
    m : StabilityMap
        The map.
    """
    if m.method == "houbolt_reed":
        return "Houbolt-Reed, " + ("Theodorsen" if m.options.get("theodorsen", True) else "quasi-steady")
    return {
        "rom": "TM method (ROM)", "exact": "exact linearisation (MBC)", "pk": "pk method (TM spectra)",
        "floquet": f"Floquet (periodic model, on grid lines; nodes: {m.damping_method})",
    }.get(m.method, m.method)


def _style(m: StabilityMap) -> dict:
    key = m.method
    if m.method == "houbolt_reed" and not m.options.get("theodorsen", True):
        key = "houbolt_reed-qs"
    return dict(_STYLE.get(key, dict(color="C5", lw=1.4)))


def _axis_label(m: StabilityMap, axis: str) -> str:
    name = m.x_name if axis == "x" else m.y_name
    units = m.x_units if axis == "x" else m.y_units
    desc = describe(name)
    sym = _AXIS_SYMBOL.get(name, "")
    return f"{desc} {sym} ({units})".replace("  ", " ")


def plot_stability_map(maps, *, ax=None, labels=None, shade: str | bool = "first",
                       ticks: str | bool = "first", title: str | None = None,
                       design_label: str = "design point", styles=None):
    """Draw stability boundaries of one or more maps over the same axes.

    Parameters
    ----------
    maps : StabilityMap or sequence of StabilityMap
        Maps over the same two parameters; the first is shaded.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (a new figure when omitted).
    labels : sequence of str, optional
        Legend entries (default: method and case of each map).
    shade : {'first', 'all', False}
        Shade the unstable region (bounded by the crossings) of the first map, or of every
        map in its line colour.
    ticks : {'first', 'all', False}
        Ticks on the unstable side of the boundary curves of the first map, or of every map
        (drawn for solid curves only).
    title : str, optional
        Axes title.
    design_label : str
        Legend text of the first map's design point (not drawn when it has none).
    styles : sequence of dict, optional
        Line properties per map (default by method).

    Returns
    -------
    matplotlib.figure.Figure
        For a line study (one-row or one-column grid), damping along the line with the
        crossings marked.
    """
    import matplotlib.pyplot as plt
    from matplotlib import patheffects
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path

    maps = [maps] if isinstance(maps, StabilityMap) else list(maps)
    if not maps:
        raise ValueError("maps must hold at least one StabilityMap")
    if ax is None:
        fig, ax = plt.subplots(figsize=(6.4, 5.6), layout="constrained")
    else:
        fig = ax.figure
    if labels is None:
        same_case = len({m.case_name for m in maps}) == 1
        labels = [method_label(m) if same_case else f"{method_label(m)} - {m.case_name}" for m in maps]
    labels = list(labels)
    styles = list(styles) if styles is not None else [_style(m) for m in maps]
    first = maps[0]
    if first.is_line:
        return _plot_line(maps, ax, labels, styles, title)
    shade = "first" if shade is True else shade
    ticks = "first" if ticks is True else ticks
    for n_map, (m, lab, st) in enumerate(zip(maps, labels, styles, strict=True)):
        if not shade or (shade == "first" and n_map):
            continue
        polys = m.unstable_polygons()
        if polys:
            colour, alpha = ("#f3c7c1", 1.0) if shade == "first" else (st.get("color", "C0"), 0.14)
            # one compound path (all cells counter-clockwise: nonzero winding fills their union), so
            # that shared cell edges leave no seams under transparency
            verts = np.concatenate([np.vstack([p, p[:1]]) for p in polys])
            codes = np.concatenate([[Path.MOVETO] + [Path.LINETO] * (len(p) - 1) + [Path.CLOSEPOLY]
                                    for p in polys])
            ax.add_patch(PathPatch(Path(verts, codes), facecolor=colour, alpha=alpha, edgecolor="none",
                                   lw=0.0, zorder=0, label=f"unstable: {lab}" if shade == "first" else None))
    for n_map, (m, lab, st) in enumerate(zip(maps, labels, styles, strict=True)):
        marker_only = st.get("ls") == "none"
        for k, b in enumerate(m.boundary):
            kw = dict(st)
            solid = kw.get("ls", "-") in ("-", "solid")
            if ticks and (ticks == "all" or n_map == 0) and solid and not marker_only and len(b) > 1:
                # ticks point to the left of the path: the unstable side (see StabilityMap.boundary)
                kw["path_effects"] = [patheffects.withTickedStroke(spacing=7, angle=90, length=0.5,
                                                                   linewidth=0.8),
                                      patheffects.Normal()]
            ax.plot(b[:, 0], b[:, 1], label=lab if k == 0 else None, zorder=3, **kw)
        if not m.boundary:
            ax.plot([], [], label=f"{lab} (no boundary in the map)", **st)
    xd, yd = first.design_point
    if np.isfinite(xd) and np.isfinite(yd):
        ax.plot([xd], [yd], marker="*", ms=13, color="k", mfc="gold", ls="none", zorder=5,
                label=f"{design_label} ({xd:.4g}, {yd:.4g})")
    ax.set_xlim(first.x[0], first.x[-1])
    ax.set_ylim(first.y[0], first.y[-1])
    ax.set_xlabel(_axis_label(first, "x"))
    ax.set_ylabel(_axis_label(first, "y"))
    if title:
        ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7.5, loc="best", framealpha=0.9)
    ax.grid(True, lw=0.3, alpha=0.5)
    return fig


def _plot_line(maps, ax, labels, styles, title):
    for m, lab, st in zip(maps, labels, styles, strict=True):
        row = m.shape[0] == 1
        t = m.x if row else m.y
        ax.plot(t, m.damping.ravel(), label=lab, **{k: v for k, v in st.items() if k != "ls"})
        for c in m.crossings:
            ax.plot([c.coordinate], [0.0], marker="x", color=st.get("color", "k"), ls="none")
    first = maps[0]
    ax.axhline(0.0, color="k", lw=0.6)
    ax.axhspan(ax.get_ylim()[0], 0.0, color="#f3c7c1", zorder=0)
    ax.set_xlabel(_axis_label(first, "x" if first.shape[0] == 1 else "y"))
    ax.set_ylabel("least damping ratio of the structural modes")
    if title:
        ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    return ax.figure


# ------------------------------------------------------------------------------------------
# studies
# ------------------------------------------------------------------------------------------
@dataclass
class MapStudy:
    """Maps of one comparison, their key numbers and the figure.

    Parameters
    ----------
    name : str
        File stem of the study (``fig6_methods``, ...).
    maps : dict of str -> StabilityMap
        By entry name (e.g. ``'rom'``, ``'0 deg'``, ``'flap 30 Hz'``).
    numbers : dict
        Key results (areas, crossing differences between methods, timings).
    figure : matplotlib.figure.Figure
    """

    name: str
    maps: dict
    numbers: dict = field(default_factory=dict)
    figure: object = None


def unstable_area_by_kind(m: StabilityMap) -> dict:
    """Unstable area split by the kind of instability: ``'flutter'`` (oscillatory critical mode)
    and ``'divergence'`` (aperiodic), each cell's unstable part counted by the kind of the
    critical mode at its unstable corners (shared in proportion where they disagree).

    Parameters
    ----------
    m : StabilityMap
        A two-dimensional map.
    """
    from .maps.boundary import polygon_area

    out = {"flutter": 0.0, "divergence": 0.0}
    d = m.damping
    for i, j, poly in m.unstable_polygons(cells=True):
        kinds = [m.mode[jj, ii].endswith("(aperiodic)") for jj in (j, j + 1) for ii in (i, i + 1)
                 if d[jj, ii] < 0]
        share = sum(kinds) / len(kinds)
        area = polygon_area(poly)
        out["divergence"] += share * area
        out["flutter"] += (1.0 - share) * area
    return out


def _freq_grid(n: int, lo: float = 2.0, hi: float = 10.0) -> np.ndarray:
    return np.linspace(lo, hi, n)


def _nominal_title(case) -> str:
    op = case.nominal_operating_point()
    return f"{op.rotor_speed_hz:.4g} Hz rotor speed, {op.airspeed:.4g} m/s"


def crossing_differences(a: StabilityMap, b: StabilityMap) -> dict:
    """Relative differences of the crossings two maps find on the same grid edges.

    Parameters
    ----------
    a, b : StabilityMap
        Maps over the same grids.

    Returns
    -------
    dict
        ``max_rel``: largest ``|a - b| / |b|`` over the shared edges; ``n``: edges shared;
        ``unmatched``: edges with a crossing in one map only.
    """
    ka = {(c.along, c.line, c.segment): c.coordinate for c in a.crossings}
    kb = {(c.along, c.line, c.segment): c.coordinate for c in b.crossings}
    shared = sorted(set(ka) & set(kb))
    rel = [abs(ka[k] - kb[k]) / abs(kb[k]) for k in shared]
    return {"max_rel": float(max(rel)) if rel else math.nan, "n": len(shared),
            "unmatched": len(set(ka) ^ set(kb))}


def methods_study(n: int = 25, *, methods=("rom", "floquet", "houbolt_reed", "houbolt_reed-qs"),
                  progress: bool = False, f_range=(2.0, 10.0)) -> MapStudy:
    """Fig. 6: rigid blades (Wagner aerodynamics) at the nominal point, stability boundary in
    the plane of the uncoupled pitch and yaw frequencies by several methods.

    Parameters
    ----------
    n : int
        Grid points per axis.
    methods : sequence of str
        Among ``rom``, ``exact``, ``floquet``, ``pk``, ``houbolt_reed`` (Theodorsen) and
        ``houbolt_reed-qs`` (quasi-steady); ``floquet`` brackets with the exact map.
    progress : bool
        Progress bars.
    f_range : tuple of float
        Frequency range of both axes, Hz.
    """
    case = ref.case("rigid")
    from .sweep import SweepContext

    ctx = SweepContext(case)
    f = _freq_grid(n, *f_range)
    maps = {}
    exact = None
    for meth in methods:
        kw: dict = {}
        name = meth
        if meth == "houbolt_reed-qs":
            meth, kw = "houbolt_reed", {"options": {"theodorsen": False}}
        elif meth == "houbolt_reed":
            kw = {"options": {"theodorsen": True}}
        if meth == "floquet":
            if exact is None:
                exact = stability_map(case, pitch_frequency_hz=f, yaw_frequency_hz=f, method="exact",
                                      context=ctx)
            kw = {"bracket": exact}
        maps[name] = stability_map(case, pitch_frequency_hz=f, yaw_frequency_hz=f, method=meth,
                                   context=ctx, progress=progress, **kw)
        if meth == "exact":
            exact = maps[name]
    numbers = {"unstable_area_hz2": {k: m.unstable_area for k, m in maps.items()},
               "seconds": {k: m.timings.get("total", math.nan) for k, m in maps.items()}}
    refmap = maps.get("floquet", exact)
    if refmap is not None:
        numbers["crossing_rel_diff_vs_" + refmap.method] = {
            k: crossing_differences(m, refmap) for k, m in maps.items() if m is not refmap}
    order = [k for k in ("rom", "exact", "pk", "floquet", "houbolt_reed", "houbolt_reed-qs") if k in maps]
    fig = plot_stability_map([maps[k] for k in order],
                             title=f"rigid blades, Wagner aerodynamics, {_nominal_title(case)}")
    return MapStudy("fig6_methods", maps, numbers, fig)


def thrust_study(n: int = 25, *, aero: str = "quasi-steady", incidences=(0.0, 5.0), method: str = "rom",
                 check_exact: bool = False, progress: bool = False, f_range=(2.0, 10.0)) -> MapStudy:
    """Fig. 7: the effect of thrust: TM maps of the rigid-blade case at several blade
    incidences.

    Parameters
    ----------
    n : int
        Grid points per axis.
    aero : {'quasi-steady', 'wagner'}
        Strip aerodynamics.
    incidences : sequence of float
        Blade incidences, deg (0: windmilling; 5: forward thrust).
    method : str
        Map method (``rom``: the TM method).
    check_exact : bool
        Also compute the exact maps and report the crossing differences.
    progress : bool
        Progress bars.
    f_range : tuple of float
        Frequency range of both axes, Hz.
    """
    from .sweep import SweepContext

    f = _freq_grid(n, *f_range)
    maps, numbers = {}, {"unstable_area_hz2": {}, "unstable_area_by_kind_hz2": {}, "thrust_n": {}}
    diffs = {}
    for inc in incidences:
        case = ref.case("rigid", aero, inc)
        ctx = SweepContext(case)
        key = f"{inc:g} deg"
        maps[key] = stability_map(case, pitch_frequency_hz=f, yaw_frequency_hz=f, method=method,
                                  context=ctx, progress=progress)
        numbers["unstable_area_hz2"][key] = maps[key].unstable_area
        if not maps[key].is_line:
            numbers["unstable_area_by_kind_hz2"][key] = unstable_area_by_kind(maps[key])
        numbers["thrust_n"][key] = float(ctx.model.trim(case.nominal_operating_point()).thrust)
        if check_exact:
            ex = stability_map(case, pitch_frequency_hz=f, yaw_frequency_hz=f, method="exact", context=ctx)
            diffs[key] = crossing_differences(maps[key], ex)
    if diffs:
        numbers["crossing_rel_diff_vs_exact"] = diffs
    numbers["seconds"] = {k: m.timings.get("total", math.nan) for k, m in maps.items()}
    keys = list(maps)
    styles = [dict(color=c, lw=2.0, ls="-") for c in ("C0", "C3", "C2", "C4")[: len(keys)]]
    labels = [f"{method_label(maps[k])}, incidence {k} (thrust {abs(numbers['thrust_n'][k]):.0f} N)"
              for k in keys]
    case0 = ref.case("rigid", aero)
    fig = plot_stability_map([maps[k] for k in keys], labels=labels, styles=styles, shade="all", ticks="all",
                             title=f"thrust: rigid blades, {aero} aerodynamics, {_nominal_title(case0)}")
    for key, st in zip(keys, styles, strict=True):
        _label_divergence(fig.axes[0], maps[key], f"static divergence ({key})", st["color"])
    return MapStudy("fig7_thrust", maps, numbers, fig)


def _label_divergence(ax, m: StabilityMap, text: str, colour) -> None:
    """Name the region where the critical mode is aperiodic, next to its cell of largest x."""
    if m.is_line:
        return
    cells = [(i, j) for i, j, _ in m.unstable_polygons(cells=True)
             if all(m.mode[jj, ii].endswith("(aperiodic)") for jj in (j, j + 1) for ii in (i, i + 1)
                    if m.damping[jj, ii] < 0)]
    if not cells:
        return
    i, j = max(cells, key=lambda c: (c[0], -c[1]))
    x = 0.5 * (m.x[i] + m.x[i + 1])
    y = m.y[j + 1]
    ax.annotate(text, xy=(x, y), xytext=(0, 6), textcoords="offset points", ha="right", va="bottom",
                fontsize=8, color=colour)


def flapping_study(n: int = 25, *, flap_hz=(15.0, 30.0, 60.0), method: str = "rom", check_exact: bool = False,
                   progress: bool = False, f_range=(2.0, 10.0)) -> MapStudy:
    """Fig. 8: the effect of blade flapping: TM maps of rigid blades and of flap-hinged blades
    of several non-rotating flap frequencies (Wagner aerodynamics).

    Parameters
    ----------
    n : int
        Grid points per axis.
    flap_hz : sequence of float
        Non-rotating flap frequencies, Hz.
    method : str
        Map method (``rom``: the TM method; ``exact`` for a quick look).
    check_exact : bool
        Also compute the exact maps and report the crossing differences.
    progress : bool
        Progress bars.
    f_range : tuple of float
        Frequency range of both axes, Hz.
    """
    from .sweep import SweepContext

    f = _freq_grid(n, *f_range)
    cases = {"rigid": ref.case("rigid")}
    for fh in flap_hz:
        cases[f"flap {fh:g} Hz"] = ref.case("flap", flap_frequency_hz=fh)
    maps, numbers, diffs = {}, {"unstable_area_hz2": {}}, {}
    for key, case in cases.items():
        ctx = SweepContext(case)
        maps[key] = stability_map(case, pitch_frequency_hz=f, yaw_frequency_hz=f, method=method,
                                  context=ctx, progress=progress)
        numbers["unstable_area_hz2"][key] = maps[key].unstable_area
        if check_exact:
            ex = stability_map(case, pitch_frequency_hz=f, yaw_frequency_hz=f, method="exact", context=ctx)
            diffs[key] = crossing_differences(maps[key], ex)
    if diffs:
        numbers["crossing_rel_diff_vs_exact"] = diffs
    numbers["seconds"] = {k: m.timings.get("total", math.nan) for k, m in maps.items()}
    keys = list(maps)
    styles = [dict(color=c, lw=2.2 if c == "k" else 1.6, ls="-") for c in ("k", "C0", "C1", "C3", "C2")]
    styles = styles[: len(keys)]
    labels = [f"{method_label(maps[k])}, {k} blades" if k == "rigid" else f"{method_label(maps[k])}, {k}"
              for k in keys]
    fig = plot_stability_map([maps[k] for k in keys], labels=labels, styles=styles, ticks="all",
                             title=f"blade flapping: Wagner aerodynamics, {_nominal_title(cases['rigid'])}")
    return MapStudy("fig8_flapping", maps, numbers, fig)


def stiffness_study(n_stiffness: int = 21, n_speeds: int = 21, *, methods=("exact", "houbolt_reed"),
                    blade: str = "rigid", progress: bool = False, stiffness_range=(0.25, 4.0)) -> MapStudy:
    """Flutter boundary in (isotropic pylon stiffness, rotor speed) at constant advance ratio.

    Parameters
    ----------
    n_stiffness : int
        Grid points of the stiffness axis.
    n_speeds : int
        Grid points of the rotor-speed axis (0.25 to 1.2 times nominal).
    methods : sequence of str
        Map methods (``rom`` identifies and fits the spectra at every rotor speed of the grid
        and of the root finding; ``exact`` and ``houbolt_reed`` are cheap).
    blade : {'rigid', 'rigid-mass', 'flap'}
        Reference blade model.
    progress : bool
        Progress bars.
    stiffness_range : tuple of float
        Range of the stiffness as multiples of the reference stiffness.
    """
    from .sweep import SweepContext

    case = ref.case(blade)
    ctx = SweepContext(case)
    ks = ref.PYLON_STIFFNESS * np.linspace(*stiffness_range, n_stiffness)
    om = ref.ROTOR_SPEED * np.linspace(0.25, 1.2, n_speeds)
    maps = {}
    for meth in methods:
        maps[meth] = stability_map(case, stiffness=ks, rotor_speed=om, method=meth, context=ctx,
                                   progress=progress)
    numbers = {"onset_rotor_speed_at_reference_stiffness": {}}
    i_ref = int(np.argmin(np.abs(ks - ref.PYLON_STIFFNESS)))
    for k, m in maps.items():
        c = m.crossings_along("y", i_ref)
        numbers["onset_rotor_speed_at_reference_stiffness"][k] = float(c[0]) if c.size else math.nan
    numbers["reference_stiffness_grid_value"] = float(ks[i_ref])
    numbers["seconds"] = {k: m.timings.get("total", math.nan) for k, m in maps.items()}
    numbers["evaluations"] = {k: dict(m.evaluations) for k, m in maps.items()}
    styles = [_style(m) for m in maps.values()]
    for st, m in zip(styles, maps.values(), strict=True):
        if m.method == "rom":
            st.update(lw=1.4, ls="--", color="C0")
    styles[0].update(ls="-", lw=3.2 if len(styles) > 1 else 2.0, marker=None)
    fig = plot_stability_map(list(maps.values()), styles=styles,
                             title=f"flutter boundary at constant advance ratio "
                                   f"J = {case.advance_ratio:.4f}, {blade} blades")
    ax = fig.axes[0]
    top = ax.secondary_xaxis(
        "top", functions=(lambda k: np.sqrt(np.maximum(k, 0) / ref.PYLON_INERTIA) / (2 * np.pi),
                          lambda f: ref.PYLON_INERTIA * (2 * np.pi * f) ** 2))
    top.set_xlabel("uncoupled frequency with 40 kg m$^2$ (Hz)")
    right = ax.secondary_yaxis("right", functions=(lambda w: w * 30 / np.pi, lambda r: r * np.pi / 30))
    right.set_ylabel("rotor speed (rpm)")
    return MapStudy("stiffness_rotor_speed", maps, numbers, fig)


# ------------------------------------------------------------------------------------------
# command-line body of the study scripts
# ------------------------------------------------------------------------------------------
def _plain(o):
    """Numbers for JSON: NaN and inf become null (JSON has no such numbers)."""
    if isinstance(o, dict):
        return {k: _plain(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_plain(v) for v in o]
    if isinstance(o, float | np.floating) and not math.isfinite(o):
        return None
    return o


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if hasattr(o, "items"):
        return dict(o)
    return str(o)


def map_script(study: str, argv=None, doc: str | None = None) -> dict:
    """Command-line body of the ``studies/fig*.py`` scripts: parse ``argv``, run the study,
    write ``<name>.png``, one ``<name>_<entry>.h5`` per map and ``<name>.json`` (numbers).

    Options: ``--out DIR`` (default ``study-output``), ``--n N`` (grid points per axis),
    ``--methods a,b`` (``methods`` and ``stiffness`` studies), ``--method M`` (``thrust``,
    ``flapping``), ``--check-exact`` (``thrust``, ``flapping``), ``--flap-hz 15,30,60``
    (``flapping``), ``--no-progress``.

    Parameters
    ----------
    study : {'methods', 'thrust', 'flapping', 'stiffness'}
        Which study.
    argv : sequence of str, optional
        Command-line arguments (default ``sys.argv[1:]``).
    doc : str, optional
        Description shown by ``--help``.

    Returns
    -------
    dict
        ``'figure'`` (path), ``'data'`` (paths of the map files), ``'numbers'``, ``'maps'``.
    """
    import matplotlib

    matplotlib.use("Agg")
    defaults = {"methods": 25, "thrust": 25, "flapping": 25, "stiffness": 21}
    if study not in defaults:
        raise ValueError(f"study must be one of {tuple(defaults)}, got {study!r}")
    parser = argparse.ArgumentParser(description=doc)
    parser.add_argument("--out", default="study-output", help="output folder")
    parser.add_argument("--n", type=int, default=defaults[study], help="grid points per axis")
    if study in ("methods", "stiffness"):
        default = ("rom,floquet,houbolt_reed,houbolt_reed-qs" if study == "methods"
                   else "exact,houbolt_reed,rom")
        parser.add_argument("--methods", default=default, help="comma-separated methods")
    else:
        parser.add_argument("--method", default="rom", help="map method (rom: the TM method)")
        parser.add_argument("--check-exact", action="store_true", help="also the exact maps, for comparison")
    if study == "flapping":
        parser.add_argument("--flap-hz", default="15,30,60", help="comma-separated flap frequencies, Hz")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    if args.n < 1:
        parser.error(f"--n must be >= 1, got {args.n}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    prog = not args.no_progress
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Houbolt-Reed off windmilling etc.: reported in the numbers
        if study == "methods":
            res = methods_study(args.n, methods=_split(args.methods), progress=prog)
        elif study == "thrust":
            res = thrust_study(args.n, method=args.method, check_exact=args.check_exact, progress=prog)
        elif study == "flapping":
            res = flapping_study(args.n, flap_hz=tuple(float(f) for f in _split(args.flap_hz)),
                                 method=args.method, check_exact=args.check_exact, progress=prog)
        else:
            res = stiffness_study(args.n, args.n, methods=_split(args.methods), progress=prog)
    fig_path = out / f"{res.name}.png"
    res.figure.savefig(fig_path, dpi=150)
    data = {}
    for key, m in res.maps.items():
        p = out / f"{res.name}_{key.replace(' ', '_')}.h5"
        m.save(p)
        data[key] = p
    write_text(out / f"{res.name}.json",
               json.dumps(_plain(res.numbers), indent=2, default=_json_default, allow_nan=False))
    for key, m in res.maps.items():
        print(f"[{key}] " + m.summary())
    print(json.dumps(_plain(res.numbers), indent=2, default=_json_default))
    print(f"figure: {fig_path}")
    return {"figure": fig_path, "data": data, "numbers": res.numbers, "maps": res.maps}


def _split(text: str) -> tuple[str, ...]:
    return tuple(s.strip() for s in text.split(",") if s.strip())
