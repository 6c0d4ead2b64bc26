"""The whole paper scenario with each exact per-step solver, against greedy.

For every solver: wall time of the run, T, and whether every position and every
final weight equals the greedy run's — or the first step where they diverge
and what the two plans were there. Prints a table and writes it as CSV.

Run:  python benchmarks/bench_solvers_explore.py [--seed 0] [--solvers a,b] [--out results/solvers_explore.csv]
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np
import pandas as pd

import otbench
from otbench.registry import list_solvers

DEFAULT = ("highs", "highs-direct", "clarabel", "cvxpy-clarabel")


def first_divergence(a: otbench.ExplorationResult, b: otbench.ExplorationResult) -> str:
    """The first (step, agent) where two runs' positions differ, or "" if none."""
    sa, sb = a.steps, b.steps
    n = min(len(sa["x"]), len(sb["x"]))
    for c in ("step", "agent", "x", "y"):
        diff = np.flatnonzero(sa[c][:n] != sb[c][:n])
        if diff.size:
            i = int(diff[0])
            return f"step {int(sa['step'][i])}, agent {int(sa['agent'][i])} ({c} differs)"
    if len(sa["x"]) != len(sb["x"]):
        return f"after row {n}: run lengths differ"
    if not np.array_equal(a.final_weights, b.final_weights):
        return "final weights differ"
    return ""


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--seed", type=int, default=0, help="sample draw (default 0: a long run, T = 2295, 5359 agent-steps)")
    p.add_argument("--solvers", default=",".join(DEFAULT))
    p.add_argument("--out", type=Path, default=Path("results/solvers_explore.csv"))
    args = p.parse_args()
    sc = otbench.paper_scenario().replace(seed=args.seed)
    available = {i.name for i in list_solvers() if i.available}
    print(f"machine: {platform.platform()}; paper preset, seed {args.seed}")
    ref = otbench.explore(sc)
    rows = [{"solver": "greedy", "T": ref.T, "agent_steps": sum(ref.steps_per_agent), "status": ref.status,
             "wall_seconds": ref.timings["wall_seconds"], "identical_to_greedy": True, "first_divergence": ""}]
    for name in args.solvers.split(","):
        if name not in available:
            rows.append({"solver": name, "status": "unavailable"})
            continue
        t0 = time.perf_counter()
        r = otbench.explore(sc, solver=name)
        wall = time.perf_counter() - t0
        div = first_divergence(ref, r)
        rows.append({"solver": name, "T": r.T, "agent_steps": sum(r.steps_per_agent), "status": r.status,
                     "wall_seconds": wall, "identical_to_greedy": div == "", "first_divergence": div})
        print(rows[-1], flush=True)
    df = pd.DataFrame(rows)
    df.insert(0, "seed", args.seed)
    df["seconds_per_agent_step"] = df["wall_seconds"] / df["agent_steps"]
    print(df.to_string(index=False))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(args.out, index=False)


if __name__ == "__main__":
    main()
