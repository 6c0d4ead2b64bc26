"""The indexed speed path: a uniform grid per view, no pass over all ``N`` points per step (:class:`IndexedViews`).

Its state lives in two arenas, ``I`` (int64) and ``F`` (float64), laid out by ``L``
(:func:`otbench.engine._turn_kernels.layout`); :meth:`IndexedViews.section` reads a section,
:meth:`IndexedViews.share_merge_state` and :meth:`IndexedViews.clock` / :meth:`IndexedViews.set_clock`
are what the one-call agent turn (:mod:`otbench.engine.whole`) shares with it.
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np

from .neighbours import count_in_circle
from .speedpath import HandOut, _LoggedMerges, _Views
from .state import RunState, Turn

__all__ = ["IndexedViews"]

_INT64 = np.dtype(np.int64)


class IndexedViews(_LoggedMerges, _Views):
    """A uniform grid per view over its points of positive weight; no pass over all ``N`` points per step.

    Runs only the built-in greedy hand-out (Proposition 1 on the grid's nearest
    list), so it needs no distance row: nothing else reads one. The bound's
    O(N) sum runs over each view's positive points (``ACTIVE``), compacted as
    it goes, inside the hand-out's kernel when the bound will ask for it. The
    state lives in two arenas (:mod:`otbench.engine._turn_kernels`), so that a
    kernel call passes four arrays, not twenty.

    What the one-call agent turn (:class:`~otbench.engine.whole.WholeTurns`) shares with it, besides
    :meth:`section`, :meth:`share_merge_state`, :meth:`grow_log`, :meth:`clock` and :meth:`set_clock`: the
    arenas ``I``, ``F`` and their layout ``L``; the log ``log_j`` (``log_len`` entries) and ``logging``; the
    readings ``comm_on``, ``relay``, ``r_comm``, ``every``, ``n_near``; the contact skip's ``step_bound``,
    ``r_margin`` and ``apart_until``; ``merge_out``; and :meth:`completed_turn`.
    """

    name = "indexed"
    fuses_goal = True
    one_call_turns = True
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
        sec = self.section
        # (the run keeps its views, depletion steps and positions in this path's arenas, where the kernels work)
        run.place_arrays(sec(self.I, tk.VIEWS, n_a * N).reshape(n_a, N), sec(self.I, tk.DEPLETED, N),
                         sec(self.F, tk.PXY, 2 * n_a).reshape(n_a, 2))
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

    def section(self, A: np.ndarray, section: int, n: int) -> np.ndarray:
        """The ``n`` entries of section ``section`` of the arena ``A`` (``I`` or ``F``; the layout is ``L``)."""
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
            self.grow_log(self.n_near)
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
                self.grow_log(n_near)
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
        slots = self.section(self.I, tk.SLOTS, run.n_agents * N)[k * N : (k + 1) * N]
        nc = grid.gx * grid.gy
        live = self.section(self.I, tk.LIVE, run.n_agents * nc)[k * nc : (k + 1) * nc]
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
        self.grow_log(nsel)
        self.log_len = kern.apply_plan_logged(view, self.dot_rows[k], idx, units, nsel, run.depleted_at, step,
                                              self.log_j, self.log_len, self.logging)
        return nsel, units, dsel, objective

    def remaining_cost(self, q: int) -> float:
        if q == self._rest_k:  # (computed by this turn's hand-out, at the same position and views)
            self._rest_k = -1
            return self._rest_v
        x, y = self.positions[q]
        return self._remaining(q, x, y, self.plain)

    def share_merge_state(self, S: np.ndarray, lay: dict) -> None:
        """Move the merge's arrays (``sync_id``, ``sync_pos``, ``merge_out``) into ``S`` at ``lay``'s offsets, so the
        Python stages and the one-call turn's kernel share them."""
        n = self.run.n_agents
        for name in ("sync_id", "sync_pos"):
            S[lay[name] : lay[name] + n] = getattr(self, name)
            setattr(self, name, S[lay[name] : lay[name] + n])
        self.merge_out = S[lay["merge_out"] : lay["merge_out"] + 2 * n].reshape(2, n)

    def clock(self) -> tuple[int, int, int]:
        """``(turns, log_len, next_sync)``: the contact skip's turn count, the log's length, the next merge's id."""
        return self.turns, self.log_len, self.next_sync

    def set_clock(self, turns: int, log_len: int, next_sync: int) -> None:
        """Set what :meth:`clock` returns (after a kernel that advanced them)."""
        self.turns, self.log_len, self.next_sync = turns, log_len, next_sync
