"""Compiled (numba) all-pairs passes of the transport certificates, imported lazily.

Each kernel computes what the numpy code in :mod:`otbench.transport.certificate`
computes in row chunks (the reference), pair by pair, without a temporary
block. Costs are :func:`otbench.transport.problem.pair_costs`'s
``sqrt(dx*dx + dy*dy)`` (``power = 1``) or ``dx*dx + dy*dy`` (``power = 2``), the
same operations in the same order (numba does not contract them into fused
multiply-adds), so kernels and numpy give the same bits; the problem's
coordinate limits (1e150, 1e74 for the squared cost) rule out overflow. Disabled like the engine's
kernels by ``OTBENCH_DISABLE_NUMBA``; :func:`load` returns ``None`` then, or
when numba is missing.
"""

from __future__ import annotations

import math

import numpy as np

# one switch for every kernel module: numba importable and OTBENCH_DISABLE_NUMBA unset (otbench._jit)
from .._jit import AVAILABLE, jit as _jit
from .problem import COST_MARGIN, DIFF_MARGIN, TINY_COSTS

_TINY_1, _TINY_2 = TINY_COSTS[1], TINY_COSTS[2]


def load():
    """This module if its kernels can be used here, else ``None``."""
    import sys

    return sys.modules[__name__] if AVAILABLE else None


@_jit
def _cost(dx, dy, power):
    """:func:`otbench.transport.problem.pair_costs`: the same operations, the same bits."""
    s = dx * dx + dy * dy
    return math.sqrt(s) if power == 1 else s


@_jit
def _cost_down(dx, dy, power):
    """A lower bound on the exact cost of the pair (the certificate's ``c_lo``)."""
    s = dx * dx + dy * dy
    c = math.sqrt(s) if power == 1 else s
    if c > 0:
        c = c - c * COST_MARGIN
        c = c - (_TINY_1 if power == 1 else _TINY_2)
    return c


@_jit
def _minus_down(c, w):
    """``c - w`` rounded down (below the exact difference)."""
    r = c - w
    return r - abs(r) * DIFF_MARGIN


@_jit
def row_ctransform(x, y, v, u, power):
    """``u[i] = min_j down(c_lo_ij - v[j])``: ``u_i + v_j <= C_ij`` exactly."""
    m = y.shape[0]
    for i in range(x.shape[0]):
        xi0, xi1 = x[i, 0], x[i, 1]
        best = np.inf
        for j in range(m):
            r = _minus_down(_cost_down(xi0 - y[j, 0], xi1 - y[j, 1], power), v[j])
            if r < best:
                best = r
        u[i] = best


@_jit
def col_ctransform(x, y, u, v, power):
    """``v[j] = min_i down(c_lo_ij - u[i])``: ``u_i + v_j <= C_ij`` exactly."""
    m = y.shape[0]
    for j in range(m):
        v[j] = np.inf
    for i in range(x.shape[0]):
        xi0, xi1, ui = x[i, 0], x[i, 1], u[i]
        for j in range(m):
            r = _minus_down(_cost_down(xi0 - y[j, 0], xi1 - y[j, 1], power), ui)
            if r < v[j]:
                v[j] = r


@_jit
def _insert(vals, idx, k, r, j):
    """Insert ``(r, j)`` into the ascending buffer ``vals[:k]``/``idx[:k]`` (full), dropping the largest."""
    t = k - 1
    while t > 0 and vals[t - 1] > r:
        vals[t] = vals[t - 1]
        idx[t] = idx[t - 1]
        t -= 1
    vals[t] = r
    idx[t] = j


@_jit
def violations(x, y, u, v, tol, per_row, row_r, row_c, col_val, col_idx, offset, power):
    """Pairs with ``C_ij - u_i - v_j < -tol``: the ``per_row`` worst of each row and of each column.

    Row picks go to ``row_r``/``row_c`` (room for ``x.shape[0] * per_row``);
    column picks accumulate over calls in ``col_val``/``col_idx`` (shape
    ``(m, per_row)``, ``col_val`` initialised to ``-tol``, ``col_idx`` to -1;
    they hold row indices ``i + offset``; ``row_r`` local ones). Small sorted buffers
    (insertion), so a row full of violations costs O(m), not a sort.
    Returns ``(count of row picks, most negative reduced cost)``.
    """
    m = y.shape[0]
    vals = np.empty(per_row)
    idx = np.empty(per_row, np.int64)
    count = 0
    worst = 0.0
    for i in range(x.shape[0]):
        xi0, xi1, ui = x[i, 0], x[i, 1], u[i]
        k = 0
        for j in range(m):
            r = _cost(xi0 - y[j, 0], xi1 - y[j, 1], power) - ui - v[j]
            if r < -tol:
                if r < worst:
                    worst = r
                if k < per_row:
                    vals[k] = r
                    idx[k] = j
                    k += 1
                    t = k - 1
                    while t > 0 and vals[t - 1] > vals[t]:
                        vals[t - 1], vals[t] = vals[t], vals[t - 1]
                        idx[t - 1], idx[t] = idx[t], idx[t - 1]
                        t -= 1
                elif r < vals[per_row - 1]:
                    _insert(vals, idx, per_row, r, j)
                if r < col_val[j, per_row - 1]:
                    _insert(col_val[j], col_idx[j], per_row, r, i + offset)
        for t in range(k):
            row_r[count] = i
            row_c[count] = idx[t]
            count += 1
    return count, worst
