"""The [optimize] table (whirlrom.design.config): strict reading and the command's function.

The run through a TOML file is compared with the same problem through the Python API.
"""

from __future__ import annotations

import json
import math

import pytest

import whirlrom
from whirlrom import reference
from whirlrom.design import optimize_margins, read_optimize_table, run_optimize
from whirlrom.design.config import OPTIMIZE_KEYS, optimize_command

K0 = reference.PYLON_STIFFNESS

TOML = f"""
reference = "rigid"

[optimize]
objective = "sum"
max_operating_rpm = 1380.0
speed_margin = 1.15
n_speeds = 6
verify = false

[optimize.variables.stiffness_pitch]
lower = {0.2 * K0}
upper = {10 * K0}

[optimize.variables.stiffness_yaw]
tied_to = "stiffness_pitch"
"""


def test_table_is_read_into_solver_arguments():
    import tomllib

    s = read_optimize_table(tomllib.loads(TOML)["optimize"])
    a = dict(s.arguments)
    assert a["max_operating_speed"] == pytest.approx(1380.0 * math.pi / 30.0, rel=1e-15)
    assert a["variables"] == {
        "stiffness_pitch": {"lower": 0.2 * K0, "upper": 10 * K0},
        "stiffness_yaw": "stiffness_pitch",
    }
    assert a["n_speeds"] == 6 and a["verify"] is False and a["objective"] == "sum"
    # the schema is the one source of the reader's keys
    assert {k.name for k in OPTIMIZE_KEYS} >= {"objective", "speed_margin", "variables", "damping_floor_g"}


@pytest.mark.parametrize(
    "table, error, match",
    [
        (
            {"variables": {"stiffness_pitch": {"lower": 1, "upper": 2}}, "speed_margn": 1.1},
            ValueError,
            "unknown key.*speed_margn.*valid keys",
        ),
        (
            {"variables": {"stiffness_pitch": {"lower": 1, "upper": 2}}, "n_speeds": "many"},
            TypeError,
            "n_speeds must be of type integer",
        ),
        (
            {"variables": {"stiffness_pitch": {"lower": 1, "upper": 2}}, "verify": 1},
            TypeError,
            "verify must be of type boolean",
        ),
        (
            {"variables": {"stiffness_pitch": {"lower": 1, "upper": 2}}, "n_speeds": 6.0},
            TypeError,
            "n_speeds",
        ),
        (
            {
                "variables": {"stiffness_pitch": {"lower": 1, "upper": 2}},
                "max_operating_rpm": 1,
                "max_operating_speed": 2,
            },
            ValueError,
            "not both",
        ),
        ({}, ValueError, "needs design variables"),
        ({"variables": {"stiffness_pitch": {"lower": 1}}}, ValueError, "needs lower and upper"),
        (
            {"variables": {"stiffness_pitch": {"lower": 1, "upper": 2, "step": 1}}},
            ValueError,
            "unknown key.*step",
        ),
        ({"variables": {"stiffness_pitch": {"lower": "1", "upper": 2}}}, TypeError, "lower must be of type"),
        (
            {"variables": {"stiffness_yaw": {"tied_to": "stiffness_pitch", "lower": 1}}},
            ValueError,
            "tied_to takes no",
        ),
        ({"variables": {"stiffness_pitch": 3.0}}, TypeError, "must be a table"),
        (
            {
                "variables": {"stiffness_pitch": {"lower": 1, "upper": 2}},
                "objective": {"stiffness_pitch": "a"},
            },
            TypeError,
            "objective",
        ),
    ],
)
def test_bad_tables_are_refused_by_name(table, error, match):
    with pytest.raises(error, match=match):
        read_optimize_table(table)


def test_command_function_equals_the_python_api(tmp_path):
    cfg = tmp_path / "run.toml"
    cfg.write_text(TOML)
    out = tmp_path / "optimum.json"
    assert optimize_command(cfg, out) == 0
    got = json.loads(out.read_text())
    case = reference.case("rigid")
    ref = optimize_margins(
        case,
        {"stiffness_pitch": (0.2 * K0, 10 * K0), "stiffness_yaw": "stiffness_pitch"},
        max_operating_speed=1380.0 * math.pi / 30.0,
        n_speeds=6,
        verify=False,
        context=whirlrom.SweepContext(case),
    )
    assert got["status"] == "optimal" and got["case"] == case.name
    # the same problem on the same (deterministic) ROM: the same optimum to IPOPT's tolerance
    assert got["stiffness_pitch"] == pytest.approx(ref.parameters["stiffness_pitch"], rel=1e-9)
    assert got["verification"] is None


def test_command_refuses_unknown_tables_and_missing_folders(tmp_path):
    cfg = tmp_path / "run.toml"
    cfg.write_text(TOML.replace('reference = "rigid"', 'reference = "rigid"\n[structure]\nkind = "pylon"'))
    with pytest.raises(ValueError, match="unknown table.*structure"):
        optimize_command(cfg, tmp_path / "o.json")
    with pytest.raises(ValueError, match="output folder"):
        run_optimize(
            reference.case("rigid"),
            {"variables": {"stiffness_pitch": {"lower": 1e4, "upper": 2e5}}},
            out=tmp_path / "missing" / "o.json",
        )
