"""Tests of otbench.engine: Algorithm 1 end to end, checked at every step by observers."""

from __future__ import annotations

import contextlib
import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

import otbench
from otbench import BaseSolver, StepLPResult, explore, get_solver
from otbench.result import STEP_COLUMNS
from otbench.scenario import Readings, Scenario, paper_scenario
from hypothesis_strategies import explorations, readings, scenarios

# -- helpers ------------------------------------------------------------------------


def small_scenario(n_agents: int, M: int, N: int, seed: int, **changes) -> Scenario:
    """A small scenario on a 100 x 100 domain with random starts drawn from ``seed``."""
    rng = np.random.default_rng(seed)
    starts = tuple((float(x), float(y)) for x, y in rng.uniform(0, 100, (n_agents, 2)))
    return Scenario(
        domain=(100.0, 100.0),
        means=((50.0, 50.0),),
        covariances=(((400.0, 0.0), (0.0, 400.0)),),
        mixture_weights=(1.0,),
        N=N,
        M=M,
        starts=starts,
        h=3,
        u_max=5.0,
        seed=seed,
    ).replace(**changes)


def brute_knn(d, w, k) -> list[int]:
    """The k positive-weight points of smallest (distance, index), by a full sort."""
    return sorted((j for j in range(len(d)) if w[j] > 0), key=lambda j: (d[j], j))[:k]


def path_cost(origin, pts, wts, order) -> float:
    """Eq. (4) for one ordering, by a plain loop."""
    total, here = 0.0, origin
    for i in order:
        total += math.dist(here, pts[i]) / wts[i]
        here = pts[i]
    return total


def runs_equal(a, b) -> bool:
    """Whether two results are bit-identical in everything a run decides and produces.

    W_UB is the one exception: a reported sum, computed on the indexed path by
    its own loop, so it is compared to 1e-12 relative (with NaN at the same rows).
    """
    wa, wb = a.steps["w_ub"], b.steps["w_ub"]
    return (
        a.T == b.T
        and a.status == b.status
        and a.steps_per_agent == b.steps_per_agent
        and np.array_equal(a.final_weights, b.final_weights)
        and np.array_equal(a.depleted_at, b.depleted_at)
        and np.array_equal(a.samples, b.samples)
        and a.contacts == b.contacts
        and all(np.array_equal(a.steps[c], b.steps[c]) for c in STEP_COLUMNS if c != "w_ub")
        and wa.shape == wb.shape
        and np.array_equal(np.isnan(wa), np.isnan(wb))
        and np.allclose(wa, wb, rtol=1e-12, atol=0.0, equal_nan=True)
        and all(
            np.array_equal(a.positions(k), b.positions(k)) for k in range(a.scenario.n_agents)
        )
    )


@contextlib.contextmanager
def numpy_reference():
    """Run the body on the pure numpy reference: no engine kernels, and none cached by the solvers.

    ``otbench.engine._kernels.load`` returns ``None`` inside, so a run takes the
    reference path with no kernel module, and its step problems say
    ``StepProblem.kernels=False``: the greedy solver and ``check_plan`` run their
    numpy code, so nothing compiled runs.
    """
    kernels = pytest.importorskip("otbench.engine._kernels")
    if kernels.load() is None:
        pytest.skip("numba kernels not available here")
    original = kernels.load
    kernels.load = lambda: None
    try:
        yield
    finally:
        kernels.load = original


class Checker:
    """Observer that checks Algorithm 1's invariants after every agent-step.

    It keeps its own copy of every view and position as last seen, and derives
    the pre-turn view of the acting agent independently as ``views[k] + plan``.
    """

    def __init__(self, sc: Scenario, samples: np.ndarray):
        self.sc = sc
        self.Y = np.asarray(samples, dtype=float)
        n_a, N, M = sc.n_agents, sc.N, sc.M
        self.views = np.full((n_a, N), M, dtype=np.int64)
        self.pos = [tuple(p) for p in sc.starts]
        self.steps = [0] * n_a
        self.cum = [0.0] * n_a
        self.last = (0, -1)
        self.states: list[dict] = []

    def dists(self, p) -> np.ndarray:
        """Distances from point ``p`` to every sample (C hypot, as the engine documents)."""
        return np.hypot(self.Y[:, 0] - p[0], self.Y[:, 1] - p[1])

    def __call__(self, s) -> None:
        sc, rd = self.sc, self.sc.readings
        N, M, k = sc.N, sc.M, s.agent
        unit = 1.0 / (M * N)
        views = np.array(s.views, copy=True)

        # order: steps never go back; agents act in index order within a step
        assert (s.step, s.agent) > self.last
        assert s.step >= 1
        self.last = (s.step, s.agent)

        # weights: never negative, never increase
        assert views.dtype == np.int64
        assert np.all(views >= 0)
        assert np.all(views <= self.views)

        # the pre-turn (post-merge) view, recovered from the plan
        idx, units = np.asarray(s.plan.indices), np.asarray(s.plan.units)
        pre = views[k].copy()
        pre[idx] += units
        if rd.comm == "relay":
            assert s.group == tuple(sorted(s.group)) and k in s.group
            assert np.array_equal(pre, np.minimum.reduce(self.views[list(s.group)], axis=0))
            for q in s.group:
                if q != k:
                    assert np.array_equal(views[q], pre)
        elif rd.comm == "off":
            assert s.group == (k,)
            assert np.array_equal(pre, self.views[k])
        else:  # pairwise: k hears each direct neighbour in turn and ends with the group minimum
            group_min = np.minimum.reduce(self.views[list(s.group)], axis=0)
            assert np.all(pre <= group_min)
            # an agent that finished by a merge took no observed turn; its exchange also lowered
            # (some of) its partners' rows unseen, and it shows as a changed row outside the group
            unseen = any(not np.array_equal(views[q], self.views[q]) for q in range(sc.n_agents) if q not in s.group)
            if not unseen:
                assert np.array_equal(pre, group_min)

        # the hand-out: min(N, what the view held), each point within its capacity
        total_before = int(pre.sum())
        assert total_before > 0
        assert int(units.sum()) == min(N, total_before) == s.problem.mass
        assert np.all(units > 0) and np.all(units <= np.minimum(pre[idx], N))
        assert np.all(np.diff(idx) > 0)
        assert not s.fallback

        # motion from the last known position towards the goal
        assert s.previous == self.pos[k]
        reach = sc.u_max * sc.dt
        goal_pt = tuple(self.Y[s.goal])
        moved = math.dist(s.previous, s.position)
        if goal_pt == s.previous:
            assert s.position == s.previous
        elif rd.motion == "clamped":
            assert moved <= reach * (1 + 1e-12) + 1e-12
            if math.dist(s.previous, goal_pt) <= reach:
                assert s.position == goal_pt
        else:
            assert math.isclose(moved, reach, rel_tol=1e-12, abs_tol=1e-9)
        for q in range(sc.n_agents):
            if q != k:
                assert s.positions[q] == self.pos[q]
        assert s.positions[k] == s.position

        # candidates: positive points of the pre-turn view, by (distance, index) from the old position
        d_prev = self.dists(s.previous)
        cands = [int(c) for c in s.candidates]
        n_pos = int(np.count_nonzero(pre))
        assert all(pre[c] > 0 for c in cands)
        assert cands == sorted(cands, key=lambda j: (d_prev[j], j))
        if rd.neighbours == "knn":
            assert cands == brute_knn(d_prev, pre, sc.h)
        else:
            need = min(sc.h, n_pos, rd.max_candidates)
            assert cands[:need] == brute_knn(d_prev, pre, need)
            assert len(cands) <= rd.max_candidates
        # the goal starts a cheapest ordering of the candidates (eq. 4-5)
        assert s.goal in cands
        pts = [tuple(self.Y[c]) for c in cands]
        wts = [float(pre[c]) for c in cands]
        assert len(cands) <= 6, "the strategies keep candidate sets small"
        costs = {o: path_cost(s.previous, pts, wts, o) for o in itertools.permutations(range(len(cands)))}
        best = min(costs.values())
        best_from_goal = min(v for o, v in costs.items() if cands[o[0]] == s.goal)
        assert math.isclose(best_from_goal, best, rel_tol=1e-12, abs_tol=1e-12)

        # W~ and W_UB recomputed independently (eq. 7)
        d_new = self.dists(s.position)
        w_tilde = math.fsum(int(u) * math.dist(s.position, self.Y[j]) for j, u in zip(idx.tolist(), units.tolist())) * unit
        assert math.isclose(s.w_tilde, w_tilde, rel_tol=1e-9, abs_tol=1e-12)
        self.cum[k] += w_tilde
        self.pos[k] = s.position
        if rd.bound == "own":
            w_ub = self.cum[k] + float(np.sum(views[k] * d_new)) * unit
        else:
            w_ub = sum(
                self.cum[q] + float(np.sum(views[q] * self.dists(self.pos[q]))) * unit for q in s.group
            )
        assert math.isclose(s.w_ub, w_ub, rel_tol=1e-9, abs_tol=1e-9)
        assert math.isclose(s.cum_w_tilde[k], self.cum[k], rel_tol=1e-9, abs_tol=1e-12)

        # mass bookkeeping
        self.steps[k] += 1
        assert self.steps[k] <= M
        if rd.comm == "off":
            for q in range(sc.n_agents):
                assert int(views[q].sum()) + N * self.steps[q] == M * N

        # the views as the engine sees them after this turn
        assert np.array_equal(s.distances[k], s.problem.distances)
        np.testing.assert_allclose(s.distances[k], d_new, rtol=1e-12, atol=1e-9)
        self.views = views
        self.states.append(
            dict(step=s.step, agent=k, w_ub=s.w_ub, w_tilde=s.w_tilde, handed=int(units.sum()),
                 view_mass=int(views[k].sum()), group=s.group, x=s.position[0], y=s.position[1], goal=s.goal)
        )

    def check_result(self, res) -> None:
        """Checks on the finished run against what was observed."""
        sc = self.sc
        n_a, M, N = sc.n_agents, sc.M, sc.N
        unit = 1.0 / (M * N)
        assert res.status == "completed", res.message
        tab = res.steps
        moved = tab["step"] > 0
        # every agent stopped with an all-zero view, within M steps
        assert res.final_weights.shape == (n_a, N)
        assert not np.any(res.final_weights)
        assert all(0 <= s <= M for s in res.steps_per_agent)
        assert 1 <= res.T <= M
        assert res.T == max(st["step"] for st in self.states)
        # the table agrees with the observer, row for row
        assert list(res.steps_per_agent) == self.steps
        assert sum(res.steps_per_agent) == int(np.count_nonzero(moved)) == len(self.states)
        for k in range(n_a):
            assert int(np.count_nonzero(tab["agent"][moved] == k)) == res.steps_per_agent[k]
        assert tab["step"][moved].tolist() == [st["step"] for st in self.states]
        assert tab["agent"][moved].tolist() == [st["agent"] for st in self.states]
        assert tab["goal"][moved].tolist() == [st["goal"] for st in self.states]
        assert tab["handed_units"][moved].tolist() == [st["handed"] for st in self.states]
        assert tab["w_ub"][moved].tolist() == [st["w_ub"] for st in self.states]
        assert tab["w_tilde"][moved].tolist() == [st["w_tilde"] for st in self.states]
        assert tab["x"][moved].tolist() == [st["x"] for st in self.states]
        np.testing.assert_allclose(tab["view_mass"][moved], [st["view_mass"] * unit for st in self.states], rtol=1e-12)
        assert not np.any(tab["fallback"])
        # step 0 rows: starts, full view, the bound is the start's mean distance
        start = ~moved
        assert tab["agent"][start].tolist() == list(range(n_a))
        assert list(zip(tab["x"][start], tab["y"][start])) == list(sc.starts)
        for k in range(n_a):
            w0 = float(np.mean([math.dist(sc.starts[k], y) for y in self.Y]))
            assert math.isclose(tab["w_ub"][start][k], w0, rel_tol=1e-9, abs_tol=1e-12)
        # every observed exchange is recorded as a contact event
        events = {(e.step, e.agent, e.members) for e in res.contacts}
        for st_ in self.states:
            if len(st_["group"]) > 1:
                assert (st_["step"], st_["agent"], st_["group"]) in events
        assert [e.step for e in res.contacts] == sorted(e.step for e in res.contacts)
        # a sample's depletion step is a step of the run
        dep = res.depleted_at
        assert np.all((dep == -1) | ((dep >= 1) & (dep <= res.T)))
        if sc.readings.comm == "off":
            assert res.T == M and res.steps_per_agent == (M,) * n_a
            assert all(int(h) == N for h in tab["handed_units"][moved])


def run_checked(sc: Scenario, samples=None):
    """Run explore with a Checker observer and check the result; return both."""
    Y = otbench.draw_samples(sc) if samples is None else samples
    checker = Checker(sc, Y)
    res = explore(sc, Y, observers=[checker])
    checker.check_result(res)
    return res, checker


# -- exploration time: the two sharp bounds ---------------------------------------------------

T_CASES = [(n_a, M, seed) for n_a in (1, 2, 3, 4) for M in (1, 2, 3, 5, 7, 10, 13) for seed in (0, 1, 2)]


@pytest.mark.parametrize("comm", ["relay", "pairwise"])
@pytest.mark.parametrize(("n_agents", "M", "seed"), T_CASES)
def test_contact_everywhere_takes_ceil_M_over_n_agents(n_agents, M, seed, comm):
    """With r_comm = inf (relay, or pairwise: everyone is a direct neighbour), T == ceil(M / n_agents) exactly."""
    sc = small_scenario(n_agents, M, N=7 + seed, seed=seed, r_comm=math.inf, comm=comm)
    res = explore(sc)
    assert res.status == "completed"
    assert res.T == math.ceil(M / n_agents)
    assert sum(res.steps_per_agent) == M  # the team hands out exactly the M robot points of mass


@pytest.mark.parametrize(("n_agents", "M", "seed"), T_CASES)
def test_no_contact_takes_M(n_agents, M, seed):
    """With comm = "off" (even r_comm = inf), T == M exactly and every agent takes M steps."""
    sc = small_scenario(n_agents, M, N=7 + seed, seed=seed, r_comm=math.inf, comm="off")
    res = explore(sc)
    assert res.status == "completed"
    assert res.T == M
    assert res.steps_per_agent == (M,) * n_agents


@given(explorations(r_comm=st.just(math.inf), readings_strategy=readings(comm="relay", finished_agents_communicate=True)))
def test_contact_everywhere_property(ex):
    """On random small scenarios with r_comm = inf and relay, T == ceil(M / n_agents)."""
    sc, Y = ex
    res, _ = run_checked(sc, Y)
    assert res.T == math.ceil(sc.M / sc.n_agents)


@given(explorations(readings_strategy=readings(comm="off")))
def test_no_contact_property(ex):
    """On random small scenarios with comm = "off", T == M whatever r_comm is."""
    sc, Y = ex
    res, _ = run_checked(sc, Y)
    assert res.T == sc.M


@given(explorations())
def test_time_between_the_bounds(ex):
    """Every run ends between the two bounds: ceil(M / n_agents) <= T <= M."""
    sc, Y = ex
    res = explore(sc, Y)
    assert res.status == "completed"
    assert math.ceil(sc.M / sc.n_agents) <= res.T <= sc.M


# -- invariants at every step -----------------------------------------------------------


@given(explorations())
def test_invariants_hold_at_every_step(ex):
    """Mass, weights, hand-outs, candidates, goal, motion and W_UB check out at every agent-step."""
    sc, Y = ex
    run_checked(sc, Y)


@given(explorations(n_agents=st.integers(2, 4), r_comm=st.sampled_from([0.0, 30.0, 200.0, math.inf])))
def test_invariants_hold_with_drawn_samples(ex):
    """The same invariants hold when explore draws the samples from the scenario's mixture."""
    sc, _ = ex
    run_checked(sc)


# -- determinism --------------------------------------------------------------------------


@settings(max_examples=10)
@given(explorations())
def test_same_input_gives_bit_identical_runs(ex):
    """The same scenario and samples give bit-identical positions, weights and tables."""
    sc, Y = ex
    assert runs_equal(explore(sc, Y), explore(sc, Y))


@settings(max_examples=10)
@given(scenarios())
def test_same_seed_gives_bit_identical_runs(sc):
    """The same seed (samples drawn by explore) gives a bit-identical run."""
    a, b = explore(sc), explore(sc)
    assert np.array_equal(a.samples, otbench.draw_samples(sc))
    assert runs_equal(a, b)


def test_seed_changes_the_run():
    """A different seed gives a different run (the seed is actually used)."""
    a = explore(small_scenario(2, 10, 20, 0))
    b = explore(small_scenario(2, 10, 20, 0).replace(seed=1))
    assert not np.array_equal(a.positions(0), b.positions(0))


@settings(max_examples=15)
@given(explorations())
def test_compiled_and_reference_paths_agree(ex):
    """With numba kernels and with the numpy reference stages the run is bit-identical."""
    kernels = pytest.importorskip("otbench.engine._kernels")
    if kernels.load() is None:
        pytest.skip("numba kernels not available here")
    sc, Y = ex
    fast = explore(sc, Y)
    with numpy_reference():
        slow = explore(sc, Y)
    assert runs_equal(fast, slow)


@settings(max_examples=15)
@given(explorations())
def test_observers_do_not_change_the_run(ex):
    """A run watched by a (do-nothing) observer is bit-identical to an unwatched run."""
    sc, Y = ex
    assert runs_equal(explore(sc, Y), explore(sc, Y, observers=[lambda s: None]))


@settings(max_examples=15)
@given(explorations())
def test_solver_instance_gives_the_same_run_as_its_name(ex):
    """A greedy look-alike instance (a subclass, or a wrapper) gives the run of solver="greedy", bit for bit."""
    sc, Y = ex
    greedy_cls = type(get_solver("greedy"))

    class GreedyCopy(greedy_cls):
        name = "greedy-copy"

    ref = explore(sc, Y)
    for solver in (GreedyCopy(), FlakySolver()):
        other = explore(sc, Y, solver=solver)
        assert other.solver == solver.name
        assert runs_equal(ref, other)


# -- the bound: Theorem 1 against the true Wasserstein distance ----------------------


def wasserstein(sources: np.ndarray, src_units: np.ndarray, Y: np.ndarray, tgt_units: np.ndarray) -> float:
    """Exact W1 (eq. 1) by HiGHS, masses in integer units; returns the cost in units x distance."""
    n, m = len(sources), len(Y)
    cost = np.hypot(sources[:, None, 0] - Y[None, :, 0], sources[:, None, 1] - Y[None, :, 1]).ravel()
    A = np.zeros((n + m, n * m))
    for i in range(n):
        A[i, i * m : (i + 1) * m] = 1.0
    for j in range(m):
        A[n + j, j::m] = 1.0
    b = np.concatenate([src_units, tgt_units]).astype(float)
    res = linprog(cost, A_eq=A, b_eq=b, bounds=(0, None), method="highs")
    assert res.status == 0, res.message
    return float(res.fun)


@given(
    explorations(
        n_agents=st.just(1),
        N=st.integers(1, 12),
        M=st.integers(1, 12),
        readings_strategy=readings(bound="own"),
    )
)
def test_single_agent_bound_dominates_true_wasserstein(ex):
    """For one agent, W(x_1..x_t plus the unspent mass at x_t; samples) <= W_UB at every step (Theorem 1)."""
    sc, Y = ex
    N, M = sc.N, sc.M
    unit = 1.0 / (M * N)
    robot: list[tuple[float, float]] = []
    checked = []

    def observer(s):
        robot.append(s.position)
        t = len(robot)
        src = np.array(robot)
        src_units = np.full(t, N, dtype=np.int64)  # 1/M each
        src_units[-1] += (M - t) * N  # Assumption 1: the unspent mass sits at x_t
        w = wasserstein(src, src_units, Y, np.full(N, M, dtype=np.int64)) * unit
        assert w <= s.w_ub + 1e-9 * max(1.0, s.w_ub), (t, w, s.w_ub)
        checked.append(t)

    res = explore(sc, Y, observers=[observer])
    assert res.status == "completed" and checked == list(range(1, M + 1))
    # at t = 0 all the mass is at the start: the bound is the exact distance
    w0 = wasserstein(np.array([sc.starts[0]]), np.array([M * N]), Y, np.full(N, M)) * unit
    assert math.isclose(res.steps["w_ub"][0], w0, rel_tol=1e-9, abs_tol=1e-12)


# -- solver failures ----------------------------------------------------------------------


class FlakySolver(BaseSolver):
    """Greedy, except that on chosen calls it returns a bad answer."""

    name = "flaky"

    def __init__(self, bad_calls=(), kind="over"):
        super().__init__()
        self.bad_calls = set(bad_calls)
        self.kind = kind
        self.calls = 0
        self.greedy = get_solver("greedy")

    def solve(self, problem):
        self.calls += 1
        good = self.greedy.solve(problem)
        if self.calls not in self.bad_calls:
            return good
        if self.kind == "over":  # everything on the first point: over its capacity
            return StepLPResult(good.indices[:1], np.array([problem.mass + 1]), 0.0)
        if self.kind == "short":  # hands out one unit too few
            units = good.units.copy()
            units[-1] -= 1
            keep = units > 0
            return StepLPResult(good.indices[keep], units[keep], 0.0)
        return StepLPResult(np.empty(0, np.int64), np.empty(0, np.int64), float("nan"), status="failed",
                            message="solver gave up")


FAIL_KINDS = ["over", "short", "status"]


@pytest.mark.parametrize("kind", FAIL_KINDS)
@pytest.mark.parametrize("bad_call", [1, 4, 7])
def test_failing_solver_stops_the_run(kind, bad_call):
    """A bad plan stops the run with status solver_failed and a message naming the step and agent."""
    sc = small_scenario(2, 6, 9, 0, comm="off")  # agents alternate: call c is step (c+1)//2
    solver = FlakySolver({bad_call}, kind)
    res = explore(sc, solver=solver)
    step, agent = (bad_call + 1) // 2, (bad_call - 1) % 2
    assert res.status == "solver_failed"
    assert f"step {step}" in res.message and f"agent {agent}" in res.message and "flaky" in res.message
    if kind == "status":
        assert "solver gave up" in res.message
    # the rows before the failure are kept, none after
    assert sum(res.steps_per_agent) == bad_call - 1
    assert int(np.count_nonzero(res.steps["step"] > 0)) == bad_call - 1
    assert res.T == bad_call // 2  # the last step completed before the failure


@pytest.mark.parametrize("kind", FAIL_KINDS)
def test_failing_solver_with_greedy_fallback(kind):
    """With on_failure="greedy" the run completes, the failed steps are marked fallback, the run equals greedy's."""
    sc = small_scenario(3, 8, 12, 1, r_comm=40.0)
    bad = {1, 5, 6, 9}
    res = explore(sc, solver=FlakySolver(bad, kind), on_failure="greedy")
    ref = explore(sc)
    assert sum(ref.steps_per_agent) >= max(bad)
    assert res.status == "completed" and res.solver == "flaky"
    moved = res.steps["step"] > 0
    assert np.flatnonzero(res.steps["fallback"][moved]).tolist() == sorted(c - 1 for c in bad)
    for c in STEP_COLUMNS:
        if c != "fallback":
            assert np.array_equal(res.steps[c], ref.steps[c]), c
    assert np.array_equal(res.final_weights, ref.final_weights)


def test_fallback_is_visible_to_observers():
    """Observers see fallback=True exactly on the steps greedy stood in."""
    sc = small_scenario(1, 5, 6, 2)
    flags = []
    explore(sc, solver=FlakySolver({2, 3}), on_failure="greedy", observers=[lambda s: flags.append(s.fallback)])
    assert flags == [False, True, True, False, False]


def test_fractional_plan_is_a_solver_failure():
    """A plan with non-integer units is reported as solver_failed, not an exception."""

    class Fractional(BaseSolver):
        name = "fractional"

        def solve(self, problem):
            good = get_solver("greedy").solve(problem)
            units = good.units.astype(float)
            units[0] -= 0.5
            units[1] += 0.5
            return StepLPResult(good.indices, units, 0.0)

    # first step: N = 6 units to hand out, every sample holds M = 4 -> greedy gives [4, 2]
    sc = small_scenario(1, 4, 6, 0)
    res = explore(sc, solver=Fractional())
    assert res.status == "solver_failed"


def test_observer_problem_holds_weights_before_the_update():
    """StepState.problem.weights is the view before this step's hand-out, as documented."""
    sc = small_scenario(1, 3, 5, 0)
    seen = []

    def observer(s):
        seen.append(int(s.problem.weights.sum()) - int(s.views[s.agent].sum()))

    explore(sc, observers=[observer])
    assert seen == [5, 5, 5]


def test_observer_arrays_are_read_only():
    """Observers get read-only views of the engine's arrays."""
    sc = small_scenario(2, 3, 5, 0)
    failures = []

    def observer(s):
        for arr in (s.views, s.distances, s.problem.weights, s.problem.distances):
            try:
                arr[..., 0] = 0
            except ValueError:
                continue
            failures.append("writable")

    res = explore(sc, observers=[observer])
    assert res.status == "completed" and not failures


def test_result_arrays_are_read_only():
    """The result's table and final weights cannot be modified."""
    res = explore(small_scenario(2, 3, 5, 0))
    for arr in (res.final_weights, res.depleted_at, *res.steps.values()):
        with pytest.raises(ValueError):
            arr[0] = arr[0]


# -- the paper's configuration, scaled down ---------------------------------------------


def test_paper_scenario_scaled_down_runs_and_checks():
    """The paper's mixture, starts and r_comm with M=60, N=50 pass every per-step check."""
    sc = paper_scenario().replace(M=60, N=50)
    res, checker = run_checked(sc)
    assert math.ceil(60 / 3) <= res.T <= 60
    summary = res.summary()
    assert summary["T"] == res.T and summary["bounds_on_T"] == {"all_in_contact": 20, "no_contact": 60}


# -- the three paths (indexed, compiled, reference) and the engine's speed options --------------


def _need_kernels():
    """Skip where the engine's numba kernels cannot run (numba absent, or OTBENCH_DISABLE_NUMBA set)."""
    kernels = pytest.importorskip("otbench.engine._kernels")
    if kernels.load() is None:
        pytest.skip("numba kernels not available here")


def _three_paths(sc, Y=None, **kw):
    """The run on the indexed path (default), the compiled path (an observer) and the numpy reference."""
    kernels = pytest.importorskip("otbench.engine._kernels")
    if kernels.load() is None:
        pytest.skip("numba kernels not available here")
    indexed = explore(sc, Y, **kw)
    compiled = explore(sc, Y, observers=[lambda s: None], **kw)
    with numpy_reference():
        reference = explore(sc, Y, **kw)
    return indexed, compiled, reference


@pytest.mark.parametrize(
    "changes",
    [
        dict(),
        dict(comm="pairwise"),
        dict(comm="off"),
        dict(neighbours="radius", max_candidates=5, r0=5.0, delta=3.0),
        dict(motion="literal"),
        dict(bound="component"),
        dict(finished_agents_communicate=False, r_comm=40.0),
        dict(r_comm=math.inf),
        dict(h=5),
    ],
    ids=lambda c: ",".join(f"{k}={v}" for k, v in c.items()) or "defaults",
)
def test_three_paths_agree_on_mid_sized_runs(changes):
    """Indexed, compiled and reference paths give the same run on 5 agents x N = 600 (many cells, many merges)."""
    sc = small_scenario(5, 120, 600, 7, r_comm=25.0).replace(**changes)
    a, b, c = _three_paths(sc)
    assert a.T > 0 and len(a.contacts) > 0 or changes.get("comm") == "off"
    assert runs_equal(a, b) and runs_equal(a, c)


def test_three_paths_agree_on_the_paper_preset():
    """The paper preset in full (N = 1600, M = 3000, T = 1095) is the same run on all three paths."""
    a, b, c = _three_paths(paper_scenario())
    assert a.T == 1095
    assert runs_equal(a, b) and runs_equal(a, c)


@settings(max_examples=15)
@given(explorations(), st.integers(1, 7))
def test_w_ub_every_k_logs_the_same_values_at_fewer_rows(ex, every):
    """With w_ub_every=k the run is unchanged and W_UB, where logged (every k-th step, and where a hand-out empties the view), is the every-step value."""
    sc, Y = ex
    full = explore(sc, Y, w_ub_every=1)
    some = explore(sc, Y, w_ub_every=every)
    st_ = some.steps
    logged = ~np.isnan(st_["w_ub"])
    emptied = st_["view_mass"] == 0.0  # (the agent's own hand-out emptied its view)
    assert np.array_equal(logged, ((st_["step"] % every) == 0) | emptied)
    assert np.array_equal(st_["w_ub"][logged], full.steps["w_ub"][logged])
    for c in STEP_COLUMNS:
        if c != "w_ub":
            assert np.array_equal(st_[c], full.steps[c])
    for k in range(sc.n_agents):  # w_ub(k) drops the unlogged rows
        assert not np.isnan(some.w_ub(k)[1]).any()
    assert some.final_w_ub() == full.final_w_ub()  # (W_UB at T does not depend on which rows were logged)


def test_w_ub_every_auto_is_every_step_at_the_papers_size():
    """The default logs W_UB at every step up to N = 5000 and every ceil(N/5000)-th above."""
    from otbench.engine import resolve_w_ub_every

    assert [resolve_w_ub_every("auto", n) for n in (1, 1600, 5000, 5001, 100_000)] == [1, 1, 1, 2, 20]
    assert not np.isnan(explore(small_scenario(2, 10, 30, 0)).steps["w_ub"]).any()


@pytest.mark.parametrize("bad", [0, -3, 2.5, "sometimes", None])
def test_w_ub_every_rejects_bad_values(bad):
    """A w_ub_every that is not 'auto' or an integer >= 1 is one clear error naming the option."""
    with pytest.raises((ValueError, TypeError), match="w_ub_every"):
        explore(small_scenario(1, 5, 5, 0), w_ub_every=bad)


@settings(max_examples=20)
@given(explorations(), st.sampled_from(["brute", "dp"]))
def test_planner_choice_does_not_change_the_run(ex, planner):
    """The brute-force and Held-Karp planners give the run of the default ("auto"), bit for bit."""
    sc, Y = ex
    assert runs_equal(explore(sc, Y), explore(sc, Y, planner=planner))


@pytest.mark.parametrize("h", [6, 8])
def test_large_horizons_give_the_same_run_with_either_planner(h):
    """At h = 6 and 8 (where "auto" picks the DP) brute force and DP runs are identical, on every path."""
    sc = small_scenario(3, 40, 200, 5, h=h, r_comm=30.0)
    dp = explore(sc, planner="dp")
    assert runs_equal(dp, explore(sc, planner="brute"))
    assert runs_equal(dp, explore(sc, planner="brute", observers=[lambda s: None]))


def test_unknown_planner_is_one_clear_error():
    """A planner name outside auto/brute/dp raises a ValueError naming the option and the allowed values."""
    with pytest.raises(ValueError, match="planner.*auto"):
        explore(small_scenario(1, 5, 5, 0), planner="astar")


def test_progress_is_called_once_per_time_step():
    """The progress callback sees 1, 2, ..., T in order and leaves the run unchanged."""
    sc = small_scenario(2, 30, 40, 3)
    seen = []
    r = explore(sc, progress=seen.append)
    assert seen == list(range(1, r.T + 1))
    assert runs_equal(r, explore(sc))


def test_numpy_reference_runs_no_compiled_code():
    """Inside numpy_reference the greedy solver and check_plan take their numpy branches (the comparison is real)."""
    greedy = get_solver("greedy")
    calls = []
    original = type(greedy).solve_numpy

    def spy(self, problem):
        calls.append(1)
        return original(self, problem)

    type(greedy).solve_numpy = spy
    try:
        with numpy_reference():
            explore(small_scenario(2, 5, 20, 0))
    finally:
        type(greedy).solve_numpy = original
    assert len(calls) > 0


@pytest.mark.parametrize("M", [1, 3, 40])
def test_three_paths_agree_when_a_step_spreads_over_many_points(M):
    """With M << N a step hands mass to about N/M points (hundreds): the large-plan branches agree too."""
    sc = small_scenario(3, M, 1500, 11, r_comm=20.0)
    a, b, c = _three_paths(sc)
    assert a.steps["handed_units"][1:].max() > 0
    assert runs_equal(a, b) and runs_equal(a, c)


def test_contact_at_exactly_r_comm_is_the_same_on_every_path():
    """Agents exactly r_comm apart (where Python's math.hypot and C hypot differ in the last bit) meet on all paths."""
    dx, dy = 61.43358601869798, 95.47789389062397
    sc = Scenario(domain=(200.0, 200.0), means=((100.0, 100.0),), covariances=(((400.0, 0.0), (0.0, 400.0)),),
                  mixture_weights=(1.0,), N=50, M=20, starts=((0.0, 0.0), (dx, dy)), r_comm=float(np.hypot(dx, dy)),
                  seed=1)
    a, b, c = _three_paths(sc)
    assert a.contacts and a.contacts[0].step == 1
    assert runs_equal(a, b) and runs_equal(a, c)


def test_subnormal_map_runs_the_same_on_every_path():
    """A map whose coordinates are subnormal numbers (cells of a few ulps) gives the reference's run."""
    u = 5e-324
    Y = np.random.default_rng(0).integers(0, 51, (100, 2)) * u
    sc = Scenario(domain=(50 * u, 50 * u), means=((0.0, 0.0),), covariances=(((1.0, 0.0), (0.0, 1.0)),),
                  mixture_weights=(1.0,), N=100, M=2, starts=((25 * u, 25 * u),), u_max=3 * u, r_comm=0.0, seed=0)
    a, b, c = _three_paths(sc, Y)
    assert runs_equal(a, b) and runs_equal(a, c)


def test_agent_far_from_a_small_cloud_runs_the_same_on_every_path():
    """An agent 1e15 away from a unit cloud (the search hint's rounding is far above the cells) gives the reference's run."""
    Y = np.random.default_rng(3).uniform(0, 1, (2000, 2))
    sc = Scenario(domain=(1e15, 1e15), means=((0.5, 0.5),), covariances=(((1.0, 0.0), (0.0, 1.0)),),
                  mixture_weights=(1.0,), N=2000, M=50, starts=((7.08e14, 6.86e14),), h=1, u_max=2e15, r_comm=0.0,
                  seed=0)
    a, b, c = _three_paths(sc, Y)
    assert runs_equal(a, b) and runs_equal(a, c)


def test_paper_preset_table_hash_is_pinned():
    """The paper preset's per-step table (step, agent, x, y, goal, handed_units) hashes as before the engine's rebuild."""
    import hashlib

    r = explore(paper_scenario())
    h = hashlib.sha256()
    for c in ("step", "agent", "x", "y", "goal", "handed_units"):
        h.update(np.ascontiguousarray(r.steps[c]).tobytes())
    # measured on commit c7a0841 (the engine as one function), before the rebuild
    assert h.hexdigest() == "9dc58941976db8bf8739eabdb3d660828f655fbbdd346919d269b2d6e8304c38"


@pytest.mark.parametrize("path", ["indexed", "compiled", "reference"])
def test_each_path_named_gives_the_same_run(path):
    """Asking for a path by name runs that path and gives the run of the default choice."""
    _need_kernels()  # (importorskip("numba") alone would not skip with OTBENCH_DISABLE_NUMBA set)
    sc = small_scenario(3, 40, 200, 4, r_comm=30.0)
    assert runs_equal(explore(sc, path=path), explore(sc))


def test_a_path_that_cannot_run_says_why():
    """The indexed path with an observer or another solver is refused with its reason, before any work."""
    _need_kernels()  # (without them every named compiled path is refused for the missing kernels instead)
    sc = small_scenario(2, 5, 20, 0)
    with pytest.raises(ValueError, match="observers read every distance"):
        explore(sc, path="indexed", observers=[lambda s: None])
    with pytest.raises(ValueError, match="only the built-in greedy"):
        explore(sc, path="indexed", solver="highs")
    with pytest.raises(ValueError, match="path"):
        explore(sc, path="fast")


def test_compile_time_is_reported_apart_from_the_loop():
    """timings holds compile_seconds (kernels compiled or loaded before the loop) beside wall_seconds."""
    r = explore(small_scenario(2, 5, 20, 0))
    assert r.timings["compile_seconds"] >= 0.0 and r.timings["wall_seconds"] > 0.0
    assert {"contact_seconds", "turn_seconds", "bound_seconds", "observe_seconds"} <= set(r.timings)


def test_the_warm_up_never_calls_the_callers_solver(monkeypatch):
    """The engine's kernel warm-up runs the registry's greedy: a solver instance sees exactly the run's calls."""
    _need_kernels()  # (the warm-up and path="compiled" need them)
    from otbench.engine import loop

    class Counting(type(get_solver("greedy"))):
        name = "counting"

        def __init__(self):
            super().__init__()
            self.calls = 0

        def solve(self, problem):
            self.calls += 1
            return super().solve(problem)

    monkeypatch.setattr(loop.kernel_cache, "loaded", lambda key: False)  # (so that this run warms up)
    s = Counting()
    r = explore(small_scenario(2, 6, 30, 1), solver=s, path="compiled")  # (named: auto could run it on numpy)
    assert s.calls == sum(r.steps_per_agent)


@pytest.mark.parametrize("h, changes", [(3, {"r_comm": 30.0}), (7, {}), (3, {"readings": Readings(motion="literal")})])
def test_whole_turn_kernel_gives_the_stage_by_stage_run(monkeypatch, h, changes):
    """The indexed path's one-call turn (candidates, goal, compiled move, hand-out) gives the run of its turn
    stage by stage (Python's move), with the brute-force and the Held-Karp goal and both readings of eq. (8)."""
    _need_kernels()
    from otbench.engine import _motion_kernels as mk
    from otbench.engine import paths

    calls = []
    whole = paths.IndexedViews.paper_turn
    monkeypatch.setattr(paths.IndexedViews, "paper_turn", lambda self, *a: calls.append(1) or whole(self, *a))
    sc = small_scenario(3, 60, 300, 5, **changes).replace(h=h)
    one_call = explore(sc, path="indexed")
    assert calls  # (the one-call turn ran)
    monkeypatch.setattr(mk, "_AGREES", False)  # (as where the compiled hypot were not this interpreter's)
    calls.clear()
    staged = explore(sc, path="indexed")
    assert not calls and runs_equal(one_call, staged)
    with numpy_reference():
        assert runs_equal(one_call, explore(sc))


def test_vdot_is_dot_for_the_plan_objective():
    """np.vdot, which the indexed path uses for a plan's objective, gives np.dot's floats (both are BLAS ddot)."""
    rng = np.random.default_rng(11)
    for n in (2, 3, 5, 17, 40):
        u = rng.integers(1, 1600, (500, n)).astype(np.float64)
        d = rng.uniform(0, 200, (500, n)) * 10.0 ** rng.integers(-5, 5, (500, 1))
        assert all(float(np.vdot(a, b)) == float(np.dot(a, b)) for a, b in zip(u, d))


@settings(max_examples=60, deadline=None)
@given(explorations(n_agents=st.integers(2, 4), r_comm=st.sampled_from([0.0, 1.0, 30.0, 200.0, math.inf])
                    | st.floats(0.0, 500.0)))
def test_skipped_contact_tests_change_nothing(exploration):
    """The indexed path's skipped contact tests (no agent can have closed the gap since the last one) give the run
    of testing at every turn: the same contacts, merges and everything else."""
    sc, Y = exploration
    _need_kernels()
    from otbench.engine import paths

    skipping = explore(sc, Y, path="indexed")
    original = paths._LoggedMerges._apart_for
    paths._LoggedMerges._apart_for = lambda self, d: 0.0  # (test again at the next turn, always)
    try:
        every_turn = explore(sc, Y, path="indexed")
    finally:
        paths._LoggedMerges._apart_for = original
    assert runs_equal(skipping, every_turn)


@pytest.mark.parametrize("offset, r_comm", [(0.0, 10.0), (1e9, 10.0), (1e9, 0.0), (0.0, 55.0)])
def test_agents_closing_in_meet_at_the_reference_turn(offset, r_comm):
    """Two agents drawn towards each other's samples (far from the origin too) make contact at the very turns of
    the numpy reference, though the indexed path skips the contact tests while they are still far apart."""
    rng = np.random.default_rng(4)
    Y = np.concatenate([rng.uniform(0.0, 6.0, (40, 2)) + (70.0, 20.0), rng.uniform(0.0, 6.0, (40, 2)) + (10.0, 20.0)])
    Y += offset
    o = offset
    sc = Scenario(domain=(o + 100.0, o + 100.0), means=((o + 50.0, o + 50.0),),
                  covariances=(((1.0, 0.0), (0.0, 1.0)),), mixture_weights=(1.0,), N=80, M=80,
                  starts=((o + 13.0, o + 23.0), (o + 73.0, o + 23.0)), h=2, u_max=1.5, r_comm=r_comm, seed=0)
    a, b, c = _three_paths(sc, Y)
    assert runs_equal(a, b) and runs_equal(a, c)
    assert (len(a.contacts) > 0) == (r_comm > 0)


def test_kernel_objective_is_numpys_dot_or_not_used(monkeypatch):
    """A plan's objective added in the hand-out kernel (where the battery says it is this machine's np.dot) gives
    the run of np.vdot from Python, W~ included, and the battery's verdict agrees with a fresh comparison."""
    _need_kernels()
    from otbench.engine import _dot_kernels as dk

    rng = np.random.default_rng(5)
    agree = True
    for n in range(1, dk.MAX_N + 1):
        u, d = rng.integers(1, 3000, (40, n)).astype(float), rng.uniform(0, 50, (40, n))
        agree &= all(float(dk.short_dot(a, b, n)) == float(np.dot(a, b)) for a, b in zip(u, d))
    assert dk.matches_numpy() == agree or not agree  # (the battery may only be stricter)
    sc = small_scenario(3, 60, 300, 8, r_comm=25.0)
    in_kernel = explore(sc, path="indexed")
    monkeypatch.setattr(dk, "_MATCHES", False)
    from_python = explore(sc, path="indexed")
    assert runs_equal(in_kernel, from_python)
    assert np.array_equal(in_kernel.steps["w_tilde"], from_python.steps["w_tilde"])


@pytest.mark.parametrize("offset", [0.0, 2.0**30])
@pytest.mark.parametrize("r_comm", [10.5, 10.0, 11.0])
def test_head_on_agents_meet_at_the_counted_turn(offset, r_comm):
    """Two agents walking head-on at exactly 1 a turn (literal eq. 8, binary-exact coordinates, also 2**30 from the
    origin) meet at the turn a hand count gives and the reference finds: a contact-test skip longer by even one
    move in a thousand would test too late."""
    _need_kernels()
    o = offset
    Y = np.full((4, 2), (o + 50.0, o + 20.0))
    sc = Scenario(domain=(o + 100.0, o + 40.0), means=((o + 50.0, o + 20.0),), covariances=(((1.0, 0.0), (0.0, 1.0)),),
                  mixture_weights=(1.0,), N=4, M=60, starts=((o + 0.0, o + 20.0), (o + 100.0, o + 20.0)), h=1,
                  u_max=1.0, r_comm=r_comm, seed=0, readings=Readings(motion="literal"))
    a, b, c = _three_paths(sc, Y)
    assert runs_equal(a, b) and runs_equal(a, c)
    # turn n (from 0: agent 0 at step 1, agent 1 at step 1, agent 0 at step 2, ...) tests a gap of 100 - n; the first
    # gap <= r_comm is at n = ceil(100 - r_comm): agent n % 2 at step n // 2 + 1
    n = math.ceil(100 - r_comm)
    first = a.contacts[0]
    assert (first.step, first.agent) == (n // 2 + 1, n % 2)


# -- the indexed path's agent turn in one kernel call (otbench.engine.whole) ----------------------------------


def _whole_and_staged(monkeypatch, sc, Y=None, **kw):
    """The run with the one-call agent turn (the default), and the same run with the staged turn."""
    from otbench.engine.paths import IndexedViews
    from otbench.engine.whole import WholeTurns

    made = []
    init = WholeTurns.__init__
    monkeypatch.setattr(WholeTurns, "__init__", lambda self, *a: (made.append(self), init(self, *a))[1])
    whole = explore(sc, Y, path="indexed", **kw)
    assert made, "the run did not take the one-call agent turn"
    monkeypatch.setattr(IndexedViews, "whole_turns", lambda self, turn, stages: stages)
    return whole, explore(sc, Y, path="indexed", **kw)


def _same_to_the_bit(a, b) -> bool:
    """runs_equal, and W_UB equal bit for bit too (both sides sum with the same kernel)."""
    wa, wb = a.steps["w_ub"], b.steps["w_ub"]
    return runs_equal(a, b) and np.array_equal(wa, wb, equal_nan=True)


@settings(max_examples=25)
@given(explorations(readings_strategy=readings(neighbours="knn")))
def test_the_one_call_agent_turn_is_the_staged_turn(ex):
    """On hypothesis scenarios the one-call agent turn (stages 1-5 in a kernel) gives the staged run, W_UB to the bit."""
    _need_kernels()
    sc, Y = ex
    with pytest.MonkeyPatch.context() as mp:
        whole, staged = _whole_and_staged(mp, sc, Y)
    assert _same_to_the_bit(whole, staged)


@pytest.mark.parametrize("comm,bound", [("relay", "own"), ("relay", "component"), ("pairwise", "component")])
@pytest.mark.parametrize("size,code", [((2, 20, 4, 0), "STAGED"), ((3, 20, 200, 0), "COMPLETE")])
def test_the_one_call_agent_turn_hands_turns_to_python_and_back(monkeypatch, comm, bound, size, code):
    """Turns the kernel leaves to Python (STAGED: few candidates left; COMPLETE: more points to list for the
    hand-out), between merges, keep the staged run."""
    _need_kernels()
    from otbench.engine import _agent_kernels as ak
    from otbench.engine import whole as whole_module

    codes = []
    orig = whole_module.WholeTurns._in_python
    monkeypatch.setattr(whole_module.WholeTurns, "_in_python",
                        lambda self, k, step, code: (codes.append(code), orig(self, k, step, code))[1])
    sc = small_scenario(*size, r_comm=30.0).replace(readings=Readings(comm=comm, bound=bound))
    whole, staged = _whole_and_staged(monkeypatch, sc)
    assert _same_to_the_bit(whole, staged)
    assert getattr(ak, code) in codes
    assert len(whole.contacts) > 0


def test_the_one_call_agent_turn_hands_over_full_tables_on_the_paper_preset(monkeypatch):
    """The paper preset (more rows and merges than the kernel's tables hold, so that Python empties them during
    the run) is the staged run, W_UB to the bit."""
    _need_kernels()
    whole, staged = _whole_and_staged(monkeypatch, paper_scenario())
    assert _same_to_the_bit(whole, staged)
    from otbench.engine import _turn_kernels as tk

    assert len(whole.steps["step"]) > tk.ROW_CAP and len(whole.contacts) > tk.CONT_CAP
    assert tk.ROW_LEN == len(STEP_COLUMNS)


@pytest.mark.parametrize("every", [2, 2**62, 2**63, 10**30])
def test_the_one_call_agent_turn_takes_any_w_ub_every(monkeypatch, every):
    """A w_ub_every past int64 (the kernel's state is int64) gives the staged run and the reference's, not an
    OverflowError."""
    _need_kernels()
    sc = small_scenario(3, 5, 20, 0, r_comm=30.0)
    whole, staged = _whole_and_staged(monkeypatch, sc, w_ub_every=every)
    assert _same_to_the_bit(whole, staged)
    assert runs_equal(whole, explore(sc, path="reference", w_ub_every=every))
