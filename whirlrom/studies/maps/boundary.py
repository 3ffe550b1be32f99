"""Stability boundary of a map: crossings on the grid lines and the curves that join them.

Every grid edge whose end points have opposite stability (damping ``< 0`` unstable, ``>= 0``
stable) holds a crossing. It is located by bracketing root finding on the damping along that
grid line, so the crossing keeps the line's exact coordinate. The root finder is the
Anderson-Bjorck variant of regula falsi with a minimum step (the bracket collapses to the
tolerance from both sides, as in Brent's method) and a bisection step whenever the bracket has
not halved in three iterations (safe on the jump of an aperiodic divergence). All crossings
advance in lock-step, so that the state-space methods solve the eigenproblems of one step in a
single batched call.

Crossings are joined into polylines by marching squares on the sign of the damping at the grid
nodes. A cell with four crossings (a saddle) is resolved deterministically by the asymptotic
decider: the sign of the bilinear interpolant at its saddle point says whether the unstable or
the stable corners are connected through the cell. Polylines are oriented with the unstable side
on their left (``docs/maps.md#the-boundary-marching-squares``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Segment",
    "SegmentRoot",
    "grid_segments",
    "locate_roots",
    "trace_boundary",
    "unstable_polygons",
    "polygon_area",
]

# iterations of the bracketing root finder; with the bisection safeguard a bracket shrinks at
# least 2x every 4 steps, i.e. below 1e-10 of its width within ~140 steps
_MAX_ITER = 200


@dataclass(frozen=True)
class Segment:
    """A grid edge whose ends have opposite stability.

    Parameters
    ----------
    along : {'x', 'y'}
        Direction of the grid line: ``'x'`` for a row (``y`` fixed), ``'y'`` for a column.
    line : int
        Index of the fixed coordinate: row ``j`` (along x) or column ``i`` (along y).
    index : int
        Lower node of the edge along the line.
    fixed : float
        The line's exact coordinate (``y[j]`` or ``x[i]``).
    a, b : float
        Bracket along the line (``a < b``), in the varying axis' units.
    fa, fb : float
        Damping at ``a`` and ``b`` (opposite stability).
    """

    along: str
    line: int
    index: int
    fixed: float
    a: float
    b: float
    fa: float
    fb: float

    def point(self, t: float) -> tuple[float, float]:
        """``(x, y)`` of the parameter value ``t`` on this line.

        Parameters
        ----------
        t : float
            Coordinate along the line.
        """
        return (float(t), self.fixed) if self.along == "x" else (self.fixed, float(t))

    @property
    def onset(self) -> bool:
        """True when the damping turns negative with the increasing coordinate."""
        return self.fa >= 0.0


@dataclass(frozen=True)
class SegmentRoot:
    """Result of the root finding on one segment.

    Parameters
    ----------
    t : float
        Crossing coordinate along the line (NaN if the root finding failed).
    frequency_hz : float
        Frequency of the critical mode on the unstable side at the crossing, Hz.
    mode : str
        Its name.
    evaluations : int
        Point evaluations used.
    error : str or None
        Why the root finding failed.
    """

    t: float
    frequency_hz: float
    mode: str
    evaluations: int
    error: str | None = None


def _unstable(d):
    return np.asarray(d) < 0.0


def grid_segments(x: np.ndarray, y: np.ndarray, damping: np.ndarray) -> list[Segment]:
    """Every grid edge with finite ends of opposite stability, rows first (deterministic order).

    Parameters
    ----------
    x : ndarray, shape (nx,)
        Grid of the first axis.
    y : ndarray, shape (ny,)
        Grid of the second axis.
    damping : ndarray, shape (ny, nx)
        Damping at the nodes (NaN where a point failed).
    """
    out = []
    d = np.asarray(damping, float)
    fin = np.isfinite(d)
    u = _unstable(np.where(fin, d, 0.0))
    for j in range(d.shape[0]):
        for i in np.flatnonzero(fin[j, :-1] & fin[j, 1:] & (u[j, :-1] != u[j, 1:])):
            out.append(Segment("x", j, int(i), float(y[j]), float(x[i]), float(x[i + 1]),
                               float(d[j, i]), float(d[j, i + 1])))
    for i in range(d.shape[1]):
        for j in np.flatnonzero(fin[:-1, i] & fin[1:, i] & (u[:-1, i] != u[1:, i])):
            out.append(Segment("y", i, int(j), float(x[i]), float(y[j]), float(y[j + 1]),
                               float(d[j, i]), float(d[j + 1, i])))
    return out


def locate_roots(
    evaluate: Callable,
    segments: list[Segment],
    xtol: np.ndarray,
    brackets: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> list[SegmentRoot]:
    """Crossings of the damping's zero on every segment, all segments in lock-step.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(xy[P, 2]) -> PointValues`` (damping, frequency, mode, error per point).
    segments : list of Segment
        Edges to search.
    xtol : ndarray, shape (len(segments),)
        Absolute tolerance of each crossing coordinate (the final bracket is at most
        ``2 xtol`` wide).
    brackets : tuple of 4 ndarrays, optional
        ``(a, b, fa, fb)`` replacing the segments' own brackets (e.g. a narrow bracket
        around an estimate; ``fa`` and ``fb`` must have opposite stability).

    Returns
    -------
    list of SegmentRoot
        The end of the final bracket with the smaller ``|damping|`` (the unstable end's mode
        and frequency).
    """
    n = len(segments)
    if n == 0:
        return []
    if brackets is None:
        a = np.array([s.a for s in segments])
        b = np.array([s.b for s in segments])
        fa = np.array([s.fa for s in segments])
        fb = np.array([s.fb for s in segments])
    else:
        a, b, fa, fb = (np.array(v, float) for v in brackets)
    xtol = np.broadcast_to(np.asarray(xtol, float), (n,)).copy()
    ua = _unstable(fa)
    # s: stable end (damping >= 0), u: unstable end
    s_t, u_t = np.where(ua, b, a), np.where(ua, a, b)
    s_f, u_f = np.where(ua, fb, fa), np.where(ua, fa, fb)  # true values
    s_w, u_w = s_f.copy(), u_f.copy()  # Anderson-Bjorck weighted values
    u_freq = np.full(n, np.nan)
    u_mode = [""] * n
    last = np.zeros(n, int)  # +1: the stable end moved last step, -1: the unstable end
    widths = [np.abs(u_t - s_t)]
    evals = np.zeros(n, int)
    error: list = [None] * n
    done = (np.abs(u_t - s_t) <= 2 * xtol) | (s_f == 0.0)
    need_u = np.ones(n, bool)  # the unstable end's mode is not known yet
    for _ in range(_MAX_ITER):
        act = np.flatnonzero(~done)
        if act.size == 0:
            break
        lo = np.minimum(s_t[act], u_t[act])
        hi = np.maximum(s_t[act], u_t[act])
        frac = s_w[act] / (s_w[act] - u_w[act])
        t = s_t[act] + frac * (u_t[act] - s_t[act])
        t = np.clip(t, lo + xtol[act], hi - xtol[act])
        if len(widths) > 3:  # the bracket has not halved in three steps: bisect
            stalled = np.abs(u_t[act] - s_t[act]) > 0.5 * widths[-4][act]
            t = np.where(stalled, 0.5 * (lo + hi), t)
        res = evaluate(np.array([segments[k].point(tk) for k, tk in zip(act, t, strict=True)]))
        evals[act] += 1
        for j, k in enumerate(act):
            f = res.damping[j]
            if not np.isfinite(f):
                error[k] = f"point evaluation failed at {t[j]:.10g}: {res.error[j]}"
                done[k] = True
                continue
            if f < 0.0:
                if last[k] == -1:  # the stable end stays for a second step: weight it down
                    m = 1.0 - f / u_f[k] if u_f[k] != 0 else 0.5
                    s_w[k] *= m if m > 0 else 0.5
                u_t[k], u_f[k], u_w[k] = t[j], f, f
                u_freq[k], u_mode[k] = res.frequency_hz[j], res.mode[j]
                need_u[k] = False
                last[k] = -1
            else:
                if last[k] == 1:
                    m = 1.0 - f / s_f[k] if s_f[k] != 0 else 0.5
                    u_w[k] *= m if m > 0 else 0.5
                s_t[k], s_f[k], s_w[k] = t[j], f, f
                last[k] = 1
                if f == 0.0:
                    done[k] = True
            if abs(u_t[k] - s_t[k]) <= 2 * xtol[k]:
                done[k] = True
        w = widths[-1].copy()
        w[act] = np.abs(u_t[act] - s_t[act])
        widths.append(w)
    # the mode of unstable ends that were never evaluated (the bracket's own end)
    miss = np.flatnonzero(need_u & np.array([e is None for e in error]))
    if miss.size:
        res = evaluate(np.array([segments[k].point(u_t[k]) for k in miss]))
        for j, k in enumerate(miss):
            u_freq[k], u_mode[k] = res.frequency_hz[j], res.mode[j]
            evals[k] += 1
    out = []
    for k in range(n):
        if error[k] is not None:
            out.append(SegmentRoot(math.nan, math.nan, "", int(evals[k]), error[k]))
            continue
        if not done[k]:
            out.append(SegmentRoot(math.nan, math.nan, "", int(evals[k]),
                                   f"no convergence in {_MAX_ITER} iterations"))
            continue
        t = s_t[k] if abs(s_f[k]) <= abs(u_f[k]) else u_t[k]
        out.append(SegmentRoot(float(t), float(u_freq[k]), u_mode[k], int(evals[k])))
    return out


# ------------------------------------------------------------------------------------------
# marching squares
# ------------------------------------------------------------------------------------------
def _cells(x, y, damping, hx, vy):
    """Per cell: corner coordinates and stability (ccw from (i, j)), edge crossing points
    (bottom, right, top, left; None if the edge has none) and the saddle decision."""
    d = np.asarray(damping, float)
    ny, nx = d.shape
    fin = np.isfinite(d)
    u = _unstable(np.where(fin, d, 0.0))
    for j in range(ny - 1):
        for i in range(nx - 1):
            cj = ((i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1))
            if not all(fin[jj, ii] for ii, jj in cj):
                continue
            us = [bool(u[jj, ii]) for ii, jj in cj]
            if all(us) or not any(us):
                yield cj, us, [None] * 4, None
                continue
            ds = [d[jj, ii] for ii, jj in cj]
            edges = []
            for k, (key, jj, ii) in enumerate((("h", j, i), ("v", j, i + 1), ("h", j + 1, i), ("v", j, i))):
                if us[k] == us[(k + 1) % 4]:
                    edges.append(None)
                    continue
                t = hx[jj, ii] if key == "h" else vy[jj, ii]
                p0, p1 = cj[k], cj[(k + 1) % 4]
                if not np.isfinite(t):  # a failed root: linear interpolation, for drawing only
                    f0, f1 = ds[k], ds[(k + 1) % 4]
                    lam = f0 / (f0 - f1)
                    a0 = (x[p0[0]], y[p0[1]])
                    a1 = (x[p1[0]], y[p1[1]])
                    pt = (a0[0] + lam * (a1[0] - a0[0]), a0[1] + lam * (a1[1] - a0[1]))
                    edges.append((pt, (key, jj, ii), False))
                else:
                    pt = (float(t), float(y[jj])) if key == "h" else (float(x[ii]), float(t))
                    edges.append((pt, (key, jj, ii), True))
            centre_unstable = None
            if all(e is not None for e in edges):
                den = ds[0] - ds[1] + ds[2] - ds[3]
                centre = (ds[0] * ds[2] - ds[1] * ds[3]) / den if den != 0 else float(np.mean(ds))
                centre_unstable = bool(centre < 0.0)
            yield cj, us, edges, centre_unstable


def _cell_segments(us, edges, centre_unstable):
    """Pairs of edge numbers joined inside a cell, each with the corner it cuts off (or None
    for a segment between opposite edges)."""
    have = [k for k in range(4) if edges[k] is not None]
    if len(have) == 2:
        a, b = have
        corner = b if b == a + 1 else (0 if (a, b) == (0, 3) else None)
        return [(a, b, corner)]
    if len(have) == 4:
        # cut off the corners that are not connected through the centre
        isolated = [k for k in range(4) if us[k] != centre_unstable]
        return [((k - 1) % 4, k, k) for k in isolated]
    return []


def trace_boundary(x, y, damping, hx, vy) -> list[np.ndarray]:
    """Join the grid-line crossings into polylines (marching squares).

    Parameters
    ----------
    x : ndarray, shape (nx,)
        First-axis grid.
    y : ndarray, shape (ny,)
        Second-axis grid.
    damping : ndarray, shape (ny, nx)
        Damping at the nodes; NaN nodes and their cells are left out.
    hx : ndarray, shape (ny, nx - 1)
        x of the crossing on each row edge (NaN: none, or its root finding failed).
    vy : ndarray, shape (ny - 1, nx)
        y of the crossing on each column edge.

    Returns
    -------
    list of ndarray, shape (n, 2)
        Polylines through the crossings, unstable side on the left; a closed curve repeats
        its first point at the end. On a one-row (or one-column) grid every crossing is a
        polyline of one point. Segments touching a crossing whose root finding failed are
        left out (the curve is broken there).
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    d = np.asarray(damping, float)
    ny, nx = d.shape
    if ny == 1 or nx == 1:
        pts = [(float(t), float(y[0])) for t in np.ravel(hx) if np.isfinite(t)] if ny == 1 and nx > 1 else \
              [(float(x[0]), float(t)) for t in np.ravel(vy) if np.isfinite(t)]
        return [np.array([p]) for p in pts]
    point: dict = {}
    links: dict = {}
    for cj, us, edges, centre in _cells(x, y, d, hx, vy):
        for ea, eb, corner in _cell_segments(us, edges, centre):
            (pa, ka, oka), (pb, kb, okb) = edges[ea], edges[eb]
            if not (oka and okb):
                continue
            # orientation: the unstable side on the left of ka -> kb
            ref = cj[corner if corner is not None else 0]
            c = (x[ref[0]], y[ref[1]])
            cross = (pb[0] - pa[0]) * (c[1] - pa[1]) - (pb[1] - pa[1]) * (c[0] - pa[0])
            ref_unstable = us[corner if corner is not None else 0]
            if (cross > 0) != ref_unstable:
                ka, kb, pa, pb = kb, ka, pb, pa
            point[ka], point[kb] = pa, pb
            links.setdefault(ka, []).append((kb, +1))
            links.setdefault(kb, []).append((ka, -1))
    used: set = set()
    lines = []

    def walk(start):
        chain, cur, prev = [start], start, None
        while True:
            nxt = [k for k, _ in links[cur] if k != prev and frozenset((cur, k)) not in used]
            if not nxt:
                return chain
            k = nxt[0]
            used.add(frozenset((cur, k)))
            chain.append(k)
            if k == start:
                return chain
            prev, cur = cur, k

    ends = sorted(k for k, lk in links.items() if len(lk) == 1)
    for start in ends:
        if any(frozenset((start, k)) in used for k, _ in links[start]):
            continue
        lines.append(walk(start))
    for start in sorted(links):
        if any(frozenset((start, k)) not in used for k, _ in links[start]):
            lines.append(walk(start))
    out = []
    for chain in lines:
        # orient the whole chain as most of its cell segments say (they agree on a level set)
        votes = sum(dirn for a, b in zip(chain[:-1], chain[1:], strict=True)
                    for k, dirn in links[a] if k == b)
        if votes < 0:
            chain = chain[::-1]
        out.append(np.array([point[k] for k in chain], float))
    return out


def unstable_polygons(x, y, damping, hx, vy, *, cells: bool = False) -> list:
    """The unstable part of every grid cell as polygons through the crossings.

    Parameters
    ----------
    x : ndarray, shape (nx,)
        First-axis grid.
    y : ndarray, shape (ny,)
        Second-axis grid.
    damping : ndarray, shape (ny, nx)
        Damping at the nodes (cells with a NaN corner are left out).
    hx : ndarray, shape (ny, nx - 1)
        x of the crossing on each row edge (NaN where none; a failed root falls back to linear
        interpolation of the damping).
    vy : ndarray, shape (ny - 1, nx)
        y of the crossing on each column edge.
    cells : bool
        Return ``(i, j, polygon)`` triples, ``(i, j)`` the cell's lower-left node.

    Returns
    -------
    list of ndarray, shape (k, 2)
        Counter-clockwise polygons; their union is the unstable region between the crossings
        (straight between crossings, as the boundary polylines are).
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    out = []
    for cj, us, edges, centre in _cells(x, y, damping, hx, vy):
        corners = [(x[ii], y[jj]) for ii, jj in cj]
        polys = []
        if all(us):
            polys.append(np.array(corners))
        elif not any(us):
            continue
        elif centre is False:  # saddle with the unstable corners apart: one triangle each
            for k in range(4):
                if us[k]:
                    polys.append(np.array([edges[(k - 1) % 4][0], corners[k], edges[k][0]]))
        else:
            ring = []
            for k in range(4):
                if us[k]:
                    ring.append(corners[k])
                if edges[k] is not None:
                    ring.append(edges[k][0])
            polys.append(np.array(ring))
        out.extend((cj[0][0], cj[0][1], p) if cells else p for p in polys)
    return out


def polygon_area(poly: np.ndarray) -> float:
    """Area of a simple polygon ``poly[k, 2]`` (shoelace formula; positive if counter-clockwise).

    Parameters
    ----------
    poly : ndarray, shape (k, 2)
        Vertices in order.
    """
    p = np.asarray(poly, float)
    if len(p) < 3:
        return 0.0
    xs, ys = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(xs, np.roll(ys, -1)) - np.dot(ys, np.roll(xs, -1)))
