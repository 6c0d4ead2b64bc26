"""Compiled (numba) kernels of the views' updates: a hand-out applied to a view (logged), the merges of views
(eq. 9), the contact group that merges, and the remaining-mass term of the bound.

Conventions of :mod:`otbench.engine._kernels`; the references are in :mod:`otbench.engine.contact`."""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit as _jit

__all__ = ["merge_views_min", "apply_plan_logged", "merge_views_logged", "mass_distance_sum", "contact_group"]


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

