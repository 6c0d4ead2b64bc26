"""HiGHS through ``scipy.optimize.linprog(method="highs")``."""

from __future__ import annotations

import time

import numpy as np

from otbench.certify import finish, scale_problem
from otbench.plugin import Param, defaults
from otbench.steplp import BaseSolver, StepLPResult, StepProblem


class Solver(BaseSolver):
    """LP (7) solved by scipy's HiGHS wrapper, a new model every call."""

    name = "highs"
    requirements = ("scipy",)
    exact = True
    schema = {
        "method": Param("highs", "choice", "linprog's method", choices=("highs", "highs-ds", "highs-ipm")),
        "time_limit": Param(60.0, "float", "seconds per step", low=0, open_low=True),
    }
    parameters = defaults(schema)
    tolerance = 1e-9
    description = "scipy.optimize.linprog(method='highs'), rebuilt each step"

    def solve(self, problem: StepProblem) -> StepLPResult:
        from scipy.optimize import linprog

        lp = scale_problem(problem)
        t0 = time.perf_counter()
        res = linprog(
            lp.cost,
            A_eq=np.ones((1, lp.n)),
            b_eq=[1.0],
            bounds=np.column_stack([np.zeros(lp.n), lp.upper]),
            method=self.params["method"],
            options={"time_limit": float(self.params["time_limit"]), "presolve": True},
        )
        elapsed = time.perf_counter() - t0
        status = {0: "optimal", 1: "timeout", 2: "infeasible"}.get(res.status, "failed")
        return finish(
            problem, lp, res.x if res.status == 0 else None,
            status=status, message=str(res.message), tolerance=self.tolerance,
            nit=int(getattr(res, "nit", 0) or 0), solve_time=elapsed,
        )
