"""Checking a parsed TOML document against the schema (tables, keys, types, rules).

The result holds, per table, the converted values of the keys the file gives (defaults are
applied by the builder, which knows the cross-table rules). Every error is a
:class:`~whirlrom.config.errors.ConfigError` naming the file, the line, the table and the key.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from dataclasses import dataclass, field

from .errors import ConfigError, ConfigTypeError
from .locate import KeyLines
from .schema import SCHEMA, TABLES, Invalid, Key, Table, Variant, toml_type

__all__ = ["Source", "Section", "validate_document"]


def _suggest(name: str, valid: Iterable[str]) -> str:
    close = difflib.get_close_matches(name, list(valid), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


class Source:
    """Where a document comes from: its name (file path) and the line of every key.

    Parameters
    ----------
    text : str
        The TOML text.
    name : str
        File path or ``'<string>'``.
    """

    def __init__(self, text: str, name: str):
        self.name = name
        self.lines = KeyLines(text)

    def error(self, path: tuple[str, ...], message: str, *, is_type: bool = False,
              table_path: str | None = None, name_key: bool = True) -> ConfigError:
        """A ConfigError (or ConfigTypeError) at the key ``path``.

        Parameters
        ----------
        path : tuple of str
            Key path from the top of the document, e.g. ``('structure', 'kind')``.
        message : str
            What is wrong (without location and key).
        is_type : bool
            Whether it is a type error.
        table_path : str, optional
            The table the key belongs to (default: all but the last element of ``path``).
        name_key : bool
            Start the message with the key (False when ``message`` names it itself).
        """
        if table_path is None:
            table_path = ".".join(path[:-1])
        key = path[len(table_path.split(".")) if table_path else 0:]
        prefix = f"[{table_path}] " if table_path else ""
        if key and name_key:
            prefix += ".".join(key) + ": "
        cls = ConfigTypeError if is_type else ConfigError
        return cls(prefix + message, path=self.name, line=self.lines.line(path), key=".".join(path))


@dataclass
class Section:
    """The checked keys of one table of a document.

    Parameters
    ----------
    table : Table
        Its schema.
    values : dict
        Converted values of the keys given (no defaults).
    variant : Variant or None
        The kind in use (tables with a discriminating key).
    """

    table: Table
    values: dict = field(default_factory=dict)
    variant: Variant | None = None

    def get(self, name: str, default=None):
        """The value of ``name`` if given, else ``default`` (not the schema default).

        Parameters
        ----------
        name : str
            Key.
        default : object
            Returned when the key is absent.
        """
        return self.values.get(name, default)

    def value(self, name: str):
        """The value of ``name`` or its schema default (None when it has none).

        Parameters
        ----------
        name : str
            Key of the table or of its variant.
        """
        if name in self.values:
            return self.values[name]
        for k in self.table.keys_of(self.variant):
            if k.name == name:
                return None if k.required else k.default
        raise KeyError(name)

    def __contains__(self, name: str) -> bool:
        return name in self.values


def _subtables(path: str) -> dict[str, Table]:
    """Tables nested directly in ``path`` by their key."""
    out = {}
    depth = len(path.split(".")) if path else 0
    for t in SCHEMA:
        parts = t.path.split(".") if t.path else []
        if len(parts) == depth + 1 and ".".join(parts[:depth]) == path:
            out[parts[-1]] = t
    return out


def _check_rules(src: Source, table: Table, groups_exact, groups_most, given: dict, where: str) -> None:
    base = tuple(table.path.split(".")) if table.path else ()
    for group in groups_most:
        have = [k for k in group if k in given]
        if len(have) > 1:
            raise src.error(base + (have[1],), f"give only one of {' or '.join(group)} ({' and '.join(have)} "
                            f"given{where})", table_path=table.path)
    for group in groups_exact:
        have = [k for k in group if k in given]
        if len(have) > 1:
            raise src.error(base + (have[1],), f"give only one of {' or '.join(group)} ({' and '.join(have)} "
                            f"given{where})", table_path=table.path)
        if not have:
            raise src.error(base, f"missing key: give one of {' or '.join(group)}{where}",
                            table_path=table.path)


def _check_table(src: Source, table: Table, data, out: dict[str, Section]) -> None:
    base = tuple(table.path.split(".")) if table.path else ()
    if not isinstance(data, dict):
        raise src.error(base, f"must be a table ([{table.path}] or {base[-1]} = {{ ... }}), got "
                        f"{data!r} ({toml_type(data)})", is_type=True, table_path=table.path)
    subs = _subtables(table.path)
    variant = None
    where = ""
    if table.variant_key is not None:
        vkey = next(k for k in table.keys if k.name == table.variant_key)
        if table.variant_key in data:
            raw = data[table.variant_key]
            if not isinstance(raw, str):
                raise src.error(base + (table.variant_key,), f"expected a string: one of "
                                f"{', '.join(map(repr, table.variant_names()))}; got {raw!r} "
                                f"({toml_type(raw)})", is_type=True, table_path=table.path)
            variant = table.variant(raw)
            if variant is None:
                raise src.error(base + (table.variant_key,), f"must be one of "
                                f"{', '.join(map(repr, table.variant_names()))}; got {raw!r}"
                                f"{_suggest(raw, table.variant_names())}", table_path=table.path)
        elif vkey.required:
            raise src.error(base, f"missing required key {table.variant_key!r} (one of "
                            f"{', '.join(map(repr, table.variant_names()))})", table_path=table.path)
        else:
            variant = table.variant(vkey.default)
        where = f" for {table.variant_key} = {variant.name!r}"
    keys: dict[str, Key] = {k.name: k for k in table.keys_of(variant)}
    section = Section(table=table, variant=variant)
    for name, raw in data.items():
        if name in subs and isinstance(raw, dict):
            _check_table(src, subs[name], raw, out)
            continue
        if name in subs:
            _check_table(src, subs[name], raw, out)  # raises: not a table
        if name not in keys:
            valid = sorted(keys) + [f"[{s.path}]" for s in subs.values()]
            other = ""
            if table.variant_key is not None:
                owners = [var.name for var in table.variants if any(k.name == name for k in var.keys)]
                if owners:
                    other = (f" ({name!r} is a key of {table.variant_key} = "
                             f"{' or '.join(map(repr, owners))})")
            raise src.error(base + (name,), f"unknown key {name!r}{where}{other}{_suggest(name, keys)}; "
                            f"valid keys: {', '.join(valid)}", table_path=table.path, name_key=False)
        try:
            section.values[name] = keys[name].type.check(raw)
        except Invalid as exc:
            unit = f" [{keys[name].unit}]" if keys[name].unit and exc.is_type else ""
            raise src.error(base + (name,) + exc.subkey, exc.message + unit, is_type=exc.is_type,
                            table_path=table.path) from None
    _check_rules(src, table, table.one_of, table.at_most_one, section.values, "")
    if variant is not None:
        _check_rules(src, table, variant.one_of, variant.at_most_one, section.values, where)
    for k in keys.values():
        if k.required and k.name not in section.values:
            raise src.error(base, f"missing required key {k.name!r}{where} ({k.doc.rstrip('.')})",
                            table_path=table.path)
    out[table.path] = section


def validate_document(data: dict, src: Source) -> dict[str, Section]:
    """Check a parsed document against :data:`~whirlrom.config.schema.SCHEMA`.

    Parameters
    ----------
    data : dict
        ``tomllib.loads(text)``.
    src : Source
        Name and key lines of the text.

    Returns
    -------
    dict of str to Section
        The tables given (``''``: the top-level keys), with their converted values.

    Raises
    ------
    ConfigError
        Unknown table or key (named, with the valid ones), a missing required key, a rule broken
        (two alternatives given, neither given), a bad value.
    ConfigTypeError
        A value of the wrong type (the key, the expected type, the value given).
    """
    top = TABLES[""]
    tables = {t.path: t for t in SCHEMA if t.path and "." not in t.path}
    out: dict[str, Section] = {}
    top_values = {}
    for name, raw in data.items():
        if name in tables:
            _check_table(src, tables[name], raw, out)
        elif any(k.name == name for k in top.keys):
            top_values[name] = raw
        else:
            valid_tables = [f"[{t.path}]" for t in SCHEMA if t.path]
            if isinstance(raw, dict):
                raise src.error((name,), f"unknown table [{name}]{_suggest(name, tables)}; valid tables: "
                                f"{', '.join(valid_tables)}", table_path="", name_key=False)
            top_names = [k.name for k in top.keys]
            raise src.error((name,), f"unknown top-level key {name!r}{_suggest(name, top_names)}"
                            f"; valid top-level keys: {', '.join(k.name for k in top.keys)}; valid tables: "
                            f"{', '.join(valid_tables)}", table_path="", name_key=False)
    _check_table(src, top, top_values, out)
    return out
