"""Algorithm 1 of Kabir & Lee (2020): decentralized multi-agent exploration.

Each step, agents act one after another (the for-loop of Algorithm 1). Agent
``k``'s turn:

1. exchange views with its contact group (eq. 9, :mod:`otbench.contact`);
2. if its view is all zero it has finished and takes no more turns;
3. pick candidates (:mod:`otbench.neighbours`) and the cheapest of the ``h!``
   paths (eq. 4-5, :mod:`otbench.planner`);
4. move towards the goal (eq. 8, :mod:`otbench.motion`);
5. hand out one robot point's mass (or what its view still holds, on the last
   step) through the per-step solver (LP 7, :mod:`otbench.steplp`);
6. update ``W~`` and ``W_UB`` (Theorem 1, eq. 7) recursively.

``T`` is the last step at which any agent handed out mass.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from ._checks import check_choice
from .contact import contact_group, merge_views
from .motion import move
from .neighbours import select_candidates
from .planner import best_path
from .registry import get_solver
from .result import STEP_COLUMNS, ContactEvent, ExplorationResult
from .scenario import Scenario, draw_samples, validate_samples
from .steplp import BaseSolver, StepLPResult, StepProblem, check_plan

__all__ = ["explore", "StepState", "Observer", "ON_FAILURE"]

#: What to do when the per-step solver fails: stop the run, or let greedy stand in.
ON_FAILURE = ("stop", "greedy")


@dataclass(frozen=True, eq=False)
class StepState:
    """What an observer sees after each agent-step.

    Arrays are read-only views into the engine's state: copy what you keep.

    Attributes
    ----------
    step, agent : int
        Which agent-step this is (steps count from 1).
    previous, position : (float, float)
        Position before and after the move.
    goal : int
        Sample index of the goal point.
    candidates : ndarray
        Candidate sample indices, ordered by (distance, index).
    group : tuple of int
        The agents whose views were exchanged at the start of this turn.
    problem : StepProblem
        The LP (7) that was solved (weights before the update).
    plan : StepLPResult
        The plan applied.
    fallback : bool
        Whether greedy stood in for a failed solver.
    w_tilde, w_ub : float
        This step's ``W~^k`` and the bound ``W_UB^k`` after it.
    views : ndarray, shape (n_agents, N)
        Every agent's view after the update (integer units).
    distances : ndarray, shape (n_agents, N)
        Every agent's distances to the samples from its current position.
    positions : tuple of (float, float)
        Every agent's current position.
    cum_w_tilde : tuple of float
        Every agent's ``sum_i W~^q(i)`` so far.
    """

    step: int
    agent: int
    previous: tuple[float, float]
    position: tuple[float, float]
    goal: int
    candidates: np.ndarray
    group: tuple[int, ...]
    problem: StepProblem
    plan: StepLPResult
    fallback: bool
    w_tilde: float
    w_ub: float
    views: np.ndarray
    distances: np.ndarray
    positions: tuple[tuple[float, float], ...]
    cum_w_tilde: tuple[float, ...]


Observer = Callable[[StepState], None]


def _readonly(a: np.ndarray) -> np.ndarray:
    v = a.view()
    v.flags.writeable = False
    return v


def explore(
    scenario: Scenario,
    samples: np.ndarray | None = None,
    *,
    solver: str | BaseSolver = "greedy",
    on_failure: str = "stop",
    observers: Iterable[Observer] = (),
) -> ExplorationResult:
    """Run Algorithm 1 on a scenario.

    Parameters
    ----------
    scenario : Scenario
        The problem and the readings to use.
    samples : array, shape (N, 2), optional
        Sample points ``y_j``; drawn from the scenario's mixture with its seed
        when omitted.
    solver : str or BaseSolver
        The per-step LP solver (a name from ``otbench solvers`` or an instance).
    on_failure : {"stop", "greedy"}
        When the solver fails or returns an infeasible plan: stop the run with
        ``status="solver_failed"`` (default), or use the greedy optimum for
        that step and mark the row ``fallback``.
    observers : iterable of callables
        Each is called with a :class:`StepState` after every agent-step.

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
    ``readings.bound``; both are kept in mass x distance. The cumulative term
    is recursive and the remaining-mass term one O(N) dot product per step.
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario must be a Scenario, got {type(scenario).__name__}")
    check_choice("on_failure", on_failure, ON_FAILURE)
    Y = draw_samples(scenario) if samples is None else validate_samples(scenario, samples)
    if isinstance(solver, str):
        solver_obj = get_solver(solver)
    elif isinstance(solver, BaseSolver):
        solver_obj = solver
    else:
        raise TypeError(f"solver must be a solver name or a BaseSolver, got {type(solver).__name__}")
    greedy = solver_obj if solver_obj.name == "greedy" else get_solver("greedy")
    observers = tuple(observers)

    sc, rd = scenario, scenario.readings
    n_a, N, M, h = sc.n_agents, sc.N, sc.M, sc.h
    unit = sc.unit_scale
    cap = N
    Yx = np.ascontiguousarray(Y[:, 0])
    Yy = np.ascontiguousarray(Y[:, 1])
    bx = np.empty(N)
    by = np.empty(N)

    views = np.full((n_a, N), M, dtype=np.int64)
    dist = np.empty((n_a, N))
    pos = [tuple(p) for p in sc.starts]
    for k in range(n_a):
        np.hypot(Yx - pos[k][0], Yy - pos[k][1], out=dist[k])
    totals = [M * N] * n_a
    done = [False] * n_a
    cum_wt = [0.0] * n_a
    steps_k = [0] * n_a
    depleted_at = np.full(N, -1, dtype=np.int64)
    contacts: list[ContactEvent] = []

    rows = n_a * (M + 1)
    tab = {
        "step": np.zeros(rows, np.int64),
        "agent": np.zeros(rows, np.int64),
        "x": np.zeros(rows),
        "y": np.zeros(rows),
        "goal": np.full(rows, -1, np.int64),
        "n_candidates": np.zeros(rows, np.int64),
        "handed_units": np.zeros(rows, np.int64),
        "w_tilde": np.zeros(rows),
        "w_ub": np.zeros(rows),
        "view_mass": np.zeros(rows),
        "fallback": np.zeros(rows, bool),
    }
    col = [tab[c] for c in STEP_COLUMNS]
    r = 0
    for k in range(n_a):
        w_ub0 = float(np.dot(views[k], dist[k])) * unit
        for c, v in zip(col, (0, k, pos[k][0], pos[k][1], -1, 0, 0, 0.0, w_ub0, 1.0, False)):
            c[r] = v
        r += 1

    stage = dict.fromkeys(("contact", "select", "plan", "move", "solve", "update", "bound", "observe"), 0.0)
    status, message = "completed", ""
    comm_on = rd.comm != "off"
    own_bound = rd.bound == "own"
    clock = time.perf_counter
    t_start = clock()
    step = 0
    running = True
    while running:
        step += 1
        if step > M:  # cannot happen: each step hands out N units of at most M*N
            raise RuntimeError(f"internal error: exploration did not end within M = {M} steps")
        acted = False
        for k in range(n_a):
            if done[k]:
                continue
            t0 = clock()
            group: list[int] = [k]
            if comm_on:
                present = [(not done[q]) or rd.finished_agents_communicate for q in range(n_a)]
                group = contact_group(k, pos, present, sc.r_comm, rd.comm)
                if len(group) > 1:
                    merge_views(views, k, group, rd.comm)
                    if rd.comm == "relay":
                        tot = int(views[k].sum())
                        for q in group:
                            totals[q] = tot
                    else:
                        for q in group:
                            totals[q] = int(views[q].sum())
                    for q in group:
                        if totals[q] == 0:
                            done[q] = True
                    contacts.append(ContactEvent(step, k, tuple(group)))
            t1 = clock()
            stage["contact"] += t1 - t0
            if totals[k] == 0:
                done[k] = True
                continue

            view = views[k]
            dk = dist[k]
            cands = select_candidates(
                dk, view, h, mode=rd.neighbours, r0=sc.r0, delta=sc.delta, max_candidates=rd.max_candidates
            )
            t2 = clock()
            choice = best_path(np.asarray(pos[k]), Y[cands], view[cands])
            goal = int(cands[choice.order[0]])
            t3 = clock()
            prev = pos[k]
            new = move(prev, (float(Yx[goal]), float(Yy[goal])), sc.u_max, sc.dt, rd.motion)
            np.subtract(Yx, new[0], out=bx)
            np.subtract(Yy, new[1], out=by)
            np.hypot(bx, by, out=dk)
            t4 = clock()

            mass = min(cap, totals[k])
            problem = StepProblem(distances=_readonly(dk), weights=_readonly(view), cap=cap, mass=mass)
            plan = solver_obj.solve(problem)
            problem_msg = check_plan(problem, plan) if plan.success else f"status {plan.status}: {plan.message}"
            fallback = False
            if problem_msg is not None:
                if on_failure == "greedy" and solver_obj is not greedy:
                    plan = greedy.solve(problem)
                    fallback = True
                else:
                    status = "solver_failed"
                    message = f"step {step}, agent {k}: solver {solver_obj.name!r}: {problem_msg}"
                    stage["solve"] += clock() - t4
                    running = False
                    break
            t5 = clock()

            idx, units = plan.indices, plan.units
            view[idx] -= units
            totals[k] -= mass
            zeroed = idx[view[idx] == 0]
            if zeroed.size:
                fresh = zeroed[depleted_at[zeroed] < 0]
                depleted_at[fresh] = step
            pos[k] = new
            steps_k[k] += 1
            t6 = clock()

            w_tilde = float(np.dot(units, dk[idx])) * unit
            cum_wt[k] += w_tilde
            if own_bound:
                w_ub = cum_wt[k] + float(np.dot(view, dk)) * unit
            else:
                w_ub = sum(cum_wt[q] + float(np.dot(views[q], dist[q])) * unit for q in group)
            t7 = clock()

            for c, v in zip(
                col,
                (step, k, new[0], new[1], goal, len(cands), mass, w_tilde, w_ub, totals[k] * unit, fallback),
            ):
                c[r] = v
            r += 1
            if totals[k] == 0:
                done[k] = True
            acted = True
            stage["select"] += t2 - t1
            stage["plan"] += t3 - t2
            stage["move"] += t4 - t3
            stage["solve"] += t5 - t4
            stage["update"] += t6 - t5
            stage["bound"] += t7 - t6
            if observers:
                state = StepState(
                    step=step,
                    agent=k,
                    previous=prev,
                    position=new,
                    goal=goal,
                    candidates=cands,
                    group=tuple(group),
                    problem=problem,
                    plan=plan,
                    fallback=fallback,
                    w_tilde=w_tilde,
                    w_ub=w_ub,
                    views=_readonly(views),
                    distances=_readonly(dist),
                    positions=tuple(pos),
                    cum_w_tilde=tuple(cum_wt),
                )
                for obs in observers:
                    obs(state)
                stage["observe"] += clock() - t7
        if not acted:
            step -= 1
            break
    wall = clock() - t_start

    steps = {c: a[:r] for c, a in tab.items()}
    for a in steps.values():
        a.setflags(write=False)
    views.setflags(write=False)
    depleted_at.setflags(write=False)
    T = int(steps["step"].max()) if r > n_a else 0
    return ExplorationResult(
        scenario=sc,
        solver=solver_obj.name,
        samples=Y,
        T=T,
        steps_per_agent=tuple(steps_k),
        status=status,
        message=message,
        steps=steps,
        contacts=tuple(contacts),
        final_weights=views,
        depleted_at=depleted_at,
        timings={"wall_seconds": wall, **{f"{k}_seconds": v for k, v in stage.items()}},
    )
