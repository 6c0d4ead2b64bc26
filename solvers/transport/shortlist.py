"""Exact W on a sparse shortlist of arcs, grown until an all-pairs dual check certifies it."""

from __future__ import annotations

import time

import numpy as np

from otbench.transport.arcs import absent, base_arcs, initial_arcs, sorted_unique, sparse_emd  # noqa: F401  (initial_arcs: the tests)
from otbench.transport.certificate import certify, reduced_cost_violations
from otbench.transport.coarse import grid_cells
from otbench.transport.problem import COSTS, TransportProblem
from otbench.plugin import Param, defaults
from otbench.transport.base import DEFAULT_MEMORY_BYTES, TransportSolver, within_memory
from otbench.transport.result import OPTIMAL_RTOL


#: Largest automatic coarse grid (``cells = None``): its dense coarse solve stays around a second.
AUTO_CELLS = 2000


INITS = ("knn", "multiscale", "multilevel")


#: Above this many pairs the potentials' rebuild balances the plan's components over the shortlist's arcs
#: (``plan_potentials(..., arcs=...)``) instead of all-pairs passes that select every row's and column's
#: nearest pairs: at 10^5 x 10^5 points those passes took about 280 of the solve's 770 s (py-spy,
#: benchmarks/bench_transport_1e5.py). Below it the rebuild is what it was (the bound trace's re-solves
#: and the comparison's curves keep their bits).
BALANCE_ARCS_PAIRS = 100_000_000


def _init_cells(par) -> int:
    """The coarse grid size of ``init``: 0 for ``"knn"`` (no grid), else ``cells`` (-1: automatic).

    ``init``, ``cells`` and ``warm_start`` are checked by the solver's schema before any work."""
    if par["init"] == "knn":
        return 0
    return int(par["cells"]) if par["cells"] is not None else -1


def _auto_cells(cells: int, p: TransportProblem) -> int:
    """``cells``, or for -1 (automatic) a third of the smaller side, at most :data:`AUTO_CELLS`."""
    return cells if cells >= 0 else max(1, min(AUTO_CELLS, min(p.n, p.m) // 3))


#: Entries of the dense exact solve at the coarsest level of ``init = "multilevel"`` (``cells = None``).
DENSE_ENTRIES = 4_000_000
#: Certified relative gap at which an intermediate level of ``init = "multilevel"`` stops (it only guides).
LEVEL_GAP = 1e-7
#: The rounds certify (and stop if the gap is closed) once the most violated reduced cost is within this
#: factor of the gap sought (half of OPTIMAL_RTOL on the fine problem, :data:`LEVEL_GAP` on a level).
CERTIFY_RATIO = 1e5


def level_targets(big: int, coarsest: int, factor: int = 4) -> list[int]:
    """Grid sizes of the larger side at the levels of ``init = "multilevel"``, coarse to fine (the fine level
    itself not included): ``big // factor``, ``big // factor**2``, ... down to the first at most ``coarsest``."""
    out, t = [], big
    while t > coarsest and t // factor >= 1:
        t //= factor
        out.append(t)
    return out[::-1]


def _coarsen_big(p: TransportProblem, target: int, big_y: bool) -> TransportProblem:
    """``p`` with ``y`` (``big_y``, else ``x``) binned onto about ``target`` grid cells (masses summed)."""
    if big_y:
        cy, cb, _ = grid_cells(p.y, p.b, min(target, p.m))
        return TransportProblem(p.x, p.a, cy, cb * (p.a.sum() / cb.sum()), cost=p.cost)
    cx, ca, _ = grid_cells(p.x, p.a, min(target, p.n))
    return TransportProblem(cx, ca * (p.b.sum() / ca.sum()), p.y, p.b, cost=p.cost)


def _transfer(q: TransportProblem, small_pot: np.ndarray, big_y: bool) -> tuple[np.ndarray, np.ndarray]:
    """Feasible ``(u, v)`` of ``q`` from the previous level's potential on the side that is never coarsened
    (``x`` when ``big_y``)."""
    from otbench.transport.certificate import feasible_potentials

    return feasible_potentials(q, u=small_pot) if big_y else feasible_potentials(q, v=small_pot)


def _reduced_cost_arcs(q: TransportProblem, u, v, k: int) -> np.ndarray:
    """Keys of the ``k`` arcs of smallest reduced cost ``C_ij - u_i - v_j`` of every row and every column."""
    r, c, _ = reduced_cost_violations(q, u, v, -1e300, per_row=k)  # (a tolerance of -1e300: every pair qualifies)
    return r * q.m + c


def _multilevel_start(sub: TransportProblem, par, clock, cells: int):
    """First shortlist and warm-start potentials of ``init = "multilevel"``, and each level's figures.

    The larger side is binned onto grids of :func:`level_targets` sizes (the
    smaller side never is), from about ``cells`` cells (-1: automatic,
    :data:`DENSE_ENTRIES` over the smaller side) up by factors of 4; the coarsest level is solved by dense ``ot.emd``,
    every finer one on a shortlist of the ``k`` smallest reduced costs of each
    row and column under the potentials carried from the level below (made
    feasible by c-transforms), by the same rounds as the fine problem until its
    certified gap is below :data:`LEVEL_GAP`. The fine problem starts the same
    way. Returns ``(keys, (u, v), levels)``; ``None`` for the potentials when
    the problem is small enough for one dense level.
    """
    import ot

    small = min(sub.n, sub.m)
    coarsest = cells if cells > 0 else max(1, DENSE_ENTRIES // small)
    targets = level_targets(max(sub.n, sub.m), coarsest)
    if not targets:
        return None, None, []
    big_y = sub.m >= sub.n
    q = _coarsen_big(sub, targets[0], big_y)
    C = q.cost_matrix()
    _, lg = ot.emd(q.a, q.b, C, numItermax=int(par["max_iter"]), log=True, check_marginals=False)
    pot = np.asarray(lg["u"] if big_y else lg["v"], float)
    levels = [{"n": q.n, "m": q.m, "rounds": 0, "arcs": q.n * q.m, "seconds": round(clock.seconds(), 3)}]
    k = int(par["k"])
    for t in targets[1:]:
        q = _coarsen_big(sub, t, big_y)
        tol = float(par["tol"]) * q.cost_scale
        u, v = _transfer(q, pot, big_y)
        keys = sorted_unique(np.concatenate([_reduced_cost_arcs(q, u, v, k)] + base_arcs(q)))
        out = _rounds(q, keys, (u, v), par, clock, tol, gap_stop=LEVEL_GAP)
        u, v = _transfer(q, out["u"] if big_y else out["v"], big_y)
        pot = u if big_y else v
        levels.append({"n": q.n, "m": q.m, "rounds": out["rounds"], "arcs": len(out["keys"]),
                       "seconds": round(clock.seconds(), 3)})
    u, v = _transfer(sub, pot, big_y)
    return sorted_unique(np.concatenate([_reduced_cost_arcs(sub, u, v, k)])), (u, v), levels


def _level_gap(q: TransportProblem, G, v) -> float:
    """Certified relative gap of plan ``G`` and potentials ``v`` on ``q`` (an intermediate level)."""
    cert = certify(q, G, (None, v))
    return (cert.upper - cert.lower) / max(abs(cert.upper), np.finfo(float).tiny)


def _rounds(q: TransportProblem, keys: np.ndarray, warm, par, clock, tol: float, gap_stop: float | None = None):
    """Steps 2-3 of :class:`Solver` on ``q``: sparse solves, all-pairs checks, violated arcs added.

    ``warm``: potentials to start the first solve from (``None``: cold);
    later solves start from the previous one's when ``par["warm_start"]``.
    Stops when no new arc is violated, after ``max_rounds`` or
    ``time_limit``, or (``gap_stop``) when the certified relative gap is
    below it. Returns a dict: ``G, u, v, log, rounds, added, times, keys, closed`` (stopped by ``gap_stop``).
    """
    rounds, added, times, closed = 0, [], [], False
    while True:
        rounds += 1
        t0 = time.perf_counter()
        G, u, v, log = sparse_emd(q, keys, int(par["max_iter"]), warm)
        t1 = time.perf_counter()
        if log.get("warning") is not None:
            break
        vr, vc, worst = reduced_cost_violations(q, u, v, tol, per_row=int(par["add_per_row"]))
        times.append((round(t1 - t0, 4), round(time.perf_counter() - t1, 4)))
        new = absent(keys, vr * q.m + vc)
        added.append(len(new))
        # none new: the violations (if any) are on shortlisted arcs, at the simplex's own tolerance;
        # the certificate decides whether the value is optimal
        if len(new) == 0 or rounds >= int(par["max_rounds"]) or _over(par, clock):
            break
        # the certified gap is at most -worst (u made feasible by a c-transform drops by at most -worst, total 1),
        # and in practice ~1e-3 of it: certify only when it may close
        stop = gap_stop if gap_stop is not None else OPTIMAL_RTOL / 2
        if -worst <= CERTIFY_RATIO * stop and _level_gap(q, G, v) <= stop:
            closed = True
            break
        keys = np.insert(keys, np.searchsorted(keys, new), new)
        warm = (u, v) if par["warm_start"] else None
    return {"G": G, "u": u, "v": v, "log": log, "rounds": rounds, "added": added, "times": times, "keys": keys,
            "closed": closed}


class Solver(TransportSolver):
    """Exact W (W1 or W2², the problem's cost) by ``ot.emd`` on a sparse shortlist of arcs (no dense matrix).

    1. Shortlist: each point's ``k`` nearest partners from both sides, the full
       rows of heavy points (mass above what their ``k`` nearest partners hold),
       a north-west-corner plan (feasibility) and a previous plan's support.
    2. ``ot.emd`` with a ``scipy.sparse`` cost on the shortlist (points of
       zero mass left out).
    3. Every reduced cost ``C_ij - u_i - v_j`` over all pairs is checked in row
       chunks; violated arcs (the ``add_per_row`` worst per row) join the
       shortlist and 2-3 repeat until no new arc is below ``-tol`` (in units
       of the cost scale), or the certificate of step 4 closes the gap (tried
       once the worst violation is within :data:`CERTIFY_RATIO` of the
       tolerance: with p = 1 costs many violations are ties that change
       nothing), or ``max_rounds`` / ``time_limit`` (seconds) runs
       out: then the interval is still certified, the status "timeout" or
       "approximate" unless the certificate closes the gap.
    4. The certificate: potentials made feasible by c-transforms over all
       pairs, the plan's cost; "optimal" when they agree to 1e-9 relative.

    ``init = "multiscale"`` (default ``"knn"``) replaces the kNN arcs of step 1
    by a coarse exact solve (:func:`multiscale_arcs`: both measures on grids of
    about ``cells`` occupied cells (``None``: a third of the smaller side, at
    most :data:`AUTO_CELLS`), dense ``ot.emd``, every fine pair whose
    cells the coarse plan connects). For far transport (the mass must travel
    past many nearer partners, e.g. the uniform trajectory reading of a
    ``large`` run) the kNN arcs miss the optimal ones and each round adds
    millions of arcs; measured in benchmarks/bench_transport_scale.py
    (results/transport/). The answer is exact either way: only the first
    shortlist differs.

    ``init = "multilevel"`` (:func:`_multilevel_start`) builds the first
    shortlist from potentials instead of geometry: the larger side is binned
    onto grids 4x finer at each level (the smaller side never is), the coarsest
    level (about ``cells`` cells; ``None``: :data:`DENSE_ENTRIES` entries in
    all) solved densely, every finer level (and the fine problem) on the ``k``
    arcs of smallest reduced cost of each row and each column under the
    potentials of the level below, made feasible on it by c-transforms. For
    far transport these potentials are close to optimal, and the kNN or
    coarse-support arcs are not. ``warm_start`` (default True) starts every
    sparse solve but the cold first one of ``"knn"``/``"multiscale"`` from the
    previous potentials (POT's ``alpha_init``/``beta_init``: a spanning tree of
    the arcs of smallest reduced cost), which cuts the later rounds' solves.
    """

    name = "emd-shortlist"
    requirements = ("ot", "scipy")
    exact = True
    potentials_both = True  # POT's sparse simplex starts from a pair (u, v)
    costs = COSTS  # the problem's cost on the arcs, in the all-pairs check and in the coarse solves
    schema = {
        "k": Param(20, "int", "nearest partners per point in the first shortlist (and per level)", low=1, high=10**6),
        "add_per_row": Param(20, "int", "violated arcs added per row and column per round", low=1, high=10**6),
        "max_rounds": Param(100, "int", "sparse solves at most", low=1, high=10**6),
        "tol": Param(1e-12, "float", "reduced-cost tolerance of the all-pairs check, relative to the cost scale",
                     low=0, high=1, open_high=True),
        "max_full_arcs": Param(20_000_000, "int", "arcs of heavy points' full rows (and coarse arcs) at most",
                               low=1, high=2**62),
        "max_iter": Param(1_000_000_000, "int", "network simplex iterations per solve", low=1, high=2**62),
        "plan_init": Param(None, "value", "a plan whose support joins the first shortlist"),
        "potentials_init": Param(None, "value", "(u, v) to start the first sparse solve from, in the problem's "
                                 "units (e.g. the previous answer's potentials)"),
        "keep_plan": Param(True, "bool", "return the plan (False: only the value, bounds and potentials)"),
        "time_limit": Param(None, "float", "seconds after which no new round starts and the potentials are not "
                            "re-solved on the plan's support (the certificate still runs)", low=0, open_low=True,
                            none=True),
        "init": Param("knn", "choice", "first shortlist: kNN arcs, a coarse plan, or multilevel potentials",
                      choices=INITS),
        "cells": Param(None, "int", "coarse grid size of multiscale/multilevel (None: automatic)", low=1,
                       high=10_000, none=True),
        "warm_start": Param(True, "bool", "start each sparse solve from the previous potentials"),
        "shared": Param(False, "bool", "W1: solve without the mass a and b hold at the same points "
                        "(otbench.transport.shared; the answer certified on the whole problem)"),
    }
    parameters = defaults(schema)
    description = "POT ot.emd on a sparse kNN shortlist of arcs + all-pairs dual check (no dense matrix)"

    def fits(self, problem, memory_bytes=DEFAULT_MEMORY_BYTES):
        need = 8 * 2 * 4 * (self.params["k"] + 2) * (problem.n + problem.m) + 8 * 2**20 * 8
        return within_memory(need, memory_bytes, "shortlist needs about")

    def _solve(self, problem, par, clock):
        from otbench.transport.base import Answer
        from otbench.transport.certificate import as_coo_parts
        from otbench.transport.tree import plan_potentials

        cells = _init_cells(par)
        # POT's simplex has absolute tolerances: solve at cost scale 1 and total 1
        sub = problem.normalized()
        plan_init = None if par["plan_init"] is None else as_coo_parts(par["plan_init"])[:2]
        k, max_full = int(par["k"]), int(par["max_full_arcs"])
        keys, warm, levels = None, None, []
        if par["init"] == "multilevel":
            keys, warm, levels = _multilevel_start(sub, par, clock, cells)
            if keys is not None:
                keys = sorted_unique(np.concatenate([keys] + base_arcs(sub, plan_init)))
        if keys is None:
            keys = initial_arcs(sub, k, max_full, plan_init, _auto_cells(cells, sub) if par["init"] == "multiscale" else 0)
        if warm is None and par["potentials_init"] is not None:
            u0, v0 = par["potentials_init"]
            warm = (np.asarray(u0, float) / problem.cost_scale, np.asarray(v0, float) / problem.cost_scale)
        out = _rounds(sub, keys, warm, par, clock, float(par["tol"]) * sub.cost_scale)
        info = {"rounds": out["rounds"], "arcs": int(len(out["keys"])), "added": out["added"],
                "round_seconds": out["times"], "init": par["init"]}
        if par["init"] == "multilevel":
            info["levels"] = levels
        status, open_status, msg = _outcome(out, par, clock)
        G = out["G"] * problem.total
        # POT's potentials carry the rounding of every pivot: solved again on the plan's support, in the
        # problem's units (exact for integer costs), they certify what the basis is worth
        u0, v0 = out["u"] * problem.cost_scale, out["v"] * problem.cost_scale
        if _over(par, clock):  # past time_limit: no rebuild (all-pairs passes); the certificate bounds their rounding
            pots = (u0, v0)
        else:
            rows, cols, mass = as_coo_parts(G)
            near = np.divmod(out["keys"], problem.m) if problem.n * problem.m > BALANCE_ARCS_PAIRS else None
            pots = plan_potentials(problem, rows, cols, u0, v0, mass, arcs=near)
        return Answer(plan=G, potentials=(None, pots[1]), status=status,
                      open_status=open_status, message=msg, iterations=out["rounds"], info=info)


def _over(par, clock) -> bool:
    """Whether the solve is past its ``time_limit`` (never without one)."""
    return par["time_limit"] is not None and clock.seconds() > float(par["time_limit"])


def _outcome(out, par, clock) -> tuple[str | None, str, str]:
    """``(status, open_status, message)`` of the rounds: POT's warning, or why the rounds stopped."""
    warning, rounds, added = out["log"].get("warning"), out["rounds"], out["added"]
    if warning is not None:
        return ("timeout" if "iteration" in str(warning).lower() else "failed"), "approximate", str(warning)
    if out.get("closed"):
        return None, "approximate", (f"certified gap closed after {rounds} round(s), {added[-1]} violated arcs left "
                                     "unadded")
    if added and added[-1] > 0:
        timed = _over(par, clock)
        why = f"time_limit = {par['time_limit']} s" if timed else f"max_rounds = {rounds}"
        return None, ("timeout" if timed else "approximate"), (
            f"rounds stopped by {why} with {added[-1]} new violated arcs left (certified interval either way)")
    return None, "approximate", f"all-pairs dual check after {rounds} round(s)"
