"""OSQP (ADMM) on the LP written as a QP with ``P = 0``; kept workspace, warm-started."""

from __future__ import annotations

import time

import numpy as np

from otbench.certify import finish, scale_problem
from otbench.plugin import Param, defaults
from otbench.steplp import BaseSolver, StepLPResult, StepProblem


class Solver(BaseSolver):
    """LP (7) as ``min q'x  s.t.  l <= Ax <= u`` with ``P = 0``, over all ``N`` points.

    Row 0 is ``sum x = 1``; rows ``1..N`` bound each ``x_j`` in ``[0, c_j/m]``.
    The workspace is set up once per ``N``; each step updates ``q`` and ``u``.
    A first-order method, hence ``exact = False``: tight ``eps`` makes it crawl
    (1e-5 hits 200,000 iterations at N = 1600), while ``eps = 1e-3`` followed by
    OSQP's polishing (an active-set refinement) lands on the exact vertex; the
    dual certificate checks that it did.
    """

    name = "osqp"
    requirements = ("osqp", "scipy")
    exact = False
    schema = {
        "eps_abs": Param(1e-3, "float", "OSQP's absolute tolerance", low=0, high=1, open_high=True),
        "eps_rel": Param(1e-3, "float", "OSQP's relative tolerance", low=0, high=1, open_high=True),
        "max_iter": Param(200_000, "int", "ADMM iterations at most", low=1, high=2**31 - 1),
        "polish": Param(True, "bool", "OSQP's solution polishing"),
        "time_limit": Param(60.0, "float", "seconds per step", low=0, open_low=True),
    }
    parameters = defaults(schema)
    tolerance = 1e-3
    description = "OSQP (ADMM), LP as a QP with P = 0, polished, warm-started"

    def __init__(self, **params):
        super().__init__(**params)
        self._ws = None
        self._n = -1

    def solve(self, problem: StepProblem) -> StepLPResult:
        import osqp
        import scipy.sparse as sp

        n = problem.size
        t_build = time.perf_counter()
        lp = scale_problem(problem)
        q = np.asarray(problem.distances, dtype=np.float64) / lp.d_scale
        upper = problem.capacities / problem.mass
        lo = np.concatenate([[1.0], np.zeros(n)])
        hi = np.concatenate([[1.0], upper])
        if self._ws is None or self._n != n:
            A = sp.vstack([sp.csc_matrix(np.ones((1, n))), sp.identity(n, format="csc")], format="csc")
            ws = osqp.OSQP()
            ws.setup(
                sp.csc_matrix((n, n)), q, A, lo, hi, verbose=False,
                eps_abs=float(self.params["eps_abs"]), eps_rel=float(self.params["eps_rel"]),
                max_iter=int(self.params["max_iter"]), polishing=bool(self.params["polish"]),
                time_limit=float(self.params["time_limit"]),
            )
            self._ws, self._n = ws, n
        else:
            self._ws.update(q=q, l=lo, u=hi)
        t0 = time.perf_counter()
        res = self._ws.solve(raise_error=False)
        elapsed = time.perf_counter() - t0
        st = str(res.info.status)
        status = "optimal" if st.lower().startswith("solved") else (
            "infeasible" if "infeasible" in st.lower() else "timeout" if "time" in st.lower() else "failed")
        x = np.asarray(res.x)[lp.index] if status == "optimal" else None
        return finish(
            problem, lp, x, status=status, message=st, tolerance=self.tolerance, feas_tol=10 * float(self.params["eps_abs"]),
            nit=int(res.info.iter), solve_time=elapsed, compile_time=t0 - t_build,
        )
