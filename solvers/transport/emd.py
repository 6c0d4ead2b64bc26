"""POT's network simplex on the dense cost matrix, certified by its potentials made feasible."""

from __future__ import annotations

import numpy as np

from otbench.plugin import Param, defaults
from otbench.transport.base import DEFAULT_MEMORY_BYTES, Answer, TransportSolver, within_memory
from otbench.transport.problem import COSTS
from otbench.transport.tree import plan_potentials


#: Peak resident bytes per pair of a dense solve, measured: 40.2, 40.8 and 41.0 B at 1500^2, 3000^2, 5000^2 pairs
#: (``benchmarks/bench_emd_memory.py``, results/transport/emd_memory.txt; the cost matrix and the plan, 8 B
#: each, POT's network-simplex arrays and the certificate's copies); 4.1 GiB at 10^4 x 10^4 in the bench.
#: Rounded up to leave a margin.
BYTES_PER_PAIR = 44


class Solver(TransportSolver):
    """Exact W by ``ot.emd`` on the dense ``n x m`` cost matrix.

    The potentials POT returns are solved again on the plan's support
    (:func:`~otbench.transport.tree.support_potentials`: POT's carry the
    rounding of every pivot) and made feasible by c-transforms (the lower
    bound); the plan's cost is the upper bound; ``status == "optimal"`` only
    when the two agree to a relative 1e-9.
    """

    name = "emd"
    requirements = ("ot",)
    exact = True
    potentials_both = True  # POT's simplex starts from a pair (u, v)
    costs = COSTS  # the cost matrix of the problem's cost: W1 or W2²
    schema = {
        "max_iter": Param(100_000_000, "int", "network simplex iterations (POT's numItermax)", low=1, high=2**62),
        "potentials_init": Param(None, "value", "(u, v) to start the simplex from, in the problem's units"),
        "keep_plan": Param(True, "bool", "return the plan (False: only the value, bounds and potentials)"),
        "shared": Param(False, "bool", "W1: solve without the mass a and b hold at the same points "
                        "(otbench.transport.shared; the answer certified on the whole problem)"),
    }
    parameters = defaults(schema)
    description = "POT ot.emd (network simplex), dense cost matrix; certified by c-transformed duals"

    def fits(self, problem, memory_bytes=DEFAULT_MEMORY_BYTES):
        return within_memory(BYTES_PER_PAIR * problem.n * problem.m + 64 * (problem.n + problem.m), memory_bytes,
                             "dense cost matrix, plan and POT's simplex arrays need about")

    def _solve(self, problem, p, clock):
        import ot

        unit = problem.normalized()  # POT's simplex has absolute tolerances: solve at cost scale 1, total 1
        s = problem.cost_scale
        C = unit.cost_matrix()
        init = p["potentials_init"]
        kw = {} if init is None else {"potentials_init": (np.asarray(init[0], float) / s, np.asarray(init[1], float) / s)}
        G, log = ot.emd(unit.a, unit.b, C, numItermax=int(p["max_iter"]), log=True, check_marginals=False, **kw)
        del C
        G *= problem.total
        # POT's potentials carry the rounding of every pivot (9e-12 of the cost scale on the 32² DOTmark pair,
        # W2²): solved again on the plan's support, in the problem's units, they are as exact as the costs
        rows, cols = np.nonzero(G)
        u, v = plan_potentials(problem, rows, cols, np.asarray(log["u"], float) * s, np.asarray(log["v"], float) * s,
                               G[rows, cols])
        warning = log.get("warning")
        status = "failed" if warning is not None and int(log.get("result_code", 1)) != 1 else None
        if warning is not None and "iteration" in str(warning).lower():
            status = "timeout"
        return Answer(plan=G, potentials=(u, v),
                      status=status, message=str(warning or "network simplex optimal"),
                      info={"pot_cost": float(log["cost"]) * s * problem.total})
