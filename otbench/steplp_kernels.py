"""Compiled (numba) kernels of the per-step LP (Proposition 1): the nearest-first greedy fill and its check.

Below the engine, beside :mod:`otbench.steplp` (which loads them through :func:`otbench.steplp.step_kernels`,
as the greedy solver does); the engine's kernels call them too. Same conventions as the engine's kernels
(:mod:`otbench.engine._kernels`): imported lazily (``import otbench`` never imports numba), disabled by
``OTBENCH_DISABLE_NUMBA`` (:mod:`otbench._jit`), :func:`load` returns ``None`` when the kernels cannot be used,
no ``fastmath``, bit for bit the numpy reference:

==============================  ==================================================
kernel                          reference
==============================  ==================================================
:func:`nearest_positive`        :func:`otbench.engine.neighbours.select_candidates`
:func:`greedy_fill`             ``Solver.solve_numpy`` in ``solvers/step/greedy.py``
:func:`greedy_from_nearest`     the same, given the nearest points in order
:func:`greedy_from_list`        the same, given the nearest points and their distances
:func:`plan_is_feasible`        :func:`otbench.steplp.check_plan`
==============================  ==================================================
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import AVAILABLE, jit as _jit

__all__ = ["AVAILABLE", "load", "insert_lex", "sorted_by_distance", "nearest_positive", "greedy_fill",
           "greedy_from_nearest", "greedy_from_list", "plan_is_feasible"]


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
def insert_lex(buf_i, buf_d, cnt, K, j, dj):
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
def sorted_by_distance(idx, d, n):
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
    order = sorted_by_distance(pos, dd, m)[: min(K, m)]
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
                cnt = insert_lex(buf_i, buf_d, cnt, K, j, dj)
    return buf_i[:cnt].copy(), buf_d[:cnt].copy(), npos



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

