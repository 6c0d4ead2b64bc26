"""Compiled (numba) kernels of the per-agent uniform grid (:mod:`otbench.engine.spatial`): nearest points of
positive weight found cell by cell, so a step's cost does not grow with N.

Conventions of :mod:`otbench.engine._kernels`."""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit as _jit
from ..steplp_kernels import insert_lex, sorted_by_distance

__all__ = ["grid_nearest", "grid_nearest_many"]


# ---------------------------------------------------------------------------
# A uniform grid over the samples, one per agent, holding the points of
# positive weight of that agent's view (issue: per-step cost that does not grow
# with N).
#
# The cells are shared (``cell_start``: CSR offsets of a cell-sorted copy of the
# point indices); each agent owns ``slots`` (its copy of that array) and ``live``
# (how many points of each cell are still listed). A cell's listed points are
# ``slots[cell_start[c] : cell_start[c] + live[c]]``, in no particular order.
# Deletion is lazy: a scan that meets a point of zero weight swaps it behind the
# listed ones and shortens the cell, so each point is deleted once per agent,
# whichever update (a hand-out or a merge of views) emptied it. Queries order
# points by (distance, index) explicitly, so the order inside a cell never
# shows in an answer.


@_jit
def _compact_cell(weights, slots, live, cell_start, c):
    """Delist the points of zero weight of cell ``c`` (swapped behind the listed ones); return its listed count."""
    s0 = cell_start[c]
    n = live[c]
    p = 0
    while p < n:
        j = slots[s0 + p]
        if weights[j] <= 0:
            n -= 1
            slots[s0 + p] = slots[s0 + n]
            slots[s0 + n] = j
        else:
            p += 1
    live[c] = n
    return n


@_jit
def _query_cell(x, y, x0, y0, cs, gx, gy):
    """The cell ``(cx, cy)`` holding ``(x, y)``, or the nearest one of the grid when it lies outside."""
    fx = (x - x0) / cs
    fy = (y - y0) / cs
    cx = int(fx) if 0.0 <= fx < gx else (0 if not fx >= 0.0 else gx - 1)
    cy = int(fy) if 0.0 <= fy < gy else (0 if not fy >= 0.0 else gy - 1)
    return min(cx, gx - 1), min(cy, gy - 1)


@_jit
def _ring_cells(cx, cy, r, gx, gy, out):
    """The cells of the grid at Chebyshev radius ``r`` from ``(cx, cy)`` into ``out``; return how many.

    Two rows, then two columns without their ends (one cell for ``r = 0``).
    ``out`` must hold ``8 r + 1`` cells.
    """
    if r == 0:
        out[0] = cy * gx + cx
        return 1
    m = 0
    lo_x, hi_x, lo_y, hi_y = cx - r, cx + r, cy - r, cy + r
    for iy in (lo_y, hi_y):
        if 0 <= iy < gy:
            for ix in range(max(lo_x, 0), min(hi_x, gx - 1) + 1):
                out[m] = iy * gx + ix
                m += 1
    for ix in (lo_x, hi_x):
        if 0 <= ix < gx:
            for iy in range(max(lo_y + 1, 0), min(hi_y - 1, gy - 1) + 1):
                out[m] = iy * gx + ix
                m += 1
    return m


@_jit
def _outside_bound(x, y, cx, cy, r, x0, y0, cs, gx, gy):
    """A lower bound on the distance from ``(x, y)`` to every cell outside the block of radius ``r``.

    ``inf`` when the block covers the grid. Valid when ``(x, y)`` is in cell
    ``(cx, cy)`` or, outside the grid, nearest to it (:func:`_query_cell`).
    """
    lb = math.inf
    if cx - r > 0:
        lb = min(lb, x - (x0 + (cx - r) * cs))
    if cx + r < gx - 1:
        lb = min(lb, x0 + (cx + r + 1) * cs - x)
    if cy - r > 0:
        lb = min(lb, y - (y0 + (cy - r) * cs))
    if cy + r < gy - 1:
        lb = min(lb, y0 + (cy + r + 1) * cs - y)
    return lb


@_jit
def _scan_cell(Y, x, y, weights, slots, live, cell_start, c, K, buf_i, buf_d, cnt):
    """Offer the listed points of cell ``c`` to the buffer, delisting those of zero weight."""
    s0 = cell_start[c]
    for p in range(_compact_cell(weights, slots, live, cell_start, c)):
        j = slots[s0 + p]
        dx = Y[j, 0] - x
        dy = Y[j, 1] - y
        if cnt == K:
            # a point provably farther than the buffer's last skips hypot: dx*dx + dy*dy, in float64's
            # normal range, is within a few ulps of the exact square, far inside the 1e-14 margin
            bk = buf_d[K - 1] * buf_d[K - 1]
            sq = dx * dx + dy * dy
            if sq > bk * (1.0 + 1e-14) and 1e-290 < bk and sq < 1e300:
                continue
        dj = math.hypot(dx, dy)
        if cnt < K or dj < buf_d[K - 1] or (dj == buf_d[K - 1] and j < buf_i[K - 1]):
            cnt = insert_lex(buf_i, buf_d, cnt, K, j, dj)
    return cnt


@_jit
def grid_nearest(Y, x, y, weights, slots, live, cell_start, x0, y0, cs, gx, gy, slack, r_empty, buf_i, buf_d):
    """The ``len(buf_i)`` points of positive weight of least (distance, index) from ``(x, y)``.

    Writes them, in that order, into ``buf_i`` (indices) and ``buf_d``
    (distances, ``hypot(Y[j, 0] - x, Y[j, 1] - y)`` as everywhere else) and
    returns how many were found: fewer than ``len(buf_i)`` only when every
    point of positive weight is listed.

    Cells are scanned in rings of growing Chebyshev radius around the query's
    cell until the ``K``-th distance found is below a lower bound on the
    distance to every cell not yet scanned, less ``slack`` (an absolute margin
    far above the rounding of cell boundaries at the grid's scale) and a
    relative 1e-9, so that a point on a boundary, or a tie there, is never
    missed. ``r_empty`` is a radius known to hold no point of positive weight
    around ``(x, y)`` (0 when nothing is known): rings lying wholly inside it
    are skipped, which keeps queries cheap when an agent crosses a region it
    has already emptied.
    """
    K = buf_i.shape[0]
    cx, cy = _query_cell(x, y, x0, y0, cs, gx, gy)
    # rings r < r_first lie inside the empty disc: ring r's cells are within
    # (r + 1) * cs * sqrt(2) of (x, y) when (x, y) is inside its cell
    # (only with normal-sized cells, where every product here rounds relatively; and never
    # beyond the grid)
    r_first = np.int64(0)
    inside = x >= x0 and y >= y0 and x <= x0 + gx * cs and y <= y0 + gy * cs
    if inside and r_empty > 0.0 and cs > 1e-150:
        rings = (r_empty * (1.0 - 1e-9) - slack) / (cs * 1.4142135623730951 * (1.0 + 1e-9))
        if rings > 1.0:
            r_first = int(min(rings, float(gx + gy))) - 1
    cnt = np.int64(0)  # (not the literal 0: numba would compile the callees once more for it)
    r = r_first
    cells = np.empty(max(64, 8 * r + 1), np.int64)
    while True:
        if cells.shape[0] < 8 * r + 1:
            cells = np.empty(16 * r + 1, np.int64)
        for q in range(_ring_cells(cx, cy, r, gx, gy, cells)):
            cnt = _scan_cell(Y, x, y, weights, slots, live, cell_start, cells[q], K, buf_i, buf_d, cnt)
        lb = _outside_bound(x, y, cx, cy, r, x0, y0, cs, gx, gy)
        if lb == math.inf:  # the block covers the grid
            return cnt
        if cnt == K and buf_d[K - 1] < lb * (1.0 - 1e-9) - slack:
            return cnt
        r += 1


@_jit
def _collect_cell(Y, x, y, weights, slots, live, cell_start, c, ci, cd, cnt):
    """Append the positive points of cell ``c`` (and their distances) to ``ci``/``cd``, delisting zeros."""
    s0 = cell_start[c]
    for p in range(_compact_cell(weights, slots, live, cell_start, c)):
        j = slots[s0 + p]
        if cnt == ci.shape[0]:
            ni = np.empty(2 * cnt, np.int64)
            nd = np.empty(2 * cnt)
            ni[:cnt] = ci[:cnt]
            nd[:cnt] = cd[:cnt]
            ci, cd = ni, nd
        ci[cnt] = j
        cd[cnt] = math.hypot(Y[j, 0] - x, Y[j, 1] - y)
        cnt += 1
    return ci, cd, cnt


@_jit
def grid_nearest_many(Y, x, y, weights, slots, live, cell_start, x0, y0, cs, gx, gy, slack, buf_i, buf_d):
    """:func:`grid_nearest` for a large ``K = len(buf_i)`` (no hint): collect ring by ring, then sort once.

    An insertion buffer costs O(K) per point for a large ``K``; here every
    positive point of the scanned cells is collected unsorted until ``K`` of
    them are nearer than the bound on every cell not scanned (or the grid is
    covered), and the collected points are sorted by (distance, index) once.
    """
    K = buf_i.shape[0]
    cx, cy = _query_cell(x, y, x0, y0, cs, gx, gy)
    ci = np.empty(4 * K + 64, np.int64)
    cd = np.empty(4 * K + 64)
    cnt = np.int64(0)  # (not the literal 0: numba would compile the callees once more for it)
    r = np.int64(0)
    cells = np.empty(64, np.int64)
    while True:
        if cells.shape[0] < 8 * r + 1:
            cells = np.empty(16 * r + 1, np.int64)
        for q in range(_ring_cells(cx, cy, r, gx, gy, cells)):
            ci, cd, cnt = _collect_cell(Y, x, y, weights, slots, live, cell_start, cells[q], ci, cd, cnt)
        lb = _outside_bound(x, y, cx, cy, r, x0, y0, cs, gx, gy)
        if lb == math.inf:
            break
        if cnt >= K:
            thr = lb * (1.0 - 1e-9) - slack
            sure = 0
            for p in range(cnt):
                if cd[p] < thr:
                    sure += 1
            if sure >= K:
                break
        r += 1
    order = sorted_by_distance(ci, cd, cnt)
    m = min(K, cnt)
    for p in range(m):
        buf_i[p] = ci[order[p]]
        buf_d[p] = cd[order[p]]
    return m

