"""The stability-map study scripts in studies/ run with small settings, write their figure and
data, and their numbers agree with an independent path."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

import whirlrom
from whirlrom import reference as ref
from whirlrom.studies.maps import StabilityMap

ROOT = Path(__file__).resolve().parents[1]


def _script(name):
    spec = importlib.util.spec_from_file_location(f"study_{name}", ROOT / "studies" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _written(res, tmp_path):
    assert res["figure"].exists() and res["figure"].stat().st_size > 10_000
    for key, path in res["data"].items():
        m = StabilityMap.load(path)
        np.testing.assert_array_equal(m.damping, res["maps"][key].damping)
    numbers = json.loads(next(tmp_path.glob("*.json")).read_text())
    assert numbers.keys() == res["numbers"].keys()


def test_fig6_methods_script(tmp_path):
    res = _script("fig6_methods").main(["--out", str(tmp_path), "--n", "3", "--methods", "rom,floquet",
                                        "--no-progress"])
    _written(res, tmp_path)
    d = res["numbers"]["crossing_rel_diff_vs_floquet"]["rom"]
    # TM method (ROM of the identified spectra) against Floquet analysis of the periodic model
    # on the same grid edges: observed 1.1e-5 (issue's limit 1e-3)
    assert d["n"] >= 4 and d["unmatched"] == 0 and d["max_rel"] < 5e-5


def test_fig7_thrust_script(tmp_path):
    res = _script("fig7_thrust").main(["--out", str(tmp_path), "--n", "9", "--check-exact", "--no-progress"])
    _written(res, tmp_path)
    num = res["numbers"]
    for key in ("0 deg", "5 deg"):
        # quasi-steady: the ROM of the identified spectra against the exact linearisation;
        # observed 2.7e-7 (0 deg) and 1.3e-6 (5 deg)
        assert num["crossing_rel_diff_vs_exact"][key]["max_rel"] < 5e-6
    by_kind = num["unstable_area_by_kind_hz2"]
    assert by_kind["5 deg"]["flutter"] < by_kind["0 deg"]["flutter"]
    assert num["thrust_n"]["5 deg"] > 1000.0 and abs(num["thrust_n"]["0 deg"]) < 1e-6


def test_fig8_flapping_script(tmp_path):
    res = _script("fig8_flapping").main(["--out", str(tmp_path), "--n", "3", "--flap-hz", "30",
                                         "--check-exact", "--no-progress"])
    _written(res, tmp_path)
    d = res["numbers"]["crossing_rel_diff_vs_exact"]
    # ROM of the flap blades' identified spectra against the exact linearisation (with the
    # blade states): observed 4.0e-5 here, 1.3e-4 over 25 x 25 points (issue's limit 1e-3);
    # rigid blades 1.1e-5
    assert d["flap 30 Hz"]["n"] >= 1 and d["flap 30 Hz"]["max_rel"] < 2e-4
    assert d["rigid"]["max_rel"] < 5e-5
    areas = res["numbers"]["unstable_area_hz2"]
    assert areas["flap 30 Hz"] < areas["rigid"]  # flapping stabilises the reference rotor


def test_stiffness_rotor_speed_script(tmp_path):
    res = _script("flutter_boundary_stiffness").main(
        ["--out", str(tmp_path), "--n", "6", "--methods", "exact,houbolt_reed", "--no-progress"])
    _written(res, tmp_path)
    num = res["numbers"]
    assert num["reference_stiffness_grid_value"] == pytest.approx(ref.PYLON_STIFFNESS, rel=1e-15)
    onset = whirlrom.flutter_sweep(ref.case("rigid"), "exact").onset
    # two root finders at 1e-8 on the same model, other grids: observed 1.4e-10
    assert num["onset_rotor_speed_at_reference_stiffness"]["exact"] == pytest.approx(onset.rotor_speed,
                                                                                     rel=2e-8)
