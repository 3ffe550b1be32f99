"""The work of a stability map as plain, picklable tasks.

A map is computed in two kinds of tasks, each a frozen value that carries everything a worker
needs (the :class:`~whirlrom.studies.maps.points.MapSpec` with the case, and the points or grid
edges):

* :class:`GridTask` solves a block of grid points (one operating point per block for the
  state-space methods, so that the block is one batched eigenvalue call);
* :class:`CrossingTask` locates the boundary crossings on one grid line by root finding.

:func:`run_task` executes a task with a :class:`~whirlrom.studies.maps.points.MapEvaluator`
(per process: it caches hub models and spectra). :func:`run_crossing_tasks` runs several
crossing tasks in lock-step, so that their root-finding steps share batched eigenvalue calls;
an executor may instead run them one by one, with the same results.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..._threads import blas_confined
from .boundary import Segment, SegmentRoot, locate_roots
from .points import MapEvaluator, MapSpec, PointValues

__all__ = ["GridTask", "CrossingTask", "run_task", "run_crossing_tasks", "evaluator_for"]

_EVALUATORS: dict = {}


def evaluator_for(spec: MapSpec, context=None) -> MapEvaluator:
    """The process's evaluator of ``spec`` (created once per process and spec; with a given
    ``context`` a new evaluator that uses it).

    Parameters
    ----------
    spec : MapSpec
        What to evaluate.
    context : SweepContext, optional
        Shared models and caches of the case (in the calling process).
    """
    if context is not None:
        return MapEvaluator(spec, context)
    try:
        ev = _EVALUATORS.get(spec)
    except TypeError:  # an unhashable option value: no reuse across tasks
        return MapEvaluator(spec)
    if ev is None:
        if len(_EVALUATORS) > 8:
            _EVALUATORS.clear()
        ev = _EVALUATORS[spec] = MapEvaluator(spec)
    return ev


@dataclass(frozen=True)
class GridTask:
    """Solve a block of grid points of a map.

    Parameters
    ----------
    spec : MapSpec
        The map.
    xy : tuple of (float, float)
        Axis values of the points.
    index : tuple of (int, int)
        Their ``(i, j)`` grid indices (column, row).
    """

    spec: MapSpec
    xy: tuple
    index: tuple

    def run(self, evaluator: MapEvaluator) -> PointValues:
        """Critical modes of the task's points.

        Parameters
        ----------
        evaluator : MapEvaluator
            Evaluator of ``spec`` in this process.
        """
        return evaluator.evaluate(np.array(self.xy, float).reshape(-1, 2))


@dataclass(frozen=True)
class CrossingTask:
    """Locate the boundary crossings on the grid edges ``segments`` (one grid line).

    Parameters
    ----------
    spec : MapSpec
        The map (its method does the root finding).
    segments : tuple of Segment
        Edges whose ends have opposite stability (from the grid, or from the bracketing
        method's grid for ``floquet``).
    xtol : tuple of float
        Absolute tolerance of each crossing coordinate.
    guess : tuple of float, optional
        Estimates of the crossings (the bracketing method's); the search starts in a bracket
        of half-width ``widen * |guess|`` around each and widens tenfold until the method
        itself brackets a crossing (the edge's ends at the latest).
    widen : float
        Relative half-width of the first bracket around ``guess``.
    """

    spec: MapSpec
    segments: tuple
    xtol: tuple
    guess: tuple | None = None
    widen: float = 1e-5

    def run(self, evaluator: MapEvaluator) -> list[SegmentRoot]:
        """Crossings of this task's segments.

        Parameters
        ----------
        evaluator : MapEvaluator
            Evaluator of ``spec`` in this process.
        """
        return run_crossing_tasks([self], evaluator)[0]


@blas_confined
def run_task(task, evaluator: MapEvaluator | None = None):
    """Run a :class:`GridTask` or :class:`CrossingTask` (e.g. in a worker process), with
    whirlrom's BLAS thread limit (:func:`whirlrom.limit_blas_threads`).

    Parameters
    ----------
    task : GridTask or CrossingTask
        The task.
    evaluator : MapEvaluator, optional
        Default: the process's evaluator of ``task.spec`` (:func:`evaluator_for`).
    """
    ev = evaluator if evaluator is not None else evaluator_for(task.spec)
    return task.run(ev)


def _narrow_brackets(evaluate, segs: list[Segment], guess: np.ndarray, xtol: np.ndarray, widen: float):
    """Brackets ``(a, b, fa, fb)`` of the method's own sign change near ``guess`` (tenfold
    widening up to the whole edge), and the error of the segments where there is none."""
    n = len(segs)
    a_edge = np.array([s.a for s in segs])
    b_edge = np.array([s.b for s in segs])
    half = np.maximum(widen * np.abs(guess), 4.0 * xtol)
    a, b = np.full(n, np.nan), np.full(n, np.nan)
    fa, fb = np.full(n, np.nan), np.full(n, np.nan)
    errors: list = [None] * n
    todo = np.arange(n)
    while todo.size:
        na = np.maximum(a_edge[todo], guess[todo] - half[todo])
        nb = np.minimum(b_edge[todo], guess[todo] + half[todo])
        pts = [segs[k].point(t) for k, t in zip(todo, na, strict=True)] + \
              [segs[k].point(t) for k, t in zip(todo, nb, strict=True)]
        res = evaluate(np.array(pts))
        m = todo.size
        nxt = []
        for j, k in enumerate(todo):
            f0, f1 = res.damping[j], res.damping[m + j]
            if not (np.isfinite(f0) and np.isfinite(f1)):
                errors[k] = f"point evaluation failed: {res.error[j] or res.error[m + j]}"
            elif (f0 < 0) != (f1 < 0):
                a[k], b[k], fa[k], fb[k] = na[j], nb[j], f0, f1
            elif na[j] <= a_edge[k] and nb[j] >= b_edge[k]:
                errors[k] = (f"the method finds no crossing between {a_edge[k]:.10g} and {b_edge[k]:.10g} "
                             "where the bracketing method has one")
            else:
                half[k] *= 10.0
                nxt.append(k)
        todo = np.asarray(nxt, int)
    return (a, b, fa, fb), errors


def run_crossing_tasks(tasks, evaluator: MapEvaluator) -> list[list[SegmentRoot]]:
    """Run crossing tasks of one map together: their root-finding steps advance in lock-step
    and share one evaluation call per step.

    Parameters
    ----------
    tasks : sequence of CrossingTask
        Tasks of the same ``spec``.
    evaluator : MapEvaluator
        Evaluator of that spec.

    Returns
    -------
    list of list of SegmentRoot
        Per task, per segment.
    """
    segs = [s for t in tasks for s in t.segments]
    xtol = np.array([x for t in tasks for x in t.xtol], float)
    out: list[SegmentRoot | None] = [None] * len(segs)
    if segs:
        with_guess = [t.guess is not None for t in tasks]
        if any(with_guess) and not all(with_guess):
            raise ValueError("run_crossing_tasks: either every task has a guess or none has")
        brackets = None
        idx = np.arange(len(segs))
        if all(with_guess):
            guess = np.array([g for t in tasks for g in t.guess], float)
            widen = max(t.widen for t in tasks)
            brackets, errors = _narrow_brackets(evaluator.evaluate, segs, guess, xtol, widen)
            for k, e in enumerate(errors):
                if e is not None:
                    out[k] = SegmentRoot(math.nan, math.nan, "", 0, e)
            idx = np.array([k for k, e in enumerate(errors) if e is None], int)
            brackets = tuple(arr[idx] for arr in brackets)
        roots = locate_roots(evaluator.evaluate, [segs[k] for k in idx], xtol[idx], brackets)
        for k, r in zip(idx, roots, strict=True):
            out[k] = r
    res, pos = [], 0
    for t in tasks:
        res.append(out[pos : pos + len(t.segments)])
        pos += len(t.segments)
    return res
