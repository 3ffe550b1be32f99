"""The ``[optimize]`` table and ``whirlrom optimize``.

The table is part of the one schema of :mod:`whirlrom.config` (documented from it, defaults
checked against :func:`whirlrom.design.optimize_margins` itself); bad tables are refused with
the key, the file and the line; the command on a TOML file gives the same optimum as the Python
API on a case built by hand, follows the command line's conventions (outputs checked before
work, exit statuses, nothing half-written), and reports an infeasible problem as such.
"""

from __future__ import annotations

import inspect
import json
import math
import re
from pathlib import Path

import pytest

import whirlrom
from whirlrom import cli, reference
from whirlrom.config import ConfigError, ConfigTypeError, parse_config, read_optimize_table
from whirlrom.config.schema import REQUIRED, table
from whirlrom.design import optimize_margins, run_optimize

ROOT = Path(__file__).resolve().parents[1]
K0 = reference.PYLON_STIFFNESS


def rpm(x: float) -> float:
    """rad/s of ``x`` rpm, computed as the reader does (IPOPT's stopping point moves by ~7e-7
    relative with a one-ulp change of the maximum speed, so the comparison uses the same float)."""
    return x * math.pi / 30.0


TOML = f"""\
reference = "rigid"

[optimize]
objective = "sum"
max_operating_rpm = 1380.0
speed_margin = 1.15
n_speeds = 6
n_verify = 11

[optimize.variables.stiffness_pitch]
lower = {0.2 * K0}
upper = {10 * K0}

[optimize.variables.stiffness_yaw]
tied_to = "stiffness_pitch"
"""
SPEC = {"stiffness_pitch": (0.2 * K0, 10 * K0), "stiffness_yaw": "stiffness_pitch"}


def _line_of(text: str, pattern: str) -> int:
    for i, line in enumerate(text.splitlines(), start=1):
        if re.search(pattern, line):
            return i
    raise AssertionError(pattern)


@pytest.fixture(scope="module")
def api_optimum():
    """The file's problem through the Python API, on a case built without the reader."""
    case = reference.case("rigid")
    return optimize_margins(
        case, SPEC, max_operating_speed=rpm(1380.0), n_speeds=6, n_verify=11,
        context=whirlrom.SweepContext(case),
    )


# ---------------------------------------------------------------------------------------------
# the schema: one source, defaults the function's own
# ---------------------------------------------------------------------------------------------
def test_table_is_read_into_solver_arguments():
    cfg = parse_config(TOML, "run.toml")
    a = dict(cfg.optimize.arguments)
    assert a["max_operating_speed"] == pytest.approx(rpm(1380.0), rel=1e-15)
    assert a["variables"] == {
        "stiffness_pitch": {"lower": 0.2 * K0, "upper": 10 * K0},
        "stiffness_yaw": {"tied_to": "stiffness_pitch"},
    }
    assert a["n_speeds"] == 6 and a["objective"] == "sum" and "verify" not in a
    # the case is the file's: the reference case with its nominal speed
    case = cfg.optimize.case()
    assert case.structure == reference.case("rigid").structure
    assert case.nominal_rotor_speed == pytest.approx(reference.ROTOR_SPEED, rel=1e-15)
    # the schema-only reader gives the same arguments
    import tomllib

    assert read_optimize_table(tomllib.loads(TOML)) == a


def test_schema_defaults_are_the_functions_defaults():
    """A documented default that differs from what optimize_margins does cannot exist."""
    sig = inspect.signature(optimize_margins).parameters
    t = table("optimize")
    checked = 0
    for k in t.keys:
        if k.name in sig and k.default is not None and k.default is not REQUIRED:
            assert sig[k.name].default == k.default, k.name
            checked += 1
        elif k.name in sig:
            assert sig[k.name].default is None or k.name == "variables", k.name
    assert checked >= 12
    # every key reaches a keyword of the function (rpm forms through their rad/s keyword)
    alias = {"max_operating_rpm": "max_operating_speed", "min_rpm": "min_speed",
             "floor_max_rpm": "floor_max_speed"}
    assert all(alias.get(k.name, k.name) in sig for k in t.keys)


# (replaced in TOML, by what, error class, words the message must contain, pattern of its line)
BAD = [
    ("n_speeds = 6", "n_sppeds = 6", ConfigError, ["'n_sppeds'", "valid keys", "n_speeds"], r"^n_sppeds"),
    ("n_speeds = 6", 'n_speeds = "many"', ConfigTypeError, ["n_speeds", "integer", "'many'"], r"^n_speeds"),
    ("n_speeds = 6", "n_speeds = 6.0", ConfigTypeError, ["n_speeds", "integer"], r"^n_speeds"),
    ("n_speeds = 6", "verify = 1", ConfigTypeError, ["verify", "true or false"], r"^verify"),
    ("n_speeds = 6", 'hub = "fast"', ConfigError, ["hub", "'fast'", "'exact'"], r"^hub"),
    ("speed_margin = 1.15", "speed_margin = 0.9", ConfigError, ["speed_margin", ">= 1"], r"^speed_margin"),
    ("n_speeds = 6", "max_operating_speed = 144.5", ConfigError, ["max_operating_rpm", "max_operating_speed",
                                                                   "only one"], r"^max_operating_speed"),
    # empty bounds, unknown variable name, ties, initial values
    (f"upper = {10 * K0}", "upper = 1000.0", ConfigError, ["variables.stiffness_pitch.upper", "empty bounds"],
     r"^upper = 1000"),
    (f"upper = {10 * K0}", f"upper = {0.2 * K0}", ConfigError, ["stiffness_pitch.upper", "empty bounds"],
     rf"^upper = {0.2 * K0}"),
    ("[optimize.variables.stiffness_pitch]", "[optimize.variables.stiffnes_pitch]", ConfigError,
     ["variables.stiffnes_pitch", "unknown design parameter", "stiffness_pitch"],
     r"^\[optimize.variables.stiffnes"),
    ('tied_to = "stiffness_pitch"', 'tied_to = "stiffness_pich"', ConfigError,
     ["variables.stiffness_yaw", "'stiffness_pich'", "not a free design variable"],
     r"^\[optimize.variables.stiffness_yaw\]"),
    ('tied_to = "stiffness_pitch"', 'tied_to = "stiffness_pitch"\nlower = 1.0', ConfigError,
     ["stiffness_yaw.lower", "tied_to takes no other key"], r"^lower = 1.0"),
    (f"upper = {10 * K0}", f"upper = {10 * K0}\nstep = 2.0", ConfigError,
     ["stiffness_pitch.step", "unknown key 'step'", "lower, upper, initial, tied_to"], r"^step"),
    (f"upper = {10 * K0}", f"upper = {10 * K0}\ninitial = {20 * K0}", ConfigError,
     ["stiffness_pitch.initial", "within the bounds"], r"^initial"),
    (f"lower = {0.2 * K0}", 'lower = "small"', ConfigTypeError,
     ["stiffness_pitch.lower", "number", "'small'"], r'^lower = "small"'),
    (f"lower = {0.2 * K0}", "lower = -1.0", ConfigError, ["stiffness_pitch.lower", ">= 0"], r"^lower = -1"),
    (f"lower = {0.2 * K0}\n", "", ConfigError, ["variables.stiffness_pitch", "missing lower"],
     r"^\[optimize.variables.stiffness_pitch\]"),
    ("[optimize.variables.stiffness_yaw]",
     "[optimize.variables.pitch_frequency_hz]\nlower = 1.0\nupper = 9.0\n[optimize.variables.stiffness_yaw]",
     ConfigError, ["variables.", "both set the stiffness"],
     r"^\[optimize.variables.(stiffness_pitch|pitch_frequency_hz)\]"),
    # speed ranges that do not fit, objective weights of parameters nothing sets
    ("n_speeds = 6", "min_rpm = 5000.0", ConfigError, ["min_rpm", "min_speed must be <", "rpm x pi/30"],
     r"^min_rpm"),
    ("n_speeds = 6", "damping_floor_g = 0.03\nfloor_max_rpm = 100.0", ConfigError, ["floor_max_rpm"],
     r"^floor_max_rpm"),
    ('objective = "sum"', 'objective = "mass"', ConfigError, ["objective", "\"sum\"", "'mass'"],
     r"^objective"),
    ('objective = "sum"', "objective = { damping_yaw = 1.0 }", ConfigError,
     ["objective.damping_yaw", "no design variable sets"], r"^objective"),
    ('objective = "sum"', "objective = 3", ConfigTypeError, ["objective", "\"sum\" or a table"],
     r"^objective"),
    # no variables at all
    (TOML[TOML.index("[optimize.variables.stiffness_pitch]"):], "", ConfigError,
     ["missing required key 'variables'"], r"^\[optimize\]"),
]


@pytest.mark.parametrize("old, new, error, words, line_pattern", BAD,
                         ids=[f"{i}:{b[1][:32]}" for i, b in enumerate(BAD)])
def test_bad_tables_name_the_key_file_and_line(old, new, error, words, line_pattern):
    assert old in TOML
    text = TOML.replace(old, new, 1)
    with pytest.raises(error) as info:
        parse_config(text, "run.toml")
    msg = str(info.value)
    for w in words:
        assert w in msg, (w, msg)
    line = _line_of(text, line_pattern)
    assert info.value.line == line and msg.startswith(f"run.toml:{line}: [optimize]"), msg


MODAL = """\
reference = "rigid"

[structure]
kind = "modal"
dofs = ["theta", "psi"]
mass = [[40.0, 0.0], [0.0, 40.0]]
stiffness = [[80000.0, 0.0], [0.0, 80000.0]]
hub_shapes = [[0.0, 0.0], [0.0, 0.5], [-0.5, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]

[optimize]
n_speeds = 4

[optimize.variables."stiffness[theta]"]
lower = 1e4
upper = 2e5

[optimize.variables."stiffness[psi]"]
tied_to = "stiffness[theta]"
"""


@pytest.mark.parametrize("old, new, words, line_pattern", [
    ("upper = 2e5", "upper = 1e3", ['variables.stiffness[theta].upper', "empty bounds"], r"^upper = 1e3"),
    ('"stiffness[psi]"]', '"stiffness[phi]"]', ["variables.stiffness[phi]", "'stiffness[psi]'"],
     r'stiffness\[phi\]"\]$'),
])
def test_modal_parameters_are_quoted_keys_located_by_their_line(old, new, words, line_pattern):
    cfg = parse_config(MODAL, "modal.toml")
    assert cfg.optimize.arguments["variables"] == {
        "stiffness[theta]": {"lower": 1e4, "upper": 2e5}, "stiffness[psi]": {"tied_to": "stiffness[theta]"}}
    text = MODAL.replace(old, new)
    with pytest.raises(ConfigError) as info:
        parse_config(text, "modal.toml")
    for w in words:
        assert w in str(info.value), (w, str(info.value))
    assert info.value.line == _line_of(text, line_pattern)


def test_an_optimisation_of_a_propeller_of_its_own_needs_its_structure():
    own = TOML.replace('reference = "rigid"\n', """\
[propeller]
n_blades = 3
tip_radius = 1.0
hub_radius = 0.2
chord = 0.2
design_advance_ratio = 0.7

[operating_point]
airspeed = 100.0
rpm = 1200.0
""")
    with pytest.raises(ConfigError, match=r"\[optimize\] needs a \[structure\] table"):
        parse_config(own, "own.toml")


# ---------------------------------------------------------------------------------------------
# the command
# ---------------------------------------------------------------------------------------------
def test_command_equals_the_python_api(tmp_path, api_optimum, capsys):
    cfg = tmp_path / "run.toml"
    cfg.write_text(TOML)
    out = tmp_path / "optimum.json"
    assert cli.main(["optimize", str(cfg), "-o", str(out), "-q"]) == 0
    got = json.loads(out.read_text())
    ref = api_optimum
    assert ref.success and got["status"] == "optimal" and got["case"] == "reference rigid, wagner"
    assert got["whirlrom_kind"] == "MarginOptimum" and got["whirlrom_version"] == whirlrom.__version__
    assert got["schema_version"] == 1 and got["created"].endswith("+00:00")
    # the same problem on the same (deterministic) identified ROM: the same optimum (observed
    # identical to the last digit)
    assert got["stiffness_pitch"] == pytest.approx(ref.parameters["stiffness_pitch"], rel=1e-12)
    assert got["stiffness_yaw"] == got["stiffness_pitch"]
    assert got["verification"]["passed"] and ref.verification.passed
    assert got["verification"]["onset_speed_rad_s"] == pytest.approx(ref.verification.onset_speed, rel=1e-12)
    printed = capsys.readouterr()
    assert "status optimal" in printed.out and "exact verification: passed" in printed.out
    assert printed.err == ""  # --quiet: no stage messages
    assert sorted(p.name for p in tmp_path.iterdir()) == ["optimum.json", "run.toml"]  # no temporary left


OWN = """\
[propeller]
n_blades = 3
tip_radius = 1.0
hub_radius = 0.2
chord = 0.2
n_strips = 4
design_advance_ratio = 0.7

[operating_point]
airspeed = 100.0
rpm = 1300.0

[structure]
kind = "pylon"
pivot_distance = 0.8
inertia_pitch = 40.0
inertia_yaw = 40.0
pitch_frequency_hz = 6.0
yaw_frequency_hz = 6.0
polar_inertia = 2.0

[optimize]
n_speeds = 6
n_verify = 11

[optimize.variables.stiffness_pitch]
lower = 1e3
upper = 1e6

[optimize.variables.stiffness_yaw]
tied_to = "stiffness_pitch"
"""


def test_command_on_a_propeller_of_its_own(tmp_path):
    """The case is the one the file describes (propeller, operating point, structure): the
    command's optimum equals the API's on the case built by hand."""
    cfg = tmp_path / "own.toml"
    cfg.write_text(OWN)
    out = tmp_path / "own.json"
    assert cli.main(["optimize", str(cfg), "-o", str(out), "-q"]) == 0
    got = json.loads(out.read_text())
    prop = whirlrom.Propeller(n_blades=3, tip_radius=1.0, hub_radius=0.2, chord=0.2, n_strips=4,
                              design_advance_ratio=0.7, blade=whirlrom.RigidBlade())
    k6 = 40.0 * (2 * math.pi * 6.0) ** 2  # massless blades: the structure's inertia is the total
    pylon = whirlrom.Pylon2DOF(pivot_distance=0.8, inertia_pitch=40.0, inertia_yaw=40.0, stiffness_pitch=k6,
                               stiffness_yaw=k6, polar_inertia=2.0)
    om = rpm(1300.0)
    case = whirlrom.WhirlCase(propeller=prop, structure=pylon, aero="wagner",
                              advance_ratio=100.0 / (om * 1.0), fit_options={"tol": 1e-5},
                              nominal_rotor_speed=om, name="own")
    ref = optimize_margins(case, {"stiffness_pitch": (1e3, 1e6), "stiffness_yaw": "stiffness_pitch"},
                           n_speeds=6, n_verify=11)
    assert ref.success and got["status"] == "optimal"
    # same case, same deterministic ROM and solver path: observed identical
    assert got["stiffness_pitch"] == pytest.approx(ref.parameters["stiffness_pitch"], rel=1e-12)
    # the file's pylon is the starting design ("sum" of the one variable the two tied share)
    assert got["initial_objective"] == pytest.approx(k6, rel=1e-12)
    # the constrained range is 0.25 .. 1.15 x the file's operating point
    speeds = got["constraint_speeds_rad_s"]
    assert speeds[0] == pytest.approx(0.25 * om, rel=1e-12)
    assert speeds[-1] == pytest.approx(1.15 * om, rel=1e-12)
    assert got["verification"]["passed"]


def test_run_optimize_takes_a_raw_table(tmp_path, api_optimum):
    import tomllib

    case = reference.case("rigid")
    res = run_optimize(case, tomllib.loads(TOML)["optimize"], out=tmp_path / "o.json")
    assert res.parameters["stiffness_pitch"] == pytest.approx(api_optimum.parameters["stiffness_pitch"],
                                                              rel=1e-12)
    assert json.loads((tmp_path / "o.json").read_text())["status"] == "optimal"
    with pytest.raises(ConfigError, match="unknown key 'speed_margn'"):
        run_optimize(case, {"speed_margn": 1.1,
                            "variables": {"stiffness_pitch": {"lower": 1e4, "upper": 2e5}}})
    with pytest.raises(ValueError, match="output folder"):
        run_optimize(case, {"variables": {"stiffness_pitch": {"lower": 1e4, "upper": 2e5}}},
                     out=tmp_path / "missing" / "o.json")


@pytest.mark.parametrize(
    "text, args, words",
    [
        (TOML.replace("n_speeds = 6", "n_sppeds = 6"), [], ["run.toml:7:", "'n_sppeds'", "valid keys"]),
        (TOML.replace(f"upper = {10 * K0}", "upper = 1000.0"), [], ["stiffness_pitch.upper", "empty bounds"]),
        (TOML.replace("stiffness_pitch]", "stiffness_roll]"), [],
         ["variables.stiffness_roll", "valid names"]),
        (TOML.split("[optimize]")[0], [], ["needs an [optimize] table"]),
        (TOML, ["-o", "{tmp}/missing/o.json"], ["-o/--output", "does not exist"]),
        (TOML, ["-o", "{tmp}/o.h5"], ["-o/--output", ".json"]),
    ],
)
def test_bad_inputs_exit_2_before_any_work(tmp_path, capsys, monkeypatch, text, args, words):
    import whirlrom.design.optimize as opt

    def refuse(*a, **k):  # the check is before any work: nothing may be computed
        raise AssertionError("optimize_margins called on a bad input")

    monkeypatch.setattr(opt, "optimize_margins", refuse)
    cfg = tmp_path / "run.toml"
    cfg.write_text(text)
    args = [a.format(tmp=tmp_path) for a in args] or ["-o", str(tmp_path / "o.json")]
    assert cli.main(["optimize", str(cfg), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("whirlrom optimize: error: ")
    for w in words:
        assert w in err, (w, err)
    assert not list(tmp_path.glob("*.json")) and not list(tmp_path.glob(".*"))


def test_infeasible_problem_is_reported_as_such(tmp_path, capsys):
    # the isotropic optimum (~3.1 K0) lies above the upper bound
    text = TOML.replace(f"upper = {10 * K0}", f"upper = {2.5 * K0}").replace(f"lower = {0.2 * K0}",
                                                                            f"lower = {0.5 * K0}")
    cfg = tmp_path / "run.toml"
    cfg.write_text(text)
    out = tmp_path / "o.json"
    assert cli.main(["optimize", str(cfg), "-o", str(out), "-q"]) == 1
    got = json.loads(out.read_text())
    assert got["status"] == "infeasible" and got["max_violation"] > 1e-3
    assert not got["verification"]["passed"]
    err = capsys.readouterr().err
    assert "whirlrom optimize: infeasible:" in err and "widen the bounds" in err


def test_interrupted_command_leaves_no_file(tmp_path, capsys, monkeypatch):
    import whirlrom.design.optimize as opt

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(opt, "optimize_margins", interrupted)
    cfg = tmp_path / "run.toml"
    cfg.write_text(TOML)
    assert cli.main(["optimize", str(cfg), "-o", str(tmp_path / "o.json")]) == 130
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.toml"]
    assert "interrupted" in capsys.readouterr().err


@pytest.mark.slow
def test_example_file(tmp_path):
    """examples/optimize_pylon.toml (the issue's isotropic reference problem, full settings):
    the command's optimum is the API's and passes its exact verification."""
    out = tmp_path / "optimum.json"
    assert cli.main(["optimize", str(ROOT / "examples" / "optimize_pylon.toml"), "-o", str(out), "-q"]) == 0
    got = json.loads(out.read_text())
    case = reference.case("rigid")
    spec = {"stiffness_pitch": (1.2633e3, 2.5266e5), "stiffness_yaw": "stiffness_pitch"}
    ref = optimize_margins(case, spec, max_operating_speed=rpm(1380.0), min_speed=rpm(345.0), verify=False)
    assert got["stiffness_pitch"] == pytest.approx(ref.parameters["stiffness_pitch"], rel=1e-12)
    assert got["verification"]["passed"] and got["verification"]["n_speeds"] >= 61
