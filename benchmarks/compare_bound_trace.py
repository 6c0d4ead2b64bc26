"""Two ``otbench bound-trace`` output folders compared row by row: the same verdicts, how close the W values are.

Reads ``A/trace.parquet`` and ``B/trace.parquet`` (e.g. the same ``--preset paper`` run by two versions of the
code), matches the rows by ``(agent, reading, step)`` and prints per series the rows, and how many differ in
each verdict column (``decided``, ``violation``: what the trace certifies), in each work column (``solved``,
``refined``: how it got there), in ``bound``, and in ``w``, ``w_lower``, ``w_upper`` (bit for bit), with the
largest relative difference of each; then the lines ``identical verdicts: True/False`` and ``same work:
True/False``. Exits 1 when the rows or any verdict differ (not when only the work does). Usage::

    python benchmarks/compare_bound_trace.py results/bound_trace_paper out/bound-trace
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

KEY = ["agent", "reading", "step"]
VERDICTS = ["decided", "violation"]
WORK = ["solved", "refined"]
VALUES = ["bound", "w", "w_lower", "w_upper"]


def _load(folder: str):
    import pandas as pd

    f = pd.read_parquet(Path(folder) / "trace.parquet")
    return f.sort_values(KEY, kind="stable").reset_index(drop=True)


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    scale = np.maximum(np.abs(a), np.abs(b))
    d = np.abs(a - b)
    rel = np.divide(d, scale, out=np.zeros_like(d), where=scale > 0)
    rel[~np.isfinite(a) | ~np.isfinite(b)] = np.where(a == b, 0.0, np.inf)[~np.isfinite(a) | ~np.isfinite(b)]
    return float(rel.max()) if len(rel) else 0.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", help="an output folder of otbench bound-trace (the reference)")
    ap.add_argument("b", help="another one")
    args = ap.parse_args()
    A, B = _load(args.a), _load(args.b)
    if len(A) != len(B) or not (A[KEY].values == B[KEY].values).all():
        print(f"rows differ: {len(A)} against {len(B)} (not the same run)")
        return 1
    same, same_work = True, True
    head = "".join(f" {c:>10s}" for c in VERDICTS + WORK) + "".join(f" {c + ' differ':>14s} {'max rel':>9s}" for c in VALUES)
    print(f"{'series':18s} {'rows':>5s}{head}")
    groups = list(A.groupby(["agent", "reading"], sort=True).groups.items()) + [(("all", ""), A.index)]
    for (agent, reading), idx in groups:
        a, b = A.loc[idx], B.loc[idx]
        name = "all series" if agent == "all" else (f"team/{reading}" if agent < 0 else f"agent {agent}/{reading}")
        line = f"{name:18s} {len(idx):5d}"
        for c in VERDICTS:
            n = int((a[c].values != b[c].values).sum())
            same &= n == 0
            line += f" {n:10d}"
        for c in WORK:
            n = int((a[c].values != b[c].values).sum())
            same_work &= n == 0
            line += f" {n:10d}"
        for c in VALUES:
            x, y = a[c].values.astype(float), b[c].values.astype(float)
            n = int((x.view(np.int64) != y.view(np.int64)).sum())
            line += f" {n:14d} {_rel(x, y):9.2e}"
        print(line)
    print(f"identical verdicts: {same}")
    print(f"same work: {same_work}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
