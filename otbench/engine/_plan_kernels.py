"""Compiled (numba) kernels of the exact fast planner (eq. 4-5 without enumerating ``h!`` paths).

Same conventions as :mod:`otbench.engine._kernels`: imported lazily (``import otbench``
never imports numba), disabled by ``OTBENCH_DISABLE_NUMBA``, :func:`load`
returns ``None`` when the kernels cannot be used, no ``fastmath``.

==============================  ==================================================
kernel                          reference
==============================  ==================================================
:func:`best_goal_dp`            ``cands[best_path(..., method="dp").order[0]]``
:func:`best_order_dp`           :func:`otbench.engine.planner.best_path` (order and cost)
:func:`leg_tables`              the ``first`` / ``legs`` tables of ``path_costs`` (from ``_kernels``)
:func:`search`                  ``otbench.engine.planner._search_dp`` (and its fallback)
==============================  ==================================================

Each gives the answer of brute-force enumeration (:func:`otbench.engine.planner.best_path`
with ``method="brute"``, or :func:`otbench.engine._kernels.best_first`) bit for bit:
the same ordering, ties included, and the same cost. The algorithm and the
argument for its exactness are in :mod:`otbench.engine.planner`; in short:

1. a forward Held-Karp table ``F[S, j]`` (least left-to-right float cost of an
   ordering of the set ``S`` ending at ``j``), whose minimum over ``j`` for the
   full set is exactly the brute-force minimum ``V``;
2. a backward table ``B[R, j]`` (least remaining cost from ``j`` through ``R``,
   in floats), a lower bound up to a proven rounding margin;
3. a depth-first search over prefixes in lexicographic order that computes
   prefix costs exactly as brute force does and stops at the first complete
   ordering of cost ``V``, pruning only prefixes that provably cannot reach it.

When ``first`` or ``legs`` holds a NaN (impossible from finite coordinates and
positive weights) the kernels enumerate every ordering instead, with
``np.argmin``'s rule (the first NaN wins), as :func:`otbench.engine._kernels.best_first`.
"""

from __future__ import annotations

import math

import numpy as np

# (one switch for every kernel module: numba's import, OTBENCH_DISABLE_NUMBA and the jit options)
from .._jit import AVAILABLE, numba  # noqa: F401  (numba: for version reports)
from .._jit import jit as _jit
from ._brute_kernels import leg_tables

__all__ = ["AVAILABLE", "MAX_C", "load"]

#: Largest number of candidates :func:`search` accepts: its two tables hold ``2**c * c``
#: floats each (8 MB at 16; the scenario's ``MAX_H`` is 10).
MAX_C = 16

#: The search's margin ``kappa = _KAPPA_UNITS * (c + 2) * 2**-53`` (same as ``planner._KAPPA_UNITS``,
#: which proves it; kept here as a literal so that numba's cache never holds a stale copy).
_KAPPA_UNITS = 4

#: Below this a prefix bound ``P + B`` is not used for pruning: the rounding of the
#: margin's product is relative only for normal numbers (see ``planner._KAPPA_UNITS``); same as ``planner._TINY``.
_TINY = 2.0**-1000


def load():
    """This module if its kernels can be used here, else ``None`` (use the numpy reference)."""
    import sys

    return sys.modules[__name__] if AVAILABLE else None


@_jit
def _enumerate(first, legs, order_out):
    """Every ordering in lexicographic order, ``np.argmin``'s rule; returns ``(cost, n_visited)``.

    Prefix costs are shared between orderings, but each ordering's cost is the
    same chain of additions as in brute force, hence the same bits.
    """
    c = first.shape[0]
    cur = np.empty(c, np.int64)
    nxt = np.empty(c, np.int64)
    pref = np.empty(c)
    used = 0
    d = 0
    nxt[0] = 0
    visited = 0
    have = False
    best = np.nan
    while d >= 0:
        v = nxt[d]
        while v < c and (used >> v) & 1:
            v += 1
        if v == c:
            d -= 1
            if d >= 0:
                used ^= 1 << cur[d]
            continue
        nxt[d] = v + 1
        if d == 0:
            p = first[v]
        else:
            p = pref[d - 1] + legs[cur[d - 1], v]
        visited += 1
        cur[d] = v
        if d == c - 1:
            if not have or p < best or (math.isnan(p) and not math.isnan(best)):
                have = True
                best = p
                for q in range(c):
                    order_out[q] = cur[q]
            continue
        pref[d] = p
        used |= 1 << v
        d += 1
        nxt[d] = 0
    return best, visited


@_jit
def _forward(first, legs):
    """Held-Karp: ``F[S, j]`` = least left-to-right float cost of the orderings of ``S`` ending at ``j``.

    ``F[S, j] = inf`` for ``j`` not in ``S``. Returns ``(F, V)`` with ``V`` the
    least cost over all orderings of every candidate.
    """
    # (dense loops over all v, the absent ones inf (inf + leg = inf never wins),
    # run twice as fast as loops over the members of S: no branches, contiguous rows)
    c = first.shape[0]
    full = (1 << c) - 1
    F = np.full((full + 1, c), math.inf)
    legs_in = np.empty((c, c))  # legs_in[j, v] = legs[v, j]
    for j in range(c):
        F[1 << j, j] = first[j]
        for v in range(c):
            legs_in[j, v] = legs[v, j]
    for m in range(3, full + 1):
        if m & (m - 1) == 0:  # one element: set above
            continue
        for j in range(c):
            if (m >> j) & 1:
                pm = m ^ (1 << j)
                best = math.inf
                for v in range(c):
                    t = F[pm, v] + legs_in[j, v]
                    best = min(best, t)  # (no NaN here)
                F[m, j] = best
    V = math.inf
    for j in range(c):
        V = min(V, F[full, j])
    return F, V


@_jit
def _backward(legs):
    """``B[R, j]`` (``j`` not in ``R``) = least cost, in floats, of going from ``j`` through every point of ``R``.

    ``B[0, j] = 0``; ``B[R, j] = min over v in R of legs[j, v] + B[R - {v}, v]``.
    Entries with ``j`` in ``R`` are not written (never read).
    """
    c = legs.shape[0]
    full = (1 << c) - 1
    B = np.empty((full + 1, c))
    G = np.empty(c)  # G[v] = B[R - {v}, v] for v in R, else inf (never wins)
    for j in range(c):
        B[0, j] = 0.0
    for r in range(1, full):
        for v in range(c):
            G[v] = B[r ^ (1 << v), v] if (r >> v) & 1 else math.inf
        for j in range(c):
            if (r >> j) & 1:
                continue
            best = math.inf
            for v in range(c):
                t = legs[j, v] + G[v]
                best = min(best, t)  # (no NaN here)
            B[r, j] = best
    return B


@_jit
def search(first, legs, order_out):
    """The brute-force choice from the leg tables: writes the ordering into ``order_out``, returns ``(cost, n_visited)``.

    ``n_visited`` counts the prefixes (nodes of the ``c!``-path tree) whose cost
    was computed. ``c = len(first)`` must be ``1..MAX_C``.
    """
    c = first.shape[0]
    if c < 1 or c > MAX_C:
        raise ValueError("search needs 1 to MAX_C candidates")
    for a in range(c):
        if math.isnan(first[a]):
            return _enumerate(first, legs, order_out)
        for b in range(c):
            if math.isnan(legs[a, b]):
                return _enumerate(first, legs, order_out)
    _, V = _forward(first, legs)
    B = _backward(legs)
    full = (1 << c) - 1
    omk = 1.0 - (_KAPPA_UNITS * (c + 2)) * 2.0**-53  # 1 - kappa, exact in float64
    nxt = np.empty(c, np.int64)
    pref = np.empty(c)
    used = 0
    d = 0
    nxt[0] = 0
    visited = 0
    while d >= 0:
        v = nxt[d]
        while v < c and (used >> v) & 1:
            v += 1
        if v == c:  # every child tried: back up
            d -= 1
            if d >= 0:
                used ^= 1 << order_out[d]
            continue
        nxt[d] = v + 1
        if d == 0:
            p = first[v]
        else:
            p = pref[d - 1] + legs[order_out[d - 1], v]
        visited += 1
        if p > V:  # legs are >= 0: every completion costs >= p
            continue
        order_out[d] = v
        if d == c - 1:  # p <= V and V is the least cost: p == V
            return p, visited
        s = p + B[full ^ used ^ (1 << v), v]
        if s < math.inf and s > _TINY and s * omk > V:  # provably every completion costs > V
            continue
        pref[d] = p
        used |= 1 << v
        d += 1
        nxt[d] = 0
    # (unreachable: the chosen ordering's prefixes are never pruned)
    return _enumerate(first, legs, order_out)


@_jit
def best_order_dp(ox, oy, Yx, Yy, weights, cands, order_out):
    """The ordering of ``cands`` (positions into it, into ``order_out``) of least cost (eq. 4), and that cost.

    Bit for bit the choice of :func:`otbench.engine._kernels.best_first` with all
    ``c!`` orderings (lexicographically first on ties) and its cost.
    """
    c = cands.shape[0]
    first = np.empty(c)
    legs = np.empty((c, c))
    leg_tables(ox, oy, Yx, Yy, weights, cands, first, legs)
    cost, _ = search(first, legs, order_out)
    return cost


@_jit
def best_goal_dp(ox, oy, Yx, Yy, weights, cands):
    """The goal of eq. (5): ``cands[order[0]]`` for the ordering :func:`best_order_dp` picks.

    Same arguments as :func:`otbench.engine._kernels.best_goal` without ``perms``;
    ``cands`` must hold ``1..MAX_C`` indices.
    """
    c = cands.shape[0]
    order = np.empty(c, np.int64)
    best_order_dp(ox, oy, Yx, Yy, weights, cands, order)
    return cands[order[0]]
