"""Output paths of the command line: checked before any work, written atomically.

A command checks every file it will write before it computes anything (the directory exists
and is writable, the path is not a directory, the extension is right), so that a long run
cannot fail at its end on a typo. Data files are written by :mod:`whirlrom.io` (atomically:
a temporary file, then a rename); figures are written the same way here.
"""

from __future__ import annotations

import contextlib
import os
import sys
from pathlib import Path

from ..io import check_writable

__all__ = ["UsageError", "OutputSet", "check_output", "check_output_dir", "figure_formats", "save_figure",
           "progress_wanted", "note"]


class UsageError(ValueError):
    """A command-line argument, input file or output path is not valid (exit status 2); the
    message names the argument and says what would be valid."""


def figure_formats() -> tuple[str, ...]:
    """File extensions (without the dot) matplotlib can write."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    return tuple(sorted(FigureCanvasAgg(Figure()).get_supported_filetypes()))


def check_output(path, option: str, suffixes: tuple[str, ...] | None = None) -> Path:
    """Check that ``path`` can be written: its directory exists and is writable, it is not a
    directory, and it ends in one of ``suffixes``.

    Parameters
    ----------
    path : str or os.PathLike
        The output file.
    option : str
        The argument that named it (e.g. ``'-o/--output'``), for the message.
    suffixes : tuple of str, optional
        Valid extensions with the dot (e.g. ``('.h5',)``); ``None`` for a figure (any format
        matplotlib writes).

    Returns
    -------
    Path

    Raises
    ------
    UsageError
        Naming the argument, the path and what is wrong.
    """
    p = Path(path)
    if str(path) == "" or p.name in ("", ".", ".."):
        raise UsageError(f"{option}: {str(path)!r} is not a file name")
    if p.is_dir():
        raise UsageError(f"{option}: {str(p)!r} is a directory; give a file name inside it")
    suffix = p.suffix.lower()
    if suffixes is None:
        formats = figure_formats()
        if suffix[1:] not in formats:
            raise UsageError(f"{option}: {str(p)!r} has no figure extension matplotlib writes "
                             f"(got {p.suffix or 'none'!r}; valid: {', '.join('.' + f for f in formats)})")
    elif suffix not in suffixes:
        raise UsageError(f"{option}: {str(p)!r} must end in {' or '.join(suffixes)} (got "
                         f"{p.suffix or 'no extension'!r})")
    parent = p.parent if str(p.parent) else Path(".")
    if parent.exists() and not parent.is_dir():
        raise UsageError(f"{option}: {str(parent)!r} is not a directory")
    try:
        # the file checks of every whirlrom writer (directory, permissions, name length)
        check_writable(p)
    except OSError as exc:
        raise UsageError(f"{option}: {exc.strerror}") from None
    return p


def check_output_dir(path, option: str) -> Path:
    """Check that ``path`` is a writable directory or can be created as one.

    Parameters
    ----------
    path : str or os.PathLike
        The output folder.
    option : str
        The argument that named it.

    Returns
    -------
    Path

    Raises
    ------
    UsageError
        Naming the argument and the path.
    """
    p = Path(path)
    if p.exists():
        if not p.is_dir():
            raise UsageError(f"{option}: {str(p)!r} exists and is not a directory")
        if not os.access(p, os.W_OK | os.X_OK):
            raise UsageError(f"{option}: the directory {str(p)!r} is not writable")
        return p
    parent = p.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(f"{option}: cannot create {str(p)!r} ({str(parent)!r} is not a writable directory)")
    return p


def save_figure(fig, path, **savefig_kw) -> None:
    """Write a matplotlib figure atomically: to a temporary file in the destination's
    directory, then renamed over ``path``; nothing is left behind if writing fails or is
    interrupted.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or os.PathLike
        Destination; the format follows its extension.
    **savefig_kw
        Passed to ``Figure.savefig`` (e.g. ``dpi=150``).
    """
    p = Path(path)
    tmp = p.with_name(f".whirlrom-fig-{os.getpid()}.tmp{p.suffix}")  # short: any valid name stays valid
    try:
        fig.savefig(tmp, format=p.suffix[1:].lower() or None, **savefig_kw)
        os.replace(tmp, p)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


class OutputSet:
    """The files of one command, published together: each is written to a hidden temporary
    file beside its destination, and only when the block completes are they all renamed into
    place; if it fails or is interrupted, the temporary files are removed and no destination
    is touched.

    Examples
    --------
    >>> with OutputSet() as outputs:  # doctest: +SKIP
    ...     sweep.save(outputs.path("out.h5"))
    ...     save_figure(fig, outputs.path("out.png"))
    """

    def __init__(self):
        self._pending: list[tuple[Path, Path]] = []

    def path(self, destination) -> Path:
        """The temporary path to write ``destination`` to (same directory and extension).

        Parameters
        ----------
        destination : str or os.PathLike
            Final path of the file.
        """
        dest = Path(destination)
        # short and independent of the destination's name, so that any valid name stays valid
        tmp = dest.with_name(f".whirlrom-{os.getpid()}-{len(self._pending)}.tmp{dest.suffix}")
        self._pending.append((tmp, dest))
        return tmp

    def __enter__(self) -> OutputSet:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            for tmp, dest in self._pending:
                os.replace(tmp, dest)
            return
        for tmp, _ in self._pending:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def progress_wanted(quiet: bool) -> bool:
    """Whether to draw progress bars: not with ``--quiet`` and only on a terminal.

    Parameters
    ----------
    quiet : bool
        The ``--quiet`` flag.
    """
    return not quiet and sys.stderr.isatty()


def note(command: str, message: str, *, quiet: bool = False) -> None:
    """A one-line message on stderr (``whirlrom <command>: <message>``), unless ``quiet``.

    Parameters
    ----------
    command : str
        The subcommand.
    message : str
        The text.
    quiet : bool
        Suppress the message.
    """
    if not quiet:
        print(f"whirlrom {command}: {message}", file=sys.stderr, flush=True)
