"""The paper's strategy (Kabir & Lee 2020, Algorithm 1 lines 5-10): the default.

Each turn: the candidates (the ``h`` nearest points of positive weight, or the
paper's grown circle), the cheapest of the ``c!`` visiting orders (eq. 4-5), one
step towards its first point (eq. 8), and one robot point's mass handed out by the
per-step LP (7) from the new position (Proposition 1's greedy, or any registered
solver).
"""

from __future__ import annotations

import numpy as np

from otbench.engine.motion import compiled_move_exact, move
from otbench.engine.planner import best_path, compiled_goal, permutations, resolve_planner
from otbench.engine.state import Turn
from otbench.engine.strategy import BaseStrategy


class Strategy(BaseStrategy):
    name = "paper"
    description = "Kabir & Lee 2020: h nearest candidates, cheapest of the h! paths (eq. 4-5), LP (7) hand-out"
    source = "Kabir & Lee, arXiv 2009.14434, Algorithm 1 and eq. (4)-(9)"
    parameters = {}
    paths = ("indexed", "compiled", "reference")
    # eq. (8) moves at most u_max * dt, clamped or literal (a subclass that moves otherwise sets this False)
    bounded_moves = True

    def start(self, run, views, hand, planner):
        turn = PaperTurn(run, views, hand, planner)
        return turn.fused_turn() if turn.fused else turn


class PaperTurn:
    """One run's agent turn under the paper's rule (the readings come from the scenario)."""

    def __init__(self, run, views, hand, planner):
        sc, rd = run.scenario, run.scenario.readings
        self.run, self.views, self.hand = run, views, hand
        self.h, self.mode, self.r0, self.delta, self.max_cand = sc.h, rd.neighbours, sc.r0, sc.delta, rd.max_candidates
        self.u_max, self.dt, self.motion = sc.u_max, sc.dt, rd.motion
        self.Y, self.Yx, self.Yy = run.samples, views.Yx, views.Yy
        self.Yx_list, self.Yy_list = views.Yx.tolist(), views.Yy.tolist()  # (the same floats, without numpy scalars)
        kern = views.kern
        self.methods = {c: resolve_planner(planner, c, compiled=kern is not None) for c in range(1, views.n_select + 1)}
        self.perms_of: dict[int, np.ndarray] = {}  # (filled as needed: 10! orderings take 290 MB)
        if kern is not None:
            self.k_goal = compiled_goal("brute")
            if "dp" in self.methods.values():
                self.k_goal_dp = compiled_goal("dp")
        self.kern = kern
        # the indexed path finds the candidates and scores their orderings in one kernel call
        self.fused = views.fuses_goal and self.mode == "knn"
        if self.fused:  # (None: the Held-Karp search)
            n = views.n_select
            self.fused_perms = None if self.methods[n] == "dp" else permutations(n)
        # ... and, where its compiled move is CPython's to the bit, the move and the hand-out in the same call
        self.whole = self.fused and views.one_call_turns and compiled_move_exact()

    def __call__(self, k: int, step: int) -> Turn:
        run, views = self.run, self.views
        prev = run.positions[k]
        cands = views.candidates(k, self.h, self.mode, self.r0, self.delta, self.max_cand)
        goal = self.goal(prev, cands, views.view_rows[k])  # eq. (4)-(5)
        new = move(prev, (self.Yx_list[goal], self.Yy_list[goal]), self.u_max, self.dt, self.motion)  # eq. (8)
        mass = min(run.cap, run.totals[k])
        objective, fallback, problem, plan, failure = views.hand_out(k, step, new, prev, mass, self.hand)  # LP (7)
        return Turn(prev, new, goal, len(cands), mass, objective, fallback,
                    cands if self.hand.keep else None, problem, plan, failure)

    def fused_turn(self):
        """:meth:`__call__` on a path that finds the candidates and the goal in one call, with the run's
        constants bound once (a turn is a few microseconds: attribute look-ups are a good part of it); where the
        path also takes the move and the hand-out in that call, its one-call turn, with this one as its fallback."""
        positions, totals, cap, hand = self.run.positions, self.run.totals, self.run.cap, self.hand
        both, hand_out, goal_of, rows = self.views.candidates_and_goal, self.views.hand_out, self.goal, self.views.view_rows
        perms, Yx, Yy, u_max, dt, motion = self.fused_perms, self.Yx_list, self.Yy_list, self.u_max, self.dt, self.motion

        def turn(k: int, step: int) -> Turn:
            prev = positions[k]
            cands, goal = both(k, perms)  # the candidates and the goal (eq. 4-5)
            if goal < 0:  # (fewer candidates than n_select)
                goal = goal_of(prev, cands, rows[k])
            new = move(prev, (Yx[goal], Yy[goal]), u_max, dt, motion)  # eq. (8)
            mass = min(cap, totals[k])
            objective, fallback, problem, plan, failure = hand_out(k, step, new, prev, mass, hand)  # LP (7)
            return Turn(prev, new, goal, len(cands), mass, objective, fallback, None, problem, plan, failure)

        # the whole turn in one kernel call, when all n_select candidates are there (else `turn`)
        return self.views.paper_turn(perms, turn) if self.whole else turn

    def goal(self, prev, cands, view) -> int:
        """The first point of the cheapest path through the candidates (eq. 4-5), ties to the first ordering."""
        n = len(cands)
        method = self.methods.get(n, "brute")
        if self.kern is not None and n:
            if method == "dp":
                return self.k_goal_dp(prev[0], prev[1], self.Yx, self.Yy, view, cands)
            perms = self.perms_of.get(n)
            if perms is None:
                perms = self.perms_of[n] = permutations(n)
            return self.k_goal(prev[0], prev[1], self.Yx, self.Yy, view, cands, perms)
        choice = best_path(np.asarray(prev), self.Y[cands], view[cands], method=method)
        return int(cands[choice.order[0]])
