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
def _columns(y):
    """``y``'s two coordinates as contiguous arrays (the inner loops below read them with unit stride)."""
    return np.ascontiguousarray(y[:, 0]), np.ascontiguousarray(y[:, 1])


@_jit
def _row_down(x0, x1, y0, y1, v, w, power, buf):
    """``buf[j] = down(c_lo(x, y_j) - v[j] - w)`` for one point ``x = (x0, x1)``: :func:`_cost_down` then
    :func:`_minus_down`, the same operations (``v`` all zeros for a scalar ``w``, or ``w = 0``; adding a zero
    changes no bits of a finite difference, and ``x - 0.0`` is ``x`` for every float).

    Branch-free per pair (the test of ``c > 0`` a select), one loop per power, so the loop vectorises: the
    c-transforms below spend their time here.
    """
    m = y0.shape[0]
    if power == 1:
        for j in range(m):
            dx = x0 - y0[j]
            dy = x1 - y1[j]
            c = math.sqrt(dx * dx + dy * dy)
            lo = (c - c * COST_MARGIN) - _TINY_1
            c = lo if c > 0 else c
            r = (c - v[j]) - w
            buf[j] = r - abs(r) * DIFF_MARGIN
    else:
        for j in range(m):
            dx = x0 - y0[j]
            dy = x1 - y1[j]
            c = dx * dx + dy * dy
            lo = (c - c * COST_MARGIN) - _TINY_2
            c = lo if c > 0 else c
            r = (c - v[j]) - w
            buf[j] = r - abs(r) * DIFF_MARGIN


@_jit
def _smallest(buf):
    """``min(buf)``, NaN ignored, ``inf`` for none: four running minima (independent, so they pipeline) of the
    entries ``j mod 4``, then the least of them. The minimum of a set is the same float whatever the order
    (the reduced costs here are never ``-0.0``, so no tie between the zeros)."""
    m = buf.shape[0]
    b0 = np.inf
    b1 = np.inf
    b2 = np.inf
    b3 = np.inf
    j = 0
    while j + 4 <= m:
        r = buf[j]
        if r < b0:
            b0 = r
        r = buf[j + 1]
        if r < b1:
            b1 = r
        r = buf[j + 2]
        if r < b2:
            b2 = r
        r = buf[j + 3]
        if r < b3:
            b3 = r
        j += 4
    while j < m:
        r = buf[j]
        if r < b0:
            b0 = r
        j += 1
    if b1 < b0:
        b0 = b1
    if b3 < b2:
        b2 = b3
    if b2 < b0:
        b0 = b2
    return b0


@_jit
def row_ctransform(x, y, v, u, power):
    """``u[i] = min_j down(c_lo_ij - v[j])``: ``u_i + v_j <= C_ij`` exactly."""
    y0, y1 = _columns(y)
    buf = np.empty(y.shape[0])
    for i in range(x.shape[0]):
        _row_down(x[i, 0], x[i, 1], y0, y1, v, 0.0, power, buf)
        u[i] = _smallest(buf)


@_jit
def col_ctransform(x, y, u, v, power):
    """``v[j] = min_i down(c_lo_ij - u[i])``: ``u_i + v_j <= C_ij`` exactly."""
    m = y.shape[0]
    y0, y1 = _columns(y)
    buf = np.empty(m)
    zero = np.zeros(m)
    for j in range(m):
        v[j] = np.inf
    for i in range(x.shape[0]):
        _row_down(x[i, 0], x[i, 1], y0, y1, zero, u[i], power, buf)
        for j in range(m):
            r = buf[j]
            v[j] = r if r < v[j] else v[j]


@_jit
def _row_reduced(x0, x1, y0, y1, ui, v, power, buf):
    """``buf[j] = C(x, y_j) - ui - v[j]`` (:func:`_cost`'s operations), one vectorisable loop per power."""
    m = y0.shape[0]
    if power == 1:
        for j in range(m):
            dx = x0 - y0[j]
            dy = x1 - y1[j]
            buf[j] = math.sqrt(dx * dx + dy * dy) - ui - v[j]
    else:
        for j in range(m):
            dx = x0 - y0[j]
            dy = x1 - y1[j]
            buf[j] = (dx * dx + dy * dy) - ui - v[j]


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
    y0, y1 = _columns(y)
    buf = np.empty(m)
    vals = np.empty(per_row)
    idx = np.empty(per_row, np.int64)
    count = 0
    worst = 0.0
    for i in range(x.shape[0]):
        _row_reduced(x[i, 0], x[i, 1], y0, y1, u[i], v, power, buf)
        k = 0
        for j in range(m):
            r = buf[j]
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


@_jit
def relax_components(d, k, ell, red, sweeps):
    """Jacobi Bellman-Ford sweeps of :func:`otbench.transport.tree.balance_components`, in place on ``d``.

    Each sweep is the numpy reference's ``new = d.copy(); np.minimum.at(new, k, d[ell] + red)``, stopping
    when ``new`` equals ``d`` (``d = new`` otherwise), at most ``sweeps`` times: the same additions, and
    ``np.minimum``'s choice on ties and NaN (the entry kept unless the candidate is smaller or NaN), in arc
    order, so the same bits. Returns the sweeps run.
    """
    new = d.copy()
    for s in range(sweeps):
        for t in range(k.shape[0]):
            cand = d[ell[t]] + red[t]
            cur = new[k[t]]
            if not (cur <= cand or cur != cur):
                new[k[t]] = cand
        same = True
        for i in range(d.shape[0]):
            if new[i] != d[i]:
                same = False
                break
        if same:
            return s + 1
        for i in range(d.shape[0]):
            d[i] = new[i]
    return sweeps


#: Room for the non-overlapping partials of an exact float64 sum (at most about 2098 / 53 + 1 = 41).
_PARTIALS = 64


@_jit
def exact_sum(values):
    """``(total, ok)``: ``math.fsum(values)`` by the same algorithm (Shewchuk's partials, CPython's final
    half-even correction), so the same correctly rounded float. ``ok`` is False, the total meaningless,
    where ``math.fsum`` itself must decide: a summand not finite or an intermediate overflow."""
    p = np.empty(_PARTIALS)
    n = 0
    for k in range(values.shape[0]):
        x = values[k]
        if not math.isfinite(x):
            return 0.0, False
        i = 0
        for j in range(n):
            y = p[j]
            if abs(x) < abs(y):
                x, y = y, x
            hi = x + y
            lo = y - (hi - x)
            if lo != 0.0:
                p[i] = lo
                i += 1
            x = hi
        n = i
        if x != 0.0:
            if not math.isfinite(x) or n == _PARTIALS:
                return 0.0, False
            p[n] = x
            n += 1
    hi = 0.0
    lo = 0.0
    if n > 0:
        n -= 1
        hi = p[n]
        while n > 0:
            x = hi
            n -= 1
            y = p[n]
            hi = x + y
            lo = y - (hi - x)
            if lo != 0.0:
                break
        if n > 0 and ((lo < 0.0 and p[n - 1] < 0.0) or (lo > 0.0 and p[n - 1] > 0.0)):
            y = lo * 2.0
            x = hi + y
            if y == x - hi:
                hi = x
    return hi, True
