"""Algorithm 1 of Kabir & Lee (2020): decentralized multi-agent exploration.

Each step, agents act one after another (the for-loop of Algorithm 1). Agent
``k``'s turn:

1. exchange views with its contact group (eq. 9): the speed path's ``exchange``;
2. if its view is all zero it has finished and takes no more turns;
3. the strategy's turn (default: the paper's, ``strategies/paper.py``): pick
   candidates, the cheapest of the ``h!`` paths (eq. 4-5), move towards its
   first point (eq. 8) and hand out one robot point's mass (or what the view
   still holds, on the last step) through the per-step solver (LP 7);
4. update ``W~`` and ``W_UB`` (Theorem 1, eq. 7) recursively;
5. record the row and show the observers.

:class:`StagedTurn` is this turn, stage by stage; the indexed path may take it in
one kernel call instead (:class:`otbench.engine.whole.WholeTurns`, the same run).
``T`` is the last step at which any agent handed out mass. Where each stage
lives and how one turn's data flow: ``docs/architecture.md``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from dataclasses import replace

import numpy as np

from .._checks import check_choice
from ..registry import get_solver, solver_class
from ..result import ExplorationResult
from ..scenario import Scenario, draw_samples, validate_samples
from ..steplp import BaseSolver
from . import kernel_cache
from ..errors import InputError, InputTypeError
from .paths import REFERENCE_MAX_H, AutoChoice, HandOut, auto_path, choose_path
from .speedpath import SpeedPath
from .planner import PLANNERS
from .state import Observer, RunState, StepState, resolve_w_ub_every
from .strategy import BaseStrategy, get_strategy

__all__ = ["explore", "ON_FAILURE", "ENGINE_PLANNERS", "ENGINE_PATHS"]

#: What to do when the per-step solver fails: stop the run, or let greedy stand in.
ON_FAILURE = ("stop", "greedy")

#: The ``planner`` values :func:`explore` takes: the faster exact one for each candidate count, or either.
ENGINE_PLANNERS = ("auto", *PLANNERS)

#: The ``path`` values :func:`explore` takes (see :mod:`otbench.engine.paths`).
ENGINE_PATHS = ("auto", "indexed", "compiled", "reference")


def explore(
    scenario: Scenario,
    samples=None,
    *,
    solver: str | BaseSolver = "greedy",
    on_failure: str = "stop",
    observers: Iterable[Observer] = (),
    planner: str = "auto",
    w_ub_every: int | str = "auto",
    progress: Callable[[int], None] | None = None,
    strategy: str | BaseStrategy = "paper",
    path: str = "auto",
) -> ExplorationResult:
    """Run Algorithm 1 on a scenario.

    Parameters
    ----------
    scenario : Scenario
        The problem and the readings to use.
    samples : array, shape (N, 2), optional
        Sample points ``y_j``; drawn from the scenario's mixture with its seed when omitted.
    solver : str or BaseSolver
        The per-step LP solver (a name from ``otbench solvers`` or an instance).
    on_failure : {"stop", "greedy"}
        When the solver fails or returns an infeasible plan: stop the run with
        ``status="solver_failed"`` (default), or use the greedy optimum for
        that step and mark the row ``fallback``.
    observers : iterable of callables
        Each is called with a :class:`StepState` after every agent-step.
    planner : {"auto", "brute", "dp"}
        How the cheapest of the ``c!`` paths (eq. 4-5) is found: ``"brute"``
        scores every ordering (the reference), ``"dp"`` is the exact Held-Karp
        search of :func:`otbench.engine.planner.best_path`, ``"auto"`` the faster
        of the two for each candidate count. All three pick the same goal, ties
        included, so the run does not depend on this.
    w_ub_every : int or "auto"
        Compute ``W_UB`` (an O(N) sum) at every ``w_ub_every``-th time step and
        at the step where an agent's own hand-out empties its view; other rows
        hold NaN (the table of an agent emptied by a merge ends at its last
        computed value; ``ExplorationResult.final_w_ub`` reports W_UB at ``T``,
        with the views then). ``"auto"`` (default): every step up
        to ``N = 5000``, then every ``ceil(N / 5000)``-th
        (:func:`resolve_w_ub_every`). ``W~`` and its running sum are kept at
        every step whatever this is, so nothing else in the run changes.
    progress : callable, optional
        Called with the step number after each time step (for a progress bar).
    strategy : str or BaseStrategy
        The rule for goals and hand-outs (``strategies/``; default ``"paper"``).
    path : {"auto", "indexed", "compiled", "reference"}
        The speed path (:mod:`otbench.engine.paths`); every path gives the same
        run. ``"auto"``: the fastest that supports the choices (``indexed``
        needs the built-in greedy and no observer; ``compiled`` needs numba),
        or the numpy reference with no compiled kernel at all, by
        :func:`~otbench.engine.paths.auto_path`: a pure function of the
        scenario's size, these choices and whether that path's kernels are
        ready (loaded in this process or valid in numba's on-disk cache,
        :func:`~otbench.engine.kernel_cache.state`), never of earlier runs'
        timings. ``otbench warmup`` (:func:`otbench.warmup`) makes them ready;
        see ``docs/architecture.md``. The result's ``path`` and ``path_reason``
        say which path ran and why.

    Returns
    -------
    ExplorationResult

    Notes
    -----
    Masses are integers: a sample starts with ``M`` units, a full step hands
    out ``N`` units and one unit is ``1/(M*N)`` of the total mass, so no
    floating residue keeps a weight "positive" forever. ``W~^k(t)`` is the
    step's LP cost and ``W_UB^k(t) = sum_{q in N_k} [sum_{i<=t} W~^q(i) +
    sum_j n^q_t(y_j) ||x^q_t - y_j||]`` (eq. 7) with ``N_k`` set by
    ``readings.bound``; both are kept in mass x distance.

    ``timings`` holds ``wall_seconds`` (the main loop), ``compile_seconds``
    (compiling or loading the kernels, before the loop: 0 where they were
    loaded in this process already) and the seconds of the loop's stages: ``contact`` (eq. 9),
    ``turn`` (the strategy: candidates, plan, move and hand-out), ``solve``
    (the part of ``turn`` in the per-step solver and its check; NaN on the
    indexed path, whose greedy hand-out is fused with the search), ``bound``
    and ``observe``. Where the whole agent turn is one kernel call (the indexed
    path with the paper's strategy), all of it is in ``turn``: ``contact`` and
    ``bound`` read 0.
    """
    run, views, turn, hand, every, compile_seconds, choice = _prepare(
        scenario, samples, solver, on_failure, observers, planner, w_ub_every, strategy, path)
    result = _loop(run, views, turn, hand, every, compile_seconds, tuple(observers), progress)
    return replace(result, path=views.name + (" (numpy only)" if choice.numpy_only else ""), path_reason=choice.reason)


def _loop(run, views: SpeedPath, turn, hand, every, compile_seconds, observers, progress) -> ExplorationResult:
    """The loop of Algorithm 1 (steps 1-5 of the module docstring), from the prepared run."""
    t_start = time.perf_counter()
    turns = _steps(run, views, turn, every, observers, progress)
    return run.result(hand.solver.name, _timings(time.perf_counter() - t_start, compile_seconds, turns.seconds(),
                                                 views))


def _steps(run, views: SpeedPath, turn, every, observers, progress, last: float = math.inf):
    """Steps 1, 2, ... of Algorithm 1 until the run ends (or after step ``last``); returns the turns object."""
    stages = StagedTurn(run, views, turn, every, observers)
    turns = views.whole_turns(turn, stages)  # (stages, or the path's own whole turn)
    play = turns.play
    agents = range(run.n_agents)
    step = 0
    while run.status == "completed" and step < last:
        step += 1
        if step > run.M:  # (the guard reads the run's state)
            turns.sync()
        run.check_step(step)
        acted = False
        for k in agents:  # Algorithm 1: the agents one after another, in index order
            outcome = play(k, step)  # stages 1-5 of agent k's turn
            if outcome is None:  # (the per-step solver failed: the run stops here)
                break
            acted = acted or outcome
        if not acted:
            break
        if progress is not None:
            progress(step)
    turns.sync()
    return turns


class StagedTurn:
    """One agent's turn of Algorithm 1, stage by stage (steps 1-5 of the module docstring), timed per stage.

    ``turn(k, step) -> Turn`` is the strategy's stage 3. :meth:`play` returns True
    when the agent took its turn, False when it had none (it had finished, or it
    finishes now), None when the per-step solver failed (the run stops).
    """

    def __init__(self, run: RunState, views: SpeedPath, turn, every: int, observers: tuple):
        self.run, self.views, self.turn, self.every, self.observers = run, views, turn, every, observers
        self.done, self.totals, self.exchange = run.done, run.totals, views.exchange
        self.t = [0.0, 0.0, 0.0, 0.0]  # seconds in contact, turn, bound, observe

    def play(self, k: int, step: int) -> bool | None:
        """Agent ``k``'s turn of ``step``: True if it took it, False if it had none, None if the run must stop."""
        if self.done[k]:
            return False
        t0 = time.perf_counter()
        group = self.exchange(k, step)  # 1. contact and merge (eq. 9)
        t1 = time.perf_counter()
        self.t[0] += t1 - t0
        return self.after_contact(k, step, group, self.turn, t1)

    def after_contact(self, k: int, step: int, group: list[int], turn, t1: float) -> bool | None:
        """Stages 2-5 of agent ``k``'s turn, once its contact group is known (``t1``: the clock then)."""
        run, clock, t = self.run, time.perf_counter, self.t
        if self.totals[k] == 0:  # 2. its view is empty: the agent has finished
            run.finish(k)
            return False
        tr = turn(k, step)  # 3. candidates, plan (eq. 4-5), move (eq. 8), hand-out (LP 7)
        t2 = clock()
        t[1] += t2 - t1
        if tr.failure is not None:
            run.fail(step, k, tr.failure)
            return None
        w_tilde = run.advance(k, tr)  # 4. W~ and Theorem 1's bound (eq. 7)
        w_ub = _w_ub(run, self.views, k, group) if step % self.every == 0 or self.totals[k] == 0 else math.nan
        run.record(step, k, tr, w_tilde, w_ub)
        t3 = clock()
        t[2] += t3 - t2
        if self.observers:  # 5. the observers
            _notify(self.observers, run, self.views, step, k, group, tr, w_tilde, w_ub)
            t[3] += clock() - t3
        return True

    def seconds(self) -> dict[str, float]:
        """Seconds spent in each stage so far."""
        return dict(zip(("contact", "turn", "bound", "observe"), self.t))

    def sync(self) -> None:
        """Nothing to hand back: every stage writes the run's state as it goes."""


def _w_ub(run: RunState, views: SpeedPath, k: int, group: list[int]) -> float:
    """``W_UB^k(t)`` (Theorem 1, eq. 7): the sum over ``N_k`` (``k`` alone, or its contact group) of
    ``sum_{i<=t} W~^q(i) + sum_j n^q_t(y_j) ||x^q_t - y_j||``, in mass x distance."""
    if run.own_bound:
        return run.cum_w_tilde[k] + views.remaining_cost(k) * run.unit
    w_ub = 0.0
    for q in group:
        w_ub += run.cum_w_tilde[q] + views.remaining_cost(q) * run.unit
    return w_ub


def _prepare(scenario, samples, solver, on_failure, observers, planner, w_ub_every, strategy, path):
    """Check every argument, pick the speed path, warm its kernels up, then set up the state and the turn."""
    if not isinstance(scenario, Scenario):
        raise InputTypeError(f"scenario must be a Scenario, got {type(scenario).__name__}")
    check_choice("on_failure", on_failure, ON_FAILURE)
    check_choice("planner", planner, ENGINE_PLANNERS)
    check_choice("path", path, ENGINE_PATHS)
    Y = draw_samples(scenario) if samples is None else validate_samples(scenario, samples)
    solver_obj = _solver(solver)
    strat = get_strategy(strategy)
    every = resolve_w_ub_every(w_ub_every, scenario.N)
    # the fallback is the registry's own greedy, not merely a solver named "greedy"
    trusted = type(solver_obj) is solver_class("greedy")
    fallback = get_solver("greedy") if on_failure == "greedy" and not trusted else None
    observers = tuple(observers)
    choice, kern, key = _pick_path(path, scenario, strat, planner, trusted, bool(observers))
    compile_seconds = 0.0
    if kern is not None and not kernel_cache.loaded(key):
        compile_seconds = _warm_up(scenario, Y, choice.cls, kern, strat, planner, observers, key)
    hand = HandOut(solver_obj, fallback, trusted, bool(observers))
    run, views, turn = _build(scenario, Y, choice.cls, kern, hand, strat, planner, every)
    return run, views, turn, hand, every, compile_seconds, choice


def _build(scenario, Y, cls, kern, hand: HandOut, strat, planner: str, every: int):
    """The run's state, its speed path ``cls`` (its kernels ``kern``, or None: no compiled code at all, the step
    solver's and ``check_plan``'s included) and the strategy's turn."""
    rd = scenario.readings
    run = RunState(scenario, Y)
    n_select = scenario.h if rd.neighbours == "knn" else max(scenario.h, rd.max_candidates)
    views = cls(run, kern, comm=rd.comm, r_comm=scenario.r_comm, n_select=n_select, every=every,
                bounded_moves=strat.bounded_moves, solver_kernels=kern is not None)
    # (W_UB at step 0 by the reference's own expression on every path: the views are full)
    run.record_start([float(np.dot(run.views[k], np.hypot(views.Yx - x, views.Yy - y))) * run.unit
                      for k, (x, y) in enumerate(run.positions)])
    return run, views, strat.start(run, views, hand, planner)


def _pick_path(path: str, scenario, strat, planner: str, greedy: bool, observers: bool):
    """``(choice, kernels, key)``: the path that runs (:class:`AutoChoice`), the kernel module (None: no compiled
    code in this run) and the run's kernel set (:func:`~otbench.engine.kernel_cache.kernel_key`).

    For ``path="auto"`` the choice is :func:`auto_path`'s, made before numba is imported: a run that takes the
    numpy reference never imports it."""
    if path == "auto":
        fast = choose_path(_auto(strat), kernels=kernel_cache.numba_available(), greedy=greedy, observers=observers)
    else:
        fast = None
    if fast is not None and fast.name != "reference":
        _check_strategy_path(strat, fast)
        key = kernel_cache.kernel_key(scenario, fast.name, strat, planner)
        ok = "reference" in strat.paths and scenario.h <= REFERENCE_MAX_H
        choice = auto_path(fast, scenario, cache=kernel_cache.state(key), reference_ok=ok)
        if choice.numpy_only:
            return choice, None, key
    from . import _kernels as kernels_module  # (imported here: `import otbench` stays numba-free)

    kern = kernels_module.load()
    if path != "auto":
        cls = choose_path(path, kernels=kern is not None, greedy=greedy, observers=observers)
        choice = AutoChoice(cls, False, "asked for")
    elif fast is None or fast.name == "reference" or kern is None:
        cls = choose_path(_auto(strat), kernels=kern is not None, greedy=greedy, observers=observers)
        choice = auto_path(cls, scenario, cache="absent", reference_ok=True)
    _check_strategy_path(strat, choice.cls)
    return choice, kern, kernel_cache.kernel_key(scenario, choice.cls.name, strat, planner)


def _check_strategy_path(strat, cls) -> None:
    if cls.name not in strat.paths:
        raise InputError(f"strategy {strat.name!r} runs on the path(s) {', '.join(strat.paths)}, not {cls.name!r}")


def _warm_up(scenario, Y, cls, kern, strat, planner, observers, key: str, steps: int = 3) -> float:
    """Seconds to compile or load the kernels of this run (the kernel set ``key``), spent before its loop.

    A kernel compiles (or loads from numba's cache) on its first call. The
    first ``steps`` steps of the same scenario, samples, path and strategy with
    ``r_comm = inf`` (so that the merges run too) make those first calls and
    take no other code path (a shortened run, e.g. ``M = 2``, would compile
    kernels the real run never calls), so that ``wall_seconds`` times the
    exploration only. They run the registry's greedy and a fresh instance of the
    strategy, never the caller's solver or observers (a solver that counts its
    calls sees only the run's). Branches the first steps do not reach compile
    later, inside the loop. Then the kernel set is named in numba's cache
    folder (:func:`~otbench.engine.kernel_cache.record`), so that
    :func:`~otbench.engine.kernel_cache.state` reads it as ready.
    """
    t0 = time.perf_counter()
    sc = scenario.replace(r_comm=math.inf)
    watch = (lambda s: None,) if observers else ()
    hand = HandOut(get_solver("greedy"), None, True, bool(watch))
    every = resolve_w_ub_every("auto", sc.N)
    run, views, turn = _build(sc, Y, cls, kern, hand, type(strat)(**strat.params), planner, every)
    _steps(run, views, turn, every, watch, None, last=steps)
    seconds = time.perf_counter() - t0
    kernel_cache.record(key)
    return seconds


def _auto(strat: BaseStrategy) -> str:
    """``path="auto"`` for a strategy: the fastest path overall, or the fastest the strategy runs on."""
    return "auto" if "indexed" in strat.paths else strat.paths[0]


def _solver(solver) -> BaseSolver:
    if isinstance(solver, str):
        return get_solver(solver)
    if isinstance(solver, BaseSolver):
        return solver
    raise InputTypeError(f"solver must be a solver name or a BaseSolver, got {type(solver).__name__}")


def _notify(observers, run, views, step, k, group, tr, w_tilde, w_ub) -> None:
    all_views, distances = views.observed()
    state = StepState(
        step=step, agent=k, previous=tr.previous, position=tr.position, goal=tr.goal, candidates=tr.candidates,
        group=tuple(group), problem=tr.problem, plan=tr.plan, fallback=tr.fallback, w_tilde=w_tilde, w_ub=w_ub,
        views=all_views, distances=distances, positions=tuple(run.positions), cum_w_tilde=tuple(run.cum_w_tilde),
    )
    for obs in observers:
        obs(state)


def _timings(wall: float, compile_seconds: float, t: dict[str, float], views) -> dict[str, float]:
    return {"wall_seconds": wall, "compile_seconds": compile_seconds,
            **{f"{name}_seconds": v for name, v in t.items()}, "solve_seconds": views.solve_seconds}
