"""The README's 100-seed Theorem 1 figures from a bound-trace sweep's results table.

Usage: python benchmarks/bound_trace_sweep_stats.py results/bound_trace_100/results.parquet
(after `otbench sweep sweeps/bound_trace_100.toml --out DIR` and `otbench sweep summarize DIR`; the same for
sweeps/bound_trace_100_literal.toml, whose rows also hold the systematic sample on the grid, `literal_grid_*`).
Prints `otbench.bound.statistics.sweep_statistics` of the table, one figure a line.
"""

import sys

import pandas as pd

from otbench.bound.statistics import sweep_statistics

for key, value in sweep_statistics(pd.read_parquet(sys.argv[1])).items():
    print(f"{key:28s} {round(value, 4) if isinstance(value, float) else value}")
