"""cvxpy with any installed conic/LP backend, one compiled problem (DPP) per size.

One file, several registry entries: ``cvxpy-clarabel``, ``cvxpy-highs``,
``cvxpy-scs``, ``cvxpy-ecos``, ``cvxpy-osqp`` ... (see ``SOLVERS`` below). Each is
available when cvxpy is installed and lists that backend in
``cvxpy.installed_solvers()``.
"""

from __future__ import annotations

import importlib.util
import time
import warnings

import numpy as np

from otbench.certify import finish, scale_problem
from otbench.steplp import BaseSolver, StepLPResult, StepProblem

#: cvxpy backend name -> (importable module, exact?, tolerance, solver options)
BACKENDS = {
    "CLARABEL": ("clarabel", True, 1e-7, {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}),
    "HIGHS": ("highspy", True, 1e-9, {}),
    "ECOS": ("ecos", True, 1e-6, {"abstol": 1e-10, "reltol": 1e-10, "feastol": 1e-10}),
    "SCS": ("scs", False, 1e-3, {"eps_abs": 1e-9, "eps_rel": 1e-9}),
    "OSQP": ("osqp", False, 1e-3, {"eps_abs": 1e-3, "eps_rel": 1e-3, "polishing": True}),
}


class _CvxpySolver(BaseSolver):
    """LP (7) over all ``N`` points with ``cvxpy.Parameter`` costs and bounds.

    The problem is compiled once per ``N`` and re-solved with new parameter
    values; ``compile_time`` is cvxpy's compilation of the first solve (0 after),
    ``solve_time`` is the backend's own solve time.
    """

    backend = ""
    parameters = {}

    def __init__(self, **params):
        super().__init__(**params)
        self._prob = None
        self._n = -1

    @classmethod
    def missing(cls) -> list[str]:
        missing = [m for m in ("cvxpy", BACKENDS[cls.backend][0]) if importlib.util.find_spec(m) is None]
        if not missing:
            import cvxpy as cp

            if cls.backend not in cp.installed_solvers():
                missing.append(f"cvxpy backend {cls.backend}")
        return missing

    def _build(self, n: int):
        import cvxpy as cp

        x = cp.Variable(n)
        d = cp.Parameter(n, nonneg=True)
        u = cp.Parameter(n, nonneg=True)
        prob = cp.Problem(cp.Minimize(d @ x), [x >= 0, x <= u, cp.sum(x) == 1])
        self._prob, self._x, self._d, self._u, self._n = prob, x, d, u, n
        self._compiled = False

    def solve(self, problem: StepProblem) -> StepLPResult:
        import cvxpy as cp

        n = problem.size
        if self._prob is None or self._n != n:
            self._build(n)
        lp = scale_problem(problem)
        self._d.value = np.asarray(problem.distances, dtype=np.float64) / lp.d_scale
        self._u.value = (problem.capacities / problem.mass).astype(np.float64)
        opts = dict(BACKENDS[self.backend][3])
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():  # "may be inaccurate": the certificate judges that
                warnings.simplefilter("ignore", UserWarning)
                self._prob.solve(solver=self.backend, warm_start=True, **opts)
            st = self._prob.status
        except cp.error.SolverError as exc:
            st = f"solver error: {exc}"
        wall = time.perf_counter() - t0
        stats = self._prob.solver_stats
        solve_time = float(stats.solve_time) if stats is not None and stats.solve_time is not None else wall
        compile_time = 0.0 if self._compiled else float(getattr(self._prob, "compilation_time", 0.0) or 0.0)
        self._compiled = True
        status = {"optimal": "optimal", "infeasible": "infeasible"}.get(st, "failed")
        x = np.asarray(self._x.value)[lp.index] if status == "optimal" and self._x.value is not None else None
        nit = int(stats.num_iters) if stats is not None and stats.num_iters is not None else 0
        return finish(
            problem, lp, x, status=status, message=str(st), tolerance=self.tolerance,
            feas_tol=1e-6 if self.exact else 1e-2, nit=nit, solve_time=solve_time, compile_time=compile_time,
            extra={"wall_time": wall},
        )


def _make(backend: str) -> type[_CvxpySolver]:
    module, exact, tol, _ = BACKENDS[backend]
    return type(
        f"Cvxpy{backend.title()}",
        (_CvxpySolver,),
        {
            "name": f"cvxpy-{backend.lower()}",
            "backend": backend,
            "requirements": ("cvxpy", module),
            "exact": exact,
            "tolerance": tol,
            "description": f"cvxpy + {backend} with Parameters (DPP), compiled once per N",
            "__doc__": _CvxpySolver.__doc__,
        },
    )


SOLVERS = [_make(b) for b in BACKENDS]
