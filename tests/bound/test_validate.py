"""Tests of otbench.bound.validate: the bound-validation batch, its table and its summary."""

import numpy as np
import pytest

from otbench.bound.validate import (BOUND_COLUMNS, bound_summary, check_bound, random_scenario, validate_bound_batch,
                                    what_a_zero_shows)
from otbench.errors import InputError


def test_validate_batch_table_schema_and_counts():
    """The batch table has one row per instance and definition, with consistent counts."""
    table, kept = validate_bound_batch(3, definitions=("share", "trajectory"), paper_sizes=((40, 30),), size=(5, 20))
    assert len(table) == 8 and set(table["kind"]) == {"random", "paper"}
    assert (table["violations"] <= table["steps_checked"]).all()
    assert set(kept) == {(0, "share"), (0, "trajectory")}
    assert (table.loc[table.definition == "share", "violations"] == 0).all()
    assert ((table["ratio_min"] >= 1 - 1e-9) | (table["definition"] == "trajectory")).all()
    assert list(table.columns) == list(BOUND_COLUMNS)
    assert (table["undecided"] == 0).all() and (table["uncertified"] == 0).all() and set(table["solver"]) == {"emd"}


def test_bound_row_matches_the_records():
    """bound_row counts and extremes are those of the per-step records."""
    from otbench.bound.validate import bound_row

    sc = random_scenario(5, n_agents=(2, 3), size=(5, 15))
    result, rec = check_bound(sc, definition="trajectory")
    row = bound_row(0, "random", "trajectory", sc, result, rec)
    assert row["steps_checked"] == len(rec) and row["violations"] == int(rec["violation"].sum())
    assert row["max_w_minus_ub"] == float((rec["w"] - rec["w_ub"]).max())
    assert set(row) == set(BOUND_COLUMNS)


@pytest.mark.parametrize("kw, field", [
    ({"n_random": -1}, "n_random"), ({"every": 0}, "every"), ({"first_seed": -2}, "first_seed"),
    ({"definitions": ("nope",)}, "definitions"), ({"solver": "sinkhorn"}, "solver"),
    ({"params": {"epsilon": 1.0}}, "epsilon"), ({"n_agents": (3, 1)}, "n_agents"), ({"size": (0, 5)}, "size"),
])
def test_bad_batch_input_is_an_input_error_naming_the_field(kw, field):
    """validate_bound_batch refuses a bad field with an InputError naming it, before any run."""
    args = {"n_random": 1, "paper_sizes": (), **kw}
    with pytest.raises(InputError, match=field):
        validate_bound_batch(args.pop("n_random"), **args)


def test_random_scenario_is_determined_by_its_seed():
    """The same seed gives the same scenario; the draws stay in their ranges."""
    a, b = random_scenario(11, n_agents=(2, 3), size=(5, 9)), random_scenario(11, n_agents=(2, 3), size=(5, 9))
    assert a == b and 2 <= a.n_agents <= 3 and 5 <= a.N <= 9 and 5 <= a.M <= 9
    assert not np.isnan(a.r_comm)


def test_what_a_zero_shows_separates_theorem_from_consistency_check():
    """One agent: every reading is Theorem 1; several: share and team are consistency checks, trajectory is literal."""
    for d in ("share", "team", "trajectory"):
        assert what_a_zero_shows(d, [1, 1]) == "Theorem 1 (one agent, Assumption 1)"
    for d in ("share", "team"):
        assert what_a_zero_shows(d, [2, 3]) == "consistency check (holds by construction)"
        assert "where several" in what_a_zero_shows(d, [1, 3])
    assert what_a_zero_shows("trajectory", [3]).startswith("Theorem 1 as stated")


def test_bound_summary_takes_the_median_of_per_instance_medians():
    """bound_summary's tightness is the median of the instances' medians, its counts and extremes the per-step ones."""
    import pandas as pd


    table = pd.DataFrame({
        "instance": [0, 1, 2], "definition": ["share"] * 3, "n_agents": [2, 2, 3], "steps_checked": [10, 1, 5],
        "violations": [0, 2, 1], "max_w_minus_ub": [-1.0, 3.0, 0.5], "ratio_min": [1.0, 0.5, 0.9],
        "ratio_median": [1.1, 1.5, 1.2], "ratio_max": [1.3, 2.0, 1.4], "solver_seconds": [1.0, 2.0, 3.0],
    })
    row = bound_summary(table).loc["share"]
    assert row["median_of_instance_medians"] == 1.2 and row["ratio_min"] == 0.5 and row["ratio_max"] == 2.0
    assert (row["steps"], row["violations"], row["instances_violated"]) == (16, 3, 2)
    assert row["what_a_zero_shows"] == "consistency check (holds by construction)"


def test_what_a_zero_shows_refuses_an_unknown_reading():
    """An unknown reading is an InputError naming the field."""
    with pytest.raises(InputError, match="definition"):
        what_a_zero_shows("nope", [1])
