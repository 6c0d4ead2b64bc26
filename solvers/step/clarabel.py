"""Clarabel's interior-point method through its own Python API (no cvxpy)."""

from __future__ import annotations

import time

import numpy as np

from otbench.certify import finish, scale_problem
from otbench.plugin import Param, defaults
from otbench.steplp import BaseSolver, StepLPResult, StepProblem


class Solver(BaseSolver):
    """LP (7) as ``min q'x  s.t.  Ax + s = b, s in K`` with ``P = 0``.

    Rows: ``sum x = 1`` (zero cone), then ``-x <= 0`` and ``x <= c/m``
    (non-negative cone), over the eligible points only.
    """

    name = "clarabel"
    requirements = ("clarabel", "scipy")
    exact = True
    schema = {
        "tol_gap_abs": Param(1e-10, "float", "Clarabel's absolute gap tolerance", low=0, high=1, open_low=True, open_high=True),
        "tol_gap_rel": Param(1e-10, "float", "Clarabel's relative gap tolerance", low=0, high=1, open_low=True, open_high=True),
        "tol_feas": Param(1e-10, "float", "Clarabel's feasibility tolerance", low=0, high=1, open_low=True, open_high=True),
        "time_limit": Param(60.0, "float", "seconds per step", low=0, open_low=True),
    }
    parameters = defaults(schema)
    tolerance = 1e-7
    description = "clarabel.DefaultSolver (interior point), scaled LP"

    def solve(self, problem: StepProblem) -> StepLPResult:
        import clarabel
        import scipy.sparse as sp

        t_build = time.perf_counter()
        lp = scale_problem(problem)
        n = lp.n
        P = sp.csc_matrix((n, n))
        eye = sp.identity(n, format="csc")
        A = sp.vstack([sp.csc_matrix(np.ones((1, n))), -eye, eye], format="csc")
        b = np.concatenate([[1.0], np.zeros(n), lp.upper])
        cones = [clarabel.ZeroConeT(1), clarabel.NonnegativeConeT(2 * n)]
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.tol_gap_abs = float(self.params["tol_gap_abs"])
        settings.tol_gap_rel = float(self.params["tol_gap_rel"])
        settings.tol_feas = float(self.params["tol_feas"])
        settings.time_limit = float(self.params["time_limit"])
        solver = clarabel.DefaultSolver(P, lp.cost, A, b, cones, settings)
        t0 = time.perf_counter()
        sol = solver.solve()
        elapsed = time.perf_counter() - t0
        st = str(sol.status)
        status = "optimal" if st in ("Solved", "AlmostSolved") else (
            "infeasible" if "Infeasible" in st else "timeout" if "Time" in st else "failed")
        return finish(
            problem, lp, np.asarray(sol.x) if status == "optimal" else None,
            status=status, message=st, tolerance=self.tolerance, nit=int(sol.iterations),
            solve_time=elapsed, compile_time=t0 - t_build,
        )
