"""LEMON's network simplex and cost scaling (through ``pylmcf``), certified: ``lemon-simplex`` and
``lemon-costscaling`` on the dense bipartite graph, ``lemon-shortlist`` on a growing shortlist of arcs.

LEMON solves min-cost flow in integers (``int64`` supplies, capacities and
costs), so the problem is quantised and the answer taken back to the real
costs, where the base class certifies it like any other:

* masses: ``a / total`` and ``b / total`` scaled to integers that sum to exactly
  ``2**mass_bits`` each (largest-remainder rounding), so every marginal is
  within ``2**-mass_bits * total`` of the real one (the certificate rounds the
  plan onto the real marginals; the cost of that is at most
  ``(n + m) * 2**-mass_bits * total * C_max``);
* costs: ``rint(C * K)`` with ``K = 2**cost_bits / C_max``; the integer optimum
  is within ``total * C_max * 2**-cost_bits`` of W for the real costs (its plan
  costs at most ``0.5 / K`` more per unit of mass, its potentials are feasible
  to ``0.5 / K``, which the c-transforms of the certificate pay for).

Both a priori errors are computed; when their sum is above a quarter of the
1e-9 tolerance of the plan's cost (W near 0, e.g. nearly equal measures), the
answer is *polished*: POT's float network simplex ``ot.emd`` on the real costs,
started from LEMON's potentials (``lemon-shortlist``: on the shortlist's arcs)
(``info["polished"]``). A polish that stops short of the optimum (POT's iteration limit) is dropped and
LEMON's answer kept (``info["polish_stopped"]``: POT's warning). The certified
``[lower, upper]`` decides "optimal" either way.

LEMON's solvers cannot be stopped midway: ``time_limit`` is checked after the
graph is built and before the (optional) polish; a solve past it ends as
"timeout" with whatever was certified.
"""

from __future__ import annotations

import math

import numpy as np

from otbench.plugin import Param, defaults
from otbench.transport.base import DEFAULT_MEMORY_BYTES, Answer, TransportSolver, within_memory
from otbench.transport.arcs import base_arcs, initial_arcs, sorted_unique, sparse_emd
from otbench.transport.problem import COSTS
from otbench.transport.quantize import integer_masses
from otbench.transport.result import OPTIMAL_RTOL

__all__ = ["integer_masses", "integer_costs", "a_priori_gap", "flows_to_plan", "potentials_from_lemon",
           "Simplex", "CostScaling", "SOLVERS", "BYTES_PER_PAIR"]

#: Peak resident bytes per pair of the dense network-simplex solve: 181.5 B at 3000^2 pairs, measured by
#: ``benchmarks/bench_lemon.py memory --n 3000`` (results/transport/bench_lemon.txt; ``emd``: 41.1 B in the
#: same run): the float cost matrix, its integer copy, pylmcf's graph (edge lists, capacity, minimum and
#: cost maps) and LEMON's simplex arrays. Rounded up.
BYTES_PER_PAIR = 190
#: Cost scaling's bound on supplies: 2**60 made ``lmcf_cost_scaling`` run for minutes on 200 x 200 where
#: 2**56 took 0.03 s (measured); 2**48 keeps a wide margin.
COST_SCALING_MASS_BITS = 48
#: Network simplex iterations of the polish: ``ot.emd``'s default ``numItermax``.
POLISH_MAX_ITER = 100_000
#: LEMON indexes arcs by a 32-bit ``int``.
MAX_ARCS = 2**31 - 1


def integer_costs(C: np.ndarray, bits: int) -> tuple[np.ndarray, float]:
    """``(rint(C * K) as int64, K)`` with ``K = 2**bits / max(C)`` (``K = 1`` when every cost is 0)."""
    cmax = float(np.max(C)) if np.size(C) else 0.0
    K = float(2**bits) / cmax if cmax > 0 else 1.0
    return np.rint(np.asarray(C, float) * K).astype(np.int64), K


def a_priori_gap(n: int, m: int, total: float, cmax: float, mass_bits: int, cost_bits: int) -> float:
    """An upper bound on ``upper - lower`` of the certified answer from the quantisation alone (module
    docstring), doubled for the certificate's own rounding."""
    return 2.0 * total * cmax * ((n + m) * 2.0**-mass_bits + 2.0**-50 + 2.0**-cost_bits)


def flows_to_plan(starts: np.ndarray, ends: np.ndarray, flows: np.ndarray, n: int, m: int, mass_bits: int,
                  total: float):
    """The plan (``scipy.sparse`` COO, real masses) of integer ``flows`` on the arcs ``starts[k] ->
    n + ends[k]`` (sources first, then targets)."""
    import scipy.sparse as sp

    nz = np.flatnonzero(flows)
    mass = flows[nz].astype(np.float64) * (total * 2.0**-mass_bits)
    return sp.coo_array((mass, (np.asarray(starts)[nz].astype(np.int64), np.asarray(ends)[nz].astype(np.int64) - n)),
                        shape=(n, m))


def potentials_from_lemon(pi: np.ndarray, n: int, K: float) -> tuple[np.ndarray, np.ndarray]:
    """``(u, v)`` with ``u_i + v_j <= C_ij`` (to ``0.5 / K``) from LEMON's node potentials (its reduced cost
    of ``i -> n + j`` is ``c_ij + pi_i - pi_{n+j} >= 0``)."""
    pi = np.asarray(pi, dtype=np.float64) / K
    return -pi[:n], pi[n:]


def _dense_arcs(n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Arcs ``i -> n + j`` of the complete bipartite graph, sorted by (start, end), as ``int32``."""
    starts = np.repeat(np.arange(n, dtype=np.int32), m)
    ends = np.tile(np.arange(n, n + m, dtype=np.int32), n)
    return starts, ends


def _schema(mass_high: int):
    return {
        "cost_bits": Param(40, "int", "costs are rounded to integers of at most 2**cost_bits", low=8, high=50),
        "mass_bits": Param(min(60, mass_high), "int", "masses are rounded to integers summing to 2**mass_bits",
                           low=16, high=mass_high),
        "polish": Param(True, "bool", "finish with POT ot.emd from LEMON's potentials when the quantisation "
                        "could exceed the 1e-9 tolerance"),
        "keep_plan": Param(True, "bool", "return the plan (False: only the value, bounds and potentials)"),
        "time_limit": Param(None, "float", "seconds; checked between phases (LEMON cannot stop midway)",
                             low=0, open_low=True, none=True),
    }


class _Lemon(TransportSolver):
    """Shared dense quantise-solve-polish of the LEMON solvers (the module docstring)."""

    requirements = ("pylmcf", "ot")
    exact = True
    costs = COSTS  # the dense matrix of the problem's cost (W1 or W2²), quantised the same way

    def fits(self, problem, memory_bytes=DEFAULT_MEMORY_BYTES):
        return within_memory(BYTES_PER_PAIR * problem.n * problem.m + 64 * (problem.n + problem.m), memory_bytes,
                             "dense cost matrix, LEMON's graph and simplex arrays need about")

    def _over(self, p, clock) -> bool:
        return p["time_limit"] is not None and clock.seconds() > float(p["time_limit"])

    def _solve(self, problem, p, clock):
        n, m, total = problem.n, problem.m, problem.total
        if n * m > MAX_ARCS:
            return Answer(status="failed", message=f"{n} x {m} arcs exceed LEMON's 32-bit arc index ({MAX_ARCS})")
        C = problem.cost_matrix()
        cmax = float(C.max())
        mass_bits, cost_bits = int(p["mass_bits"]), self._cost_bits(int(p["cost_bits"]), n + m)
        supply = np.concatenate([integer_masses(problem.a, mass_bits), -integer_masses(problem.b, mass_bits)])
        Ci, K = integer_costs(C, cost_bits)
        starts, ends = _dense_arcs(n, m)
        if self._over(p, clock):
            return Answer(status="timeout", message=f"time_limit = {p['time_limit']} s reached before the solve")
        try:
            flows, pi, info = self._run(n + m, starts, ends, supply, Ci.ravel(), 1 << mass_bits)
        except (RuntimeError, ValueError, OverflowError) as exc:  # pylmcf's INFEASIBLE/UNBOUNDED or a range error
            return Answer(status="failed", message=f"LEMON {self.algorithm}: {exc}")
        del Ci
        plan = flows_to_plan(starts, ends, flows, n, m, mass_bits, total)
        u, v = potentials_from_lemon(pi, n, K)
        info.update({"mass_bits": mass_bits, "cost_bits": cost_bits, "polished": False})
        bound = a_priori_gap(n, m, total, cmax, mass_bits, cost_bits)
        cost = float((plan.data * C[plan.row, plan.col]).sum())
        info["a_priori_gap"] = bound
        msg = f"LEMON {self.algorithm}"
        if p["polish"] and bound > 0.25 * OPTIMAL_RTOL * cost and not self._over(p, clock):
            polished = self._polish(problem, C, (u, v), info)
            if polished is not None:
                return polished
            msg += f", ot.emd's polish stopped ({info['polish_stopped']}): LEMON's answer kept"
        status = "timeout" if self._over(p, clock) else None
        return Answer(plan=plan, potentials=(u, v), status=status, message=msg, info=info)

    def _polish(self, problem, C, warm, info):
        """POT's ``ot.emd`` on the real costs from LEMON's potentials (scaled to total 1); ``None`` (and
        ``info["polish_stopped"]``) where it stops short of the optimum (e.g. its iteration limit), whose plan
        may cost more than LEMON's."""
        import ot

        t = problem.total
        G, log = ot.emd(problem.a / t, problem.b / t, C, log=True, check_marginals=False,
                        potentials_init=warm)
        warning = log.get("warning")
        if warning is not None:
            info["polish_stopped"] = str(warning)
            return None
        info["polished"] = True
        return Answer(plan=G * t, potentials=(np.asarray(log["u"], float), np.asarray(log["v"], float)),
                      message=f"LEMON {self.algorithm}, polished by ot.emd", info=info)

    def _cost_bits(self, bits: int, nodes: int) -> int:  # pragma: no cover - overridden
        raise NotImplementedError

    def _run(self, nodes, starts, ends, supply, costs, total_units):  # pragma: no cover - overridden
        raise NotImplementedError


class Simplex(_Lemon):
    """Exact W by LEMON's network simplex (``pylmcf.Graph``, block-search pivots) on the dense graph."""

    name = "lemon-simplex"
    algorithm = "network simplex"
    schema = _schema(61)
    parameters = defaults(schema)
    description = "LEMON network simplex (pylmcf), dense graph, integer-quantised; certified on the real costs"

    def _cost_bits(self, bits, nodes):
        return bits

    def _run(self, nodes, starts, ends, supply, costs, total_units):
        import pylmcf

        G = pylmcf.Graph(nodes, starts, ends)
        G.set_node_supply(supply)
        G.set_edge_capacities(np.full(len(starts), total_units, dtype=np.int64))
        G.set_edge_costs(costs)
        G.solve()
        return G.result(), G.potentials(), {"algorithm": "network simplex"}


class CostScaling(_Lemon):
    """Exact W by LEMON's cost scaling (push-relabel, ``pylmcf.lmcf_cost_scaling``) on the dense graph.

    Cost scaling multiplies costs by about ``16 (n + m)`` internally, so
    ``cost_bits`` is capped at ``58 - log2(16 (n + m + 1))``; supplies at
    ``2**48`` (:data:`COST_SCALING_MASS_BITS`).
    """

    name = "lemon-costscaling"
    algorithm = "cost scaling"
    schema = _schema(COST_SCALING_MASS_BITS)
    parameters = defaults(schema)
    description = "LEMON cost scaling (pylmcf), dense graph, integer-quantised; certified on the real costs"

    def _cost_bits(self, bits, nodes):
        return max(8, min(bits, 58 - math.ceil(math.log2(16 * (nodes + 1)))))

    def _run(self, nodes, starts, ends, supply, costs, total_units):
        from pylmcf.pylmcf_cpp import lmcf_cost_scaling

        flows, pi = lmcf_cost_scaling(supply, starts.astype(np.int64), ends.astype(np.int64),
                                      np.full(len(starts), total_units, dtype=np.int64), costs,
                                      return_potentials=True)
        return flows, pi, {"algorithm": "cost scaling"}


# ---------------------------------------------------------------------------
# lemon-shortlist. Exact W on a growing shortlist of arcs with LEMON's network simplex as the inner solve.
#
# The loop of ``emd-shortlist`` (solvers/transport/shortlist.py: a kNN shortlist,
# an all-pairs check of the reduced costs ``C_ij - u_i - v_j``, violated arcs
# added, repeat), with ``pylmcf.Graph`` in place of POT's sparse ``ot.emd``.
#
# pylmcf warm-restarts a re-solve from the retained spanning-tree basis, but
# only on a graph of fixed arcs. So the graph is built on a *pool* of arcs (the
# first shortlist with ``pool`` times ``k`` nearest partners; after a rebuild, the
# ``pool * add_per_row`` arcs of smallest reduced cost of every row and column
# under the last potentials, found by the same all-pairs pass): arcs of the pool
# not yet on the shortlist are *closed* by a cost of ``2**60`` (dearer than any
# path of real arcs, whose integer costs are below ``2**cost_bits``, so a closed
# arc never carries flow at an optimum of a feasible open graph); adding an arc
# of the pool gives it its real cost, and the re-solve continues from the
# previous basis (pylmcf's ``costs_changed`` path: potentials recomputed on the
# old tree, primal simplex from there). A violated arc outside the pool rebuilds
# the graph on the pool plus those candidates (a cold solve; ``info["rebuilds"]``).
# ``warm_start = False`` (the default) rebuilds the graph on the shortlist every
# round, a cold solve: measured faster than the warm pool graph on uniform clouds
# of 3000 and 10^4 points and DOTmark 64^2 (``benchmarks/bench_lemon.py
# shortlist``, results/transport/bench_lemon.txt: the pool graph is several times
# the shortlist, most violated arcs fall outside it, and a warm re-solve of the
# pool is not faster than a cold solve of the shortlist).
#
# Costs and masses are quantised as for the dense solvers above; the certificate (base class) decides
# "optimal".

#: The cost of a closed arc of the pool (the comment above); real integer costs stay below 2**cost_bits <= 2**44.
CLOSED_COST = 2**60
#: Certify (and stop if the gap is closed) once the worst violation is within this factor of the tolerance.
CERTIFY_RATIO = 1e5


def _union(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return sorted_unique(np.concatenate([a, b]))


def _candidates(p, u, v, per_row: int) -> np.ndarray:
    """Keys of the ``per_row`` arcs of smallest reduced cost of every row and column (one all-pairs pass)."""
    from otbench.transport.certificate import reduced_cost_violations

    r, c, _ = reduced_cost_violations(p, u, v, -1e300, per_row=per_row)  # (every pair qualifies)
    return sorted_unique(r * p.m + c)


class _PoolGraph:
    """A ``pylmcf.Graph`` on the arcs ``pool`` (sorted keys), of which only ``open_keys`` have their real cost."""

    def __init__(self, p, pool, open_keys, K, supply, units):
        import pylmcf

        self.p, self.pool, self.K = p, pool, K
        i, j = np.divmod(pool, p.m)
        self.starts, self.ends = i.astype(np.int32), (j + p.n).astype(np.int32)
        self.real = np.rint(p.pair_cost(i, j) * K).astype(np.int64)
        self.costs = np.full(len(pool), CLOSED_COST, np.int64)
        self.graph = pylmcf.Graph(p.n + p.m, self.starts, self.ends)
        self.graph.set_node_supply(supply)
        self.graph.set_edge_capacities(np.full(len(pool), units, np.int64))
        self.open(open_keys)

    def open(self, keys: np.ndarray) -> None:
        at = np.searchsorted(self.pool, keys)
        self.costs[at] = self.real[at]
        self.graph.set_edge_costs(self.costs)

    def solve(self):
        self.graph.solve()
        return self.graph.result(), self.graph.potentials()


class Shortlist(TransportSolver):
    """Exact W by LEMON's network simplex on a kNN shortlist grown by all-pairs dual checks (the comment above)."""

    name = "lemon-shortlist"
    requirements = ("pylmcf", "scipy")
    exact = True
    costs = COSTS  # kNN shortlists and reduced costs of the problem's cost (W1 or W2²)
    schema = {
        "k": Param(20, "int", "nearest partners per point in the first shortlist", low=1, high=10**6),
        "pool": Param(3, "int", "the warm graph holds pool * k nearest partners, then pool * add_per_row arcs of "
                      "smallest reduced cost per row and column", low=1, high=1000),
        "add_per_row": Param(20, "int", "violated arcs of smallest reduced cost checked per row and column",
                             low=1, high=10**6),
        "max_rounds": Param(100, "int", "sparse solves at most", low=1, high=10**6),
        "tol": Param(1e-12, "float", "reduced-cost tolerance of the all-pairs check, relative to the cost scale",
                     low=0, high=1, open_high=True),
        "max_full_arcs": Param(20_000_000, "int", "arcs of heavy points' full rows at most", low=1, high=2**62),
        "cost_bits": Param(40, "int", "costs are rounded to integers of at most 2**cost_bits", low=8, high=44),
        "mass_bits": Param(60, "int", "masses are rounded to integers summing to 2**mass_bits", low=16, high=61),
        "warm_start": Param(False, "bool", "continue each round from the previous basis on a pool graph (measured "
                            "slower than rebuilding: results/transport/bench_lemon.txt)"),
        "keep_plan": Param(True, "bool", "return the plan (False: only the value, bounds and potentials)"),
        "time_limit": Param(None, "float", "seconds after which no new round starts", low=0, open_low=True,
                             none=True),
    }
    parameters = defaults(schema)
    description = "LEMON network simplex (pylmcf) on a kNN shortlist + all-pairs dual check (warm_start: on a pool graph)"

    def fits(self, problem, memory_bytes=DEFAULT_MEMORY_BYTES):
        arcs = 2 * self.params["pool"] * (self.params["k"] + 2) * (problem.n + problem.m)
        return within_memory(200 * arcs + 8 * 2**20 * 8, memory_bytes, "pool graph needs about")

    def _solve(self, problem, par, clock):
        from otbench.transport.certificate import certify, reduced_cost_violations

        n, m, total, scale = problem.n, problem.m, problem.total, problem.cost_scale
        k, max_full, warm = int(par["k"]), int(par["max_full_arcs"]), bool(par["warm_start"])
        mass_bits = int(par["mass_bits"])
        K = float(2 ** int(par["cost_bits"])) / scale  # cost_scale (diameter ** power) bounds every cost
        ia, ib = integer_masses(problem.a, mass_bits), integer_masses(problem.b, mass_bits)
        supply = np.concatenate([ia, -ib])
        units = 1 << mass_bits
        # (the first shortlist's north-west-corner plan is on the real masses; LEMON solves the integer ones)
        open_keys = _union(initial_arcs(problem, k, max_full), np.concatenate(base_arcs(problem, masses=(ia, ib))))
        pool = _union(open_keys, initial_arcs(problem, k * int(par["pool"]), max_full)) if warm else open_keys
        graph = _PoolGraph(problem, pool, open_keys, K, supply, units)
        tol = float(par["tol"]) * scale
        reserve = int(par["add_per_row"]) * int(par["pool"])
        rounds, rebuilds, added, times = 0, 0, [], []
        while True:
            rounds += 1
            t0 = clock.seconds()
            flows, pi = graph.solve()
            u, v = potentials_from_lemon(pi, n, K)
            t1 = clock.seconds()
            vr, vc, worst = reduced_cost_violations(problem, u, v, tol, per_row=int(par["add_per_row"]))
            new = sorted_unique(vr * m + vc)
            new = new[~np.isin(new, open_keys, assume_unique=True)]
            added.append(int(len(new)))
            times.append((round(t1 - t0, 4), round(clock.seconds() - t1, 4)))
            over = par["time_limit"] is not None and clock.seconds() > float(par["time_limit"])
            if len(new) == 0 or rounds >= int(par["max_rounds"]) or over:
                break
            if -worst <= CERTIFY_RATIO * OPTIMAL_RTOL / 2 * scale:
                plan = flows_to_plan(graph.starts, graph.ends, flows, n, m, mass_bits, total)
                cert = certify(problem, plan, (None, v))
                if cert.upper - cert.lower <= OPTIMAL_RTOL / 2 * max(cert.lower, 0.0):
                    break
            open_keys = _union(open_keys, new)
            if warm and np.isin(new, pool, assume_unique=True).all():
                graph.open(new)
            else:
                rebuilds += 1
                pool = _union(_union(pool, new), _candidates(problem, u, v, reserve)) if warm else open_keys
                graph = _PoolGraph(problem, pool, open_keys, K, supply, units)
        plan = flows_to_plan(graph.starts, graph.ends, flows, n, m, mass_bits, total)
        info = {"rounds": rounds, "rebuilds": rebuilds, "arcs": int(len(open_keys)), "pool": int(len(pool)),
                "added": added, "round_seconds": times, "warm_starts": graph.graph.warm_start_count(),
                "cold_starts": graph.graph.cold_start_count(), "polished": False}
        timed = par["time_limit"] is not None and clock.seconds() > float(par["time_limit"])
        left = added[-1] > 0
        msg = (f"rounds stopped with {added[-1]} new violated arcs left (certified interval either way)" if left
               else f"all-pairs dual check after {rounds} round(s)")
        bound = a_priori_gap(n, m, total, scale, mass_bits, int(par["cost_bits"]))
        info["a_priori_gap"] = bound
        if bound > 0.25 * OPTIMAL_RTOL * float((plan.data * problem.pair_cost(plan.row, plan.col)).sum()) \
                and not timed:
            polished, pots, warning = _polish_on_arcs(problem, open_keys, (u, v))
            if warning is None:
                plan, (u, v) = polished, pots
                info["polished"] = True
                msg += ", polished by ot.emd on the shortlist"
            else:  # (stopped short of the optimum on the arcs: its plan may cost more than LEMON's)
                info["polish_stopped"] = str(warning)
                msg += f", ot.emd's polish on the shortlist stopped ({warning}): LEMON's answer kept"
        return Answer(plan=plan, potentials=(u, v), open_status="timeout" if timed else "approximate", message=msg,
                      iterations=rounds, info=info)


def _polish_on_arcs(problem, keys: np.ndarray, warm):
    """POT's float network simplex on the real costs of the arcs ``keys``
    (:func:`otbench.transport.arcs.sparse_emd`, at cost scale 1 and total 1, POT's default iteration
    limit as the dense polish), started from LEMON's potentials ``warm = (u, v)`` (the problem's units) where
    this POT's sparse simplex takes a warm start: ``(plan, (u, v), warning)`` in the problem's units,
    ``warning`` ``None`` when the simplex reached the optimum on the arcs.

    Where the quantisation's a priori error exceeds the tolerance of the plan's cost (W near 0, e.g. equal
    measures whose masses do not split evenly into ``2**mass_bits`` units), LEMON's integer plan moves a unit
    of mass here and there; the float simplex on the same arcs does not. Cold, the iteration limit stops it
    short of the optimum on large shortlists (uniform clouds of 3*10^4 points: W 17.09 against 12.35); from
    LEMON's potentials it starts next to the optimum. The certificate decides either way.
    """
    import scipy.sparse as sp

    sub = problem.normalized()
    s = problem.cost_scale
    start = tuple(np.asarray(w, float) / s for w in warm)
    G, u, v, log = sparse_emd(sub, keys, POLISH_MAX_ITER, start)
    return sp.coo_array(G) * problem.total, (u * s, v * s), log.get("warning")

SOLVERS = [Simplex, CostScaling, Shortlist]
