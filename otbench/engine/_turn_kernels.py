"""Compiled pieces of one agent turn on the indexed path (:class:`otbench.engine.paths.IndexedViews`).

Each kernel here strings together kernels of :mod:`otbench.engine._kernels` that the
loop used to call one by one from Python, so that the paper's turn crosses from Python
into compiled code once (:func:`paper_turn_brute`: candidates and goal, move, search,
hand-out and the bound's sum), plus a contact test where one is due (:func:`nearest_other`)
and a merge where agents meet. Their only arithmetic of their own is the move
(:mod:`otbench.engine._motion_kernels`, CPython's ``hypot`` to the bit) and a short plan's
objective (:mod:`otbench.engine._dot_kernels`, ``np.dot``'s float), each used only where a
battery checked once per process confirms it; otherwise the same kernels run in the same
order on the same buffers, so the run is the same bit for bit (the identical-run tests in
``tests/engine/test_engine.py`` check it).

A call into a kernel costs about 50-75 ns per array argument, so the indexed path
keeps its state in two arenas, one int64 array ``I`` and one float64 array ``F``,
cut into sections by the offsets in ``L`` (:func:`layout`); every kernel here takes
``(I, F, L)`` and an agent. The sections (per agent ``k`` where it says "rows"):

=============  =====  ============================================================
section        arena  holds
=============  =====  ============================================================
``VIEWS``      I      the views, rows of N (the run's ``views`` is this section)
``SLOTS``      I      the grid's point slots per view, rows of N (lazy deletion)
``LIVE``       I      live slots per cell per view, rows of n_cells
``CELL``       I      the grid's cell starts (n_cells + 1)
``NEAR_I``     I      the nearest positive points from the last search, rows of K
``NEAR_N``     I      how many of them per agent
``COMPLETE``   I      1 where they are all the view's positive points
``ACTIVE``     I      each view's positive points, increasing, rows of N (the bound)
``N_ACTIVE``   I      how many per agent
``CBUF``       I      the candidates of the current turn
``PIDX``       I      the current plan's points ...
``PUNITS``     I      ... and units
``DEPLETED``   I      the step at which each sample was first emptied (-1: never)
``VIEWSF``     F      float64 mirror of the views, rows of N
``NEAR_D``     F      distances of ``NEAR_I``, rows of K
``Q``          F      per agent: where it last searched (x, y) and the nearest distance found there
``GRID``       F      the grid's x0, y0, cell side, slack
``CDST``       F      distances of the candidates
``PD``         F      distances of the plan's points
``PUNITSF``    F      the plan's units as float64 (for the caller's ``np.dot``)
``AX``, ``AY``  F      the coordinates of each agent's ``ACTIVE`` points, in that order, rows of N
``DBUF``       F      distances from the agent to its ``ACTIVE`` points (the bound's first pass)
``YC``         F      the samples, (x, y) side by side (N by 2)
``YX``, ``YY``  F      their x and their y coordinates
``MOVE``       F      the robot's ``u_max`` and ``dt`` (eq. 8)
``CALLS``      I      per agent: bound sums since its ``ACTIVE`` list was last compacted
``STATE``      I      the one-call agent turn's state (:mod:`~otbench.engine._agent_kernels`)
``CONT``       I      ... its contact events not yet handed to the run (CONT_CAP rows)
``STATEF``     F      ... its float state
``ROWS``       F      ... its rows of the per-step table not yet handed to the run (ROW_CAP rows)
``PXY``        F      the agents' positions, one row each (the run's ``P``)
=============  =====  ============================================================
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import AVAILABLE
from .._jit import jit as _jit
from ..steplp_kernels import greedy_from_list
from ._brute_kernels import best_goal
from ._grid_kernels import grid_nearest
from ._near_kernels import candidates_with_d
from ._view_kernels import (apply_plan_logged, contact_group, mass_distance_sum, merge_views_logged,
                            merge_views_min)
from ._dot_kernels import MAX_N, short_dot
from ._motion_kernels import move_xy
from ._plan_kernels import best_goal_dp

__all__ = ["AVAILABLE", "layout", "nearest_other", "apart_for", "search", "candidates", "plan_brute", "plan_dp", "hand_out",
           "remaining", "paper_turn_brute", "paper_turn_dp"]

#: sizes at the head of L
N_, NA_, K_, NC_, NSEL_, GX_, GY_ = range(7)
#: the run's constants at its tail: a full step's units, whether the bound's sums may skip overflow checks, and
#: whether the move is eq. (8) as printed (``literal``) or clamped at the goal
CAP_, PLAIN_, LITERAL_ = 35, 36, 37
#: ... and whether a plan's objective may be added here (:mod:`otbench.engine._dot_kernels`: np.dot's float)
DOT_ = 38
#: int64 sections
VIEWS, SLOTS, LIVE, CELL, NEAR_I, NEAR_N, COMPLETE, ACTIVE, N_ACTIVE, CBUF, PIDX, PUNITS, DEPLETED, CALLS = range(7, 21)
#: float64 sections
VIEWSF, NEAR_D, Q, GRID, CDST, PD, PUNITSF, AX, AY, DBUF, YC, YX, YY, MOVE = range(21, 35)
#: the bound's sum compacts an agent's ACTIVE list (drops points of zero weight) every this many calls
COMPACT_EVERY = 16
#: the sections of the one-call agent turn (:mod:`otbench.engine._agent_kernels`), after the others: its state
#: (int64, float64), its tables of contact events and of rows (ROW_CAP and CONT_CAP long; Python empties them
#: when full) and the agents' positions (the run's ``P``)
STATE, CONT, STATEF, ROWS, PXY = range(39, 44)
#: the per-agent rows of the agent turn's state start here in STATE and STATEF (scalars before), and how many
#: rows of n_agents each holds (:mod:`otbench.engine._agent_kernels` names them)
STATE_HEAD, STATE_ROWS, STATEF_ROWS = 24, 7, 2
ROW_CAP, CONT_CAP, ROW_LEN = 1024, 256, 11


def layout(n_agents: int, N: int, K: int, n_cells: int, n_select: int, gx: int, gy: int):
    """``(L, size of I, size of F)``: the offsets of every section (see the module's table)."""
    n = n_agents
    i_sizes = [n * N, n * N, n * n_cells, n_cells + 1, n * K, n, n, n * N, n, n_select, K, K, N, n,
               STATE_HEAD + STATE_ROWS * n, CONT_CAP * (3 + n)]
    f_sizes = [n * N, n * K, 3 * n, 4, n_select, K, K, n * N, n * N, N, 2 * N, N, N, 2,
               STATE_HEAD + STATEF_ROWS * n, ROW_CAP * ROW_LEN, 2 * n]
    L = np.zeros(44, np.int64)
    L[:7] = (N, n, K, n_cells, n_select, gx, gy)
    i_at, f_at = np.concatenate([[0], np.cumsum(i_sizes)[:-1]]), np.concatenate([[0], np.cumsum(f_sizes)[:-1]])
    L[7:21], L[21:35] = i_at[:14], f_at[:14]
    L[[STATE, CONT]], L[[STATEF, ROWS, PXY]] = i_at[14:], f_at[14:]
    return L, int(sum(i_sizes)), int(sum(f_sizes))


@_jit
def nearest_other(P, present, k):
    """The smallest ``hypot(x_q - x_k, y_q - y_k)`` (the contact test's distance) over the present agents
    ``q != k`` whose distance is not NaN; NaN where there is none. So ``d <= r_comm`` is the first test of
    ``contact_group`` for every ``r_comm`` (some present agent within reach), and ``d`` also says how far
    the nearest one is (:meth:`otbench.engine.paths._LoggedMerges.exchange` skips tests with it)."""
    xk, yk = P[k, 0], P[k, 1]
    best, found = math.inf, False
    for q in range(P.shape[0]):
        if q != k and present[q]:
            d = math.hypot(P[q, 0] - xk, P[q, 1] - yk)
            if d == d and (not found or d < best):
                best, found = d, True
    return best if found else math.nan


@_jit
def apart_for(d, r_comm, step_bound, r_margin):
    """How many turns from a contact test that found the nearest agent at ``d > r_comm`` none can be within
    ``r_comm``: ``d - m * step_bound > r_comm`` with margins that cover every rounding (0: test again next turn,
    as where moves are unbounded, ``step_bound = inf``; inf: nobody moves, or no one to meet)."""
    if step_bound == math.inf:
        return 0.0
    if d != d or step_bound == 0.0:
        return math.inf
    gap = d - r_comm - r_margin - 1e-9 * d
    return gap / step_bound if gap > 0.0 else 0.0


@_jit
def merge(P, present, k, r_comm, relay, views, viewsf, log_j, log_len, sync_id, sync_pos, next_sync, out):
    """Agent ``k``'s contact group and the merge of its views (eq. 9), in one call.

    :func:`~otbench.engine._kernels.contact_group`, then, for a group that ends
    equal (relay, or pairwise with one neighbour) and was equal at its last
    merge (``sync_id``, at log position ``sync_pos``), the merge over the log's
    entries since then (:func:`~otbench.engine._kernels.merge_views_logged`),
    else over all N (:func:`~otbench.engine._kernels.merge_views_min`). Writes
    the group into ``out[0, :g]`` and each member's units lost (logged merge)
    or new total (full merge) into ``out[1, :g]``; the members' sync marks
    become ``next_sync`` (or -1 where their views need not end equal). Returns
    ``(g, logged)``.
    """
    group = contact_group(P, present, k, r_comm, relay)
    g = group.shape[0]
    equalises = relay or g == 2
    s0, start = sync_id[group[0]], sync_pos[group[0]]
    logged = equalises and s0 >= 0 and log_len - start <= views.shape[1]
    for a in range(g):
        logged = logged and sync_id[group[a]] == s0
    if logged:
        merge_views_logged(views, viewsf, group, log_j, start, log_len, out[1])
    else:
        sums = merge_views_min(views, viewsf, group, k, equalises)
        for a in range(g):
            out[1, a] = sums[a]
    for a in range(g):
        out[0, a] = group[a]
        sync_id[group[a]] = next_sync if equalises else -1
        sync_pos[group[a]] = log_len
    return g, logged


@_jit
def _points(F, L):
    N = L[N_]
    return F[L[YC] : L[YC] + 2 * N].reshape((N, 2))


@_jit
def _row(A, start, k, n):
    """Row ``k`` of ``n`` entries of the section of ``A`` that starts at ``start`` (``L[SECTION]``: an array
    read, so that numba compiles this once, not once for each section's literal number)."""
    o = start + k * n
    return A[o : o + n]


@_jit
def search(I, F, L, k, x, y):
    """The nearest positive points of agent ``k``'s view from ``(x, y)`` into its ``NEAR`` rows; returns their count.

    No point of positive weight lies closer than the nearest one found at the
    last search less the distance moved since (views only decrease), so the
    rings inside that disc are skipped (a margin of 1e-9 relative covers the
    rounding of both terms).
    """
    N, K, nc = L[N_], L[K_], L[NC_]
    q = _row(F, L[Q], k, 3)
    g = _row(F, L[GRID], 0, 4)
    r_empty = 0.0
    if I[L[NEAR_N] + k]:
        moved = math.hypot(x - q[0], y - q[1])
        r_empty = max(q[2] - moved - 1e-9 * (q[2] + moved), 0.0)
    near_i, near_d = _row(I, L[NEAR_I], k, K), _row(F, L[NEAR_D], k, K)
    c = grid_nearest(_points(F, L), x, y, _row(I, L[VIEWS], k, N), _row(I, L[SLOTS], k, N), _row(I, L[LIVE], k, nc),
                     _row(I, L[CELL], 0, nc + 1), g[0], g[1], g[2], L[GX_], L[GY_], g[3], r_empty, near_i, near_d)
    q[0], q[1] = x, y
    q[2] = near_d[0] if c else 0.0
    I[L[NEAR_N] + k] = c
    I[L[COMPLETE] + k] = 1 if c < K else 0
    return c


@_jit
def candidates(I, F, L, k, x, y):
    """Agent ``k``'s candidates into ``CBUF``/``CDST`` from its list; returns how many, or -1.

    The first ``n_select`` points of positive weight, nearest first, from the
    nearest points its last search listed (views only decrease, so those still
    positive, in order, begin the current order). -1: too few of them are left
    and the list was not complete; the caller searches again (:func:`search`,
    kept out of this kernel so that the grid search is compiled into fewer
    kernels) and calls this once more.
    """
    N, K, n_sel = L[N_], L[K_], L[NSEL_]
    if I[L[NEAR_N] + k] == 0 and I[L[COMPLETE] + k] != 0:  # (the last search found nothing)
        return 0
    return candidates_with_d(_row(I, L[NEAR_I], k, K), _row(F, L[NEAR_D], k, K), I[L[NEAR_N] + k],
                             I[L[COMPLETE] + k] != 0, _row(I, L[VIEWS], k, N), n_sel, _row(I, L[CBUF], 0, n_sel),
                             _row(F, L[CDST], 0, n_sel))


@_jit
def plan_brute(I, F, L, k, x, y, perms):
    """:func:`candidates`, then the goal among all ``n_select`` of them by every ordering in ``perms``
    (eq. 4-5, :func:`~otbench.engine._kernels.best_goal`); the goal is -1 when fewer were found."""
    m = candidates(I, F, L, k, x, y)
    if m != L[NSEL_]:
        return m, -1
    N = L[N_]
    return m, best_goal(x, y, _row(F, L[YX], 0, N), _row(F, L[YY], 0, N), _row(I, L[VIEWS], k, N), _row(I, L[CBUF], 0, m),
                        perms)


@_jit
def plan_dp(I, F, L, k, x, y):
    """:func:`plan_brute` with the Held-Karp search (:func:`~otbench.engine._plan_kernels.best_goal_dp`)."""
    m = candidates(I, F, L, k, x, y)
    if m != L[NSEL_]:
        return m, -1
    N = L[N_]
    return m, best_goal_dp(x, y, _row(F, L[YX], 0, N), _row(F, L[YY], 0, N), _row(I, L[VIEWS], k, N),
                           _row(I, L[CBUF], 0, m))


@_jit
def hand_out(I, F, L, k, x, y, mass, step, log_j, log_len, log, want_rest):
    """Search from the new position ``(x, y)`` (:func:`search`), fill greedily (Proposition 1) and hand
    the plan out, in one call (a call from Python costs more than the search itself).

    The full step's mass ``cap`` and the caller's overflow check ``plain`` (see
    :func:`remaining`) are the run's constants in ``L``. Returns
    ``(n_planned, objective, log_len, rest)``. ``n_planned = 0``: the listed
    points cannot take the whole mass and nothing was handed out (the caller
    lists more points). The objective is ``np.dot(units, d)``'s float (one point:
    the product; more, where ``L[DOT_]`` says :func:`~otbench.engine._dot_kernels.short_dot`
    is this machine's ``np.dot``), else NaN (the caller computes it); the log
    must have room for ``K`` more entries. With ``want_rest``, ``rest`` is
    :func:`remaining` after the hand-out (else NaN).
    """
    N, K, cap = L[N_], L[K_], L[CAP_]
    c = search(I, F, L, k, x, y)
    view, viewf = _row(I, L[VIEWS], k, N), _row(F, L[VIEWSF], k, N)
    idx, units, dsel = _row(I, L[PIDX], 0, K), _row(I, L[PUNITS], 0, K), _row(F, L[PD], 0, K)
    nsel, objective = greedy_from_list(view, cap, mass, _row(I, L[NEAR_I], k, K), _row(F, L[NEAR_D], k, K), c,
                                       idx, units, dsel)
    rest = np.nan
    if nsel:
        log_len = apply_plan_logged(view, viewf, idx, units, nsel, _row(I, L[DEPLETED], 0, N), step, log_j,
                                    log_len, log)
        unitsf = _row(F, L[PUNITSF], 0, K)
        for p in range(nsel):
            unitsf[p] = np.float64(units[p])
        if nsel > 1 and L[DOT_] != 0 and nsel <= MAX_N:
            objective = short_dot(unitsf, dsel, nsel)
        if want_rest:
            rest = remaining(I, F, L, k, x, y, L[PLAIN_] != 0)
    return nsel, objective, log_len, rest


@_jit
def _move_and_hand_out(I, F, L, k, x, y, m, goal, mass, step, log_j, log_len, log, want_rest):
    """The rest of :func:`paper_turn_brute` once the goal is known: the move, then :func:`hand_out`."""
    if goal < 0:  # (fewer than n_select candidates: nothing moved, nothing searched elsewhere)
        return 1, m, goal, x, y, 0, np.nan, log_len, np.nan
    o = L[MOVE]
    nx, ny = move_xy(x, y, F[L[YX] + goal], F[L[YY] + goal], F[o], F[o + 1], L[LITERAL_] != 0)
    nsel, objective, log_len, rest = hand_out(I, F, L, k, nx, ny, mass, step, log_j, log_len, log, want_rest)
    return (0 if nsel else 2), m, goal, nx, ny, nsel, objective, log_len, rest


@_jit
def paper_turn_brute(I, F, L, k, x, y, perms, mass, step, log_j, log_len, log, want_rest):
    """The paper's whole turn from ``(x, y)`` in one call (a call from Python costs about a microsecond, as much
    as the work): the candidates and the goal by every ordering in ``perms`` (eq. 4-5, :func:`plan_brute`, with
    its search again where the listed points ran out), the move (eq. 8,
    :func:`~otbench.engine._motion_kernels.move_xy`) and the greedy hand-out (LP 7, :func:`hand_out`).

    Returns ``(code, m, goal, x, y, n_planned, objective, log_len, rest)``: code 0, the turn is done (the
    position is the new one; the rest as :func:`hand_out`); 1, fewer than ``n_select`` candidates were left, the
    goal is not computed and nothing moved; 2, the agent moved but the listed points cannot take the whole mass,
    nothing was handed out (the caller lists more, from the new position).
    """
    m, goal = plan_brute(I, F, L, k, x, y, perms)
    if m < 0:  # too few of the listed points left: search again here
        search(I, F, L, k, x, y)
        m, goal = plan_brute(I, F, L, k, x, y, perms)
    return _move_and_hand_out(I, F, L, k, x, y, m, goal, mass, step, log_j, log_len, log, want_rest)


@_jit
def paper_turn_dp(I, F, L, k, x, y, perms, mass, step, log_j, log_len, log, want_rest):
    """:func:`paper_turn_brute` with the Held-Karp search for the goal (:func:`plan_dp`; ``perms`` is not read:
    it is there so that both kernels take the same arguments)."""
    m, goal = plan_dp(I, F, L, k, x, y)
    if m < 0:
        search(I, F, L, k, x, y)
        m, goal = plan_dp(I, F, L, k, x, y)
    return _move_and_hand_out(I, F, L, k, x, y, m, goal, mass, step, log_j, log_len, log, want_rest)


@_jit
def remaining(I, F, L, k, x, y, plain):
    """``sum_j n^k(y_j) ||(x, y) - y_j||`` over agent ``k``'s positive points (Theorem 1's second term).

    :func:`~otbench.engine._kernels.mass_distance_sum`, which also compacts the
    agent's ``ACTIVE`` list, every :data:`COMPACT_EVERY` calls. In between, the
    same sum in the same order without the compaction's branches, where that
    kernel would take ``sqrt`` at every point: ``plain`` (the caller's check that
    no coordinate comes near overflow) and the nearest point of positive weight
    found by the agent's last search, here, farther than 1e-140 (or on it, the
    next one farther), so that every ``dx*dx + dy*dy`` is 0 or normal. The points
    of zero weight still listed then add exactly ``0.0``: the same sum bit for bit.
    The distances come first, from the compacted coordinates ``AX``, ``AY``
    (contiguous, so the square roots vectorise), then the sum, in that kernel's
    order.
    """
    N, K = L[N_], L[K_]
    viewf, active, n = _row(F, L[VIEWSF], k, N), _row(I, L[ACTIVE], k, N), I[L[N_ACTIVE] + k]
    c = I[L[CALLS] + k]
    d1 = F[L[Q] + 3 * k + 2]
    if d1 == 0.0:
        d1 = F[L[NEAR_D] + k * K + 1] if I[L[NEAR_N] + k] > 1 else math.inf
    ax, ay = _row(F, L[AX], k, N), _row(F, L[AY], k, N)
    if plain and c < COMPACT_EVERY and d1 > 1e-140:
        I[L[CALLS] + k] = c + 1
        d = _row(F, L[DBUF], 0, N)
        for p in range(n):  # (no dependence between iterations: the square roots run side by side)
            dx = ax[p] - x
            dy = ay[p] - y
            d[p] = math.sqrt(dx * dx + dy * dy)
        total = 0.0
        for p in range(n):
            total += viewf[active[p]] * d[p]
        return total
    I[L[CALLS] + k] = 0
    Y = _points(F, L)
    s, n = mass_distance_sum(Y, x, y, viewf, active, n)
    I[L[N_ACTIVE] + k] = n
    for p in range(n):
        ax[p] = Y[active[p], 0]
        ay[p] = Y[active[p], 1]
    return s
