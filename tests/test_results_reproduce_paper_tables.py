"""The committed per-seed tables of the paper preset (``results/paper_*.csv``) reproduced at HEAD, one seed each.

``paper_seeds.csv`` (``benchmarks/paper_seed_distance.py --recompute``: :func:`otbench.experiments.run_seeds`
over seeds 0-99) is re-run for the paper's own seed, 36; ``paper_seed_distance.csv`` is that script's ranking of
the committed seeds table, recomputed whole (no run); ``paper_wub_normalisation.csv``
(``benchmarks/paper_wub_normalisation.py``) is re-made for seed 36. Counts exactly, reals to 1e-12 relative.
"""

from __future__ import annotations

import importlib.util

import pandas as pd
from results_reproduce_check import RESULTS, ROOT, differences


def _benchmark(name: str):
    """The module ``benchmarks/<name>.py`` (a script folder, not a package)."""
    spec = importlib.util.spec_from_file_location(f"_bench_{name}", ROOT / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_paper_seeds_row_of_seed_36_is_reproduced():
    """results/paper_seeds.csv: the paper preset at seed 36 has the committed T, contacts, steps and final W_UB."""
    from otbench.experiments import run_seeds
    from otbench.scenario import paper_scenario

    want = pd.read_csv(RESULTS / "paper_seeds.csv").set_index("seed").loc[36]
    got = run_seeds(paper_scenario(), [36]).set_index("seed").loc[36]
    fields = [c for c in want.index if c != "wall_seconds"]
    bad = differences("results/paper_seeds.csv", "seed 36", {k: want[k] for k in fields}, {k: got[k] for k in fields},
                      rtol=1e-12)
    assert not bad, bad


def test_paper_seed_distance_is_the_ranking_of_the_committed_seeds():
    """results/paper_seed_distance.csv is what benchmarks/paper_seed_distance.py makes of paper_seeds.csv."""
    rank = _benchmark("paper_seed_distance").rank_seeds
    want = pd.read_csv(RESULTS / "paper_seed_distance.csv")
    got = rank(pd.read_csv(RESULTS / "paper_seeds.csv")).reset_index(drop=True)
    assert list(got.columns) == list(want.columns)
    bad = []
    for i in range(len(want)):
        bad += differences("results/paper_seed_distance.csv", f"seed {want.at[i, 'seed']}", want.iloc[i].to_dict(),
                           got.iloc[i].to_dict(), rtol=0.0)
    assert not bad, bad[:10]


def test_paper_wub_normalisation_rows_of_seed_36_are_reproduced():
    """results/paper_wub_normalisation.csv: seed 36's final W_UB over every candidate normalisation is HEAD's."""
    table_for_seed = _benchmark("paper_wub_normalisation").table_for_seed
    want = pd.read_csv(RESULTS / "paper_wub_normalisation.csv")
    want = want[want["seed"] == 36].set_index("normalisation")
    got = table_for_seed(36).set_index("normalisation")
    assert sorted(want.index) == sorted(got.index)
    bad = []
    for name in want.index:
        bad += differences("results/paper_wub_normalisation.csv", f"seed 36 {name}", want.loc[name].to_dict(),
                           got.loc[name].to_dict(), rtol=1e-12)
    assert not bad, bad[:10]
