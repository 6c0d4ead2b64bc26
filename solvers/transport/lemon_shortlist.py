"""Exact W on a growing shortlist of arcs with LEMON's network simplex as the inner solve, warm between rounds.

The loop of ``emd-shortlist`` (solvers/transport/shortlist.py: a kNN shortlist,
an all-pairs check of the reduced costs ``C_ij - u_i - v_j``, violated arcs
added, repeat), with ``pylmcf.Graph`` in place of POT's sparse ``ot.emd``.

pylmcf warm-restarts a re-solve from the retained spanning-tree basis, but
only on a graph of fixed arcs. So the graph is built on a *pool* of arcs (the
first shortlist with ``pool`` times ``k`` nearest partners; after a rebuild, the
``pool * add_per_row`` arcs of smallest reduced cost of every row and column
under the last potentials, found by the same all-pairs pass): arcs of the pool
not yet on the shortlist are *closed* by a cost of ``2**60`` (dearer than any
path of real arcs, whose integer costs are below ``2**cost_bits``, so a closed
arc never carries flow at an optimum of a feasible open graph); adding an arc
of the pool gives it its real cost, and the re-solve continues from the
previous basis (pylmcf's ``costs_changed`` path: potentials recomputed on the
old tree, primal simplex from there). A violated arc outside the pool rebuilds
the graph on the pool plus those candidates (a cold solve; ``info["rebuilds"]``).
``warm_start = False`` (the default) rebuilds the graph on the shortlist every
round, a cold solve: measured faster than the warm pool graph on uniform clouds
of 3000 and 10^4 points and DOTmark 64^2 (``benchmarks/bench_lemon.py
shortlist``, results/transport/bench_lemon.txt: the pool graph is several times
the shortlist, most violated arcs fall outside it, and a warm re-solve of the
pool is not faster than a cold solve of the shortlist).

Costs and masses are quantised as in solvers/transport/lemon.py (the sibling
file's public functions); the certificate (base class) decides "optimal".
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np

from otbench.plugin import Param, defaults
from otbench.transport.base import DEFAULT_MEMORY_BYTES, Answer, TransportSolver, within_memory
from otbench.transport.problem import COSTS, pair_costs
from otbench.transport.result import OPTIMAL_RTOL

#: The cost of a closed arc of the pool (module docstring); real integer costs stay below 2**cost_bits <= 2**44.
CLOSED_COST = 2**60
#: Certify (and stop if the gap is closed) once the worst violation is within this factor of the tolerance.
CERTIFY_RATIO = 1e5


def _sibling(stem: str):
    """The module of ``<stem>.py`` beside this file (as the registry loaded it, or loaded here once)."""
    path = Path(__file__).with_name(f"{stem}.py")
    for mod in list(sys.modules.values()):
        if getattr(mod, "__file__", None) and Path(mod.__file__) == path:
            return mod
    name = f"_otbench_lemon_sibling_{stem}"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def _unique(keys: np.ndarray) -> np.ndarray:
    """Sorted distinct integer keys by one sort (numpy 2.4's hash-based ``np.unique`` measured 20-70x slower
    here, as shortlist.py notes)."""
    s = np.sort(keys)
    return s[np.concatenate([[True], s[1:] != s[:-1]])] if len(s) else s


def _union(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return _unique(np.concatenate([a, b]))


def _arc_costs(p, keys: np.ndarray) -> np.ndarray:
    """Real costs of the arcs ``keys = i * m + j`` (the problem's one cost formula)."""
    i, j = np.divmod(keys, p.m)
    return pair_costs(p.x[i, 0] - p.y[j, 0], p.x[i, 1] - p.y[j, 1], p.power)


def _candidates(p, u, v, per_row: int) -> np.ndarray:
    """Keys of the ``per_row`` arcs of smallest reduced cost of every row and column (one all-pairs pass)."""
    from otbench.transport.certificate import reduced_cost_violations

    r, c, _ = reduced_cost_violations(p, u, v, -1e300, per_row=per_row)  # (every pair qualifies)
    return _unique(r * p.m + c)


class _PoolGraph:
    """A ``pylmcf.Graph`` on the arcs ``pool`` (sorted keys), of which only ``open_keys`` have their real cost."""

    def __init__(self, p, pool, open_keys, K, supply, units):
        import pylmcf

        self.p, self.pool, self.K = p, pool, K
        i, j = np.divmod(pool, p.m)
        self.starts, self.ends = i.astype(np.int32), (j + p.n).astype(np.int32)
        self.real = np.rint(_arc_costs(p, pool) * K).astype(np.int64)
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


class Solver(TransportSolver):
    """Exact W by LEMON's network simplex on a kNN shortlist grown by all-pairs dual checks (module docstring)."""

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
    description = "LEMON network simplex (pylmcf) on a kNN shortlist + all-pairs dual check, warm between rounds"

    def fits(self, problem, memory_bytes=DEFAULT_MEMORY_BYTES):
        arcs = 2 * self.params["pool"] * (self.params["k"] + 2) * (problem.n + problem.m)
        return within_memory(200 * arcs + 8 * 2**20 * 8, memory_bytes, "pool graph needs about")

    def _solve(self, problem, par, clock):
        from otbench.transport.certificate import certify, reduced_cost_violations

        sl, lem = _sibling("shortlist"), _sibling("lemon")
        n, m, total, scale = problem.n, problem.m, problem.total, problem.cost_scale
        k, max_full, warm = int(par["k"]), int(par["max_full_arcs"]), bool(par["warm_start"])
        mass_bits = int(par["mass_bits"])
        K = float(2 ** int(par["cost_bits"])) / scale  # cost_scale (diameter ** power) bounds every cost
        supply = np.concatenate([lem.integer_masses(problem.a, mass_bits), -lem.integer_masses(problem.b, mass_bits)])
        units = 1 << mass_bits
        open_keys = sl.initial_arcs(problem, k, max_full)
        pool = _union(open_keys, sl.initial_arcs(problem, k * int(par["pool"]), max_full)) if warm else open_keys
        graph = _PoolGraph(problem, pool, open_keys, K, supply, units)
        tol = float(par["tol"]) * scale
        reserve = int(par["add_per_row"]) * int(par["pool"])
        rounds, rebuilds, added, times = 0, 0, [], []
        while True:
            rounds += 1
            t0 = clock.seconds()
            flows, pi = graph.solve()
            u, v = lem.potentials_from_lemon(pi, n, K)
            t1 = clock.seconds()
            vr, vc, worst = reduced_cost_violations(problem, u, v, tol, per_row=int(par["add_per_row"]))
            new = _unique(vr * m + vc)
            new = new[~np.isin(new, open_keys, assume_unique=True)]
            added.append(int(len(new)))
            times.append((round(t1 - t0, 4), round(clock.seconds() - t1, 4)))
            over = par["time_limit"] is not None and clock.seconds() > float(par["time_limit"])
            if len(new) == 0 or rounds >= int(par["max_rounds"]) or over:
                break
            if -worst <= CERTIFY_RATIO * OPTIMAL_RTOL / 2 * scale:
                plan = lem.flows_to_plan(graph.starts, graph.ends, flows, n, m, mass_bits, total)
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
        plan = lem.flows_to_plan(graph.starts, graph.ends, flows, n, m, mass_bits, total)
        info = {"rounds": rounds, "rebuilds": rebuilds, "arcs": int(len(open_keys)), "pool": int(len(pool)),
                "added": added, "round_seconds": times, "warm_starts": graph.graph.warm_start_count(),
                "cold_starts": graph.graph.cold_start_count()}
        timed = par["time_limit"] is not None and clock.seconds() > float(par["time_limit"])
        left = added[-1] > 0
        msg = (f"rounds stopped with {added[-1]} new violated arcs left (certified interval either way)" if left
               else f"all-pairs dual check after {rounds} round(s)")
        return Answer(plan=plan, potentials=(u, v), open_status="timeout" if timed else "approximate", message=msg,
                      iterations=rounds, info=info)
