"""LEMON (pylmcf) against POT and the project's exact solvers: cold solves, warm restarts, memory.

Three parts, each printing one table (the raw output is committed as results/transport/bench_lemon.txt)::

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python benchmarks/bench_lemon.py solvers
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python benchmarks/bench_lemon.py warm
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python benchmarks/bench_lemon.py shortlist
    python benchmarks/bench_lemon.py memory --n 3000 [--solver emd]   (one solve per process: its peak RSS)

``solvers``: per instance (regenerated DOTmark at 32^2 and 64^2, uniform clouds of 1000 and 3000
points, the bench's generators), the median wall time of 3 runs of POT's ``ot.emd2`` on ``ot.dist``
(called directly, no certificate) and of the registry's solvers (``solve()`` with its certificate),
with each solver's status and certified relative gap; ``--cost euclidean`` (W1, default) or
``sqeuclidean`` (W2², POT's ``ot.dist`` metric of the same name).

``warm``: one target point moved at a time (5 consecutive moves, as between steps of a run), on
uniform clouds: pylmcf's ``Graph`` re-solved after ``set_edge_costs`` (warm restart from the retained
basis) against a cold LEMON solve of the same graph and a cold ``ot.emd2``; medians.

``shortlist``: ``emd-shortlist`` against ``lemon-shortlist`` (warm between rounds, and rebuilt cold) on
uniform clouds of 3000 and 10^4 points and DOTmark 64^2; medians of 3.
"""

from __future__ import annotations

import argparse
import resource
import statistics
import sys
import time

import numpy as np

SOLVERS = ("emd", "emd-shortlist", "lemon-simplex", "lemon-costscaling")
#: Cost scaling took 3.3-3.5 s at 1000 x 1000 against 0.5 s for the network simplex (measured while writing
#: this script): it runs only where one solve stays within seconds.
COST_SCALING_MAX_PAIRS = 1100**2


def _instances(classes_64, cost="euclidean"):
    """``(id, problem)`` of the instances of the ``solvers`` part, with ``cost``."""
    from otbench.bench.transport.families import DOTMARK_CLASSES, cloud_instance, dotmark_instance

    out = [dotmark_instance(c, 32) for c in DOTMARK_CLASSES]
    out += [dotmark_instance(c, 64) for c in classes_64]
    out += [cloud_instance("uniform", 1000), cloud_instance("uniform", 3000)]
    return [(inst.id, inst.problem.with_cost(cost)) for inst in out]


def _pot_dense(p):
    import ot

    C = ot.dist(np.asarray(p.x), np.asarray(p.y), metric=p.cost)  # "euclidean" or "sqeuclidean", as POT names them
    return float(ot.emd2(p.a, p.b, C, numItermax=100_000_000))


def _median(fn, reps):
    times, out = [], None
    for _ in range(reps):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def run_solvers(args) -> None:
    from otbench.registry import get_solver

    print(f"# part solvers ({args.cost}): median of {args.reps} wall times (s); gap = certified (upper - lower) / upper")
    print(f"{'instance':34s} {'n':>5s} {'m':>5s} {'solver':18s} {'seconds':>8s} {'status':9s} {'gap':>9s} "
          f"{'value':>20s} {'vs_ot.emd2':>10s}")
    for ident, p in _instances(args.classes_64, args.cost):
        t_pot, w_pot = _median(lambda: _pot_dense(p), args.reps)
        print(f"{ident:34s} {p.n:5d} {p.m:5d} {'ot.emd2 (direct)':18s} {t_pot:8.3f} {'-':9s} {'-':>9s} "
              f"{w_pot:20.14g} {1.0:10.2f}", flush=True)
        for name in SOLVERS:
            if name == "lemon-costscaling" and p.n * p.m > COST_SCALING_MAX_PAIRS:
                continue
            solver = get_solver(name)
            t, r = _median(lambda: solver.solve(p), args.reps)
            gap = (r.upper - r.lower) / r.upper if r.upper > 0 else 0.0
            print(f"{ident:34s} {p.n:5d} {p.m:5d} {name:18s} {t:8.3f} {r.status:9s} {gap:9.1e} "
                  f"{r.value:20.14g} {t / t_pot:10.2f}", flush=True)


def _graph(n, m, C, K, mass_bits=60):
    import pylmcf

    from otbench.transport.problem import TransportProblem  # noqa: F401  (the same quantisation as the solver)

    starts = np.repeat(np.arange(n, dtype=np.int32), m)
    ends = np.tile(np.arange(n, n + m, dtype=np.int32), n)
    unit = (1 << mass_bits)
    sup = np.concatenate([np.full(n, unit // n, np.int64), -np.full(m, unit // m, np.int64)])
    sup[0] += unit - (unit // n) * n
    sup[n] -= unit - (unit // m) * m
    G = pylmcf.Graph(n + m, starts, ends)
    G.set_node_supply(sup)
    G.set_edge_capacities(np.full(n * m, unit, np.int64))
    G.set_edge_costs(np.rint(C * K).astype(np.int64).ravel())
    return G, starts, ends, sup


def run_warm(args) -> None:
    import ot
    from pylmcf.pylmcf_cpp import lmcf

    print(f"# part warm: uniform clouds in the unit square, one target point moved per step, {args.moves} steps; "
          "seconds per step, medians")
    print(f"{'n':>5s} {'warm_lemon':>10s} {'cold_lemon':>10s} {'cold_graph':>10s} {'ot.emd2':>8s} "
          f"{'cold/warm':>9s} {'emd2/warm':>9s} {'same_cost':>9s} counters(warm,cold,dual)")
    for n in args.sizes:
        rng = np.random.default_rng(0)
        x, y = rng.random((n, 2)), rng.random((n, 2))
        a = np.full(n, 1.0 / n)
        K = 2.0**40 / 1.5
        C = ot.dist(x, y, metric="euclidean")
        t0 = time.perf_counter()
        G, starts, ends, sup = _graph(n, n, C, K)
        build = time.perf_counter() - t0
        t0 = time.perf_counter()
        G.solve()
        first = time.perf_counter() - t0
        warm, cold, pot, same = [], [], [], True
        for _ in range(args.moves):
            y[rng.integers(n)] = rng.random(2)
            C = ot.dist(x, y, metric="euclidean")
            c = np.rint(C * K).astype(np.int64).ravel()
            t0 = time.perf_counter()
            G.set_edge_costs(c)
            G.solve()
            warm.append(time.perf_counter() - t0)
            fw = G.result()
            t0 = time.perf_counter()
            fc = lmcf(sup, starts.astype(np.int64), ends.astype(np.int64), np.full(n * n, 1 << 60, np.int64), c)
            cold.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            ot.emd2(a, a, C)
            pot.append(time.perf_counter() - t0)
            same &= int((fw.astype(object) * c.astype(object)).sum()) == int((fc.astype(object) * c.astype(object)).sum())
        w, cl, pe = (statistics.median(v) for v in (warm, cold, pot))
        print(f"{n:5d} {w:10.4f} {cl:10.4f} {first:10.4f} {pe:8.4f} {cl / w:9.2f} {pe / w:9.2f} {str(same):>9s} "
              f"({G.warm_start_count()},{G.cold_start_count()},{G.dual_repair_count()})  graph build {build:.3f} s",
              flush=True)


def run_shortlist(args) -> None:
    from otbench.bench.transport.families import cloud_instance, dotmark_instance
    from otbench.registry import get_solver

    runs = (("emd-shortlist", {}), ("lemon-shortlist", {"warm_start": True}), ("lemon-shortlist", {"warm_start": False}))
    print(f"# part shortlist: median of {args.reps} wall times (s) of solve() with its certificate; "
          "lemon-shortlist warm (pool graph) and cold (rebuilt each round)")
    print(f"{'instance':34s} {'solver':30s} {'seconds':>8s} {'status':9s} {'gap':>9s} {'rounds':>6s} "
          f"{'rebuilds':>8s} {'warm':>4s} {'vs_emd-shortlist':>16s}")
    insts = [cloud_instance("uniform", 3000), cloud_instance("uniform", 10_000)]
    insts += [dotmark_instance(c, 64) for c in args.classes_64]
    for inst in insts:
        p, base = inst.problem, None
        for name, kw in runs:
            solver = get_solver(name, **kw)
            t, r = _median(lambda: solver.solve(p, keep_plan=False), args.reps)
            base = t if base is None else base
            gap = (r.upper - r.lower) / r.upper if r.upper > 0 else 0.0
            label = name + "".join(f" {k}={v}" for k, v in kw.items())
            print(f"{inst.id:34s} {label:30s} {t:8.3f} {r.status:9s} {gap:9.1e} {r.info.get('rounds', 0):6d} "
                  f"{r.info.get('rebuilds', '-')!s:>8s} {r.info.get('warm_starts', '-')!s:>4s} {t / base:16.2f}",
                  flush=True)


def run_memory(args) -> None:
    from otbench.bench.transport.families import cloud_instance
    from otbench.registry import get_solver

    p = cloud_instance("uniform", args.n).problem
    get_solver(args.solver).solve(cloud_instance("uniform", 50).problem)  # imports and compiles first
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    r = get_solver(args.solver).solve(p, keep_plan=False)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    print(f"# part memory: {args.solver} uniform {args.n} x {args.n}: status {r.status}, peak RSS {peak / 2**20:.0f} MiB "
          f"(before the solve, after a 50-point warm-up, {before / 2**20:.0f} MiB): {(peak - before) / (p.n * p.m):.1f} B per pair")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("part", choices=["solvers", "warm", "shortlist", "memory"])
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--cost", default="euclidean", choices=["euclidean", "sqeuclidean"], help="solvers part: W1 or W2²")
    ap.add_argument("--classes-64", nargs="*", default=["WhiteNoise", "GRFsmooth", "CauchyDensity"])
    ap.add_argument("--sizes", type=int, nargs="*", default=[1000, 3000])
    ap.add_argument("--moves", type=int, default=5)
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--solver", default="lemon-simplex")
    args = ap.parse_args(argv)
    print(f"# python benchmarks/bench_lemon.py {' '.join(argv if argv is not None else sys.argv[1:])}")
    {"solvers": run_solvers, "warm": run_warm, "shortlist": run_shortlist, "memory": run_memory}[args.part](args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
