"""One agent's whole turn of Algorithm 1 in one kernel call, on the indexed path with the paper's strategy.

:func:`agent_turn_brute` (and ``_dp``) does what :meth:`otbench.engine.loop.StagedTurn.play` does stage by
stage from Python, in the same order and with the same floating-point operations:

1. contact and merge (eq. 9): :meth:`otbench.engine.paths._LoggedMerges.exchange`,
   with its skip of contact tests that cannot find anyone;
2. an agent whose view is empty finishes;
3. the paper's turn (eq. 4-5, eq. 8, LP 7): :func:`~otbench.engine._turn_kernels.paper_turn_brute`
   (or ``_dp``), the kernel the one-call turn of :meth:`~otbench.engine.paths.IndexedViews.paper_turn` calls;
4. ``W~`` and ``W_UB`` (Theorem 1, eq. 7): :meth:`otbench.engine.state.RunState.advance`
   and :func:`otbench.engine.loop._w_ub`;
5. the row of the per-step table, and the contact event, into tables that
   :class:`otbench.engine.whole.WholeTurns` hands to the run state.

Where a turn needs what only Python does (fewer than ``n_select`` candidates
left; more points to list for the hand-out; a plan's objective this machine's
``np.dot`` must add), it stops after stage 1 or 3 and says so: Python finishes
that turn with the same code as every other path. Each call costs one crossing
into compiled code instead of about a dozen Python calls (a turn is a few
microseconds of work; the Python around it was twice that).

The run's state that the Python stages keep in lists (the totals, the sums of
``W~``, ...) lives here in two small arrays, ``S`` (int64) and ``SF`` (float64),
cut as :func:`state_layout` says; :class:`~otbench.engine.whole.WholeTurns` copies
it to the lists and back around a turn that Python finishes.
"""

from __future__ import annotations

import numpy as np

from .._jit import jit as _jit
from ._turn_kernels import (
    CAP_, CONT, CONT_CAP, N_, NA_, PLAIN_, PXY, ROW_CAP, ROW_LEN, ROWS, STATE, STATE_HEAD, STATE_ROWS, STATEF,
    STATEF_ROWS, VIEWS, VIEWSF, apart_for, merge, nearest_other, paper_turn_brute, paper_turn_dp, remaining,
)

__all__ = ["state_layout", "agent_turn_brute", "agent_turn_dp", "ACTED", "FINISHED", "STAGED", "COMPLETE", "ROOM"]

#: what :func:`agent_turn_brute` returns: the turn is done and recorded; the agent's view was empty (it finished, no
#: row); Python takes the turn from stage 3 (fewer than n_select candidates); Python completes the hand-out of a
#: turn that moved (more points to list, or the objective to add); nothing was done, a table needs room first
ACTED, FINISHED, STAGED, COMPLETE, ROOM = range(5)

#: int64 scalars at the head of ``S``: agent turns so far (the contact skip's clock), the log's length, the next
#: merge's sync mark, rows and contacts written, contact tests run, the run's switches, and what a turn left to
#: Python needs (the group's size, the candidates' count, the goal, the points planned, the mass, ``want``)
(TURNS, LOG_LEN, NEXT_SYNC, N_ROWS, N_CONT, TESTS, COMM, RELAY, OWN, EVERY, FIN_COMM, NEAR, LOGGING, _,
 OUT_G, OUT_M, OUT_GOAL, OUT_NSEL, OUT_MASS, OUT_WANT) = range(20)
#: float64 scalars at the head of ``SF``: r_comm, one unit's mass, the skip's step bound and margin, and what a
#: turn left to Python needs (the new position, the objective, the bound's sum)
R_COMM, UNIT, STEP_BOUND, R_MARGIN, OUT_X, OUT_Y, OUT_OBJ, OUT_REST = range(8)
#: where the per-agent rows start; row ``r`` of agent ``k`` is at ``HEAD + r * n_agents + k``
HEAD = STATE_HEAD
#: the rows of ``S``: totals, done, steps, sync id, sync position, the merge's output (its last two rows: the
#: group, and each member's change)
TOTALS_ROW, DONE_ROW, STEPS_ROW, SYNC_ID_ROW, SYNC_POS_ROW, MERGE_OUT_ROW = range(STATE_ROWS - 1)
#: the rows of ``SF``: the sums of W~, the contact skip's next test
CUM_ROW, APART_ROW = range(STATEF_ROWS)


def state_layout(n_agents: int) -> dict[str, int]:
    """Offsets of the per-agent rows of ``S`` and ``SF`` (each ``n_agents`` long) and the two sections' sizes
    (:func:`~otbench.engine._turn_kernels.layout` makes room for them in the arenas)."""
    rows = {"totals": TOTALS_ROW, "done": DONE_ROW, "steps": STEPS_ROW, "sync_id": SYNC_ID_ROW,
            "sync_pos": SYNC_POS_ROW, "merge_out": MERGE_OUT_ROW, "cum": CUM_ROW, "apart": APART_ROW}
    return {**{name: HEAD + r * n_agents for name, r in rows.items()},
            "size": HEAD + STATE_ROWS * n_agents, "size_f": HEAD + STATEF_ROWS * n_agents}


@_jit
def _finish(S, present, q, n):
    """:meth:`otbench.engine.state.RunState.finish`."""
    S[HEAD + DONE_ROW * n + q] = 1
    present[q] = S[FIN_COMM] != 0


@_jit
def _contact(I, F, L, S, SF, P, present, log_j, k, step):
    """Stage 1 (:meth:`otbench.engine.paths._LoggedMerges.exchange`): the group's size, written in the merge's
    output row 0 (1: ``k`` alone)."""
    n, N = L[NA_], L[N_]
    mout = S[HEAD + MERGE_OUT_ROW * n : HEAD + (MERGE_OUT_ROW + 2) * n].reshape((2, n))
    mout[0, 0] = k
    if S[COMM] == 0:
        return 1
    turn = S[TURNS]
    S[TURNS] = turn + 1
    if turn < SF[HEAD + APART_ROW * n + k]:
        return 1
    S[TESTS] += 1
    d = nearest_other(P, present, k)
    if not d <= SF[R_COMM]:  # (NaN: no present agent to test)
        SF[HEAD + APART_ROW * n + k] = turn + apart_for(d, SF[R_COMM], SF[STEP_BOUND], SF[R_MARGIN])
        return 1
    views = I[L[VIEWS] : L[VIEWS] + n * N].reshape((n, N))
    viewsf = F[L[VIEWSF] : L[VIEWSF] + n * N].reshape((n, N))
    g, logged = merge(P, present, k, SF[R_COMM], S[RELAY] != 0, views, viewsf, log_j, S[LOG_LEN],
                      S[HEAD + SYNC_ID_ROW * n : HEAD + (SYNC_ID_ROW + 1) * n],
                      S[HEAD + SYNC_POS_ROW * n : HEAD + (SYNC_POS_ROW + 1) * n], S[NEXT_SYNC], mout)
    S[NEXT_SYNC] += 1
    c = S[N_CONT]
    row = I[L[CONT] + c * (3 + n) : L[CONT] + (c + 1) * (3 + n)]
    row[0], row[1], row[2] = step, k, g
    for a in range(g):
        q = mout[0, a]
        t = HEAD + TOTALS_ROW * n + q
        S[t] = S[t] - mout[1, a] if logged else mout[1, a]
        row[3 + a] = q
    S[N_CONT] = c + 1
    for a in range(g):  # (:meth:`otbench.engine.paths._Views._record`)
        if S[HEAD + TOTALS_ROW * n + mout[0, a]] == 0:
            _finish(S, present, mout[0, a], n)
    return g


@_jit
def _bound(I, F, L, S, SF, P, k, g, rest):
    """Stage 4's ``W_UB^k`` (:func:`otbench.engine.loop._w_ub`): ``k``'s own terms, or its group's."""
    n, unit = L[NA_], SF[UNIT]
    if S[OWN] != 0:
        return SF[HEAD + CUM_ROW * n + k] + rest * unit
    w_ub = 0.0
    for a in range(g):
        q = S[HEAD + MERGE_OUT_ROW * n + a]
        r = rest if q == k else remaining(I, F, L, q, P[q, 0], P[q, 1], L[PLAIN_] != 0)
        w_ub += SF[HEAD + CUM_ROW * n + q] + r * unit
    return w_ub


@_jit
def _advance(S, SF, P, present, k, mass, x, y, objective, n):
    """Stage 4 (:meth:`otbench.engine.state.RunState.advance`): returns ``W~^k`` in mass x distance."""
    left = S[HEAD + TOTALS_ROW * n + k] - mass
    S[HEAD + TOTALS_ROW * n + k] = left
    if left == 0:
        _finish(S, present, k, n)
    P[k, 0], P[k, 1] = x, y
    S[HEAD + STEPS_ROW * n + k] += 1
    w_tilde = objective * SF[UNIT]
    SF[HEAD + CUM_ROW * n + k] += w_tilde
    return w_tilde


@_jit
def _out(S, SF, g, m, goal, x, y, nsel, objective, rest, mass, want):
    """What a turn left to Python needs, into the scalars of ``S`` and ``SF``."""
    S[OUT_G], S[OUT_M], S[OUT_GOAL], S[OUT_NSEL], S[OUT_MASS], S[OUT_WANT] = g, m, goal, nsel, mass, want
    SF[OUT_X], SF[OUT_Y], SF[OUT_OBJ], SF[OUT_REST] = x, y, objective, rest


@_jit
def _record(F, L, S, SF, step, k, x, y, goal, m, mass, w_tilde, w_ub):
    """Stage 5: the row of the per-step table (:meth:`otbench.engine.state.RunState.record`)."""
    n, o = L[NA_], L[ROWS] + S[N_ROWS] * ROW_LEN
    r = F[o : o + ROW_LEN]
    r[0], r[1], r[2], r[3], r[4], r[5] = step, k, x, y, goal, m
    r[6], r[7], r[8], r[9], r[10] = mass, w_tilde, w_ub, S[HEAD + TOTALS_ROW * n + k] * SF[UNIT], 0.0
    S[N_ROWS] += 1


@_jit
def _stages_1_2(I, F, L, present, log_j, k, step):
    """Room in the tables, then stages 1 and 2: ``(code, group size, mass, want)``, the code -1 where the turn
    goes on to stage 3."""
    n = L[NA_]
    S = I[L[STATE] : L[STATE] + HEAD + STATE_ROWS * n]
    if S[HEAD + DONE_ROW * n + k] != 0:
        return FINISHED, 0, 0, False
    if (S[LOGGING] != 0 and S[LOG_LEN] + S[NEAR] > log_j.shape[0]) or S[N_ROWS] >= ROW_CAP or S[N_CONT] >= CONT_CAP:
        return ROOM, 0, 0, False
    SF, P = F[L[STATEF] : L[STATEF] + HEAD + STATEF_ROWS * n], F[L[PXY] : L[PXY] + 2 * n].reshape((n, 2))
    g = _contact(I, F, L, S, SF, P, present, log_j, k, step)
    total = S[HEAD + TOTALS_ROW * n + k]
    if total == 0:
        _finish(S, present, k, n)
        return FINISHED, g, 0, False
    mass = min(L[CAP_], total)
    return -1, g, mass, step % S[EVERY] == 0 or total == mass  # (want: the bound will ask for this sum)


@_jit
def _stages_4_5(I, F, L, present, k, step, g, mass, want, turn):
    """Stages 4 and 5 after the paper's turn (``turn``: what :func:`~otbench.engine._turn_kernels.paper_turn_brute`
    returned), or the turn's data into the ``OUT_`` scalars where Python must finish it; returns the code."""
    n = L[NA_]
    S, SF = I[L[STATE] : L[STATE] + HEAD + STATE_ROWS * n], F[L[STATEF] : L[STATEF] + HEAD + STATEF_ROWS * n]
    P = F[L[PXY] : L[PXY] + 2 * n].reshape((n, 2))
    code, m, goal, x, y, nsel, objective, log_len, rest = turn
    S[LOG_LEN] = log_len
    if code != 0 or objective != objective:  # (1: few candidates left; 2 or NaN: the hand-out to complete)
        _out(S, SF, g, m, goal, x, y, nsel, objective, rest, mass, want)
        return STAGED if code == 1 else COMPLETE
    w_tilde = _advance(S, SF, P, present, k, mass, x, y, objective, n)
    w_ub = _bound(I, F, L, S, SF, P, k, g, rest) if step % S[EVERY] == 0 or S[HEAD + TOTALS_ROW * n + k] == 0 else np.nan
    _record(F, L, S, SF, step, k, x, y, goal, m, mass, w_tilde, w_ub)
    return ACTED


@_jit
def agent_turn_brute(I, F, L, present, perms, log_j, k, step):
    """Agent ``k``'s turn of ``step``, stages 1-5 (see the module docstring), the goal by every ordering in ``perms``.

    Returns the code (:data:`ACTED` ... :data:`ROOM`); for :data:`STAGED` and
    :data:`COMPLETE` the contact group's size (its members in the merge's output
    row 0) and what :func:`~otbench.engine._turn_kernels.paper_turn_brute`
    returned are in the ``OUT_`` scalars, for Python to finish the turn as
    :meth:`~otbench.engine.paths.IndexedViews.paper_turn` does. An agent that had
    finished takes no turn (:data:`FINISHED`).
    """
    code, g, mass, want = _stages_1_2(I, F, L, present, log_j, k, step)
    if code >= 0:
        return code
    S, o = I[L[STATE] : L[STATE] + HEAD], L[PXY] + 2 * k
    turn = paper_turn_brute(I, F, L, k, F[o], F[o + 1], perms, mass, step, log_j, S[LOG_LEN], S[LOGGING] != 0, want)
    return _stages_4_5(I, F, L, present, k, step, g, mass, want, turn)


@_jit
def agent_turn_dp(I, F, L, present, perms, log_j, k, step):
    """:func:`agent_turn_brute` with the Held-Karp search for the goal (``perms`` is not read); a kernel of its
    own, so that a run compiles only the planner it uses."""
    code, g, mass, want = _stages_1_2(I, F, L, present, log_j, k, step)
    if code >= 0:
        return code
    S, o = I[L[STATE] : L[STATE] + HEAD], L[PXY] + 2 * k
    turn = paper_turn_dp(I, F, L, k, F[o], F[o + 1], perms, mass, step, log_j, S[LOG_LEN], S[LOGGING] != 0, want)
    return _stages_4_5(I, F, L, present, k, step, g, mass, want, turn)
