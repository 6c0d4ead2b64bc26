"""Benchmark: how the engine's per-step cost grows with N, and a large scenario end to end.

Not a test: a script that prints medians over repeats (after a warm-up run
that also pays any JIT compile), with the machine. Pin it to one core::

    taskset -c 0 python benchmarks/bench_scale.py            # the full set (a few minutes)
    taskset -c 0 python benchmarks/bench_scale.py --quick    # small sizes

1. Time per agent-step against N = 10^3 ... 10^5 (log-spaced) on the
   ``large`` family (the paper's map, ten agents, M = N so that a step empties
   about one sample): the indexed path (built-in greedy, default
   ``w_ub_every``), the same with W_UB at every step, and the compiled path
   that keeps all N distances (what a watched run or another solver costs).
   The slope of log(time per agent-step) on log(N) is the empirical exponent.
2. The ``large`` preset itself (N = M = 100,000, ten agents), wall per run;
   target under 60 s on one core. Also the same map with communication off
   (every agent covers the map alone: the most agent-steps).
3. Identity of the indexed run (T, goals, positions, hand-outs, final
   weights) with the compiled path at each N up to ``--check-upto`` (default
   31,623, where the compiled path is also timed; it is the O(N)-per-step one).

Planner time against h is in ``benchmarks/bench_planner.py``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time

import numpy as np

import otbench
from otbench.scenario import large_scenario

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from bench_engine import machine  # noqa: E402


def run(sc, samples, repeats, **kw):
    """Median wall seconds of ``explore`` over ``repeats`` runs, and the last result."""
    walls = []
    for _ in range(repeats):
        t = time.perf_counter()
        res = otbench.explore(sc, samples, **kw)
        walls.append(time.perf_counter() - t)
    return statistics.median(walls), min(walls), max(walls), res


def slope(ns, ts) -> float:
    """Least-squares slope of log(t) on log(n)."""
    return float(np.polyfit(np.log(ns), np.log(ts), 1)[0])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="N up to 10^4, one repeat, no large preset")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--check-upto", type=int, default=31_623)
    args = ap.parse_args(argv)
    sizes = [1000, 3162, 10_000] if args.quick else [1000, 3162, 10_000, 31_623, 100_000]
    reps = 1 if args.quick else args.repeats

    print("machine")
    for k, v in machine().items():
        print(f"  {k:16s} {v}")
    otbench.explore(otbench.paper_scenario().replace(M=200))  # warm-up: kernels compiled / loaded
    otbench.explore(otbench.paper_scenario().replace(M=200), observers=[lambda s: None])

    print("\n1. time per agent-step against N (large family: 10 agents, M = N; medians of", reps, "runs)")
    print(f"{'N':>8} {'T':>7} {'agent-steps':>11} {'indexed':>10} {'+W_UB each':>11} {'all dists':>10}  identical")
    rows = []
    for n in sizes:
        sc = large_scenario().replace(N=n, M=n)
        Y = otbench.draw_samples(sc)
        med, _, _, res = run(sc, Y, reps)
        steps = sum(res.steps_per_agent)
        med1, _, _, _ = run(sc, Y, reps, w_ub_every=1)
        medc, resc = math.nan, None
        if n <= args.check_upto:  # (the O(N)-per-step path: 100,000 x 100,000 takes minutes)
            medc, _, _, resc = run(sc, Y, 1 if n > 10_000 else reps, observers=[lambda s: None])
        same = "-"
        if resc is not None:
            same = "yes" if (res.T == resc.T and np.array_equal(res.final_weights, resc.final_weights)
                             and all(np.array_equal(res.steps[c], resc.steps[c]) for c in ("x", "y", "goal", "handed_units"))) else "NO"
        rows.append((n, med / steps, med1 / steps, medc / steps))
        print(f"{n:>8} {res.T:>7} {steps:>11} {med / steps * 1e6:>8.2f}us {med1 / steps * 1e6:>9.2f}us "
              f"{medc / steps * 1e6:>8.2f}us  {same}", flush=True)
    ns = [r[0] for r in rows]
    full = [r for r in rows if not math.isnan(r[3])]
    print(f"fitted slope of log(time per agent-step) on log(N): indexed {slope(ns, [r[1] for r in rows]):.3f}, "
          f"W_UB every step {slope(ns, [r[2] for r in rows]):.3f}, all distances "
          f"{slope([r[0] for r in full], [r[3] for r in full]):.3f} (N <= {full[-1][0]})")

    if not args.quick:
        print("\n2. the large preset: N = M = 100,000, ten agents (one core)")
        sc = large_scenario()
        Y = otbench.draw_samples(sc)
        med, lo, hi, res = run(sc, Y, reps)
        steps = sum(res.steps_per_agent)
        print(f"  relay (default) : T = {res.T}, agent-steps {steps}, contact events {len(res.contacts)}, "
              f"wall median {med:.2f} s (min {lo:.2f}, max {hi:.2f}), {med / steps * 1e6:.2f} us per agent-step")
        print("  stages (s):", {k[:-8]: round(v, 2) for k, v in res.timings.items() if k.endswith("_seconds")})
        verdict = "meets" if med < 60 else "MISSES"
        print(f"  target          : under 60 s: {verdict}")
        med, lo, hi, res = run(sc.replace(comm="off"), Y, 1)
        steps = sum(res.steps_per_agent)
        print(f"  comm off        : T = {res.T}, agent-steps {steps}, wall {med:.2f} s, "
              f"{med / steps * 1e6:.2f} us per agent-step")
    return 0


if __name__ == "__main__":
    sys.exit(main())
