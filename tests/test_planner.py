"""Tests of otbench.planner: eq. (4) path costs and the eq. (5) choice against brute force."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from otbench.planner import best_path, path_costs, permutations
from strategies import candidate_sets


def brute_cost(origin, points, weights, order) -> float:
    """Eq. (4) by a plain loop: each leg's length divided by the weight of the point it arrives at."""
    total = 0.0
    here = (float(origin[0]), float(origin[1]))
    for i in order:
        there = (float(points[i][0]), float(points[i][1]))
        total += math.dist(here, there) / float(weights[i])
        here = there
    return total


def close(a: float, b: float) -> bool:
    """Equal up to floating rounding of a few legs."""
    return math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-12)


@pytest.mark.parametrize("c", range(1, 7))
def test_permutations_are_lexicographic(c):
    """permutations(c) lists every ordering of range(c) once, in itertools (lexicographic) order."""
    got = permutations(c)
    assert [tuple(p) for p in got.tolist()] == list(itertools.permutations(range(c)))
    assert not got.flags.writeable


@given(candidate_sets(max_c=5))
def test_path_costs_equal_brute_force(cand):
    """Every ordering's cost equals eq. (4) evaluated by a plain loop."""
    origin, points, weights = cand
    costs = path_costs(origin, points, weights)
    orders = list(itertools.permutations(range(len(points))))
    assert costs.shape == (len(orders),)
    for cost, order in zip(costs, orders):
        assert close(float(cost), brute_cost(origin, points, weights, order))


@given(candidate_sets(max_c=5))
def test_best_path_is_optimal(cand):
    """The chosen ordering's cost is the minimum over all orderings computed by brute force."""
    origin, points, weights = cand
    choice = best_path(origin, points, weights)
    orders = list(itertools.permutations(range(len(points))))
    brute = min(brute_cost(origin, points, weights, o) for o in orders)
    assert sorted(choice.order) == list(range(len(points)))
    assert close(choice.cost, brute)
    assert close(brute_cost(origin, points, weights, choice.order), brute)
    assert choice.n_paths == math.factorial(len(points))


@given(candidate_sets(max_c=5))
def test_best_path_ties_go_to_the_lexicographically_first(cand):
    """Among orderings of bit-equal cost the lexicographically first one is chosen."""
    origin, points, weights = cand
    costs = path_costs(origin, points, weights)
    orders = list(itertools.permutations(range(len(points))))
    first_min = next(o for o, c in zip(orders, costs) if c == costs.min())
    assert best_path(origin, points, weights).order == first_min


@given(candidate_sets(max_c=5))
def test_identical_candidates_are_visited_in_index_order(cand):
    """Candidates with the same position and weight (exact ties) appear in increasing index order."""
    origin, points, weights = cand
    order = best_path(origin, points, weights).order
    rank = {i: r for r, i in enumerate(order)}
    for a, b in itertools.combinations(range(len(points)), 2):
        if np.array_equal(points[a], points[b]) and weights[a] == weights[b]:
            assert rank[a] < rank[b]


def test_mirror_symmetric_tie():
    """Two mirror-image candidates of equal weight tie exactly; the first (index 0) is the goal."""
    origin = np.array([0.0, 0.0])
    points = np.array([[3.0, 4.0], [-3.0, -4.0]])
    weights = np.array([2, 2])
    choice = best_path(origin, points, weights)
    assert choice.order == (0, 1)
    assert choice.cost == 5.0 / 2 + 10.0 / 2


def test_heavier_point_wins_over_nearer_one():
    """Dividing by the arrival weight can make a farther, heavier point the goal."""
    origin = np.array([0.0, 0.0])
    points = np.array([[3.0, 0.0], [2.9, 1.0]])  # point 1 is farther (3.06 > 3) but 1000 times heavier
    weights = np.array([1, 1000])
    # (0, 1): 3/1 + 1.005/1000 ~ 3.001 ; (1, 0): 3.06/1000 + 1.005/1 ~ 1.008
    assert best_path(origin, points, weights).order == (1, 0)
    # with equal weights the nearer point is the goal again
    assert best_path(origin, points, np.array([7, 7])).order == (0, 1)


def test_single_candidate():
    """One candidate is its own path, with cost distance / weight."""
    choice = best_path(np.array([0.0, 0.0]), np.array([[6.0, 8.0]]), np.array([4]))
    assert (choice.order, choice.cost, choice.n_paths) == ((0,), 2.5, 1)


def test_no_candidate_is_refused():
    """best_path with no candidate raises ValueError."""
    with pytest.raises(ValueError):
        best_path(np.array([0.0, 0.0]), np.empty((0, 2)), np.empty(0, np.int64))


@given(candidate_sets(max_c=4), st.integers(2, 1000))
def test_scaling_weights_keeps_the_choice(cand, factor):
    """Scaling all weights by a constant (units versus masses) leaves the chosen ordering optimal."""
    origin, points, weights = cand
    order = best_path(origin, points, weights * factor).order
    orders = list(itertools.permutations(range(len(points))))
    brute = min(brute_cost(origin, points, weights, o) for o in orders)
    assert math.isclose(brute_cost(origin, points, weights, order), brute, rel_tol=1e-9, abs_tol=1e-12)
