"""bound-trace's certified series: exact values equal cold ot.emd, intervals hold the truth, verdicts are right."""

from __future__ import annotations

import math

import numpy as np
import ot
import pytest

import otbench
from otbench.bound.trace import SERIES, Recorder, agent_series, bound_trace, team_series


@pytest.fixture(scope="module")
def small_trace():
    sc = otbench.paper_scenario().replace(M=60, N=50, seed=4, r_comm=500.0)
    Y = otbench.draw_samples(sc)
    return sc, Y, bound_trace(sc, Y)


def _cold(problem) -> float:
    return float(ot.emd2(problem.a, problem.b, problem.cost_matrix(), numItermax=10**8))


def _items(sc, Y):
    rec = Recorder.for_scenario(sc)
    result = otbench.explore(sc, Y, observers=[rec])
    final = result.final_w_ub()
    items = [it for k in range(sc.n_agents) for it in agent_series(rec, k, Y, sc.M, final=(result.T, final[k]))]
    return items + [it for r in SERIES[1:] for it in team_series(rec, r, Y, sc.M)]


def test_every_exact_value_equals_a_cold_emd_solve_and_every_interval_holds_it(small_trace):
    """Where solved, w is a cold ot.emd's W to 1e-9 relative; elsewhere the cold W lies in [w_lower, w_upper]."""
    sc, Y, trace = small_trace
    f = trace.frame
    items = _items(sc, Y)
    assert len(items) == len(f)
    for (_, row), it in zip(f.iterrows(), items):
        assert (row["step"], row["agent"], row["reading"]) == (it.step, it.agent, it.reading)
        cold = _cold(it.problem)
        if row["solved"]:
            assert row["w"] == pytest.approx(cold, rel=1e-9)
        assert row["w_lower"] <= cold * (1 + 1e-9) and cold <= row["w_upper"] * (1 + 1e-9)
        width = 2e-3 if row["reading"] == "literal" else 1e-2
        assert row["w_upper"] - row["w_lower"] <= width * row["w_upper"] + 1e-9


def test_verdicts_follow_the_certified_interval(small_trace):
    """Consistency check of the verdict logic: a violation has w_lower above the bound, a hold w_upper below."""
    f = small_trace[2].frame
    assert f["decided"].all()
    assert (f.loc[f["violation"], "w_lower"] > f.loc[f["violation"], "bound"]).all()
    ok = f[~f["violation"]]
    assert (ok["w_upper"] <= ok["bound"] * (1 + 1e-9) + 1e-9).all()


def test_the_team_bound_holds_and_the_literal_bound_fails_only_after_the_view_lost_mass(small_trace):
    """Team rows never violate (a feasible plan: a consistency check); an agent's first literal violation comes
    at or after the first step where a merge (its own or another agent's) took mass from its view."""
    f = small_trace[2].frame
    assert not f.loc[f["agent"] < 0, "violation"].any()
    assert f.loc[f["agent"] >= 0, "violation"].any()
    for k in range(3):
        g = f[(f["agent"] == k)].sort_values("step")
        if g["violation"].any():
            assert g["contact"].any()
            assert int(g.loc[g["contact"], "step"].min()) <= int(g.loc[g["violation"], "step"].min())


def test_contact_flags_a_merge_another_agent_started():
    """The review's case: agent 0's exchange cuts agent 1's view, agent 1 then fails with no exchange of its own."""
    sc = otbench.paper_scenario().replace(M=2, N=3, seed=620, r_comm=20.0, starts=((552.0, 908.0), (548.0, 927.0)))
    f = bound_trace(sc, series=("literal",)).frame
    bad = f[f["violation"]]
    assert 1 in set(bad["agent"])
    assert f[(f["agent"] == 1) & (f["step"] <= int(bad["step"].min()))]["contact"].any()


def test_a_bound_lowered_after_an_agents_last_step_is_checked_at_T():
    """docs/bound.md's N = 1, M = 2 case: both agents fail at the end, agent 0 only through W_UB^0(T)."""
    y = np.array([[87.0, 29.0]])
    sc = otbench.paper_scenario().replace(N=1, M=2, starts=((60.0, 78.0), (72.0, 92.0)), r_comm=30.0,
                                          domain=(100.0, 100.0))
    f = bound_trace(sc, y, series=("literal",)).frame
    last = f.sort_values("step").groupby("agent").tail(1)
    assert set(last["step"]) == {int(f["step"].max())}
    assert last["violation"].all()
    assert last["w"].to_numpy() == pytest.approx(2 * last["bound"].to_numpy(), rel=1e-9)


def test_w_ub_every_other_than_one_is_refused():
    """A trace needs W_UB at every step: w_ub_every = 2 is one ValueError, not NaN bounds."""
    with pytest.raises(ValueError, match="w_ub_every"):
        bound_trace(otbench.paper_scenario().replace(M=20, N=20), w_ub_every=2)


def test_an_inexact_or_unknown_solver_is_refused_before_the_exploration(monkeypatch):
    """solver is checked before any work: explore is never called."""
    import otbench.engine

    monkeypatch.setattr(otbench.engine, "explore", lambda *a, **k: pytest.fail("explored"))
    for name in ("nope", "sinkhorn-log"):
        with pytest.raises(ValueError, match="solver"):
            bound_trace(otbench.paper_scenario().replace(M=20, N=20), solver=name)


def test_progress_reports_the_true_row_count():
    """progress(done, total) ends with done == total == the frame's rows."""
    seen = []
    sc = otbench.paper_scenario().replace(M=60, N=50, seed=4, r_comm=500.0)
    f = bound_trace(sc, progress=lambda d, t: seen.append((d, t))).frame
    assert seen[-1] == (len(f), len(f)) and len({t for _, t in seen}) == 1


def test_literal_bound_holds_at_every_step_for_one_agent():
    """Theorem 1 for one agent (Assumption 1): no literal violation at any step."""
    sc = otbench.paper_scenario().replace(M=40, N=30, starts=((1000.0, 200.0),), seed=2)
    trace = bound_trace(sc, series=("literal",))
    assert len(trace.frame) == 40 and not trace.frame["violation"].any()


def test_summary_counts_match_the_frame(small_trace):
    """The summary's per-series counts are those of the frame."""
    f = small_trace[2].frame
    s = small_trace[2].summary()
    assert set(s) == {"agent 0/literal", "agent 1/literal", "agent 2/literal", "team/assumption1",
                      "team/empirical"}
    g = f[(f["agent"] == 0) & (f["reading"] == "literal")]
    assert s["agent 0/literal"]["steps"] == len(g) and s["agent 0/literal"]["violations"] == int(g["violation"].sum())
    assert s["team/empirical"]["ratio_median"] == pytest.approx(
        float(f.loc[f["reading"] == "empirical", "ratio"].median()))


def test_every_keeps_each_series_last_step():
    """every = 7 traces every 7th step of each series and always its last (T for the team and every agent)."""
    sc = otbench.paper_scenario().replace(M=40, N=30, seed=1)
    f = bound_trace(sc, series=("literal", "empirical"), every=7).frame
    T = int(f["step"].max())
    team = f[f["agent"] < 0]["step"].tolist()
    assert team == [t for t in range(1, T + 1) if t % 7 == 0 or t == T]
    for k in range(3):
        steps = f[f["agent"] == k]["step"].tolist()
        assert steps[-1] == T and all(s % 7 == 0 for s in steps[:-1])


@pytest.mark.parametrize("kw, match", [({"rtol": 1.5}, "rtol"), ({"team_rtol": -1.0}, "team_rtol"),
                                       ({"series": ("share",)}, "series"), ({"every": 0}, "every"),
                                       ({"carry": "fast"}, "carry")])
def test_bad_arguments_are_refused_before_any_work(kw, match):
    """An out-of-range rtol, an unknown series or carry, or every < 1 is one ValueError naming the field."""
    sc = otbench.paper_scenario().replace(M=20, N=20)
    with pytest.raises(ValueError, match=match):
        bound_trace(sc, **kw)


def test_ratio_is_bound_over_w(small_trace):
    """Consistency check of the table: ratio = bound / w on every row (w > 0 here)."""
    f = small_trace[2].frame
    assert (f["w"] > 0).all()
    assert np.allclose(f["ratio"], f["bound"] / f["w"], rtol=1e-12)
    assert all(math.isfinite(v) for v in f["seconds"])


def test_sweep_statistics_counts_runs_rows_and_the_grid_sample():
    """sweep_statistics sums the literal rows, takes the grid share apart and skips team readings not traced."""
    import pandas as pd

    from otbench.bound.statistics import sweep_statistics

    nan = float("nan")
    runs = pd.DataFrame({
        "status": ["done", "done", "failed"], "literal_violations": [3, 0, 0], "literal_steps": [10, 10, 0],
        "literal_agents_failing": [2, 0, 0], "literal_max_excess": [5.0, 0.0, nan],
        "literal_grid_steps": [8, 8, 0], "literal_grid_violations": [2, 0, 0],
        "team_assumption1_ratio_median": [nan, nan, nan], "team_assumption1_ratio_max": [nan, nan, nan],
        "team_assumption1_violations": [None, None, None],
        "team_empirical_ratio_median": [1.1, 1.3, nan], "team_empirical_ratio_max": [1.5, 2.0, nan],
        "team_empirical_violations": [0, 0, None]})
    s = sweep_statistics(runs)
    assert (s["runs"], s["failed"], s["runs_failing"]) == (2, 1, 1)
    assert s["agents_failing"] == {0: 1, 2: 1}
    assert s["literal_share"] == 3 / 20 and s["grid_share"] == 2 / 16 and s["grid_share_max"] == 0.25
    assert s["team_empirical_median"] == pytest.approx(1.2) and s["team_empirical_largest"] == 2.0
    assert "team_assumption1_median" not in s and s["largest_excess"] == 5.0
