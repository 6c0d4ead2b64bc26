"""The README's 100-seed Theorem 1 figures from a bound-trace sweep's results table.

Usage: python benchmarks/bound_trace_sweep_stats.py results/bound_trace_100/results.parquet
(after `otbench sweep sweeps/bound_trace_100.toml --out DIR` and `otbench sweep summarize DIR`; the same
for sweeps/bound_trace_100_literal.toml, whose rows also hold the systematic sample `literal_grid_*`).
"""

import sys

import pandas as pd

f = pd.read_parquet(sys.argv[1])
d = f[f.status == "done"]
print("tasks", len(f), "done", len(d), "failed", (f.status != "done").sum())
lit_steps, lit_v = d.literal_steps.sum(), d.literal_violations.sum()
print("runs with a literal violation", int((d.literal_violations > 0).sum()), "of", len(d))
print("runs with contact", int(d.first_contact.notna().sum()))
print("sampled literal agent-rows", int(lit_steps), "violating", int(lit_v), "share", round(lit_v / lit_steps, 4))
if "literal_grid_steps" in d:
    g_steps, g_v = d.literal_grid_steps.sum(), d.literal_grid_violations.sum()
    per_run = d.literal_grid_violations / d.literal_grid_steps
    print("grid agent-rows (steps divisible by every; a systematic sample)", int(g_steps), "violating", int(g_v),
          "share", round(g_v / g_steps, 4), "per-run share median", round(per_run.median(), 3),
          "range", round(per_run.min(), 3), round(per_run.max(), 3))
print("largest excess", round(d.literal_max_excess.max(), 1), "agents failing distribution",
      d.literal_agents_failing.value_counts().to_dict())
print("first violation step median", d.literal_first_violation.median(), "first contact median", d.first_contact.median())
short = d[d["T"] < 1.5 * 3000 / 3]
long_ = d[d["T"] >= 1500]
print("short runs (T < 1500)", len(short), "literal viol share", round(short.literal_violations.sum() / max(1, short.literal_steps.sum()), 3),
      "long", len(long_), round(long_.literal_violations.sum() / max(1, long_.literal_steps.sum()), 3))
for r in ("assumption1", "empirical"):
    med, mx = d[f"team_{r}_ratio_median"].dropna(), d[f"team_{r}_ratio_max"].dropna()
    if len(med) == 0:
        print(r, "not traced")
        continue
    print(r, "median of run medians", round(med.median(), 3), "range", round(med.min(), 3), round(med.max(), 3),
          "max over runs", round(mx.max(), 3), "violations", int(d[f"team_{r}_violations"].sum()))
print("exact solves per run median", d.exact_solves.median(), "rows", d.rows.median(), "wall s median",
      round(d.wall_seconds.median(), 1), "sum", round(d.wall_seconds.sum()))
