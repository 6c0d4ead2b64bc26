"""Check that two saved ``otbench compare`` folders agree on every exact W they both hold.

Not a test: a script. For the (strategy, seed) runs the folders share it compares ``w``, ``w2`` and
``w_agent_mean`` of ``runs.parquet`` (where both are finite) and ``w`` of ``curves.parquet`` (with
``curves_early.parquet`` where a folder has one) at the grid steps both hold; every value must agree to
1e-9 relative (the values are certified to 1e-9 each, so a larger difference means one of them is wrong).
It prints the count of values compared per column and the largest relative difference, names every
disagreement and exits 1 if there is one::

    python benchmarks/compare_check_runs.py out/paper_full_20_all results/compare/paper_full_20_all
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

RTOL = 1e-9


def _curves(folder: Path) -> pd.DataFrame:
    c = pd.read_parquet(folder / "curves.parquet")[["strategy", "seed", "step", "w"]]
    if (folder / "curves_early.parquet").exists():
        c = pd.concat([pd.read_parquet(folder / "curves_early.parquet"), c], ignore_index=True)
    return c.drop_duplicates(["strategy", "seed", "step"])


def _compare(a: pd.DataFrame, b: pd.DataFrame, keys, col: str, label: str) -> int:
    m = a[keys + [col]].merge(b[keys + [col]], on=keys, suffixes=("_a", "_b"))
    m = m[np.isfinite(m[f"{col}_a"]) & np.isfinite(m[f"{col}_b"])]
    if m.empty:
        print(f"  {label}: no value in both")
        return 0
    rel = (m[f"{col}_a"] - m[f"{col}_b"]).abs() / m[f"{col}_b"].abs()
    bad = m[~(rel <= RTOL)]
    print(f"  {label}: {len(m)} values in both, largest relative difference {rel.max():.1e}, {len(bad)} beyond {RTOL:g}")
    for _, r in bad.iterrows():
        print(f"    {dict((k, r[k]) for k in keys)}: {r[f'{col}_a']!r} against {r[f'{col}_b']!r}")
    return len(bad)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folder", type=Path)
    p.add_argument("others", type=Path, nargs="+")
    args = p.parse_args(argv)
    runs, curves, bad = pd.read_parquet(args.folder / "runs.parquet"), _curves(args.folder), 0
    for other in args.others:
        print(f"{args.folder} against {other}:")
        o = pd.read_parquet(other / "runs.parquet")
        for col in ("w", "w2", "w_agent_mean"):
            bad += _compare(runs, o, ["strategy", "seed"], col, f"runs {col}")
        bad += _compare(curves, _curves(other), ["strategy", "seed", "step"], "w", "curves w")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
