"""The assignment special case: n == m and uniform masses, where an optimal plan is a permutation."""

from __future__ import annotations

import time

import numpy as np

from otbench.plugin import Param, defaults
from otbench.errors import InputError
from otbench.transport.base import DEFAULT_MEMORY_BYTES, Answer, TransportSolver, within_memory
from otbench.transport.problem import COSTS

#: Masses count as uniform when they differ by at most this, relative to the largest.
UNIFORM_RTOL = 1e-12


def _assignment_duals(C: np.ndarray, col: np.ndarray, max_rounds: int, time_budget: float) -> np.ndarray:
    """Column potentials ``v`` for the assignment ``i -> col[i]``, by Bellman-Ford rounds.

    The dual constraints with equality on the matched pairs are
    ``v_j <= v_col(i) + C_ij - C_i,col(i)`` for every ``i, j``: shortest paths,
    found by relaxing all pairs at once (a round is ``v <- min(v, min_i(C_ij - u_i))``
    with ``u_i = C_i,col(i) - v_col(i)``) until nothing changes. An optimal
    assignment has no negative cycle, so at most ``n`` rounds; the
    certificate c-transforms whatever is reached.
    """
    n = len(col)
    rows = np.arange(n)
    v = np.zeros(n)
    t0 = time.perf_counter()
    for _ in range(max_rounds):
        u = C[rows, col] - v[col]
        new = np.minimum(v, (C - u[:, None]).min(axis=0))
        if np.array_equal(new, v) or time.perf_counter() - t0 > time_budget:
            v = new
            break
        v = new
    return v


class Solver(TransportSolver):
    """``scipy.optimize.linear_sum_assignment`` when ``n == m`` and every mass is ``total / n``.

    An optimal plan of such a problem is a permutation (Birkhoff-von Neumann),
    so the assignment's cost is W; the duals come from shortest paths on the
    assignment's exchange graph, then c-transforms.
    """

    name = "assignment"
    requirements = ("scipy",)
    exact = True
    costs = COSTS  # the cost matrix of the problem's cost: W1 or W2²
    schema = {
        "max_dual_rounds": Param(100_000, "int", "Bellman-Ford rounds for the duals", low=1, high=2**62),
        "time_limit": Param(600.0, "float", "seconds for the duals", low=0, open_low=True),
        "keep_plan": Param(True, "bool", "return the plan (False: only the value, bounds and potentials)"),
    }
    parameters = defaults(schema)
    description = "scipy linear_sum_assignment (n == m, uniform masses); duals by Bellman-Ford rounds"

    def fits(self, problem, memory_bytes=DEFAULT_MEMORY_BYTES):
        a, b = problem.a[problem.a > 0], problem.b[problem.b > 0]  # (points of zero mass are dropped)
        if len(a) != len(b):
            return False, f"assignment needs as many points of positive mass a side, got {len(a)} x {len(b)} (n == m)"
        for name, w in (("a", a), ("b", b)):
            if w.max() - w.min() > UNIFORM_RTOL * w.max():
                return False, f"assignment needs uniform masses; {name} ranges over [{w.min():.6g}, {w.max():.6g}]"
        return within_memory(24 * problem.n * problem.m, memory_bytes, "dense cost matrix needs")

    def _solve(self, problem, p, clock):
        import scipy.sparse as sp
        from scipy.optimize import linear_sum_assignment

        ok, why = self.fits(problem, float("inf"))
        if not ok:
            raise InputError(f"solver 'assignment' cannot solve this problem: {why}")
        C = problem.normalized().cost_matrix()
        rows, col = linear_sum_assignment(C)
        v = _assignment_duals(C, col, int(p["max_dual_rounds"]), float(p["time_limit"]))
        del C
        # (each row's own mass: exactly on the row marginals, so the certificate adds no residual for them)
        plan = sp.coo_array((problem.a[rows], (rows, col)), shape=(problem.n, problem.m))
        return Answer(plan=plan, potentials=(None, v * problem.cost_scale), message="linear_sum_assignment optimal")
