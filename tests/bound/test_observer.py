"""Tests of otbench.bound.observer: Theorem 1's W_UB against the certified W at every step."""

import math

import numpy as np
import pytest

import otbench
from otbench.bound.observer import RECORD_COLUMNS, BoundObserver, share_measures
from otbench.bound.validate import check_bound, random_scenario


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


def test_records_hold_the_certified_interval_and_the_pot_value():
    """Each record's W comes with its certified interval; the value is POT's network-simplex cost to 1e-9."""
    import ot

    from otbench.scenario import draw_samples
    from otbench.transport.problem import cost_between

    sc = random_scenario(7, n_agents=(2, 2), size=(8, 20))
    y = draw_samples(sc)
    obs = BoundObserver.for_scenario(sc, y, definition="trajectory", every=3)
    seen, solve = [], obs._solve

    def capture(x, a, b, unit, step):  # the LP the observer hands to the solver
        keep = a > 0
        seen.append((x[keep], a[keep] * unit, b * unit))
        return solve(x, a, b, unit, step)

    obs._solve = capture
    otbench.explore(sc, y, observers=[obs])
    rec = obs.frame()
    assert list(rec.columns) == list(RECORD_COLUMNS) and len(rec) == len(seen) > 0
    assert (rec["status"] == "optimal").all() and rec["decided"].all() and set(rec["solver"]) == {"emd"}
    assert ((rec["w_lower"] <= rec["w"]) & (rec["w"] <= rec["w_upper"])).all()
    assert ((rec["w_upper"] - rec["w_lower"]) <= 1e-9 * rec["w_lower"]).all()
    for (x, a, b), w in zip(seen, rec["w"]):  # the old exact path: ot.emd's cost on the same masses
        pot = ot.emd2(a, b, cost_between(x, y), numItermax=10_000_000)
        assert w == pytest.approx(pot, rel=1e-9)


def test_a_named_solver_and_its_params_are_used():
    """solver= picks the registered transport solver, params= reach it; both checked before the run."""
    sc = random_scenario(2, n_agents=(1, 1), size=(6, 12))
    _, rec = check_bound(sc, solver="emd-shortlist", params={"k": 3})
    _, ref = check_bound(sc)
    assert set(rec["solver"]) == {"emd-shortlist"}
    np.testing.assert_allclose(rec["w"], ref["w"], rtol=1e-9)


@pytest.mark.parametrize("kw, field", [
    ({"solver": "greedy"}, "solver"), ({"solver": "sinkhorn"}, "solver"), ({"solver": "nope"}, "solver"),
    ({"params": {"nope": 1}}, "nope"), ({"solver": "emd", "params": {"max_iter": 0}}, "max_iter"),
    ({"every": 0}, "every"), ({"definition": "both"}, "definition"), ({"tol": -1.0}, "tol"), ({"tol": 2}, "tol"),
    ({"samples": np.zeros((3, 2))}, "samples"), ({"samples": np.full((5, 2), np.nan)}, "samples"),
    ({"starts": np.zeros((1, 3))}, "starts"),
])
def test_bad_observer_input_is_an_input_error_naming_the_field(kw, field):
    """A bad field is an InputError naming it, before any run."""
    from otbench.errors import InputError

    sc = random_scenario(0, n_agents=(1, 1), size=(5, 5))
    args = {"M": sc.M, "N": sc.N, "samples": np.zeros((sc.N, 2)), "starts": sc.starts, **kw}
    with pytest.raises(InputError, match=field):
        BoundObserver(**args)
