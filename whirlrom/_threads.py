"""BLAS threading: confined to whirlrom's own work, never changed on import.

whirlrom works with many small matrices (tens of states, batched over frequency), where a
multi-threaded BLAS spends its time synchronising threads: on a 2-core machine one BLAS thread
is several times faster (``fit_rom`` of the flap spectra 8x, the sweep tests 2-4x;
``studies/benchmarks/bench_threads.py``). Importing whirlrom changes nothing in the process (no
environment variable, no thread pool). Instead:

- :data:`blas_confined` (a re-entrant context manager and decorator) is applied at the heavy
  public entry points (identification, fitting, the pk/g/cFRF/Floquet solvers, the sweep, the
  command line). The
  outermost entry on a thread limits the BLAS pools to ``WHIRLROM_BLAS_THREADS`` threads
  (default 1; ``0`` leaves BLAS alone) and restores the previous sizes on exit; nested entries
  cost a counter increment. If the pools are already that small (the user limited them), it
  does nothing.
- :func:`limit_blas_threads` limits the whole process explicitly, for programs that call
  lower-level functions in loops (the benchmarks do this once).

The outermost entry costs about 40 microseconds (threadpoolctl's cached controller; a plain
``threadpool_limits`` call rescans the loaded libraries, 3-6 ms), nested entries under a
microsecond, against milliseconds to seconds of work behind every entry point that carries it.
"""

from __future__ import annotations

import os
import sys
import threading
from contextlib import ContextDecorator

from . import _validation as v

__all__ = ["blas_confined", "configured_threads", "limit_blas_threads"]

ENV_VAR = "WHIRLROM_BLAS_THREADS"

_state = threading.local()  # depth and active limiter of this thread's outermost entry
_cache_lock = threading.Lock()
_cache: dict = {"controller": None, "n_modules": -1}


def configured_threads() -> int | None:
    """BLAS threads for whirlrom's own work: ``WHIRLROM_BLAS_THREADS`` (default 1).

    Returns
    -------
    int or None
        The thread count, or None for ``WHIRLROM_BLAS_THREADS=0`` (leave BLAS alone).

    Raises
    ------
    ValueError
        If the variable is set to anything but a non-negative integer.
    """
    raw = os.environ.get(ENV_VAR, "").strip()
    if not raw:
        return 1
    try:
        n = int(raw)
    except ValueError:
        n = -1
    if n < 0:
        raise ValueError(f"{ENV_VAR} must be a non-negative integer (0: leave BLAS alone), got {raw!r}")
    return n or None


def _blas_controller():
    """threadpoolctl controller of the loaded BLAS libraries, rebuilt when modules were imported
    since the last scan (a new extension module may bring a new BLAS)."""
    try:
        from threadpoolctl import get_cached_controller  # threadpoolctl >= 3.6
    except ImportError:  # pragma: no cover - older threadpoolctl: the same cache, kept here
        from threadpoolctl import ThreadpoolController

        with _cache_lock:
            if _cache["controller"] is None or _cache["n_modules"] != len(sys.modules):
                _cache["controller"] = ThreadpoolController()
                _cache["n_modules"] = len(sys.modules)
            ctl = _cache["controller"]
    else:
        ctl = get_cached_controller()
    return ctl.select(user_api="blas")


def _limit_if_needed():
    n = configured_threads()
    if n is None:
        return None
    ctl = _blas_controller()
    if all(info["num_threads"] <= n for info in ctl.info()):
        return None  # already small enough: nothing to change, nothing to restore
    limiter = ctl.limit(limits=n, user_api="blas")
    limiter.__enter__()
    return limiter


class _BlasConfined(ContextDecorator):
    """Re-entrant, per-thread BLAS limit around whirlrom's own work (see the module notes)."""

    def __enter__(self):
        depth = getattr(_state, "depth", 0)
        if depth == 0:
            _state.limiter = _limit_if_needed()
        _state.depth = depth + 1
        return self

    def __exit__(self, exc_type, exc, tb):
        _state.depth -= 1
        if _state.depth == 0:
            limiter, _state.limiter = _state.limiter, None
            if limiter is not None:
                limiter.__exit__(None, None, None)
        return False


blas_confined = _BlasConfined()
"""Context manager and decorator: whirlrom's BLAS limit for the enclosed work only."""


def limit_blas_threads(n: int = 1):
    """Limit the BLAS thread pools of the whole process to ``n`` threads (explicit opt-in).

    whirlrom never does this by itself; its heavy entry points confine their own BLAS use
    (:data:`blas_confined`). Call this once at the start of a program that spends its time in
    lower-level calls outside those entry points (a test suite, a script looping over
    ``transfer(omega)``).

    Parameters
    ----------
    n : int
        Threads per BLAS library (>= 1).

    Returns
    -------
    threadpoolctl.ThreadpoolController limiter
        Call its ``restore_original_limits()`` to undo the limit, or use the call as a
        ``with`` block (the previous sizes are restored at its end).

    Examples
    --------
    >>> import whirlrom
    >>> limits = whirlrom.limit_blas_threads(1)  # doctest: +SKIP
    """
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=v.integer("n", n, low=1), user_api="blas")
