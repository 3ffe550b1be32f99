"""whirlrom files: the self-describing root header, atomic writing and the checked open.

Root attributes (all files): ``whirlrom_kind`` (str, e.g. ``"TransferMatrix"``,
``"PropellerROM"``, ``"FlutterSweep"``), ``schema_version`` (int, per kind),
``whirlrom_version`` (the writing package version), ``created`` (ISO 8601 UTC time stamp).

Files written by this version also carry ``checksums = "sha256"``: every dataset and JSON
attribute has a SHA-256 digest that the readers verify (:mod:`whirlrom.io.datasets`).

Atomic writes
-------------
:func:`write_file` writes to a temporary file in the destination directory, flushes and
fsyncs it, then moves it over the destination with :func:`os.replace` (atomic on POSIX and
Windows) and fsyncs the directory. If anything fails before the move, the temporary file is
removed and an existing destination file is left untouched.

Temporary files and the ones killed writers leave
-------------------------------------------------
The temporary file is named ``.<first 16 characters of the name>.whirlrom-<pid>-<host>-<boot>-<random>.tmp``
(at most 62 characters, so that any destination name the file system accepts, up to 255
characters, can be written); ``<pid>`` is the writer's process id, ``<host>`` a digest of the
host name and the process-id namespace, ``<boot>`` one of the boot id. Only a hard kill of
the writer (SIGKILL, power loss) can leave one behind. Each :func:`write_file` removes, in
its destination directory, the temporary files of writers that are certainly dead: of this
host and process-id namespace, not touched for :data:`ORPHAN_AGE_S` seconds, not locked by an
HDF5 writer, and whose process no longer exists (or that were written before the last boot).
A live writer's file is never removed; neither is a file of another host, whose processes
cannot be checked.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import functools
import hashlib
import logging
import numbers
import os
import re
import secrets
import socket
import time
from collections.abc import Iterator
from dataclasses import dataclass

import h5py
import numpy as np

from .._version import __version__
from .datasets import CHECKSUMS
from .errors import CorruptFileError, FileKindError, SchemaVersionError

__all__ = ["FileHeader", "write_file", "write_text", "open_file", "read_header", "check_writable",
           "remove_orphans", "ORPHAN_AGE_S"]

ORPHAN_AGE_S = 3600.0
"""Age (s since the last modification) from which a dead writer's temporary file is removed."""

_TMP_PATTERN = re.compile(r"^\.(?P<hint>.{0,16}?)\.whirlrom-(?P<pid>[0-9]+)-(?P<host>[0-9a-f]{8})-"
                          r"(?P<boot>[0-9a-f]{4})-(?P<rand>[0-9a-z]{8})\.tmp$", re.DOTALL)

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
    checksums : str
        ``"sha256"`` when the datasets carry verified digests, ``""`` for files written
        before checksums existed (read without verification).
    """

    path: str
    kind: str
    schema_version: int
    whirlrom_version: str
    created: str
    checksums: str = ""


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
    with _replacing(path) as tmp:
        try:
            h5 = h5py.File(tmp, "w")
        except OSError as exc:
            raise _naming(exc, path, f"creating its temporary file failed ({exc})") from exc
        try:
            h5.attrs["whirlrom_kind"] = kind
            h5.attrs["schema_version"] = np.int64(schema_version)
            h5.attrs["whirlrom_version"] = _package_version()
            h5.attrs["created"] = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
            h5.attrs["checksums"] = CHECKSUMS
            yield h5
            h5.flush()
        finally:
            h5.close()
    logger.debug("wrote %s (%s, schema %d)", path, kind, schema_version)


@contextlib.contextmanager
def _replacing(path: str) -> Iterator[str]:
    """A temporary file beside ``path`` (yielded by name) that replaces ``path`` when the
    block completes, durably; removed on any exception. The rules of every whirlrom writer:
    :func:`check_writable` first, dead writers' orphans removed, a short unique temporary
    name, the permissions a plain ``open()`` would give."""
    directory = check_writable(path)
    remove_orphans(directory)
    tmp = _create_temp(directory, os.path.basename(path), path)
    try:
        yield tmp
        try:
            _fsync_path(tmp)
            _set_mode(tmp, path)
            os.replace(tmp, path)
        except OSError as exc:
            raise _naming(exc, path, str(exc.strerror or exc)) from exc
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    _fsync_dir(directory)


def write_text(path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically, by the rules of :func:`write_file`
    (the JSON and text results of the studies and the command line).

    Parameters
    ----------
    path : str or os.PathLike
        Destination file; its directory must exist. An existing file is replaced only on
        success.
    text : str
        The content.
    """
    if not isinstance(text, str):
        raise TypeError(f"text must be a str, got {type(text).__name__}")
    path = os.fspath(path)
    with _replacing(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
    logger.debug("wrote %s (text)", path)


def _naming(exc: OSError, path: str, what: str) -> OSError:
    """The same kind of OSError, naming the user's ``path`` instead of the temporary file."""
    cls = type(exc) if isinstance(exc, OSError) else OSError
    try:
        return cls(exc.errno or errno.EIO, f"cannot write {path}: {what}", path)
    except TypeError:  # an OSError subclass with another constructor
        return OSError(exc.errno or errno.EIO, f"cannot write {path}: {what}", path)


def check_writable(path) -> str:
    """Check, before any work, that a whirlrom file can be written at ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        Destination file.

    Returns
    -------
    str
        Its directory (absolute).

    Raises
    ------
    FileNotFoundError
        The directory does not exist.
    IsADirectoryError
        ``path`` is a directory.
    PermissionError
        The directory is not writable, or ``path`` is an existing file that cannot be replaced.
    OSError
        The name is too long for the file system (``ENAMETOOLONG``).
    All name the user's ``path``.
    """
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise IsADirectoryError(errno.EISDIR, f"cannot write {path}: it is a directory, give a file name",
                                path)
    if not os.path.isdir(directory):
        raise FileNotFoundError(errno.ENOENT,
                                f"cannot write {path}: the directory {directory} does not exist", path)
    if not os.access(directory, os.W_OK | os.X_OK):
        raise PermissionError(errno.EACCES, f"cannot write {path}: the directory {directory} is not writable",
                              path)
    name_max = _name_max(directory)
    if len(os.fsencode(os.path.basename(path))) > name_max:
        raise OSError(errno.ENAMETOOLONG, f"cannot write {path}: the file name is longer than the "
                      f"{name_max} bytes the file system allows", path)
    return directory


def _name_max(directory: str) -> int:
    try:
        return int(os.pathconf(directory, "PC_NAME_MAX"))
    except (OSError, ValueError, AttributeError):
        return 255


@functools.cache
def _host_tags() -> tuple[str, str]:
    """(host, boot) tags of this process: digests of the host name with the process-id
    namespace, and of the boot id (both constant for the process's life)."""
    ns = ""
    with contextlib.suppress(OSError):
        ns = str(os.stat("/proc/self/ns/pid").st_ino)
    boot = ""
    with contextlib.suppress(OSError):
        with open("/proc/sys/kernel/random/boot_id") as fh:
            boot = fh.read().strip()
    host = hashlib.sha256(f"{socket.gethostname()}|{ns}".encode()).hexdigest()[:8]
    return host, hashlib.sha256(boot.encode()).hexdigest()[:4]


def _create_temp(directory: str, base: str, path: str) -> str:
    host, boot = _host_tags()
    hint = base[:16]
    for _ in range(100):
        rand = "".join(secrets.choice("0123456789abcdefghijklmnopqrstuvwxyz") for _ in range(8))
        tmp = os.path.join(directory, f".{hint}.whirlrom-{os.getpid()}-{host}-{boot}-{rand}.tmp")
        try:
            fd = os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600)
        except FileExistsError:
            continue
        except OSError as exc:
            raise _naming(exc, path, f"creating its temporary file in {directory} failed "
                                     f"({exc.strerror or exc})") from exc
        os.close(fd)
        return tmp
    raise FileExistsError(errno.EEXIST, f"cannot write {path}: no free temporary name in {directory}", path)


def _process_alive(pid: int) -> bool:
    if pid <= 0:
        return True  # not a process id: never claim it is dead
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True  # exists (another user's) or cannot be checked
    return True


def _locked(path: str) -> bool:
    """Whether another process holds an HDF5 (flock) lock on ``path``."""
    try:
        import fcntl
    except ImportError:  # no flock (Windows): rely on the other criteria
        return False
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return True  # cannot check: leave it
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return True
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return False
    finally:
        os.close(fd)


def remove_orphans(directory, *, min_age: float = ORPHAN_AGE_S) -> list[str]:
    """Remove the temporary files that dead writers left in ``directory`` (module notes).

    Parameters
    ----------
    directory : str or os.PathLike
        Folder to clean (only whirlrom temporary files are considered).
    min_age : float
        Seconds since a file's last modification before it may be removed (default
        :data:`ORPHAN_AGE_S`).

    Returns
    -------
    list of str
        The files removed.
    """
    directory = os.fspath(directory)
    host, boot = _host_tags()
    now = time.time()
    removed = []
    try:
        entries = list(os.scandir(directory))
    except OSError:
        return removed
    for entry in entries:
        m = _TMP_PATTERN.match(entry.name)
        if m is None or m.group("host") != host:
            continue
        try:
            if not entry.is_file(follow_symlinks=False) or now - entry.stat().st_mtime < min_age:
                continue
        except OSError:
            continue
        pid = int(m.group("pid"))
        dead = m.group("boot") != boot or not _process_alive(pid)
        if pid == os.getpid() and m.group("boot") == boot:
            dead = False  # this process's own (e.g. a nested write still open)
        if not dead or _locked(entry.path):
            continue
        try:
            os.unlink(entry.path)
        except OSError:
            continue
        removed.append(entry.path)
        logger.info("removed %s, the temporary file of a dead writer (pid %d)", entry.path, pid)
    return removed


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
        checksums=_attr_str(h5, "checksums") or "",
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

