"""The shortlist's inner solve: POT's sparse network simplex against LEMON's, on the same arcs, one solve each.

``emd-shortlist`` solves each round on a shortlist of arcs with POT's sparse
network simplex (``otbench.transport.arcs.simplex_on_arcs``); issue 24 asks for
the fastest exact solver there. This script builds the first shortlist the
solver itself builds for each instance (``--init`` of each case below, the
problem normalised to total 1 and cost scale 1 as the solver does), then times
on exactly those arcs:

* ``pot cold``: POT's ``emd_c_sparse`` from its own start;
* ``pot warm``: the same from the start's potentials (``multilevel`` only: the other starts have none);
* ``lemon simplex``: ``pylmcf.Graph`` (LEMON's network simplex), costs ``rint(C * 2**40)``, masses
  ``integer_masses(., 60)`` as ``lemon-shortlist`` quantises them (graph building included);
* ``lemon cost scaling``: ``pylmcf``'s ``lmcf_cost_scaling`` on the same integers (cost bits capped as
  ``lemon-costscaling`` caps them).

Each line gives the seconds and the solve's cost on the real costs of the
arcs (the same optimum on the same arcs, to the quantisation). Cases: uniform
clouds (the bench's ``cloud_instance``) at 10^4 with the kNN first shortlist
(``init="knn"``) and at 10^4 and 3*10^4 with the multilevel one (the exact
rule's choice there), and a regenerated DOTmark 64^2 W1 pair, shared mass
removed, with the coarse-plan shortlist (``init="multiscale"``, the rule's choice), and the comparison's
W1 problem at M (``otbench.compare.metrics``: the random walk's and the lawnmower's merged trajectory on
seed 1 against the map's 1600 samples) with the shortlist ``w1_series`` starts from (``init="multiscale"``)::

    OMP_NUM_THREADS=1 taskset -c 1 python benchmarks/bench_inner_simplex.py
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np


class _Clock:
    def __init__(self):
        self.t0 = time.perf_counter()

    def seconds(self) -> float:
        return time.perf_counter() - self.t0


def _shortlist(p, init: str):
    """The first shortlist ``emd-shortlist`` builds on the normalised ``p`` and its warm potentials (or None)."""
    from otbench.registry import get_solver
    from otbench.transport.arcs import base_arcs, initial_arcs, sorted_unique

    solver = get_solver("emd-shortlist")
    mod = sys.modules[type(solver).__module__]
    par = dict(solver.params, init=init)
    cells = mod._init_cells(par)
    if init == "multilevel":
        keys, warm, _ = mod._multilevel_start(p, par, _Clock(), cells)
        return sorted_unique(np.concatenate([keys] + base_arcs(p))), warm
    ms = mod._auto_cells(cells, p) if init == "multiscale" else 0
    return initial_arcs(p, int(par["k"]), int(par["max_full_arcs"]), None, ms), None


def _lemon(p, i, j, c, scaling: bool) -> float:
    import pylmcf
    from pylmcf.pylmcf_cpp import lmcf_cost_scaling

    from otbench.transport.quantize import integer_masses

    mass_bits = 48 if scaling else 60
    bits = max(8, min(40, 58 - math.ceil(math.log2(16 * (p.n + p.m + 1))))) if scaling else 40
    ci = np.rint(c * (2.0**bits / p.cost_scale)).astype(np.int64)
    supply = np.concatenate([integer_masses(p.a, mass_bits), -integer_masses(p.b, mass_bits)])
    starts, ends = i.astype(np.int64), (j + p.n).astype(np.int64)
    if scaling:
        flows, _ = lmcf_cost_scaling(supply, starts, ends, np.full(len(i), 1 << mass_bits, np.int64), ci,
                                     return_potentials=True)
    else:
        g = pylmcf.Graph(p.n + p.m, starts.astype(np.int32), ends.astype(np.int32))
        g.set_node_supply(supply)
        g.set_edge_capacities(np.full(len(i), 1 << mass_bits, np.int64))
        g.set_edge_costs(ci)
        g.solve()
        flows = g.result()
    return float((flows * c).sum()) / 2.0**mass_bits


def _cases(which):
    from otbench.bench.transport.families import cloud_instance, dotmark_instance
    from otbench.transport.shared import SharedMass

    out = []
    if "knn" in which:
        out.append(("uniform 10^4, init knn", cloud_instance("uniform", 10_000).problem, "knn"))
    if "multilevel" in which:
        out.append(("uniform 10^4, init multilevel", cloud_instance("uniform", 10_000).problem, "multilevel"))
        out.append(("uniform 3*10^4, init multilevel", cloud_instance("uniform", 30_000).problem, "multilevel"))
    if "dotmark" in which:
        red = SharedMass(dotmark_instance("GRFsmooth", 64).problem).problem
        out.append((f"DOTmark GRFsmooth 64^2 W1, shared removed ({red.n}x{red.m}), init multiscale", red,
                    "multiscale"))
    if "compare" in which:
        import otbench
        from otbench.compare.metrics import _w1_problem, trajectory
        from otbench.engine.loop import explore
        from otbench.scenario import draw_samples

        sc = otbench.paper_scenario().replace(seed=1)
        Y = draw_samples(sc)
        for name in ("random-walk", "lawnmower"):
            _, P = trajectory(explore(sc, Y, strategy=name))
            q = _w1_problem(P, Y)
            out.append((f"the comparison's W1 at M, {name}, seed 1, init multiscale", q, "multiscale"))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", default="knn,multilevel,dotmark,compare")
    args = ap.parse_args(argv)
    from otbench.transport.arcs import simplex_on_arcs

    print("# " + " ".join(["python", "benchmarks/bench_inner_simplex.py", *(argv if argv is not None else sys.argv[1:])]))
    print(f"# {time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime())}; seconds of one solve on the same arcs; cost "
          "on the real costs of the arcs")
    for label, prob, init in _cases(args.cases.split(",")):
        p = prob.normalized()
        t0 = time.perf_counter()
        keys, warm = _shortlist(p, init)
        i, j = np.divmod(keys, p.m)
        c = p.pair_cost(i, j)
        print(f"{label}: {p.n} x {p.m}, {len(keys)} arcs (shortlist built in {time.perf_counter() - t0:.2f} s)",
              flush=True)
        runs = [("pot cold", lambda: simplex_on_arcs(p, keys, 10**9)[3])]
        if warm is not None:
            runs.append(("pot warm", lambda: simplex_on_arcs(p, keys, 10**9, warm)[3]))
        runs += [("lemon simplex", lambda: _lemon(p, i, j, c, False)),
                 ("lemon cost scaling", lambda: _lemon(p, i, j, c, True))]
        for name, fn in runs:
            t = time.perf_counter()
            cost = fn()
            print(f"  {name:<20} {time.perf_counter() - t:8.2f} s  cost {cost:.12g}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
