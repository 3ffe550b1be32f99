"""The example scripts in studies/, the demo and the command line run (small settings), so
that they cannot rot; their numbers are checked against the exact reference where cheap."""

from __future__ import annotations

import functools
import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

import whirlrom
from whirlrom import cli
from whirlrom import reference as ref
from whirlrom.coupling import CoupledSystem
from whirlrom.identification.houbolt_reed import houbolt_reed
from whirlrom.model import PropellerModel

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"
# The sweeps root-find the flutter points of the exact methods to rtol 1e-8: that bounds how far
# a script's exact onset may lie from the independent root below (observed 5.7e-10 rigid,
# 5.4e-10 flap; frequencies 1.1e-10 and 1.6e-10).
EXACT_ROOT_RTOL = 1e-8


def _script(name):
    spec = importlib.util.spec_from_file_location(f"study_{name}", ROOT / "studies" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _backward_whirl_root(coupled_at, lo=60.0, hi=130.0):
    """Flutter rotor speed and frequency (Hz) where the backward whirl of ``coupled_at(om)``
    crosses zero damping, root-found here to 1e-12 rad/s (independent of the sweeps)."""

    def bw(om):
        return coupled_at(om).structural_modes().by_label("backward whirl")

    root = brentq(lambda om: bw(om).damping_ratio[0], lo, hi, xtol=1e-12, rtol=1e-15)
    return root, bw(root).omega[0] / (2 * math.pi)


@functools.cache
def exact_onset(blade: str):
    """The exact coupled linearisation's flutter point on the reference sweep line."""
    model = PropellerModel(ref.propeller(blade), "wagner")

    def coupled(om):
        op = ref.operating_point(om)
        return CoupledSystem(ref.pylon(blade), model.linearize(op), op)

    return _backward_whirl_root(coupled)


@functools.cache
def houbolt_reed_onset_rigid():
    """Flutter point of the Theodorsen-corrected Houbolt-Reed derivatives, rigid blades."""

    def coupled(om):
        op = ref.operating_point(om)
        hr = houbolt_reed(ref.propeller("rigid"), op, theodorsen=True)
        return CoupledSystem(ref.pylon("rigid"), hr, op)

    return _backward_whirl_root(coupled)


def test_spectra_rigid_script(tmp_path):
    res = _script("spectra_rigid").main(["--out", str(tmp_path)])
    assert res["figure"].exists()
    # pulse identification and the ROM against the exact spectra (an independent path): the
    # acceptance limit is 1e-3; observed 9.6e-7 (pulse) and 1.8e-5 (the ROM's fit); 5x
    assert res["errors"]["pulse"] < 5e-6 and res["errors"]["rom"] < 1e-4


def test_spectra_flap_script(tmp_path):
    res = _script("spectra_flap").main(["--out", str(tmp_path), "--n-harmonic", "2", "--no-fit"])
    assert res["figure"].exists()
    # observed 3.8e-5 (two harmonic samples, one near a flap resonance) and 3.0e-6 (pulse)
    assert res["errors"]["harmonic"] < 1.5e-4 and res["errors"]["pulse"] < 1e-5


def test_sweep_rigid_script(tmp_path):
    res = _script("sweep_rigid").main(
        ["--out", str(tmp_path), "--n-speeds", "4", "--methods", "exact,houbolt_reed"]
    )
    assert res["figure"].exists() and not res["errors"]
    onset = res["sweeps"]["exact"].onset
    assert onset.mode == "backward whirl"
    # the script's onset is the zero of the exact damping (independent root find, no sweep)
    speed, f_hz = exact_onset("rigid")
    assert onset.rotor_speed == pytest.approx(speed, rel=EXACT_ROOT_RTOL, abs=0)
    assert onset.frequency_hz == pytest.approx(f_hz, rel=EXACT_ROOT_RTOL, abs=0)
    # and the Houbolt-Reed onset that of the closed-form derivatives (observed 4.1e-11)
    hr = res["sweeps"]["houbolt_reed"].onset
    speed, f_hz = houbolt_reed_onset_rigid()
    assert hr.rotor_speed == pytest.approx(speed, rel=EXACT_ROOT_RTOL, abs=0)
    assert hr.frequency_hz == pytest.approx(f_hz, rel=EXACT_ROOT_RTOL, abs=0)


@pytest.mark.slow
def test_sweep_flap_script(tmp_path):
    res = _script("sweep_flap").main(["--out", str(tmp_path), "--n-speeds", "4", "--methods", "exact,cfrf"])
    assert res["figure"].exists() and not res["errors"]
    a, b = res["sweeps"]["exact"].onset, res["sweeps"]["cfrf"].onset
    speed, f_hz = exact_onset("flap")
    assert a.rotor_speed == pytest.approx(speed, rel=EXACT_ROOT_RTOL, abs=0)
    assert a.frequency_hz == pytest.approx(f_hz, rel=EXACT_ROOT_RTOL, abs=0)
    # cfrf on the identified spectra: observed 1.1e-5 (rotor speed); 5e-5 = 4.5x
    assert b.rotor_speed == pytest.approx(speed, rel=5e-5, abs=0)


# Cross-method agreement of the quick demo's flutter points with its exact method (rotor speed,
# frequency), a few times the observed differences. The acceptance limits (0.1 % rom and
# floquet, 1 % pk and g) are the ceilings. floquet: both root-found to rtol 1e-8 (observed
# 1.7e-15 and 7.4e-14, the same iterates); pk, g, cfrf: root-found to rtol 1e-6, which bounds
# the rigid case (observed 6.5e-8); rom: the confirming ROM's fit error (rigid 1.15e-5 and
# 1.9e-6, flap 3.85e-5 and 1.14e-5); flap pk, g, cfrf: the identified flap spectra (observed
# up to 1.8e-6 and 6.7e-7).
DEMO_AGREEMENT = {
    "rigid": {"floquet": (2e-8, 2e-8), "rom": (5e-5, 1e-5), "pk": (2e-6, 5e-7), "g": (2e-6, 5e-7),
              "cfrf": (2e-6, 5e-7)},
    "flap": {"floquet": (2e-8, 2e-8), "rom": (1.5e-4, 5e-5), "pk": (1e-5, 3e-6), "g": (1e-5, 3e-6),
             "cfrf": (1e-5, 3e-6)},
}


_BOOKKEEPING = ("case", "complete", "interrupted", "interrupted_stage")


def _flatten(tree, prefix=()):
    """{path tuple: leaf} of a summary, without timings, "_"-prefixed notes and the run's
    bookkeeping (the case string, the completeness flags; checked separately)."""
    out = {}
    for key, val in tree.items():
        if "timings" in key or key.startswith("_") or key in _BOOKKEEPING:
            continue
        if isinstance(val, dict) and val:
            out.update(_flatten(val, (*prefix, key)))
        else:
            out[(*prefix, key)] = val
    return out


def _stored_copy_tolerance(path):
    """Relative tolerance of one number of summary.json against the stored copy.

    Measured spread of the quick demo: two runs are bit-identical; running the methods in the
    reverse order moves the flutter points of the methods on identified spectra by up to 1.8e-6
    (flap rom; their root finds use the speeds other methods identified, rtol 1e-6, which also
    bounds independent root finds) and their frequencies by 4.8e-7; reversing the order of the
    strip sums in the propeller equations (a round-off change) moves the exact and Floquet
    flutter points by 1.1e-13 and the identification errors by 1.6e-4 (pulse) and 6.1e-4 (ROM)
    of their values (they are small differences of spectra, so round-off shows in them).
    """
    if path[0] == "spectra":
        return {"pulse": 2e-3, "rom": 5e-3}[path[-1]]
    method, quantity = path[2], path[3]
    if method in ("exact", "floquet", "houbolt_reed"):
        return 1e-12
    return 3e-6 if quantity == "frequency_hz" else 1e-5


@pytest.mark.slow
def test_demo_quick(tmp_path):
    """The demo end to end (coarse sweeps): every stage runs, summary.json holds every method
    for both blade models, the methods agree on the flutter point, the exact onset is the root
    of the exact damping, and every number equals the stored copy of whirlrom 0.1's quick demo
    (tests/data/demo_quick_summary.json) to what round-off and the root finders' tolerances can
    move. That stored copy is a regression guard for refactoring, NOT a truth: the checks
    against the exact linearisation come first."""
    rc = cli.main(["demo", "--out", str(tmp_path), "--quick", "--no-progress"])
    assert rc == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["errors"] == {}
    for blade in ("rigid", "flap"):
        methods = summary["flutter"][blade]
        assert set(methods) == {"rom", "pk", "g", "cfrf", "exact", "floquet", "houbolt_reed"}
        exact = methods["exact"]
        speed, f_hz = exact_onset(blade)
        assert exact["rotor_speed_rad_s"] == pytest.approx(speed, rel=EXACT_ROOT_RTOL, abs=0), blade
        assert exact["frequency_hz"] == pytest.approx(f_hz, rel=EXACT_ROOT_RTOL, abs=0), blade
        for m, (tol_speed, tol_freq) in DEMO_AGREEMENT[blade].items():
            assert methods[m]["rotor_speed_rad_s"] == pytest.approx(speed, rel=tol_speed), (blade, m)
            assert methods[m]["frequency_hz"] == pytest.approx(f_hz, rel=tol_freq), (blade, m)
            assert methods[m]["mode"] == "backward whirl"
        for key in ("rotor_speed_rad_s", "airspeed_m_s", "frequency_hz", "mode"):
            assert key in exact
    # identification and ROM against the exact spectra: observed pulse 1.4e-6 (rigid) and
    # 9.3e-7 (flap), ROM 1.8e-5 and 3.4e-5 (acceptance 1e-3)
    errors = {b: summary["spectra"][b]["errors_vs_exact"] for b in ("rigid", "flap")}
    assert errors["rigid"]["pulse"] < 5e-6 and errors["flap"]["pulse"] < 5e-6
    assert errors["rigid"]["rom"] < 1e-4 and errors["flap"]["rom"] < 1e-4
    houbolt = houbolt_reed_onset_rigid()[0]
    assert summary["flutter"]["rigid"]["houbolt_reed"]["rotor_speed_rad_s"] == pytest.approx(
        houbolt, rel=EXACT_ROOT_RTOL
    )
    assert summary["complete"] is True and summary["interrupted"] is False
    # every number, ROM state count and mode name against the stored copy
    new = _flatten(summary)
    stored = _flatten(json.loads((DATA / "demo_quick_summary.json").read_text()))
    assert new.keys() == stored.keys(), set(new) ^ set(stored)
    for path, value in stored.items():
        if isinstance(value, float):
            assert new[path] == pytest.approx(value, rel=_stored_copy_tolerance(path), abs=0), path
        else:  # ROM state counts, mode names
            assert new[path] == value, path
    for name in ("spectra_rigid.png", "spectra_flap.png", "sweep_rigid.png", "sweep_flap.png", "summary.txt"):
        assert (tmp_path / name).exists()
    # the saved sweep is the same result
    sw = whirlrom.FlutterSweep.load(tmp_path / "sweep_rigid_exact.h5")
    assert sw.onset.rotor_speed == pytest.approx(exact_rigid(summary), rel=1e-12, abs=0)


def exact_rigid(summary):
    return summary["flutter"]["rigid"]["exact"]["rotor_speed_rad_s"]


def test_cli_identify_fit_plot(tmp_path, capsys):
    spectra = tmp_path / "s.h5"
    rom = tmp_path / "r.h5"
    assert cli.main(["identify", "--blade", "rigid", "-o", str(spectra), "--n-frequencies", "201"]) == 0
    tm = whirlrom.TransferMatrix.load(spectra)
    assert tm.inputs == ("y", "z", "theta", "psi") and tm.n_freq == 201
    assert cli.main(["fit", str(spectra), "-o", str(rom)]) == 0
    assert "poles" in capsys.readouterr().out
    r = whirlrom.PropellerROM.load(rom)
    w = np.array([1.0, 100.0, 500.0])
    exact = whirlrom.PropellerModel(ref.propeller("rigid")).linearize(ref.operating_point()).transfer(w)
    got = r.transfer(w)
    # the ROM of 201 pulse-identified samples against the exact spectra: observed 6.1e-6 of
    # the largest entry; 3e-5 = 5x (acceptance 1e-3)
    assert np.max(np.abs(got - exact[:, :, [1, 2, 4, 5]])) < 3e-5 * np.max(np.abs(exact))
    fig = tmp_path / "p.png"
    assert cli.main(["plot-spectra", str(spectra), "-o", str(fig), "--entries", "My/theta"]) == 0
    assert fig.exists()


def test_cli_identify_from_toml(tmp_path):
    cfg = tmp_path / "run.toml"
    cfg.write_text(
        "[propeller]\nn_blades = 4\ntip_radius = 1.0\nhub_radius = 0.2\nchord = 0.15\nn_strips = 4\n"
        'design_advance_ratio = 0.692\n[propeller.blade]\nkind = "rigid"\n'
        '[operating_point]\nairspeed = 100.0\nrpm = 1380.0\n[model]\naero = "quasi-steady"\n'
    )
    out = tmp_path / "s.h5"
    assert cli.main(["identify", str(cfg), "-o", str(out), "--n-frequencies", "101"]) == 0
    tm = whirlrom.TransferMatrix.load(out)
    assert tm.operating_point.rotor_speed == pytest.approx(1380.0 * np.pi / 30.0)


def test_cli_errors_are_reported(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        "[propeller]\nn_blades = 3\ntip_radius = -1.0\nhub_radius = 0.2\nchord = 0.2\n"
        "design_advance_ratio = 0.7\n"
    )
    assert cli.main(["identify", str(bad), "-o", str(tmp_path / "x.h5")]) == 2
    assert "tip_radius" in capsys.readouterr().err
    assert cli.main(["fit", str(bad)]) == 2
    assert "HDF5" in capsys.readouterr().err
