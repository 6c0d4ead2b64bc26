"""Tests of otbench.transport.coarse: the coarse plan's arcs against the exact plan they should lead to."""

from __future__ import annotations

import numpy as np
import pytest

from otbench.transport.coarse import cell_members, multiscale_arcs
from otbench.transport.problem import TransportProblem


def _problem(seed=0, n=300, m=120):
    rng = np.random.default_rng(seed)
    x, y = rng.uniform(0, 10, (n, 2)), rng.normal(5, 2, (m, 2))
    return TransportProblem(x, np.full(n, 1 / n), y, np.full(m, 1 / m))


def test_one_cell_a_side_gives_every_pair():
    """With one cell per side the coarse plan connects the two cells: every (i, j) pair is an arc, once."""
    p = _problem(n=40, m=30)
    keys = multiscale_arcs(p, 1, 10**6, power=2)
    assert np.array_equal(np.sort(keys), np.arange(40 * 30))


@pytest.mark.parametrize("power", [1, 2])
def test_arcs_are_in_range_distinct_and_reach_every_row(power):
    """On a fine enough grid the arcs are valid keys i * m + j, none twice, and every source point and every
    target point has at least one (the coarse plan ships every cell's mass)."""
    p = _problem(seed=power)
    keys = multiscale_arcs(p, 40, 10**6, power=power)
    i, j = np.divmod(keys, p.m)
    assert len(np.unique(keys)) == len(keys) and keys.min() >= 0 and keys.max() < p.n * p.m
    assert set(i) == set(range(p.n)) and set(j) == set(range(p.m))


def test_squared_and_plain_costs_give_different_coarse_plans():
    """power selects the coarse cost: on clouds where W1 and W2 plans differ, the arc sets differ (a check
    that the exponent reaches the coarse solve), and the cap on arcs is kept."""
    rng = np.random.default_rng(5)
    x = np.concatenate([rng.normal(0, 0.3, (100, 2)), rng.normal([6, 0], 0.3, (100, 2))])
    y = np.concatenate([rng.normal([3, 0], 0.3, (50, 2)), rng.normal([9, 0], 3.0, (150, 2))])
    p = TransportProblem(x, np.full(200, 1 / 200), y, np.full(200, 1 / 200))
    k1, k2 = multiscale_arcs(p, 30, 10**6, power=1), multiscale_arcs(p, 30, 10**6, power=2)
    assert set(k1.tolist()) != set(k2.tolist())
    assert len(multiscale_arcs(p, 30, 500, power=2)) <= 500


def test_cell_members_lists_each_cells_points():
    """cell_members: order[start[c]:start[c + 1]] are exactly the points labelled c."""
    lab = np.array([2, 0, 1, 2, 0, 2])
    order, start = cell_members(lab, 3)
    for c in range(3):
        assert sorted(order[start[c]:start[c + 1]].tolist()) == np.flatnonzero(lab == c).tolist()


def test_a_bad_power_is_refused():
    """power other than 1 or 2 is a ValueError naming power."""
    with pytest.raises(ValueError, match="power"):
        multiscale_arcs(_problem(), 10, 1000, power=3)
