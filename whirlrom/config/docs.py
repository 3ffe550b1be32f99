"""The documentation page of the file format, generated from the schema.

``docs/configuration.md`` is the output of :func:`schema_markdown`; a test compares the
committed page with it, so the page cannot drift from the reader. Regenerate it with::

    python -c "import whirlrom.config as c; print(c.schema_markdown(), end='')" > docs/configuration.md
"""

from __future__ import annotations

from .schema import REQUIRED, SCHEMA, Key, Table

__all__ = ["schema_markdown", "EXAMPLE"]

EXAMPLE = '''\
# A four-blade propeller of its own on a pitch/yaw pylon: sweep with two methods.
[propeller]
n_blades = 4
tip_radius = 1.2              # m
hub_radius = 0.25             # m
chord = 0.15                  # m (or one value per strip)
n_strips = 8
design_advance_ratio = 0.7    # windmilling twist law
incidence_deg = 0.0

[propeller.blade]
kind = "rigid"                # massless rigid blades
mass_per_length = 0.0

[operating_point]
airspeed = 90.0               # m/s
rpm = 1200.0                  # advance ratio V / (Omega R) held along the sweep
density = 1.225               # kg/m^3

[model]
aero = "wagner"
band_hz = 90.0
n_frequencies = 1101
fit_tol = 1e-5

[structure]
kind = "pylon"
pivot_distance = 0.9          # m
inertia_pitch = 50.0          # kg m^2
inertia_yaw = 50.0            # kg m^2
pitch_frequency_hz = 4.0      # or stiffness_pitch (N m/rad)
yaw_frequency_hz = 4.5        # or stiffness_yaw (N m/rad)
damping_pitch = 0.0           # N m s/rad
damping_yaw = 0.0
structural_damping = 0.0
polar_inertia = 3.0           # kg m^2: the structure carries the massless rotor

[sweep]
methods = ["exact", "houbolt_reed"]
rpm = { start = 300.0, stop = 1500.0, num = 13 }
find_flutter = true
'''
"""A complete file (checked by the tests), shown at the end of the page."""

_INTRO = """\
# Configuration files

whirlrom's command line (`whirlrom identify`, `sweep`, `map`) reads a run definition from a
TOML file. A file describes either the **reference case** (`reference = "rigid"`, see
[conventions](conventions.md#reference-case)) with optional overrides, or a **propeller
of its own** with its flight condition, the structure it is coupled with and the studies to
run. In Python the same file is read by `whirlrom.config.load_config(path)`, which returns a
`RunConfig` (`.propeller`, `.operating_point`, `.structure`, `.sweep`, `.case()`).

The reader is strict: every table and key is checked before anything is computed.

- An unknown table or key is refused by name, with the valid ones listed (and a close match
  suggested: `[operating-point]` -> `[operating_point]`).
- A wrong type names the key, the expected type, the file and the line:
  `run.toml:14: [structure] pitch_frequency_hz: expected a number >= 0, got 'fast' (string) [Hz]`
  (`whirlrom.config.ConfigTypeError`, also a `TypeError`).
- A bad value, a missing key or two alternatives given together raise
  `whirlrom.config.ConfigError` (a `ValueError`) with the same location; the command line
  exits with status 2.

Units are SI unless the key's name says otherwise (`rpm`, `_deg`, `_hz`).
This page is generated from the schema in `whirlrom/config/schema.py`.
"""


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _default(k: Key) -> str:
    if k.default_doc:
        return k.default_doc
    if k.default is REQUIRED:
        return "**required**"
    if k.default is None:
        return "-"
    if isinstance(k.default, bool):
        return "true" if k.default else "false"
    if isinstance(k.default, str):
        return f'"{k.default}"'
    return f"{k.default:g}" if isinstance(k.default, float) else str(k.default)


def _key_table(keys) -> list[str]:
    lines = ["| key | value | unit | default | meaning |", "|---|---|---|---|---|"]
    for k in keys:
        lines.append(f"| `{k.name}` | {_cell(k.type.describe())} | {_cell(k.unit or '-')} | "
                     f"{_cell(_default(k))} | {_cell(k.doc)} |")
    return lines


def _rules(one_of, at_most_one) -> list[str]:
    out = []
    for g in one_of:
        out.append(f"- exactly one of {', '.join(f'`{k}`' for k in g)}")
    for g in at_most_one:
        out.append(f"- at most one of {', '.join(f'`{k}`' for k in g)}")
    return out


def _section(t: Table) -> list[str]:
    out = [f"## {'Top-level keys' if not t.path else f'`[{t.path}]`'}", "", t.doc, ""]
    out += _key_table(t.keys)
    rules = _rules(t.one_of, t.at_most_one)
    if rules:
        out += ["", "Rules:", ""] + rules
    for var in t.variants:
        out += ["", f"### `{t.variant_key} = \"{var.name}\"`", "", var.doc, ""]
        out += _key_table(var.keys)
        rules = _rules(var.one_of, var.at_most_one)
        if rules:
            out += ["", "Rules:", ""] + rules
    if t.extra_variants is not None:
        out += ["", f"Other `{t.variant_key}` values registered at run time (e.g. a user's blade class "
                "added to `whirlrom.blades.BLADE_KINDS`) take their class's dataclass fields as numbers."]
    out.append("")
    return out


def schema_markdown() -> str:
    """The Markdown page ``docs/configuration.md``: every table, key, type, unit, default and
    rule of :data:`~whirlrom.config.schema.SCHEMA`, and a complete example.

    Returns
    -------
    str
    """
    out = [_INTRO]
    for t in SCHEMA:
        out += _section(t)
    out += ["## A complete example", "", "```toml", EXAMPLE.rstrip("\n"), "```", ""]
    return "\n".join(out)
