"""General LP solvers on the transport LP (eq. 1) over all n*m pairs: HiGHS (highspy) and Clarabel."""

from __future__ import annotations

import numpy as np

from otbench.plugin import Param, defaults
from otbench.transport.base import DEFAULT_MEMORY_BYTES, Answer, TransportSolver, within_memory
from otbench.transport.problem import COSTS


def _lp_fits(problem, memory_bytes, per_var: int):
    return within_memory(per_var * problem.n * problem.m, memory_bytes,
                         f"the LP over all {problem.n}x{problem.m} pairs needs about")


def _unit(problem):
    """The normalized problem, its costs as a flat vector (row-major i*m + j) and the equality rhs."""
    unit = problem.normalized()
    return unit, unit.cost_matrix().ravel(), np.concatenate([unit.a, unit.b])


def _answer(problem, x, row_dual, status, message, iterations):
    """An LP answer given in the normalized problem's units, in the problem's."""
    n, m = problem.n, problem.m
    plan = np.maximum(np.asarray(x, float).reshape(n, m), 0.0) * problem.total
    s = problem.cost_scale
    pots = (row_dual[:n] * s, row_dual[n:] * s) if row_dual is not None else None
    return Answer(plan=plan, potentials=pots, status=status, message=message, iterations=iterations)


class HighsOT(TransportSolver):
    """The transport LP over all pairs in ``highspy.Highs`` (dual simplex by default), row duals as potentials."""

    name = "highs-ot"
    requirements = ("highspy",)
    exact = True
    costs = COSTS  # the cost matrix of the problem's cost: W1 or W2²
    schema = {
        "time_limit": Param(600.0, "float", "seconds (HiGHS's time_limit)", low=0, open_low=True),
        "solver": Param("simplex", "choice", "HiGHS's solver option", choices=("simplex", "ipm", "pdlp", "choose")),
        "keep_plan": Param(True, "bool", "return the plan (False: only the value, bounds and potentials)"),
    }
    parameters = defaults(schema)
    description = "HiGHS through highspy on the sparse transport LP (all n*m pairs); certified by its row duals"

    def fits(self, problem, memory_bytes=DEFAULT_MEMORY_BYTES):
        return _lp_fits(problem, memory_bytes, 120)

    def _solve(self, problem, p, clock):
        import highspy

        unit, c, rhs = _unit(problem)
        n, m = problem.n, problem.m
        nm = n * m
        lp = highspy.HighsLp()
        lp.num_col_, lp.num_row_ = nm, n + m
        lp.col_cost_ = c
        lp.col_lower_ = np.zeros(nm)
        lp.col_upper_ = np.full(nm, highspy.kHighsInf)
        lp.row_lower_ = rhs
        lp.row_upper_ = rhs
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_ = np.arange(0, 2 * nm + 1, 2, dtype=np.int32)
        idx = np.empty(2 * nm, dtype=np.int32)
        idx[0::2] = np.repeat(np.arange(n, dtype=np.int32), m)
        idx[1::2] = n + np.tile(np.arange(m, dtype=np.int32), n)
        lp.a_matrix_.index_ = idx
        lp.a_matrix_.value_ = np.ones(2 * nm)
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("time_limit", float(p["time_limit"]))
        h.setOptionValue("solver", str(p["solver"]))
        h.passModel(lp)
        h.run()
        st = h.getModelStatus()
        msg = h.modelStatusToString(st)
        sol = h.getSolution()
        iters = int(h.getInfo().simplex_iteration_count)
        if st != highspy.HighsModelStatus.kOptimal:
            status = "timeout" if st == highspy.HighsModelStatus.kTimeLimit else "failed"
            if not sol.value_valid:
                return Answer(status=status, message=msg, iterations=iters)
        else:
            status = None
        duals = np.asarray(sol.row_dual, float) if sol.dual_valid else None
        return _answer(problem, sol.col_value, duals, status, msg, iters)


class ClarabelOT(TransportSolver):
    """The transport LP over all pairs in Clarabel's interior point; the plan is rounded onto the marginals."""

    name = "clarabel-ot"
    requirements = ("clarabel",)
    exact = True
    costs = COSTS  # the cost matrix of the problem's cost: W1 or W2²
    schema = {
        "time_limit": Param(600.0, "float", "seconds (Clarabel's time_limit)", low=0, open_low=True),
        "tol": Param(1e-12, "float", "Clarabel's gap and feasibility tolerances", low=0, high=1, open_low=True,
                     open_high=True),
        "max_iter": Param(500, "int", "interior-point iterations", low=1, high=2**31 - 1),
        "keep_plan": Param(True, "bool", "return the plan (False: only the value, bounds and potentials)"),
    }
    parameters = defaults(schema)
    description = "Clarabel interior point on the sparse transport LP; plan rounded (AWR), duals c-transformed"

    def fits(self, problem, memory_bytes=DEFAULT_MEMORY_BYTES):
        return _lp_fits(problem, memory_bytes, 400)

    def _solve(self, problem, p, clock):
        import clarabel
        import scipy.sparse as sp

        unit, c, rhs = _unit(problem)
        n, m = problem.n, problem.m
        nm = n * m
        cols = np.arange(nm)
        A_eq = sp.vstack([sp.csr_matrix((np.ones(nm), (np.repeat(np.arange(n), m), cols)), shape=(n, nm)),
                          sp.csr_matrix((np.ones(nm), (np.tile(np.arange(m), n), cols)), shape=(m, nm))])
        A = sp.vstack([A_eq, -sp.identity(nm, format="csr")], format="csc")
        b = np.concatenate([rhs, np.zeros(nm)])
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.time_limit = float(p["time_limit"])
        settings.max_iter = int(p["max_iter"])
        for attr in ("tol_gap_abs", "tol_gap_rel", "tol_feas"):
            setattr(settings, attr, float(p["tol"]))
        solver = clarabel.DefaultSolver(sp.csc_matrix((nm, nm)), c, A, b,
                                        [clarabel.ZeroConeT(n + m), clarabel.NonnegativeConeT(nm)], settings)
        sol = solver.solve()
        st = str(sol.status)
        status = None if st in ("Solved", "AlmostSolved") else ("timeout" if "Time" in st else "failed")
        x = np.asarray(sol.x, float)
        if not np.all(np.isfinite(x)):
            return Answer(status=status or "failed", message=st, iterations=int(sol.iterations))
        z = -np.asarray(sol.z, float)[: n + m]  # Clarabel: c + A^T z = 0, so -z_eq are the potentials
        return _answer(problem, x, z if np.all(np.isfinite(z)) else None, status, st, int(sol.iterations))


SOLVERS = [HighsOT, ClarabelOT]
