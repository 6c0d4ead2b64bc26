"""The speed paths: every agent's view of the remaining weights, one object per path.

A path owns the views ``n^k_t(y_j)`` (in :class:`~otbench.engine.state.RunState`)
and whatever index it keeps beside them, and answers the few questions the loop
and the strategies ask of them (declared by :class:`~otbench.engine.speedpath.SpeedPath`):

* :meth:`exchange` — contact and merge (eq. 9) at the start of a turn;
* :meth:`candidates` — the nearest points of positive weight (the candidate selection);
* :meth:`hand_out` — the per-step LP (7) from the new position, solved and applied;
* :meth:`remaining_cost` — ``sum_j n^k_t(y_j) ||x^k_t - y_j||``, Theorem 1's second term.

``reference`` is the plain reading of the paper in numpy (the stage functions of
:mod:`otbench.engine`), the one a reviewer checks against the text; ``compiled``
runs the same steps in numba kernels and keeps every distance (solvers and
observers read them); ``indexed`` keeps a grid per view and never computes all
``N`` distances (:mod:`otbench.engine.indexed`). Each gives the same run bit for bit (``W_UB`` on the indexed path
to rounding). :func:`choose_path` picks one once, at the start, and says why;
for ``path="auto"``, :func:`auto_path` then weighs that path's kernels, by whether
they are loaded, cached or absent, against running the numpy reference (a cost
model, below): a pure function of the scenario, the choices and the cache state.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..steplp import StepProblem, check_plan
from .contact import contact_group, merge_views
from .indexed import IndexedViews
from .neighbours import count_in_circle, select_candidates
from .speedpath import HandOut, SpeedPath, _LoggedMerges, _readonly, _Views  # noqa: F401  (re-exported)
from .state import RunState

__all__ = ["PATHS", "choose_path", "auto_path", "AutoChoice", "reference_seconds", "REFERENCE_COST", "REFERENCE_MAX_H",
           "COMPILE_SECONDS", "LOAD_SECONDS", "HandOut", "SpeedPath", "ReferenceViews", "CompiledViews",
           "IndexedViews"]

_INT64 = np.dtype(np.int64)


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
            self.grow_log(len(idx))
            self.log_len = self.kern.apply_plan_logged(self.view_rows[k], self.dot_rows[k], idx, units, len(idx),
                                                       self.run.depleted_at, step, self.log_j, self.log_len,
                                                       self.logging)
            return
        self.sync_id[k] = -1  # (a plan in other dtypes: merge this agent's next group in full)
        ReferenceViews._apply(self, k, step, idx, units)
        self.viewsf[k, idx] = self.view_rows[k][idx]

    def remaining_cost(self, q: int) -> float:
        return float(np.dot(self.dot_rows[q], self.dist_rows[q]))


#: The speed paths by name, fastest first (what ``path="auto"`` tries in turn).
PATHS = {"indexed": IndexedViews, "compiled": CompiledViews, "reference": ReferenceViews}


def choose_path(name: str, *, kernels: bool, greedy: bool, observers: bool) -> type[SpeedPath]:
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
#: Seconds that loading cached kernels costs before the first step: importing numba, setting up its CPU target
#: (which imports scipy.linalg) and loading the kernels: the medians of the stages "import numba" (0.22 s) and
#: "kernel load" (0.43 s) of benchmarks/bench_startup.py on one core (results/bench_startup.txt).
LOAD_SECONDS = 0.65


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
