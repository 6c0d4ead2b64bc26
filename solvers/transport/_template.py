"""Template for a new transport solver: copy this file to ``solvers/transport/<name>.py`` and edit it.

Files whose name starts with ``_`` are skipped by the registry, so this one is never listed. As written
it is a complete, if weak, solver: the north-west-corner rule (a feasible plan with no optimisation, so
its certified interval is ``[-inf, cost of that plan]``: no potentials, no lower bound). A solver declares its parameters once in
``schema`` (``Param(default, kind, doc, low=..., high=...)``: checked before any work, listed by
``otbench solvers --json``) and writes :meth:`_solve`; the base class
(:class:`otbench.transport.base.TransportSolver`) drops the points of zero mass before calling it and
certifies whatever it returns on the full problem (``lower <= W <= upper``, proven in floating point), so
a solver never computes its own bounds. Import heavy libraries inside the methods, so that
``otbench solvers`` can list the solver (as unavailable) where they are missing.
"""

from __future__ import annotations

import numpy as np

from otbench.plugin import Param, defaults
from otbench.transport.base import DEFAULT_MEMORY_BYTES, Answer, TransportSolver


class Solver(TransportSolver):
    name = "my-transport-solver"  # what --solver takes (unique across both kinds)
    requirements = ()  # importable module names, e.g. ("ot",)
    exact = False  # does it return W itself (then "optimal" is expected), or an approximation?
    costs = ("euclidean", "sqeuclidean")  # the TransportProblem.cost values it takes (default: euclidean only)
    schema = {
        "order": Param("x", "choice", "the axis the points are sorted along before the corner rule",
                       choices=("x", "y")),
        "keep_plan": Param(True, "bool", "return the plan (False: only the value, bounds and potentials)"),
    }
    parameters = defaults(schema)
    description = "north-west-corner plan along one axis (the transport solver template)"

    def fits(self, problem, memory_bytes=DEFAULT_MEMORY_BYTES):
        """Whether the solver can take ``problem`` within ``memory_bytes`` (the plan has n + m - 1 entries)."""
        return True, ""

    def check(self, params):
        """Checks across parameters that the schema cannot express (``ValueError`` before any work)."""

    def _solve(self, problem, params, clock):
        """``problem`` has positive masses only; return what was found as an :class:`Answer`."""
        import scipy.sparse as sp

        from otbench.transport.certificate import northwest_corner

        axis = 0 if params["order"] == "x" else 1
        oi = np.argsort(problem.x[:, axis], kind="stable")
        oj = np.argsort(problem.y[:, axis], kind="stable")
        i, j, mass = northwest_corner(problem.a[oi], problem.b[oj])
        plan = sp.coo_array((mass, (oi[i], oj[j])), shape=(problem.n, problem.m))
        # potentials (u, v), if the method has any, go in Answer(potentials=...): the certificate makes them
        # feasible and turns them into the lower bound; without them lower = -inf
        return Answer(plan=plan, message=f"north-west corner along {params['order']}", info={"order": params["order"]})
