"""The scripts in examples/ and the README's own-propeller example run (small settings), and
their numbers are checked on paths they do not share: the TOML file through ``whirlrom sweep``
against the Python script, maps against single coupled eigenproblems, the exported ROM against
the exact linearisation, the python-control interconnection against whirlrom's eigenproblem."""

from __future__ import annotations

import importlib.util
import math
import re
from pathlib import Path

import numpy as np
import pytest

import whirlrom
from whirlrom import cli
from whirlrom.config import load_config

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def _example(name):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _readme_block(lang: str, marker: str) -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = [b for b in re.findall(rf"```{lang}\n(.*?)```", text, flags=re.S) if marker in b]
    assert len(blocks) == 1, f"README.md: expected one {lang} block containing {marker!r}"
    return blocks[0]


def test_readme_shows_the_example_file():
    """The README's complete TOML file is examples/own_propeller.toml, verbatim."""
    assert _readme_block("toml", "[structure]") == (EXAMPLES / "own_propeller.toml").read_text(
        encoding="utf-8"
    )


def test_toml_through_the_command_line_equals_the_python_script(tmp_path, monkeypatch):
    """The non-reference propeller of examples/own_propeller.toml: ``whirlrom sweep`` on the file
    and examples/own_propeller_sweep.py (the case built with the API) give the same numbers."""
    out = tmp_path / "cli.h5"
    assert (
        cli.main(["sweep", str(EXAMPLES / "own_propeller.toml"), "-o", str(out), "--method", "exact", "-q"])
        == 0
    )
    from_file = whirlrom.FlutterSweep.load(out)
    res = _example("own_propeller_sweep").main(["--out", str(tmp_path / "py"), "--methods", "exact"])
    api = res["sweeps"]["exact"]
    assert res["figure"].exists()
    assert from_file.onset.rotor_speed == api.onset.rotor_speed
    assert from_file.onset.mode == api.onset.mode == "backward whirl"
    assert np.array_equal(from_file.eigenvalues, api.eigenvalues, equal_nan=True)
    assert np.array_equal(from_file.airspeeds, api.airspeeds)
    # the README's Python equivalent builds the same case and finds the same flutter point
    scope: dict = {}
    monkeypatch.chdir(tmp_path)  # the README's code writes own_exact.h5 where it runs
    exec(_readme_block("python", "Pylon2DOF("), scope)  # noqa: S102 - the README's own code
    assert scope["case"] == res["case"]
    # ... and it is the case the file describes, as the README says
    assert scope["case"] == load_config(EXAMPLES / "own_propeller.toml").case()
    assert scope["sweep"].onset.rotor_speed == api.onset.rotor_speed


def test_stability_map_example_against_single_eigenproblems(tmp_path):
    res = _example("stability_map").main(["--out", str(tmp_path), "--n", "4"])
    m, case = res["map"], res["case"]
    assert res["figure"].exists() and (tmp_path / "map.h5").exists()
    op = case.nominal_operating_point()
    lin = whirlrom.PropellerModel(case.propeller, case.aero).linearize(op)
    I_ = case.structure.inertia_pitch  # massless blades: the structure's inertia is the total
    for i, j in ((0, 0), (1, 3), (3, 2)):
        fy, fx = m.y[i], m.x[j]
        pylon = case.structure.replace(
            stiffness_pitch=I_ * (2 * math.pi * fx) ** 2, stiffness_yaw=I_ * (2 * math.pi * fy) ** 2
        )
        zeta = whirlrom.CoupledSystem(pylon, lin, op).structural_modes().damping_ratio.min()
        # observed 1e-15: the batched map and one eigenproblem are the same matrices
        assert m.damping[i, j] == pytest.approx(zeta, rel=1e-10, abs=1e-13)


def test_rom_export_against_the_exact_linearisation(tmp_path):
    res = _example("rom_export").main(["--out", str(tmp_path), "--n-frequencies", "401"])
    rom = res["rom"]
    z = np.load(tmp_path / "rom_statespace.npz")
    w = np.linspace(1.0, 2 * math.pi * 80.0, 57)
    s = 1j * w
    A, B, C = z["A"], z["B"], z["C"]
    H_np = np.stack(
        [
            C @ np.linalg.solve(si * np.eye(A.shape[0]) - A, B) + z["D0"] + z["D1"] * si + z["D2"] * si**2
            for si in s
        ]
    )
    # the exported matrices are the ROM (observed 1e-15)
    assert np.max(np.abs(H_np - rom.transfer(w))) < 1e-10 * np.max(np.abs(H_np))
    sys_, D1, D2 = res["control"]
    H_ctrl = np.moveaxis(sys_(s), -1, 0) + D1 * s[:, None, None] + D2 * s[:, None, None] ** 2
    assert np.max(np.abs(H_ctrl - H_np)) < 1e-10 * np.max(np.abs(H_np))
    exact = res["model"].linearize(res["op"]).transfer(w)
    cols = [whirlrom.labels.HUB_DOFS.index(d) for d in rom.inputs]
    err = np.max(np.abs(H_np - exact[:, :, cols])) / np.max(np.abs(exact[:, :, cols]))
    # observed 3e-5: identification and fit (tol 1e-5) against the exact spectra
    assert err < 3e-4


@pytest.mark.slow
def test_control_stability_example():
    res = _example("control_stability").main(["--n-frequencies", "401"])
    low, high = res["points"][0.8], res["points"][1.2]
    assert low["stable"] and not high["stable"]
    for pt in (low, high):
        ours = np.sort_complex(pt["poles"])
        theirs = np.sort_complex(pt["coupled"].eigenvalues)
        assert ours.size == theirs.size
        # observed 1e-12: the python-control interconnection equals whirlrom's ROM-augmented
        # eigenproblem (the two assemble the same linear system differently)
        d = np.abs(ours[:, None] - theirs[None, :]).min(axis=1)
        assert d.max() < 1e-8 * np.abs(theirs).max()
    # the unstable pole against the exact coupled linearisation at that speed
    case = _example("own_propeller_sweep").build_case()
    op = case.operating_point(high["rotor_speed"])
    lin = whirlrom.PropellerModel(case.propeller, case.aero).linearize(op)
    exact = whirlrom.CoupledSystem(case.structure, lin, op).eigenvalues
    lam = high["poles"][np.argmax(high["poles"].real)]
    nearest = exact[np.argmin(np.abs(exact - lam))]
    # observed 2e-5 (the ROM's fit error)
    assert abs(lam - nearest) < 1e-3 * abs(nearest)
