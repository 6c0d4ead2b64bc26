"""Tests of the baseline strategies of strategies/ (ergodic, lloyd, lawnmower, random-walk, d2oc): each one's
own behaviour, and what every strategy must respect (speed limit, domain, a complete otbench run)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import otbench
from otbench.ergodic import FourierBasis, ergodic_metric
from otbench.compare.metrics import trajectory
from otbench.engine import get_strategy, list_strategies


def _module(name):
    """The module of a registered strategy file (loaded by the folder registry, not importable by name)."""
    import inspect

    return inspect.getmodule(type(get_strategy(name)))


def _uniform(sc, n, seed=0):
    W, H = sc.domain
    return np.random.default_rng(seed).uniform([0, 0], [W, H], size=(n, 2))


def _steps_per_agent(r):
    st = r.steps
    out = []
    for k in range(r.scenario.n_agents):
        m = st["agent"] == k
        out.append(np.hypot(np.diff(st["x"][m]), np.diff(st["y"][m])))
    return out


@pytest.mark.parametrize("name", sorted(list_strategies()))
def test_every_strategy_moves_at_most_u_max_dt_per_step_and_stays_in_the_domain(name):
    """Under any registered strategy, no agent-step is longer than u_max*dt, no position leaves the domain,
    and the run completes with every view emptied (the engine's bookkeeping ran)."""
    sc = otbench.paper_scenario().replace(N=120, M=150, seed=3)
    r = otbench.explore(sc, strategy=name)
    assert r.status == "completed" and r.final_weights.sum() == 0 and 1 <= r.T <= sc.M
    reach = sc.u_max * sc.dt
    for d in _steps_per_agent(r):
        assert d.max() <= reach * (1 + 1e-12)
    W, H = sc.domain
    assert r.steps["x"].min() >= 0 and r.steps["x"].max() <= W and r.steps["y"].min() >= 0 and r.steps["y"].max() <= H


def test_ergodic_metric_decreases_over_a_long_single_agent_run():
    """SMC, one agent alone on a two-blob density: the trajectory's ergodic metric at t = 2000 is under a quarter
    of its value at t = 100 and falls between the checkpoints 100 < 500 < 2000."""
    sc = otbench.paper_scenario().replace(starts=[(200.0, 200.0)], N=400, M=2000, comm="off", seed=1)
    rng = np.random.default_rng(5)
    Y = np.vstack([rng.normal([450, 600], 60, (200, 2)), rng.normal([1100, 1300], 80, (200, 2))])
    r = otbench.explore(sc, Y, strategy="ergodic")
    st, P = trajectory(r)
    basis = FourierBasis(sc.domain, 20)
    phi = [ergodic_metric(basis, P[st <= t], Y) for t in (100, 500, 2000)]
    assert phi[2] < phi[1] < phi[0] and phi[2] < 0.25 * phi[0]


def test_ergodic_beats_a_random_walk_on_its_own_metric():
    """On the same scenario and map, SMC's final ergodic metric is below the random walk's (what it optimises)."""
    sc = otbench.paper_scenario().replace(N=300, M=800, comm="off")
    basis = FourierBasis(sc.domain, 20)
    vals = {}
    for name in ("ergodic", "random-walk"):
        r = otbench.explore(sc, strategy=name)
        vals[name] = ergodic_metric(basis, trajectory(r)[1], r.samples)
    assert vals["ergodic"] < vals["random-walk"]


def test_lawnmower_covers_the_domain_with_spacing_no_larger_than_its_sweep_width():
    """One agent with spacing 30 on a 300 x 200 domain: every point of a fine grid over the domain lies within
    hypot(30/2, u_max*dt/2) of a visited point (lanes at most 30 apart, points u_max*dt apart along them)."""
    sc = otbench.paper_scenario().replace(domain=(300.0, 200.0), starts=[(10.0, 10.0)], N=50, M=300, comm="off")
    r = otbench.explore(sc, _uniform(sc, 50), strategy=get_strategy("lawnmower", spacing=30.0))
    _, P = trajectory(r)
    gx, gy = np.meshgrid(np.linspace(0, 300, 121), np.linspace(0, 200, 81))
    G = np.column_stack([gx.ravel(), gy.ravel()])
    from scipy.spatial import cKDTree

    d, _ = cKDTree(P).query(G)
    assert d.max() <= math.hypot(15.0, 5.0) + 1e-9


def test_lawnmower_lanes_are_evenly_spaced_within_the_strip():
    """sweep_waypoints: ceil(w / spacing) lanes, no more than spacing apart, half a gap from each strip edge."""
    sweep_waypoints = _module('lawnmower').sweep_waypoints

    pts = sweep_waypoints((0.0, 0.0), 100.0, 200.0, 50.0, 30.0)
    lanes = np.unique(pts[1:, 0])
    assert len(lanes) == 4 and np.allclose(np.diff(lanes), 25.0) and np.isclose(lanes[0], 112.5)
    with pytest.raises(ValueError, match="spacing"):
        otbench.explore(otbench.paper_scenario().replace(N=20, M=20), strategy=get_strategy("lawnmower", spacing=-1))


def test_lloyd_converges_to_the_centroids_of_a_known_density():
    """Two agents, classic Lloyd (all positions known) on two separated clusters: each ends on its cluster's
    centroid (the centroidal Voronoi configuration) to 1e-9."""
    sc = otbench.paper_scenario().replace(starts=[(300.0, 300.0), (1100.0, 900.0)], N=200, M=300, comm="off")
    rng = np.random.default_rng(2)
    A, B = rng.normal([400, 500], 30, (100, 2)), rng.normal([1000, 1200], 30, (100, 2))
    r = otbench.explore(sc, np.vstack([A, B]), strategy=get_strategy("lloyd", neighbours="all"))
    assert np.allclose(_last(r, 0), A.mean(axis=0), atol=1e-9) and np.allclose(_last(r, 1), B.mean(axis=0), atol=1e-9)


def test_lloyd_alone_goes_to_the_maps_centroid():
    """With contact off (the default neighbours='contact'), a lone agent's cell is the whole map: it ends on the
    samples' mean."""
    sc = otbench.paper_scenario().replace(starts=[(100.0, 100.0)], N=150, M=400, comm="off")
    r = otbench.explore(sc, strategy="lloyd")
    assert np.allclose(_last(r, 0), r.samples.mean(axis=0), atol=1e-9)


def _last(r, k):
    st = r.steps
    m = st["agent"] == k
    return np.array([st["x"][m][-1], st["y"][m][-1]])


def test_random_walk_stays_in_the_domain_and_is_reproducible():
    """Started in a corner on a small domain, the walk reflects off the walls (never leaves) and the same seed
    gives the same path while another seed does not."""
    sc = otbench.paper_scenario().replace(domain=(60.0, 40.0), starts=[(0.0, 0.0), (60.0, 40.0)], N=30, M=400,
                                          comm="off")
    Y = _uniform(sc, 30)
    a = otbench.explore(sc, Y, strategy="random-walk")
    b = otbench.explore(sc, Y, strategy="random-walk")
    c = otbench.explore(sc, Y, strategy=get_strategy("random-walk", seed=99))
    x, y = a.steps["x"], a.steps["y"]
    assert x.min() >= 0 and x.max() <= 60 and y.min() >= 0 and y.max() <= 40
    assert np.array_equal(x, b.steps["x"]) and not np.array_equal(x, c.steps["x"])
    reflect = _module('random-walk').reflect

    assert reflect(-3.0, 10.0) == 3.0 and reflect(12.0, 10.0) == 8.0 and reflect(5.0, 10.0) == 5.0


def test_d2oc_goal_ranks_by_distance_squared_over_weight_squared():
    """A light near point loses to a heavy farther one when d^2/w^2 says so; the goal is the weighted centroid
    of the first points covering the mass (the last one partly)."""
    d2oc_goal = _module('d2oc').d2oc_goal

    Y = np.array([[1.0, 0.0], [3.0, 0.0], [10.0, 0.0]])
    view = np.array([1, 4, 4])  # scores: 1/1 = 1, 9/16, 100/16
    goal, n = d2oc_goal(Y, view, (0.0, 0.0), 4)
    assert n == 1 and goal == (3.0, 0.0)
    goal, n = d2oc_goal(Y, view, (0.0, 0.0), 6)  # 4 units at x = 3, then 1 (all) at x = 1, then 1 at x = 10
    assert n == 3 and np.isclose(goal[0], (4 * 3 + 1 * 1 + 1 * 10) / 6)
    assert d2oc_goal(Y, np.zeros(3, np.int64), (0.0, 0.0), 4) == (None, 0)


def test_d2oc_spends_the_budget_and_heads_for_mass():
    """A D2OC run empties every view within M steps and ends nearer the map than it started (W1 falls)."""
    from otbench.compare.metrics import w1

    sc = otbench.paper_scenario().replace(N=200, M=300)
    r = otbench.explore(sc, strategy="d2oc")
    st, P = trajectory(r)
    assert r.final_weights.sum() == 0 and r.T <= sc.M
    assert w1(P, r.samples) < w1(np.array(sc.starts), r.samples)


def test_unknown_parameter_values_are_clear_errors():
    """A bad lloyd option is one ValueError naming it."""
    sc = otbench.paper_scenario().replace(N=20, M=20)
    with pytest.raises(ValueError, match="neighbours"):
        otbench.explore(sc, strategy=get_strategy("lloyd", neighbours="some"))
    with pytest.raises(ValueError, match="random-walk: seed"):
        otbench.explore(sc, strategy=get_strategy("random-walk", seed=-2))


@pytest.mark.parametrize("name", ["ergodic", "lloyd", "lawnmower", "random-walk", "d2oc"])
def test_a_baseline_gives_the_same_run_on_the_compiled_and_the_reference_path(name):
    """The engine's bookkeeping under a baseline does not depend on the speed path: same positions, views, W_UB."""
    sc = otbench.paper_scenario().replace(N=150, M=120, seed=4)
    a, b = otbench.explore(sc, strategy=name, path="reference"), otbench.explore(sc, strategy=name, path="compiled")
    assert a.T == b.T and np.array_equal(a.steps["x"], b.steps["x"]) and np.array_equal(a.steps["y"], b.steps["y"])
    assert np.array_equal(a.final_weights, b.final_weights)
    assert np.allclose(a.steps["w_ub"], b.steps["w_ub"], rtol=1e-12, equal_nan=True)
