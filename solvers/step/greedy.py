"""Greedy nearest-first fill: the analytic optimum of LP (7) by Proposition 1."""

from __future__ import annotations

import time

import numpy as np

from otbench.plugin import Param, defaults
from otbench.steplp import BaseSolver, StepLPResult, StepProblem, step_kernels

_INT64 = np.dtype(np.int64)
_FLOAT64 = np.dtype(np.float64)


class Solver(BaseSolver):
    """Proposition 1: fill the nearest positive-weight points first, each up to
    ``min(n_j, 1/M)``, until the mass is handed out.

    Ties in distance go to the lower sample index. :meth:`solve_numpy` is the
    reference: only the nearest few points are sorted (``argpartition``),
    widening the window when they cannot take the whole mass, so a step costs
    O(N) rather than O(N log N). :meth:`solve` runs the same algorithm as a
    compiled kernel (:func:`otbench.steplp_kernels.greedy_fill`) when numba is
    installed, with the same answer bit for bit, and falls back to
    :meth:`solve_numpy` otherwise, where ``problem.kernels`` is False (a run
    without compiled kernels), or for inputs the kernel does not take
    (other dtypes, non-finite distances). Given ``problem.nearest`` (the
    engine's list of the nearest positive points, in order) it fills from that
    list and searches all points only when the list cannot take the mass.
    """

    name = "greedy"
    requirements = ()
    exact = True
    schema = {"window": Param(4, "int", "nearest points searched first, before all points", low=1, high=10**6)}
    parameters = defaults(schema)
    tolerance = 0.0
    description = "Proposition 1, vectorised (numpy argpartition; numba kernel when installed)"

    def solve(self, problem: StepProblem) -> StepLPResult:
        kern = step_kernels(problem)  # (None without numba, or where problem.kernels is False)
        d, w = problem.distances, problem.weights
        if kern is None or d.dtype != _FLOAT64 or w.dtype != _INT64 or d.ndim != 1 or w.shape != d.shape:
            return self.solve_numpy(problem)
        t0 = time.perf_counter()
        mass = problem.mass
        near = problem.nearest
        try:
            n = 0
            if near is not None and type(near) is np.ndarray and near.dtype == _INT64 and near.ndim == 1:
                # the nearest points in order, when given, usually take the whole mass
                idx = np.empty(len(near), np.int64)
                units = np.empty(len(near), np.int64)
                n, objective = kern.greedy_from_nearest(d, w, problem.cap, mass, near, idx, units)
            if n:
                status = 0
                if n < len(idx):
                    idx, units = idx[:n], units[:n]
                if n > 1:  # (one point: the kernel's product is what np.dot gives)
                    objective = float(np.dot(units, d[idx]))
            else:
                idx, units, status, total = kern.greedy_fill(
                    d, w, problem.cap, mass, max(1, int(self.params["window"]))
                )
                if status == 0:
                    objective = float(np.dot(units, d[idx]))
        except (OverflowError, TypeError):  # cap or mass beyond int64
            return self.solve_numpy(problem)
        if status == 2:  # a non-finite distance at a positive point: leave it to the reference
            return self.solve_numpy(problem)
        if status == 1:
            return StepLPResult(
                indices=idx,
                units=units,
                objective=float("nan"),
                status="infeasible",
                message=f"total capacity {int(total)} < mass {mass}",
                solve_time=time.perf_counter() - t0,
            )
        return StepLPResult(
            indices=idx,
            units=units,
            objective=float(objective),
            status="optimal",
            message="greedy fill (Proposition 1)",
            nit=len(idx),
            solve_time=time.perf_counter() - t0,
        )

    def solve_numpy(self, problem: StepProblem) -> StepLPResult:
        """The reference implementation in numpy (what :meth:`solve` computes)."""
        t0 = time.perf_counter()
        d, w, cap, mass = problem.distances, problem.weights, problem.cap, problem.mass
        positive = w > 0
        n_positive = int(np.count_nonzero(positive))
        masked = np.where(positive, d, np.inf)
        k = max(1, int(self.params["window"]))
        while n_positive:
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
        if n_positive == 0 or cum[-1] < mass:  # (no positive point: nothing to sort)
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
