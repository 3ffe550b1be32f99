"""Executors for whirlrom's embarrassingly parallel loops (sweep points, identifications over
rotor speeds, map points and crossings, Floquet points).

Every such loop takes ``executor=``:

``None`` or ``"serial"`` (default)
    In this process, one task after the other.
``"processes"``
    A local pool of worker processes (:class:`concurrent.futures.ProcessPoolExecutor`, one
    worker per core, ``spawn`` start method), created for the call and shut down after it.
any :class:`concurrent.futures.Executor`
    Used as given and left running, e.g. a pool of your own, or a Dask cluster:
    ``dask.distributed.Client(address).get_executor()`` (the ``[dask]`` extra).

Tasks are plain, picklable parameter objects (frozen dataclasses holding a case, a method
name, a rotor speed, ...) and the function that runs them is a module-level function, so a
task means the same thing in every process. Workers compute from scratch with their own
per-process caches (models, compiled code), with whirlrom's BLAS limit (one thread by default,
:mod:`whirlrom._threads`) and the same library code as the caller: results are bitwise
identical whether a loop runs serially, in a local pool or on Dask (the tests compare them).

A task that raises is reported as a :class:`TaskFailure` naming the task's parameters and the
error; the other tasks are kept. ``KeyboardInterrupt`` is never caught: an interrupted loop
cancels the tasks not yet started. One progress bar (tqdm) follows the completed tasks.
"""

from __future__ import annotations

import contextlib
import logging
import os
import traceback
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass

__all__ = ["EXECUTOR_NAMES", "TaskFailure", "run_tasks", "resolve_executor", "is_serial"]

log = logging.getLogger(__name__)

EXECUTOR_NAMES = ("serial", "processes")
"""Names accepted by ``executor=`` besides ``None`` and Executor objects."""


@dataclass(frozen=True)
class TaskFailure:
    """A task that raised, in place of its result.

    Parameters
    ----------
    task : object
        The task (its parameters).
    error : str
        ``"<ExceptionType>: <message>"``.
    traceback : str
        The formatted traceback (from the worker).
    """

    task: object
    error: str
    traceback: str = ""

    def __repr__(self) -> str:
        return f"TaskFailure(task={self.task!r}, error={self.error!r})"


def is_serial(executor) -> bool:
    """Whether ``executor`` means "in this process, one after the other".

    Parameters
    ----------
    executor : None, str or concurrent.futures.Executor
        An ``executor=`` argument.
    """
    return executor is None or (isinstance(executor, str) and executor == "serial")


def resolve_executor(executor, max_workers: int | None = None):
    """Check an ``executor=`` argument; returns ``(executor or None, owned)``.

    Parameters
    ----------
    executor : None, str or concurrent.futures.Executor
        ``None``/``"serial"``, ``"processes"``, or an Executor (module notes).
    max_workers : int, optional
        Workers of a ``"processes"`` pool (default: the number of cores).

    Returns
    -------
    (Executor or None, bool)
        None for serial execution; ``owned`` is True when the pool was created here (the
        caller shuts it down).

    Raises
    ------
    ValueError
        An unknown name (the valid ones are listed).
    TypeError
        Neither a name nor an object with ``submit``.
    """
    if is_serial(executor):
        return None, False
    if isinstance(executor, str):
        if executor == "processes":
            import multiprocessing

            from .cache import compiled_code_directory

            n = max_workers or os.cpu_count() or 1
            pool = ProcessPoolExecutor(
                max_workers=n,
                mp_context=multiprocessing.get_context("spawn"),
                initializer=_init_worker,
                initargs=(str(compiled_code_directory()),),
            )
            return pool, True
        raise ValueError(
            f"executor must be None, one of {EXECUTOR_NAMES} or a concurrent.futures.Executor "
            f"(e.g. dask.distributed.Client(...).get_executor()), got {executor!r}"
        )
    if isinstance(executor, Executor) or callable(getattr(executor, "submit", None)):
        return executor, False
    raise TypeError(
        f"executor must be None, one of {EXECUTOR_NAMES} or a concurrent.futures.Executor, got "
        f"{type(executor).__name__}"
    )


_worker = {"busy": False, "interrupted": False}


def _worker_sigint(signum, frame) -> None:
    """SIGINT in a worker of a local pool: an interrupt of the running task (it unwinds, its
    files are cleaned up, the pool hands it to the caller), or, between tasks, a quiet exit
    (nothing to clean up; the pool's idle wait would otherwise print a traceback). Tasks the
    pool had already queued for this worker are then refused (:func:`_guarded`)."""
    _worker["interrupted"] = True
    if _worker["busy"]:
        raise KeyboardInterrupt
    os._exit(130)


def _init_worker(compile_dir: str) -> None:
    """Worker start-up of a local pool: find and build compiled model code in the parent's
    directory; interrupts as :func:`_worker_sigint`."""
    import signal

    from .cache import ENV_COMPILED_DIRS, cache_directory, share_compiled_code_directory

    dirs = [d for d in os.environ.get(ENV_COMPILED_DIRS, "").split(os.pathsep) if d]
    if compile_dir not in dirs:
        os.environ[ENV_COMPILED_DIRS] = os.pathsep.join([*dirs, compile_dir])
    if cache_directory() is None and os.path.isdir(compile_dir):
        share_compiled_code_directory(compile_dir)  # one build per model for all the workers
    signal.signal(signal.SIGINT, _worker_sigint)
    if hasattr(signal, "pthread_sigmask"):  # started with SIGINT blocked (_workers_start_deaf)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def _call(function: Callable, task):
    """Run one task under whirlrom's BLAS limit (in whatever process runs it)."""
    from ._threads import blas_confined

    with blas_confined:
        return function(task)


def _failure(task, exc: BaseException, tb: str = "") -> TaskFailure:
    return TaskFailure(task=task, error=f"{type(exc).__name__}: {exc}", traceback=tb)


def _guarded(function: Callable, task):
    """``function(task)`` or its :class:`TaskFailure` (an exception of the task itself, not
    of the transport, becomes a value, so one bad task never loses the others)."""
    from . import _interrupts

    if _worker["interrupted"]:  # a worker that was interrupted starts nothing new
        raise KeyboardInterrupt
    _worker["busy"] = True
    try:
        with _interrupts.recording():
            try:
                result = _call(function, task)
            except Exception as exc:  # noqa: BLE001 - reported with the task's parameters
                _interrupts.raise_if_interrupted()  # a SIGINT that compiled code turned into an error
                return _failure(task, exc, traceback.format_exc())
            _interrupts.raise_if_interrupted()  # a SIGINT that compiled code swallowed
    finally:
        _worker["busy"] = False
    return result


@contextlib.contextmanager
def _workers_start_deaf(owned: bool):
    """While a pool of our own starts its workers (on submit), SIGINT is blocked in this thread,
    so that they start with it blocked (the signal mask is inherited) until their initializer
    installs :func:`_worker_sigint`: a Ctrl-C while they import would otherwise print their
    tracebacks. A SIGINT that arrives meanwhile stays pending and is delivered when the block
    ends (here and in the workers): nothing is lost."""
    import signal
    import threading

    if (not owned or not hasattr(signal, "pthread_sigmask")
            or threading.current_thread() is not threading.main_thread()):
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def _interrupt_workers(pool) -> None:
    """Pass an interrupt on to the workers of a pool created here. Ctrl-C in a terminal reaches
    them anyway (one process group), but a SIGINT sent to this process alone would leave them
    running and the pool's shutdown waiting for their tasks."""
    import signal

    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        with contextlib.suppress(OSError, ValueError, AttributeError):
            if proc.is_alive():
                os.kill(proc.pid, signal.SIGINT)


def run_tasks(
    function: Callable,
    tasks: Iterable,
    executor=None,
    *,
    progress: bool = False,
    desc: str = "",
    max_workers: int | None = None,
) -> list:
    """Run ``function(task)`` for every task; results in task order.

    Parameters
    ----------
    function : callable
        A module-level function of one task (picklable by reference).
    tasks : iterable
        Picklable task objects.
    executor : None, str or concurrent.futures.Executor
        Where to run (module notes); default serial.
    progress : bool
        One tqdm progress bar over the tasks.
    desc : str
        Label of the progress bar.
    max_workers : int, optional
        Workers of a ``"processes"`` pool.

    Returns
    -------
    list
        ``function(task)`` per task, or a :class:`TaskFailure` where it raised (or where its
        worker died: the error then says so).
    """
    tasks: Sequence = list(tasks)
    pool, owned = resolve_executor(executor, max_workers)
    bar = None
    if progress and tasks:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(tasks), desc=desc or "tasks", unit="task", leave=False)
    results: list = [None] * len(tasks)
    try:
        if pool is None:
            for k, task in enumerate(tasks):
                results[k] = _guarded(function, task)
                if bar is not None:
                    bar.update()
        else:
            futures: dict[Future, int] = {}
            try:
                with _workers_start_deaf(owned):
                    for k, task in enumerate(tasks):
                        futures[pool.submit(_guarded, function, task)] = k
                for fut in as_completed(futures):
                    k = futures[fut]
                    try:
                        results[k] = fut.result()
                    except Exception as exc:  # noqa: BLE001 - transport failure (a worker died, pickling)
                        results[k] = _failure(tasks[k], exc, "".join(traceback.format_exception(exc)))
                    if bar is not None:
                        bar.update()
            except BaseException as exc:
                for fut in futures:
                    fut.cancel()
                if owned and isinstance(exc, KeyboardInterrupt):
                    _interrupt_workers(pool)
                raise
    finally:
        if bar is not None:
            bar.close()
        if owned:
            pool.shutdown(wait=True, cancel_futures=True)
    n_failed = sum(isinstance(r, TaskFailure) for r in results)
    if n_failed:
        log.warning(
            "%d of %d tasks failed; first: %s",
            n_failed,
            len(tasks),
            next(r for r in results if isinstance(r, TaskFailure)),
        )
    return results
