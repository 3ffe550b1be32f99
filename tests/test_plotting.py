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
    fig = plot_spectra(tm, entries=[("Mz", "psi"), ("Fy", "z")])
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
    fig = plot_spectra(tm, entries=[("Fy", "theta")])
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
    fig = plot_spectra(tm, entries=[("My", "theta")], magnitude="db", phase_unit="rad")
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
