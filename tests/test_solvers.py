"""One contract suite over every available per-step solver (like scipy's LinprogCommonTests)."""

import numpy as np
import pytest

from otbench.registry import get_solver, list_solvers
from otbench.steplp import StepProblem, check_plan

AVAILABLE = [i.name for i in list_solvers() if i.available]
SLOW = {"osqp", "cvxpy-osqp", "cvxpy-scs"}


def instances():
    """A handful of LP (7) instances: random, with zeros, ties, duplicates and barely enough capacity."""
    rng = np.random.default_rng(42)
    out = []
    for n, cap in ((1, 5), (7, 5), (60, 40), (300, 100)):
        d = rng.uniform(0, 50, n)
        w = rng.integers(0, 3 * cap, n)
        out.append(StepProblem(d, w, cap, min(cap, int(np.minimum(w, cap).sum()))))
    d = np.repeat(rng.uniform(0, 10, 10), 3)  # exact distance ties
    out.append(StepProblem(d, np.full(30, 7), 20, 20))
    w = np.zeros(40, np.int64)
    w[[3, 17, 30]] = [4, 4, 2]  # total capacity == mass
    out.append(StepProblem(rng.uniform(0, 5, 40), w, 10, 10))
    out.append(StepProblem(np.zeros(12), np.full(12, 3), 10, 10))  # all on top of the agent
    return [p for p in out if p.mass > 0]


CASES = instances()


@pytest.mark.parametrize("name", AVAILABLE)
@pytest.mark.parametrize("case", range(len(CASES)))
def test_solver_contract(name, case):
    """Every available solver returns a feasible integer plan within its declared tolerance of greedy."""
    p = CASES[case]
    solver = get_solver(name)
    res = solver.solve(p)
    assert res.status == "optimal", res.message
    assert res.indices.dtype.kind == "i" and res.units.dtype.kind == "i"
    assert res.indices.shape == res.units.shape
    assert check_plan(p, res) is None
    opt = get_solver("greedy").solve(p).objective
    scale = p.mass * max(float(np.max(p.distances[p.weights > 0])), 1e-300)
    assert (res.objective - opt) / scale <= solver.tolerance + 1e-12
    assert res.objective == pytest.approx(float(np.dot(res.units, p.distances[res.indices])))
    assert res.solve_time >= 0 and res.compile_time >= 0


@pytest.mark.parametrize("name", AVAILABLE)
def test_solver_reuse_across_sizes(name):
    """A solver instance that keeps a model handles problems of different sizes one after another."""
    solver = get_solver(name)
    for p in (CASES[2], CASES[3], CASES[2]):
        res = solver.solve(p)
        assert res.status == "optimal" and check_plan(p, res) is None


def test_every_solver_metadata_is_literal():
    """Each listed solver states exactness, tolerance and a reason when unavailable."""
    infos = list_solvers()
    names = [i.name for i in infos]
    assert len(names) == len(set(names))
    for i in infos:
        assert isinstance(i.exact, bool)
        assert i.available or i.reason
    expected = {"greedy", "highs", "highs-direct", "clarabel", "osqp", "cvxpy-clarabel"}
    assert expected <= set(names)


def test_unknown_parameter_is_rejected():
    """Passing a parameter a solver does not declare is a ValueError naming the allowed ones."""
    with pytest.raises(ValueError, match="allowed"):
        get_solver("highs", no_such_option=1)
