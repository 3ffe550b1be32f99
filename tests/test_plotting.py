"""Tests of plot_spectra: structure of the figure, styles, and the plotted numbers against
the closed form of the spectra (not against the plotting code's own arithmetic)."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402  (after selecting the backend)
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from whirlrom.plotting import DEFAULT_ENTRIES, plot_spectra  # noqa: E402
from whirlrom.transfer_matrix import TransferMatrix  # noqa: E402

TAU = 2.0 * math.pi
POLE = -TAU * 3.0 + 1j * TAU * 25.0


def closed_form(f_hz, gain):
    """A 2nd-order spectrum (with zero) times a complex gain per entry, shape (n, 6, 6)."""
    s = 1j * TAU * np.asarray(f_hz, dtype=float)[:, None, None]
    return gain[None] * (s + 40.0) / ((s - POLE) * (s - np.conj(POLE)))


GAIN = np.exp(1j * np.arange(36.0).reshape(6, 6)) * (1.0 + np.arange(36.0).reshape(6, 6))


def source(n=181, f_max=90.0, scale=1.0, method="exact"):
    f = np.linspace(0.0, f_max, n)
    return TransferMatrix(TAU * f, scale * closed_form(f, GAIN), provenance={"method": method})


def finite(line):
    x, y = (np.asarray(a, dtype=float) for a in line.get_data())
    keep = np.isfinite(x) & np.isfinite(y)
    return x[keep], y[keep]


@pytest.fixture(autouse=True)
def _no_pyplot_leak():
    before = plt.get_fignums()
    yield
    assert plt.get_fignums() == before  # plot_spectra never registers a pyplot figure


def test_default_layout_and_labels():
    a, b, c = source(), source(scale=1.01, method="pulse"), source(n=19, method="harmonic")
    fig = plot_spectra([a, b, c], styles=[None, None, "markers"])
    assert isinstance(fig, Figure)
    n = len(DEFAULT_ENTRIES)
    assert len(fig.axes) == 2 * n
    for ax in fig.axes:
        assert len(ax.get_lines()) == 3
    amp0, ph0 = fig.axes[0], fig.axes[n]
    assert "N m/rad" in amp0.get_ylabel() and "M_y" in amp0.get_ylabel()
    assert "deg" in ph0.get_ylabel() and ph0.get_xlabel() == "Frequency [Hz]"
    assert "N/rad" in fig.axes[2].get_ylabel()  # Fy/theta
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    assert texts == ["exact", "pulse", "harmonic"]


def test_plain_labels():
    fig = plot_spectra(source(), entries=[("My", "theta")], pretty_labels=False)
    assert fig.axes[0].get_ylabel() == "|My/theta| [N m/rad]"
    assert fig.axes[1].get_ylabel() == "phase(My/theta) [deg]"


def test_marker_only_and_line_styles():
    tms = [source(method=m) for m in ("a", "b", "c", "d")]
    styles = [None, None, {"marker": "s", "linestyle": "none"}, "markers"]
    fig = plot_spectra(tms, entries=[("Fz", "theta")], styles=styles)
    lines = fig.axes[0].get_lines()
    assert lines[2].get_marker() == "s" and lines[2].get_linestyle() == "None"
    assert lines[3].get_marker() not in ("None", "", None) and lines[3].get_linestyle() == "None"
    assert lines[0].get_linestyle() != lines[1].get_linestyle()  # overlaid lines distinguishable
    assert len({ln.get_color() for ln in lines}) == 4
    # the phase row uses the same style
    assert fig.axes[1].get_lines()[2].get_linestyle() == "None"


def test_user_style_overrides():
    fig = plot_spectra([source()], entries=[("My", "theta")], styles=[{"color": "k", "linewidth": 2.5}])
    line = fig.axes[0].get_lines()[0]
    assert line.get_color() == "k" and line.get_linewidth() == 2.5


def test_plotted_values_match_closed_form():
    tm = source(n=361)
    fig = plot_spectra(tm, entries=[("Mz", "psi"), ("Fy", "z")], unwrap=False)
    f = np.linspace(0.0, 90.0, 361)
    for col, (i, j) in enumerate([(5, 5), (1, 2)]):
        h = closed_form(f, GAIN)[:, i, j]
        x, y = finite(fig.axes[col].get_lines()[0])
        np.testing.assert_allclose(x, f, rtol=2e-15)  # observed 1.6e-16
        # |H| from the closed form; the samples were taken from it, so round-off only (observed 0)
        np.testing.assert_allclose(y, np.abs(h), rtol=1e-15)
        x, y = finite(fig.axes[2 + col].get_lines()[0])  # NaN cuts at phase wraps dropped
        expect = np.degrees(np.angle(closed_form(x, GAIN)[:, i, j]))
        np.testing.assert_allclose(y, expect, rtol=0, atol=1e-12)  # degrees; observed 0
        assert np.all((y >= -180.0) & (y <= 180.0))


def test_wrapped_phase_is_cut_at_jumps_and_unwrap_is_continuous():
    tm = source(n=721)
    fig = plot_spectra(tm, entries=[("Fy", "theta")], unwrap=False)
    x, y = fig.axes[1].get_lines()[0].get_data()
    y = np.asarray(y, dtype=float)
    finite_y = np.isfinite(y)
    # wherever consecutive points are both drawn, the line never jumps by half a turn
    both = finite_y[1:] & finite_y[:-1]
    assert np.all(np.abs(np.diff(y))[both] < 180.0)
    fig = plot_spectra(tm, entries=[("Fy", "theta")], unwrap=True)
    f = np.linspace(0.0, 90.0, 721)
    expect = np.degrees(np.unwrap(np.angle(closed_form(f, GAIN)[:, 1, 4])))
    _, y = finite(fig.axes[1].get_lines()[0])
    np.testing.assert_allclose(y, expect, rtol=0, atol=1e-12)  # degrees; observed 0


def test_db_log_and_radian_scales():
    tm = source()
    f = np.linspace(0.0, 90.0, 181)
    h = closed_form(f, GAIN)[:, 4, 4]
    fig = plot_spectra(tm, entries=[("My", "theta")], magnitude="db", phase_unit="rad", unwrap=False)
    _, y = finite(fig.axes[0].get_lines()[0])
    np.testing.assert_allclose(y, 20.0 * np.log10(np.abs(h)), rtol=0, atol=1e-12)  # dB; observed 0
    assert "dB re 1 N m/rad" in fig.axes[0].get_ylabel()
    assert "[rad]" in fig.axes[1].get_ylabel()
    _, y = finite(fig.axes[1].get_lines()[0])
    assert np.all(np.abs(y) <= math.pi + 1e-12)
    fig = plot_spectra(tm, entries=[("My", "theta")], magnitude="log")
    assert fig.axes[0].get_yscale() == "log"


def test_frequency_limits():
    fig = plot_spectra(source(), entries=[("My", "theta")], f_max_hz=40.0, f_min_hz=5.0)
    for ax in fig.axes:
        assert ax.get_xlim() == (5.0, 40.0)
        x, _ = finite(ax.get_lines()[0])
        assert x.min() >= 5.0 and x.max() <= 40.0
    with pytest.raises(ValueError, match="f_max_hz must be > f_min_hz"):
        plot_spectra(source(), f_max_hz=5.0, f_min_hz=10.0)


def test_default_entries_fall_back_to_what_is_available():
    sub = source().select(outputs=("Fx", "Mx"), inputs=("x",))  # no in-plane theta entries
    fig = plot_spectra(sub)
    assert len(fig.axes) == 4
    partial = source().select(outputs=("My", "Fy"), inputs=("theta",))
    fig = plot_spectra(partial)  # My/theta and Fy/theta of the four defaults
    assert len(fig.axes) == 4


def test_source_missing_an_entry_is_skipped_in_that_column():
    full = source(method="exact")
    part = source(method="pulse").select(outputs=("My",), inputs=("theta",))
    fig = plot_spectra({"exact": full, "pulse": part}, entries=[("My", "theta"), ("Fz", "theta")])
    assert len(fig.axes[0].get_lines()) == 2 and len(fig.axes[1].get_lines()) == 1
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["exact", "pulse"]


def test_given_figure_is_reused():
    fig = Figure()
    fig.add_subplot(111)
    out = plot_spectra(source(), entries=[("My", "theta")], fig=fig, title="reference case")
    assert out is fig and len(fig.axes) == 2
    assert fig.get_suptitle() == "reference case"


def test_argument_errors():
    tm = source()
    with pytest.raises(ValueError, match="entries: unknown entry"):
        plot_spectra(tm, entries=[("My", "alpha")])
    with pytest.raises(ValueError, match="entries: no source has entry"):
        plot_spectra(tm.select(outputs=("Fy",)), entries=[("My", "theta")])
    with pytest.raises(ValueError, match="magnitude must be one of"):
        plot_spectra(tm, magnitude="power")
    with pytest.raises(ValueError, match="phase_unit must be one of"):
        plot_spectra(tm, phase_unit="grad")
    with pytest.raises(ValueError, match="labels must name each of the 2"):
        plot_spectra([tm, tm], labels=["one"])
    with pytest.raises(ValueError, match="styles must give one style per source"):
        plot_spectra([tm, tm], styles=[None])
    with pytest.raises(TypeError, match=r"styles\[0\]"):
        plot_spectra([tm], styles=[3])
    with pytest.raises(TypeError, match=r"tm_or_list\[1\] must be a TransferMatrix"):
        plot_spectra([tm, np.zeros(3)])
    with pytest.raises(ValueError, match="at least one"):
        plot_spectra([])


# ---- figures a reader trusts -----------------------------------------------------------------------
def test_default_phase_is_continuous_and_agrees_across_sources():
    """+175 and -175 deg are 10 deg apart: the default phase is unwrapped, the first source
    centred on (-180, 180], the others (lines and samples) on the same turn."""
    f = np.linspace(0.0, 90.0, 361)
    gain = np.full((6, 6), -1.0 + 0.05j)  # phase near 180 deg: wraps between +-180 at DC
    a = TransferMatrix(TAU * f, closed_form(f, gain), provenance={"method": "exact"})
    b = TransferMatrix(TAU * f, closed_form(f, gain) * np.exp(1j * 1e-3), provenance={"method": "pulse"})
    fs = f[::20]
    c = TransferMatrix(TAU * fs, closed_form(fs, gain), provenance={"method": "harmonic"})
    fig = plot_spectra([a, b, c], entries=[("My", "theta")], styles=[None, None, "markers"])
    lines = fig.axes[1].get_lines()
    ya, yb, yc = (np.asarray(ln.get_ydata(), float) for ln in lines[:3])
    expect = np.degrees(np.unwrap(np.angle(closed_form(f, gain)[:, 4, 4])))
    expect -= 360.0 * np.round(np.median(expect) / 360.0)
    np.testing.assert_allclose(ya, expect, rtol=0, atol=1e-9)
    assert -180.0 < np.median(ya) <= 180.0 and np.all(np.abs(np.diff(ya)) < 10.0)
    np.testing.assert_allclose(yb, ya + np.degrees(1e-3), rtol=0, atol=1e-9)  # the same turn
    np.testing.assert_allclose(yc, ya[::20], rtol=0, atol=1e-9)


def test_error_row_against_a_reference():
    a, b = source(method="exact"), source(scale=1.01, method="pulse")
    fig = plot_spectra([a, b], entries=[("My", "theta"), ("Fz", "theta")], reference="exact")
    assert len(fig.axes) == 6
    err_ax = fig.axes[4]
    assert err_ax.get_yscale() == "log" and "error vs exact" in err_ax.get_ylabel()
    (line,) = err_ax.get_lines()
    _, y = finite(line)
    # |1.01 H - H| / max |H| = 0.01 |H| / max |H| (closed form)
    h = np.abs(closed_form(np.linspace(0.0, 90.0, 181), GAIN)[:, 4, 4])
    np.testing.assert_allclose(y, (0.01 * h / h.max())[h > 0], rtol=1e-9)
    with pytest.raises(ValueError, match="reference 'nope' is not a source"):
        plot_spectra([a, b], reference="nope")


def test_per_rev_is_marked():
    from whirlrom import OperatingPoint

    op = OperatingPoint(airspeed=100.0, rotor_speed=TAU * 23.0)
    tm = TransferMatrix(TAU * np.linspace(0, 90, 91), closed_form(np.linspace(0, 90, 91), GAIN),
                        operating_point=op)
    fig = plot_spectra(tm, entries=[("My", "theta")])
    xs = [ln.get_xdata()[0] for ln in fig.axes[0].get_lines() if ln.get_linestyle() != "-"]
    assert xs == pytest.approx([23.0])
    assert "1/rev" in [t.get_text() for t in fig.axes[0].texts]


def test_spectra_label_says_what_the_spectra_are():
    from whirlrom import OperatingPoint
    from whirlrom.plotting import spectra_label

    op = OperatingPoint(airspeed=100.0, rotor_speed=TAU * 23.0)
    tm = TransferMatrix(TAU * np.linspace(0, 90, 11), closed_form(np.linspace(0, 90, 11), GAIN),
                        operating_point=op, provenance={"method": "pulse", "blade_model": "flap"})
    assert spectra_label(tm, "run1") == "run1: pulse identification, flap blades, 1380 rpm, 100 m/s"


# ---- sweep figures ------------------------------------------------------------------------------------
def _sweep(method, labels, freqs_hz, zetas, flutter=(), ratio=0.69):
    """A FlutterSweep with given modes: frequency f(om) and damping zeta(om) callables."""
    from whirlrom.studies.sweep import FlutterPoint, FlutterSweep

    om = np.linspace(40.0, 170.0, 9)
    lam = np.stack([(-z(om) + 1j * np.sqrt(1 - z(om) ** 2)) * TAU * f(om)
                    for f, z in zip(freqs_hz, zetas, strict=True)], axis=1)
    pts = [FlutterPoint(rotor_speed=o, airspeed=ratio * o, frequency_hz=fr, mode=m, method=method)
           for o, fr, m in flutter]
    return FlutterSweep(method=method, case_name="test", rotor_speeds=om, airspeeds=ratio * om,
                        eigenvalues=lam, labels=tuple(labels), flutter_points=pts)


def _flap_sweeps():
    bw = (lambda om: 3.9 - 0.007 * om, lambda om: 0.006 - 0.00005 * (om - 40))
    fw = (lambda om: 4.1 + 0 * om, lambda om: 0.01 + 0.0005 * (om - 40))
    rf = (lambda om: 26.0 - 0.05 * om, lambda om: 0.015 + 0.0008 * (om - 40))
    pf = (lambda om: 30.0 + 0.25 * om, lambda om: 0.01 + 0.0002 * (om - 40))
    modes = ("backward whirl", "forward whirl", "regressive flap", "progressive flap")
    cols = list(zip(bw, fw, rf, pf, strict=True))
    out = []
    for k, m in enumerate(("exact", "rom", "houbolt_reed")):
        om_f = 120.0 + (0.0 if m != "houbolt_reed" else -25.0) + 0.01 * k
        out.append(_sweep(m, modes, cols[0], cols[1], flutter=[(om_f, 3.1, "backward whirl")]))
    return out


def test_sweep_figure_axes_panels_and_flutter_values():
    from whirlrom.plotting import plot_sweep

    sweeps = _flap_sweeps()
    fig = plot_sweep(sweeps, method_labels={"houbolt_reed": "Houbolt-Reed (rigid-blade derivatives)"})
    ax_f, ax_d, ax_fp = fig.axes[0], fig.axes[2], fig.axes[1]
    # whirl modes on their own scale, blade modes in their own column
    assert ax_f.get_ylim()[1] < 6.0 and ax_fp.get_ylim()[1] > 60.0
    # secondary abscissas: rpm and airspeed (V = 0.69 Omega) on top of each frequency panel
    import io

    fig.savefig(io.BytesIO(), format="png")  # secondary axes take their limits at draw time
    for ax in (ax_f, ax_fp):
        tops = {a.get_xlabel(): a for a in ax.child_axes}
        assert set(tops) == {"rotor speed [rpm]", "airspeed $V$ [m/s]"}
        lo, hi = ax.get_xlim()
        assert tops["rotor speed [rpm]"].get_xlim() == pytest.approx((lo * 30 / math.pi, hi * 30 / math.pi))
        assert tops["airspeed $V$ [m/s]"].get_xlim() == pytest.approx((0.69 * lo, 0.69 * hi))
    # the 1/rev line f = Omega / 2 pi
    rev = [ln for ln in ax_fp.get_lines() if ln.get_color() == "0.55"]
    x, y = rev[0].get_data()
    np.testing.assert_allclose(y, np.asarray(x) / TAU)
    # every flutter onset marked on the zero line with its method's symbol, values in the legend
    marks = [ln for ln in ax_d.get_lines() if ln.get_markerfacecolor() == "k"]
    assert sorted(float(ln.get_xdata()[0]) for ln in marks) == pytest.approx([95.02, 120.0, 120.01])
    assert len({ln.get_marker() for ln in marks}) == 3
    texts = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    assert "Houbolt-Reed (rigid-blade derivatives)" in texts
    assert any(t.startswith("exact linearisation: 120.00 rad/s (1146 rpm), 82.8 m/s") for t in texts)
    # stacked marks of nearly equal speeds are labelled once, with their value
    notes = [t.get_text() for t in ax_d.texts]
    assert "120.00 rad/s\n(2 methods)" in notes and "95.02 rad/s\n(Houbolt-Reed)" in notes


def test_sweep_figure_without_blade_modes_has_one_column_and_checks_arguments():
    from whirlrom.plotting import plot_sweep

    s = _flap_sweeps()[0]
    rigid = dataclasses_replace(s, labels=("backward whirl", "forward whirl", "a", "b"))
    fig = plot_sweep(rigid, modes=["backward whirl", "forward whirl"])
    assert len([a for a in fig.axes if a.get_ylabel()]) == 2
    with pytest.raises(TypeError, match="sweeps"):
        plot_sweep(3)
    with pytest.raises(TypeError, match=r"sweeps\[1\]"):
        plot_sweep([s, 3])
    with pytest.raises(ValueError, match="x must be one of"):
        plot_sweep(s, x="time")


def dataclasses_replace(obj, **kw):
    import dataclasses

    return dataclasses.replace(obj, **kw)
