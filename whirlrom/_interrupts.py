"""Keeping Ctrl-C an interrupt when compiled code swallows it.

CasADi checks for SIGINT inside its integrators and function calls; the KeyboardInterrupt the
Python handler raises there is caught by CasADi and comes back as a failed integration
(``CV_RHSFUNC_FAIL``), a SWIG "wrong number or type of arguments" error, a malformed result,
or nothing at all. Code that catches the resulting ``Exception`` to keep going (a failing
sweep point, a failing demo stage) would then carry on as if nothing had been asked.

:func:`recording` installs, for its duration, a SIGINT handler that remembers the signal and
then runs the previous handler (so the KeyboardInterrupt is still raised where Python can);
:func:`raise_if_interrupted` turns a remembered signal into a KeyboardInterrupt. Loops that
catch ``Exception`` call it in their handler and between items. Outside :func:`recording`
(or in threads other than the main one, or when SIGINT is ignored) both do nothing.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

__all__ = ["recording", "raise_if_interrupted", "interrupted"]

_state = {"depth": 0, "pending": False}


@contextlib.contextmanager
def recording() -> Iterator[None]:
    """Remember SIGINT while the block runs (re-entrant; the outermost call installs).

    Yields
    ------
    None
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)
    if _state["depth"] == 0 and not callable(previous):
        yield  # SIGINT ignored or left to the default action: nothing to keep
        return
    installed = _state["depth"] == 0
    if installed:
        _state["pending"] = False

        def handler(signum, frame):
            _state["pending"] = True
            previous(signum, frame)

        signal.signal(signal.SIGINT, handler)
    _state["depth"] += 1
    try:
        yield
    finally:
        _state["depth"] -= 1
        if installed:
            signal.signal(signal.SIGINT, previous)
            _state["pending"] = False


def interrupted() -> bool:
    """Whether SIGINT arrived inside the current :func:`recording` block."""
    return bool(_state["pending"])


def raise_if_interrupted() -> None:
    """Raise KeyboardInterrupt if SIGINT arrived inside the current :func:`recording` block
    (whatever became of the exception it raised).

    Raises
    ------
    KeyboardInterrupt
    """
    if _state["pending"]:
        raise KeyboardInterrupt
