"""whirlrom files: the self-describing root header, atomic writing and the checked open.

Root attributes (all files): ``whirlrom_kind`` (str, e.g. ``"TransferMatrix"``,
``"PropellerROM"``, ``"FlutterSweep"``), ``schema_version`` (int, per kind),
``whirlrom_version`` (the writing package version), ``created`` (ISO 8601 UTC time stamp).

Atomic writes
-------------
:func:`write_file` writes to a temporary file in the destination directory, flushes and
fsyncs it, then moves it over the destination with :func:`os.replace` (atomic on POSIX and
Windows) and fsyncs the directory. If anything fails before the move, the temporary file is
removed and an existing destination file is left untouched. (Only a hard kill of the process
between creation and removal can leave a hidden ``.<name>.*.tmp`` file behind.)
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import logging
import numbers
import os
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass

import h5py
import numpy as np

from .._version import __version__
from .errors import CorruptFileError, FileKindError, SchemaVersionError

__all__ = ["FileHeader", "write_file", "open_file", "read_header"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class FileHeader:
    """Root attributes of a whirlrom file.

    Attributes
    ----------
    path : str
        File path.
    kind : str
        ``whirlrom_kind``.
    schema_version : int
        Layout version of that kind.
    whirlrom_version : str
        Version of the package that wrote the file (``""`` if absent).
    created : str
        ISO 8601 UTC creation time (``""`` if absent).
    """

    path: str
    kind: str
    schema_version: int
    whirlrom_version: str
    created: str


def _package_version() -> str:
    return str(__version__)


@contextlib.contextmanager
def write_file(path, kind: str, schema_version: int) -> Iterator[h5py.File]:
    """Open a new whirlrom file for writing, atomically replacing ``path`` on success.

    Parameters
    ----------
    path : str or os.PathLike
        Destination file; its directory must exist. An existing file is replaced only when
        the ``with`` block completes without an exception.
    kind : str
        ``whirlrom_kind`` root attribute (e.g. ``"TransferMatrix"``).
    schema_version : int
        ``schema_version`` root attribute (>= 1).

    Yields
    ------
    h5py.File
        The temporary file, opened for writing, with the root attributes already set.

    Examples
    --------
    >>> with write_file("tm.h5", "TransferMatrix", 1) as f:  # doctest: +SKIP
    ...     write_array(f, "omega", omega, units="rad/s")
    """
    path = os.fspath(path)
    if not isinstance(kind, str) or not kind:
        raise TypeError(f"kind must be a non-empty string, got {kind!r}")
    if (
        isinstance(schema_version, bool)
        or not isinstance(schema_version, numbers.Integral)
        or schema_version < 1
    ):
        raise ValueError(f"schema_version must be an integer >= 1, got {schema_version!r}")
    directory = os.path.dirname(os.path.abspath(path))
    base = os.path.basename(path)
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{base}.", suffix=".tmp")
    os.close(fd)
    try:
        h5 = h5py.File(tmp, "w")
        try:
            h5.attrs["whirlrom_kind"] = kind
            h5.attrs["schema_version"] = np.int64(schema_version)
            h5.attrs["whirlrom_version"] = _package_version()
            h5.attrs["created"] = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
            yield h5
            h5.flush()
        finally:
            h5.close()
        _fsync_path(tmp)
        _set_mode(tmp, path)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    _fsync_dir(directory)
    logger.debug("wrote %s (%s, schema %d)", path, kind, schema_version)


def _fsync_path(p: str) -> None:
    fd = os.open(p, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(directory: str) -> None:
    # Makes the rename durable on POSIX; not possible (nor needed) on Windows.
    if not hasattr(os, "O_DIRECTORY"):
        return
    try:
        fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _set_mode(tmp: str, dest: str) -> None:
    # mkstemp creates 0600 files; give the result the permissions a plain open() would
    # (or keep those of the file being replaced).
    try:
        mode = os.stat(dest).st_mode & 0o7777
    except OSError:
        mode = 0o666 & ~_umask()
    with contextlib.suppress(OSError):
        os.chmod(tmp, mode)


def _umask() -> int:
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except OSError:
        pass
    current = os.umask(0o022)
    os.umask(current)
    return current


def _attr_str(h5: h5py.File, name: str) -> str | None:
    if name not in h5.attrs:
        return None
    val = h5.attrs[name]
    if isinstance(val, bytes):
        return val.decode("utf-8", "replace")
    return str(val)


def _header(h5: h5py.File, path: str) -> FileHeader:
    kind = _attr_str(h5, "whirlrom_kind")
    if kind is None:
        raise FileKindError(path, "not a whirlrom file (HDF5 root attribute 'whirlrom_kind' missing)")
    if "schema_version" not in h5.attrs:
        raise SchemaVersionError(path, f"{kind} file without the root attribute 'schema_version'")
    raw = h5.attrs["schema_version"]
    if isinstance(raw, np.ndarray) and raw.size == 1:
        raw = raw.reshape(()).item()
    if isinstance(raw, bool | np.bool_) or not isinstance(raw, numbers.Integral):
        raise SchemaVersionError(path, f"schema_version must be an integer, got {raw!r}")
    return FileHeader(
        path=path,
        kind=kind,
        schema_version=int(raw),
        whirlrom_version=_attr_str(h5, "whirlrom_version") or "",
        created=_attr_str(h5, "created") or "",
    )


def _open_h5(path: str) -> h5py.File:
    if not os.path.exists(path):
        raise FileNotFoundError(errno.ENOENT, "no such whirlrom file", path)
    if os.path.isdir(path):
        raise IsADirectoryError(errno.EISDIR, "expected a whirlrom HDF5 file, got a directory", path)
    try:
        return h5py.File(path, "r")
    except OSError as exc:
        if "unable to lock file" in str(exc):
            # not the file's fault: another process holds it open for writing
            raise OSError(errno.EAGAIN, f"file is locked by another HDF5 writer ({exc})", path) from exc
        size = os.path.getsize(path)
        raise CorruptFileError(
            path,
            f"not a readable HDF5 file (wrong format, truncated or corrupt; {size} bytes): {exc}",
        ) from exc


def read_header(path) -> FileHeader:
    """Root attributes of any whirlrom file (no kind or version check beyond presence).

    Parameters
    ----------
    path : str or os.PathLike
        File to read.

    Returns
    -------
    FileHeader

    Raises
    ------
    CorruptFileError, FileKindError, SchemaVersionError
        See :class:`WhirlromFileError`.
    """
    path = os.fspath(path)
    h5 = _open_h5(path)
    try:
        return _header(h5, path)
    except OSError as exc:
        raise CorruptFileError(path, f"cannot read the file header: {exc}") from exc
    finally:
        h5.close()


@contextlib.contextmanager
def open_file(path, kind: str, max_schema_version: int, min_schema_version: int = 1) -> Iterator[h5py.File]:
    """Open a whirlrom file for reading after checking its kind and schema version.

    Parameters
    ----------
    path : str or os.PathLike
        File to read.
    kind : str
        Expected ``whirlrom_kind``.
    max_schema_version : int
        Newest schema version of ``kind`` this code can read.
    min_schema_version : int
        Oldest schema version still readable (default 1).

    Yields
    ------
    h5py.File
        Open read-only. ``int(f.attrs["schema_version"])`` has been checked to lie in the
        supported range; readers of several versions branch on it. HDF5 ``OSError`` raised
        inside the ``with`` block (truncated or corrupt data) is re-raised as
        :class:`CorruptFileError`.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    CorruptFileError
        Not HDF5, truncated, or unreadable data (also for HDF5 read errors inside the block).
    FileKindError
        Not a whirlrom file, or of another kind.
    SchemaVersionError
        ``schema_version`` missing, malformed, or outside ``[min, max]``.
    """
    path = os.fspath(path)
    h5 = _open_h5(path)
    try:
        try:
            head = _header(h5, path)
        except OSError as exc:
            raise CorruptFileError(path, f"cannot read the file header: {exc}") from exc
        if head.kind != kind:
            raise FileKindError(path, f"is a {head.kind!r} file, expected a {kind!r} file")
        if head.schema_version > max_schema_version:
            raise SchemaVersionError(
                path,
                f"{kind} schema_version {head.schema_version} (written by whirlrom "
                f"{head.whirlrom_version or 'unknown'}) is newer than the newest this whirlrom "
                f"({_package_version()}) reads, {max_schema_version}; upgrade whirlrom",
            )
        if head.schema_version < min_schema_version:
            raise SchemaVersionError(
                path,
                f"{kind} schema_version {head.schema_version} is older than the oldest "
                f"supported, {min_schema_version}",
            )
        try:
            yield h5
        except OSError as exc:
            raise CorruptFileError(path, f"HDF5 read error (truncated or corrupt data): {exc}") from exc
    finally:
        h5.close()

