"""Tests of otbench.engine.spatial and the grid kernels: nearest positive points exactly as a full sort finds them."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from otbench.engine.spatial import grid_layout
from hypothesis_strategies import indexed_clouds

kernels = pytest.importorskip("otbench.engine._kernels")
if kernels.load() is None:  # pragma: no cover - numba missing or disabled
    pytest.skip("numba kernels not available here", allow_module_level=True)


def brute_nearest(pts, w, x, y, K):
    """The K positive points of least (hypot distance, index), by a full sort."""
    d = np.hypot(pts[:, 0] - x, pts[:, 1] - y)
    pos = np.flatnonzero(w > 0)
    order = pos[np.lexsort((pos, d[pos]))][:K]
    return order, d[order]


def query(grid, slots, live, pts, w, x, y, K, r_empty=0.0):
    bi, bd = np.empty(K, np.int64), np.empty(K)
    c = kernels.grid_nearest(pts, x, y, w, slots, live, grid.cell_start, grid.x0, grid.y0, grid.cs,
                             grid.gx, grid.gy, grid.slack, r_empty, bi, bd)
    return bi[:c], bd[:c]


@given(indexed_clouds())
def test_layout_lists_every_point_once_in_its_cell(cloud):
    """Every point appears exactly once, in the cell its coordinates fall in, and the grid has O(N) cells."""
    pts, _, _ = cloud
    g = grid_layout(pts)
    assert sorted(g.order.tolist()) == list(range(len(pts)))
    assert g.gx * g.gy <= 4 * len(pts) + 4
    for c in range(g.gx * g.gy):
        for j in g.order[g.cell_start[c]: g.cell_start[c + 1]]:
            ix = min(int((pts[j, 0] - g.x0) / g.cs), g.gx - 1)
            iy = min(int((pts[j, 1] - g.y0) / g.cs), g.gy - 1)
            assert iy * g.gx + ix == c


@settings(max_examples=200, deadline=None)
@given(indexed_clouds(), st.sampled_from([1, 3, 11, 50]))
def test_grid_nearest_is_the_full_sort(cloud, K):
    """Queries give the K positive points of least (distance, index), distances bit for bit, as weights drop."""
    pts, w, queries = cloud
    g = grid_layout(pts)
    slots, live = g.order.copy(), g.counts.copy()
    w = w.copy()
    for x, y in queries:
        ref_i, ref_d = brute_nearest(pts, w, x, y, K)
        got_i, got_d = query(g, slots, live, pts, w, x, y, K)
        assert got_i.tolist() == ref_i.tolist()
        assert np.array_equal(got_d, ref_d)
        w[ref_i[:2]] = 0  # the index must drop what a later query meets at zero weight
    assert live.sum() >= np.count_nonzero(w)  # (lazy deletion: never drops a positive point)


@settings(max_examples=200, deadline=None)
@given(indexed_clouds(), st.sampled_from([1, 3, 11]), st.floats(0.0, 1.0))
def test_empty_disc_hint_changes_nothing(cloud, K, shrink):
    """Skipping rings inside a true empty radius (any fraction of the nearest distance) gives the same answer."""
    pts, w, queries = cloud
    g = grid_layout(pts)
    for x, y in queries:
        ref_i, _ = brute_nearest(pts, w, x, y, K)
        if len(ref_i) == 0:
            continue
        d1 = math.hypot(pts[ref_i[0], 0] - x, pts[ref_i[0], 1] - y)
        got_i, _ = query(g, g.order.copy(), g.counts.copy(), pts, w, x, y, K, r_empty=d1 * shrink)
        assert got_i.tolist() == ref_i.tolist()


def test_no_positive_point_gives_an_empty_answer():
    """With every weight zero a query finds nothing (and scans the whole grid without error)."""
    pts = np.random.default_rng(0).uniform(0, 10, (50, 2))
    g = grid_layout(pts)
    got_i, _ = query(g, g.order.copy(), g.counts.copy(), pts, np.zeros(50, np.int64), 5.0, 5.0, 3)
    assert len(got_i) == 0


@settings(max_examples=100, deadline=None)
@given(indexed_clouds(), st.sampled_from([65, 200, 1000]))
def test_grid_nearest_many_is_the_full_sort(cloud, K):
    """The collect-then-sort query for large K gives the full sort's first K points and distances."""
    pts, w, queries = cloud
    g = grid_layout(pts)
    slots, live = g.order.copy(), g.counts.copy()
    for x, y in queries[:3]:
        ref_i, ref_d = brute_nearest(pts, w, x, y, K)
        bi, bd = np.empty(K, np.int64), np.empty(K)
        c = kernels.grid_nearest_many(pts, x, y, w, slots, live, g.cell_start, g.x0, g.y0, g.cs, g.gx, g.gy,
                                      g.slack, bi, bd)
        assert bi[:c].tolist() == ref_i.tolist()
        assert np.array_equal(bd[:c], ref_d)


@settings(max_examples=100, deadline=None)
@given(indexed_clouds(), st.sampled_from([65, 300]))
def test_nearest_positive_for_large_K_is_the_full_sort(cloud, K):
    """The dense kernel's large-K branch (partition, then one sort) gives the full sort's answer, ties by index."""
    pts, w, queries = cloud
    x, y = queries[0]
    d = np.hypot(pts[:, 0] - x, pts[:, 1] - y)
    ref_i, ref_d = brute_nearest(pts, w, x, y, K)
    got_i, got_d, npos = kernels.nearest_positive(d, w, K)
    assert got_i.tolist() == ref_i.tolist() and np.array_equal(got_d, ref_d)
    assert npos == np.count_nonzero(w > 0)
