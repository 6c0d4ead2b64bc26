"""The three-layer graph of the squared Euclidean cost between 2-D point sets, and its separable dual check.

For ``c(x, y) = (x1 - y1)**2 + (x2 - y2)**2`` every pair ``(x, y)`` is one
path ``x -> z -> y`` through the node ``z = (y1, x2)``: an arc ``x -> z`` of
cost ``(x1 - z1)**2`` (along the first axis, within x's row), an arc
``z -> y`` of cost ``(z2 - y2)**2`` (along the second axis, within y's
column). A min-cost flow from ``a`` to ``b`` on this graph is W2² (Auricchio,
Bassetti, Gualandi & Veneroni, "Computing Kantorovich-Wasserstein distances on
d-dimensional histograms using (d+1)-partite graphs", NeurIPS 2018): the
intermediate nodes are the ``K1 x K2`` pairs of a distinct ``y1`` and a
distinct ``x2``, the arcs ``n K1 + m K2``. On an ``N x N`` image that is
``2 N**3`` arcs instead of ``N**4`` pairs; on scattered points (every
coordinate distinct) it is no smaller than the dense problem.

The same structure makes the all-pairs dual check separable: potentials
``(pi_x, pi_y)`` (LEMON's sign: the reduced cost of ``s -> t`` is
``c + pi_s - pi_t``) are feasible for every pair, ``pi_y[j] - pi_x[i] <=
c(x_i, y_j)``, if and only if, with ``hi[z] = min over x in z's row of
(c(x, z) + pi_x)``, every arc ``z -> y`` has ``c(z, y) + hi[z] - pi_y >= 0``:
``O(n K1 + m K2)`` work instead of ``O(n m)``. In integers (LEMON's costs)
this check is exact.

Everything here is pure numpy on :class:`Layers`, which indexes the points once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Layers", "layer_arcs", "row_min", "col_max", "tight_y", "tight_x", "violated_arcs",
           "smallest_arcs", "plan_from_flows", "coarsen"]


@dataclass(frozen=True)
class Layers:
    """The indices of the three-layer graph of ``x`` (n x 2) and ``y`` (m x 2), and its cost tables.

    ``Y1`` / ``X2``: the distinct ``y[:, 0]`` / ``x[:, 1]`` values (``K1`` /
    ``K2`` of them: the intermediate node ``(k1, k2)`` is ``(Y1[k1], X2[k2])``);
    ``x1i``, ``x2i``, ``y1i``, ``y2i``: each point's index into the distinct
    values of its own coordinate on that axis (``X1``, ``X2``, ``Y1``, ``Y2``);
    ``TA[a, k1] = (X1[a] - Y1[k1])**2``, ``TB[k2, b] = (X2[k2] - Y2[b])**2``
    (the arc costs by value, in ``dtype``). ``rows[k2]``: the x in row ``k2``;
    ``cols[k1]``: the y in column ``k1``.
    """

    n: int
    m: int
    K1: int
    K2: int
    x1i: np.ndarray
    x2i: np.ndarray
    y1i: np.ndarray
    y2i: np.ndarray
    TA: np.ndarray
    TB: np.ndarray
    rows: tuple
    cols: tuple

    @classmethod
    def build(cls, x: np.ndarray, y: np.ndarray, scale: float | None = None) -> "Layers":
        """The layers of ``x`` and ``y``; ``scale`` given: the cost tables are ``rint(T * scale)`` as int64."""
        X1, x1i = np.unique(x[:, 0], return_inverse=True)
        X2, x2i = np.unique(x[:, 1], return_inverse=True)
        Y1, y1i = np.unique(y[:, 0], return_inverse=True)
        Y2, y2i = np.unique(y[:, 1], return_inverse=True)
        TA = (X1[:, None] - Y1[None, :]) ** 2
        TB = (X2[:, None] - Y2[None, :]) ** 2
        if scale is not None:
            TA, TB = np.rint(TA * scale).astype(np.int64), np.rint(TB * scale).astype(np.int64)
        return cls(len(x), len(y), len(Y1), len(X2), x1i, x2i, y1i, y2i, TA, TB,
                   _groups(x2i, len(X2)), _groups(y1i, len(Y1)))

    @property
    def nodes(self) -> int:
        """Nodes of the graph: ``n`` sources, ``K1 K2`` intermediate, ``m`` targets (in that order)."""
        return self.n + self.K1 * self.K2 + self.m

    @property
    def arcs(self) -> int:
        """Arcs of the full graph, ``n K1 + m K2``."""
        return self.n * self.K1 + self.m * self.K2


def max_cost(x: np.ndarray, y: np.ndarray) -> float:
    """The largest arc cost of the layers of ``x`` and ``y`` (per axis, so at most the largest pair cost)."""
    d1 = max(abs(x[:, 0].max() - y[:, 0].min()), abs(y[:, 0].max() - x[:, 0].min()))
    d2 = max(abs(x[:, 1].max() - y[:, 1].min()), abs(y[:, 1].max() - x[:, 1].min()))
    return float(max(d1, d2) ** 2)


def _groups(idx: np.ndarray, k: int) -> tuple:
    """For each value ``0..k-1`` of ``idx``, the positions holding it (ascending)."""
    order = np.argsort(idx, kind="stable")
    bounds = np.searchsorted(idx[order], np.arange(k + 1))
    return tuple(order[bounds[g]:bounds[g + 1]] for g in range(k))


def layer_arcs(L: Layers, keys_a: np.ndarray, keys_b: np.ndarray):
    """``(starts, ends, costs)`` of the arcs ``keys_a`` (``i K1 + k1``: ``x_i -> (k1, x2i[i])``) and ``keys_b``
    (``j K2 + k2``: ``(y1i[j], k2) -> y_j``), ordered by (start, end) as LEMON's graph wants, and the
    order of ``keys_b`` in it (the arcs of ``keys_a`` come first, in their sorted order)."""
    i, k1 = np.divmod(keys_a, L.K1)
    j, k2 = np.divmod(keys_b, L.K2)
    z0 = L.n
    sa, ea = i, z0 + k1 * L.K2 + L.x2i[i]
    sb, eb = z0 + L.y1i[j] * L.K2 + k2, z0 + L.K1 * L.K2 + j
    ob = np.lexsort((eb, sb))
    starts = np.concatenate([sa, sb[ob]]).astype(np.int64)
    ends = np.concatenate([ea, eb[ob]]).astype(np.int64)
    costs = np.concatenate([L.TA[L.x1i[i], k1], L.TB[k2, L.y2i[j]][ob]])
    return starts, ends, costs, ob


def row_min(L: Layers, pix: np.ndarray):
    """``hi[k2, k1] = min over x_i in row k2 of (TA[x1i[i], k1] + pix[i])`` and the ``i`` attaining it: the
    largest potential of node ``(k1, k2)`` under which every arc into it has a non-negative reduced cost."""
    hi = np.empty((L.K2, L.K1), dtype=np.result_type(L.TA, pix))
    arg = np.empty((L.K2, L.K1), dtype=np.int64)
    ar = np.arange(L.K1)
    for k2, r in enumerate(L.rows):
        sub = L.TA[L.x1i[r]] + pix[r, None]
        at = sub.argmin(axis=0)
        hi[k2], arg[k2] = sub[at, ar], r[at]
    return hi, arg


def col_max(L: Layers, piy: np.ndarray):
    """``lo[k1, k2] = max over y_j in column k1 of (piy[j] - TB[k2, y2i[j]])`` and the ``j`` attaining it: the
    smallest potential of node ``(k1, k2)`` under which every arc out of it has a non-negative reduced cost."""
    lo = np.empty((L.K1, L.K2), dtype=np.result_type(L.TB, piy))
    arg = np.empty((L.K1, L.K2), dtype=np.int64)
    ar = np.arange(L.K2)
    for k1, c in enumerate(L.cols):
        sub = piy[c, None] - L.TB[:, L.y2i[c]].T
        at = sub.argmax(axis=0)
        lo[k1], arg[k1] = sub[at, ar], c[at]
    return lo, arg


def tight_y(L: Layers, hi: np.ndarray) -> np.ndarray:
    """The largest ``pi_y`` feasible with ``hi`` (:func:`row_min`): ``min over k2 of (TB[k2, y2i[j]] +
    hi[k2, y1i[j]])`` (the c-transform of ``pi_x``, computed along the two axes in turn)."""
    return (L.TB[:, L.y2i] + hi[:, L.y1i]).min(axis=0)


def tight_x(L: Layers, lo: np.ndarray) -> np.ndarray:
    """The smallest ``pi_x`` feasible with ``lo`` (:func:`col_max`): ``max over k1 of (lo[k1, x2i[i]] -
    TA[x1i[i], k1])``."""
    return (lo[:, L.x2i] - L.TA[L.x1i].T).max(axis=0)


def violated_arcs(L: Layers, hi: np.ndarray, piy: np.ndarray, per_y: int) -> tuple[np.ndarray, int]:
    """Keys of the arcs ``z -> y_j`` of negative reduced cost ``TB + hi - piy`` (at most the ``per_y`` most
    negative of each ``y_j``), and how many arcs are negative in all. None: ``(pi_x, pi_y)`` is feasible for
    every pair (the module docstring)."""
    red = L.TB[:, L.y2i].T + hi[:, L.y1i].T - piy[:, None]  # (m, K2)
    count = int((red < 0).sum())
    if count == 0:
        return np.empty(0, np.int64), 0
    return _smallest(red, per_y, negative=True), count


def smallest_arcs(L: Layers, pix: np.ndarray, piy: np.ndarray, k: int):
    """Keys ``(keys_a, keys_b)`` of the ``k`` arcs of smallest reduced cost out of every ``x``, into every ``y``,
    and into and out of every middle node ``z``, closed into paths (an arc into ``z`` with the best arc out of
    ``z``, and the converse)."""
    hi, arg_in = row_min(L, pix)
    red_a = L.TA[L.x1i] + pix[:, None] - hi[L.x2i]  # (n, K1), >= 0
    red_b = L.TB[:, L.y2i].T + hi[:, L.y1i].T - piy[:, None]  # (m, K2)
    ka = np.concatenate([_smallest(red_a, k), _per_middle(red_a, L.rows, L.K1, k)])
    kb = np.concatenate([_smallest(red_b, k), _per_middle(red_b, L.cols, L.K2, k)])
    return close_paths(L, ka, kb, hi, arg_in, piy)


def _per_middle(red: np.ndarray, groups: tuple, width: int, k: int) -> np.ndarray:
    """Keys ``point * width + col`` of the ``k`` smallest entries of each column of ``red`` within each group of
    points (the arcs of one middle node: into ``(k1, k2)`` from the x of row ``k2``, or out of it to the y of
    column ``k1``)."""
    out = []
    for g in groups:
        if len(g) == 0:
            continue
        sub = red[g]
        kk = min(k, len(g))
        top = np.argpartition(sub, kk - 1, axis=0)[:kk] if kk < len(g) else np.tile(np.arange(len(g))[:, None], (1, width))
        out.append((g[top] * width + np.arange(width)[None, :]).ravel())
    return np.concatenate(out) if out else np.empty(0, np.int64)


def close_paths(L: Layers, keys_a, keys_b, hi, arg_in, piy):
    """``keys_a`` and ``keys_b`` with, for every arc ``z -> y`` the best arc into ``z`` (``arg_in`` of
    :func:`row_min`), and for every arc ``x -> z`` the best arc out of ``z`` (the ``y`` of :func:`col_max`
    under the potentials ``hi``, ``piy``)."""
    j, k2 = np.divmod(keys_b, L.K2)
    k1 = L.y1i[j]
    keys_a = np.concatenate([keys_a, arg_in[k2, k1] * L.K1 + k1])
    i, a1 = np.divmod(keys_a, L.K1)
    _, arg_out = col_max(L, piy)
    keys_b = np.concatenate([keys_b, arg_out[a1, L.x2i[i]] * L.K2 + L.x2i[i]])
    return np.unique(keys_a), np.unique(keys_b)


def _smallest(red: np.ndarray, k: int, negative: bool = False) -> np.ndarray:
    """Keys ``row * red.shape[1] + col`` of the ``k`` smallest entries of each row (``negative``: of those
    below 0 only)."""
    rows, width = red.shape
    k = min(k, width)
    cols = np.argpartition(red, k - 1, axis=1)[:, :k] if k < width else np.tile(np.arange(width), (rows, 1))
    keys = (np.arange(rows)[:, None] * width + cols).ravel()
    if negative:
        keys = keys[red.ravel()[keys] < 0]
    return keys


def plan_from_flows(L: Layers, keys_a, keys_b, flow_a, flow_b):
    """The transport plan ``(rows, cols, mass)`` of integer flows on the arcs ``keys_a`` and ``keys_b``: at
    each intermediate node the inflows and outflows are paired in order (north-west corner), every path
    ``x -> z -> y`` costing exactly ``c(x, y)``. Flow is conserved at every node, so the cumulative sums,
    taken node after node, meet at each node's boundary."""
    i, k1 = np.divmod(keys_a[flow_a > 0], L.K1)
    fa = flow_a[flow_a > 0]
    za = k1 * L.K2 + L.x2i[i]
    j, k2 = np.divmod(keys_b[flow_b > 0], L.K2)
    fb = flow_b[flow_b > 0]
    zb = L.y1i[j] * L.K2 + k2
    oa, ob = np.argsort(za, kind="stable"), np.argsort(zb, kind="stable")
    ca, cb = np.cumsum(fa[oa]), np.cumsum(fb[ob])
    if ca[-1] != cb[-1]:
        raise ValueError(f"flows are not conserved: {ca[-1]} into the middle layer, {cb[-1]} out of it")
    ends = np.union1d(ca, cb)
    starts = np.concatenate([[0], ends[:-1]])
    ia = oa[np.searchsorted(ca, starts, side="right")]
    ib = ob[np.searchsorted(cb, starts, side="right")]
    return i[ia], j[ib], ends - starts


def coarsen(x: np.ndarray, w: np.ndarray, grid1: np.ndarray, grid2: np.ndarray, factor: int = 2):
    """``x`` (with masses ``w``) binned onto a grid ``factor`` times coarser on each axis: the distinct values
    ``grid1`` / ``grid2`` of each axis (both point sets' union) grouped by ``factor`` in order, each group at
    its mean. Returns ``(points, masses, parent)``: the occupied coarse points, their summed masses, and
    each point's coarse point."""
    g1 = np.searchsorted(grid1, x[:, 0]) // factor
    g2 = np.searchsorted(grid2, x[:, 1]) // factor
    c1 = _group_means(grid1, factor)
    c2 = _group_means(grid2, factor)
    cell = g1 * len(c2) + g2
    cells, parent = np.unique(cell, return_inverse=True)
    mass = np.bincount(parent, weights=w, minlength=len(cells))
    pts = np.column_stack([c1[cells // len(c2)], c2[cells % len(c2)]])
    return pts, mass, parent


def _group_means(values: np.ndarray, factor: int) -> np.ndarray:
    """Means of ``values`` taken ``factor`` at a time, in order (the last group may be shorter)."""
    g = np.arange(len(values)) // factor
    return np.bincount(g, weights=values) / np.bincount(g)
