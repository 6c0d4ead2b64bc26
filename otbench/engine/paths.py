"""The speed paths: every agent's view of the remaining weights, one object per path.

A path owns the views ``n^k_t(y_j)`` (in :class:`~otbench.engine.state.RunState`)
and whatever index it keeps beside them, and answers the few questions the loop
and the strategies ask of them:

* :meth:`exchange` — contact and merge (eq. 9) at the start of a turn;
* :meth:`candidates` — the nearest points of positive weight (the candidate selection);
* :meth:`hand_out` — the per-step LP (7) from the new position, solved and applied;
* :meth:`remaining_cost` — ``sum_j n^k_t(y_j) ||x^k_t - y_j||``, Theorem 1's second term.

``reference`` is the plain reading of the paper in numpy (the stage functions of
:mod:`otbench.engine`), the one a reviewer checks against the text; ``compiled``
runs the same steps in numba kernels and keeps every distance (solvers and
observers read them); ``indexed`` keeps a grid per view and never computes all
``N`` distances. Each gives the same run bit for bit (``W_UB`` on the indexed path
to rounding). :func:`choose_path` picks one once, at the start, and says why;
for ``path="auto"``, :func:`auto_path` then weighs that path's kernels, by whether
they are loaded, cached or absent, against running the numpy reference (a cost
model, below): a pure function of the scenario, the choices and the cache state.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from functools import partial
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..result import ContactEvent
from ..steplp import StepProblem, check_plan
from .contact import contact_group, merge_views
from .neighbours import count_in_circle, select_candidates
from .state import RunState, Turn

__all__ = ["PATHS", "choose_path", "auto_path", "AutoChoice", "reference_seconds", "REFERENCE_COST", "REFERENCE_MAX_H",
           "COMPILE_SECONDS", "LOAD_SECONDS", "HandOut", "ReferenceViews", "CompiledViews", "IndexedViews"]

_INT64 = np.dtype(np.int64)


class HandOut(NamedTuple):
    """How LP (7) is solved this run: the solver, who stands in when it fails, what observers need."""

    solver: object  # a BaseSolver
    fallback: object | None  # greedy when on_failure="greedy" (and the solver is not greedy), else None
    trusted: bool  # the registry's own greedy: its objective is np.dot(units, d[idx]) already
    keep: bool  # keep the problem as solved and the candidates (observers read them)


def _readonly(a: np.ndarray) -> np.ndarray:
    v = a.view()
    v.flags.writeable = False
    return v


class _Views:
    """What every path shares: the run, the readings it needs, and the candidate count."""

    name = ""
    #: the nearest-points list holds this many points beyond the candidate count (speed only: any value gives
    #: the same run, as the lists are exact prefixes of the (distance, index) order)
    near_extra = 8
    #: seconds in the per-step solver and its check (NaN where the hand-out is fused with the search)
    solve_seconds = math.nan

    def __init__(self, run: RunState, kern, *, comm: str, r_comm: float, n_select: int, every: int = 1,
                 bounded_moves: bool = False, solver_kernels: bool = True):
        self.run, self.kern, self.bounded_moves = run, kern, bounded_moves
        #: whether the step solver and check_plan may call compiled kernels (StepProblem.kernels)
        self.solver_kernels = solver_kernels
        self.comm, self.comm_on, self.r_comm = comm, comm != "off", r_comm
        self.n_select, self.n_near = n_select, n_select + self.near_extra
        Y = run.samples
        self.Yx = np.ascontiguousarray(Y[:, 0], dtype=np.float64)
        self.Yy = np.ascontiguousarray(Y[:, 1], dtype=np.float64)
        self.Yc = np.ascontiguousarray(Y, dtype=np.float64)  # (x, y) side by side: one cache line per point
        # the largest |coordinate| of a sample or a start (an agent stays within one step of these)
        self.coord_scale = max(float(np.abs(self.Yc).max(initial=0.0)), max(abs(c) for p in run.positions for c in p))
        self.view_rows = list(run.views)
        self.alone = [[k] for k in range(run.n_agents)]  # (the group of an agent in contact with nobody)

    @classmethod
    def supports(cls, *, kernels: bool, greedy: bool, observers: bool) -> tuple[bool, str]:
        """Whether this path can run with these choices, and if not why."""
        return True, ""

    def whole_turns(self, turn, stages):
        """The loop's agent turn (stages 1-5): here ``stages`` (the :class:`~otbench.engine.loop.StagedTurn`); a
        path that can take the whole turn in one call returns its own."""
        return stages

    def _record(self, step: int, k: int, group: list[int]) -> None:
        run = self.run
        for q in group:
            if run.totals[q] == 0:
                run.finish(q)
        run.contacts.append(ContactEvent(step, k, tuple(group)))


class ReferenceViews(_Views):
    """The numpy reference: the stage functions of the paper, every distance every step."""

    name = "reference"

    def __init__(self, run: RunState, kern=None, **kw):
        super().__init__(run, None, **kw)
        self.dist = np.empty((run.n_agents, run.N))
        for k, (x, y) in enumerate(run.positions):
            np.hypot(self.Yx - x, self.Yy - y, out=self.dist[k])
        self.dist_rows = list(self.dist)
        self.ro_views = [_readonly(v) for v in self.view_rows]
        self.ro_dists = [_readonly(d) for d in self.dist_rows]
        self.bx, self.by = np.empty(run.N), np.empty(run.N)
        self.solve_seconds = 0.0
        self._observed = None
        self.others = [tuple(q for q in range(run.n_agents) if q != k) for k in range(run.n_agents)]

    def exchange(self, k: int, step: int) -> list[int]:
        """Contact and merge (eq. 9): agent ``k`` and the agents it exchanges views with."""
        run = self.run
        if not self.comm_on:
            return [k]
        xk, yk = run.positions[k]
        # contact_group is [k] unless some present agent is within r_comm (the same test, d_kq <= r_comm)
        if not any(run.present[q] and np.hypot(run.positions[q][0] - xk, run.positions[q][1] - yk) <= self.r_comm
                   for q in self.others[k]):
            return [k]
        group = contact_group(k, run.positions, run.present.tolist(), self.r_comm, self.comm)
        if len(group) > 1:
            merge_views(run.views, k, group, self.comm)
            for q in group:
                run.totals[q] = int(run.views[q].sum())
            self._record(step, k, group)
        return group

    def candidates(self, k: int, h: int, mode: str, r0: float, delta: float, max_candidates: int) -> np.ndarray:
        """The candidate points of agent ``k`` from its position (:func:`~otbench.engine.neighbours.select_candidates`)."""
        return select_candidates(self.dist_rows[k], self.view_rows[k], h, mode=mode, r0=r0, delta=delta,
                                 max_candidates=max_candidates)

    def _moved(self, k: int, new: tuple[float, float], prev: tuple[float, float]) -> None:
        np.subtract(self.Yx, new[0], out=self.bx)
        np.subtract(self.Yy, new[1], out=self.by)
        np.hypot(self.bx, self.by, out=self.dist_rows[k])

    def _nearest(self, k: int) -> np.ndarray | None:
        return None

    def problem(self, k: int, new: tuple[float, float], prev: tuple[float, float], mass: int) -> StepProblem:
        """LP (7) of agent ``k`` at its new position: the distances from there and the view's weights."""
        self._moved(k, new, prev)
        return StepProblem(distances=self.ro_dists[k], weights=self.ro_views[k], cap=self.run.cap, mass=mass,
                           nearest=self._nearest(k), kernels=self.solver_kernels)

    def hand_out(self, k: int, step: int, new, prev, mass: int, hand: "HandOut"):
        """Solve LP (7) at ``new``, check the plan and apply it: ``(objective, fallback, problem, plan, failure)``.

        ``hand.fallback`` (greedy, or ``None``) stands in when the solver's plan
        fails :func:`~otbench.steplp.check_plan`; with ``hand.keep`` the problem
        is returned with the weights before the hand-out (for observers).
        """
        solver, fallback_solver = hand.solver, hand.fallback
        problem = self.problem(k, new, prev, mass)
        t0 = time.perf_counter()
        plan = solver.solve(problem)
        msg = check_plan(problem, plan) if plan.success else f"status {plan.status}: {plan.message}"
        self.solve_seconds += time.perf_counter() - t0
        fallback = False
        if msg is not None:
            if fallback_solver is None:
                return math.nan, False, problem, plan, f"solver {solver.name!r}: {msg}"
            plan, fallback = fallback_solver.solve(problem), True
        seen = replace(problem, weights=_readonly(self.view_rows[k].copy())) if hand.keep else None
        self._apply(k, step, plan.indices, plan.units)
        # greedy's objective is this very expression: float(np.dot(units, d[idx]))
        objective = plan.objective if (hand.trusted or fallback) else float(np.dot(plan.units, self.dist_rows[k][plan.indices]))
        return objective, fallback, seen, plan, None

    def _apply(self, k: int, step: int, idx: np.ndarray, units: np.ndarray) -> None:
        view = self.view_rows[k]
        view[idx] -= units
        zeroed = idx[view[idx] == 0]
        if zeroed.size:
            fresh = zeroed[self.run.depleted_at[zeroed] < 0]
            self.run.depleted_at[fresh] = step

    def remaining_cost(self, q: int) -> float:
        """``sum_j n^q_t(y_j) ||x^q_t - y_j||`` in units x distance (Theorem 1's second term, eq. 7)."""
        return float(np.dot(self.view_rows[q], self.dist_rows[q]))

    def observed(self) -> tuple[np.ndarray, np.ndarray]:
        """Every view and every distance row, read-only (what :class:`StepState` shows)."""
        if self._observed is None:  # (read-only views of the live arrays: made once)
            self._observed = (_readonly(self.run.views), _readonly(self.dist))
        return self._observed


class _LoggedMerges:
    """Eq. (9) through compiled kernels and a log of the entries hand-outs changed.

    Agents merged at log position ``s`` hold equal views then (``sync_id``), so
    their next merge needs only the entries logged since ``s``.
    """

    def _init_merges(self) -> None:
        from . import _turn_kernels

        run = self.run
        self.tk = _turn_kernels
        self.viewsf = run.views.astype(np.float64)  # float64 mirror of the views for the bound's sums
        self.dot_rows = list(self.viewsf)
        self.logging = self.comm_on
        self.log_j = np.empty(1024 if self.logging else 1, np.int64)
        self.log_len = 0
        self.sync_id = np.full(run.n_agents, -1, np.int64)
        self.sync_pos = np.zeros(run.n_agents, np.int64)
        self.next_sync = 0
        self.relay = self.comm == "relay"
        self.merge_out = np.empty((2, run.n_agents), np.int64)  # (the group, and each member's change)
        self._init_apart()

    def exchange(self, k: int, step: int) -> list[int]:
        """Contact and merge (eq. 9): agent ``k`` and the agents it exchanges views with.

        An agent found farther than ``r_comm`` from every other by ``d`` is not tested again while
        no sequence of moves since could have closed that gap (:meth:`_apart_for`): each turn moves
        one agent by at most ``u_max dt``, so the answer, no contact, is the same without the call.
        """
        if not self.comm_on:
            return self.alone[k]
        turn = self.turns
        self.turns = turn + 1
        if turn < self.apart_until[k]:
            return self.alone[k]
        run = self.run
        d = self.tk.nearest_other(run.P, run.present, k)
        if not d <= self.r_comm:  # (NaN: no present agent to test)
            self.apart_until[k] = turn + self._apart_for(d)
            return self.alone[k]
        g, logged = self.tk.merge(run.P, run.present, k, self.r_comm, self.relay, run.views, self.viewsf,
                                  self.log_j, self.log_len, self.sync_id, self.sync_pos, self.next_sync,
                                  self.merge_out)
        self.next_sync += 1
        group, change = self.merge_out[0, :g].tolist(), self.merge_out[1, :g].tolist()
        for q, v in zip(group, change):
            run.totals[q] = run.totals[q] - v if logged else v
        self._record(step, k, group)
        return group

    def _init_apart(self) -> None:
        """The bookkeeping of :meth:`exchange`'s skipped contact tests."""
        run = self.run
        sc = run.scenario
        self.turns = 0  # agent turns so far (each moves one agent by at most u_max dt)
        self.apart_until = [0.0] * run.n_agents  # no contact test for agent k before this turn
        reach = sc.u_max * sc.dt
        # a position is within one step of a sample or at its start, so each of its coordinates is below C;
        # one move's rounding is well below 1e-15 C, and a computed distance is within 1e-15 of its own size
        c = self.coord_scale + reach
        self.step_bound = reach * (1.0 + 1e-9) + 1e-15 * c
        self.r_margin = 1e-9 * c
        if not self.bounded_moves:  # (the strategy does not promise u_max * dt a turn: test at every turn)
            self.step_bound = math.inf

    def _apart_for(self, d: float) -> float:
        """How many turns from a test that found the nearest agent at ``d > r_comm`` none can be within ``r_comm``
        (:func:`~otbench.engine._turn_kernels.apart_for`, the one-call agent turn's too)."""
        return self.tk.apart_for(d, self.r_comm, self.step_bound, self.r_margin)

    def _log_room(self, n: int) -> None:
        if self.logging and self.log_len + n > len(self.log_j):
            self.log_j = np.concatenate([self.log_j, np.empty(max(len(self.log_j), n), np.int64)])


class CompiledViews(_LoggedMerges, ReferenceViews):
    """The reference's steps in numba kernels; every distance kept (solvers and observers read them).

    Per agent it keeps ``near_buf[k][:near_cnt[k]]``: the nearest points of
    positive weight in (distance, index) order from its last distance pass
    (``complete[k]``: all of them). Views only decrease, so the points of the
    list still positive, in order, begin the current order: the next turn's
    candidates and the solver's ``problem.nearest`` come from it.
    """

    name = "compiled"

    def __init__(self, run: RunState, kern, **kw):
        ReferenceViews.__init__(self, run, **kw)
        self.kern = kern
        self._init_merges()
        self.near_buf = [np.empty(self.n_near, np.int64) for _ in range(run.n_agents)]
        self.near_cnt = [0] * run.n_agents
        self.complete = [False] * run.n_agents
        for k in range(run.n_agents):
            self._relist(k)

    @classmethod
    def supports(cls, *, kernels: bool, greedy: bool, observers: bool) -> tuple[bool, str]:
        return (True, "") if kernels else (False, "numba is not installed (or OTBENCH_DISABLE_NUMBA is set)")

    def _relist(self, k: int) -> None:
        nk, _, n_pos = self.kern.nearest_positive(self.dist_rows[k], self.view_rows[k], self.n_near)
        if n_pos > 0:
            self.near_buf[k][: len(nk)] = nk
            self.near_cnt[k], self.complete[k] = len(nk), n_pos <= self.n_near
        else:
            self.near_cnt[k] = 0

    def candidates(self, k: int, h: int, mode: str, r0: float, delta: float, max_candidates: int) -> np.ndarray:
        view, dk = self.view_rows[k], self.dist_rows[k]
        if self.near_cnt[k]:
            cbuf = np.empty(self.n_select, _INT64)  # (fresh: observers get the candidates)
            m = self.kern.candidates_into(self.near_buf[k], self.near_cnt[k], self.complete[k], view, self.n_select, cbuf)
            if m < 0:  # too few of the listed points left: search again
                self._relist(k)
                if self.near_cnt[k]:
                    m = self.kern.candidates_into(self.near_buf[k], self.near_cnt[k], self.complete[k], view,
                                                  self.n_select, cbuf)
            if m > 0:
                near_i = cbuf if m == self.n_select else cbuf[:m]
                if mode == "knn":
                    return near_i
                # (near_i holds min(n_select, n_positive) points, in order)
                return near_i[: min(count_in_circle(dk[near_i].tolist(), h, r0, delta), max_candidates)]
        return ReferenceViews.candidates(self, k, h, mode, r0, delta, max_candidates)

    def _moved(self, k: int, new: tuple[float, float], prev: tuple[float, float]) -> None:
        # (not moved: the row already holds these distances, bit for bit)
        code = self.kern.hypot_nearest(self.Yc, new[0], new[1], self.view_rows[k], self.dist_rows[k], new != prev,
                                       self.near_buf[k])
        n_pos = code if code >= 0 else -1 - code
        if code > 0:
            self.near_cnt[k], self.complete[k] = min(n_pos, self.n_near), n_pos <= self.n_near
        else:  # (a non-finite distance: the reference functions take over for this agent)
            self.near_cnt[k] = 0

    def _nearest(self, k: int) -> np.ndarray | None:
        c = self.near_cnt[k]
        return self.near_buf[k] if c == self.n_near else (self.near_buf[k][:c] if c else None)

    def _apply(self, k: int, step: int, idx: np.ndarray, units: np.ndarray) -> None:
        if idx.dtype == _INT64 and units.dtype == _INT64:
            self._log_room(len(idx))
            self.log_len = self.kern.apply_plan_logged(self.view_rows[k], self.dot_rows[k], idx, units, len(idx),
                                                       self.run.depleted_at, step, self.log_j, self.log_len,
                                                       self.logging)
            return
        self.sync_id[k] = -1  # (a plan in other dtypes: merge this agent's next group in full)
        ReferenceViews._apply(self, k, step, idx, units)
        self.viewsf[k, idx] = self.view_rows[k][idx]

    def remaining_cost(self, q: int) -> float:
        return float(np.dot(self.dot_rows[q], self.dist_rows[q]))


class IndexedViews(_LoggedMerges, _Views):
    """A uniform grid per view over its points of positive weight; no pass over all ``N`` points per step.

    Runs only the built-in greedy hand-out (Proposition 1 on the grid's nearest
    list), so it needs no distance row: nothing else reads one. The bound's
    O(N) sum runs over each view's positive points (``ACTIVE``), compacted as
    it goes, inside the hand-out's kernel when the bound will ask for it. The
    state lives in two arenas (:mod:`otbench.engine._turn_kernels`), so that a
    kernel call passes four arrays, not twenty.
    """

    name = "indexed"
    per_cell = 2.0  # points per grid cell
    near_extra = 2  # (a search lists h + 2 points: enough for the hand-out and the next candidates, mostly)

    def __init__(self, run: RunState, kern, *, every: int = 1, **kw):
        from . import _dot_kernels
        from . import _turn_kernels as tk
        from .spatial import grid_layout

        self.tk, self.every = tk, every
        n_a, N, n_near = run.n_agents, run.N, kw["n_select"] + self.near_extra
        grid = self.grid = grid_layout(np.ascontiguousarray(run.samples, dtype=np.float64), self.per_cell)
        nc = grid.gx * grid.gy
        self.L, ni, nf = tk.layout(n_a, N, n_near, nc, kw["n_select"], grid.gx, grid.gy)
        self.I, self.F = np.zeros(ni, np.int64), np.zeros(nf)
        sec = self._section
        run.views = sec(self.I, tk.VIEWS, n_a * N).reshape(n_a, N)
        run.views[:] = run.M
        run.depleted_at = sec(self.I, tk.DEPLETED, N)
        run.depleted_at[:] = -1
        P, run.P = run.P, sec(self.F, tk.PXY, 2 * n_a).reshape(n_a, 2)
        run.P[:] = P
        super().__init__(run, kern, **kw)
        self._init_merges()
        self.viewsf = sec(self.F, tk.VIEWSF, n_a * N).reshape(n_a, N)
        self.viewsf[:] = run.views
        self.dot_rows = list(self.viewsf)
        sec(self.I, tk.SLOTS, n_a * N).reshape(n_a, N)[:] = grid.order
        sec(self.I, tk.LIVE, n_a * nc).reshape(n_a, nc)[:] = grid.counts
        sec(self.I, tk.CELL, nc + 1)[:] = grid.cell_start
        sec(self.I, tk.ACTIVE, n_a * N).reshape(n_a, N)[:] = np.arange(N)
        sec(self.I, tk.N_ACTIVE, n_a)[:] = N
        sec(self.F, tk.YC, 2 * N)[:] = self.Yc.ravel()
        sec(self.F, tk.YX, N)[:] = self.Yx
        sec(self.F, tk.YY, N)[:] = self.Yy
        sec(self.F, tk.AX, n_a * N).reshape(n_a, N)[:] = self.Yx
        sec(self.F, tk.AY, n_a * N).reshape(n_a, N)[:] = self.Yy
        sec(self.F, tk.GRID, 4)[:] = (grid.x0, grid.y0, grid.cs, grid.slack)
        self.cbuf, self.cdst = sec(self.I, tk.CBUF, self.n_select), sec(self.F, tk.CDST, self.n_select)
        self.plan_unitsf, self.plan_d = sec(self.F, tk.PUNITSF, n_near), sec(self.F, tk.PD, n_near)
        # a plan of n > 1 points: its (units, distances) as views, for :meth:`_complete`
        self.plan_pairs = [(self.plan_unitsf[:n], self.plan_d[:n]) for n in range(n_near + 1)]
        # no coordinate an agent can reach comes near overflow in dx*dx + dy*dy (see _turn_kernels.remaining)
        self.plain = self.coord_scale + run.scenario.u_max * run.scenario.dt < 1e149
        self.L[tk.CAP_], self.L[tk.PLAIN_] = run.cap, self.plain
        self.L[tk.LITERAL_] = run.scenario.readings.motion == "literal"
        self.L[tk.DOT_] = _dot_kernels.matches_numpy()  # (else a plan's objective is np.vdot's, from here)
        sec(self.F, tk.MOVE, 2)[:] = (run.scenario.u_max, run.scenario.dt)
        # the kernels with the arenas bound (a call then passes only the agent and its scalars)
        A = (self.I, self.F, self.L)
        self._search, self._candidates = partial(tk.search, *A), partial(tk.candidates, *A)
        self._plan_brute, self._plan_dp = partial(tk.plan_brute, *A), partial(tk.plan_dp, *A)
        self._fill, self._remaining = partial(tk.hand_out, *A), partial(tk.remaining, *A)
        self._turn_brute, self._turn_dp = partial(tk.paper_turn_brute, *A), partial(tk.paper_turn_dp, *A)
        self.positions, self.totals, self.cap = run.positions, run.totals, run.cap
        self._rest_k, self._rest_v = -1, math.nan  # (agent, its remaining-mass sum) from the last hand-out
        for k, (x, y) in enumerate(run.positions):
            self._search(k, x, y)

    def _section(self, A: np.ndarray, section: int, n: int) -> np.ndarray:
        o = int(self.L[section])
        return A[o : o + n]

    @classmethod
    def supports(cls, *, kernels: bool, greedy: bool, observers: bool) -> tuple[bool, str]:
        if not kernels:
            return False, "numba is not installed (or OTBENCH_DISABLE_NUMBA is set)"
        if not greedy:
            return False, "it runs only the built-in greedy hand-out (Proposition 1), not another solver"
        if observers:
            return False, "observers read every distance, which this path never computes"
        return True, ""

    def candidates(self, k: int, h: int, mode: str, r0: float, delta: float, max_candidates: int) -> np.ndarray:
        x, y = self.positions[k]
        m = self._candidates(k, x, y)
        if m < 0:  # too few of the listed points left: search again here
            self._search(k, x, y)
            m = self._candidates(k, x, y)
        return self._cut(m, h, mode, r0, delta, max_candidates)

    def candidates_and_goal(self, k: int, perms: np.ndarray | None) -> tuple[np.ndarray, int]:
        """The ``knn`` reading's candidates of agent ``k`` and, with all ``n_select`` found, the paper's goal
        (eq. 4-5) in the same kernel call: by every ordering in ``perms``, or by Held-Karp where ``perms`` is
        None. Returns ``(candidates, goal)``; the goal is -1 where it was not computed."""
        x, y = self.positions[k]
        m, goal = self._plan_dp(k, x, y) if perms is None else self._plan_brute(k, x, y, perms)
        if m < 0:  # too few of the listed points left: search again here
            self._search(k, x, y)
            m, goal = self._plan_dp(k, x, y) if perms is None else self._plan_brute(k, x, y, perms)
        return (self.cbuf if m == self.n_select else self.cbuf[:m]), goal

    def _cut(self, m: int, h: int, mode: str, r0: float, delta: float, max_candidates: int) -> np.ndarray:
        near_i = self.cbuf if m == self.n_select else self.cbuf[:m]
        if mode == "knn":
            return near_i
        return near_i[: min(count_in_circle(self.cdst[:m].tolist(), h, r0, delta), max_candidates)]

    def hand_out(self, k: int, step: int, new, prev, mass: int, hand: "HandOut"):
        """Greedy hand-out (Proposition 1) from ``new``, applied; same return as :meth:`ReferenceViews.hand_out`."""
        x, y = new
        if self.log_len + self.n_near > len(self.log_j):
            self._log_room(self.n_near)
        want = step % self.every == 0 or self.totals[k] == mass  # (the bound will ask for this sum)
        nsel, objective, self.log_len, rest = self._fill(k, x, y, mass, step, self.log_j, self.log_len, self.logging,
                                                         want)
        if not nsel or objective != objective:
            objective, want = self._complete(k, step, new, mass, nsel, want)
        self._rest_k, self._rest_v = (k, rest) if want else (-1, math.nan)
        return objective, False, None, None, None

    def _complete(self, k: int, step: int, new, mass: int, nsel: int, want: bool) -> tuple[float, bool]:
        """The hand-out kernel left the plan's objective to Python: ``(objective, want)``.

        ``nsel = 0``: the listed points could not take the whole mass, so more are listed and handed out
        from ``new`` (:meth:`_hand_out_many`), and the bound's sum is not the kernel's (``want`` False);
        else the kernel did not add a plan of ``nsel > 1`` points (not this machine's ``np.dot``). Either
        way the objective is ``np.dot(units, d)``'s float, by ``np.vdot`` (the same BLAS ``ddot`` for
        float64 vectors, with less of numpy's dispatch around it).
        """
        if not nsel:
            nsel, units, dsel, objective = self._hand_out_many(k, step, new, mass)
            return (float(np.vdot(units[:nsel], dsel[:nsel])) if nsel > 1 else objective), False
        return float(np.vdot(*self.plan_pairs[nsel])), want

    def paper_turn(self, perms: np.ndarray | None, staged):
        """The paper strategy's turn function in one kernel call a turn: :meth:`candidates_and_goal` (eq. 4-5),
        the move (eq. 8, bit for bit :func:`~otbench.engine.motion.move`) and :meth:`hand_out` (LP 7), with the
        goal by every ordering in ``perms`` or, where it is None, by Held-Karp.

        Returns ``turn(k, step) -> Turn``; where fewer than ``n_select`` candidates are left (nothing moved or
        handed out) it returns ``staged(k, step)``, the strategy's turn stage by stage. The run's constants are
        bound once: a turn is a few microseconds, and attribute look-ups were a good part of it.
        """
        kernel = self._turn_brute if perms is not None else self._turn_dp
        whole = (perms, staged)
        perms = perms if perms is not None else np.zeros((0, 0), np.int64)  # (the Held-Karp kernel reads none)
        positions, totals, cap, every, n_near = self.positions, self.totals, self.cap, self.every, self.n_near
        completed, new_turn, nan, logging = self.completed_turn, tuple.__new__, math.nan, self.logging

        def turn(k: int, step: int) -> Turn:
            if self.log_len + n_near > len(self.log_j):
                self._log_room(n_near)
            prev = positions[k]
            mass = min(cap, totals[k])
            want = step % every == 0 or totals[k] == mass  # (the bound will ask for this sum)
            code, m, goal, x, y, nsel, objective, self.log_len, rest = kernel(
                k, prev[0], prev[1], perms, mass, step, self.log_j, self.log_len, logging, want)
            if code == 1:
                return staged(k, step)
            if code == 2 or objective != objective:  # (moved, but more points must be listed; or NaN: not added)
                return completed(k, step, (m, goal, x, y, nsel, objective, rest, mass, want))
            self._rest_k, self._rest_v = (k, rest) if want else (-1, nan)
            # (Turn's fields in order, without the named tuple's Python-level constructor)
            return new_turn(Turn, (prev, (x, y), goal, m, mass, objective, False, None, None, None, None))

        turn.one_call = whole  # (for :meth:`whole_turns`: this turn's kernel can take the agent's whole turn)
        return turn

    def whole_turns(self, turn, stages):
        """The loop's agent turn (stages 1-5): :class:`~otbench.engine.whole.WholeTurns` where ``turn`` is this
        path's one-call paper turn (:meth:`paper_turn`) and no observer watches, else ``stages``."""
        from .whole import WholeTurns

        one_call = getattr(turn, "one_call", None)
        return stages if one_call is None or stages.observers else WholeTurns(self, *one_call, stages)

    def completed_turn(self, k: int, step: int, code: tuple) -> Turn:
        """The turn a kernel left to Python after the move (``code`` as :func:`~otbench.engine._turn_kernels.
        paper_turn_brute` returns it, less its first and ``log_len``): the hand-out completed (:meth:`_complete`)."""
        m, goal, x, y, nsel, objective, rest, mass, want = code
        new = (x, y)
        if nsel == 0 or objective != objective:
            objective, want = self._complete(k, step, new, mass, nsel, want)
        self._rest_k, self._rest_v = (k, rest) if want else (-1, math.nan)
        return Turn(self.positions[k], new, goal, m, mass, objective)

    def _hand_out_many(self, k: int, step: int, new, mass: int):
        """The listed points cannot take the whole mass: list more of them (from twice the fewest that could do)."""
        run, kern, grid, tk, N = self.run, self.kern, self.grid, self.tk, self.run.N
        view = self.view_rows[k]
        slots = self._section(self.I, tk.SLOTS, run.n_agents * N)[k * N : (k + 1) * N]
        nc = grid.gx * grid.gy
        live = self._section(self.I, tk.LIVE, run.n_agents * nc)[k * nc : (k + 1) * nc]
        K = max(4 * self.n_near, -2 * (-mass // min(run.M, run.cap)))
        nsel = 0
        while not nsel:
            bi, bd = np.empty(K, _INT64), np.empty(K)
            c = kern.grid_nearest_many(self.Yc, new[0], new[1], view, slots, live, grid.cell_start,
                                       grid.x0, grid.y0, grid.cs, grid.gx, grid.gy, grid.slack, bi, bd)
            idx, units, dsel = np.empty(K, _INT64), np.empty(K, _INT64), np.empty(K)
            nsel, objective = kern.greedy_from_list(view, run.cap, mass, bi, bd, c, idx, units, dsel)
            if not nsel and c < K:
                raise RuntimeError(f"internal error: step {step}, agent {k}: the view cannot take {mass} units")
            K *= 4
        self._log_room(nsel)
        self.log_len = kern.apply_plan_logged(view, self.dot_rows[k], idx, units, nsel, run.depleted_at, step,
                                              self.log_j, self.log_len, self.logging)
        return nsel, units, dsel, objective

    def remaining_cost(self, q: int) -> float:
        if q == self._rest_k:  # (computed by this turn's hand-out, at the same position and views)
            self._rest_k = -1
            return self._rest_v
        x, y = self.positions[q]
        return self._remaining(q, x, y, self.plain)


#: The speed paths by name, fastest first (what ``path="auto"`` tries in turn).
PATHS = {"indexed": IndexedViews, "compiled": CompiledViews, "reference": ReferenceViews}


def choose_path(name: str, *, kernels: bool, greedy: bool, observers: bool) -> type[_Views]:
    """The path class for ``name`` (``"auto"``: the first of :data:`PATHS` that supports the run).

    Raises ``ValueError`` naming the reason when a named path cannot run these choices.
    """
    if name == "auto":
        for cls in PATHS.values():
            if cls.supports(kernels=kernels, greedy=greedy, observers=observers)[0]:
                return cls
    if name not in PATHS:
        raise InputError(f"path must be one of 'auto', {', '.join(map(repr, PATHS))}; got {name!r}")
    ok, why = PATHS[name].supports(kernels=kernels, greedy=greedy, observers=observers)
    if not ok:
        raise InputError(f"path {name!r} cannot run here: {why}")
    return PATHS[name]


# ---------------------------------------------------------------------------
# path="auto": a pure function of the scenario, the choices and the kernels' cache state.
#
# Compiling the kernels of a path costs seconds (numba, with an empty cache); a small run on the numpy
# reference costs less than that, and gives the same run bit for bit. Measured on this project's machine,
# one core (benchmarks/bench_startup.py --cost-model, results/bench_startup.txt; benchmarks/bench_compile.py).

#: Seconds per agent-step of the numpy reference path (no kernel anywhere): ``a + b * N``, for ``h <= REFERENCE_MAX_H``.
REFERENCE_COST = (150e-6, 0.06e-6)
#: Beyond this horizon the numpy planner (``h!`` orderings, or Held-Karp in numpy) dominates: auto compiles.
REFERENCE_MAX_H = 7
#: Seconds to compile each path's kernels for a run (numba's cache empty): the medians of
#: benchmarks/bench_compile.py for the paper preset (results/bench_compile.txt; they drift by a quarter on this host).
COMPILE_SECONDS = {"indexed": 19.0, "compiled": 22.0}
#: Seconds that loading cached kernels costs before the first step: importing numba and loading the kernels
#: (results/bench_startup_s6.txt: 0.20-0.26 s and 0.34-0.47 s on a busy core; about 0.45 s together on a quiet one).
LOAD_SECONDS = 0.45


class AutoChoice(NamedTuple):
    """What ``path="auto"`` runs: the path class, whether without any kernel (numpy only), and why (a few words)."""

    cls: type
    numpy_only: bool
    reason: str


def reference_seconds(scenario) -> float:
    """Estimated seconds of a run on the numpy reference path (:data:`REFERENCE_COST` per agent-step).

    The agent-steps are bounded by ``n_agents * M`` (each agent takes at most ``M`` steps), so
    the estimate is high where the agents share the work (the paper preset: 3284 of 9000).
    """
    a, b = REFERENCE_COST
    return scenario.n_agents * scenario.M * (a + b * scenario.N)


def auto_path(fast: type, scenario, *, cache: str, reference_ok: bool) -> AutoChoice:
    """``path="auto"``: the fastest path ``fast`` that runs these choices, or the numpy reference.

    A pure function of its arguments: the same scenario, choices and cache state give the same
    path, whatever ran before.

    Parameters
    ----------
    fast : type
        The fastest path that supports the run's choices (:func:`choose_path` with ``"auto"``).
    scenario : Scenario
        The run; only :func:`reference_seconds` (``n_agents``, ``M``, ``N``) is read.
    cache : {"loaded", "cached", "absent"}
        Whether ``fast``'s kernels are compiled in this process, in numba's on-disk cache, or
        neither (:func:`otbench.engine.kernel_cache.state`).
    reference_ok : bool
        Whether the numpy reference is a choice for this run: the strategy runs there and
        ``h <= REFERENCE_MAX_H``.

    Returns
    -------
    AutoChoice
        With ``e = reference_seconds(scenario)`` and the numpy path a choice:

        * ``"loaded"``: ``fast``;
        * ``"cached"``: the numpy reference where ``e < LOAD_SECONDS`` (loading costs more than
          the whole run), else ``fast`` (loads its kernels);
        * ``"absent"``: the numpy reference where ``e < COMPILE_SECONDS[fast]`` (compiling costs
          more than the whole run), else ``fast`` (compiles its kernels, which caches them).

        Where the numpy path is no choice, ``fast``; where ``fast`` is the reference (no numba), it.
        ``otbench warmup`` (:func:`otbench.warmup`) turns "absent" into "cached".
    """
    if cache not in ("loaded", "cached", "absent"):
        raise InputError(f"cache must be 'loaded', 'cached' or 'absent', got {cache!r}")
    if fast.name == "reference":
        return AutoChoice(fast, False, "no compiled path for these choices")
    if cache == "loaded":
        return AutoChoice(fast, False, "kernels loaded")
    est = reference_seconds(scenario)
    if cache == "cached":
        if reference_ok and est < LOAD_SECONDS:
            return AutoChoice(PATHS["reference"], True, "small run: numpy beats loading kernels")
        return AutoChoice(fast, False, "kernels cached")
    if reference_ok and est < COMPILE_SECONDS[fast.name]:
        return AutoChoice(PATHS["reference"], True, "kernels not compiled (otbench warmup)")
    return AutoChoice(fast, False, "compiling kernels")
