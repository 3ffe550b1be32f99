"""Line numbers of TOML keys and tables (``tomllib`` reports none for valid documents).

The scanner follows table headers (``[a.b]``) and key lines (``key = ...``, dotted keys,
inline tables ``key = { sub = ... }``), skipping comments and the bodies of multi-line
strings and arrays, and records the first line at which every key path is defined. A key
path that is not written anywhere (a missing required key) falls back to the line of its
closest defined parent (the table header).
"""

from __future__ import annotations

import re

__all__ = ["KeyLines"]

_HEADER = re.compile(r"^\s*\[\s*([^\[\]]+?)\s*\]\s*(#.*)?$")
_ARRAY_HEADER = re.compile(r"^\s*\[\[\s*([^\[\]]+?)\s*\]\]")
_BARE_OR_QUOTED = r'(?:[A-Za-z0-9_\-]+|"[^"]*"|\'[^\']*\')'
_KEY = re.compile(rf"^\s*({_BARE_OR_QUOTED}(?:\s*\.\s*{_BARE_OR_QUOTED})*)\s*=")
_INLINE_KEY = re.compile(rf"[{{,]\s*({_BARE_OR_QUOTED}(?:\s*\.\s*{_BARE_OR_QUOTED})*)\s*=")


def _split(dotted: str) -> tuple[str, ...]:
    parts = re.findall(_BARE_OR_QUOTED, dotted)
    return tuple(p[1:-1] if p[:1] in "\"'" else p for p in parts)


def _strip_strings(line: str) -> str:
    """The line with string contents blanked (so that ``#``, ``{`` or ``=`` inside strings
    are not read as syntax) and the comment removed."""
    out, quote, i = [], None, 0
    while i < len(line):
        ch = line[i]
        if quote:
            if ch == "\\" and quote == '"':
                out.append("  ")
                i += 2
                continue
            if ch == quote:
                quote = None
                out.append(ch)
            else:
                out.append(" ")
        elif ch in "\"'":
            quote = ch
            out.append(ch)
        elif ch == "#":
            break
        else:
            out.append(ch)
        i += 1
    return "".join(out)


class KeyLines:
    """First line of every key path of a TOML text.

    Parameters
    ----------
    text : str
        The TOML document.
    """

    def __init__(self, text: str):
        self._lines: dict[tuple[str, ...], int] = {}
        table: tuple[str, ...] = ()
        in_multiline: str | None = None
        open_brackets = 0
        for number, raw in enumerate(text.splitlines(), start=1):
            if in_multiline is not None:
                if raw.count(in_multiline) % 2 == 1:
                    in_multiline = None
                continue
            if open_brackets > 0:  # continuation of a multi-line array
                clean = _strip_strings(raw)
                open_brackets += clean.count("[") + clean.count("{") - clean.count("]") - clean.count("}")
                continue
            m = _ARRAY_HEADER.match(raw)
            if m:
                table = _split(m.group(1))
                self._lines.setdefault(table, number)
                continue
            m = _HEADER.match(raw)
            if m:
                table = _split(m.group(1))
                self._lines.setdefault(table, number)
                continue
            for quote in ('"""', "'''"):
                if raw.count(quote) % 2 == 1:
                    in_multiline = quote
            m = _KEY.match(raw)
            if not m:
                continue
            path = table + _split(m.group(1))
            self._lines.setdefault(path, number)
            value = _strip_strings(raw[m.end():])
            for inner in _INLINE_KEY.finditer(value):
                # keys of inline tables, one level (and dotted keys) deep: enough to place a
                # [map] axis or a fixed parameter
                self._lines.setdefault(path + _split(inner.group(1)), number)
            open_brackets = value.count("[") + value.count("{") - value.count("]") - value.count("}")

    def line(self, path) -> int | None:
        """Line (1-based) where ``path`` or its closest written parent is defined.

        Parameters
        ----------
        path : tuple of str or str
            Key path, e.g. ``('structure', 'pitch_frequency_hz')`` or ``'structure.kind'``.

        Returns
        -------
        int or None
            None when neither the path nor any parent is written (e.g. the top level).
        """
        if isinstance(path, str):
            path = tuple(p for p in path.split(".") if p)
        path = tuple(path)
        while path:
            if path in self._lines:
                return self._lines[path]
            path = path[:-1]
        return None
