"""Exact W2² on image grids: LEMON's network simplex on the three-layer graph, coarse to fine (``grid-flow``).

The squared Euclidean cost is separable, so W2² between 2-D point sets is a
min-cost flow on a graph of ``n K1 + m K2`` arcs (:mod:`otbench.transport.lattice`:
``x -> (y1, x2) -> y``; Auricchio et al. 2018), ``2 N**3`` on ``N x N``
images instead of ``N**4`` pairs. That graph is solved by LEMON's network
simplex (``pylmcf``, integer costs and masses as for the ``lemon-*`` solvers)
coarse to fine:

1. the points are binned 2 x 2 (per axis, on the union of both sets'
   distinct coordinates) until the graph has at most ``coarsest_arcs`` arcs;
   that level is solved on its full graph;
2. each finer level starts from the level below's target potentials, spread
   to the fine points and made feasible by the separable c-transforms
   (:func:`~otbench.transport.lattice.col_max` / ``tight_x`` / ``row_min`` /
   ``tight_y``), and keeps the ``k`` arcs of smallest reduced cost out of every
   source and into every target, closed into paths;
3. solve on those arcs, check every arc of the full graph exactly in integers
   (the separable dual check: ``O(n K1 + m K2)``), add the ``add_per_node``
   most violated arcs of each target with their paths, repeat until none is
   violated: the integer flow is then optimal on the full graph.

The plan is the flow split into paths (one ``(x, y)`` pair per piece), the
potentials LEMON's; the base class certifies both on the real costs like any
solver's (the masses and, off integer grids, the costs are rounded to
integers: the interval pays for it). Exact for ``sqeuclidean`` only (a
Euclidean distance is not separable). Fast where the coordinates take few
distinct values (images); on scattered points the graph has ``2 n m`` arcs.
"""

from __future__ import annotations

import numpy as np

from otbench.plugin import Param, defaults
from otbench.transport.base import DEFAULT_MEMORY_BYTES, Answer, TransportSolver, within_memory
from otbench.transport.result import OPTIMAL_RTOL

#: Peak bytes per arc of the full three-layer graph: its reduced-cost tables (``n x K1`` and ``m x K2``, int64, a
#: few at once) and the pool graph LEMON holds (a fraction of the arcs). Measured 134 MB over the process before
#: the solve for the 4.2 M arcs of 128² images, about 32 B per arc (benchmarks/bench_dotmark.py,
#: results/transport/dotmark_grid_flow_large.txt); rounded up.
BYTES_PER_ARC = 40
#: LEMON indexes arcs by a 32-bit ``int``.
MAX_ARCS = 2**31 - 1



class Solver(TransportSolver):
    """Exact W2² by LEMON's network simplex on the three-layer graph of the squared cost, coarse to fine."""

    name = "grid-flow"
    requirements = ("pylmcf",)
    exact = True
    costs = ("sqeuclidean",)
    schema = {
        "k": Param(3, "int", "arcs of smallest reduced cost kept per node (source, target, middle) at a fine level",
                   low=1, high=10**6),
        "pool": Param(3, "int", "the pool graph holds pool * k arcs per node (closed until a check opens them)",
                      low=1, high=10**4),
        "add_per_node": Param(8, "int", "violated arcs added per target and round", low=1, high=10**6),
        "coarsest_arcs": Param(150_000, "int", "arcs of the coarsest level, solved on its full graph",
                               low=1, high=2**31 - 1),
        "max_rounds": Param(1000, "int", "solves per level at most", low=1, high=10**6),
        "mass_bits": Param(60, "int", "masses are rounded to integers summing to 2**mass_bits", low=16, high=61),
        "cost_bits": Param(40, "int", "off integer grids, costs are rounded to integers of at most 2**cost_bits",
                           low=8, high=50),
        "pivot_rule": Param("candidate_list", "choice", "LEMON's pivot rule",
                            choices=("block_search", "candidate_list", "altering_list", "best_eligible",
                                     "first_eligible")),
        "polish": Param(True, "bool", "finish with POT's float sparse simplex on the plan's support when the "
                        "integer rounding could exceed the 1e-9 tolerance (W small beside the largest cost)"),
        "keep_plan": Param(True, "bool", "return the plan (False: only the value, bounds and potentials)"),
        "time_limit": Param(None, "float", "seconds after which no new round starts", low=0, open_low=True,
                             none=True),
    }
    parameters = defaults(schema)
    description = ("LEMON network simplex (pylmcf) on the 3-layer graph of the squared cost (exact W2², "
                   "2 N^3 arcs on N x N images), coarse to fine")

    def fits(self, problem, memory_bytes=DEFAULT_MEMORY_BYTES):
        k1 = len(np.unique(problem.y[:, 0]))
        k2 = len(np.unique(problem.x[:, 1]))
        arcs = problem.n * k1 + problem.m * k2
        if arcs > MAX_ARCS:
            return False, f"{arcs} arcs of the three-layer graph exceed LEMON's 32-bit arc index ({MAX_ARCS})"
        return within_memory(BYTES_PER_ARC * arcs + 64 * (problem.n + problem.m + k1 * k2), memory_bytes,
                             "three-layer graph and its dual check need about")

    def _solve(self, problem, par, clock):
        import scipy.sparse as sp

        from otbench.transport.grid_levels import solve_levels

        out = solve_levels(problem, par, clock)
        info = out["info"]
        if out.get("failed"):
            return Answer(status="failed", message=out["failed"], info=info)
        total, bits = problem.total, int(par["mass_bits"])
        rows, cols, units = out["plan"]
        plan = sp.coo_array((units.astype(np.float64) * (total * 2.0**-bits), (rows, cols)),
                            shape=(problem.n, problem.m))
        pots = out["potentials"]
        timed = info.get("timed_out", False)
        msg = f"LEMON network simplex on the three-layer graph, {len(info['levels'])} level(s)"
        bound = rounding_gap(problem, bits, int(par["cost_bits"]))
        cost = float((plan.data * problem.pair_cost(plan.row, plan.col)).sum())
        info.update({"a_priori_gap": bound, "polished": False})
        if par["polish"] and not timed and bound > 0.25 * OPTIMAL_RTOL * cost:
            polished = polish(problem, plan, pots)
            if polished is not None:
                plan, pots = polished
                info["polished"] = True
                msg += ", polished by emd-shortlist from its plan and potentials"
        return Answer(plan=plan, potentials=pots, status="timeout" if timed else None,
                      open_status="timeout" if timed else "approximate", message=msg, info=info)


def rounding_gap(problem, mass_bits: int, cost_bits: int) -> float:
    """An upper bound on ``upper - lower`` from the integer rounding alone: masses to ``2**-mass_bits`` of the
    total at every point, costs (off integer grids) to ``2**-cost_bits`` of the largest, doubled for the
    certificate's own rounding (as the ``lemon-*`` solvers' ``a_priori_gap``)."""
    from otbench.transport.grid_levels import cost_scale
    from otbench.transport.lattice import max_cost

    cmax = max_cost(problem.x, problem.y)
    costs = 0.0 if cost_scale(problem.x, problem.y, cost_bits) == 1.0 else 2.0 * 2.0**-cost_bits
    return 2.0 * problem.total * cmax * ((problem.n + problem.m) * 2.0**-mass_bits + 2.0**-50 + costs)


def polish(problem, plan, pots):
    """Where the rounding may matter (W small beside the largest cost): ``(plan, (u, v))`` of ``emd-shortlist``
    (POT's float network simplex, every pair checked) started from this plan's support and these potentials,
    when its certified gap is below this answer's; ``None`` (keep this answer) otherwise."""
    from otbench.transport.certificate import certify
    from otbench.transport.result import gap_tolerance
    from otbench.transport.solve import solve

    mine = certify(problem, plan, pots)
    if mine.upper - mine.lower <= gap_tolerance(mine.lower):
        return None
    r = solve(problem, "emd-shortlist", plan_init=plan, potentials_init=pots)
    if r.plan is None or r.potentials is None or not r.upper - r.lower < mine.upper - mine.lower:
        return None
    return r.plan, r.potentials

