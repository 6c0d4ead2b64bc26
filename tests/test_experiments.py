"""Tests of otbench.experiments: runs over seeds (the bound-validation batch: tests/bound/test_validate.py)."""

import otbench
from otbench.experiments import SEED_COLUMNS, run_seeds


def test_run_seeds_one_row_per_seed_matching_single_runs():
    """run_seeds gives one row per seed whose T equals a separate run of that seed."""
    sc = otbench.paper_scenario().replace(N=60, M=50)
    df = run_seeds(sc, [4, 5])
    assert list(df.columns) == list(SEED_COLUMNS)
    assert list(df["seed"]) == [4, 5]
    for seed, T in zip(df["seed"], df["T"]):
        assert otbench.explore(sc.replace(seed=int(seed))).T == T
    assert ((df["T"] >= 17) & (df["T"] <= 50)).all()
