"""Fuzz the run-definition reader and the command line with bad inputs and classify each outcome.

Every case starts from a valid file (a propeller of its own with structure, sweep and map) and
breaks one thing: a misspelled table or key, a value of the wrong type, NaN or inf, a value out
of range, a broken rule between keys (two alternatives, neither), a wrong shape, a bad matrix,
invalid TOML, or a bad command-line argument. The outcome is

``clear``    an error of the reader's types (ConfigError / ConfigTypeError, or the command
             line's exit status 2) whose message names the offending key (or argument) and, for
             files, the line;
``cryptic``  an error that does not name it, or of another type, or without a line;
``silent``   no error at all (the bad input was accepted).

    python studies/fuzz_config.py [--out DIR] [--before GIT_REF]

``--before`` also runs the file cases through the reader of an earlier commit (its
``whirlrom/config.py``), for a before/after table. Writes ``DIR/fuzz_config.json``.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import io
import json
import subprocess
import sys
import tempfile
import time
from collections import Counter, defaultdict
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

BASE = """\
[propeller]
n_blades = 4
tip_radius = 1.2
hub_radius = 0.25
chord = 0.15
n_strips = 4
design_advance_ratio = 0.7
incidence_deg = 0.0
lift_slope = 6.2
drag_coefficient = 0.0

[propeller.blade]
kind = "rigid"
mass_per_length = 0.0

[operating_point]
airspeed = 105.0
rotor_speed = 125.0
density = 1.225

[model]
aero = "wagner"
band_hz = 90.0
n_frequencies = 1101
fit_tol = 1e-5

[structure]
kind = "pylon"
pivot_distance = 0.9
inertia_pitch = 50.0
inertia_yaw = 50.0
pitch_frequency_hz = 4.0
yaw_frequency_hz = 4.5
damping_pitch = 0.0
damping_yaw = 0.0
structural_damping = 0.0
polar_inertia = 3.0

[sweep]
method = "exact"
rpm = [300.0, 600.0, 900.0]
find_flutter = true
flutter_rtol = 1e-8

[map]
method = "exact"
x = { name = "pitch_frequency_hz", start = 3.0, stop = 6.0, num = 4 }
y = { name = "yaw_frequency_hz", values = [3.0, 4.0] }
rtol = 1e-8
"""

MODAL = """\
[structure]
kind = "modal"
dofs = ["theta", "psi"]
mass = [[50.0, 0.0], [0.0, 50.0]]
stiffness = [[31582.7, 0.0], [0.0, 39971.9]]
damping = [[0.0, 0.0], [0.0, 0.0]]
gyro = [[0.0, 3.0], [-3.0, 0.0]]
hub_shapes = [[0.0, 0.0], [0.0, 0.9], [-0.9, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
"""

CLASSES = {
    "name": "misspelled or unknown table or key",
    "type": "value of the wrong type (string, boolean, array, table, date)",
    "non-finite": "nan, inf, -inf",
    "range": "value out of its valid range",
    "rule": "rules between keys and tables (alternatives, required keys, combinations)",
    "shape": "wrong length or shape (per-strip lists, grids, matrices)",
    "matrix": "matrix properties (asymmetric, indefinite, complex in a file)",
    "syntax": "not valid TOML",
    "cli": "command-line arguments and output paths",
}


@dataclass
class Case:
    cls: str
    name: str
    text: str | None = None  # a file case
    expect: str = ""  # what the message must contain (key or argument)
    argv: tuple[str, ...] = ()  # a command-line case
    files: dict | None = None  # extra files next to the TOML (name -> bytes writer)


@dataclass
class Outcome:
    cls: str
    name: str
    outcome: str
    detail: str
    seconds: float


def _table_of(text: str, key_line: str) -> str:
    table = ""
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("[") and not s.startswith("[["):
            table = s.strip("[]").strip()
        if line == key_line:
            return table
    return table


def _lines():
    """(line, table, key, value text) of every key line of BASE."""
    out = []
    for line in BASE.splitlines():
        if "=" in line and not line.startswith("["):
            key, value = (p.strip() for p in line.split("=", 1))
            out.append((line, _table_of(BASE, line), key, value))
    return out


def _replace_value(line: str, new_value: str) -> str:
    key = line.split("=", 1)[0].rstrip()
    return BASE.replace(line + "\n", f"{key} = {new_value}\n", 1)


def _typo(word: str) -> list[str]:
    out = {word.replace("_", "-"), word.upper(), word + "s", word[:-1], word[1:]}
    if len(word) > 3:
        out.add(word[0] + word[2] + word[1] + word[3:])
    out.discard(word)
    return sorted(w for w in out if len(w) > 1 and w[0].isalpha())


def file_cases() -> list[Case]:
    from whirlrom.config.schema import SCHEMA
    from whirlrom.config.types import Boolean, Integer, MapAxis, Number, PerStrip, SpeedGrid, Text, Texts

    key_types = {}
    base_kinds = {"propeller.blade": "rigid", "structure": "pylon"}  # the kinds BASE uses
    for t in SCHEMA:
        variant = t.variant(base_kinds[t.path]) if t.path in base_kinds else None
        for k in t.keys_of(variant):
            key_types[(t.path, k.name)] = k
    cases: list[Case] = []
    # --- names
    for t in ("propeller", "operating_point", "model", "structure", "sweep", "map"):
        for bad in _typo(t):
            cases.append(Case("name", f"table [{bad}]", BASE.replace(f"[{t}]\n", f"[{bad}]\n", 1), bad))
    cases.append(
        Case(
            "name",
            "table [propeller.blades]",
            BASE.replace("[propeller.blade]", "[propeller.blades]"),
            "blades",
        )
    )
    for line, table, key, _ in _lines():
        for bad in _typo(key)[:3]:
            cases.append(
                Case(
                    "name",
                    f"[{table}] {bad}",
                    BASE.replace(line + "\n", line.replace(key, bad, 1) + "\n", 1),
                    bad,
                )
            )
        cases.append(
            Case(
                "name",
                f"[{table}] extra key",
                BASE.replace(line + "\n", line + "\ncolour = 3\n", 1),
                "colour",
            )
        )
    cases.append(Case("name", "top-level unknown key", "verbose = true\n" + BASE, "verbose"))
    cases.append(
        Case("name", "[structure] kind = 'beam'", BASE.replace('kind = "pylon"', 'kind = "beam"'), "kind")
    )
    cases.append(
        Case("name", "[model] aero = 'vortex'", BASE.replace('aero = "wagner"', 'aero = "vortex"'), "aero")
    )
    cases.append(
        Case(
            "name",
            "[sweep] method = 'exakt'",
            BASE.replace('method = "exact"\nrpm', 'method = "exakt"\nrpm'),
            "method",
        )
    )
    cases.append(
        Case(
            "name",
            "[map] axis name 'pitch_freq'",
            BASE.replace('name = "pitch_frequency_hz"', 'name = "pitch_freq"'),
            "pitch_freq",
        )
    )
    cases.append(
        Case(
            "name",
            "[structure] modal key in a pylon",
            BASE.replace("polar_inertia = 3.0", "polar_inertia = 3.0\nmass = 1.0"),
            "mass",
        )
    )
    # --- types, non-finite, range: every key of the base file
    for line, table, key, _value in _lines():
        k = key_types.get((table, key))
        if k is None:
            continue
        ty = k.type
        wrong = []
        if isinstance(ty, Number | Integer | PerStrip):
            wrong = [
                '"fast"',
                "true",
                "[]" if not isinstance(ty, PerStrip) else '["a"]',
                "{ a = 1 }",
                "1979-05-27",
            ]
            if isinstance(ty, Integer):
                wrong.append("4.5")
        elif isinstance(ty, Text):
            wrong = ["3", "true", '["exact"]']
        elif isinstance(ty, Boolean):
            wrong = ['"yes"', "1"]
        elif isinstance(ty, SpeedGrid):
            wrong = ['"fast"', "300.0", '["300"]']
        elif isinstance(ty, MapAxis):
            wrong = ['"pitch_frequency_hz"', "[1, 2]", "{ name = 3, values = [1.0] }"]
        elif isinstance(ty, Texts):
            wrong = ['"exact"', "[1, 2]"]
        for w in wrong:
            cases.append(Case("type", f"[{table}] {key} = {w}", _replace_value(line, w), key))
        if isinstance(ty, Number | PerStrip):
            for w in ("nan", "inf", "-inf"):
                cases.append(Case("non-finite", f"[{table}] {key} = {w}", _replace_value(line, w), key))
        if isinstance(ty, Number | Integer):
            lo, hi = ty.low, ty.high
            if lo is not None:
                bad = (
                    lo - 1
                    if isinstance(ty, Integer)
                    else (lo if getattr(ty, "low_open", False) else lo - 1.0)
                )
                cases.append(
                    Case("range", f"[{table}] {key} = {bad!r}", _replace_value(line, repr(bad)), key)
                )
            if hi is not None:
                bad = hi + 1
                cases.append(
                    Case("range", f"[{table}] {key} = {bad!r}", _replace_value(line, repr(bad)), key)
                )
    # range rules the types do not carry
    for old, new, key in (
        ("hub_radius = 0.25", "hub_radius = 1.5", "hub_radius"),
        ("chord = 0.15", "chord = -0.1", "chord"),
        ("rotor_speed = 125.0", "rotor_speed = 0.0", "rotor_speed"),
        ("airspeed = 105.0", "airspeed = 0.0", "operating_point"),
        ("rpm = [300.0, 600.0, 900.0]", "rpm = [0.0, 600.0]", "rpm"),
        ("rpm = [300.0, 600.0, 900.0]", "rpm = [-300.0, 600.0]", "rpm"),
        ("start = 3.0, stop = 6.0", "start = 6.0, stop = 3.0", "x"),
        ("num = 4 }", "num = 0 }", "num"),
        ("values = [3.0, 4.0]", "values = [-3.0, 4.0]", "yaw_frequency_hz"),
        ("n_blades = 4", "n_blades = 0", "n_blades"),
    ):
        cases.append(Case("range", f"{new}", BASE.replace(old, new, 1), key))
    # --- rules
    rules = [
        (
            "both pitch alternatives",
            "pitch_frequency_hz = 4.0",
            "pitch_frequency_hz = 4.0\nstiffness_pitch = 1e4",
            "stiffness_pitch",
        ),
        ("no pitch stiffness", "pitch_frequency_hz = 4.0\n", "", "pitch_frequency_hz"),
        (
            "both yaw alternatives",
            "yaw_frequency_hz = 4.5",
            "yaw_frequency_hz = 4.5\nstiffness_yaw = 1e4",
            "stiffness_yaw",
        ),
        ("no polar inertia, massless blades", "polar_inertia = 3.0\n", "", "polar_inertia"),
        ("no twist law", "design_advance_ratio = 0.7\n", "", "design_advance_ratio"),
        (
            "twist law and pitch_deg",
            "design_advance_ratio = 0.7",
            "design_advance_ratio = 0.7\npitch_deg = [1.0, 2.0, 3.0, 4.0]",
            "pitch_deg",
        ),
        ("rpm and rotor_speed", "rotor_speed = 125.0", "rotor_speed = 125.0\nrpm = 1200.0", "rpm"),
        ("no airspeed", "airspeed = 105.0\n", "", "airspeed"),
        ("no rotor speed", "rotor_speed = 125.0\n", "", "rotor_speed"),
        (
            "method and methods",
            'method = "exact"\nrpm',
            'method = "exact"\nmethods = ["rom"]\nrpm',
            "methods",
        ),
        (
            "rpm and rotor_speeds",
            "rpm = [300.0, 600.0, 900.0]",
            "rpm = [300.0, 600.0, 900.0]\nrotor_speeds = [30.0, 60.0]",
            "rotor_speeds",
        ),
        ("no sweep grid", "rpm = [300.0, 600.0, 900.0]\n", "", "rpm"),
        ("no structure kind", 'kind = "pylon"\n', "", "kind"),
        ("no required pylon key", "inertia_yaw = 50.0\n", "", "inertia_yaw"),
        ("no n_blades", "n_blades = 4\n", "", "n_blades"),
        (
            "flap blade without mass",
            'kind = "rigid"\nmass_per_length = 0.0',
            'kind = "flap"\nflap_frequency_hz = 30.0',
            "mass_per_length",
        ),
        (
            "flap blade without spring",
            'kind = "rigid"\nmass_per_length = 0.0',
            'kind = "flap"\nmass_per_length = 2.0',
            "flap_frequency_hz",
        ),
        ("theodorsen with exact map", "\nrtol = 1e-8\n", "\nrtol = 1e-8\ntheodorsen = true\n", "theodorsen"),
        ("bracket with exact map", "\nrtol = 1e-8\n", "\nrtol = 1e-8\nbracket = 'rom'\n", "bracket"),
        ("same map axes", 'name = "yaw_frequency_hz"', 'name = "pitch_frequency_hz"', "pitch_frequency_hz"),
        (
            "map axis and a fixed value",
            "\nrtol = 1e-8\n",
            "\nrtol = 1e-8\nfixed = { pitch_frequency_hz = 4.0 }\n",
            "pitch_frequency_hz",
        ),
        ("map axis and operating point", 'name = "yaw_frequency_hz"', 'name = "rotor_speed"', "rotor_speed"),
        ("values and a range", "values = [3.0, 4.0]", "values = [3.0, 4.0], num = 3", "y"),
        ("map axis without name", '{ name = "yaw_frequency_hz", ', "{ ", "name"),
    ]
    for name, old, new, key in rules:
        assert old in BASE, old
        cases.append(Case("rule", name, BASE.replace(old, new, 1), key))
    no_structure = BASE[: BASE.index("[structure]")] + BASE[BASE.index("[sweep]") :]
    cases.append(Case("rule", "sweep without structure", no_structure, "structure"))
    cases.append(Case("rule", "reference and [propeller]", 'reference = "rigid"\n' + BASE, "propeller"))
    cases.append(
        Case(
            "rule",
            "incidence_deg at the top level without reference",
            "incidence_deg = 2.0\n" + BASE,
            "incidence_deg",
        )
    )
    cases.append(Case("rule", "no propeller at all", BASE[BASE.index("[operating_point]") :], "propeller"))
    cases.append(Case("rule", "reference 'wooden'", 'reference = "wooden"\n', "reference"))
    # --- shapes
    shapes = [
        ("chord per strip, 2 of 4", "chord = 0.15", "chord = [0.1, 0.2]", "chord"),
        ("empty chord list", "chord = 0.15", "chord = []", "chord"),
        (
            "pitch_deg per strip, 3 of 4",
            "design_advance_ratio = 0.7",
            "pitch_deg = [10.0, 20.0, 30.0]",
            "pitch",
        ),
        ("one rotor speed", "rpm = [300.0, 600.0, 900.0]", "rpm = [300.0]", "rpm"),
        ("decreasing rotor speeds", "rpm = [300.0, 600.0, 900.0]", "rpm = [900.0, 600.0]", "rpm"),
        ("repeated rotor speeds", "rpm = [300.0, 600.0, 900.0]", "rpm = [600.0, 600.0]", "rpm"),
        (
            "range with num = 1",
            "rpm = [300.0, 600.0, 900.0]",
            "rpm = { start = 300.0, stop = 900.0, num = 1 }",
            "num",
        ),
        ("range without stop", "rpm = [300.0, 600.0, 900.0]", "rpm = { start = 300.0, num = 5 }", "rpm"),
        ("decreasing map values", "values = [3.0, 4.0]", "values = [4.0, 3.0]", "y"),
        ("empty map values", "values = [3.0, 4.0]", "values = []", "y"),
        ("empty methods", 'method = "exact"\nrpm', "methods = []\nrpm", "methods"),
        ("repeated methods", 'method = "exact"\nrpm', 'methods = ["exact", "exact"]\nrpm', "methods"),
    ]
    for name, old, new, key in shapes:
        assert old in BASE, old
        cases.append(Case("shape", name, BASE.replace(old, new, 1), key))
    modal_base = BASE[: BASE.index("[structure]")] + MODAL + BASE[BASE.index("[sweep]") : BASE.index("[map]")]
    for name, old, new, key in (
        ("ragged mass", "mass = [[50.0, 0.0], [0.0, 50.0]]", "mass = [[50.0, 0.0], [0.0]]", "mass"),
        (
            "stiffness 1 x 1",
            "stiffness = [[31582.7, 0.0], [0.0, 39971.9]]",
            "stiffness = [[1.0]]",
            "stiffness",
        ),
        ("hub_shapes 5 rows", "[0.0, 0.0], [0.0, 0.9], [-0.9", "[0.0, 0.9], [-0.9", "hub_shapes"),
        ("dofs 3 names", 'dofs = ["theta", "psi"]', 'dofs = ["a", "b", "c"]', "dofs"),
        (
            "matrix of strings",
            "mass = [[50.0, 0.0], [0.0, 50.0]]",
            'mass = [["a", 0.0], [0.0, 50.0]]',
            "mass",
        ),
        ("matrix as a number", "mass = [[50.0, 0.0], [0.0, 50.0]]", "mass = 50.0", "mass"),
    ):
        assert old in modal_base, old
        cases.append(Case("shape", f"modal: {name}", modal_base.replace(old, new, 1), key))
    # --- matrices
    for name, old, new, key in (
        ("asymmetric mass", "mass = [[50.0, 0.0], [0.0, 50.0]]", "mass = [[50.0, 5.0], [0.0, 50.0]]", "mass"),
        (
            "indefinite mass",
            "mass = [[50.0, 0.0], [0.0, 50.0]]",
            "mass = [[50.0, 0.0], [0.0, -50.0]]",
            "mass",
        ),
        ("zero mass", "mass = [[50.0, 0.0], [0.0, 50.0]]", "mass = [[0.0, 0.0], [0.0, 0.0]]", "mass"),
        (
            "negative stiffness",
            "stiffness = [[31582.7, 0.0], [0.0, 39971.9]]",
            "stiffness = [[-1.0, 0.0], [0.0, 39971.9]]",
            "stiffness",
        ),
        (
            "asymmetric stiffness",
            "stiffness = [[31582.7, 0.0], [0.0, 39971.9]]",
            "stiffness = [[31582.7, 100.0], [0.0, 39971.9]]",
            "stiffness",
        ),
        ("nan in mass", "mass = [[50.0, 0.0], [0.0, 50.0]]", "mass = [[nan, 0.0], [0.0, 50.0]]", "mass"),
    ):
        cases.append(Case("matrix", f"modal: {name}", modal_base.replace(old, new, 1), key))
    file_base = (
        BASE[: BASE.index("[structure]")]
        + '[structure]\nkind = "modal"\nfile = "m.npz"\n'
        + BASE[BASE.index("[sweep]") : BASE.index("[map]")]
    )
    good = {"mass": np.eye(2) * 50, "stiffness": np.eye(2) * 3e4, "hub_shapes": np.eye(6)[:, [4, 5]]}
    for name, arrays, key in (
        ("complex mass in the file", {**good, "mass": good["mass"] * (1 + 1j)}, "file"),
        (
            "misspelled array in the file",
            {"mas": good["mass"], "stiffness": good["stiffness"], "hub_shapes": good["hub_shapes"]},
            "file",
        ),
        ("indefinite mass in the file", {**good, "mass": -good["mass"]}, "file"),
        ("missing file", None, "file"),
        ("file and inline mass", "inline", "mass"),
    ):
        text = (
            file_base
            if arrays != "inline"
            else file_base.replace('file = "m.npz"', 'file = "m.npz"\nmass = [[1.0]]')
        )
        cases.append(
            Case(
                "matrix",
                f"modal: {name}",
                text,
                key,
                files=None if arrays in (None, "inline") else {"m.npz": arrays},
            )
        )
    # --- syntax
    for name, text in (
        ("unclosed table header", BASE.replace("[model]", "[model")),
        ("duplicate key", BASE.replace("band_hz = 90.0", "band_hz = 90.0\nband_hz = 80.0")),
        ("unterminated string", BASE.replace('aero = "wagner"', 'aero = "wagner')),
        ("missing value", BASE.replace("band_hz = 90.0", "band_hz =")),
        ("duplicate table", BASE + "[model]\naero = 'wagner'\n"),
        ("binary garbage", None),
    ):
        cases.append(Case("syntax", name, text, "TOML" if text is not None else "UTF-8"))
    return cases


def cli_cases() -> list[Case]:
    return [
        Case(
            "cli",
            "identify TOML --blade flap",
            None,
            "--blade",
            ("identify", "{cfg}", "--blade", "flap", "-o", "{tmp}/s.h5"),
        ),
        Case(
            "cli",
            "identify TOML --aero",
            None,
            "--aero",
            ("identify", "{cfg}", "--aero", "wagner", "-o", "{tmp}/s.h5"),
        ),
        Case(
            "cli",
            "identify TOML --incidence-deg",
            None,
            "--incidence-deg",
            ("identify", "{cfg}", "--incidence-deg", "3", "-o", "{tmp}/s.h5"),
        ),
        Case("cli", "identify --rpm -5", None, "--rpm", ("identify", "--rpm", "-5", "-o", "{tmp}/s.h5")),
        Case("cli", "identify --rpm nan", None, "--rpm", ("identify", "--rpm", "nan", "-o", "{tmp}/s.h5")),
        Case(
            "cli",
            "identify --rpm and --rotor-speed",
            None,
            "--rotor-speed",
            ("identify", "--rpm", "1000", "--rotor-speed", "100", "-o", "{tmp}/s.h5"),
        ),
        Case(
            "cli",
            "identify --airspeed -1",
            None,
            "--airspeed",
            ("identify", "--airspeed", "-1", "-o", "{tmp}/s.h5"),
        ),
        Case(
            "cli",
            "identify --f-max-hz 0",
            None,
            "--f-max-hz",
            ("identify", "--f-max-hz", "0", "-o", "{tmp}/s.h5"),
        ),
        Case(
            "cli",
            "identify --n-frequencies 1",
            None,
            "--n-frequencies",
            ("identify", "--n-frequencies", "1", "-o", "{tmp}/s.h5"),
        ),
        Case(
            "cli",
            "identify -o into a missing folder",
            None,
            "-o/--output",
            ("identify", "-o", "{tmp}/nowhere/s.h5"),
        ),
        Case("cli", "identify -o a directory", None, "-o/--output", ("identify", "-o", "{tmp}")),
        Case("cli", "identify -o .txt", None, "-o/--output", ("identify", "-o", "{tmp}/s.txt")),
        Case(
            "cli",
            "sweep --method unknown",
            None,
            "--method",
            ("sweep", "{cfg}", "-o", "{tmp}/x.h5", "--method", "exakt"),
        ),
        Case(
            "cli",
            "sweep --plot .xyz",
            None,
            "--plot",
            ("sweep", "{cfg}", "-o", "{tmp}/x.h5", "--plot", "{tmp}/f.xyz"),
        ),
        Case(
            "cli",
            "sweep --plot equals -o",
            None,
            "--plot",
            ("sweep", "{cfg}", "-o", "{tmp}/x.h5", "--plot", "{tmp}/x.h5"),
        ),
        Case("cli", "sweep without -o", None, "-o", ("sweep", "{cfg}")),
        Case(
            "cli",
            "sweep of a missing file",
            None,
            "missing.toml",
            ("sweep", "{tmp}/missing.toml", "-o", "{tmp}/x.h5"),
        ),
        Case(
            "cli",
            "sweep of a file without [sweep]",
            None,
            "[sweep]",
            ("sweep", "{nosweep}", "-o", "{tmp}/x.h5"),
        ),
        Case("cli", "map of a file without [map]", None, "[map]", ("map", "{nosweep}", "-o", "{tmp}/x.h5")),
        Case(
            "cli", "fit --tol -1", None, "--tol", ("fit", "{tmp}/none.h5", "--tol", "-1", "-o", "{tmp}/r.h5")
        ),
        Case("cli", "fit of a TOML file", None, "HDF5", ("fit", "{cfg}", "-o", "{tmp}/r.h5")),
        Case("cli", "report of a TOML file", None, "HDF5", ("report", "{cfg}")),
        Case(
            "cli",
            "plot-spectra --entries My",
            None,
            "--entries",
            ("plot-spectra", "{spectra}", "--entries", "My", "-o", "{tmp}/p.png"),
        ),
        Case(
            "cli",
            "plot-spectra --dpi 0",
            None,
            "--dpi",
            ("plot-spectra", "{spectra}", "--dpi", "0", "-o", "{tmp}/p.png"),
        ),
        Case("cli", "demo --out a file", None, "--out", ("demo", "--out", "{cfg}")),
        Case("cli", "unknown subcommand", None, "invalid choice", ("swep",)),
    ]


def _names_it(msg: str, expect: str) -> bool:
    return bool(expect) and expect.lower() in msg.lower()


def run_file_case(case: Case, reader, tmp: Path) -> Outcome:
    from whirlrom.config import ConfigError

    d = Path(tempfile.mkdtemp(dir=tmp))
    path = d / "run.toml"
    if case.text is None:
        path.write_bytes(b"\xff\xfe\x00garbage")
    else:
        path.write_text(case.text)
    for name, arrays in (case.files or {}).items():
        np.savez(d / name, **arrays)
    t0 = time.perf_counter()
    try:
        with warnings_ignored():
            reader(path)
    except Exception as exc:  # noqa: BLE001 - classified below
        dt = time.perf_counter() - t0
        msg = f"{type(exc).__name__}: {exc}"
        ours = isinstance(exc, ConfigError)
        # a line, or an error about the whole document (no key: e.g. no [propeller] at all)
        has_line = getattr(exc, "line", None) is not None or (ours and not exc.key)
        located = has_line or case.cls == "syntax" or case.expect == "file"
        if (
            isinstance(exc, ValueError | TypeError)
            and _names_it(str(exc), case.expect)
            and (located or not ours)
        ):
            outcome = "clear"
        else:
            outcome = "cryptic"
        return Outcome(case.cls, case.name, outcome, msg[:300], dt)
    return Outcome(case.cls, case.name, "silent", "accepted", time.perf_counter() - t0)


@contextlib.contextmanager
def warnings_ignored():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def run_cli_case(case: Case, tmp: Path, fixtures: dict) -> Outcome:
    from whirlrom import cli

    argv = [a.format(**fixtures, tmp=tmp) for a in case.argv]
    err, out = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out), warnings_ignored():
        rc = cli.main(argv)
    dt = time.perf_counter() - t0
    text = err.getvalue()
    if rc == 0:
        return Outcome(case.cls, case.name, "silent", "exit 0", dt)
    if rc == 2 and _names_it(text, case.expect) and "Traceback" not in text:
        return Outcome(case.cls, case.name, "clear", text.strip().splitlines()[-1][:300], dt)
    return Outcome(case.cls, case.name, "cryptic", f"exit {rc}: {text.strip()[-300:]}", dt)


def reader_before(ref: str):
    """``load_config`` of ``whirlrom/config.py`` at git ``ref`` (the reader before this work)."""
    src = subprocess.run(
        ["git", "-C", str(ROOT), "show", f"{ref}:whirlrom/config.py"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    spec = importlib.util.spec_from_loader("whirlrom._config_before", loader=None)
    mod = importlib.util.module_from_spec(spec)
    mod.__package__ = "whirlrom"
    sys.modules[spec.name] = mod  # dataclasses look their module up
    exec(compile(src, f"{ref}:whirlrom/config.py", "exec"), mod.__dict__)  # noqa: S102 - our own history

    def read(path):
        cfg = mod.load_config(path)
        text = Path(path).read_text(errors="replace")
        if "[map]" in text and "reference" in text:
            mod.load_map_config(path)
        return cfg

    return read


def table(outcomes: list[Outcome]) -> str:
    by = defaultdict(Counter)
    for o in outcomes:
        by[o.cls][o.outcome] += 1
    lines = ["| class | cases | clear | cryptic | silent |", "|---|---|---|---|---|"]
    tot = Counter()
    for cls in CLASSES:
        if cls not in by:
            continue
        c = by[cls]
        n = sum(c.values())
        tot.update(c)
        lines.append(f"| {cls} ({CLASSES[cls]}) | {n} | {c['clear']} | {c['cryptic']} | {c['silent']} |")
    lines.append(f"| **all** | {sum(tot.values())} | {tot['clear']} | {tot['cryptic']} | {tot['silent']} |")
    return "\n".join(lines)


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="fuzz_config", help="output folder")
    p.add_argument(
        "--before", default=None, help="git ref whose whirlrom/config.py to run the file cases through"
    )
    p.add_argument("--no-cli", action="store_true", help="file cases only")
    args = p.parse_args(argv)
    from whirlrom.config import load_config

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix="fuzz_config_"))
    cases = file_cases()
    results = {"after": [run_file_case(c, load_config, tmp) for c in cases]}
    if not args.no_cli:
        import whirlrom

        cfg = tmp / "good.toml"
        cfg.write_text(BASE)
        nosweep = tmp / "nosweep.toml"
        nosweep.write_text(BASE[: BASE.index("[sweep]")])
        spectra = tmp / "s.h5"
        op = whirlrom.reference.operating_point()
        lin = whirlrom.PropellerModel(whirlrom.reference.propeller("rigid")).linearize(op)
        tm = whirlrom.TransferMatrix.from_model(lin, np.linspace(0.0, 100.0, 16), operating_point=op)
        tm.save(spectra)
        fixtures = {"cfg": str(cfg), "nosweep": str(nosweep), "spectra": str(spectra)}
        results["after"] += [run_cli_case(c, tmp, fixtures) for c in cli_cases()]
    if args.before:
        results["before"] = [run_file_case(c, reader_before(args.before), tmp) for c in cases]
    report = {k: [asdict(o) for o in v] for k, v in results.items()}
    report["classes"] = CLASSES
    (out / "fuzz_config.json").write_text(json.dumps(report, indent=1))
    for k, v in results.items():
        print(f"\n{k}: {len(v)} bad inputs\n")
        print(table(v))
        bad = [o for o in v if o.outcome != "clear"]
        if bad and k == "after":
            print("\nnot clear:")
            for o in bad:
                print(f"  [{o.cls}] {o.name}: {o.outcome}: {o.detail}")
    return results


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
