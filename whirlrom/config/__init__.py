"""whirlrom's TOML run definitions: the schema, the strict reader and its errors.

A file describes a propeller (or names the reference case), its flight condition, the
propeller model, the structure it is coupled with, and the studies to run on it
(``[sweep]``, ``[map]``). The complete format, generated from :data:`SCHEMA`, is in
``docs/configuration.md``; the README shows a complete example.

Example::

    [propeller]
    n_blades = 4
    tip_radius = 1.2          # m
    hub_radius = 0.25         # m
    chord = 0.15              # m, or one value per strip
    design_advance_ratio = 0.7

    [operating_point]
    airspeed = 90.0           # m/s
    rpm = 1200.0

    [structure]
    kind = "pylon"
    pivot_distance = 0.9      # m
    inertia_pitch = 50.0      # kg m^2
    inertia_yaw = 50.0
    pitch_frequency_hz = 4.0
    yaw_frequency_hz = 4.5
    polar_inertia = 3.0       # kg m^2 (massless blades: the structure carries the rotor)

    [sweep]
    method = "exact"
    rpm = { start = 300.0, stop = 1500.0, num = 13 }

Every unknown table or key is refused by name with the valid ones listed; a wrong type names
the key, the expected type, the file and the line (:class:`ConfigError`,
:class:`ConfigTypeError`).
"""

from __future__ import annotations

from .docs import schema_markdown
from .errors import ConfigError, ConfigTypeError
from .maps import MapAxisConfig, MapConfig, load_map_config, read_map_table
from .reader import RunConfig, SweepConfig, load_config, parse_config
from .schema import SCHEMA

__all__ = [
    "ConfigError",
    "ConfigTypeError",
    "MapAxisConfig",
    "MapConfig",
    "RunConfig",
    "SweepConfig",
    "SCHEMA",
    "load_config",
    "load_map_config",
    "parse_config",
    "read_map_table",
    "schema_markdown",
]
