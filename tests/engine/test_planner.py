"""Tests of otbench.engine.planner: eq. (4) path costs and the eq. (5) choice against brute force."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis_strategies import candidate_sets, extreme_candidate_sets, leg_table_sets, tie_heavy_candidate_sets

from otbench.engine import planner
from otbench.engine.planner import PLANNERS, best_path, leg_tables, path_costs, permutations, resolve_planner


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


# ---------------------------------------------------------------------------
# The exact fast planner ("dp"): the brute force's choice, bit for bit.


def table_brute(first, legs):
    """``(order, cost)`` by brute force over leg tables: every ordering's legs added left to right, ``np.argmin``."""
    c = len(first)
    perms = permutations(c)
    cost = first[perms[:, 0]]
    for j in range(c - 1):
        cost = cost + legs[perms[:, j], perms[:, j + 1]]
    i = int(np.argmin(cost))
    return tuple(int(v) for v in perms[i]), float(cost[i])


def same_float(a: float, b: float) -> bool:
    """Bit-equal floats (NaN equal to NaN)."""
    return a == b or (math.isnan(a) and math.isnan(b))


@pytest.fixture(scope="module")
def maybe_kern():
    """The compiled planner kernels, compiled (or loaded from cache) once; ``None`` without numba."""
    from otbench.engine import _plan_kernels

    k = _plan_kernels.load()
    if k is not None:
        o = np.empty(2, np.int64)
        k.search(np.ones(2), np.ones((2, 2)), o)
        k.best_goal_dp(0.0, 0.0, np.zeros(3), np.ones(3), np.ones(3, np.int64), np.arange(2))
    return k


@pytest.fixture(scope="module")
def kern(maybe_kern):
    """The compiled planner kernels; skip the test without numba."""
    if maybe_kern is None:
        pytest.skip("numba kernels not available here")
    return maybe_kern


def check_dp(origin, points, weights, kern=None):
    """Assert that "dp" (numpy, and the kernel when given) gives brute force's order and cost bit for bit."""
    brute = best_path(origin, points, weights, method="brute")
    dp = best_path(origin, points, weights, method="dp")
    assert dp.order == brute.order
    assert same_float(dp.cost, brute.cost)
    assert dp.n_paths == brute.n_paths == math.factorial(len(points))
    if kern is not None:
        c = len(points)
        Yx, Yy = np.ascontiguousarray(points[:, 0]), np.ascontiguousarray(points[:, 1])
        cands = np.arange(c, dtype=np.int64)
        order = np.empty(c, np.int64)
        cost = kern.best_order_dp(float(origin[0]), float(origin[1]), Yx, Yy, weights, cands, order)
        assert tuple(order.tolist()) == brute.order
        assert same_float(cost, brute.cost)
        assert kern.best_goal_dp(float(origin[0]), float(origin[1]), Yx, Yy, weights, cands) == brute.order[0]
        first, legs = leg_tables(origin, points, weights)
        _, visited = kern.search(first, legs, order)
        if dp.method == "dp":  # (same search, same pruning)
            assert visited == dp.n_visited
    return dp


@given(candidate_sets(max_c=8))
def test_dp_equals_brute_force(cand):
    """On random candidate sets of 1-8 points, "dp" picks brute force's ordering and cost bit for bit."""
    dp = check_dp(*cand)
    assert dp.method == "dp" and dp.n_visited >= len(dp.order)


@given(tie_heavy_candidate_sets(max_c=8))
def test_dp_equals_brute_force_on_ties(cand):
    """With exact ties (grids, mirror images, repeated points, origin on a point) "dp" breaks them as brute force."""
    check_dp(*cand)


@given(tie_heavy_candidate_sets(max_c=8))
def test_kernel_equals_brute_force_on_ties(kern, cand):
    """The compiled dp kernel, the numpy dp and numpy brute force agree bit for bit on tie-heavy sets."""
    check_dp(*cand, kern=kern)


@given(candidate_sets(max_c=8))
def test_kernel_equals_brute_force(kern, cand):
    """The compiled dp kernel, the numpy dp and numpy brute force agree bit for bit on random sets."""
    check_dp(*cand, kern=kern)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # (overflow to inf, 0/0: on purpose)
@given(extreme_candidate_sets())
def test_dp_equals_brute_force_at_extreme_magnitudes(maybe_kern, cand):
    """Near overflow (inf legs, inf sums) and in the subnormal range "dp" still matches brute force bit for bit."""
    check_dp(*cand, kern=maybe_kern)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # (overflow to inf, 0/0: on purpose)
def test_all_costs_infinite_gives_the_first_ordering(maybe_kern):
    """When every ordering costs inf (hypot overflows), both planners pick ordering 0, the identity."""
    origin = np.array([-1.7e308, 0.0])
    points = np.array([[1.7e308, 0.0], [1.7e308, 1.0], [1.0e308, 0.0], [1.7e308, 0.0]])
    weights = np.array([1, 2, 3, 1], dtype=np.int64)
    assert np.isinf(path_costs(origin, points, weights)).all()
    dp = check_dp(origin, points, weights, kern=maybe_kern)
    assert dp.order == (0, 1, 2, 3) and dp.cost == math.inf


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # (overflow to inf, 0/0: on purpose)
@given(leg_table_sets(max_c=7))
def test_search_on_leg_tables_equals_brute_force(maybe_kern, tables):
    """On arbitrary non-negative leg tables (0.1 + 0.2 != 0.3 ties, subnormals, inf) the search is brute force's argmin."""
    first, legs = tables
    want_order, want_cost = table_brute(first, legs)
    order, cost, visited = planner._search_dp(first, legs)
    assert order == want_order and same_float(cost, want_cost)
    if maybe_kern is not None:
        out = np.empty(len(first), np.int64)
        kcost, kvisited = maybe_kern.search(first, legs, out)
        assert tuple(out.tolist()) == want_order and same_float(kcost, want_cost)
        assert kvisited == visited  # (the kernel's search never fell back on full enumeration)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # (overflow to inf, 0/0: on purpose)
@given(leg_table_sets(max_c=7, nan=True))
def test_kernel_with_nan_legs_follows_argmin(kern, tables):
    """With NaN legs the kernel enumerates like np.argmin: the first ordering whose cost is NaN."""
    first, legs = tables
    want_order, want_cost = table_brute(first, legs)
    out = np.empty(len(first), np.int64)
    cost, _ = kern.search(first, legs, out)
    assert tuple(out.tolist()) == want_order and same_float(cost, want_cost)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # (overflow to inf, 0/0: on purpose)
def test_numpy_dp_falls_back_to_brute_force_on_nan():
    """A NaN leg (here 0/0 from a zero weight on a repeated point) makes "dp" return brute force's answer."""
    origin = np.array([0.0, 0.0])
    points = np.array([[1.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    weights = np.array([1, 0, 2])
    brute = best_path(origin, points, weights)
    dp = best_path(origin, points, weights, method="dp")
    assert math.isnan(brute.cost)
    assert dp.method == "brute" and dp.n_visited is None
    assert dp.order == brute.order and math.isnan(dp.cost)


@settings(max_examples=4, deadline=None)
@given(candidate_sets(max_c=10) | tie_heavy_candidate_sets(min_c=9, max_c=10), st.sampled_from([9, 10]))
def test_kernel_equals_full_enumeration_for_nine_and_ten(kern, cand, c):
    """At c = 9 and 10 the dp kernel matches the compiled full enumeration (c! orderings) bit for bit."""
    origin, points, weights = cand
    rng = np.random.default_rng(len(points))
    while len(points) < c:  # pad with more points of the same kind
        k = int(rng.integers(len(points)))
        points = np.vstack([points, points[k] + rng.integers(0, 2, 2)])
        weights = np.append(weights, weights[k])
    points, weights = points[:c], weights[:c]
    first, legs = leg_tables(origin, points, weights)
    want = np.empty(c, np.int64)
    want_cost, n_all = kern._enumerate(first, legs, want)
    assert n_all == sum(math.perm(c, d) for d in range(1, c + 1))
    got = np.empty(c, np.int64)
    cost, visited = kern.search(first, legs, got)
    assert got.tolist() == want.tolist() and same_float(cost, want_cost)
    assert visited < n_all // 1000


@given(candidate_sets(max_c=7))
def test_full_enumeration_kernel_equals_brute_force(kern, cand):
    """The kernel's own full enumeration (the reference at c = 9, 10) is brute force's argmin bit for bit."""
    origin, points, weights = cand
    first, legs = leg_tables(origin, points, weights)
    brute = best_path(origin, points, weights)
    out = np.empty(len(points), np.int64)
    cost, _ = kern._enumerate(first, legs, out)
    assert tuple(out.tolist()) == brute.order and cost == brute.cost


def test_kernel_goal_equals_engine_kernel_on_the_paper_mixture(kern):
    """On the paper's samples, best_goal_dp picks the engine's brute-force goal (_kernels.best_goal) for c = 1..8."""
    import otbench
    from otbench.engine import _kernels

    if _kernels.load() is None:
        pytest.skip("numba kernels not available here")
    sc = otbench.paper_scenario()
    Y = otbench.draw_samples(sc)
    Yx, Yy = np.ascontiguousarray(Y[:, 0]), np.ascontiguousarray(Y[:, 1])
    rng = np.random.default_rng(7)
    weights = rng.integers(1, sc.M + 1, len(Y)).astype(np.int64)
    weights[rng.random(len(Y)) < 0.3] = 1  # (many equal weights)
    for c in range(1, 9):
        perms = permutations(c)
        for _ in range(25):
            x, y = Y[rng.integers(len(Y))] + rng.normal(0.0, 2.0, 2)
            cands = np.argsort(np.hypot(Yx - x, Yy - y), kind="stable")[:c].astype(np.int64)
            assert kern.best_goal_dp(x, y, Yx, Yy, weights, cands) == _kernels.best_goal(
                x, y, Yx, Yy, weights, cands, perms
            )


@pytest.mark.parametrize("c", [1, 5, 8])
def test_identical_points_are_a_straight_dive(maybe_kern, c):
    """c identical points (all c! orderings tie) are resolved by visiting c prefixes: no enumeration of ties."""
    origin = np.array([0.0, 0.0])
    points = np.tile([[3.0, 4.0]], (c, 1))
    weights = np.full(c, 2, dtype=np.int64)
    dp = check_dp(origin, points, weights, kern=maybe_kern)
    assert dp.order == tuple(range(c)) and dp.n_visited == c


def test_single_candidate_dp():
    """One candidate: "dp" gives the order (0,), cost distance / weight, one visited prefix."""
    choice = best_path(np.array([0.0, 0.0]), np.array([[6.0, 8.0]]), np.array([4]), method="dp")
    assert (choice.order, choice.cost, choice.n_paths, choice.n_visited) == ((0,), 2.5, 1, 1)


def test_no_candidate_is_refused_by_dp(maybe_kern):
    """The "dp" planner refuses an empty candidate set with ValueError, in numpy and in the kernel."""
    with pytest.raises(ValueError):
        best_path(np.array([0.0, 0.0]), np.empty((0, 2)), np.empty(0, np.int64), method="dp")
    if maybe_kern is not None:
        with pytest.raises(ValueError):
            maybe_kern.search(np.empty(0), np.empty((0, 0)), np.empty(0, np.int64))


def test_unknown_method_is_refused():
    """best_path names ``method`` and the allowed planners when given an unknown one."""
    with pytest.raises(ValueError, match=r"method.*'brute'.*'dp'.*'fast'"):
        best_path(np.array([0.0, 0.0]), np.array([[1.0, 0.0]]), np.array([1]), method="fast")
    assert PLANNERS == ("brute", "dp")


def test_resolve_planner():
    """resolve_planner keeps an explicit planner, turns "auto" into dp from the measured crossover on, refuses others."""
    for c in range(1, 11):
        for compiled, threshold in ((True, planner.AUTO_DP_MIN_C), (False, planner.AUTO_DP_MIN_C_NUMPY)):
            assert resolve_planner("brute", c, compiled=compiled) == "brute"
            assert resolve_planner("dp", c, compiled=compiled) == "dp"
            assert resolve_planner("auto", c, compiled=compiled) == ("dp" if c >= threshold else "brute")
    assert resolve_planner("auto", 1) == "brute"  # (one ordering: nothing to search)
    assert resolve_planner("auto", 10) == resolve_planner("auto", 10, compiled=False) == "dp"  # (10! orderings)
    with pytest.raises(ValueError, match=r"'auto'.*'brute'.*'dp'.*'exhaustive'"):
        resolve_planner("exhaustive", 3)


def test_kernel_constants_match_the_proof(kern):
    """The kernel's margin and threshold are the planner's (proved there), and 1 - kappa is exact in float64."""
    from fractions import Fraction

    assert kern._KAPPA_UNITS == planner._KAPPA_UNITS and kern._TINY == planner._TINY
    for c in range(1, kern.MAX_C + 1):
        kappa = Fraction(planner._KAPPA_UNITS * (c + 2), 2**53)
        assert kappa >= Fraction(2 * c + 1, 2**53)  # the proof needs (2 r + 1) u for r <= c - 1 legs
        assert Fraction(1.0 - (planner._KAPPA_UNITS * (c + 2)) * 2.0**-53) == 1 - kappa
