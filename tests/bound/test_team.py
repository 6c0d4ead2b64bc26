"""The team bound's parts: the dominating tree and grid routings, the team's masses, the bound itself."""

from __future__ import annotations

import numpy as np
import ot
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import otbench
from otbench.bound.team import TEAM_READINGS, grid_w1, routing_cost, team_masses, tree_w1
from otbench.bound.trace import Recorder, team_series


@st.composite
def signed_clouds(draw, max_n: int = 25):
    """Points with a signed mass (sources > 0, sinks < 0) of total 0."""
    n = draw(st.integers(2, max_n))
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, draw(st.sampled_from([1.0, 100.0, 1500.0])), size=(n, 2))
    net = rng.uniform(0.01, 1, size=n) * rng.choice([-1, 1], size=n)
    net[0], net[1] = 1.0, -1.0
    pos, neg = net[net > 0].sum(), -net[net < 0].sum()
    net[net > 0] /= pos
    net[net < 0] /= neg
    return pts, net


def _exact_w1(pts, net):
    src, snk = net > 0, net < 0
    d = pts[src][:, None, :] - pts[snk][None, :, :]
    C = np.hypot(d[..., 0], d[..., 1])  # (ot.dist's euclidean loses ~1e-8 relative at large scales)
    return float(ot.emd2(net[src], -net[snk], C))


@settings(max_examples=60, deadline=None)
@given(signed_clouds())
def test_tree_and_grid_routings_bound_the_euclidean_w1_from_above(cloud):
    """Both closed-form routings are feasible plans in a metric >= Euclidean, so never below the exact W1."""
    pts, net = cloud
    exact = _exact_w1(pts, net)
    lo = pts.min(axis=0)
    side = 2 * max(float(np.ptp(pts, axis=0).max()), 1e-9)
    assert tree_w1(pts, net, origin=lo, side=side) >= exact * (1 - 1e-12) - 1e-12
    for cells in (1, 3, 16):
        assert grid_w1(pts, net, cells) >= exact * (1 - 1e-9) - 1e-12


def test_tree_w1_of_two_points_is_at_least_their_distance_and_zero_without_flow():
    """One unit between two points costs at least their distance in the tree; nothing moved costs nothing."""
    pts = np.array([[0.1, 0.2], [0.9, 0.7]])
    d = float(np.hypot(*(pts[1] - pts[0])))
    assert tree_w1(pts, np.array([1.0, -1.0]), origin=(0, 0), side=1.0) >= d
    assert tree_w1(pts, np.zeros(2), origin=(0, 0), side=1.0) == 0.0


def test_tree_w1_refuses_points_outside_its_root_cell():
    """A point outside the root cell is an error naming the cell, not a wrong number."""
    with pytest.raises(ValueError, match="root cell"):
        tree_w1(np.array([[2.0, 0.0]]), np.array([0.0]), origin=(0, 0), side=1.0)


@pytest.mark.parametrize("reading", TEAM_READINGS)
@pytest.mark.parametrize("steps", [(1, 0, 0), (7, 7, 6), (1000, 1095, 1189), (3000, 3000, 3000), (0, 3000, 12)])
def test_team_masses_make_a_probability_measure(reading, steps):
    """Placed points of mass w plus the agents' unspent masses u sum to 1 under both readings."""
    w, u = team_masses(reading, np.array(steps), 3000)
    assert sum(steps) * w + u.sum() == pytest.approx(1.0, abs=1e-12)
    assert w > 0 and (u >= 0).all() and len(u) == 3


def test_assumption1_team_is_the_mean_of_the_agents_assumption1_measures():
    """Each point weighs 1/(n_a M) and agent k keeps (1 - t_k/M)/n_a at its position (the paper: M per agent)."""
    w, u = team_masses("assumption1", np.array([10, 0, 30]), 100)
    assert w == pytest.approx(1 / 300) and np.allclose(u, [0.9 / 3, 1 / 3, 0.7 / 3])


def test_team_masses_refuse_bad_input():
    """An unknown reading, no placed point or more steps than M is one ValueError naming the field."""
    with pytest.raises(ValueError, match="reading"):
        team_masses("share", np.array([3, 1]), 10)
    with pytest.raises(ValueError, match="steps"):
        team_masses("empirical", np.array([0, 0]), 10)
    with pytest.raises(ValueError, match="steps"):
        team_masses("assumption1", np.array([11, 0]), 10)


def test_routing_cost_sends_a_lone_unspent_mass_exactly():
    """With nothing handed out and one agent, the exact-nearest routing is the exact W of its mass to the map."""
    rng = np.random.default_rng(3)
    Y = rng.uniform(0, 100, size=(40, 2))
    x = np.array([[50.0, 50.0]])
    cost = routing_cost(Y, np.zeros(40), x, np.array([1.0]), n_star=1)
    assert cost == pytest.approx(float(np.hypot(*(Y - x).T).mean()), rel=1e-9)


@pytest.mark.parametrize("reading", TEAM_READINGS)
def test_team_bound_is_never_below_the_exact_team_w_of_a_run_with_merges(reading):
    """Consistency check (the bound is a feasible plan's cost): W_team <= bound at every step of a run with merges."""
    sc = otbench.paper_scenario().replace(M=60, N=50, seed=4, r_comm=500.0)
    Y = otbench.draw_samples(sc)
    rec = Recorder.for_scenario(sc)
    otbench.explore(sc, Y, observers=[rec])
    assert any(rec.contact) and not all(rec.contact)  # merges, and double coverage before them
    for item in team_series(rec, reading, Y, sc.M):
        p = item.problem
        exact = float(ot.emd2(p.a, p.b, p.cost_matrix()))
        assert exact <= item.bound * (1 + 1e-9)


def test_team_bound_table_matches_the_trace_bounds_and_the_tree_routing_is_never_tighter():
    """team_bound_table gives the trace's bounds ("best"); the quadtree alone is a valid but looser routing."""
    from otbench.bound.trace import team_bound_table

    sc = otbench.paper_scenario().replace(M=60, N=50, seed=4, r_comm=500.0)
    Y = otbench.draw_samples(sc)
    rec = Recorder.for_scenario(sc)
    otbench.explore(sc, Y, observers=[rec])
    best = team_bound_table(rec, Y, sc.M, "empirical")
    tree = team_bound_table(rec, Y, sc.M, "empirical", routing="tree")
    series = [it.bound for it in team_series(rec, "empirical", Y, sc.M)]
    assert np.allclose(best["bound"], series, rtol=1e-12)
    assert (tree["bound"] >= best["bound"] * (1 - 1e-12)).all() and (tree["bound"] > best["bound"]).any()
    with pytest.raises(ValueError, match="routing"):
        team_bound_table(rec, Y, sc.M, routing="star")


@settings(max_examples=80, deadline=None)
@given(signed_clouds(max_n=400), st.sampled_from([1, 6, 14]))
def test_compiled_quadtree_sums_agree_with_the_numpy_loop(cloud, levels):
    """tree_w1 by the compiled level sums (otbench/bound/_kernels.py) equals the numpy loop to rounding (1e-12
    relative), with points sharing cells."""
    from otbench.bound import _kernels

    if _kernels.load() is None:
        pytest.skip("numba kernels disabled")
    pts, net = cloud
    pts = np.vstack([pts, pts[[0, 1, 0]]])  # (duplicate points: one leaf cell holds several)
    net = np.concatenate([net, [0.25, -0.25, 0.0]])
    lo = pts.min(axis=0)
    side = 2.0 * max(float((pts.max(axis=0) - lo).max()), 1e-12)
    fast = tree_w1(pts, net, origin=lo, side=side, levels=levels)
    with pytest.MonkeyPatch.context() as m:
        m.setattr(_kernels, "load", lambda: None)
        ref = tree_w1(pts, net, origin=lo, side=side, levels=levels)
    assert abs(fast - ref) <= 1e-12 * abs(ref) + 1e-300
