"""Tests of otbench.experiments: runs over seeds and the bound-validation summary."""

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


def test_what_a_zero_shows_separates_theorem_from_consistency_check():
    """One agent: every reading is Theorem 1; several: share and team are consistency checks, trajectory is literal."""
    from otbench.experiments import what_a_zero_shows

    for d in ("share", "team", "trajectory"):
        assert what_a_zero_shows(d, [1, 1]) == "Theorem 1 (one agent, Assumption 1)"
    for d in ("share", "team"):
        assert what_a_zero_shows(d, [2, 3]) == "consistency check (holds by construction)"
        assert "where several" in what_a_zero_shows(d, [1, 3])
    assert what_a_zero_shows("trajectory", [3]).startswith("Theorem 1 as stated")


def test_bound_summary_takes_the_median_of_per_instance_medians():
    """bound_summary's tightness is the median of the instances' medians, its counts and extremes the per-step ones."""
    import pandas as pd

    from otbench.experiments import bound_summary

    table = pd.DataFrame({
        "instance": [0, 1, 2], "definition": ["share"] * 3, "n_agents": [2, 2, 3], "steps_checked": [10, 1, 5],
        "violations": [0, 2, 1], "max_w_minus_ub": [-1.0, 3.0, 0.5], "ratio_min": [1.0, 0.5, 0.9],
        "ratio_median": [1.1, 1.5, 1.2], "ratio_max": [1.3, 2.0, 1.4], "solver_seconds": [1.0, 2.0, 3.0],
    })
    row = bound_summary(table).loc["share"]
    assert row["median_of_instance_medians"] == 1.2 and row["ratio_min"] == 0.5 and row["ratio_max"] == 2.0
    assert (row["steps"], row["violations"], row["instances_violated"]) == (16, 3, 2)
    assert row["what_a_zero_shows"] == "consistency check (holds by construction)"
