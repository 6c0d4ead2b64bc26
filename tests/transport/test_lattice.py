"""The three-layer graph of the squared cost and its separable dual check (otbench/transport/lattice.py)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from otbench.transport.lattice import (Layers, close_paths, coarsen, col_max, layer_arcs, plan_from_flows, row_min,
                                       smallest_arcs, tight_x, tight_y, violated_arcs)

FEW = settings(max_examples=40, deadline=None)


def _points(seed: int, n: int, m: int, side: int, scattered: bool):
    rng = np.random.default_rng(seed)
    if scattered:
        return rng.random((n, 2)) * side, rng.random((m, 2)) * side
    return rng.integers(0, side, (n, 2)).astype(float), rng.integers(0, side, (m, 2)).astype(float)


def _dense(x, y):
    return ((x[:, None, :] - y[None, :, :]) ** 2).sum(-1)


@FEW
@given(st.integers(0, 2**32 - 1), st.integers(1, 9), st.integers(1, 9), st.booleans())
def test_every_pair_is_one_path_whose_cost_is_the_squared_distance(seed, n, m, scattered):
    """The cheapest x -> z -> y path of the graph costs exactly |x - y|^2 for every pair (integer grids and
    scattered points)."""
    x, y = _points(seed, n, m, 5, scattered)
    L = Layers.build(x, y)
    ka, kb = np.arange(L.n * L.K1), np.arange(L.m * L.K2)
    starts, ends, costs, _ = layer_arcs(L, ka, kb)
    into = {(s, e): c for s, e, c in zip(starts, ends, costs)}
    z0, y0 = L.n, L.n + L.K1 * L.K2
    for i in range(n):
        for j in range(m):
            paths = [into[(i, z)] + into[(z, y0 + j)] for z in range(z0, y0) if (i, z) in into and (z, y0 + j) in into]
            assert min(paths) == _dense(x, y)[i, j]


def test_arcs_come_sorted_by_start_then_end():
    """layer_arcs orders the arcs by (start, end), the order LEMON's graph requires."""
    x, y = _points(3, 30, 25, 6, False)
    L = Layers.build(x, y)
    starts, ends, _, _ = layer_arcs(L, np.arange(L.n * L.K1), np.arange(L.m * L.K2))
    order = np.lexsort((ends, starts))
    assert np.array_equal(order, np.arange(len(starts)))


@FEW
@given(st.integers(0, 2**32 - 1), st.booleans(), st.booleans())
def test_separable_check_and_c_transforms_match_the_dense_ones(seed, scattered, integer):
    """tight_y / tight_x are the dense c-transforms, and violated_arcs finds a violation exactly when some pair
    has pi_y - pi_x > c (integer potentials: exact)."""
    x, y = _points(seed, 12, 10, 5, scattered and not integer)
    rng = np.random.default_rng(seed)
    L = Layers.build(x, y, scale=1.0 if integer else None)
    C = _dense(x, y)
    pix = rng.integers(-20, 20, L.n) if integer else rng.normal(0, 5, L.n)
    hi, _ = row_min(L, pix)
    assert np.allclose(tight_y(L, hi), (C + pix[:, None]).min(axis=0))
    piy = rng.integers(-20, 40, L.m) if integer else rng.normal(0, 5, L.m)
    lo, _ = col_max(L, piy)
    assert np.allclose(tight_x(L, lo), (piy[None, :] - C).max(axis=1))
    keys, count = violated_arcs(L, hi, piy, per_y=3)
    bad = int(((piy[None, :] - pix[:, None]) > C).any())
    assert (count > 0) == bool(bad)
    assert (len(keys) > 0) == bool(bad)


def test_selected_arcs_are_closed_into_paths():
    """smallest_arcs gives every x its k cheapest arcs and every used middle node an arc in and an arc out."""
    x, y = _points(5, 40, 40, 8, False)
    L = Layers.build(x, y, scale=1.0)
    rng = np.random.default_rng(0)
    piy = rng.integers(0, 30, L.m)
    lo, _ = col_max(L, piy)
    pix = tight_x(L, lo)
    hi, _ = row_min(L, pix)
    ka, kb = smallest_arcs(L, pix, tight_y(L, hi), k=2)
    i, k1 = np.divmod(ka, L.K1)
    j, k2 = np.divmod(kb, L.K2)
    z_in = set((k1 * L.K2 + L.x2i[i]).tolist())
    z_out = set((L.y1i[j] * L.K2 + k2).tolist())
    assert z_in == z_out
    assert np.all(np.bincount(i, minlength=L.n) >= 2)


def test_close_paths_adds_the_best_arc_into_each_new_middle_node():
    """close_paths gives an arc z -> y the arc into z of smallest c + pi_x (row_min's argmin)."""
    x, y = _points(9, 20, 20, 6, False)
    L = Layers.build(x, y, scale=1.0)
    pix = np.arange(L.n) % 7
    hi, arg = row_min(L, pix)
    kb = np.array([0])
    ka, _ = close_paths(L, np.empty(0, np.int64), kb, hi, arg, np.zeros(L.m, np.int64))
    k1, k2 = L.y1i[0], 0
    assert arg[k2, k1] * L.K1 + k1 in set(ka.tolist())


@FEW
@given(st.integers(0, 2**32 - 1))
def test_flows_split_into_a_plan_with_the_marginals_and_the_cost(seed):
    """plan_from_flows of flows that route a random plan along its paths gives back a plan with the same
    marginals and the same total cost."""
    x, y = _points(seed, 15, 12, 4, False)
    rng = np.random.default_rng(seed)
    L = Layers.build(x, y, scale=1.0)
    P = rng.integers(0, 3, (L.n, L.m)) * (rng.random((L.n, L.m)) < 0.3)
    P[0, 0] += 1
    fa = np.zeros(L.n * L.K1, np.int64)
    fb = np.zeros(L.m * L.K2, np.int64)
    for i, j in zip(*np.nonzero(P)):
        fa[i * L.K1 + L.y1i[j]] += P[i, j]
        fb[j * L.K2 + L.x2i[i]] += P[i, j]
    rows, cols, mass = plan_from_flows(L, np.arange(L.n * L.K1), np.arange(L.m * L.K2), fa, fb)
    assert np.array_equal(np.bincount(rows, mass, L.n), P.sum(1))
    assert np.array_equal(np.bincount(cols, mass, L.m), P.sum(0))
    assert (mass * _dense(x, y)[rows, cols]).sum() == (P * _dense(x, y)).sum()


def test_unbalanced_flows_are_refused():
    """plan_from_flows names the imbalance instead of returning a wrong plan."""
    L = Layers.build(np.zeros((1, 2)), np.zeros((1, 2)))
    with pytest.raises(ValueError, match="not conserved"):
        plan_from_flows(L, np.array([0]), np.array([0]), np.array([2]), np.array([1]))


def test_coarsen_sums_masses_into_occupied_cells():
    """coarsen keeps the total, maps each point to the cell holding it, and places cells at group means."""
    x = np.array([(i, j) for i in range(5) for j in range(4)], float)
    w = np.arange(1, 21, dtype=float)
    pts, mass, parent = coarsen(x, w, np.arange(5.0), np.arange(4.0))
    assert mass.sum() == w.sum() and len(pts) == 3 * 2
    assert np.array_equal(np.bincount(parent, w), mass)
    assert np.allclose(np.abs(pts[parent] - x).max(axis=0), [0.5, 0.5], atol=0.5)
    assert set(pts[:, 0]) == {0.5, 2.5, 4.0}
