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

Speed. With numba installed the loop calls compiled kernels
(:mod:`otbench._kernels`) in place of the numpy stage functions; the stage
functions stay the reference and every path gives the same run bit for bit:
T, every goal, position and weight (``OTBENCH_DISABLE_NUMBA=1`` forces the
numpy path). The one exception is the reported ``W_UB`` on the indexed path,
summed by its own loop, which agrees to rounding (1e-12 relative is tested).
There are three paths:

* ``reference`` (no numba): the numpy stage functions, every distance every step;
* ``compiled`` (any solver, or observers): kernels, every distance every step
  (solvers and observers read them), and per agent the nearest points of
  positive weight from its last distance pass: views only decrease, so the
  next turn's candidates and the solver's ``problem.nearest`` come from that
  list without another O(N) scan;
* ``indexed`` (the built-in greedy, no observer): nothing reads all N
  distances, so none are computed. Each agent keeps a uniform grid over the
  points of positive weight of its view (:mod:`otbench.spatial`, lazy
  deletion) and finds the points it needs, nearest first, in a few cells; the
  greedy fill (Proposition 1) runs on that list. A step then costs
  O(h log + the cells it touches) instead of O(N), except the bound's O(N)
  sum, computed every ``w_ub_every`` steps.

The compiled paths merge views (eq. 9) through a log of the entries hand-outs
changed: agents that merged at some point hold equal views then, so their
next merge needs only the entries logged since, not all N.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace

import numpy as np

from ._checks import check_choice, check_int
from .contact import contact_group, merge_views
from .motion import move
from .neighbours import count_in_circle, select_candidates
from .planner import PLANNERS, best_path, permutations, resolve_planner
from .registry import get_solver, solver_class
from .result import STEP_COLUMNS, ContactEvent, ExplorationResult
from .scenario import Scenario, draw_samples, validate_samples
from .spatial import grid_layout
from .steplp import BaseSolver, StepLPResult, StepProblem, check_plan

__all__ = ["explore", "StepState", "Observer", "ON_FAILURE", "ENGINE_PLANNERS", "resolve_w_ub_every", "W_UB_EVERY_N"]

#: What to do when the per-step solver fails: stop the run, or let greedy stand in.
ON_FAILURE = ("stop", "greedy")

#: The ``planner`` values :func:`explore` takes: the faster exact one for each candidate count, or either.
ENGINE_PLANNERS = ("auto", *PLANNERS)

#: ``w_ub_every="auto"`` logs W_UB at every step up to this many samples, and at every
#: ``ceil(N / W_UB_EVERY_N)``-th step above (see :func:`resolve_w_ub_every`).
W_UB_EVERY_N = 5_000


def resolve_w_ub_every(w_ub_every: int | str, N: int) -> int:
    """Every how many steps W_UB is computed: ``w_ub_every`` itself, or for ``"auto"`` by ``N``.

    ``"auto"`` is ``ceil(N / W_UB_EVERY_N)``: every step up to ``N = 5000``
    (the paper's ``N = 1600`` included), every 20th at ``N = 100,000``, so that
    the bound's O(N) sum costs about the same per step at every size (a few
    microseconds: about 2 ns per sample still holding weight).
    """
    if isinstance(w_ub_every, str):
        if w_ub_every != "auto":
            raise ValueError(f"w_ub_every must be 'auto' or an integer >= 1, got {w_ub_every!r}")
        return max(1, -(-N // W_UB_EVERY_N))
    return check_int("w_ub_every", w_ub_every, low=1)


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
        The LP (7) that was solved; its ``weights`` are a copy taken before
        the update (``nearest`` is the engine's live buffer).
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

#: dtype of each column of the per-step table.
_COLUMN_DTYPES = {
    "step": np.int64,
    "agent": np.int64,
    "x": np.float64,
    "y": np.float64,
    "goal": np.int64,
    "n_candidates": np.int64,
    "handed_units": np.int64,
    "w_tilde": np.float64,
    "w_ub": np.float64,
    "view_mass": np.float64,
    "fallback": np.bool_,
}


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
    planner: str = "auto",
    w_ub_every: int | str = "auto",
    progress: Callable[[int], None] | None = None,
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
    planner : {"auto", "brute", "dp"}
        How the cheapest of the ``c!`` paths (eq. 4-5) is found: ``"brute"``
        scores every ordering (the reference), ``"dp"`` is the exact
        Held-Karp search of :func:`otbench.planner.best_path`, ``"auto"`` the
        faster of the two for each candidate count. All three pick the same
        goal, ties included, so the run does not depend on this.
    w_ub_every : int or "auto"
        Compute ``W_UB`` (an O(N) sum) at every ``w_ub_every``-th time step and
        at the step where an agent's own hand-out empties its view; other rows
        hold NaN (an agent emptied by a merge keeps its last computed value:
        ``ExplorationResult.final_w_ub``). ``"auto"`` (default): every step up
        to ``N = 5000``, then every ``ceil(N / 5000)``-th
        (:func:`resolve_w_ub_every`). ``W~`` and its running sum are kept at
        every step whatever this is, so nothing else in the run changes.
    progress : callable, optional
        Called with the step number after each time step (for a progress
        bar). Unlike an observer it sees no state, so the run keeps the
        indexed path.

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

    ``timings`` holds ``wall_seconds`` (the main loop) and the seconds spent in
    each stage: ``contact`` (eq. 9), ``select``, ``plan``, ``move`` (which
    includes the new distances), ``solve`` (the solver and
    :func:`~otbench.steplp.check_plan`), ``update``, ``bound`` and ``observe``.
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
    # the fallback is the registry's own greedy, not merely a solver named "greedy"
    greedy = solver_obj if type(solver_obj) is solver_class("greedy") else get_solver("greedy")
    observers = tuple(observers)

    sc, rd = scenario, scenario.readings
    n_a, N, M, h = sc.n_agents, sc.N, sc.M, sc.h
    every = resolve_w_ub_every(w_ub_every, N)
    check_choice("planner", planner, ENGINE_PLANNERS)
    unit = sc.unit_scale
    cap = N
    Yx = np.ascontiguousarray(Y[:, 0], dtype=np.float64)
    Yy = np.ascontiguousarray(Y[:, 1], dtype=np.float64)
    Yc = np.ascontiguousarray(Y, dtype=np.float64)  # (x, y) side by side: one cache line per point
    # compiled kernels (numba) when installed, else the numpy reference stage functions
    from ._kernels import load as _load_kernels  # (imported here: `import otbench` stays numba-free)

    kern = _load_kernels()
    # The indexed path: the registry's own greedy (not merely a solver named
    # "greedy"), no observer, and the kernels. Nothing then reads the distances
    # from an agent to all N points, so none are computed but for the bound.
    trusted = type(solver_obj) is solver_class("greedy")
    indexed = kern is not None and trusted and not observers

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
    # Per-agent row views, made once: the engine writes through them, solvers and
    # observers get read-only views of the same memory.
    view_rows = list(views)
    dist_rows = list(dist)
    ro_views = [_readonly(v) for v in view_rows]
    ro_dists = [_readonly(d) for d in dist_rows]
    # The compiled paths keep, per agent, `near_buf[k][:near_cnt[k]]`: the nearest
    # points of positive weight in (distance, index) order from the agent's last
    # search (`complete[k]`: all of them; `near_cnt[k] == 0`: no list). Views only
    # decrease, so the points of the list still positive, in order, begin the
    # current order: the next turn's candidates (same position) come from it, and
    # so does the solver's `problem.nearest` (the greedy fill, indexed).
    n_select = h if rd.neighbours == "knn" else max(h, rd.max_candidates)
    n_near = n_select + 8
    near_buf = [np.empty(n_near, np.int64) for _ in range(n_a)]
    near_dst = [np.empty(n_near) for _ in range(n_a)]  # (indexed: their distances)
    near_cnt = [0] * n_a
    complete = [False] * n_a
    if kern is not None:
        # float64 mirror of the views for the bound's np.dot: the same int64 -> float64
        # cast np.dot(views[k], dist[k]) does internally, done once instead of every step
        viewsf = views.astype(np.float64)
        dot_rows = list(viewsf)
    else:
        viewsf = None
        dot_rows = view_rows
    if indexed:
        grid = grid_layout(Yc)
        slots = [grid.order.copy() for _ in range(n_a)]
        live = [grid.counts.copy() for _ in range(n_a)]
        # where each agent last searched, and the distance of the nearest positive point it found:
        # no point of positive weight lies closer than (that distance - how far the agent moved since)
        q_pos = list(pos)
        q_d1 = [0.0] * n_a
        k_grid, k_grid_many = kern.grid_nearest, kern.grid_nearest_many

        def search(k: int, x: float, y: float, buf_i: np.ndarray, buf_d: np.ndarray) -> int:
            """The nearest positive points from (x, y) into the buffers (grid, with the empty disc)."""
            qx, qy = q_pos[k]
            r_empty = 0.0
            if near_cnt[k]:
                moved = math.hypot(x - qx, y - qy)
                # (less a margin for the rounding of both terms, relative to their size)
                r_empty = q_d1[k] - moved - 1e-9 * (q_d1[k] + moved)
            c = k_grid(Yc, x, y, view_rows[k], slots[k], live[k], grid.cell_start, grid.x0, grid.y0,
                       grid.cs, grid.gx, grid.gy, grid.slack, max(r_empty, 0.0), buf_i, buf_d)
            q_pos[k] = (x, y)
            q_d1[k] = float(buf_d[0]) if c else 0.0
            return c

        for k in range(n_a):
            c = search(k, pos[k][0], pos[k][1], near_buf[k], near_dst[k])
            near_cnt[k], complete[k] = c, c < n_near
        plan_idx = np.empty(n_near, np.int64)
        plan_units = np.empty(n_near, np.int64)
        plan_d = np.empty(n_near)
        k_fill, k_cands_d, k_mass_dist = kern.greedy_from_list, kern.candidates_with_d, kern.mass_distance_sum
        # for the bound: each agent's `active[k][:n_active[k]]` (increasing) holds every positive
        # point of its view, compacted each time the bound is computed
        active = [np.arange(N, dtype=np.int64) for _ in range(n_a)]
        n_active = [N] * n_a
    elif kern is not None:
        for k in range(n_a):
            nk, _, n_pos = kern.nearest_positive(dist[k], views[k], n_near)
            if n_pos > 0:
                near_buf[k][: len(nk)] = nk
                near_cnt[k], complete[k] = len(nk), n_pos <= n_near
    bx = np.empty(N)
    by = np.empty(N)
    # The compiled paths merge views through a log of the entries hand-outs changed:
    # agents merged at log position s hold equal views then (`sync_id`), so their next
    # merge needs only the entries logged since s (kernels.merge_views_logged).
    comm, comm_on = rd.comm, rd.comm != "off"
    logging = kern is not None and comm_on
    log_j = np.empty(1024 if logging else 1, np.int64)
    log_len = 0
    P = np.array(pos, dtype=np.float64).reshape(n_a, 2)  # (the positions again, for the contact kernel)
    present_arr = np.ones(n_a, np.bool_)  # (not done, or finished agents communicate)
    sync_id = [-1] * n_a
    sync_pos = [0] * n_a
    next_sync = 0

    # The per-step table is collected as rows of Python scalars and made into
    # columns at the end (one ndarray per column, dtypes as in STEP_COLUMNS).
    rows_out: list[tuple] = []
    append_row = rows_out.append
    for k in range(n_a):
        w_ub0 = float(np.dot(views[k], dist[k])) * unit
        append_row((0, k, pos[k][0], pos[k][1], -1, 0, 0, 0.0, w_ub0, 1.0, False))

    t_select = t_plan = t_move = t_solve = t_update = t_bound = t_contact = t_observe = 0.0
    status, message = "completed", ""
    fac = rd.finished_agents_communicate
    r_comm = sc.r_comm
    own_bound = rd.bound == "own"
    knn = rd.neighbours == "knn"
    mode, r0, delta, max_cand = rd.neighbours, sc.r0, sc.delta, rd.max_candidates
    u_max, dt, motion = sc.u_max, sc.dt, rd.motion
    solve = solver_obj.solve
    int64 = np.dtype(np.int64)
    hypot = np.hypot  # (agent distances on the numpy path: C hypot, as contact.neighbours_of and the kernels)
    nan = math.nan
    np_empty, np_dot = np.empty, np.dot
    others = [tuple(q for q in range(n_a) if q != k) for k in range(n_a)]
    Yx_list, Yy_list = Yx.tolist(), Yy.tolist()  # (the same floats, read without numpy scalars)
    perms_of: dict[int, np.ndarray] = {}  # (filled as needed: 10! orderings take 290 MB)
    methods = {c: resolve_planner(planner, c, compiled=kern is not None) for c in range(1, n_select + 1)}
    if kern is not None:
        k_candidates, k_nearest, k_goal = kern.candidates_into, kern.nearest_positive, kern.best_goal
        k_hypot_nearest, k_apply_log = kern.hypot_nearest, kern.apply_plan_logged
        k_contact = kern.contact_group
        if "dp" in methods.values():
            from ._plan_kernels import best_goal_dp as k_goal_dp
    clock = time.perf_counter
    t_start = clock()
    step = 0
    running = True
    while running:
        step += 1
        if step > M and not all(done):  # cannot happen: each step hands out N units of at most M*N
            raise RuntimeError(f"internal error: exploration did not end within M = {M} steps")
        acted = False
        for k in range(n_a):
            if done[k]:
                continue
            t0 = clock()
            group: list[int] = [k]
            if comm_on and kern is not None:
                g_arr = k_contact(P, present_arr, k, r_comm, comm == "relay")
                if len(g_arr) > 1:
                    group = g_arr.tolist()
            elif comm_on:
                # contact_group is [k] unless some present agent is within r_comm (same test, d_kq <= r_comm)
                xk, yk = pos[k]
                for q in others[k]:
                    if fac or not done[q]:
                        xq, yq = pos[q]
                        if hypot(xq - xk, yq - yk) <= r_comm:
                            break
                else:
                    q = -1
                if q >= 0:
                    present = [(not done[q]) or fac for q in range(n_a)]
                    group = contact_group(k, pos, present, r_comm, comm)
            if len(group) > 1:
                if kern is not None:
                    # relay, or pairwise with one neighbour: every member ends with the minimum
                    equalises = comm == "relay" or len(group) == 2
                    s0 = sync_id[group[0]]
                    if (
                        equalises
                        and s0 >= 0
                        and all(sync_id[q] == s0 for q in group)
                        and log_len - sync_pos[group[0]] <= N
                    ):
                        deltas = np.empty(len(group), np.int64)
                        kern.merge_views_logged(views, viewsf, g_arr, log_j, sync_pos[group[0]], log_len, deltas)
                        for q, dq in zip(group, deltas.tolist()):
                            totals[q] -= dq
                    else:
                        sums = kern.merge_views_min(views, viewsf, g_arr, k, equalises)
                        for q, tot in zip(group, sums.tolist()):
                            totals[q] = tot
                    for q in group:
                        sync_id[q] = next_sync if equalises else -1
                        sync_pos[q] = log_len
                    next_sync += 1
                else:
                    merge_views(views, k, group, comm)
                    if comm == "relay":
                        tot = int(views[k].sum())
                        for q in group:
                            totals[q] = tot
                    else:
                        for q in group:
                            totals[q] = int(views[q].sum())
                for q in group:
                    if totals[q] == 0:
                        done[q] = True
                        present_arr[q] = fac
                contacts.append(ContactEvent(step, k, tuple(group)))
            t1 = clock()
            t_contact += t1 - t0
            if totals[k] == 0:
                done[k] = True
                present_arr[k] = fac
                continue

            view = view_rows[k]
            dk = dist_rows[k]
            prev = pos[k]
            cands = None
            if indexed:
                # candidates: the first points of the agent's list still positive, else a new search here
                cbuf = np_empty(n_select, int64)
                cdst = np_empty(n_select)
                m = k_cands_d(near_buf[k], near_dst[k], near_cnt[k], complete[k], view, n_select, cbuf, cdst)
                if m < 0:
                    c = search(k, prev[0], prev[1], near_buf[k], near_dst[k])
                    near_cnt[k], complete[k] = c, c < n_near
                    m = k_cands_d(near_buf[k], near_dst[k], c, complete[k], view, n_select, cbuf, cdst) if c else 0
                near_i = cbuf if m == n_select else cbuf[:m]
                if knn:
                    cands = near_i
                else:
                    cands = near_i[: min(count_in_circle(cdst[:m].tolist(), h, r0, delta), max_cand)]
            elif near_cnt[k]:
                cbuf = np_empty(n_select, int64)  # (fresh: observers get the candidates)
                m = k_candidates(near_buf[k], near_cnt[k], complete[k], view, n_select, cbuf)
                if m < 0:  # too few of the listed points left: search again
                    nk, _, n_pos = k_nearest(dk, view, n_near)
                    if n_pos > 0:
                        near_buf[k][: len(nk)] = nk
                        near_cnt[k], complete[k] = len(nk), n_pos <= n_near
                        m = k_candidates(near_buf[k], near_cnt[k], complete[k], view, n_select, cbuf)
                    else:
                        near_cnt[k] = 0
                if m > 0:
                    near_i = cbuf if m == n_select else cbuf[:m]
                    if knn:
                        cands = near_i
                    else:  # (near_i holds min(n_select, n_positive) points, in order)
                        cands = near_i[: min(count_in_circle(dk[near_i].tolist(), h, r0, delta), max_cand)]
            if cands is None:
                cands = select_candidates(dk, view, h, mode=mode, r0=r0, delta=delta, max_candidates=max_cand)
            t2 = clock()
            n_cands = len(cands)
            method = methods.get(n_cands, "brute")
            if kern is not None and n_cands:
                if method == "dp":
                    goal = k_goal_dp(prev[0], prev[1], Yx, Yy, view, cands)
                else:
                    perms = perms_of.get(n_cands)
                    if perms is None:
                        perms = perms_of[n_cands] = permutations(n_cands)
                    goal = k_goal(prev[0], prev[1], Yx, Yy, view, cands, perms)
            else:
                choice = best_path(np.asarray(prev), Y[cands], view[cands], method=method)
                goal = int(cands[choice.order[0]])
            t3 = clock()
            new = move(prev, (Yx_list[goal], Yy_list[goal]), u_max, dt, motion)
            mass = min(cap, totals[k])
            if indexed:
                c = search(k, new[0], new[1], near_buf[k], near_dst[k])
                near_cnt[k], complete[k] = c, c < n_near
                t4 = clock()
                nsel, objective = k_fill(view, cap, mass, near_buf[k], near_dst[k], c, plan_idx, plan_units, plan_d)
                if nsel:
                    idx, units, dsel = plan_idx, plan_units, plan_d
                else:  # the listed points cannot take the whole mass: list more of them
                    # (a point takes at most min(M, cap) units: start from twice the fewest that could do)
                    K = max(4 * n_near, -2 * (-mass // min(M, cap)))
                    while not nsel:
                        bi, bd = np_empty(K, int64), np_empty(K)
                        c = k_grid_many(Yc, new[0], new[1], view, slots[k], live[k], grid.cell_start, grid.x0,
                                        grid.y0, grid.cs, grid.gx, grid.gy, grid.slack, bi, bd)
                        idx, units, dsel = np_empty(K, int64), np_empty(K, int64), np_empty(K)
                        nsel, objective = k_fill(view, cap, mass, bi, bd, c, idx, units, dsel)
                        if not nsel and c < K:
                            raise RuntimeError(f"internal error: step {step}, agent {k}: the view cannot take {mass} units")
                        K *= 4
                if nsel > 1:  # (one point: the kernel's product is what np.dot gives)
                    objective = float(np_dot(units[:nsel], dsel[:nsel]))
                fallback = False
                t5 = clock()
                if logging and log_len + nsel > len(log_j):
                    log_j = np.concatenate([log_j, np.empty(max(len(log_j), nsel), np.int64)])
                log_len = k_apply_log(view, dot_rows[k], idx, units, nsel, depleted_at, step, log_j, log_len, logging)
            else:
                if kern is not None:
                    # (not moved: dk already holds these distances, bit for bit)
                    code = k_hypot_nearest(Yc, new[0], new[1], view, dk, new != prev, near_buf[k])
                    n_pos = code if code >= 0 else -1 - code
                    if code > 0:
                        near_cnt[k], complete[k] = min(n_pos, n_near), n_pos <= n_near
                    else:  # (a non-finite distance: the reference functions take over for this agent)
                        near_cnt[k] = 0
                else:
                    np.subtract(Yx, new[0], out=bx)
                    np.subtract(Yy, new[1], out=by)
                    np.hypot(bx, by, out=dk)
                t4 = clock()

                c = near_cnt[k]
                nearest = near_buf[k] if c == n_near else (near_buf[k][:c] if c else None)
                problem = StepProblem(distances=ro_dists[k], weights=ro_views[k], cap=cap, mass=mass, nearest=nearest)
                plan = solve(problem)
                problem_msg = check_plan(problem, plan) if plan.success else f"status {plan.status}: {plan.message}"
                fallback = False
                if problem_msg is not None:
                    if on_failure == "greedy" and solver_obj is not greedy:
                        plan = greedy.solve(problem)
                        fallback = True
                    else:
                        status = "solver_failed"
                        message = f"step {step}, agent {k}: solver {solver_obj.name!r}: {problem_msg}"
                        t_solve += clock() - t4
                        running = False
                        break
                t5 = clock()

                idx, units = plan.indices, plan.units
                nsel = len(idx)
                if observers:  # observers see the problem as solved: the weights before this hand-out
                    seen_problem = replace(problem, weights=_readonly(view.copy()))
                if kern is not None and idx.dtype == int64 and units.dtype == int64:
                    if logging and log_len + nsel > len(log_j):
                        log_j = np.concatenate([log_j, np.empty(max(len(log_j), nsel), np.int64)])
                    log_len = k_apply_log(view, dot_rows[k], idx, units, nsel, depleted_at, step, log_j, log_len, logging)
                else:
                    if logging:  # (a plan in other dtypes: merge this agent's next group in full)
                        sync_id[k] = -1
                    view[idx] -= units
                    if viewsf is not None:
                        viewsf[k, idx] = view[idx]
                    zeroed = idx[view[idx] == 0]
                    if zeroed.size:
                        fresh = zeroed[depleted_at[zeroed] < 0]
                        depleted_at[fresh] = step
                # greedy's objective is this very expression: float(np.dot(units, d[idx]))
                objective = plan.objective if (trusted or fallback) else float(np.dot(units, dk[idx]))
            totals[k] -= mass
            pos[k] = new
            P[k, 0], P[k, 1] = new
            steps_k[k] += 1
            t6 = clock()

            w_tilde = objective * unit
            cum_wt[k] += w_tilde
            if step % every == 0 or totals[k] == 0:
                if indexed:  # (no distances are kept on this path: one pass over each view's positive points)
                    w_ub = 0.0
                    for q in ((k,) if own_bound else group):
                        rest, n_active[q] = k_mass_dist(Yc, pos[q][0], pos[q][1], dot_rows[q], active[q], n_active[q])
                        w_ub += cum_wt[q] + rest * unit
                elif own_bound:
                    w_ub = cum_wt[k] + float(np_dot(dot_rows[k], dk)) * unit
                else:
                    w_ub = sum(cum_wt[q] + float(np.dot(dot_rows[q], dist_rows[q])) * unit for q in group)
            else:
                w_ub = nan
            t7 = clock()

            append_row((step, k, new[0], new[1], goal, n_cands, mass, w_tilde, w_ub, totals[k] * unit, fallback))
            if totals[k] == 0:
                done[k] = True
                present_arr[k] = fac
            acted = True
            t_select += t2 - t1
            t_plan += t3 - t2
            t_move += t4 - t3
            t_solve += t5 - t4
            t_update += t6 - t5
            t_bound += t7 - t6
            if observers:
                state = StepState(
                    step=step,
                    agent=k,
                    previous=prev,
                    position=new,
                    goal=goal,
                    candidates=cands,
                    group=tuple(group),
                    problem=seen_problem,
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
                t_observe += clock() - t7
        if not acted:
            step -= 1
            break
        if progress is not None:
            progress(step)
    wall = clock() - t_start
    stage = dict(
        contact=t_contact,
        select=t_select,
        plan=t_plan,
        move=t_move,
        solve=t_solve,
        update=t_update,
        bound=t_bound,
        observe=t_observe,
    )

    r = len(rows_out)
    steps = {c: np.array(v, dtype=_COLUMN_DTYPES[c]) for c, v in zip(STEP_COLUMNS, zip(*rows_out))}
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
