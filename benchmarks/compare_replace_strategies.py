"""Replace some strategies' rows of a saved comparison by a re-run of those strategies, and re-render its report.

Not a test: for a committed ``otbench compare`` folder whose other strategies still reproduce (see
``tests/test_results_reproduce.py``), after a change to some strategies (e.g. d2oc and lloyd summing their
centroids exactly), run only those strategies with the table's own command and ``--strategies``, then::

    python benchmarks/compare_replace_strategies.py results/compare/paper_full_20_all /tmp/rerun --strategies d2oc,lloyd

The re-run must have the table's scenario, settings and seeds (checked). The rows of ``runs.parquet`` and
``curves.parquet`` of the named strategies are replaced (each row keeps the commit it was computed at, so the
report's provenance says ``mixed``), the derived files (summary, paired differences, W bands, figure, report)
are rendered again from the tables, and a line saying what was replaced is added to ``run.log``. Prints, per
replaced strategy, how many seeds changed and the largest change of W1 at M.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd

from otbench.compare.io import rewrite_report
from otbench.io import write_atomic

KEYS = ("scenario", "settings", "seeds")


def _load(folder: Path) -> tuple[dict, pd.DataFrame, pd.DataFrame]:
    meta = json.loads((folder / "compare.json").read_text(encoding="utf-8"))
    return meta, pd.read_parquet(folder / "runs.parquet"), pd.read_parquet(folder / "curves.parquet")


def _replace(old: pd.DataFrame, new: pd.DataFrame, names: list[str]) -> pd.DataFrame:
    """``old`` with the rows of ``names`` taken from ``new``, in ``old``'s row order (seed, then strategy)."""
    kept = old[~old["strategy"].isin(names)]
    both = pd.concat([kept, new[new["strategy"].isin(names)][list(old.columns)]], ignore_index=True)
    order = [c for c in ("seed", "strategy", "step") if c in both]
    return both.sort_values(order, kind="stable").reset_index(drop=True)


def _changes(old: pd.DataFrame, new: pd.DataFrame, names: list[str]) -> list[str]:
    lines = []
    for name in names:
        a = old[old["strategy"] == name].set_index("seed")
        b = new[new["strategy"] == name].set_index("seed")
        changed = [s for s in a.index if int(a.at[s, "T"]) != int(b.at[s, "T"]) or a.at[s, "w"] != b.at[s, "w"]]
        delta = (b["w"] - a["w"]).abs().max()
        lines.append(f"{name}: {len(changed)} of {len(a)} seeds changed (T or W1 at M); largest |change of W1| "
                     f"{delta:.4g}; seeds changed: {changed}")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("table", type=Path, help="the committed comparison folder to update")
    ap.add_argument("rerun", type=Path, help="an otbench compare folder holding the re-run strategies")
    ap.add_argument("--strategies", required=True, help="comma-separated strategies to replace")
    args = ap.parse_args(argv)
    names = [s.strip() for s in args.strategies.split(",") if s.strip()]
    meta, runs, curves = _load(args.table)
    rmeta, rruns, rcurves = _load(args.rerun)
    for key in KEYS:
        if meta[key] != rmeta[key]:
            raise SystemExit(f"{args.rerun}: its {key} differs from {args.table}'s")
    missing = sorted(set(names) - set(rruns["strategy"]))
    if missing:
        raise SystemExit(f"{args.rerun} has no runs of {missing}")
    report = _changes(runs, rruns, names)
    write_atomic(args.table / "runs.parquet", lambda p: _replace(runs, rruns, names).to_parquet(p, index=False))
    write_atomic(args.table / "curves.parquet", lambda p: _replace(curves, rcurves, names).to_parquet(p, index=False))
    written = rewrite_report(args.table)
    note = f"# {', '.join(names)} replaced by `{rmeta['command']}` ({rruns['git_commit'].iloc[0]}): " + "; ".join(report)
    log = args.table / "run.log"
    log.write_text((log.read_text(encoding="utf-8") if log.exists() else "") + note + "\n", encoding="utf-8")
    print("\n".join(report))
    print(f"rewrote runs.parquet, curves.parquet, {', '.join(written)} and run.log in {args.table}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
