"""Typed load errors of the whirlrom file layer.

Every problem with a file that is not an ordinary operating-system error (missing file,
permissions) is a :class:`WhirlromFileError`, a :class:`ValueError` whose message starts with
the file's path; the subclasses say what is wrong, so that callers can react to a wrong kind
or a too new schema differently from a corrupt file.
"""

from __future__ import annotations

import os

__all__ = [
    "WhirlromFileError",
    "CorruptFileError",
    "FileKindError",
    "SchemaVersionError",
    "MissingDataError",
    "ShapeMismatchError",
    "InvalidContentError",
]


class WhirlromFileError(ValueError):
    """A file cannot be loaded as the requested whirlrom object.

    Attributes
    ----------
    path : str
        The file concerned.
    problem : str
        What is wrong with it.
    """

    def __init__(self, path, problem: str):
        """Error about one file.

        Parameters
        ----------
        path : str, os.PathLike or None
            The file concerned (None: ``"<unknown>"``).
        problem : str
            What is wrong with it; the message is ``"<path>: <problem>"``.
        """
        self.path = os.fspath(path) if path is not None else "<unknown>"
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")

    def __reduce__(self):
        return (self.__class__, (self.path, self.problem))


class CorruptFileError(WhirlromFileError):
    """Not an HDF5 file, or a truncated / corrupt one."""


class FileKindError(WhirlromFileError):
    """Not a whirlrom file, or a whirlrom file of another kind (e.g. a ROM given to
    ``TransferMatrix.load``)."""


class SchemaVersionError(WhirlromFileError):
    """``schema_version`` missing, malformed, or outside the range this whirlrom can read."""


class MissingDataError(WhirlromFileError):
    """A required dataset or attribute is absent."""


class ShapeMismatchError(WhirlromFileError):
    """A dataset has the wrong number of dimensions or an inconsistent shape."""


class InvalidContentError(WhirlromFileError):
    """Data present with the right shape but wrong values (units, dtype, failed validation)."""
