"""Greedy nearest-first fill: the analytic optimum of LP (7) by Proposition 1."""

from __future__ import annotations

import time

import numpy as np

from otbench.steplp import BaseSolver, StepLPResult, StepProblem


class Solver(BaseSolver):
    """Proposition 1: fill the nearest positive-weight points first, each up to
    ``min(n_j, 1/M)``, until the mass is handed out.

    Ties in distance go to the lower sample index. Only the nearest few points
    are sorted (``argpartition``), widening the window when they cannot take the
    whole mass, so a step costs O(N) rather than O(N log N).
    """

    name = "greedy"
    requirements = ()
    exact = True
    parameters = {"window": 4}
    tolerance = 0.0
    description = "Proposition 1, vectorised (numpy argpartition)"

    def solve(self, problem: StepProblem) -> StepLPResult:
        t0 = time.perf_counter()
        d, w, cap, mass = problem.distances, problem.weights, problem.cap, problem.mass
        positive = w > 0
        n_positive = int(np.count_nonzero(positive))
        masked = np.where(positive, d, np.inf)
        k = max(1, int(self.params["window"]))
        while True:
            if k >= n_positive:
                cand = np.flatnonzero(positive)
            else:
                part = np.argpartition(masked, k - 1)[:k]
                cand = np.flatnonzero(masked <= masked[part].max())
            cand = cand[np.lexsort((cand, masked[cand]))]
            caps = np.minimum(w[cand], cap)
            cum = np.cumsum(caps)
            if cum[-1] >= mass or k >= n_positive:
                break
            k *= 4
        if n_positive == 0 or cum[-1] < mass:
            return StepLPResult(
                indices=np.empty(0, np.int64),
                units=np.empty(0, np.int64),
                objective=float("nan"),
                status="infeasible",
                message=f"total capacity {int(cum[-1]) if n_positive else 0} < mass {mass}",
                solve_time=time.perf_counter() - t0,
            )
        n = int(np.searchsorted(cum, mass)) + 1
        idx = cand[:n]
        units = caps[:n].astype(np.int64, copy=True)
        units[-1] -= int(cum[n - 1]) - mass
        order = np.argsort(idx)
        idx, units = idx[order].astype(np.int64), units[order]
        return StepLPResult(
            indices=idx,
            units=units,
            objective=float(np.dot(units, d[idx])),
            status="optimal",
            message="greedy fill (Proposition 1)",
            nit=n,
            solve_time=time.perf_counter() - t0,
        )
