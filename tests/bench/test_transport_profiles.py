"""Tests of otbench.bench.transport.profiles: Dolan--Moré profiles on hand-computed examples."""

import numpy as np
import pandas as pd
import pytest

from otbench.bench.transport.profiles import performance_profile, performance_ratios, time_to_target

INF = np.inf


def _runs():
    """Three instances, three solvers; each solver run at a few budgets (error falls as time grows)."""
    rows = [
        # instance, solver, seconds, rel_error
        ("p1", "A", 1.0, 1e-1), ("p1", "A", 2.0, 1e-3), ("p1", "B", 4.0, 1e-5), ("p1", "C", 0.5, 0.3),
        ("p2", "A", 3.0, 1e-3), ("p2", "B", 1.0, 1e-3), ("p2", "C", 9.0, 1e-2),
        ("p3", "A", 10.0, 1e-2), ("p3", "B", 5.0, 1e-1), ("p3", "C", 2.5, 5e-3), ("p3", "C", 5.0, 0.0),
    ]
    return pd.DataFrame(rows, columns=["instance", "solver", "seconds", "rel_error"])


def test_time_to_target_takes_the_first_budget_that_reaches_it():
    """The time of a (instance, solver) pair is its cheapest run at or below the target; never reached is inf."""
    t = time_to_target(_runs(), 1e-2)
    expected = pd.DataFrame({"A": [2.0, 3.0, 10.0], "B": [4.0, 1.0, INF], "C": [INF, 9.0, 2.5]},
                            index=pd.Index(["p1", "p2", "p3"], name="instance"))
    pd.testing.assert_frame_equal(t, expected, check_names=False)
    assert time_to_target(_runs(), 0.0).loc["p3", "C"] == 5.0
    assert np.isinf(time_to_target(_runs(), 0.0).loc["p1", "A"])


def test_ratios_and_profile_match_the_hand_computation():
    """Ratios to the per-instance best and rho(tau) agree with values worked out by hand."""
    t = time_to_target(_runs(), 1e-2)
    # p1: best 2 (A) -> A 1, B 2, C inf; p2: best 1 (B) -> A 3, B 1, C 9; p3: best 2.5 (C) -> A 4, B inf, C 1
    r = performance_ratios(t)
    np.testing.assert_allclose(r.to_numpy(), [[1, 2, INF], [3, 1, 9], [4, INF, 1]])
    prof = performance_profile(t, taus=[1, 2, 3, 4, 9, 100])
    got = {s: g["rho"].tolist() for s, g in prof.groupby("solver")}
    assert got["A"] == pytest.approx([1 / 3, 1 / 3, 2 / 3, 1, 1, 1])
    assert got["B"] == pytest.approx([1 / 3, 2 / 3, 2 / 3, 2 / 3, 2 / 3, 2 / 3])
    assert got["C"] == pytest.approx([1 / 3, 1 / 3, 1 / 3, 1 / 3, 2 / 3, 2 / 3])
    assert prof.attrs == {"problems": 3, "unsolved": 0}


def test_default_taus_are_the_breakpoints_and_unsolved_problems_are_dropped():
    """Without taus the profile is evaluated at 1 and every finite ratio; a problem nobody solves is counted apart."""
    t = pd.DataFrame({"A": [1.0, 2.0, INF], "B": [2.0, 1.0, np.nan]}, index=["p", "q", "r"])
    prof = performance_profile(t)
    assert sorted(set(prof["tau"])) == [1.0, 2.0]
    a = prof[prof.solver == "A"].set_index("tau")["rho"]
    assert a[1.0] == pytest.approx(0.5) and a[2.0] == pytest.approx(1.0)
    assert prof.attrs == {"problems": 2, "unsolved": 1}


def test_bad_arguments_are_refused_with_a_message():
    """A negative target, a missing column or a tau below 1 raise ValueError naming the problem."""
    with pytest.raises(ValueError, match="target"):
        time_to_target(_runs(), -1.0)
    with pytest.raises(ValueError, match="rel_error"):
        time_to_target(_runs().drop(columns="rel_error"), 1e-2)
    with pytest.raises(ValueError, match="taus"):
        performance_profile(time_to_target(_runs(), 1e-2), taus=[0.5, 2])
