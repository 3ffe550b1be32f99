"""Errors of configuration files: what is wrong, where (file and line) and with which key."""

from __future__ import annotations

__all__ = ["ConfigError", "ConfigTypeError"]


class ConfigError(ValueError):
    """A configuration file (or string) is not valid.

    The message starts with ``<file>:<line>:`` when the line is known, names the table and
    the key, and says what is valid.

    Parameters
    ----------
    message : str
        What is wrong and what would be valid (without the location prefix).
    path : str, optional
        The file (or ``'<string>'``).
    line : int, optional
        1-based line of the offending key or table header.
    key : str, optional
        Dotted key path, e.g. ``'structure.pitch_frequency_hz'`` (``''`` for the whole file).

    Attributes
    ----------
    reason : str
        ``message`` without the location prefix.
    """

    def __init__(self, message: str, *, path: str | None = None, line: int | None = None, key: str = ""):
        self.reason = message
        self.path = path
        self.line = line
        self.key = key
        where = ""
        if path is not None:
            where = f"{path}:{line}: " if line is not None else f"{path}: "
        super().__init__(where + message)


class ConfigTypeError(ConfigError, TypeError):
    """A configuration value has the wrong type (e.g. a string where a number is expected).

    Also a :class:`TypeError`, so that code catching either the value or the type errors of
    whirlrom's constructors catches it.

    Parameters
    ----------
    message : str
        What is wrong: the key, the expected type and the value given.
    path : str, optional
        The file.
    line : int, optional
        1-based line of the key.
    key : str, optional
        Dotted key path.
    """
