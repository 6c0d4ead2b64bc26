"""Tests of otbench.certify: scaling, mass-preserving rounding and the dual certificate."""

import numpy as np
import pytest

from otbench.certify import certify, dual_bound, finish, round_to_units, scale_problem
from otbench.registry import get_solver
from otbench.steplp import StepProblem


def problem(seed=0, n=50, cap=40, mass=40, zero_frac=0.3):
    rng = np.random.default_rng(seed)
    d = rng.uniform(0, 100, n)
    w = rng.integers(1, 2 * cap, n)
    w[rng.random(n) < zero_frac] = 0
    return StepProblem(d, w, cap, min(mass, int(np.minimum(w, cap).sum())))


def test_scaled_lp_is_well_scaled():
    """Scaled unknowns have bounds in [0, 1] and costs in [0, 1], over eligible points only."""
    p = problem()
    lp = scale_problem(p)
    assert np.array_equal(lp.index, np.flatnonzero(p.weights > 0))
    assert lp.upper.max() <= 1.0 and lp.upper.min() > 0
    assert lp.cost.max() == pytest.approx(1.0) and lp.cost.min() >= 0


@pytest.mark.parametrize("seed", range(20))
def test_rounding_preserves_mass_and_bounds(seed):
    """Rounding any noisy float answer gives integer units summing exactly to the mass within capacities."""
    p = problem(seed)
    lp = scale_problem(p)
    rng = np.random.default_rng(seed)
    x = rng.dirichlet(np.ones(lp.n)) * rng.uniform(0.9, 1.1)
    idx, units = round_to_units(p, lp, x)
    assert units.sum() == p.mass
    assert np.all(units > 0) and np.all(units <= np.minimum(p.weights[idx], p.cap))
    assert np.all(np.diff(idx) > 0)


def test_rounding_of_the_exact_answer_is_the_greedy_plan():
    """The float image of the greedy plan rounds back to exactly the greedy plan."""
    p = problem(3)
    g = get_solver("greedy").solve(p)
    lp = scale_problem(p)
    x = np.zeros(lp.n)
    x[np.searchsorted(lp.index, g.indices)] = g.units / p.mass
    idx, units = round_to_units(p, lp, x * (1 + 1e-13))
    assert np.array_equal(idx, g.indices) and np.array_equal(units, g.units)


@pytest.mark.parametrize("seed", range(20))
def test_dual_bound_is_a_lower_bound_and_tight_at_greedy(seed):
    """For any threshold the dual is below the optimum, and at greedy's threshold it equals it."""
    p = problem(seed)
    g = get_solver("greedy").solve(p)
    for tau in np.linspace(0, 120, 25):
        assert dual_bound(p, tau) <= g.objective + 1e-9
    c = certify(p, g.indices, g.units)
    assert c.feasible and c.gap <= 1e-14
    assert c.dual == pytest.approx(g.objective, rel=1e-12, abs=1e-12)


def test_certificate_flags_a_suboptimal_plan():
    """Moving one unit from the nearest point to the farthest gives a positive gap."""
    d = np.array([1.0, 2.0, 50.0])
    p = StepProblem(d, np.array([10, 10, 10]), 10, 10)
    good = certify(p, np.array([0]), np.array([10]))
    bad = certify(p, np.array([0, 2]), np.array([9, 1]))
    assert good.gap == 0.0
    # gap = sum over nearer points of unused capacity x (tau - d): (1 x 49 + 10 x 48) / (m * d_scale)
    assert bad.feasible and bad.gap == pytest.approx((1 * 49 + 10 * 48) / (10 * 50))


def test_finish_refuses_infeasible_and_suboptimal_answers():
    """finish marks an answer violating the constraints or beyond the tolerance as failed, never optimal."""
    d = np.array([1.0, 2.0, 50.0])
    p = StepProblem(d, np.array([10, 10, 10]), 10, 10)
    lp = scale_problem(p)
    over = finish(p, lp, np.array([1.0, 0.5, 0.0]), status="optimal", message="", tolerance=1e-9)
    assert over.status == "failed" and "violates" in over.message
    sub = finish(p, lp, np.array([0.5, 0.0, 0.5]), status="optimal", message="", tolerance=1e-9)
    assert sub.status == "failed" and "dual gap" in sub.message
    ok = finish(p, lp, np.array([1.0, 0.0, 0.0]), status="optimal", message="", tolerance=1e-9)
    assert ok.status == "optimal" and ok.units.tolist() == [10]
    none = finish(p, lp, None, status="timeout", message="time limit", tolerance=1e-9)
    assert none.status == "timeout" and none.indices.size == 0
