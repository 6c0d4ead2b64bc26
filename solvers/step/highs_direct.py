"""HiGHS through its own Python API (highspy), one kept model warm-started step to step."""

from __future__ import annotations

import time

import numpy as np

from otbench.certify import finish, scale_problem
from otbench.plugin import Param, defaults
from otbench.steplp import BaseSolver, StepLPResult, StepProblem


class Solver(BaseSolver):
    """LP (7) in a kept ``highspy.Highs`` model over all ``N`` points.

    Depleted points get the upper bound 0; each step only changes costs and
    bounds, so HiGHS starts from the previous basis (warm start).
    """

    name = "highs-direct"
    requirements = ("highspy",)
    exact = True
    schema = {
        "time_limit": Param(60.0, "float", "seconds per step", low=0, open_low=True),
        "presolve": Param("off", "choice", "HiGHS's presolve option", choices=("off", "on", "choose")),
    }
    parameters = defaults(schema)
    tolerance = 1e-9
    description = "highspy.Highs, model kept across steps, costs/bounds updated in place"

    def __init__(self, **params):
        super().__init__(**params)
        self._h = None
        self._n = -1

    def _model(self, n: int):
        import highspy

        if self._h is None or self._n != n:
            h = highspy.Highs()
            h.setOptionValue("output_flag", False)
            h.setOptionValue("presolve", str(self.params["presolve"]))
            h.setOptionValue("time_limit", float(self.params["time_limit"]))
            h.addVars(n, np.zeros(n), np.ones(n))
            h.addRow(1.0, 1.0, n, np.arange(n, dtype=np.int32), np.ones(n))
            self._h, self._n = h, n
        return self._h

    def solve(self, problem: StepProblem) -> StepLPResult:
        import highspy

        n = problem.size
        t_build = time.perf_counter()
        lp = scale_problem(problem)
        h = self._model(n)
        cols = np.arange(n, dtype=np.int32)
        d_scale = lp.d_scale
        cost = np.asarray(problem.distances, dtype=np.float64) / d_scale
        upper = problem.capacities / problem.mass
        h.changeColsCost(n, cols, cost)
        h.changeColsBounds(n, cols, np.zeros(n), upper.astype(np.float64))
        t0 = time.perf_counter()
        h.run()
        elapsed = time.perf_counter() - t0
        ms = h.getModelStatus()
        status = {
            highspy.HighsModelStatus.kOptimal: "optimal",
            highspy.HighsModelStatus.kInfeasible: "infeasible",
            highspy.HighsModelStatus.kTimeLimit: "timeout",
        }.get(ms, "failed")
        x = np.asarray(h.getSolution().col_value)[lp.index] if status == "optimal" else None
        info = h.getInfo()
        return finish(
            problem, lp, x, status=status, message=h.modelStatusToString(ms), tolerance=self.tolerance,
            nit=int(info.simplex_iteration_count), solve_time=elapsed, compile_time=t0 - t_build,
        )
