"""The speed path's interface (:class:`SpeedPath`): what the loop and the strategies may ask of a run's views.

A speed path owns every agent's view ``n^k_t(y_j)`` of the remaining weights (the arrays of
:class:`~otbench.engine.state.RunState`) and whatever index it keeps beside them. The loop
(:mod:`otbench.engine.loop`) and the strategies (``strategies/``) use only the members declared here;
the three paths (:mod:`otbench.engine.paths`: reference, compiled; :mod:`otbench.engine.indexed`) give
the same run bit for bit. A path may own the storage of the run's arrays: the indexed path puts
``run.views``, ``run.P`` and ``run.depleted_at`` in its arenas (same values, other memory).

Optional abilities are declared, not probed: a path that finds the candidates and the goal in one call
sets :attr:`SpeedPath.fuses_goal` and implements :meth:`SpeedPath.candidates_and_goal`; one that takes a
paper turn in one kernel call sets :attr:`SpeedPath.one_call_turns` and implements
:meth:`SpeedPath.paper_turn`.

:class:`_Views` (what every path shares) and :class:`_LoggedMerges` (eq. 9 through kernels and a log)
are the paths' common implementation.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import ClassVar, NamedTuple

import numpy as np

from ..result import ContactEvent
from .state import RunState

__all__ = ["SpeedPath", "HandOut"]


class SpeedPath(ABC):
    """The declared interface of a speed path: every member the loop and the strategies use."""

    #: the path's name ("reference", "compiled", "indexed")
    name: ClassVar[str] = ""
    #: whether :meth:`candidates_and_goal` is implemented (the candidates and the goal in one call)
    fuses_goal: ClassVar[bool] = False
    #: whether :meth:`paper_turn` is implemented (the paper's whole turn in one kernel call)
    one_call_turns: ClassVar[bool] = False
    #: seconds in the per-step solver and its check (NaN where the hand-out is fused with the search)
    solve_seconds: float = math.nan
    #: the candidate count the path keeps lists for (``h``, or the circle reading's cap)
    n_select: int
    #: the samples' coordinates, contiguous float64
    Yx: np.ndarray
    Yy: np.ndarray
    #: agent ``k``'s view ``n^k_t`` (a row of ``run.views``), by ``k``
    view_rows: list
    #: the engine's compiled kernels (:func:`otbench.engine._kernels.load`), or None on numpy
    kern: object

    @classmethod
    @abstractmethod
    def supports(cls, *, kernels: bool, greedy: bool, observers: bool) -> tuple[bool, str]:
        """Whether this path can run with these choices, and if not why."""

    @abstractmethod
    def exchange(self, k: int, step: int) -> list[int]:
        """Contact and merge (eq. 9) at the start of agent ``k``'s turn: ``k``'s group, sorted."""

    @abstractmethod
    def candidates(self, k: int, h: int, mode: str, r0: float, delta: float, max_candidates: int) -> np.ndarray:
        """Agent ``k``'s candidate points from its position (the candidate selection), in (distance, index) order."""

    @abstractmethod
    def hand_out(self, k: int, step: int, new, prev, mass: int, hand: HandOut):
        """LP (7) at ``new``, solved, checked and applied: ``(objective, fallback, problem, plan, failure)``."""

    @abstractmethod
    def remaining_cost(self, q: int) -> float:
        """``sum_j n^q_t(y_j) ||x^q_t - y_j||`` in units x distance (Theorem 1's second term, eq. 7)."""

    def whole_turns(self, turn, stages):
        """The loop's agent turn (stages 1-5): ``stages`` here; a path that takes the whole turn in one call returns
        its own."""
        return stages

    def observed(self) -> tuple[np.ndarray, np.ndarray]:
        """Every view and every distance row, read-only (what observers see); only on paths that support them."""
        raise NotImplementedError(f"the {self.name} path keeps no distance rows for observers")

    def candidates_and_goal(self, k: int, perms: np.ndarray | None) -> tuple[np.ndarray, int]:
        """The ``knn`` candidates of ``k`` and the paper's goal in one call (where :attr:`fuses_goal`)."""
        raise NotImplementedError(f"the {self.name} path does not fuse the goal with the candidates")

    def paper_turn(self, perms: np.ndarray | None, staged):
        """The paper strategy's turn function in one kernel call a turn (where :attr:`one_call_turns`)."""
        raise NotImplementedError(f"the {self.name} path has no one-call paper turn")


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


class _Views(SpeedPath):
    """What every path shares: the run, the readings it needs, and the candidate count."""

    name = ""
    #: the nearest-points list holds this many points beyond the candidate count (speed only: any value gives
    #: the same run, as the lists are exact prefixes of the (distance, index) order)
    near_extra = 8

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

    def _record(self, step: int, k: int, group: list[int]) -> None:
        run = self.run
        for q in group:
            if run.totals[q] == 0:
                run.finish(q)
        run.contacts.append(ContactEvent(step, k, tuple(group)))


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

    def grow_log(self, n: int) -> None:
        """Make room in the log of changed entries for ``n`` more (grown by doubling, at least ``n``)."""
        if self.logging and self.log_len + n > len(self.log_j):
            self.log_j = np.concatenate([self.log_j, np.empty(max(len(self.log_j), n), np.int64)])
