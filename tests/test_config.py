"""Run-definition files: the schema is the one source of the reader and of its documentation
page; every bad input is refused with the right error type, naming the key, the file and the
line; good inputs build the same objects as the Python API."""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import whirlrom
from whirlrom import reference as ref
from whirlrom.config import ConfigError, ConfigTypeError, load_config, parse_config, schema_markdown
from whirlrom.config.docs import EXAMPLE
from whirlrom.config.locate import KeyLines
from whirlrom.config.schema import SCHEMA

ROOT = Path(__file__).resolve().parents[1]

OWN = """\
[propeller]
n_blades = 4
tip_radius = 1.2
hub_radius = 0.25
chord = 0.15
design_advance_ratio = 0.7

[operating_point]
airspeed = 90.0
rpm = 1200.0

[structure]
kind = "pylon"
pivot_distance = 0.9
inertia_pitch = 50.0
inertia_yaw = 50.0
pitch_frequency_hz = 4.0
yaw_frequency_hz = 4.5
polar_inertia = 3.0

[sweep]
method = "exact"
rpm = [300.0, 600.0, 900.0, 1200.0, 1500.0]
"""


def _line_of(text: str, pattern: str) -> int:
    """1-based line of the first line of ``text`` matching ``pattern`` (the test's own count)."""
    for i, line in enumerate(text.splitlines(), start=1):
        if re.search(pattern, line):
            return i
    raise AssertionError(pattern)


# ---------------------------------------------------------------------------------------------
# one source: the documentation page is the schema's
# ---------------------------------------------------------------------------------------------
def test_docs_page_is_generated_from_the_schema():
    page = (ROOT / "docs" / "configuration.md").read_text(encoding="utf-8")
    assert page == schema_markdown(), (
        "docs/configuration.md differs from the schema; regenerate it with "
        "python -c \"import whirlrom.config as c; print(c.schema_markdown(), end='')\" "
        "> docs/configuration.md"
    )


def test_every_schema_key_is_documented_and_read():
    """Every key of every table appears in the page, and the reader accepts every key the page
    lists (a key documented but refused, or read but undocumented, cannot exist)."""
    page = schema_markdown()
    for t in SCHEMA:
        for k in t.keys + tuple(k for var in t.variants for k in var.keys):
            assert f"| `{k.name}` |" in page, (t.path, k.name)


def test_the_documented_example_and_the_readme_file_are_valid():
    cfg = parse_config(EXAMPLE, "example.toml")
    assert cfg.propeller.n_blades == 4 and cfg.sweep.methods == ("exact", "houbolt_reed")
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```toml\n(.*?)```", readme, flags=re.S)
    assert blocks, "README.md shows a complete TOML file"
    for b in blocks:
        parse_config(b, "README.md")


# ---------------------------------------------------------------------------------------------
# good files build what the Python API builds
# ---------------------------------------------------------------------------------------------
def test_own_propeller_file_builds_the_api_objects():
    cfg = parse_config(OWN, "own.toml")
    prop = whirlrom.Propeller(
        n_blades=4, tip_radius=1.2, hub_radius=0.25, chord=0.15, design_advance_ratio=0.7
    )
    assert cfg.propeller == prop
    om = 1200.0 * math.pi / 30.0
    assert cfg.operating_point == whirlrom.OperatingPoint(airspeed=90.0, rotor_speed=om)
    # massless blades: the uncoupled frequency is sqrt(K / I) with the structure's inertia alone
    kp, ky = 50.0 * (2 * math.pi * 4.0) ** 2, 50.0 * (2 * math.pi * 4.5) ** 2
    assert cfg.structure == whirlrom.Pylon2DOF(
        pivot_distance=0.9,
        inertia_pitch=50.0,
        inertia_yaw=50.0,
        stiffness_pitch=kp,
        stiffness_yaw=ky,
        polar_inertia=3.0,
    )
    case = cfg.case()
    assert case.advance_ratio == pytest.approx(90.0 / (om * 1.2), rel=1e-15)
    assert case.rotor_speeds == pytest.approx(
        np.array([300.0, 600.0, 900.0, 1200.0, 1500.0]) * math.pi / 30, rel=1e-15
    )
    assert np.allclose(case.airspeed(om), 90.0, rtol=1e-15)


def test_frequencies_with_blade_mass_use_the_total_inertia():
    """The reference flap pylon is defined by 4 Hz with the total inertia 40 kg m^2 although the
    structure carries only 40 - (M_b a^2 + J_b/2); the file's frequency must give the same spring
    (reference.pylon computes it independently, from PYLON_STIFFNESS)."""
    pylon = ref.pylon("flap")
    text = (
        'reference = "flap"\n[structure]\nkind = "pylon"\n'
        f"pivot_distance = {pylon.pivot_distance!r}\ninertia_pitch = {pylon.inertia_pitch!r}\n"
        f"inertia_yaw = {pylon.inertia_yaw!r}\npitch_frequency_hz = 4.0\nyaw_frequency_hz = 4.0\n"
    )
    cfg = parse_config(text, "flap.toml")
    assert cfg.structure.polar_inertia == 0.0  # the blades' polar inertia is in the model
    # observed: equal to round-off (the two formulas associate the products differently)
    assert cfg.structure.stiffness_pitch == pytest.approx(ref.PYLON_STIFFNESS, rel=1e-13)
    assert cfg.structure.stiffness_yaw == pytest.approx(ref.PYLON_STIFFNESS, rel=1e-13)


def test_reference_file_defaults_and_overrides():
    cfg = parse_config('reference = "rigid"\n', "r.toml")
    assert cfg.propeller == ref.propeller("rigid")
    assert cfg.operating_point == ref.operating_point()
    assert cfg.structure == ref.pylon("rigid")
    # a rotor speed without airspeed stays on the reference's constant-advance-ratio line
    cfg = parse_config('reference = "rigid"\n[operating_point]\nrpm = 1200.0\n', "r.toml")
    om = 1200.0 * math.pi / 30
    assert cfg.operating_point.airspeed == pytest.approx(ref.ADVANCE_RATIO * om * ref.TIP_RADIUS, rel=1e-15)
    cfg = parse_config('reference = "flap"\nincidence_deg = 5.0\n[sweep]\nmethod = "exact"\n', "r.toml")
    assert cfg.propeller == ref.propeller("flap", incidence_deg=5.0)
    assert cfg.case().rotor_speeds == ref.case("flap").rotor_speeds


def test_modal_structure_inline_and_from_a_file(tmp_path):
    """A pylon written as a modal structure (inline, and as an .npz file) is the pylon's own
    ModalStructure (Pylon2DOF.to_modal, an independent construction)."""
    pyl = whirlrom.Pylon2DOF(
        pivot_distance=0.9,
        inertia_pitch=50.0,
        inertia_yaw=55.0,
        stiffness_pitch=3e4,
        stiffness_yaw=4e4,
        damping_pitch=10.0,
        damping_yaw=12.0,
        polar_inertia=3.0,
    )
    m = pyl.to_modal()

    def mat(a):
        return "[" + ", ".join("[" + ", ".join(repr(float(x)) for x in row) + "]" for row in a) + "]"

    head = OWN.split("[structure]")[0]
    inline = (
        head + '[structure]\nkind = "modal"\ndofs = ["theta", "psi"]\n'
        f"mass = {mat(m.M)}\nstiffness = {mat(m.K)}\ndamping = {mat(m.D_viscous)}\n"
        f"gyro = {mat(m.gyro)}\nhub_shapes = {mat(m.Phi_hub)}\n"
    )
    np.savez(
        tmp_path / "pylon.npz",
        mass=m.M,
        stiffness=m.K,
        damping=m.D_viscous,
        gyro=m.gyro,
        hub_shapes=m.Phi_hub,
        dofs=np.array(["theta", "psi"]),
    )
    (tmp_path / "run.toml").write_text(head + '[structure]\nkind = "modal"\nfile = "pylon.npz"\n')
    for s in (parse_config(inline, "inline.toml").structure, load_config(tmp_path / "run.toml").structure):
        assert s.dofs == ("theta", "psi")
        for a, b in ((s.M, m.M), (s.K, m.K), (s.D(7.0), m.D(7.0)), (s.Phi, m.Phi)):
            assert np.array_equal(a, b)


def test_sweep_grids():
    head = OWN.split("[sweep]")[0]
    cfg = parse_config(head + "[sweep]\nrotor_speeds = { start = 40.0, stop = 160.0, num = 7 }\n", "s.toml")
    assert cfg.sweep.rotor_speeds == pytest.approx(np.linspace(40.0, 160.0, 7), rel=1e-15)
    assert cfg.sweep.methods == ("rom",)  # the default of flutter_sweep
    cfg = parse_config(head + '[sweep]\nmethods = ["exact", "pk"]\nrpm = [500, 1000]\n', "s.toml")
    assert cfg.sweep.methods == ("exact", "pk")
    assert cfg.sweep.rotor_speeds == pytest.approx((500 * math.pi / 30, 1000 * math.pi / 30), rel=1e-15)


# ---------------------------------------------------------------------------------------------
# bad inputs: error type, the key named, the file and the line
# ---------------------------------------------------------------------------------------------
# (what is replaced in OWN, by what, the error class, text the message must contain, the
#  pattern of the line the error must point to)
BAD = [
    # unknown tables and keys, by name, with the valid ones
    (
        "[operating_point]",
        "[operating-point]",
        ConfigError,
        ["[operating-point]", "[operating_point]"],
        r"^\[operating-point\]",
    ),
    (
        "airspeed = 90.0",
        "airspeed = 90.0\nspeed = 3.0",
        ConfigError,
        ["'speed'", "valid keys", "airspeed"],
        r"^speed",
    ),
    (
        "[sweep]",
        '[model]\naerodynamics = "wagner"\n[sweep]',
        ConfigError,
        ["'aerodynamics'", "aero"],
        r"^aerodynamics",
    ),
    (
        "[sweep]",
        '[model]\naero = "vortex"\n[sweep]',
        ConfigError,
        ["aero", "'vortex'", "quasi-steady"],
        r'^aero = "vortex"',
    ),
    ("[sweep]", "refrence = 1\n[sweep]", ConfigError, ["'refrence'"], r"^refrence"),
    (
        "polar_inertia = 3.0",
        "polar_inertia = 3.0\nmass = [[1.0]]",
        ConfigError,
        ["'mass'", "modal"],
        r"^mass",
    ),
    (
        'kind = "pylon"',
        'kind = "beam"',
        ConfigError,
        ["kind", "'beam'", "'pylon'", "'modal'"],
        r'^kind = "beam"',
    ),
    (
        "[sweep]",
        '[propeller.blade]\nkind = "elastic"\n[sweep]',
        ConfigError,
        ["kind", "'elastic'", "'flap'"],
        r'^kind = "elastic"',
    ),
    (
        'method = "exact"',
        'method = "exakt"',
        ConfigError,
        ["method", "'exakt'", "'exact'"],
        r'^method = "exakt"',
    ),
    # wrong types: key, expected type, the value
    (
        "rpm = 1200.0",
        'rpm = "fast"',
        ConfigTypeError,
        ["rpm", "number", "'fast'", "string"],
        r'^rpm = "fast"',
    ),
    ("n_blades = 4", "n_blades = 4.0", ConfigTypeError, ["n_blades", "integer", "4.0"], r"^n_blades"),
    ("n_blades = 4", "n_blades = true", ConfigTypeError, ["n_blades", "integer", "True"], r"^n_blades"),
    ("chord = 0.15", 'chord = "0.15+1j"', ConfigTypeError, ["chord", "number"], r"^chord"),
    (
        "pitch_frequency_hz = 4.0",
        "pitch_frequency_hz = [4.0]",
        ConfigTypeError,
        ["pitch_frequency_hz", "number"],
        r"^pitch_frequency_hz",
    ),
    ('method = "exact"', 'method = ["exact"]', ConfigTypeError, ["method", "string"], r"^method"),
    ("rpm = [300.0", 'rpm = ["300"', ConfigTypeError, ["rpm", "entry 0", "number"], r'^rpm = \["300"'),
    ('kind = "pylon"', "kind = 3", ConfigTypeError, ["kind", "string"], r"^kind = 3"),
    # values: non-finite, out of range, rules between keys
    ("airspeed = 90.0", "airspeed = nan", ConfigError, ["airspeed", "finite", "nan"], r"^airspeed"),
    ("airspeed = 90.0", "airspeed = inf", ConfigError, ["airspeed", "finite"], r"^airspeed"),
    ("airspeed = 90.0", "airspeed = -5.0", ConfigError, ["airspeed", ">= 0"], r"^airspeed"),
    ("n_blades = 4", "n_blades = 1", ConfigError, ["n_blades", ">= 2"], r"^n_blades"),
    ("tip_radius = 1.2", "tip_radius = 0.0", ConfigError, ["tip_radius", "> 0"], r"^tip_radius"),
    ("hub_radius = 0.25", "hub_radius = 1.5", ConfigError, ["hub_radius", "tip_radius"], r"^hub_radius"),
    ("chord = 0.15", "chord = [0.1, 0.2]", ConfigError, ["chord", "per strip"], r"^chord"),
    ("inertia_pitch = 50.0", "inertia_pitch = 0.0", ConfigError, ["inertia_pitch", "> 0"], r"^inertia_pitch"),
    (
        "pitch_frequency_hz = 4.0",
        "pitch_frequency_hz = 4.0\nstiffness_pitch = 1e4",
        ConfigError,
        ["stiffness_pitch", "pitch_frequency_hz", "only one"],
        r"^(pitch_frequency_hz|stiffness_pitch)",
    ),
    (
        "pitch_frequency_hz = 4.0",
        "",
        ConfigError,
        ["stiffness_pitch", "pitch_frequency_hz", "missing"],
        r"^\[structure\]",
    ),
    ("polar_inertia = 3.0", "", ConfigError, ["polar_inertia", "massless"], r"^\[structure\]"),
    ("design_advance_ratio = 0.7", "", ConfigError, ["design_advance_ratio", "pitch_deg"], r"^\[propeller\]"),
    (
        "rpm = 1200.0",
        "rpm = 1200.0\nrotor_speed = 125.0",
        ConfigError,
        ["rpm", "rotor_speed", "only one"],
        r"^rotor_speed",
    ),
    ("airspeed = 90.0", "", ConfigError, ["airspeed", "operating_point"], r"^\[operating_point\]"),
    (
        "rpm = [300.0, 600.0, 900.0, 1200.0, 1500.0]",
        "rpm = [300.0, 200.0]",
        ConfigError,
        ["rpm", "increasing"],
        r"^rpm = \[300",
    ),
    (
        "rpm = [300.0, 600.0, 900.0, 1200.0, 1500.0]",
        "rpm = [300.0]",
        ConfigError,
        ["rpm", "at least 2"],
        r"^rpm = \[300",
    ),
    (
        "rpm = [300.0, 600.0, 900.0, 1200.0, 1500.0]",
        "rpm = { start = 300.0, stop = 100.0, num = 5 }",
        ConfigError,
        ["rpm", "stop", "start"],
        r"^rpm = \{",
    ),
    (
        "rpm = [300.0, 600.0, 900.0, 1200.0, 1500.0]",
        "rpm = { start = 300.0, stop = 900.0, n = 5 }",
        ConfigError,
        ["rpm", "'n'", "num"],
        r"^rpm = \{",
    ),
    (
        "rpm = [300.0, 600.0, 900.0, 1200.0, 1500.0]",
        "rpm = [0.0, 100.0]",
        ConfigError,
        ["rpm", "> 0"],
        r"^rpm = \[0",
    ),
    ("[sweep]", "[sweep]\nflutter_rtol = 0.0", ConfigError, ["flutter_rtol", "> 0"], r"^flutter_rtol"),
    # structure missing for a sweep
    (OWN[OWN.index("[structure]") : OWN.index("[sweep]")], "", ConfigError, ["[structure]"], r"^\[sweep\]"),
    # both the reference and a propeller of its own
    (
        "[propeller]",
        'reference = "rigid"\n[propeller]',
        ConfigError,
        ["reference", "[propeller]"],
        r"^\[propeller\]",
    ),
    # not TOML at all
    ("n_blades = 4", "n_blades = ", ConfigError, ["not valid TOML"], r"^n_blades"),
]


@pytest.mark.parametrize(
    "old, new, error, words, line_pattern", BAD, ids=[f"{i}:{b[1][:30]}" for i, b in enumerate(BAD)]
)
def test_bad_input_names_the_key_file_and_line(old, new, error, words, line_pattern):
    assert old in OWN
    text = OWN.replace(old, new, 1)
    with pytest.raises(error) as info:
        parse_config(text, "own.toml")
    exc = info.value
    msg = str(exc)
    for w in words:
        assert w in msg, (w, msg)
    assert exc.path == "own.toml"
    expected_line = _line_of(text, line_pattern)
    assert exc.line == expected_line, msg
    assert msg.startswith(f"own.toml:{expected_line}: "), msg
    if error is ConfigTypeError:
        assert isinstance(exc, TypeError) and isinstance(exc, ValueError)


def test_bad_modal_files(tmp_path):
    head = OWN.split("[structure]")[0]
    (tmp_path / "run.toml").write_text(head + '[structure]\nkind = "modal"\nfile = "m.npz"\n')
    with pytest.raises(ConfigError, match="file.*not found"):
        load_config(tmp_path / "run.toml")
    np.savez(tmp_path / "m.npz", mass=np.eye(2), stiffness=np.eye(2), hub_shape=np.zeros((6, 2)))
    with pytest.raises(ConfigError, match="unknown array 'hub_shape'"):
        load_config(tmp_path / "run.toml")
    np.savez(tmp_path / "m.npz", mass=np.eye(2), stiffness=np.eye(2))
    with pytest.raises(ConfigError, match="missing array 'hub_shapes'"):
        load_config(tmp_path / "run.toml")
    np.savez(tmp_path / "m.npz", mass=np.eye(2) * (1 + 1j), stiffness=np.eye(2), hub_shapes=np.ones((6, 2)))
    with pytest.raises(ConfigTypeError, match="'mass' is complex"):
        load_config(tmp_path / "run.toml")
    np.savez(tmp_path / "m.npz", mass=-np.eye(2), stiffness=np.eye(2), hub_shapes=np.ones((6, 2)))
    with pytest.raises(
        ConfigError, match=r"\[structure\] file: array 'mass' of 'm.npz': M must be positive definite"
    ):
        load_config(tmp_path / "run.toml")
    inline = (
        head
        + '[structure]\nkind = "modal"\nmass = [[1.0, 0.0], [0.0]]\n'
        + "stiffness = [[1.0]]\nhub_shapes = [[1.0]]\n"
    )
    with pytest.raises(ConfigError, match=r"\[structure\] mass: row 1 has 1 entries"):
        parse_config(inline, "m.toml")
    inline = head + (
        '[structure]\nkind = "modal"\nmass = [[1.0, 0.0], [0.0, 1.0]]\nstiffness = [[1.0]]\n'
        "hub_shapes = [[1.0]]\n"
    )
    with pytest.raises(ConfigError, match=r"\[structure\] stiffness: K must have shape"):
        parse_config(inline, "m.toml")


def test_unreadable_files(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "missing.toml")
    (tmp_path / "bin.toml").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ConfigError, match="UTF-8"):
        load_config(tmp_path / "bin.toml")


# ---------------------------------------------------------------------------------------------
# the line finder
# ---------------------------------------------------------------------------------------------
def test_key_lines_follow_tables_dotted_and_inline_keys():
    text = (
        "# comment with x = 1\n"  # 1
        'title = "a = b # not a comment"\n'  # 2
        "[map]\n"  # 3
        "x = { name = 'rpm', num = 5 }\n"  # 4
        "values = [\n"  # 5
        "  1, 2,\n"  # 6
        "  3]\n"  # 7
        "y.name = 'density'\n"  # 8
        "[ structure ]\n"  # 9
        "kind = 'pylon'\n"  # 10
        'desc = """\n'  # 11
        "kind = 'not a key'\n"  # 12
        '"""\n'  # 13
        "pivot_distance = 1\n"  # 14
    )
    lines = KeyLines(text)
    assert lines.line(("title",)) == 2
    assert lines.line(("map",)) == 3
    assert lines.line(("map", "x", "num")) == 4
    assert lines.line(("map", "values")) == 5
    assert lines.line(("map", "y", "name")) == 8
    assert lines.line("structure.kind") == 10
    assert lines.line("structure.pivot_distance") == 14
    assert lines.line("structure.missing") == 9  # falls back to the table header
    assert lines.line(("nothing",)) is None


@pytest.mark.slow
def test_fuzz_script_finds_every_bad_input_refused_clearly(tmp_path):
    """studies/fuzz_config.py (several hundred broken files and arguments): every one is refused
    with an error that names the key or argument (and, for files, the line)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("fuzz_config", ROOT / "studies" / "fuzz_config.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # its dataclasses look the module up
    spec.loader.exec_module(mod)
    results = mod.main(["--out", str(tmp_path)])["after"]
    assert len(results) > 400
    not_clear = [(o.cls, o.name, o.outcome, o.detail) for o in results if o.outcome != "clear"]
    assert not not_clear, not_clear
    assert (tmp_path / "fuzz_config.json").exists()
