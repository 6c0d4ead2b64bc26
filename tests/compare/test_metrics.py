"""Tests of otbench.compare.metrics and otbench.ergodic: each metric against an independent computation."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment
from scipy.spatial.distance import cdist

import otbench
from otbench.compare import metrics as m
from otbench.ergodic import FourierBasis, ergodic_metric


def test_w1_and_w2_match_an_assignment_on_equal_uniform_clouds():
    """For n points against n samples, W1 and W2 are the optimal assignment's mean cost (scipy's Hungarian
    solver, an independent method), repeated points included."""
    rng = np.random.default_rng(0)
    X, Y = rng.uniform(0, 100, (40, 2)), rng.uniform(0, 100, (40, 2))
    X[5] = X[6]  # (a repeated point: merged by the metric, counted twice)
    C = cdist(X, Y)
    i, j = linear_sum_assignment(C)
    assert math.isclose(m.w1(X, Y), C[i, j].mean(), rel_tol=1e-9)
    i, j = linear_sum_assignment(C ** 2)
    assert math.isclose(m.w2(X, Y), math.sqrt((C[i, j] ** 2).mean()), rel_tol=1e-7)


def test_w1_of_a_single_point_is_its_mean_distance():
    """All mass at one point: W1 is the mean distance to the samples (the only plan)."""
    Y = np.array([[0.0, 0.0], [3.0, 4.0], [6.0, 8.0]])
    assert math.isclose(m.w1(np.array([[0.0, 0.0]] * 3), Y), 5.0, rel_tol=1e-12)


def test_coverage_counts_the_samples_within_the_radius():
    """Two of four samples lie within radius 1 of the visited points (the boundary counts)."""
    Y = np.array([[0.0, 0.0], [1.0, 0.0], [5.0, 5.0], [9.0, 9.0]])
    assert m.coverage(np.array([[0.0, 0.0]]), Y, 1.0) == 0.5
    assert m.coverage(np.empty((0, 2)), Y, 1.0) == 0.0


def test_basis_is_orthonormal_on_the_domain():
    """The cosine modes are orthonormal on the rescaled domain (midpoint quadrature on a 200 x 200 grid)."""
    b = FourierBasis((3.0, 2.0), 4)
    u = (np.arange(200) + 0.5) / 200
    gx, gy = np.meshgrid(3 * u, 2 * u, indexing="ij")
    F = b.values(np.column_stack([gx.ravel(), gy.ravel()])).reshape(-1, 16)
    G = F.T @ F / len(F)
    assert np.allclose(G, np.eye(16), atol=1e-3)


def test_basis_gradient_matches_finite_differences():
    """grad f_k against central differences at an interior point."""
    b = FourierBasis((1500.0, 1800.0), 6)
    p, h = np.array([431.0, 977.0]), 1e-3
    fd = np.stack([(b.values(p + e) - b.values(p - e))[0] / (2 * h) for e in (np.array([h, 0]), np.array([0, h]))])
    assert np.allclose(b.gradient(p), fd, atol=1e-8)


def test_ergodic_metric_is_zero_on_the_map_itself_and_positive_elsewhere():
    """Phi(samples, samples) = 0 and a single point's Phi > 0; the weights are (1 + |k|^2)^(-3/2)."""
    rng = np.random.default_rng(1)
    Y = rng.uniform(0, 10, (50, 2))
    b = FourierBasis((10.0, 10.0), 5)
    assert ergodic_metric(b, Y, Y) == pytest.approx(0.0, abs=1e-15)
    assert ergodic_metric(b, Y[:1], Y) > 0
    assert b.weights[1, 2] == (1 + 1 + 4) ** -1.5
    with pytest.raises(ValueError, match="K must be"):
        FourierBasis((1.0, 1.0), 0)


def test_path_lengths_time_to_and_the_grid():
    """Path length sums each agent's steps from its start; time_to is the first grid step at or below eps."""
    steps = {"step": np.array([0, 0, 1, 1, 2]), "agent": np.array([0, 1, 0, 1, 0]),
             "x": np.array([0.0, 5.0, 3.0, 5.0, 3.0]), "y": np.array([0.0, 5.0, 4.0, 6.0, 8.0])}
    fake = SimpleNamespace(steps=steps, scenario=SimpleNamespace(n_agents=2))
    assert np.allclose(m.path_lengths(fake), [9.0, 1.0])
    assert m.time_to(np.array([10, 20, 30]), np.array([5.0, 2.0, 1.0]), 2.0) == 20.0
    assert math.isnan(m.time_to(np.array([10]), np.array([5.0]), 2.0))
    assert m.step_grid(100, 40).tolist() == [40, 80, 100]
    with pytest.raises(ValueError, match="every"):
        m.step_grid(10, 0)


def test_run_metrics_on_a_run_match_the_direct_values():
    """run_metrics' curve at its last grid step is w1 of all visited points; each agent's final W is its own
    trajectory's; a curve reuses its value once every agent has finished."""
    sc = otbench.paper_scenario().replace(N=150, M=120)
    r = otbench.explore(sc)
    grid = m.step_grid(sc.M, 30)
    rm = m.run_metrics(r, grid, radius=50.0, eps=1e6)
    _, P = m.trajectory(r)
    assert math.isclose(rm.w[-1], m.w1(P, r.samples), rel_tol=1e-12)
    for k in range(sc.n_agents):
        assert math.isclose(rm.w_agents[-1, k], m.w1(m.trajectory(r, k)[1], r.samples), rel_tol=1e-12)
    assert np.isnan(rm.w_agents[0]).all() and rm.time_to_eps == grid[0]
    assert rm.contacts == len(r.contacts) and rm.T == r.T
    assert math.isclose(rm.ergodic[-1], ergodic_metric(FourierBasis(sc.domain), P, r.samples))
    with pytest.raises(ValueError, match="grid"):
        m.run_metrics(r, np.array([5, 3]), radius=1.0, eps=1.0)


def _cold_w1(points, samples):
    """A cold dense exact W1 (POT's network simplex on the full matrix), points merged in sorted order."""
    import ot

    pts, c = np.unique(points, axis=0, return_counts=True)
    return float(ot.emd2(c / c.sum(), np.full(len(samples), 1 / len(samples)), cdist(pts, samples),
                         numItermax=10_000_000))


def test_merged_points_keep_first_appearance_order_so_prefixes_stay_prefixes():
    """The distinct points of a prefix are a prefix of the distinct points of the whole, with their counts."""
    P = np.array([[3.0, 1.0], [0.0, 0.0], [3.0, 1.0], [5.0, 5.0], [0.0, 0.0], [2.0, 2.0]])
    pts, c = m._merged(P)
    assert pts.tolist() == [[3, 1], [0, 0], [5, 5], [2, 2]] and c.tolist() == [2, 2, 1, 1]
    pts3, c3 = m._merged(P[:3])
    assert pts3.tolist() == pts[:2].tolist() and c3.tolist() == [2, 1]


def test_warm_shortlist_w1_series_equals_cold_dense_solves():
    """Along a growing trajectory with repeated points, the shortlist series warm-started from the previous
    plan (dense_max=0 forces it) and the dense series both equal a cold dense solve to 1e-9 relative."""
    rng = np.random.default_rng(4)
    Y = rng.normal(500, 120, (300, 2))
    steps = rng.normal(0, 15, (900, 2))
    P = np.cumsum(steps, axis=0) + 500
    P[300:360] = P[299]  # (an agent standing still: one heavy merged point)
    prefixes = [P[:n] for n in (100, 299, 360, 600, 900)]
    warm, plan = m.w1_series(prefixes, Y, dense_max=0)
    dense, _ = m.w1_series(prefixes, Y, dense_max=10**9)
    cold = np.array([_cold_w1(Q, Y) for Q in prefixes])
    np.testing.assert_allclose(warm, cold, rtol=1e-9)
    np.testing.assert_allclose(dense, cold, rtol=1e-9)
    assert plan.shape == (len(m._merged(P)[0]), 300)


def test_run_metrics_w2_equals_a_dense_w2_of_the_visited_points():
    """run_metrics' W2 (the shortlist seeded with the W1 plan) equals POT's dense W2 of all visited points."""
    import ot

    sc = otbench.paper_scenario().replace(N=150, M=120)
    r = otbench.explore(sc, strategy="lloyd")
    rm = m.run_metrics(r, m.step_grid(sc.M, 60), radius=50.0, eps=1.0)
    pts, c = np.unique(m.trajectory(r)[1], axis=0, return_counts=True)
    ref = math.sqrt(ot.emd2(c / c.sum(), np.full(150, 1 / 150), cdist(pts, r.samples) ** 2, numItermax=10**7))
    assert math.isclose(rm.w2, ref, rel_tol=1e-9)
    assert math.isclose(rm.w[-1], _cold_w1(m.trajectory(r)[1], r.samples), rel_tol=1e-9)


def test_shortlist_w1_of_a_trajectory_far_from_the_map_equals_a_cold_dense_solve():
    """A trajectory far from the map (the kNN arcs all wrong): the multiscale-seeded shortlist series
    (dense_max=0 forces it), warm along two prefixes, gives the cold dense values to 1e-9."""
    rng = np.random.default_rng(6)
    Y = rng.normal(900, 40, (200, 2))
    P = rng.uniform(0, 300, (700, 2))
    vals, plan = m.w1_series([P[:300], P], Y, dense_max=0)
    assert math.isclose(vals[0], _cold_w1(P[:300], Y), rel_tol=1e-9)
    assert math.isclose(vals[1], _cold_w1(P, Y), rel_tol=1e-9) and plan.shape == (700, 200)
