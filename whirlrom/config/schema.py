"""The schema of whirlrom's TOML files: every table, key, type, unit, default and rule.

This module is the one definition of the file format. The reader
(:mod:`whirlrom.config.reader`) validates a document against :data:`SCHEMA` before it builds
anything, and the documentation page ``docs/configuration.md`` is generated from it
(:func:`whirlrom.config.schema_markdown`; a test compares the committed page with the
generated text).

A :class:`Table` holds :class:`Key` entries; a table with a discriminating key (``kind``)
holds one :class:`Variant` per kind with that kind's keys. Rules across keys of one table are
``one_of`` (exactly one of the group must be given) and ``at_most_one``. Value types are small
objects (:class:`Number`, :class:`Integer`, ...) that check a parsed TOML value and describe
themselves in the words the error messages and the documentation use
(:mod:`whirlrom.config.types`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from .types import (
    REQUIRED,
    Boolean,
    Integer,
    Invalid,
    MapAxis,
    Matrix,
    Number,
    NumberTable,
    PerStrip,
    SpeedGrid,
    Text,
    Texts,
    ValueType,
    toml_type,
)

__all__ = ["Key", "Variant", "Table", "SCHEMA", "TABLES", "MAP_METHODS", "table",
           # the value types, re-exported: the schema's vocabulary
           "REQUIRED", "Invalid", "ValueType", "Number", "Integer", "Boolean", "Text", "PerStrip", "Texts",
           "Matrix", "SpeedGrid", "MapAxis", "NumberTable", "toml_type"]


@dataclass(frozen=True)
class Key:
    """One key of a table.

    Parameters
    ----------
    name : str
        The key as written in the file.
    type : ValueType
        What the value must be.
    doc : str
        What it means (one sentence, for the documentation).
    unit : str
        Unit of the value (``''`` for dimensionless or text).
    default : object
        Value when the key is absent; :data:`REQUIRED` when it must be given; ``None`` when
        absent means "not set" (the documentation says what happens then).
    default_doc : str
        How the documentation states the default when it is not a plain value.
    """

    name: str
    type: ValueType
    doc: str
    unit: str = ""
    default: object = None
    default_doc: str = ""

    @property
    def required(self) -> bool:
        """Whether the key must be given."""
        return self.default is REQUIRED


@dataclass(frozen=True)
class Variant:
    """The keys of one ``kind`` of a table with a discriminating key.

    Parameters
    ----------
    name : str
        The value of the discriminating key (e.g. ``'pylon'``).
    doc : str
        What this kind is.
    keys : tuple of Key
        Keys of this kind (besides the table's common keys).
    one_of : tuple of tuple of str
        Groups of which exactly one key must be given.
    at_most_one : tuple of tuple of str
        Groups of which at most one key may be given.
    """

    name: str
    doc: str
    keys: tuple[Key, ...] = ()
    one_of: tuple[tuple[str, ...], ...] = ()
    at_most_one: tuple[tuple[str, ...], ...] = ()


@dataclass(frozen=True)
class Table:
    """A TOML table (``path = ''`` is the top level of the document).

    Parameters
    ----------
    path : str
        Dotted table name, e.g. ``'propeller.blade'``.
    doc : str
        What the table defines (a paragraph, for the documentation).
    keys : tuple of Key
        Keys valid in every variant.
    one_of, at_most_one : tuple of tuple of str
        Rules on the common keys (see :class:`Variant`).
    variant_key : str, optional
        The discriminating key (e.g. ``'kind'``); must be among ``keys``.
    variants : tuple of Variant
        The kinds and their own keys.
    extra_variants : callable, optional
        Returns ``{kind: tuple of Key}`` for kinds known only at run time (e.g. user blade
        classes registered in :data:`whirlrom.blades.BLADE_KINDS`).
    """

    path: str
    doc: str
    keys: tuple[Key, ...] = ()
    one_of: tuple[tuple[str, ...], ...] = ()
    at_most_one: tuple[tuple[str, ...], ...] = ()
    variant_key: str | None = None
    variants: tuple[Variant, ...] = ()
    extra_variants: Callable[[], Mapping[str, tuple[Key, ...]]] | None = field(default=None, compare=False)

    @property
    def title(self) -> str:
        """``'[path]'``, or ``'top level'``."""
        return f"[{self.path}]" if self.path else "top level"

    def variant(self, name: str) -> Variant | None:
        """The variant called ``name`` (also the run-time ones), or None.

        Parameters
        ----------
        name : str
            Value of the discriminating key.
        """
        for var in self.variants:
            if var.name == name:
                return var
        if self.extra_variants is not None:
            extra = self.extra_variants()
            if name in extra:
                return Variant(name=name, doc="", keys=tuple(extra[name]))
        return None

    def variant_names(self) -> tuple[str, ...]:
        """Every valid value of the discriminating key."""
        names = [var.name for var in self.variants]
        if self.extra_variants is not None:
            names += [n for n in self.extra_variants() if n not in names]
        return tuple(names)

    def keys_of(self, variant: Variant | None) -> tuple[Key, ...]:
        """The common keys plus those of ``variant``.

        Parameters
        ----------
        variant : Variant or None
            The kind in use.
        """
        return self.keys + (variant.keys if variant is not None else ())


# ---------------------------------------------------------------------------------------------
# the format
# ---------------------------------------------------------------------------------------------
def _blade_kinds() -> tuple[str, ...]:
    from ..blades import BLADE_KINDS

    return tuple(BLADE_KINDS)


def _extra_blades() -> dict[str, tuple[Key, ...]]:
    """Blade classes registered in BLADE_KINDS besides the built-in ones: their dataclass
    fields as numbers."""
    import dataclasses

    from ..blades import BLADE_KINDS

    out = {}
    for kind, cls in BLADE_KINDS.items():
        if kind in ("rigid", "flap") or not dataclasses.is_dataclass(cls):
            continue
        out[kind] = tuple(
            Key(f.name, Number(), f"field {f.name} of {cls.__name__}",
                default=REQUIRED if f.default is dataclasses.MISSING
                and f.default_factory is dataclasses.MISSING else f.default)
            for f in dataclasses.fields(cls) if f.init
        )
    return out


def _aero_names() -> tuple[str, ...]:
    from ..aero.strip import AERO_SHORTHANDS

    return AERO_SHORTHANDS


def _reference_blades() -> tuple[str, ...]:
    from ..reference import BLADE_VARIANTS

    return BLADE_VARIANTS


def _sweep_methods() -> tuple[str, ...]:
    from ..studies.methods import registered_methods

    return registered_methods()


MAP_METHODS = ("rom", "exact", "houbolt_reed", "pk", "floquet")
"""Methods of the ``[map]`` table."""

_TOP = Table(
    path="",
    doc=(
        "A file describes either the reference case (`reference = ...`, optionally with "
        "`[operating_point]`, `[model]`, `[structure]`, `[sweep]`, `[map]` overriding its parts) "
        "or a propeller of its own (`[propeller]` and `[operating_point]`, plus `[structure]` for "
        "sweeps and maps)."
    ),
    keys=(
        Key("reference", Text(_reference_blades, "a reference blade variant: \"rigid\", "
                                                   "\"rigid-mass\", \"flap\""),
            "Use the reference case with this blade model (its propeller, operating point, pylon "
            "and sweep grid); excludes `[propeller]`."),
        Key("incidence_deg", Number(low=-60.0, high=60.0),
            "Blade incidence of the reference propeller (0: windmilling; 5: thrust).", "deg", 0.0),
    ),
)

_PROPELLER = Table(
    path="propeller",
    doc=(
        "Geometry and aerodynamics of an isolated propeller (`whirlrom.Propeller`). The blade is "
        "cut into `n_strips` equal strips from `hub_radius` to `tip_radius`."
    ),
    keys=(
        Key("n_blades", Integer(low=2), "Number of blades (identification needs at least 3).",
            default=REQUIRED),
        Key("tip_radius", Number(low=0.0, low_open=True), "Tip radius R.", "m", REQUIRED),
        Key("hub_radius", Number(low=0.0), "Hub radius (start of the strips), below tip_radius.", "m",
            REQUIRED),
        Key("chord", PerStrip(low=0.0, low_open=True), "Blade chord.", "m", REQUIRED),
        Key("lift_slope", Number(low=0.0, low_open=True), "Section lift-curve slope.", "1/rad",
            2.0 * math.pi, "2 pi"),
        Key("n_strips", Integer(low=1), "Strips per blade.", default=8),
        Key("design_advance_ratio", Number(low=0.0, low_open=True),
            "Twist law of a windmilling blade, pitch(r) = atan(J_d R / r) + incidence, with "
            "J_d = V / (Omega R) of the design point."),
        Key("pitch_deg", PerStrip(scalar=False), "Blade pitch per strip, from the plane of rotation "
            "(incidence added)."  , "deg"),
        Key("incidence_deg", Number(low=-89.0, high=89.0), "Blade incidence added to the pitch.", "deg", 0.0),
        Key("drag_coefficient", Number(low=0.0), "Section profile-drag coefficient.", "", 0.0),
    ),
    one_of=(("design_advance_ratio", "pitch_deg"),),
)

_BLADE = Table(
    path="propeller.blade",
    doc=(
        "The blade's structural model (`whirlrom.blades`). Blades with mass put their inertia "
        "into the propeller model; the structure must then not carry it again."
    ),
    keys=(
        Key("kind", Text(_blade_kinds, "a name of whirlrom.blades.BLADE_KINDS (\"rigid\", \"flap\")"),
            "Blade model.", default="rigid"),
    ),
    variant_key="kind",
    variants=(
        Variant("rigid", "Rigid blade (`RigidBlade`), massless or with lumped strip masses.", keys=(
            Key("mass_per_length", Number(low=0.0), "Blade mass per unit span (0: massless).", "kg/m", 0.0),
        )),
        Variant("flap", "Rigid blade on a flap hinge at the hub radius with a root spring (`FlapBlade`).",
                keys=(
                    Key("mass_per_length", Number(low=0.0, low_open=True), "Blade mass per unit span.",
                        "kg/m", REQUIRED),
                    Key("flap_frequency_hz", Number(low=0.0), "Non-rotating flap frequency (sets the "
                        "hinge spring).", "Hz"),
                    Key("hinge_stiffness", Number(low=0.0), "Flap-hinge spring.", "N m/rad"),
                    Key("hinge_damping", Number(low=0.0), "Flap-hinge damper.", "N m s/rad", 0.0),
                ),
                one_of=(("flap_frequency_hz", "hinge_stiffness"),)),
    ),
    extra_variants=_extra_blades,
)

_OPERATING_POINT = Table(
    path="operating_point",
    doc=(
        "The flight condition (`whirlrom.OperatingPoint`). With a propeller of its own, "
        "`airspeed` and the rotor speed are required; with `reference`, missing values are the "
        "reference's, and a rotor speed given without airspeed stays on the reference's "
        "constant-advance-ratio line. Sweeps and maps hold the advance ratio V / (Omega R) of "
        "this point."
    ),
    keys=(
        Key("airspeed", Number(low=0.0), "Free-stream speed V.", "m/s"),
        Key("rpm", Number(low=0.0, low_open=True), "Rotor speed.", "rpm"),
        Key("rotor_speed", Number(low=0.0, low_open=True), "Rotor speed Omega.", "rad/s"),
        Key("density", Number(low=0.0), "Air density.", "kg/m^3", 1.225),
    ),
    at_most_one=(("rpm", "rotor_speed"),),
)

_MODEL = Table(
    path="model",
    doc="The propeller model and the identification and fit settings of the methods on identified "
        "spectra (`rom`, `pk`, `g`, `cfrf`).",
    keys=(
        Key("aero", Text(_aero_names, "\"wagner\" or \"quasi-steady\" (whirlrom.aero.AERO_SHORTHANDS)"),
            "Strip aerodynamics: Wagner (R. T. Jones's two lag states) or quasi-steady.",
            default="wagner"),
        Key("band_hz", Number(low=0.0, low_open=True), "Upper end of the identified band.", "Hz", 90.0),
        Key("n_frequencies", Integer(low=16), "Samples of the spectra in the band.", default=1101),
        Key("fit_tol", Number(low=0.0, low_open=True), "Target relative error of the ROM fit "
            "(`fit_rom(tol=...)`).", "", 1e-5),
    ),
)

_STRUCTURE = Table(
    path="structure",
    doc=(
        "The structure coupled with the propeller. With `reference` it defaults to the reference "
        "pylon; a propeller of its own needs it for `[sweep]` and `[map]`. Inertias are the "
        "structure's own: when the blades carry mass (rigid blades with mass, flap blades) the "
        "propeller model holds their inertia, and an uncoupled frequency f sets the stiffness "
        "K = I_total (2 pi f)^2 with I_total = inertia + M_b a^2 + J_b / 2 (blade mass M_b, pivot "
        "distance a, blades' polar inertia J_b), the same rule as the stability maps."
    ),
    keys=(
        Key("kind", Text(("pylon", "modal")), "Structural model.", default=REQUIRED),
        Key("structural_damping", Number(low=0.0), "Hysteretic damping coefficient g (complex "
            "stiffness K (1 + i g)).", "", 0.0),
    ),
    variant_key="kind",
    variants=(
        Variant("pylon", "Rigid pitch/yaw pylon on springs, pivot behind the hub (`Pylon2DOF`).", keys=(
            Key("pivot_distance", Number(), "Pivot-to-hub distance a (pivot behind the hub for a > 0).",
                "m", REQUIRED),
            Key("inertia_pitch", Number(low=0.0, low_open=True), "Pitch inertia about the pivot.",
                "kg m^2", REQUIRED),
            Key("inertia_yaw", Number(low=0.0, low_open=True), "Yaw inertia about the pivot.",
                "kg m^2", REQUIRED),
            Key("stiffness_pitch", Number(low=0.0), "Pitch spring.", "N m/rad"),
            Key("pitch_frequency_hz", Number(low=0.0), "Uncoupled pitch frequency "
                "sqrt(K / I_total) / (2 pi).", "Hz"),
            Key("stiffness_yaw", Number(low=0.0), "Yaw spring.", "N m/rad"),
            Key("yaw_frequency_hz", Number(low=0.0), "Uncoupled yaw frequency sqrt(K / I_total) / (2 pi).",
                "Hz"),
            Key("damping_pitch", Number(low=0.0), "Pitch damper.", "N m s/rad", 0.0),
            Key("damping_yaw", Number(low=0.0), "Yaw damper.", "N m s/rad", 0.0),
            Key("polar_inertia", Number(low=0.0), "Polar inertia J_p of the rotor carried by the "
                "structure (gyroscopic coupling). Required with massless blades (the structure "
                "carries the whole rotor); with blades of mass the model holds theirs and this is "
                "any extra (spinner, hub).", "kg m^2",
                default_doc="required with massless blades, else 0"),
        ), one_of=(("stiffness_pitch", "pitch_frequency_hz"), ("stiffness_yaw", "yaw_frequency_hz"))),
        Variant("modal", "Any linear structure in generalised coordinates q (`ModalStructure`): "
                "M q'' + (D + Omega gyro) q' + K q = hub_shapes^T F. Matrices inline or from a "
                "NumPy `.npz` file (arrays named like the keys).", keys=(
                    Key("file", Text(), "`.npz` file (path relative to this file) with arrays "
                        "`mass`, `stiffness`, `hub_shapes` and optionally `damping`, `gyro`, `dofs`."),
                    Key("dofs", Texts(), "Names of the n coordinates.", default_doc="q1, ..., qn"),
                    Key("mass", Matrix(), "Mass matrix (n x n, symmetric positive definite).", "kg, kg m^2"),
                    Key("stiffness", Matrix(), "Stiffness matrix (n x n, symmetric positive "
                        "semi-definite).", "N/m, N m/rad"),
                    Key("damping", Matrix(), "Viscous damping matrix at rest (n x n).",
                        "N s/m, N m s/rad", default_doc="zero"),
                    Key("gyro", Matrix(), "Gyroscopic matrix per unit rotor speed (n x n, "
                        "skew-symmetric).", "kg m^2", default_doc="zero"),
                    Key("hub_shapes", Matrix(), "Hub motion per unit q (6 x n; rows x, y, z, phi, "
                        "theta, psi).", "m, rad"),
                ),
                one_of=(("file", "mass"), ("file", "stiffness"), ("file", "hub_shapes")),
                at_most_one=(("file", "damping"), ("file", "gyro"), ("file", "dofs"))),
    ),
)

_SWEEP = Table(
    path="sweep",
    doc=(
        "A rotor-speed sweep (`whirlrom sweep`, `whirlrom.flutter_sweep`). The airspeed follows the "
        "rotor speed at the advance ratio of `[operating_point]` (V = J Omega R)."
    ),
    keys=(
        Key("method", Text(_sweep_methods, "a registered sweep method (exact, floquet, rom, pk, g, "
                                           "cfrf, houbolt_reed)"),
            "Solution method.", default_doc="\"rom\""),
        Key("methods", Texts(_sweep_methods, "registered sweep methods"),
            "Several methods (one result file each)."),
        Key("rpm", SpeedGrid(), "Rotor speeds of the sweep.", "rpm"),
        Key("rotor_speeds", SpeedGrid(), "Rotor speeds of the sweep.", "rad/s"),
        Key("find_flutter", Boolean(), "Locate flutter points by root finding.", default=True),
        Key("flutter_rtol", Number(low=0.0, low_open=True), "Relative tolerance of the flutter rotor "
            "speed.", default_doc="the method's (1e-8 exact, 1e-6 on identified spectra)"),
    ),
    at_most_one=(("method", "methods"), ("rpm", "rotor_speeds")),
)

_MAP = Table(
    path="map",
    doc=(
        "A stability map (`whirlrom map`, `whirlrom.stability_map`) over two parameters of the "
        "case. Axis names are those of `whirlrom.studies.maps.map_parameters` (structural "
        "parameters such as `pitch_frequency_hz`, `stiffness`, `pivot_distance`; operating "
        "parameters `rotor_speed`, `airspeed`, `density`). The `[operating_point]` keys a file "
        "gives are held fixed; other parameters are the case's."
    ),
    keys=(
        Key("method", Text(MAP_METHODS), "Map method.", default="rom"),
        Key("x", MapAxis(), "First axis (columns of the map).", default=REQUIRED),
        Key("y", MapAxis(), "Second axis (rows of the map).", default=REQUIRED),
        Key("fixed", NumberTable(), "Other map parameters held at a value.", default_doc="none"),
        Key("theodorsen", Boolean(), "Houbolt-Reed with the Theodorsen correction (method "
            "houbolt_reed only).", default_doc="with Wagner aerodynamics"),
        Key("bracket", Text(("exact", "rom")), "The map that brackets the Floquet crossings "
            "(method floquet only).", default_doc="\"exact\""),
        Key("rtol", Number(low=0.0, low_open=True), "Relative tolerance of the boundary crossings.",
            default_doc="1e-8 exact models, 1e-6 identified spectra"),
    ),
)

SCHEMA: tuple[Table, ...] = (_TOP, _PROPELLER, _BLADE, _OPERATING_POINT, _MODEL, _STRUCTURE, _SWEEP, _MAP)
"""Every table of the format, in the order of the documentation."""

TABLES: dict[str, Table] = {t.path: t for t in SCHEMA}


def table(path: str) -> Table:
    """The table ``path`` of :data:`SCHEMA` (``''`` for the top level).

    Parameters
    ----------
    path : str
        Dotted table name, e.g. ``'structure'``.
    """
    return TABLES[path]
