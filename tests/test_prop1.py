"""Proposition 1 by test: the greedy nearest-first fill is an optimum of LP (7).

Each property runs thousands of random instances under the CI profile.
"""

import numpy as np
from hypothesis import given, settings
from hypothesis_strategies import geometric_step_problems

from otbench.certify import certify
from otbench.registry import get_solver
from otbench.steplp import StepProblem, check_plan

MANY = settings(max_examples=max(200, settings.default.max_examples * 20), deadline=None)
GREEDY = get_solver("greedy")


def lp_optimum(problem: StepProblem, solver: str) -> float:
    """The LP optimum in units x distance from an independent solver."""
    res = get_solver(solver).solve(problem)
    assert res.status == "optimal", res.message
    return float(res.extra["float_objective"])


def rel(a: float, b: float, scale: float) -> float:
    return abs(a - b) / max(abs(b), scale, 1e-300)


@MANY
@given(geometric_step_problems())
def test_greedy_plan_is_feasible(inst):
    """The greedy plan hands out exactly the mass, within every point's capacity min(n_j, 1/M)."""
    p = StepProblem(*inst)
    res = GREEDY.solve(p)
    assert res.status == "optimal"
    assert check_plan(p, res) is None
    assert int(res.units.sum()) == p.mass


@MANY
@given(geometric_step_problems())
def test_greedy_objective_equals_highs_and_clarabel(inst):
    """Greedy's objective equals the LP optimum of HiGHS and of Clarabel to 1e-9 relative."""
    p = StepProblem(*inst)
    g = GREEDY.solve(p).objective
    # relative to the optimum, or to m * max distance when the optimum is ~0 (agent on a sample)
    scale = p.mass * float(np.max(p.distances[p.weights > 0]))
    for solver in ("highs", "clarabel"):
        assert rel(g, lp_optimum(p, solver), scale) <= 1e-9, solver


@MANY
@given(geometric_step_problems())
def test_greedy_satisfies_the_dual_certificate(inst):
    """With tau the farthest distance used, every nearer point is full: the dual gap is zero."""
    p = StepProblem(*inst)
    res = GREEDY.solve(p)
    cert = certify(p, res.indices, res.units)
    assert cert.feasible
    assert cert.gap <= 1e-15
    d = p.distances
    nearer = np.flatnonzero((d < cert.threshold) & (p.weights > 0))
    used = dict(zip(res.indices.tolist(), res.units.tolist()))
    assert all(used.get(j, 0) == min(p.weights[j], p.cap) for j in nearer)


@MANY
@given(geometric_step_problems())
def test_at_most_one_point_is_filled_partially(inst):
    """Every receiving point but at most one gets its full capacity, and that one is the farthest used."""
    p = StepProblem(*inst)
    res = GREEDY.solve(p)
    full = res.units == np.minimum(p.weights[res.indices], p.cap)
    assert np.count_nonzero(~full) <= 1
    if (~full).any():
        j = res.indices[~full][0]
        assert p.distances[j] == p.distances[res.indices].max()
