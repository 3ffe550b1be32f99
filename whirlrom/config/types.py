"""Value types of the configuration schema: each checks a parsed TOML value, converts it, and
describes itself in the words that both the error messages and the documentation use."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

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
