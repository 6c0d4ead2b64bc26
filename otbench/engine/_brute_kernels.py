"""Compiled (numba) kernels of the brute-force planner (eq. 4-5): the leg tables both planners share and the
least-cost ordering over every permutation (:func:`otbench.engine.planner.best_path`, ``method="brute"``, bit for bit).

Conventions of :mod:`otbench.engine._kernels`; the Held-Karp planner is :mod:`otbench.engine._plan_kernels`."""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit as _jit

__all__ = ["leg_tables", "best_first", "best_goal"]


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

