"""Template for a new per-step solver: copy this file to ``solvers/<name>.py``.

Files whose name starts with ``_`` are skipped by the registry, so this one is
never listed. A solver file holds one class named ``Solver`` with literal
metadata and a ``solve`` method; import heavy libraries inside the methods, so
that ``otbench solvers`` can list the solver (as unavailable) where they are
missing.
"""

from __future__ import annotations

import time

import numpy as np

from otbench.steplp import BaseSolver, StepLPResult, StepProblem


class Solver(BaseSolver):
    name = "my-solver"  # what --solver takes
    requirements = ()  # importable module names, e.g. ("highspy",)
    exact = True  # does it return the LP optimum?
    parameters = {}  # default keyword parameters
    tolerance = 1e-9  # relative objective gap it promises
    description = "one line shown by `otbench solvers`"

    def solve(self, problem: StepProblem) -> StepLPResult:
        t0 = time.perf_counter()
        # Scale first: work with x_j = pi_j / mass (so capacities <= 1, sum 1),
        # solve, then round back to integer units preserving the total mass.
        raise NotImplementedError("write the solve step here")
        return StepLPResult(  # noqa: unreachable - shape of the answer
            indices=np.empty(0, np.int64),
            units=np.empty(0, np.int64),
            objective=0.0,
            status="optimal",
            solve_time=time.perf_counter() - t0,
        )
