"""Compiled (numba) kernels of an agent's candidates: its distances to the samples and its nearest points of positive
weight, in (distance, index) order (:func:`otbench.engine.neighbours.select_candidates` bit for bit).

Conventions of :mod:`otbench.engine._kernels`."""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit as _jit
from ..steplp_kernels import insert_lex

__all__ = ["candidates_into", "candidates_with_d", "hypot_nearest", "hypot_into"]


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
                cnt = insert_lex(near, buf_d, cnt, K, j, dj)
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

