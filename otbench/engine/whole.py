"""The indexed path's agent turn in one kernel call: stages 1-5 of the loop (:func:`~otbench.engine._agent_kernels.agent_turn_brute`).

:class:`WholeTurns` stands where the loop calls :class:`~otbench.engine.loop.StagedTurn`
(the same call, the same answer), when the run takes the paper's strategy on the
indexed path with no observer. The kernel keeps the state that the stages keep in
Python lists (totals, the sums of ``W~``, who is done, the contact skip's clock) in
two small arrays, and writes the per-step rows and the contact events into tables;
:meth:`WholeTurns.sync_out` copies all of it to the run and its views, and
:meth:`WholeTurns.sync_in` back, around a turn that the kernel leaves to Python
(:data:`~otbench.engine._agent_kernels.STAGED`, :data:`~otbench.engine._agent_kernels.COMPLETE`)
and at the end of the run.
"""

from __future__ import annotations

import time
from functools import partial

import numpy as np

from ..result import ContactEvent

__all__ = ["WholeTurns"]


class WholeTurns:
    """Agent turns of the paper's strategy on the indexed path, each in one kernel call.

    Parameters
    ----------
    views : IndexedViews
        The run's views (:mod:`otbench.engine.indexed`: their arenas by :meth:`~IndexedViews.section`, merge state
        by :meth:`~IndexedViews.share_merge_state`, the log and the contact clock by :meth:`~IndexedViews.clock`).
    perms : ndarray or None
        The orderings the goal is scored by (eq. 4-5); None: Held-Karp.
    staged : callable
        The strategy's stage-3 turn, for turns with fewer than ``n_select`` candidates left.
    stages : StagedTurn
        The loop's staged turn: stages 2-5 of a turn that Python finishes.
    """

    def __init__(self, views, perms, staged, stages):
        from . import _agent_kernels as ak
        from . import _turn_kernels as tk

        run = views.run
        self.ak, self.views, self.run, self.staged, self.stages = ak, views, run, staged, stages
        n = run.n_agents
        lay = self.lay = ak.state_layout(n)
        S = self.S = views.section(views.I, tk.STATE, lay["size"])
        SF = self.SF = views.section(views.F, tk.STATEF, lay["size_f"])
        # (w_ub_every may exceed int64; any value above the run's M steps logs the same rows)
        S[[ak.COMM, ak.RELAY, ak.OWN, ak.EVERY, ak.FIN_COMM, ak.NEAR, ak.LOGGING]] = (
            views.comm_on, views.relay, run.own_bound, min(views.every, run.M + 1), run.finished_communicate,
            views.n_near, views.logging)
        SF[[ak.R_COMM, ak.UNIT, ak.STEP_BOUND, ak.R_MARGIN]] = views.r_comm, run.unit, views.step_bound, views.r_margin
        # the merge's arrays live in S from now on: the Python stages and the kernel share them
        views.share_merge_state(S, lay)
        self.rows = views.section(views.F, tk.ROWS, tk.ROW_CAP * tk.ROW_LEN).reshape(tk.ROW_CAP, tk.ROW_LEN)
        self.cont = views.section(views.I, tk.CONT, tk.CONT_CAP * (3 + n)).reshape(tk.CONT_CAP, 3 + n)
        self.perms = perms if perms is not None else np.zeros((0, 0), np.int64)
        kernel = ak.agent_turn_dp if perms is None else ak.agent_turn_brute
        self.kernel = partial(kernel, views.I, views.F, views.L, run.present, self.perms)
        self.t = [0.0]  # seconds in the turns
        self.sync_in()

        self.play = self._play()

    def _play(self):
        """``play(k, step)``: agent ``k``'s turn of ``step`` (stages 1-5), as :meth:`~otbench.engine.loop.StagedTurn.
        play` (a closure over the run's constants: this call is a good part of the turn's Python)."""
        kernel, views, clock, t = self.kernel, self.views, time.perf_counter, self.t
        ACTED, FINISHED, ROOM, room, in_python = self.ak.ACTED, self.ak.FINISHED, self.ak.ROOM, self._room, self._in_python

        def play(k: int, step: int) -> bool | None:
            t0 = clock()
            code = kernel(views.log_j, k, step)
            if code == ACTED:
                t[0] += clock() - t0
                return True
            while code == ROOM:
                room()
                code = kernel(views.log_j, k, step)
            result = False if code == FINISHED else True if code == ACTED else in_python(k, step, code)
            t[0] += clock() - t0
            return result

        return play

    def _in_python(self, k: int, step: int, code: int) -> bool | None:
        """Stages 2-5 (or 3-5) of a turn the kernel left to Python, after its contact stage."""
        ak, S, SF = self.ak, self.S, self.SF
        self.sync_out()
        group = self.views.merge_out[0, : S[ak.OUT_G]].tolist()
        if code == ak.STAGED:
            turn = self.staged
        else:
            m, goal, nsel, mass, want = S[[ak.OUT_M, ak.OUT_GOAL, ak.OUT_NSEL, ak.OUT_MASS, ak.OUT_WANT]].tolist()
            x, y, objective, rest = SF[[ak.OUT_X, ak.OUT_Y, ak.OUT_OBJ, ak.OUT_REST]].tolist()
            tr = self.views.completed_turn(k, step, (m, goal, x, y, nsel, objective, rest, mass, bool(want)))
            turn = lambda k, step: tr  # noqa: E731  (the turn is done: the stages take it as it is)
        result = self.stages.after_contact(k, step, group, turn, time.perf_counter())
        self.sync_in()
        return result

    def _room(self) -> None:
        """Make room in the log (the hand-out's): grow it; or in the tables of rows and contacts: hand them over."""
        views, ak, S = self.views, self.ak, self.S
        views.log_len = int(S[ak.LOG_LEN])
        views.grow_log(views.n_near)
        self._hand_over()

    def _hand_over(self) -> None:
        """The rows and contact events the kernel wrote, to the run (the tables are empty again)."""
        ak, S, run = self.ak, self.S, self.run
        if S[ak.N_ROWS]:
            run.add_rows(self.rows[: S[ak.N_ROWS]].copy())
            S[ak.N_ROWS] = 0
        for c in self.cont[: S[ak.N_CONT]].tolist():
            run.contacts.append(ContactEvent(c[0], c[1], tuple(c[3 : 3 + c[2]])))
        S[ak.N_CONT] = 0

    def sync_out(self) -> None:
        """The kernel's state into the run and its views: the lists, the log's length, the rows and contacts."""
        run, views, S, SF, ak, lay, n = self.run, self.views, self.S, self.SF, self.ak, self.lay, self.run.n_agents
        run.totals[:] = S[lay["totals"] : lay["totals"] + n].tolist()
        run.done[:] = (S[lay["done"] : lay["done"] + n] != 0).tolist()
        run.steps_per_agent[:] = S[lay["steps"] : lay["steps"] + n].tolist()
        run.cum_w_tilde[:] = SF[lay["cum"] : lay["cum"] + n].tolist()
        views.apart_until[:] = SF[lay["apart"] : lay["apart"] + n].tolist()
        run.positions[:] = [(x, y) for x, y in run.P.tolist()]
        views.set_clock(int(S[ak.TURNS]), int(S[ak.LOG_LEN]), int(S[ak.NEXT_SYNC]))
        self._hand_over()

    def sync_in(self) -> None:
        """The run's state (as the Python stages left it) into the kernel's arrays."""
        run, views, S, SF, ak, lay, n = self.run, self.views, self.S, self.SF, self.ak, self.lay, self.run.n_agents
        S[lay["totals"] : lay["totals"] + n] = run.totals
        S[lay["done"] : lay["done"] + n] = run.done
        S[lay["steps"] : lay["steps"] + n] = run.steps_per_agent
        SF[lay["cum"] : lay["cum"] + n] = run.cum_w_tilde
        SF[lay["apart"] : lay["apart"] + n] = views.apart_until
        S[ak.TURNS], S[ak.LOG_LEN], S[ak.NEXT_SYNC] = views.clock()

    def seconds(self) -> dict[str, float]:
        """Seconds in the turns: the kernel takes the whole turn, so contact and bound are in ``turn``."""
        return {"contact": 0.0, "turn": self.t[0], "bound": 0.0, "observe": 0.0}

    def sync(self) -> None:
        """Everything the kernel holds goes to the run (at its end, and before a guard reads it)."""
        self.sync_out()
