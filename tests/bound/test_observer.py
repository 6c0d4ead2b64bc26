"""Tests of otbench.transport.bound: Theorem 1's W_UB against the exact W at every step."""

import math

import numpy as np
import pytest

import otbench
from otbench.transport.bound import BoundObserver, share_measures
from otbench.experiments import check_bound, random_scenario, validate_bound_batch


@pytest.mark.parametrize("seed", range(40))
def test_single_agent_bound_holds_at_every_step(seed):
    """One agent (Assumption 1): W(t) <= W_UB(t) at every step of random small explorations."""
    sc = random_scenario(seed, n_agents=(1, 1), size=(5, 60))
    result, rec = check_bound(sc, definition="share")
    assert len(rec) == result.steps_per_agent[0] == sc.M
    assert not rec["violation"].any(), rec[rec["violation"]]
    assert (rec["w"] <= rec["w_ub"] + 1e-9).all()


@pytest.mark.parametrize("seed", range(25))
def test_share_and_team_bounds_hold_with_several_agents(seed):
    """Under the "share" and "team" readings the multi-agent bound holds at every step (docs/bound.md)."""
    sc = random_scenario(1000 + seed, n_agents=(2, 4), size=(5, 50))
    for definition in ("share", "team"):
        _, rec = check_bound(sc, definition=definition)
        assert not rec["violation"].any(), (definition, rec[rec["violation"]])


def test_trajectory_reading_fails_after_a_merge():
    """The minimal counterexample of docs/bound.md: under "trajectory" W = 2 W_UB right after a merge."""
    y = np.array([[87.0, 29.0]])
    sc = otbench.paper_scenario().replace(
        N=1, M=2, starts=((60.0, 78.0), (72.0, 92.0)), r_comm=30.0, domain=(100.0, 100.0)
    )
    obs = BoundObserver.for_scenario(sc, y, definition="trajectory")
    result = otbench.explore(sc, y, observers=[obs])
    rec = obs.frame()
    bad = rec[rec["violation"]]
    assert len(bad) == 1 and int(bad["agent"].iloc[0]) == 1 and int(bad["step"].iloc[0]) == 1
    assert bad["w"].iloc[0] == pytest.approx(2 * bad["w_ub"].iloc[0], rel=1e-12)
    x1 = result.positions(1)[1]
    assert bad["w"].iloc[0] == pytest.approx(math.dist(x1, y[0]), rel=1e-12)
    # the same instance under "share" has no violation
    obs = BoundObserver.for_scenario(sc, y, definition="share")
    otbench.explore(sc, y, observers=[obs])
    assert not obs.frame()["violation"].any()


def test_share_measures_have_equal_mass():
    """The "share" LP has equal robot and sample masses, including a last partial step."""
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    handed = np.array([5, 0, 2])  # N = 4 units per step: 4 then 3 (a partial last step)
    view = np.array([0, 3, 1])
    x, a, b = share_measures(pts, view, handed, 4)
    assert a.tolist() == [4, 3, 4] and a.sum() == b.sum() == handed.sum() + view.sum()
    assert np.array_equal(x, pts[[1, 2, 2]])


def test_every_k_steps_checks_fewer_steps():
    """every=k checks each agent's steps k, 2k, ..."""
    sc = random_scenario(3, n_agents=(1, 1), size=(20, 20))
    _, rec = check_bound(sc, every=5)
    assert rec["step"].tolist() == list(range(5, sc.M + 1, 5))


def test_validate_batch_table_schema_and_counts():
    """The batch table has one row per instance and definition, with consistent counts."""
    table, kept = validate_bound_batch(3, definitions=("share", "trajectory"), paper_sizes=((40, 30),), size=(5, 20))
    assert len(table) == 8 and set(table["kind"]) == {"random", "paper"}
    assert (table["violations"] <= table["steps_checked"]).all()
    assert set(kept) == {(0, "share"), (0, "trajectory")}
    assert (table.loc[table.definition == "share", "violations"] == 0).all()
    assert ((table["ratio_min"] >= 1 - 1e-9) | (table["definition"] == "trajectory")).all()
