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
themselves in the words the error messages and the documentation use.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

__all__ = [
    "REQUIRED",
    "Invalid",
    "ValueType",
    "Number",
    "Integer",
    "Boolean",
    "Text",
    "PerStrip",
    "Texts",
    "Matrix",
    "SpeedGrid",
    "MapAxis",
    "NumberTable",
    "Key",
    "Variant",
    "Table",
    "SCHEMA",
    "table",
    "toml_type",
]


class _Required:
    def __repr__(self):
        return "REQUIRED"


REQUIRED = _Required()
"""Default of a key that must be given."""


class Invalid(Exception):
    """A value failed its type's check (internal: the reader adds file, line and key).

    Parameters
    ----------
    message : str
        What was expected and what was given.
    is_type : bool
        True for a wrong type (the reader raises ConfigTypeError), False for a bad value.
    subkey : tuple of str
        Path below the key (e.g. ``('num',)`` for ``x = { num = ... }``).
    """

    def __init__(self, message: str, *, is_type: bool = False, subkey: tuple[str, ...] = ()):
        super().__init__(message)
        self.message = message
        self.is_type = is_type
        self.subkey = subkey


def toml_type(value) -> str:
    """TOML name of a parsed value's type (``'string'``, ``'integer'``, ``'array'``...).

    Parameters
    ----------
    value : object
        A value produced by :mod:`tomllib`.
    """
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, int):
        return "integer"
    if isinstance(value, float):
        return "float"
    if isinstance(value, str):
        return "string"
    if isinstance(value, list):
        return "array"
    if isinstance(value, dict):
        return "table"
    return "date/time" if hasattr(value, "isoformat") else type(value).__name__


def _got(value) -> str:
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"got {text} ({toml_type(value)})"


def _bounds(low, high, low_open, high_open) -> str:
    parts = []
    if low is not None:
        parts.append(f"{'>' if low_open else '>='} {low:g}")
    if high is not None:
        parts.append(f"{'<' if high_open else '<='} {high:g}")
    return " and ".join(parts)


def _number(value, what: str, low=None, high=None, low_open=False, high_open=False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise Invalid(f"expected {what}, {_got(value)}", is_type=True)
    x = float(value)
    if not math.isfinite(x):
        raise Invalid(f"expected a finite number, got {value!r}")
    if low is not None and (x < low or (low_open and x == low)):
        raise Invalid(f"must be {_bounds(low, None, low_open, False)}, got {value!r}")
    if high is not None and (x > high or (high_open and x == high)):
        raise Invalid(f"must be {_bounds(None, high, False, high_open)}, got {value!r}")
    return x


class ValueType:
    """A value type of the schema: checks and converts a parsed TOML value."""

    def check(self, value):
        """The converted value, or :class:`Invalid`.

        Parameters
        ----------
        value : object
            The parsed TOML value.
        """
        raise NotImplementedError

    def describe(self) -> str:
        """Short description for messages and the documentation (e.g. ``'number > 0'``)."""
        raise NotImplementedError


@dataclass(frozen=True)
class Number(ValueType):
    """A real number (TOML integer or float; finite), optionally bounded.

    Parameters
    ----------
    low, high : float, optional
        Bounds.
    low_open, high_open : bool
        Whether the bounds themselves are excluded.
    """

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False

    def check(self, value) -> float:
        """The value as float (see :class:`ValueType`).

        Parameters
        ----------
        value : object
            The parsed TOML value.
        """
        return _number(value, self.describe(), self.low, self.high, self.low_open, self.high_open)

    def describe(self) -> str:
        """``'number'`` with its bounds."""
        b = _bounds(self.low, self.high, self.low_open, self.high_open)
        return f"a number {b}" if b else "a number"


@dataclass(frozen=True)
class Integer(ValueType):
    """A TOML integer, optionally bounded.

    Parameters
    ----------
    low, high : int, optional
        Inclusive bounds.
    """

    low: int | None = None
    high: int | None = None

    def check(self, value) -> int:
        """The value as int (see :class:`ValueType`).

        Parameters
        ----------
        value : object
            The parsed TOML value.
        """
        if isinstance(value, bool) or not isinstance(value, int):
            raise Invalid(f"expected {self.describe()}, {_got(value)}", is_type=True)
        if self.low is not None and value < self.low:
            raise Invalid(f"must be >= {self.low}, got {value}")
        if self.high is not None and value > self.high:
            raise Invalid(f"must be <= {self.high}, got {value}")
        return int(value)

    def describe(self) -> str:
        """``'integer'`` with its bounds."""
        b = _bounds(self.low, self.high, False, False)
        return f"an integer {b}" if b else "an integer"


@dataclass(frozen=True)
class Boolean(ValueType):
    """``true`` or ``false``."""

    def check(self, value) -> bool:
        """The value (see :class:`ValueType`).

        Parameters
        ----------
        value : object
            The parsed TOML value.
        """
        if not isinstance(value, bool):
            raise Invalid(f"expected true or false, {_got(value)}", is_type=True)
        return value

    def describe(self) -> str:
        """``'true or false'``."""
        return "true or false"


def _choices(choices) -> tuple[str, ...]:
    return tuple(choices() if callable(choices) else choices)


@dataclass(frozen=True)
class Text(ValueType):
    """A string, optionally one of a set of choices.

    Parameters
    ----------
    choices : tuple of str or callable, optional
        Valid values (a callable is asked at check time, e.g. for registered sweep methods).
    choices_doc : str
        How the documentation names the choices when they are computed.
    """

    choices: tuple[str, ...] | Callable[[], tuple[str, ...]] | None = None
    choices_doc: str = ""

    def check(self, value) -> str:
        """The value (see :class:`ValueType`).

        Parameters
        ----------
        value : object
            The parsed TOML value.
        """
        if not isinstance(value, str):
            raise Invalid(f"expected {self.describe()}, {_got(value)}", is_type=True)
        if self.choices is not None:
            valid = _choices(self.choices)
            if value not in valid:
                raise Invalid(f"must be one of {', '.join(map(repr, valid))}; got {value!r}")
        return value

    def describe(self) -> str:
        """``'string'`` with its choices."""
        if self.choices is None:
            return "a string"
        if callable(self.choices):
            return f"a string: {self.choices_doc}"
        return "a string: " + ", ".join(f'"{c}"' for c in self.choices)


@dataclass(frozen=True)
class PerStrip(ValueType):
    """A number, or a list with one number per strip (the length is checked by the builder).

    Parameters
    ----------
    low : float, optional
        Lower bound of every value.
    low_open : bool
        Whether the bound is excluded.
    scalar : bool
        Whether a single number is accepted.
    """

    low: float | None = None
    low_open: bool = False
    scalar: bool = True

    def check(self, value):
        """A float or a tuple of floats (see :class:`ValueType`).

        Parameters
        ----------
        value : object
            The parsed TOML value.
        """
        if isinstance(value, list):
            if not value:
                raise Invalid("must not be an empty list")
            out = []
            for i, x in enumerate(value):
                try:
                    out.append(_number(x, "a number", self.low, None, self.low_open))
                except Invalid as exc:
                    raise Invalid(f"entry {i}: {exc.message}", is_type=exc.is_type) from None
            return tuple(out)
        if not self.scalar:
            raise Invalid(f"expected {self.describe()}, {_got(value)}", is_type=True)
        return _number(value, self.describe(), self.low, None, self.low_open)

    def describe(self) -> str:
        """Description with the bound."""
        b = _bounds(self.low, None, self.low_open, False)
        each = f"numbers {b}" if b else "numbers"
        return (f"a number or a list of {each} (one per strip)" if self.scalar
                else f"a list of {each} (one per strip)")


@dataclass(frozen=True)
class Texts(ValueType):
    """A non-empty list of distinct strings, optionally from a set of choices.

    Parameters
    ----------
    choices : tuple of str or callable, optional
        Valid values.
    choices_doc : str
        How the documentation names computed choices.
    """

    choices: tuple[str, ...] | Callable[[], tuple[str, ...]] | None = None
    choices_doc: str = ""

    def check(self, value) -> tuple[str, ...]:
        """A tuple of strings (see :class:`ValueType`).

        Parameters
        ----------
        value : object
            The parsed TOML value.
        """
        if not isinstance(value, list) or not all(isinstance(x, str) for x in value):
            raise Invalid(f"expected {self.describe()}, {_got(value)}", is_type=True)
        if not value:
            raise Invalid("must not be an empty list")
        if len(set(value)) != len(value):
            raise Invalid(f"entries must be distinct, got {value!r}")
        if self.choices is not None:
            valid = _choices(self.choices)
            bad = [x for x in value if x not in valid]
            if bad:
                raise Invalid(f"{bad[0]!r} is not valid; valid: {', '.join(map(repr, valid))}")
        return tuple(value)

    def describe(self) -> str:
        """``'list of strings'`` with its choices."""
        if self.choices is None:
            return "a list of distinct strings"
        if callable(self.choices):
            return f"a list of distinct strings: {self.choices_doc}"
        return "a list of distinct strings from " + ", ".join(f'"{c}"' for c in self.choices)


@dataclass(frozen=True)
class Matrix(ValueType):
    """A matrix as a list of rows of numbers (all rows of equal length; finite entries)."""

    def check(self, value) -> tuple[tuple[float, ...], ...]:
        """A tuple of row tuples (see :class:`ValueType`).

        Parameters
        ----------
        value : object
            The parsed TOML value.
        """
        if not isinstance(value, list) or not value or not all(isinstance(r, list) for r in value):
            raise Invalid(f"expected {self.describe()}, {_got(value)}", is_type=True)
        n = len(value[0])
        rows = []
        for i, r in enumerate(value):
            if len(r) != n or n == 0:
                raise Invalid(f"row {i} has {len(r)} entries, row 0 has {n} (rows must be of equal, "
                              "non-zero length)")
            try:
                rows.append(tuple(_number(x, "a number") for x in r))
            except Invalid as exc:
                raise Invalid(f"row {i}: {exc.message}", is_type=exc.is_type) from None
        return tuple(rows)

    def describe(self) -> str:
        """``'matrix'``."""
        return "a matrix: a list of rows, each a list of numbers"


def _range(value: dict, where: str, *, min_num: int, positive: bool) -> tuple[float, ...]:
    unknown = sorted(set(value) - {"start", "stop", "num"})
    if unknown:
        raise Invalid(f"unknown key {unknown[0]!r} in the range; valid keys: start, stop, num",
                      subkey=(unknown[0],))
    missing = [k for k in ("start", "stop", "num") if k not in value]
    if missing:
        raise Invalid(f"a range needs start, stop and num; missing {', '.join(missing)}")
    try:
        num = Integer(low=min_num).check(value["num"])
    except Invalid as exc:
        raise Invalid(exc.message, is_type=exc.is_type, subkey=("num",)) from None
    low = 0.0 if positive else None
    vals = {}
    for k in ("start", "stop"):
        try:
            vals[k] = _number(value[k], "a number", low, None, positive)
        except Invalid as exc:
            raise Invalid(exc.message, is_type=exc.is_type, subkey=(k,)) from None
    a, b = vals["start"], vals["stop"]
    if num == 1:
        return (a,)
    if not b > a:
        raise Invalid(f"stop ({b:g}) must be > start ({a:g}) {where}", subkey=("stop",))
    return tuple(a + (b - a) * k / (num - 1) for k in range(num))


@dataclass(frozen=True)
class SpeedGrid(ValueType):
    """Rotor speeds: a list of positive, strictly increasing numbers (at least two) or an
    evenly spaced range ``{ start = ..., stop = ..., num = ... }``."""

    def check(self, value) -> tuple[float, ...]:
        """A tuple of floats (see :class:`ValueType`).

        Parameters
        ----------
        value : object
            The parsed TOML value.
        """
        if isinstance(value, dict):
            return _range(value, "", min_num=2, positive=True)
        if not isinstance(value, list):
            raise Invalid(f"expected {self.describe()}, {_got(value)}", is_type=True)
        out = []
        for i, x in enumerate(value):
            try:
                out.append(_number(x, "a number", 0.0, None, True))
            except Invalid as exc:
                raise Invalid(f"entry {i}: {exc.message}", is_type=exc.is_type) from None
        if len(out) < 2:
            raise Invalid(f"needs at least 2 rotor speeds, got {len(out)}")
        for i in range(len(out) - 1):
            if not out[i + 1] > out[i]:
                raise Invalid(f"must be strictly increasing; entry {i + 1} ({out[i + 1]:g}) follows "
                              f"{out[i]:g}")
        return tuple(out)

    def describe(self) -> str:
        """Description of both forms."""
        return ("a list of at least 2 increasing numbers > 0, or a range "
                "{ start = ..., stop = ..., num = ... } (num >= 2)")


@dataclass(frozen=True)
class MapAxis(ValueType):
    """A stability-map axis: ``{ name = ..., values = [...] }`` (strictly increasing) or
    ``{ name = ..., start = ..., stop = ..., num = ... }`` (evenly spaced, ``num >= 1``)."""

    def check(self, value) -> tuple[str, tuple[float, ...]]:
        """``(name, values)`` (see :class:`ValueType`).

        Parameters
        ----------
        value : object
            The parsed TOML value.
        """
        if not isinstance(value, dict):
            raise Invalid(f"expected {self.describe()}, {_got(value)}", is_type=True)
        unknown = sorted(set(value) - {"name", "values", "start", "stop", "num"})
        if unknown:
            raise Invalid(f"unknown key {unknown[0]!r}; valid keys: name, values, start, stop, num",
                          subkey=(unknown[0],))
        name = value.get("name")
        if not isinstance(name, str) or not name:
            raise Invalid(f"name must be a map parameter name (a string), got {name!r}",
                          is_type=not isinstance(name, str), subkey=("name",))
        ranged = [k for k in ("start", "stop", "num") if k in value]
        if ("values" in value) == bool(ranged):
            raise Invalid("give either values = [...] or start, stop and num")
        if "values" not in value:
            return name, _range({k: value[k] for k in ranged}, "", min_num=1, positive=False)
        vals = value["values"]
        if not isinstance(vals, list):
            raise Invalid(f"values must be a list of numbers, {_got(vals)}", is_type=True, subkey=("values",))
        if not vals:
            raise Invalid("values must not be empty", subkey=("values",))
        out = []
        for i, x in enumerate(vals):
            try:
                out.append(_number(x, "a number"))
            except Invalid as exc:
                raise Invalid(f"values entry {i}: {exc.message}", is_type=exc.is_type,
                              subkey=("values",)) from None
        for i in range(len(out) - 1):
            if not out[i + 1] > out[i]:
                raise Invalid(f"values must be strictly increasing; entry {i + 1} ({out[i + 1]:g}) "
                              f"follows {out[i]:g}", subkey=("values",))
        return name, tuple(out)

    def describe(self) -> str:
        """Description of both forms."""
        return "a table { name = ..., values = [...] } or { name = ..., start = ..., stop = ..., num = ... }"


@dataclass(frozen=True)
class NumberTable(ValueType):
    """An inline table of ``name = number`` pairs."""

    def check(self, value) -> dict[str, float]:
        """A dict of floats (see :class:`ValueType`).

        Parameters
        ----------
        value : object
            The parsed TOML value.
        """
        if not isinstance(value, dict):
            raise Invalid(f"expected {self.describe()}, {_got(value)}", is_type=True)
        out = {}
        for k, x in value.items():
            try:
                out[str(k)] = _number(x, "a number")
            except Invalid as exc:
                raise Invalid(exc.message, is_type=exc.is_type, subkey=(str(k),)) from None
        return out

    def describe(self) -> str:
        """``'table of name = number'``."""
        return "a table { name = number, ... }"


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
