"""Rank the paper preset's seeds by their distance to the paper's one reported run.

The paper (Kabir & Lee 2020, Section IV) reports T = 1092, the first contact
(red-blue) at t = 761 and all three agents connected at t = 799. Each seed of
``paper_scenario()`` draws other samples, so each is another run; this script
scores every seed of ``results/paper_seeds.csv`` (columns ``T``,
``first_contact_t``, ``all_connected_t``) by several stated distances and
writes ``results/paper_seed_distance.csv``, sorted by the summed absolute error
over the three numbers:

- ``l1_all3``  = |T - 1092| + |first - 761| + |all - 799|
- ``max_all3`` = max of the same three errors
- ``l1_T_conn`` = |T - 1092| + |all - 799| (first contact left out)
- ``max_T_conn`` = max(|T - 1092|, |all - 799|) (first contact left out)

Seeds whose three agents never all connect get an infinite distance. Each
``rank_*`` column is the seed's place under that distance (1 = closest; ties
share the smaller rank).

Usage::

    python benchmarks/paper_seed_distance.py             # from results/paper_seeds.csv
    python benchmarks/paper_seed_distance.py --recompute # rerun seeds 0-99 first (run_seeds), rewrite that file
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
SEEDS_CSV = ROOT / "results" / "paper_seeds.csv"
OUT_CSV = ROOT / "results" / "paper_seed_distance.csv"

#: The paper's run: T, first contact, all three connected.
PAPER = {"T": 1092, "first_contact_t": 761, "all_connected_t": 799}

DISTANCES = {
    "l1_all3": ("T", "first_contact_t", "all_connected_t"),
    "max_all3": ("T", "first_contact_t", "all_connected_t"),
    "l1_T_conn": ("T", "all_connected_t"),
    "max_T_conn": ("T", "all_connected_t"),
}


def recompute(path: Path) -> pd.DataFrame:
    """Run the paper preset for seeds 0-99 with :func:`otbench.experiments.run_seeds` and write ``path``."""
    from otbench.experiments import run_seeds
    from otbench.scenario import paper_scenario

    table = run_seeds(paper_scenario(), range(100), progress=True)
    table.to_csv(path, index=False)
    return table


def rank_seeds(seeds: pd.DataFrame) -> pd.DataFrame:
    """The per-seed errors against :data:`PAPER`, each distance of :data:`DISTANCES` and its rank."""
    out = seeds[["seed", *PAPER]].copy()
    for col, want in PAPER.items():
        out[f"err_{col}"] = (out[col] - want).abs().fillna(math.inf)
    for name, cols in DISTANCES.items():
        errs = out[[f"err_{c}" for c in cols]]
        out[name] = errs.sum(axis=1) if name.startswith("l1") else errs.max(axis=1)
        out[f"rank_{name}"] = out[name].rank(method="min").astype(int)
    return out.sort_values(["l1_all3", "seed"]).reset_index(drop=True)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--recompute", action="store_true", help="rerun seeds 0-99 and rewrite paper_seeds.csv")
    args = parser.parse_args(argv)
    seeds = recompute(SEEDS_CSV) if args.recompute else pd.read_csv(SEEDS_CSV)
    table = rank_seeds(seeds)
    table.to_csv(OUT_CSV, index=False)
    print(f"paper: T = {PAPER['T']}, first contact {PAPER['first_contact_t']}, "
          f"all connected {PAPER['all_connected_t']}; {len(table)} seeds from {SEEDS_CSV.name}")
    for name in DISTANCES:
        best = table.sort_values([name, "seed"]).iloc[0]
        print(f"closest by {name}: seed {int(best['seed'])} (T {int(best['T'])}, first {int(best['first_contact_t'])}, "
              f"all {int(best['all_connected_t'])}), distance {best[name]:g}")
    cols = ["seed", "T", "first_contact_t", "all_connected_t", *DISTANCES, *(f"rank_{d}" for d in DISTANCES)]
    print(table[cols].head(8).to_string(index=False))
    print(f"wrote {OUT_CSV.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
