"""Computation per agent-step of every registered strategy on the paper's full-size map (N = 1600, M = 3000).

Not a test: a script that runs each strategy on each seed (the same map for every strategy), on every
speed path it declares (the paper's: indexed, compiled, reference; the baselines': reference, compiled), and
prints the median over seeds of the exploration loop's wall time per agent-step (kernel compilation
excluded: ``timings["wall_seconds"]``), with T and the agent-steps taken. Pin it to one core::

    taskset -c 1 python benchmarks/bench_strategies.py --seeds 0-4 --csv results/compare/step_cost.csv

The time per agent-step includes the engine's bookkeeping (contact, the LP 7 hand-out, W_UB), which
every strategy pays alike.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys

import otbench
from otbench.engine import get_strategy, list_strategies


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", default="0-4", help="LO-HI (inclusive)")
    p.add_argument("--csv", help="write the rows here")
    args = p.parse_args(argv)
    lo, _, hi = args.seeds.partition("-")
    seeds = range(int(lo), int(hi or lo) + 1)
    sc = otbench.paper_scenario()
    rows = []
    for name in list_strategies():
        for path in get_strategy(name).paths:  # (every path the strategy declares; all give the same run)
            per, Ts, steps = [], [], []
            for seed in seeds:
                s = sc.replace(seed=seed)
                Y = otbench.draw_samples(s)
                otbench.explore(s.replace(M=20), Y[:], strategy=name, path=path)  # (warm-up: kernels, caches)
                r = otbench.explore(s, Y, strategy=name, path=path)
                n = int((r.steps["step"] >= 1).sum())
                per.append(1e6 * r.timings["wall_seconds"] / n)
                Ts.append(r.T)
                steps.append(n)
            rows.append((name, path, len(per), statistics.median(per), min(per), max(per),
                         statistics.median(Ts), statistics.median(steps)))
            print(f"{name:12s} {path:9s} seeds {len(per)}  us/agent-step median {rows[-1][3]:8.1f} "
                  f"(min {rows[-1][4]:.1f}, max {rows[-1][5]:.1f})  T median {rows[-1][6]:g}", flush=True)
    print(f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}, "
          f"affinity {sorted(os.sched_getaffinity(0))}, numba disabled: {bool(os.environ.get('OTBENCH_DISABLE_NUMBA'))}")
    if args.csv:
        with open(args.csv, "w", encoding="utf-8") as fh:
            fh.write("strategy,path,seeds,us_per_agent_step_median,us_min,us_max,T_median,agent_steps_median\n")
            for r in rows:
                fh.write(",".join(str(v) for v in r) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
