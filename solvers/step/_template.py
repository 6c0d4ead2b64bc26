"""Template for a new per-step solver: copy this file to ``solvers/step/<name>.py``.

Files whose name starts with ``_`` are skipped by the registry, so this one is
never listed. A solver file holds one class named ``Solver`` with literal
metadata and a ``solve`` method; import heavy libraries inside the methods, so
that ``otbench solvers`` can list the solver (as unavailable) where they are
missing.
"""

from __future__ import annotations

from otbench.plugin import Param, defaults  # noqa: F401  (Param: for the schema)
from otbench.steplp import BaseSolver, StepLPResult, StepProblem


class Solver(BaseSolver):
    name = "my-solver"  # what --solver takes
    requirements = ()  # importable module names, e.g. ("highspy",)
    exact = True  # does it return the LP optimum?
    schema = {}  # {name: Param(default, kind, doc, low=..., high=...)}: checked at construction
    parameters = defaults(schema)  # the defaults, overridable at construction
    tolerance = 1e-9  # relative objective gap it promises
    description = "one line shown by `otbench solvers`"

    def solve(self, problem: StepProblem) -> StepLPResult:
        # 1. lp = scale_problem(problem): unknowns x_j = pi_j / mass over the points
        #    that can take mass, costs d_j / d_scale (see otbench.certify).
        # 2. solve the scaled LP with your backend, timing it.
        # 3. return finish(problem, lp, x, status=..., message=..., tolerance=self.tolerance,
        #                  nit=..., solve_time=...): it checks the float answer, rounds it to
        #                  integer units preserving the mass, and certifies it by the dual.
        # An exact integer plan can also be returned directly as
        # StepLPResult(indices=..., units=..., objective=..., status="optimal", solve_time=...).
        raise NotImplementedError("write the solve step here")
