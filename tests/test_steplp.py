"""Tests of otbench.steplp (the LP (7) contract and check_plan) and of the greedy solver."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import linprog

from otbench import get_solver
from otbench.steplp import STATUSES, BaseSolver, StepLPResult, StepProblem, check_plan
from hypothesis_strategies import step_problems


def problem(d, w, cap, mass) -> StepProblem:
    """A StepProblem from plain lists."""
    return StepProblem(
        distances=np.asarray(d, dtype=np.float64), weights=np.asarray(w, dtype=np.int64), cap=int(cap), mass=int(mass)
    )


def plan(idx, units) -> StepLPResult:
    """A StepLPResult from plain lists (objective is not checked by check_plan)."""
    return StepLPResult(indices=np.asarray(idx, dtype=np.int64), units=np.asarray(units, dtype=np.int64), objective=0.0)


def linprog_optimum(d, w, cap, mass) -> float:
    """Optimum of LP (7) by scipy's HiGHS: min d.x, sum x = mass, 0 <= x_j <= min(w_j, cap).

    The LP is scaled before HiGHS sees it (x in units of ``mass``, costs in units of
    ``max(d)``), as the NOTES advise, and its tolerances are tightened.
    """
    d = np.asarray(d, float)
    scale_d = float(d.max()) or 1.0
    caps = np.minimum(w, cap).astype(float) / mass
    res = linprog(
        c=d / scale_d,
        A_eq=np.ones((1, len(d))),
        b_eq=[1.0],
        bounds=list(zip(np.zeros(len(d)), caps)),
        method="highs",
        options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
    )
    assert res.status == 0, res.message
    return float(res.fun) * scale_d * mass


def prop1_reference(d, w, cap, mass) -> tuple[list[int], list[int]]:
    """Proposition 1 as a plain loop: nearest positive point first (ties by index), each up to min(w, cap)."""
    order = sorted((j for j in range(len(d)) if w[j] > 0), key=lambda j: (d[j], j))
    left = mass
    given_units = {}
    for j in order:
        if left == 0:
            break
        u = min(int(w[j]), cap, left)
        given_units[j] = u
        left -= u
    idx = sorted(given_units)
    return idx, [given_units[j] for j in idx]


# -- the problem value ----------------------------------------------------------


def test_capacities_are_min_of_weight_and_cap():
    """StepProblem.capacities is min(n_j, cap) element-wise, as int64."""
    p = problem([1, 2, 3, 4], [0, 3, 7, 5], 5, 5)
    assert p.capacities.tolist() == [0, 3, 5, 5]
    assert p.capacities.dtype == np.int64
    assert p.size == 4


def test_result_success_only_for_optimal():
    """StepLPResult.success is true only for status "optimal"."""
    assert [StepLPResult(np.empty(0), np.empty(0), 0.0, status=s).success for s in STATUSES] == [
        s == "optimal" for s in STATUSES
    ]


def test_base_solver_refuses_unknown_parameters():
    """Constructing a solver with an unknown parameter raises ValueError naming it and the allowed ones."""
    with pytest.raises(ValueError, match="windows") as info:
        get_solver("greedy", windows=3)
    assert "window" in str(info.value)


def test_base_solver_missing_requirements():
    """missing() lists requirements that cannot be imported; is_available() follows it."""

    class Needy(BaseSolver):
        name = "needy"
        requirements = ("numpy", "otbench_no_such_module_xyz")

    assert Needy.missing() == ["otbench_no_such_module_xyz"]
    assert not Needy.is_available()


# -- check_plan ---------------------------------------------------------------

P = problem([3.0, 1.0, 2.0, 0.5], [4, 4, 1, 0], 3, 5)  # capacities [3, 3, 1, 0]

BAD_PLANS = [
    ("shape mismatch", StepLPResult(np.array([0, 1]), np.array([5]), 0.0), "one length"),
    ("2-d", StepLPResult(np.array([[0, 1]]), np.array([[2, 3]]), 0.0), "1-d"),
    ("empty", plan([], []), "empty"),
    ("negative index", plan([-1, 1], [2, 3]), "range"),
    ("index too large", plan([1, 4], [3, 2]), "range"),
    ("unsorted", plan([1, 0], [3, 2]), "increasing"),
    ("duplicate index", plan([1, 1], [3, 2]), "increasing"),
    ("zero units", plan([0, 1, 2], [2, 3, 0]), "positive"),
    ("negative units", plan([0, 1, 2], [3, 3, -1]), "positive"),
    ("too little mass", plan([0, 1], [1, 3]), "hands out 4 units, not 5"),
    ("too much mass", plan([0, 1, 2], [3, 3, 1]), "hands out 7 units, not 5"),
    ("over the cap", plan([1, 2], [4, 1]), "capacity of point 1"),
    ("over the weight", plan([0, 2], [3, 2]), "capacity of point 2"),
    ("zero-weight point", plan([0, 1, 3], [1, 3, 1]), "capacity of point 3"),
]


@pytest.mark.parametrize(("kind", "bad", "says"), BAD_PLANS, ids=[k for k, _, _ in BAD_PLANS])
def test_check_plan_catches_each_kind_of_bad_plan(kind, bad, says):
    """check_plan returns a sentence describing each kind of infeasibility."""
    msg = check_plan(P, bad)
    assert msg is not None and says in msg, msg


def test_check_plan_accepts_feasible_plans():
    """A feasible plan (the optimum, or any other) gives None."""
    assert check_plan(P, plan([0, 1, 2], [1, 3, 1])) is None
    assert check_plan(P, plan([0, 1], [2, 3])) is None


def test_check_plan_empty_plan_for_zero_mass():
    """An empty plan is feasible when there is nothing to hand out."""
    assert check_plan(problem([1.0], [0], 3, 0), plan([], [])) is None


def test_check_plan_refuses_fractional_units():
    """Units are integers: a plan of 2.5 + 2.5 units is not a plan in integer units."""
    msg = check_plan(P, StepLPResult(np.array([0, 1]), np.array([2.5, 2.5]), 0.0))
    assert msg is not None


def test_check_plan_reports_float_indices():
    """Non-integer indices are reported as an infeasible plan, not raised as IndexError."""
    msg = check_plan(P, StepLPResult(np.array([0.0, 1.0]), np.array([2, 3]), 0.0))
    assert msg is not None


# -- greedy (Proposition 1) -----------------------------------------------------

#: The greedy solver's entry points: ``solve`` (compiled kernel when numba is
#: installed) and, when present, the numpy reference ``solve_numpy``.
GREEDY_METHODS = [m for m in ("solve", "solve_numpy") if hasattr(get_solver("greedy"), m)]


def greedy_solve(method: str, p: StepProblem, **params) -> StepLPResult:
    """Solve ``p`` with the greedy solver's entry point ``method``."""
    return getattr(get_solver("greedy", **params), method)(p)



@pytest.mark.parametrize("method", GREEDY_METHODS)
@given(inst=step_problems(), window=st.sampled_from([1, 2, 4, 100]))
def test_greedy_matches_linprog_optimum(method, inst, window):
    """Greedy's plan is feasible and its objective equals the HiGHS optimum to 1e-9 relative.

    Relative to the objective's scale ``max(opt, mass * max(d))``: HiGHS's own
    tolerances are relative to the costs, so distances far below max(d) can
    leave it 1e-10 * max(d) per unit off the optimum.
    """
    d, w, cap, mass = inst
    p = problem(d, w, cap, mass)
    res = greedy_solve(method, p, window=window)
    assert res.status == "optimal"
    assert check_plan(p, res) is None
    # feasibility again, written plainly
    assert res.indices.dtype == np.int64 and res.units.dtype == np.int64
    assert int(res.units.sum()) == mass
    for j, u in zip(res.indices.tolist(), res.units.tolist()):
        assert 0 < u <= min(int(w[j]), cap)
    objective = float(np.dot(res.units, d[res.indices]))
    assert res.objective == pytest.approx(objective, rel=1e-12, abs=1e-12)
    opt = linprog_optimum(d, w, cap, mass)
    assert abs(objective - opt) <= 1e-9 * max(abs(opt), mass * float(np.max(d)), 1e-300)


@pytest.mark.parametrize("method", GREEDY_METHODS)
@given(inst=step_problems(), window=st.sampled_from([1, 3, 4, 1000]))
def test_greedy_equals_proposition_1_loop(method, inst, window):
    """Greedy hands out exactly what a plain nearest-first loop (ties by index) hands out."""
    d, w, cap, mass = inst
    res = greedy_solve(method, problem(d, w, cap, mass), window=window)
    idx, units = prop1_reference(d, w, cap, mass)
    assert res.indices.tolist() == idx
    assert res.units.tolist() == units


@pytest.mark.parametrize("method", GREEDY_METHODS)
@given(inst=step_problems())
def test_greedy_fills_at_most_one_point_partially(method, inst):
    """At most one point receives strictly between 0 and its capacity."""
    d, w, cap, mass = inst
    res = greedy_solve(method, problem(d, w, cap, mass))
    caps = np.minimum(w[res.indices], cap)
    assert int(np.count_nonzero(res.units < caps)) <= 1


@pytest.mark.parametrize("method", GREEDY_METHODS)
@given(inst=step_problems(feasible=False))
def test_greedy_reports_infeasible(method, inst):
    """When total capacity is below the mass (all-zero views included) greedy says "infeasible", empty plan."""
    d, w, cap, mass = inst
    res = greedy_solve(method, problem(d, w, cap, mass))
    assert res.status == "infeasible" and not res.success
    assert res.indices.size == 0 and res.units.size == 0
    assert str(mass) in res.message


@pytest.mark.parametrize("method", GREEDY_METHODS)
def test_greedy_barely_enough_capacity(method):
    """With total capacity equal to the mass every positive point is filled to capacity."""
    d = [5.0, 1.0, 3.0, 2.0]
    w = [2, 9, 0, 1]
    res = greedy_solve(method, problem(d, w, 4, 7))
    assert res.indices.tolist() == [0, 1, 3]
    assert res.units.tolist() == [2, 4, 1]
    assert res.objective == 2 * 5.0 + 4 * 1.0 + 1 * 2.0


@pytest.mark.parametrize("method", GREEDY_METHODS)
def test_greedy_distance_ties_go_to_lower_index(method):
    """Among equidistant points the lower index is filled first."""
    res = greedy_solve(method, problem([1.0, 1.0, 1.0], [5, 5, 5], 5, 7))
    assert res.indices.tolist() == [0, 1] and res.units.tolist() == [5, 2]


@pytest.mark.parametrize("method", GREEDY_METHODS)
@pytest.mark.parametrize("n", [1, 2, 9])
def test_greedy_no_positive_weight_is_infeasible(method, n):
    """An all-zero view cannot take any mass: status "infeasible", not an exception."""
    res = greedy_solve(method, problem(np.arange(n, dtype=float), np.zeros(n), 3, 1))
    assert res.status == "infeasible" and res.indices.size == 0


@pytest.mark.parametrize("method", GREEDY_METHODS)
def test_greedy_objective_is_rel_exact_on_large_instance(method):
    """On an N = 1600 instance greedy's objective equals the HiGHS optimum to 1e-9 relative."""
    rng = np.random.default_rng(7)
    N, M = 1600, 3000
    d = rng.uniform(0, 1500, N)
    w = rng.integers(0, M + 1, N)
    w[rng.random(N) < 0.3] = 0
    res = greedy_solve(method, problem(d, w, N, N))
    opt = linprog_optimum(d, w, N, N)
    assert math.isclose(res.objective, opt, rel_tol=1e-9)
