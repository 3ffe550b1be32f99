"""Opt-in on-disk cache of identified spectra, ROMs and compiled model code.

Nothing is cached on disk unless asked for: pass ``cache_dir=`` to the functions that take it
(:class:`whirlrom.SweepContext`, :func:`whirlrom.identify`, ...) or set the environment
variable ``WHIRLROM_CACHE`` to a directory. ``cache_dir=False`` switches the cache off even
when the variable is set.

Keys
----
An entry is found by a key: the SHA-256 of a canonical JSON text of everything its value
depends on (:func:`cache_key`), for identified spectra the model definition (propeller and
aerodynamic model, as plain values), the operating point, every identification setting (the
excitation, the perturbed and mirrored DOFs, the frequency grid), the whirlrom and CasADi
versions. A changed input gives a new key, never a stale hit; arrays enter by their bytes.

Layout and concurrency
----------------------
``<cache_dir>/<kind>/<key[:2]>/<key>.h5`` (kinds ``spectra``, ``rom``) are ordinary whirlrom
HDF5 files written with the atomic writer of :mod:`whirlrom.io` (a temporary file in the same
directory, then :func:`os.replace`), so a reader sees a whole file or none, and writers racing
on the same key each leave a complete file (the last rename wins; both are equal).
``<cache_dir>/compiled/`` holds compiled model code (:mod:`whirlrom.model.compiled`), also
moved into place atomically. An unreadable entry (a damaged disk, a file of an older layout)
is reported in the log, removed and recomputed.
"""

from __future__ import annotations

import hashlib
import logging
import os
from pathlib import Path

import numpy as np

from ._version import __version__

__all__ = [
    "share_compiled_code_directory",
    "ENV_VAR",
    "ENV_COMPILED_DIRS",
    "cache_directory",
    "cache_key",
    "compiled_code_directory",
    "ResultCache",
    "result_cache",
]

log = logging.getLogger(__name__)

ENV_VAR = "WHIRLROM_CACHE"
"""Environment variable naming the default cache directory (unset or empty: no disk cache)."""

ENV_COMPILED_DIRS = "WHIRLROM_COMPILED_DIRS"
"""Extra directories (``os.pathsep``-separated) searched for compiled model code built by
another process (set for the workers of :mod:`whirlrom.parallel`'s local pools)."""

_process_dir: dict = {"pid": None, "path": None}


def cache_directory(cache_dir=None) -> Path | None:
    """The cache directory in effect, or None when caching on disk is off.

    Parameters
    ----------
    cache_dir : str, os.PathLike, bool or None
        A directory (created when missing); ``None`` (default): ``WHIRLROM_CACHE`` if set;
        ``False``: no disk cache whatever the environment says.

    Returns
    -------
    pathlib.Path or None

    Raises
    ------
    TypeError
        ``cache_dir`` is ``True`` or of another type.
    """
    if cache_dir is False:
        return None
    if cache_dir is True or (cache_dir is not None and not isinstance(cache_dir, str | os.PathLike)):
        raise TypeError(
            f"cache_dir must be a directory path, None (WHIRLROM_CACHE) or False (off), got {cache_dir!r}"
        )
    if cache_dir is None:
        env = os.environ.get(ENV_VAR, "").strip()
        if not env:
            return None
        cache_dir = env
    path = Path(cache_dir).expanduser()
    path.mkdir(parents=True, exist_ok=True)
    return path


def share_compiled_code_directory(path) -> None:
    """Build compiled model code into ``path``, another process's directory, instead of a
    temporary one of this process (without a disk cache): the workers of a local pool build
    into their parent's, so that a library one worker built is found by the others. The
    directory stays its owner's (removed at its exit, not at this process's).

    Parameters
    ----------
    path : str or Path
        An existing directory.
    """
    _process_dir.update(pid=os.getpid(), path=str(path))


def compiled_code_directory() -> Path:
    """Where this process keeps compiled model code: ``<cache>/compiled`` with a disk cache,
    else a temporary directory of the process (removed at exit).

    Returns
    -------
    pathlib.Path
    """
    disk = cache_directory()
    if disk is not None:
        path = disk / "compiled"
        path.mkdir(parents=True, exist_ok=True)
        return path
    if _process_dir["pid"] != os.getpid() or _process_dir["path"] is None:
        import atexit
        import shutil
        import tempfile

        tmp = tempfile.mkdtemp(prefix="whirlrom-compiled-")
        _process_dir.update(pid=os.getpid(), path=tmp)
        atexit.register(shutil.rmtree, tmp, True)
    return Path(_process_dir["path"])


def _canonical(value):
    """Plain-value form of ``value`` for hashing: arrays by dtype, shape and bytes."""
    if isinstance(value, np.ndarray):
        arr = np.ascontiguousarray(value)
        return {"__array__": [str(arr.dtype), list(arr.shape), hashlib.sha256(arr.tobytes()).hexdigest()]}
    if isinstance(value, dict):
        return {str(k): _canonical(x) for k, x in value.items()}
    if isinstance(value, list | tuple):
        return [_canonical(x) for x in value]
    return value


def cache_key(*parts) -> str:
    """SHA-256 key (hex) of ``parts`` and the whirlrom and CasADi versions.

    Parameters
    ----------
    *parts : object
        Plain values, numpy arrays, whirlrom frozen dataclasses (encoded by
        :func:`whirlrom.io.dumps`), or tuples/lists/dicts of them.

    Returns
    -------
    str
        64 hexadecimal digits.
    """
    from .io import dumps

    try:
        import casadi

        casadi_version = casadi.__version__
    except ImportError:  # pragma: no cover - casadi is a dependency
        casadi_version = ""
    text = dumps({"whirlrom": __version__, "casadi": casadi_version, "parts": _canonical(list(parts))})
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


class ResultCache:
    """Store of whirlrom result objects (anything with ``save(path)`` and ``cls.load(path)``).

    Parameters
    ----------
    directory : str or os.PathLike
        Root of the cache (created when missing).
    """

    def __init__(self, directory):
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.hits = 0
        self.misses = 0

    def __repr__(self) -> str:
        return f"ResultCache({str(self.directory)!r}, hits={self.hits}, misses={self.misses})"

    def __reduce__(self):
        return (ResultCache, (str(self.directory),))

    def path(self, kind: str, key: str) -> Path:
        """File of an entry.

        Parameters
        ----------
        kind : str
            Entry kind (a sub-directory), e.g. ``'spectra'``.
        key : str
            Key from :func:`cache_key`.
        """
        return self.directory / kind / key[:2] / f"{key}.h5"

    def load(self, cls, kind: str, key: str):
        """The cached object, or None (missing or unreadable: then removed).

        Parameters
        ----------
        cls : type
            Class with a ``load(path)`` classmethod.
        kind : str
            Entry kind.
        key : str
            Entry key.
        """
        path = self.path(kind, key)
        if not path.exists():
            self.misses += 1
            return None
        try:
            obj = cls.load(path)
        except Exception as exc:  # noqa: BLE001 - a damaged entry is recomputed, never fatal
            log.warning(
                "cache entry %s is unreadable (%s: %s); it is removed and recomputed",
                path,
                type(exc).__name__,
                exc,
            )
            try:
                path.unlink()
            except OSError:
                pass
            self.misses += 1
            return None
        self.hits += 1
        log.debug("cache hit %s", path)
        return obj

    def store(self, obj, kind: str, key: str) -> Path:
        """Write ``obj`` (its ``save`` method, atomic) under ``key``; returns the file.

        Parameters
        ----------
        obj : object
            Result with a ``save(path)`` method.
        kind : str
            Entry kind.
        key : str
            Entry key.
        """
        path = self.path(kind, key)
        path.parent.mkdir(parents=True, exist_ok=True)
        obj.save(path)
        return path

    def get_or_compute(self, cls, kind: str, key: str, compute):
        """The cached object for ``key``, or ``compute()`` stored under it.

        Parameters
        ----------
        cls : type
            Class of the value (``cls.load``).
        kind : str
            Entry kind.
        key : str
            Entry key.
        compute : callable
            ``compute() -> obj``, called on a miss.
        """
        obj = self.load(cls, kind, key)
        if obj is None:
            obj = compute()
            try:
                self.store(obj, kind, key)
            except OSError as exc:  # a full or read-only disk must not lose the result
                log.warning("could not write cache entry %s: %s", self.path(kind, key), exc)
        return obj


def result_cache(cache_dir=None) -> ResultCache | None:
    """The :class:`ResultCache` of :func:`cache_directory` (None when caching is off).

    Parameters
    ----------
    cache_dir : str, os.PathLike, bool or None
        As for :func:`cache_directory`.
    """
    path = cache_directory(cache_dir)
    return None if path is None else ResultCache(path)
