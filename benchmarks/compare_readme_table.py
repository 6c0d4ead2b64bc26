"""The README's comparison tables, printed from a saved ``otbench compare`` folder (no run, no solve).

Not a test: a script that reads ``runs.parquet`` and ``curves.parquet`` of a comparison folder and prints,
in markdown, (1) per strategy the mean [95 % Student-t CI] over seeds of the metrics at step M with the
median µs per agent-step, (2) the paired differences ``paper − strategy`` on the same seeds with the count of
seeds where the paper's method is better, and (3) W1 along the run (mean [CI]) at the grid steps, with
the early steps of ``curves_early.parquet`` when there is one (``benchmarks/compare_extend_curve.py``; it then
also draws ``w_curves_with_early.png``)::

    python benchmarks/compare_readme_table.py results/compare/paper_full_20_all --steps 250,500,1000,1500,2000,3000
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import pandas as pd

from otbench.compare.report import mean_ci

LOWER = {"w": True, "w2": True, "w_agent_mean": True, "ergodic": True, "coverage": False}
LABEL = {"w": "W1 team", "w2": "W2 team", "w_agent_mean": "W1 per agent (mean)", "ergodic": "ergodic metric",
         "coverage": "coverage (r = 50)", "T": "T"}
DIGITS = {"ergodic": 4, "coverage": 3, "T": 0}


def _cell(values, digits: int) -> str:
    m, lo, hi, n = mean_ci(values)
    if n == 0:
        return "–"
    return f"{m:.{digits}f}" if not math.isfinite(lo) or lo == hi else f"{m:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def summary(runs: pd.DataFrame) -> list[str]:
    cols = [c for c in LABEL if runs[c].notna().any()]
    out = ["| strategy | seeds | " + " | ".join(LABEL[c] for c in cols) + " | µs per agent-step (median) |",
           "|---|---|" + "---|" * (len(cols) + 1)]
    order = runs.groupby("strategy")["w"].mean().sort_values().index
    for name in order:
        g = runs[runs["strategy"] == name]
        cells = [_cell(g[c], DIGITS.get(c, 1)) for c in cols]
        out.append(f"| {name} | {len(g)} | " + " | ".join(cells) + f" | {g['us_per_agent_step'].median():.0f} |")
    return out


def paired(runs: pd.DataFrame, ref: str = "paper") -> list[str]:
    cols = [c for c in LOWER if runs[c].notna().any()]
    wide = {c: runs.pivot(index="seed", columns="strategy", values=c) for c in cols}
    out = ["| paper − strategy | " + " | ".join(f"Δ {LABEL[c]}" for c in cols) + " |", "|---|" + "---|" * len(cols)]
    for name in sorted(set(runs["strategy"]) - {ref}):
        cells = []
        for c in cols:
            d = (wide[c][ref] - wide[c][name]).dropna()
            better = int(((d < 0) if LOWER[c] else (d > 0)).sum())
            cells.append(f"{_cell(d, DIGITS.get(c, 1))}, paper better on {better}/{len(d)}")
        out.append(f"| {name} | " + " | ".join(cells) + " |")
    return out


def along(curves: pd.DataFrame, steps=None) -> list[str]:
    steps = sorted(curves["step"].unique()) if steps is None else sorted(steps)
    out = ["| strategy | " + " | ".join(f"t = {s}" for s in steps) + " |", "|---|" + "---|" * len(steps)]
    for name, g in curves.groupby("strategy"):
        out.append(f"| {name} | " + " | ".join(_cell(g[g["step"] == s]["w"], 1) for s in steps) + " |")
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folder", type=Path)
    p.add_argument("--steps", help="comma-separated grid steps for the W1-along-the-run table (default: all)")
    args = p.parse_args(argv)
    runs = pd.read_parquet(args.folder / "runs.parquet")
    curves = pd.read_parquet(args.folder / "curves.parquet")
    early = args.folder / "curves_early.parquet"
    if early.exists():  # (early steps added by benchmarks/compare_extend_curve.py, for the seeds it finished)
        extra = pd.read_parquet(early)
        curves = pd.concat([extra, curves[["strategy", "seed", "step", "w"]]], ignore_index=True)
        curves = curves.drop_duplicates(["strategy", "seed", "step"]).sort_values(["strategy", "seed", "step"])
        from otbench.compare.plots import save_w_curves
        from otbench.compare.report import band

        save_w_curves(band(curves, "w"), args.folder / "w_curves_with_early.png")
    seeds = sorted(runs["seed"].unique())
    print(f"From {args.folder}: {runs['strategy'].nunique()} strategies, seeds {seeds[0]}-{seeds[-1]} "
          f"({len(seeds)}); at step M; mean [95 % Student-t CI] over seeds.\n")
    print("\n".join(summary(runs)) + "\n")
    print("\n".join(paired(runs)) + "\n")
    steps = None if args.steps is None else [int(t) for t in args.steps.split(",")]
    if steps is not None and not set(steps) <= set(curves["step"]):
        raise SystemExit(f"--steps: {sorted(set(steps) - set(curves['step']))} not on the grid of {args.folder}")
    print("\n".join(along(curves, steps)) + "\n")
    solves = runs.groupby("strategy")[["metric_seconds", "exact_solves"]].median()
    print("Median per run of the metrics' time (exact W solves and the rest) and of the exact solves:\n")
    print("| strategy | metric seconds (median) | exact solves (median) |\n|---|---|---|")
    for name, r in solves.iterrows():
        print(f"| {name} | {r['metric_seconds']:.1f} | {r['exact_solves']:.0f} |")
    print(f"\nTotal metric seconds: {runs['metric_seconds'].sum():.0f}; exploration seconds: "
          f"{runs['run_seconds'].sum():.0f}; runs: {len(runs)}; W1 <= eps reached: "
          f"{int(np.isfinite(runs['time_to_eps']).sum())}/{len(runs)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
