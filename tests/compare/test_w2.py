"""Tests of otbench.compare.w2: the certified squared-cost W2 (a call of the transport layer) against the dense
network simplex, and against the values of the loop it replaced."""

from __future__ import annotations

import math

import numpy as np
import ot
import pytest

from otbench.compare.w2 import w2_shortlist


def _dense_w2(x, a, y, b):
    """W2 by POT's dense network simplex on the full squared-distance matrix (an independent solve)."""
    return math.sqrt(ot.emd2(a, b, ot.dist(x, y, metric="sqeuclidean"), numItermax=10_000_000))


@pytest.mark.parametrize("n, m, seed", [(1, 7, 0), (30, 25, 1), (400, 150, 2)])
def test_w2_equals_the_dense_simplex_to_1e_9(n, m, seed):
    """Weighted points against uniform samples: the shortlist value equals the dense optimum to 1e-9
    relative, and its certified interval holds it."""
    rng = np.random.default_rng(seed)
    x, y = rng.uniform(0, 1000, (n, 2)), rng.normal(500, 150, (m, 2))
    a = rng.integers(1, 6, n).astype(float)
    a /= a.sum()
    b = np.full(m, 1 / m)
    ref = _dense_w2(x, a, y, b)
    r = w2_shortlist(x, a, y, b, k=3)
    assert math.isclose(r.distance, ref, rel_tol=1e-9)
    assert r.lower <= ref ** 2 * (1 + 1e-9) and r.upper >= ref ** 2 * (1 - 1e-9)


def test_far_clouds_need_several_rounds_and_extra_arcs_change_nothing():
    """Points far from the samples make the kNN shortlist (cells=0) wrong at first (rounds > 1); seeding
    it with every arc gives one round and the same value."""
    rng = np.random.default_rng(3)
    x, y = rng.uniform(0, 100, (120, 2)), rng.uniform(900, 1000, (80, 2))
    a, b = np.full(120, 1 / 120), np.full(80, 1 / 80)
    cold = w2_shortlist(x, a, y, b, k=2, add_per_row=1, cells=0)
    ii, jj = np.meshgrid(np.arange(120), np.arange(80), indexing="ij")
    warm = w2_shortlist(x, a, y, b, k=2, arcs_init=(ii.ravel(), jj.ravel()), cells=0)
    assert cold.info["rounds"] > 1 and warm.info["rounds"] == 1
    assert math.isclose(cold.distance, warm.distance, rel_tol=1e-9)
    assert math.isclose(cold.distance, _dense_w2(x, a, y, b), rel_tol=1e-9)


@pytest.mark.parametrize("cells", [None, 1, 5, 60])
def test_coarse_seeded_w2_equals_the_dense_simplex_on_far_weighted_clouds(cells):
    """The coarse squared-cost plan's arcs as the first shortlist (any grid, automatic included): on far,
    weighted clouds the value equals the dense optimum to 1e-9 relative and the interval holds it."""
    rng = np.random.default_rng(4)
    x, y = rng.uniform(0, 300, (500, 2)), rng.normal(900, 60, (160, 2))
    a = rng.integers(1, 9, 500).astype(float)
    a /= a.sum()
    b = np.full(160, 1 / 160)
    ref = _dense_w2(x, a, y, b)
    r = w2_shortlist(x, a, y, b, cells=cells)
    assert math.isclose(r.distance, ref, rel_tol=1e-9)
    assert r.lower <= ref ** 2 * (1 + 1e-9) and r.upper >= ref ** 2 * (1 - 1e-9)


@pytest.mark.parametrize("cells", [-1, 10_001, 2.5, True])
def test_bad_cells_are_refused(cells):
    """A coarse grid size out of [0, 10000] or not an integer is a ValueError naming cells."""
    x, y = np.zeros((2, 2)), np.ones((3, 2))
    with pytest.raises(ValueError, match="cells"):
        w2_shortlist(x, np.full(2, 0.5), y, np.full(3, 1 / 3), cells=cells)


def test_bad_masses_are_refused():
    """A zero mass or mismatched shapes are a ValueError naming the masses / shapes."""
    x, y = np.zeros((2, 2)), np.ones((3, 2))
    with pytest.raises(ValueError, match="masses"):
        w2_shortlist(x, np.array([1.0, 0.0]), y, np.full(3, 1 / 3))
    with pytest.raises(ValueError, match="shape|\\(n, 2\\)"):
        w2_shortlist(x, np.ones(3), y, np.full(3, 1 / 3))


#: ``w2_shortlist`` of the loop this module was before it called the transport layer (main at 279827b, recorded
#: before the change): seed, n, m, cells, W2 (its ``sqrt(upper)``), lower and upper on W2².
OLD_VALUES = [
    (0, 40, 30, None, 1.681382387648668, 2.827046733495075, 2.8270467334951355),
    (1, 60, 50, 0, 1.5678798596929382, 2.4582472544306624, 2.458247254430747),
    (2, 120, 80, None, 1.4867112999174712, 2.2103104893021035, 2.210310489302297),
    (3, 200, 150, 5, 1.3797354798562853, 1.903669994373823, 1.903669994374254),
    (4, 35, 35, 0, 1.377729130116596, 1.8981375559717533, 1.8981375559718319),
]


@pytest.mark.parametrize("seed, n, m, cells, w2, lower, upper", OLD_VALUES)
def test_values_of_the_replaced_loop_are_reproduced(seed, n, m, cells, w2, lower, upper):
    """The layer's W2 equals the old loop's on fixed weighted clouds to 1e-9 relative, and both certified
    intervals on W2² overlap (each holds the exact value)."""
    rng = np.random.default_rng(seed)
    x, y = rng.random((n, 2)), rng.random((m, 2)) * 2 + 0.5
    a, b = rng.random(n) + 0.1, rng.random(m) + 0.1
    r = w2_shortlist(x, a / a.sum(), y, b / b.sum(), cells=cells)
    assert r.quantity == "W2^2" and r.status == "optimal"
    assert math.isclose(r.distance, w2, rel_tol=1e-9)
    assert r.lower <= upper and lower <= r.upper
