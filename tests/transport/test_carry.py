"""Intervals carried from one exact solve to the next problem of a sequence must contain its exact W."""

from __future__ import annotations

import math

import numpy as np
import ot
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from otbench.transport import solve
from otbench.transport.carry import CarriedCertificate
from otbench.transport.problem import TransportProblem


def _problem(x, a, y, cost="euclidean"):
    return TransportProblem(x, a / a.sum(), y, np.full(len(y), 1.0 / len(y)), cost=cost)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31), st.integers(1, 4), st.integers(0, 3), st.booleans(),
       st.sampled_from(["euclidean", "sqeuclidean"]))
def test_carried_interval_contains_the_next_exact_w(seed, moved, added, remass, cost):
    """After rows move, rows are appended and masses change, the carried interval still holds the exact W (W1 or
    W2^2)."""
    rng = np.random.default_rng(seed)
    y = rng.uniform(0, 100, size=(30, 2))
    x = rng.uniform(0, 100, size=(8, 2))
    a = rng.uniform(0.1, 1, size=8)
    first = _problem(x, a, y, cost)
    res = solve(first, "emd")
    carried = CarriedCertificate()
    carried.keep(first, res.plan, res.potentials[1])
    x2 = np.vstack([x, rng.uniform(0, 100, size=(added, 2))])
    x2[:moved] += rng.normal(0, 5, size=(moved, 2))
    a2 = np.concatenate([a, rng.uniform(0.1, 1, size=added)])
    if remass:
        a2 = a2 * rng.uniform(0.5, 1.5, size=len(a2))
    second = _problem(x2, a2, y, cost)
    lower, upper = carried.interval(second)
    exact = float(ot.emd2(second.a, second.b, second.cost_matrix()))
    assert lower <= exact * (1 + 1e-9) + 1e-9
    assert upper >= exact * (1 - 1e-9) - 1e-9


def test_interval_is_unbounded_before_any_solve_and_exact_for_the_same_problem():
    """Nothing carried gives (-inf, inf); the solved problem itself gets back its W to rounding."""
    rng = np.random.default_rng(0)
    p = _problem(rng.uniform(size=(5, 2)), np.ones(5), rng.uniform(size=(7, 2)))
    carried = CarriedCertificate()
    assert carried.interval(p) == (-math.inf, math.inf) and carried.plan_init(p) is None
    res = solve(p, "emd")
    carried.keep(p, res.plan, res.potentials[1])
    lower, upper = carried.interval(p)
    assert lower == pytest.approx(res.value, rel=1e-9) and upper == pytest.approx(res.value, rel=1e-9)


def test_moving_the_heavy_row_keeps_the_interval_narrow():
    """One heavy row moving a little (the literal reading's unspent mass) leaves an interval within 1 % of W."""
    rng = np.random.default_rng(1)
    y = rng.uniform(0, 1000, size=(200, 2))
    x = np.vstack([[500.0, 500.0], rng.uniform(0, 1000, size=(20, 2))])
    a = np.concatenate([[0.8], np.full(20, 0.01)])
    p = _problem(x, a, y)
    res = solve(p, "emd")
    carried = CarriedCertificate()
    carried.keep(p, res.plan, res.potentials[1])
    x2 = x.copy()
    x2[0] += (6.0, 8.0)
    q = _problem(x2, a, y)
    lower, upper = carried.interval(q)
    assert (upper - lower) <= 0.01 * upper
