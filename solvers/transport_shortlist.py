"""Exact W on a sparse shortlist of arcs, grown until an all-pairs dual check certifies it."""

from __future__ import annotations

import time

import numpy as np

from otbench.transport.certificate import certify, northwest_corner, reduced_cost_violations
from otbench.transport.coarse import grid_cells, multiscale_arcs  # noqa: F401  (grid_cells: used by the tests)
from otbench.transport.problem import TransportProblem
from otbench.transport.base import DEFAULT_MEMORY_BYTES, Clock, TransportSolver, check_problem, finish


def _sorted_unique(keys: np.ndarray) -> np.ndarray:
    """``np.unique`` of integer keys by one sort (numpy 2.4's hash-based ``unique`` measured 70x slower here)."""
    s = np.sort(keys)
    return s[np.concatenate([[True], s[1:] != s[:-1]])] if len(s) else s


def _knn_arcs(src: np.ndarray, dst: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """For every point of ``src``, its ``k`` nearest points of ``dst``: ``(src index, dst index)``."""
    from scipy.spatial import cKDTree

    k = min(k, len(dst))
    _, idx = cKDTree(dst).query(src, k=k)
    idx = np.asarray(idx, dtype=np.int64).reshape(len(src), k)
    return np.repeat(np.arange(len(src), dtype=np.int64), k), idx.ravel()


def _heavy(mass: np.ndarray, nn_mass: np.ndarray, limit: int) -> np.ndarray:
    """Points whose mass exceeds what their k nearest partners hold, heaviest first, at most ``limit``."""
    idx = np.flatnonzero(mass > nn_mass)
    return idx[np.argsort(-mass[idx], kind="stable")][:limit]


def initial_arcs(p: TransportProblem, k: int, max_full: int, plan_init=None, cells: int = 0) -> np.ndarray:
    """Arc keys ``i * m + j`` of the first shortlist.

    kNN from both sides, the full rows (columns) of the heavy points, a
    north-west-corner plan along ``x`` (so that the shortlist always holds a
    feasible plan) and the support of ``plan_init`` if given. With
    ``cells > 0`` the kNN arcs are replaced by :func:`multiscale_arcs` (at most
    ``max_full`` of them); the heavy points are still found from their kNN.
    """
    n, m = p.n, p.m
    ri, rj = _knn_arcs(p.x, p.y, k)
    cj, ci = _knn_arcs(p.y, p.x, k)
    keys = [multiscale_arcs(p, cells, max_full)] if cells > 0 else [ri * m + rj, ci * m + cj]
    nn_row = np.bincount(ri, p.b[rj], minlength=n)
    nn_col = np.bincount(cj, p.a[ci], minlength=m)
    for i in _heavy(p.a, nn_row, max(0, max_full // max(m, 1))):
        keys.append(i * m + np.arange(m, dtype=np.int64))
    for j in _heavy(p.b, nn_col, max(0, max_full // max(n, 1))):
        keys.append(np.arange(n, dtype=np.int64) * m + j)
    oi = np.argsort(p.x[:, 0], kind="stable")
    oj = np.argsort(p.y[:, 0], kind="stable")
    wi, wj, _ = northwest_corner(p.a[oi], p.b[oj])
    keys.append(oi[wi] * m + oj[wj])
    if plan_init is not None:
        keys.append(np.asarray(plan_init[0], np.int64) * m + np.asarray(plan_init[1], np.int64))
    return _sorted_unique(np.concatenate(keys))


def _absent(keys: np.ndarray, candidates: np.ndarray) -> np.ndarray:
    """The sorted distinct ``candidates`` not in ``keys`` (sorted and distinct): a binary search, no re-sort
    of ``keys`` (``np.setdiff1d`` sorts both sides every round)."""
    if len(keys) == 0:
        return _sorted_unique(candidates)
    at = np.minimum(np.searchsorted(keys, candidates), len(keys) - 1)
    return _sorted_unique(candidates[keys[at] != candidates])


def _sparse_emd(p: TransportProblem, keys: np.ndarray, max_iter: int):
    import ot
    import scipy.sparse as sp

    i, j = np.divmod(keys, p.m)
    cost = np.hypot(p.x[i, 0] - p.y[j, 0], p.x[i, 1] - p.y[j, 1])
    cost = np.maximum(cost, np.finfo(float).tiny)  # an explicit zero would drop the arc
    C = sp.coo_array((cost, (i, j)), shape=(p.n, p.m))
    G, log = ot.emd(p.a, p.b, C, numItermax=max_iter, log=True, check_marginals=False, center_dual=False)
    return G, np.asarray(log["u"], float), np.asarray(log["v"], float), log


#: Largest automatic coarse grid (``cells = None``): its dense coarse solve stays around a second.
AUTO_CELLS = 2000


def _init_cells(par) -> int:
    """The coarse grid size of ``init = "multiscale"`` (0 for ``"knn"``); ``ValueError`` naming a bad value."""
    if par["init"] not in ("knn", "multiscale"):
        raise ValueError(f"init must be 'knn' or 'multiscale', got {par['init']!r}")
    cells = par["cells"]
    if cells is not None and (isinstance(cells, bool) or not isinstance(cells, (int, np.integer))
                              or not 1 <= cells <= 10_000):
        raise ValueError(f"cells must be None (automatic) or an integer in [1, 10000], got {cells!r}")
    if par["init"] != "multiscale":
        return 0
    return int(cells) if cells is not None else -1


def _auto_cells(cells: int, p: TransportProblem) -> int:
    """``cells``, or for -1 (automatic) a third of the smaller side, at most :data:`AUTO_CELLS`."""
    return cells if cells >= 0 else max(1, min(AUTO_CELLS, min(p.n, p.m) // 3))


class Solver(TransportSolver):
    """Exact W by ``ot.emd`` on a sparse shortlist of arcs (no dense matrix).

    1. Shortlist: each point's ``k`` nearest partners from both sides, the full
       rows of heavy points (mass above what their ``k`` nearest partners hold),
       a north-west-corner plan (feasibility) and a previous plan's support.
    2. ``ot.emd`` with a ``scipy.sparse`` cost on the shortlist (points of
       zero mass left out).
    3. Every reduced cost ``C_ij - u_i - v_j`` over all pairs is checked in row
       chunks; violated arcs (the ``add_per_row`` worst per row) join the
       shortlist and 2-3 repeat until no new arc is below ``-tol`` (in units
       of the cost scale), or ``max_rounds`` / ``time_budget`` (seconds) runs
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
    """

    name = "emd-shortlist"
    requirements = ("ot", "scipy")
    exact = True
    parameters = {"k": 20, "add_per_row": 20, "max_rounds": 100, "tol": 1e-12, "max_full_arcs": 20_000_000,
                  "max_iter": 1_000_000_000, "plan_init": None, "keep_plan": True, "time_budget": None,
                  "init": "knn", "cells": None}
    description = "POT ot.emd on a sparse kNN shortlist of arcs + all-pairs dual check (no dense matrix)"

    def fits(self, problem, memory_bytes=DEFAULT_MEMORY_BYTES):
        need = 8 * 2 * 4 * (self.params["k"] + 2) * (problem.n + problem.m) + 8 * 2**20 * 8
        if need > memory_bytes:
            return False, f"shortlist needs about {need / 2**30:.2f} GiB > budget {memory_bytes / 2**30:.2f} GiB"
        return True, ""

    def solve(self, problem, **params):
        check_problem(problem)
        par = self._merge(params)
        cells = _init_cells(par)  # (a bad init/cells: ValueError before any work)
        clock = Clock()
        I, J = np.flatnonzero(problem.a > 0), np.flatnonzero(problem.b > 0)
        # POT's simplex has absolute tolerances: solve at cost scale 1 and total 1
        sub = TransportProblem(problem.x[I], problem.a[I], problem.y[J], problem.b[J]).normalized()
        plan_init = self._plan_init(par["plan_init"], I, J, problem)
        keys = initial_arcs(sub, int(par["k"]), int(par["max_full_arcs"]), plan_init, _auto_cells(cells, sub))
        tol = float(par["tol"]) * sub.cost_scale
        rounds, added, log, times = 0, [], {}, []
        while True:
            rounds += 1
            t0 = time.perf_counter()
            G, u, v, log = _sparse_emd(sub, keys, int(par["max_iter"]))
            t1 = time.perf_counter()
            if log.get("warning") is not None:
                break
            vr, vc, _worst = reduced_cost_violations(sub, u, v, tol, per_row=int(par["add_per_row"]))
            times.append((round(t1 - t0, 4), round(time.perf_counter() - t1, 4)))
            new = _absent(keys, vr * sub.m + vc)
            added.append(len(new))
            # none new: the violations (if any) are on shortlisted arcs, at the simplex's own tolerance;
            # the certificate below decides whether the value is optimal
            over = par["time_budget"] is not None and clock.seconds() > float(par["time_budget"])
            if len(new) == 0 or rounds >= int(par["max_rounds"]) or over:
                break
            keys = np.insert(keys, np.searchsorted(keys, new), new)
        return self._finish(problem, I, J, G, v, log, clock, par, rounds, added, len(keys), times)

    @staticmethod
    def _plan_init(plan, I, J, problem):
        if plan is None:
            return None
        from otbench.transport.certificate import as_coo_parts

        r, c, _ = as_coo_parts(plan)
        ri, cj = np.full(problem.n, -1), np.full(problem.m, -1)
        ri[I], cj[J] = np.arange(len(I)), np.arange(len(J))
        keep = (r < problem.n) & (c < problem.m)
        r, c = ri[r[keep]], cj[c[keep]]
        ok = (r >= 0) & (c >= 0)
        return r[ok], c[ok]

    def _finish(self, problem, I, J, G, v, log, clock, par, rounds, added, arcs, times):
        import scipy.sparse as sp

        coo = G.tocoo()
        plan = sp.coo_array((np.asarray(coo.data) * problem.total, (I[np.asarray(coo.row)], J[np.asarray(coo.col)])),
                            shape=(problem.n, problem.m))
        v_full = np.full(problem.m, -np.inf)
        v_full[J] = v * TransportProblem(problem.x[I], problem.a[I], problem.y[J], problem.b[J]).cost_scale
        cert = certify(problem, plan, (None, v_full))
        warning = log.get("warning")
        status, msg = None, f"certified by an all-pairs dual check after {rounds} round(s)"
        if warning is not None:
            status, msg = ("timeout" if "iteration" in str(warning).lower() else "failed"), str(warning)
        elif added and added[-1] > 0:
            why = (f"time_budget = {par['time_budget']} s" if par["time_budget"] is not None
                   and clock.seconds() > float(par["time_budget"]) else f"max_rounds = {rounds}")
            status = "timeout" if why.startswith("time") else "approximate"
            msg = f"stopped by {why} after {rounds} round(s) with {added[-1]} new violated arcs left"
        info = {"rounds": rounds, "arcs": int(arcs), "added": added, "round_seconds": times, "init": par["init"]}
        return finish(problem, self.name, clock, cert, iterations=rounds, status=status, message=msg,
                      keep_plan=bool(par["keep_plan"]), info=info)
