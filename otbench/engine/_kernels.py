"""Compiled (numba) kernels for the engine's hot loop.

This module is imported lazily, the first time a run or the greedy solver
needs it; ``import otbench`` never imports numba. When numba is not installed
(or the environment variable ``OTBENCH_DISABLE_NUMBA`` is set to anything but
``""`` or ``"0"``), :func:`load` returns ``None`` and every caller uses the
pure numpy reference functions instead, which stay the documented behaviour:

==============================  ==================================================
kernel                          reference
==============================  ==================================================
:func:`nearest_positive`        :func:`otbench.engine.neighbours.select_candidates`
:func:`candidates_into`         the same, from an earlier list of nearest points
:func:`best_first`              :func:`otbench.engine.planner.best_path`
:func:`hypot_into`              ``np.hypot(Y[:, 0] - x, Y[:, 1] - y, out=...)``
:func:`hypot_nearest`           the same, then :func:`nearest_positive`
:func:`greedy_fill`             ``Solver.solve_numpy`` in ``solvers/greedy.py``
:func:`greedy_from_nearest`     the same, given the nearest points in order
:func:`plan_is_feasible`        :func:`otbench.steplp.check_plan`
:func:`apply_plan_logged`       the engine's update of a view
:func:`merge_views_min`         :func:`otbench.engine.contact.merge_views`
:func:`merge_views_logged`      the same, from the log of changed entries
:func:`contact_group`           :func:`otbench.engine.contact.contact_group`
:func:`grid_nearest`            :func:`nearest_positive` through a grid (:mod:`otbench.engine.spatial`)
:func:`greedy_from_list`        the greedy fill from such a list
==============================  ==================================================

Every kernel gives the reference's answer bit for bit: the same tie breaks
(distances by sample index, path costs to the lexicographically first
ordering), the same floating-point operations in the same order (``hypot`` is
the C library's, as numpy's is; path costs are summed left to right; no
``fastmath``). Sums that the reference leaves to BLAS (``np.dot``) stay with
``np.dot`` in the callers: BLAS adds in an order of its own.

The kernels called once per agent-step write into arrays the caller passes and
return scalars: numba's boxing of a new array costs more than the work.
Apart from those output arrays (and the in-place updates of
:func:`apply_plan_logged` and the merges, as in the numpy code they
replace), kernels do not modify their inputs.
"""

from __future__ import annotations

import math
import os

import numpy as np

__all__ = ["AVAILABLE", "load"]

numba = None
if os.environ.get("OTBENCH_DISABLE_NUMBA", "") in ("", "0"):
    try:
        import numba
    except ImportError:
        numba = None

#: Whether the kernels are compiled (numba importable and not disabled).
AVAILABLE = numba is not None


#: Every kernel :func:`_jit` made, in order (:mod:`otbench.engine.kernel_cache` reads their public
#: ``signatures`` and ``py_func``).
JITTED: list = []


def _jit(f):
    # error_model="numpy": x / 0.0 is inf or nan as in numpy, not ZeroDivisionError
    if not AVAILABLE:
        return f
    d = numba.njit(cache=True, nogil=True, error_model="numpy")(f)
    JITTED.append(d)
    return d


def load():
    """This module if its kernels can be used here, else ``None`` (use the numpy reference)."""
    import sys

    return sys.modules[__name__] if AVAILABLE else None


# ---------------------------------------------------------------------------
# Nearest points of positive weight, in (distance, index) order.
#
# A scan keeps a sorted buffer of the K best so far in (distance, index)
# order, the order of np.lexsort((idx, dist[idx])); in a scan by increasing
# index an equal distance never displaces a kept point.


@_jit
def _insert_lex(buf_i, buf_d, cnt, K, j, dj):
    """Insert ``(dj, j)`` into the buffer sorted by (distance, index); return the new count."""
    if cnt == K:
        q = K - 1
    else:
        q = cnt
        cnt += 1
    while q > 0 and (buf_d[q - 1] > dj or (buf_d[q - 1] == dj and buf_i[q - 1] > j)):
        buf_d[q] = buf_d[q - 1]
        buf_i[q] = buf_i[q - 1]
        q -= 1
    buf_d[q] = dj
    buf_i[q] = j
    return cnt


@_jit
def _sorted_by_distance(idx, d, n):
    """Order of ``(d[:n], idx[:n])`` by distance, then index (``idx`` distinct); as :func:`np.lexsort`."""
    by_index = np.argsort(idx[:n], kind="mergesort")
    by_d = np.argsort(d[:n][by_index], kind="mergesort")  # stable: equal distances stay by index
    return by_index[by_d]


@_jit
def _nearest_positive_many(dist, weights, K):
    """:func:`nearest_positive` for a large ``K``: a threshold by partition, then one sort (O(N + K log K))."""
    n = dist.shape[0]
    pos = np.empty(n, np.int64)
    dd = np.empty(n)
    npos = 0
    for j in range(n):
        if weights[j] > 0:
            dj = dist[j]
            if not dj < math.inf:
                return pos[:0], dd[:0], -1
            pos[npos] = j
            dd[npos] = dj
            npos += 1
    if npos > K:
        thr = np.partition(dd[:npos], K - 1)[K - 1]
        m = 0
        for p in range(npos):  # every point up to the threshold, ties included (index order kept)
            if dd[p] <= thr:
                pos[m] = pos[p]
                dd[m] = dd[p]
                m += 1
    else:
        m = npos
    order = _sorted_by_distance(pos, dd, m)[: min(K, m)]
    return pos[:m][order].copy(), dd[:m][order].copy(), npos


@_jit
def nearest_positive(dist, weights, K):
    """The (up to) ``K`` points with positive weight of smallest (distance, index).

    Returns ``(idx, d, n_positive)``: indices (int64) and distances in that order,
    ``min(K, n_positive)`` of them. ``n_positive = -1`` flags a non-finite
    distance at a positive point, where the caller must use the reference.
    """
    if K > 64:
        return _nearest_positive_many(dist, weights, K)
    buf_i = np.empty(K, np.int64)
    buf_d = np.empty(K)
    cnt = np.int64(0)  # (not the literal 0: numba would compile the callees once more for it)
    npos = 0
    for j in range(dist.shape[0]):
        if weights[j] > 0:
            npos += 1
            dj = dist[j]
            if not dj < math.inf:
                return buf_i[:0], buf_d[:0], -1
            if cnt < K or dj < buf_d[K - 1]:
                cnt = _insert_lex(buf_i, buf_d, cnt, K, j, dj)
    return buf_i[:cnt].copy(), buf_d[:cnt].copy(), npos


@_jit
def candidates_into(near, n_listed, complete, weights, n, out):
    """The first ``n`` points of ``near[:n_listed]`` still of positive weight, into ``out``.

    ``near`` lists, in (distance, index) order, the first points of positive
    weight of an earlier view (all of them if ``complete``). Views only
    decrease, so its points still positive, in order, begin the current
    order. Returns how many were written, or -1 when fewer than ``n`` are left
    and the list was not complete (the caller must search again).
    """
    m = 0
    for p in range(n_listed):
        j = near[p]
        if weights[j] > 0:
            out[m] = j
            m += 1
            if m == n:
                return m
    return m if complete and m > 0 else -1


@_jit
def _nearest_dense(out, weights, near):
    """The points of positive weight of least ``(out[j], j)`` into ``near``; also counts them.

    Returns ``(finite, n_positive)``: ``finite`` is False when a distance at a
    positive point is not finite.
    """
    K = near.shape[0]
    buf_d = np.empty(K)
    cnt = np.int64(0)  # (not the literal 0: numba would compile the callees once more for it)
    thr = math.inf
    finite = True
    for j in range(out.shape[0]):
        dj = out[j]
        if dj < thr:
            if weights[j] > 0:
                cnt = _insert_lex(near, buf_d, cnt, K, j, dj)
                if cnt == K:
                    thr = buf_d[K - 1]
        elif not dj < math.inf and weights[j] > 0:
            finite = False
    npos = 0
    for j in range(out.shape[0]):
        npos += weights[j] > 0
    return finite, npos


@_jit
def hypot_nearest(Y, x, y, weights, out, recompute, near):
    """New distances from ``(x, y)`` into ``out``, and the nearest positive points into ``near``.

    ``out[j] = hypot(Y[j, 0] - x, Y[j, 1] - y)`` for every ``j``;
    ``recompute=False`` skips the ``hypot`` calls, when ``out`` already holds
    the distances from ``(x, y)`` (the agent has not moved: the same inputs
    would give the same bits). ``near`` receives the ``min(len(near),
    n_positive)`` positive points of least (distance, index), in that order.
    Returns ``n_positive``, or ``-1 - n_positive`` when a distance at a
    positive point is not finite (the caller must then use the reference).
    """
    if recompute:
        hypot_into(Y, x, y, out)
    finite, npos = _nearest_dense(out, weights, near)
    return npos if finite else -1 - npos


@_jit
def hypot_into(Y, x, y, out):
    """``out[j] = hypot(Y[j, 0] - x, Y[j, 1] - y)`` (numpy's ``np.hypot(Y[:, 0] - x, Y[:, 1] - y)``)."""
    for j in range(out.shape[0]):
        out[j] = math.hypot(Y[j, 0] - x, Y[j, 1] - y)


# ---------------------------------------------------------------------------
# The planner (eq. 4-5).


@_jit
def leg_tables(ox, oy, Yx, Yy, weights, cands, first, legs):
    """Fill ``first`` (c,) and ``legs`` (c, c) for the planners; return whether any is NaN.

    ``first[a] = hypot(x_a - ox, y_a - oy) / w_a`` and
    ``legs[a, b] = hypot(x_a - x_b, y_a - y_b) / w_b`` with ``w = float64(weight)``:
    the arithmetic of :func:`otbench.engine.planner.path_costs`, shared by both planner kernels.
    """
    c = cands.shape[0]
    has_nan = False
    for a in range(c):
        xa, ya, wa = Yx[cands[a]], Yy[cands[a]], np.float64(weights[cands[a]])
        first[a] = math.hypot(xa - ox, ya - oy) / wa
        legs[a, a] = math.hypot(xa - xa, ya - ya) / wa
        has_nan |= math.isnan(first[a]) or math.isnan(legs[a, a])
        for b in range(a + 1, c):  # (hypot of the negated differences is the same float: one call per pair)
            xb, yb, wb = Yx[cands[b]], Yy[cands[b]], np.float64(weights[cands[b]])
            d = math.hypot(xa - xb, ya - yb)
            legs[a, b], legs[b, a] = d / wb, d / wa
            has_nan |= math.isnan(legs[a, b]) or math.isnan(legs[b, a])
    return has_nan


@_jit
def best_first(ox, oy, Yx, Yy, weights, cands, perms):
    """Row of ``perms`` of least path cost (eq. 4), first one on ties: ``(row, cost)``.

    Same arithmetic as :func:`otbench.engine.planner.path_costs`: leg ``a -> b`` is
    ``hypot(x_b - x_a, y_b - y_a) / w_b`` with the weight as float64, the first
    leg starts at ``(ox, oy)``, and each ordering's legs are added left to right.
    """
    c = cands.shape[0]
    first = np.empty(c)
    legs = np.empty((c, c))
    leg_tables(ox, oy, Yx, Yy, weights, cands, first, legs)
    best = 0
    best_cost = np.inf
    for i in range(perms.shape[0]):
        cost = first[perms[i, 0]]
        for j in range(c - 1):
            cost = cost + legs[perms[i, j], perms[i, j + 1]]
        # np.argmin's rule: the first least cost (strict <), except that the first
        # NaN wins over any number and is never displaced
        if i == 0 or cost < best_cost or (math.isnan(cost) and not math.isnan(best_cost)):
            best_cost = cost
            best = i
    return best, best_cost


@_jit
def best_goal(ox, oy, Yx, Yy, weights, cands, perms):
    """The goal of eq. (5): ``cands[perms[row, 0]]`` for the row :func:`best_first` picks."""
    best, _ = best_first(ox, oy, Yx, Yy, weights, cands, perms)
    return cands[perms[best, 0]]


# ---------------------------------------------------------------------------
# The per-step LP (Proposition 1) and its checks.


@_jit
def _fill_prefix(w, cap, mass, order, n, idx_out, units_out):
    """Nearest-first fill over ``order[:n]`` into the output arrays, in fill order; return the count or 0."""
    total = 0
    for p in range(n):
        j = order[p]
        if j < 0 or j >= w.shape[0] or w[j] <= 0:  # (a hint from outside the engine may be wrong)
            return 0
        total += min(w[j], cap)
        if total >= mass:
            nsel = p + 1
            for q in range(nsel):
                idx_out[q] = order[q]
                units_out[q] = min(w[order[q]], cap)
            units_out[nsel - 1] -= total - mass
            return nsel
    return 0


@_jit
def _sort_plan(idx, units, d, n, with_d):
    """Sort the first ``n`` entries of ``idx`` (distinct), ``units`` (and ``d`` if ``with_d``) by index."""
    if n <= 32:  # insertion sort: a handful of points
        for a in range(1, n):
            ia = idx[a]
            ua = units[a]
            da = d[a] if with_d else 0.0
            b = a
            while b > 0 and idx[b - 1] > ia:
                idx[b] = idx[b - 1]
                units[b] = units[b - 1]
                if with_d:
                    d[b] = d[b - 1]
                b -= 1
            idx[b] = ia
            units[b] = ua
            if with_d:
                d[b] = da
        return
    # many points (when M << N): a heap sort, n log n (the indices are distinct, so every sort gives this
    # order; numba compiles these few lines far faster than np.argsort)
    for root in range(n // 2 - 1, -1, -1):
        _sift_down(idx, units, d, root, n, with_d)
    top = np.int64(0)  # (not the literal 0: numba would compile the callees once more for it)
    for end in range(n - 1, 0, -1):
        _swap(idx, units, d, top, end, with_d)
        _sift_down(idx, units, d, top, end, with_d)


@_jit
def _swap(idx, units, d, a, b, with_d):
    idx[a], idx[b] = idx[b], idx[a]
    units[a], units[b] = units[b], units[a]
    if with_d:
        d[a], d[b] = d[b], d[a]


@_jit
def _sift_down(idx, units, d, root, end, with_d):
    """Restore the max-heap (by ``idx``) below ``root`` within ``[0, end)``."""
    while True:
        child = 2 * root + 1
        if child >= end:
            return
        if child + 1 < end and idx[child + 1] > idx[child]:
            child += 1
        if idx[root] >= idx[child]:
            return
        _swap(idx, units, d, root, child, with_d)
        root = child


@_jit
def _fill(w, cap, mass, order, n, idx_out, units_out):
    """Nearest-first fill over ``order[:n]`` into the output arrays, sorted by index; return the count or 0."""
    nsel = _fill_prefix(w, cap, mass, order, n, idx_out, units_out)
    if nsel:
        _sort_plan(idx_out, units_out, np.empty(0), nsel, False)
    return nsel


@_jit
def greedy_from_nearest(d, w, cap, mass, near, idx_out, units_out):
    """Proposition 1 over ``near``, a prefix of the (distance, index) order of the positive points.

    Writes the plan (indices increasing) into ``idx_out`` and ``units_out``
    (at least ``len(near)`` long) and returns ``(n, objective)``. ``n = 0``
    when ``near`` cannot take the whole mass or holds a point of zero weight
    (the caller then uses :func:`greedy_fill`). For a one-point plan,
    ``objective = float(units[0]) * d[idx[0]]``, which is what
    ``np.dot(units, d[idx])`` returns for one element (one rounded product
    added to 0.0, whatever the BLAS); else NaN (the caller calls ``np.dot``).
    """
    nsel = _fill(w, cap, mass, near, near.shape[0], idx_out, units_out)
    if nsel == 1:
        return nsel, np.float64(units_out[0]) * d[idx_out[0]]
    return nsel, np.nan


@_jit
def greedy_fill(d, w, cap, mass, window):
    """Proposition 1: nearest-first fill of ``mass`` units, each point up to ``min(w_j, cap)``.

    Returns ``(idx, units, status, total)`` with ``idx`` increasing. ``status``:
    0 feasible; 1 infeasible (``total`` is the whole capacity); 2 a non-finite
    distance at a positive point (the caller must use the reference).
    """
    n = d.shape[0]
    npos = 0
    for j in range(n):
        if w[j] > 0:
            npos += 1
            if not d[j] < math.inf:
                return np.empty(0, np.int64), np.empty(0, np.int64), 2, 0
    empty = np.empty(0, np.int64)
    if npos == 0:
        return empty, empty, 1, 0
    k = max(1, window)
    while True:
        full = k >= npos
        if full:
            order = np.empty(npos, np.int64)
            dd = np.empty(npos)
            m = 0
            for j in range(n):
                if w[j] > 0:
                    order[m] = j
                    dd[m] = d[j]
                    m += 1
            order = order[np.argsort(dd, kind="mergesort")]  # stable: ties stay in index order
        else:
            order, _, _ = nearest_positive(d, w, k)
        idx = np.empty(order.shape[0], np.int64)
        units = np.empty(order.shape[0], np.int64)
        nsel = _fill(w, cap, mass, order, order.shape[0], idx, units)
        if nsel:
            return idx[:nsel].copy(), units[:nsel].copy(), 0, 0
        if full:
            total = 0
            for p in range(order.shape[0]):
                total += min(w[order[p]], cap)
            return empty, empty, 1, total
        k *= 4


@_jit
def plan_is_feasible(idx, units, weights, cap, mass):
    """Whether :func:`otbench.steplp.check_plan` finds nothing wrong (int64 arrays, 1-d, one length)."""
    n = idx.shape[0]
    if n == 0:
        return mass <= 0
    size = weights.shape[0]
    total = 0
    prev = -1
    for p in range(n):
        i = idx[p]
        if i < 0 or i >= size:
            return False
        if p > 0 and i <= prev:
            return False
        prev = i
        u = units[p]
        if u <= 0:
            return False
        if u > min(weights[i], cap):
            return False
        total += u
    return total == mass


# ---------------------------------------------------------------------------
# Updates of the views.


@_jit
def merge_views_min(views, viewsf, group, k, relay):
    """Eq. (9) in place, as :func:`otbench.engine.contact.merge_views`; returns each group row's sum.

    ``relay``: every row in ``group`` becomes their element-wise minimum.
    Otherwise (pairwise) ``n^k = n^q = min(n^k, n^q)`` for each ``q != k`` of
    ``group`` in order. ``viewsf`` (the float64 mirror) follows.
    """
    n = views.shape[1]
    g = group.shape[0]
    for j in range(n):
        if relay:
            m = views[group[0], j]
            for a in range(1, g):
                m = min(m, views[group[a], j])
            for a in range(g):
                views[group[a], j] = m
                viewsf[group[a], j] = np.float64(m)
        else:
            for a in range(g):
                q = group[a]
                if q != k:
                    m = min(views[k, j], views[q, j])
                    views[k, j] = m
                    views[q, j] = m
            for a in range(g):
                viewsf[group[a], j] = np.float64(views[group[a], j])
    sums = np.zeros(g, np.int64)
    for a in range(g):
        tot = 0
        for j in range(n):
            tot += views[group[a], j]
        sums[a] = tot
    return sums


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
            cnt = _insert_lex(buf_i, buf_d, cnt, K, j, dj)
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
def greedy_from_list(w, cap, mass, near_i, near_d, n, idx_out, units_out, d_out):
    """Proposition 1 over ``near_i[:n]``, the first points of the (distance, index) order.

    As :func:`greedy_from_nearest`, with the distances given beside the points
    (``near_d``) instead of a full distance array; ``d_out`` receives the
    distance of each planned point. Returns ``(n_planned, objective)``:
    ``n_planned = 0`` when the listed points cannot take the whole mass, and
    the objective is NaN unless the plan has one point (the caller then calls
    ``np.dot(units, d)``, as the reference does).
    """
    nsel = _fill_prefix(w, cap, mass, near_i, n, idx_out, units_out)
    if nsel == 0:
        return 0, np.nan
    for q in range(nsel):
        d_out[q] = near_d[q]
    _sort_plan(idx_out, units_out, d_out, nsel, True)
    if nsel == 1:
        return nsel, np.float64(units_out[0]) * d_out[0]
    return nsel, np.nan


@_jit
def apply_plan_logged(view, viewf, idx, units, n, depleted_at, step, log_j, log_len, log):
    """``view[idx[:n]] -= units[:n]`` (and its float64 mirror), recording points first emptied at ``step``;
    with ``log``, append each index to ``log_j``.

    ``log_j[:log_len]`` lists every entry changed by a hand-out since the start
    of the run (the caller keeps it long enough); :func:`merge_views_logged`
    reads it to merge views that were equal at some earlier position of the
    log. Returns the new length.
    """
    for p in range(n):
        i = idx[p]
        v = view[i] - units[p]
        view[i] = v
        viewf[i] = np.float64(v)
        if v == 0 and depleted_at[i] < 0:
            depleted_at[i] = step
        if log:
            log_j[log_len] = i
            log_len += 1
    return log_len


@_jit
def merge_views_logged(views, viewsf, group, log_j, start, end, deltas):
    """Relay merge (eq. 9) of views that were all equal at position ``start`` of the log.

    Since then each view changed only at the entries ``log_j[start:end]`` (the
    hand-outs of every agent, members or not), so the element-wise minimum of
    the group differs from a member's view only there: each such entry is set
    to the group's minimum. ``deltas[a]`` receives how many units member
    ``group[a]`` lost, so that its total stays exact. Same result as
    :func:`merge_views_min` with ``relay=True``, in O(log entries) instead of O(N).
    """
    g = group.shape[0]
    for a in range(g):
        deltas[a] = 0
    for p in range(start, end):
        j = log_j[p]
        m = views[group[0], j]
        for a in range(1, g):
            m = min(m, views[group[a], j])
        for a in range(g):
            q = group[a]
            v = views[q, j]
            if v != m:
                deltas[a] += v - m
                views[q, j] = m
                viewsf[q, j] = np.float64(m)


@_jit
def candidates_with_d(near_i, near_d, n_listed, complete, weights, n, out_i, out_d):
    """:func:`candidates_into`, also copying each candidate's distance from ``near_d`` into ``out_d``."""
    m = 0
    for p in range(n_listed):
        j = near_i[p]
        if weights[j] > 0:
            out_i[m] = j
            out_d[m] = near_d[p]
            m += 1
            if m == n:
                return m
    return m if complete and m > 0 else -1


@_jit
def mass_distance_sum(Y, x, y, viewf, active, n_active):
    """``sum_j viewf[j] * ||(x, y) - Y[j]||`` over ``active[:n_active]``, compacted to the positive points.

    The remaining-mass term of Theorem 1's bound, in one pass over the points
    an agent still has (``active`` holds every positive point of its view,
    increasing; it is compacted in place). Distances are ``sqrt(dx*dx + dy*dy)``
    (``hypot`` where that overflows or underflows), several times faster than
    ``hypot``; the sum runs in index order. It can differ from the reference's
    ``np.dot(view, hypot distances)`` in the last bits: this term is reported,
    never used for a decision. Returns ``(sum, new n_active)``.
    """
    total = 0.0
    m = 0
    for p in range(n_active):
        j = active[p]
        w = viewf[j]
        if w > 0.0:
            active[m] = j
            m += 1
            dx = Y[j, 0] - x
            dy = Y[j, 1] - y
            s = dx * dx + dy * dy
            if s < 1e300 and s > 1e-300:
                d = math.sqrt(s)
            else:
                d = math.hypot(dx, dy)
            total += w * d
    return total, m


# ---------------------------------------------------------------------------
# Contact (eq. 9): whom an agent exchanges views with.


@_jit
def contact_group(P, present, k, r_comm, relay):
    """:func:`otbench.engine.contact.contact_group` for ``"relay"`` or ``"pairwise"``, as a sorted int64 array.

    ``P`` holds the agents' positions (one row each), ``present`` whether each
    takes part. The contact test is the reference's ``hypot(x_q - x_a, y_q - y_a)
    <= r_comm``; relay takes the connected component of ``k`` (breadth first),
    pairwise ``k`` and its direct neighbours.
    """
    n = P.shape[0]
    seen = np.zeros(n, np.bool_)
    seen[k] = True
    queue = np.empty(n, np.int64)
    queue[0] = k
    head, tail = 0, 1
    while head < tail:
        a = queue[head]
        head += 1
        xa, ya = P[a, 0], P[a, 1]
        for q in range(n):
            if not seen[q] and q != a and present[q] and math.hypot(P[q, 0] - xa, P[q, 1] - ya) <= r_comm:
                seen[q] = True
                queue[tail] = q
                tail += 1
        if not relay:
            break
    out = np.empty(tail, np.int64)
    m = 0
    for q in range(n):
        if seen[q]:
            out[m] = q
            m += 1
    return out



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
    order = _sorted_by_distance(ci, cd, cnt)
    m = min(K, cnt)
    for p in range(m):
        buf_i[p] = ci[order[p]]
        buf_d[p] = cd[order[p]]
    return m
