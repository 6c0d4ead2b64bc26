"""Tests of otbench.transport.shared: W1 without the mass both sides hold at the same points, certified on
the whole problem (against the exact rational oracle), and the default exact choice that uses it."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis_strategies import shared_point_instances
from transport_oracle import exact_w

from otbench.transport import TransportProblem, solve
from otbench.transport.result import OPTIMAL_RTOL
from otbench.transport.shared import SharedMass
from otbench.transport.solve import DENSE_PAIRS, exact_choice, pick_exact

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def images(side: int, seed: int = 0, cost: str = "euclidean") -> TransportProblem:
    """Two random images on the same ``side x side`` pixel grid (DOTmark's reading), some pixels zero."""
    rng = np.random.default_rng(seed)
    g = np.array([(i, j) for i in range(side) for j in range(side)], dtype=float)
    a, b = rng.random(side * side), rng.random(side * side)
    a[rng.random(side * side) < 0.2] = 0.0
    return TransportProblem(g, a / a.sum(), g, b / b.sum(), cost=cost)


@pytest.mark.parametrize("name", ["emd", "emd-shortlist"])
@SETTINGS
@given(shared_point_instances())
def test_the_reduced_solve_is_certified_exact_on_the_whole_problem(name, inst):
    """With ``shared=True`` the interval holds the oracle's exact W1 of the given arrays, and closes on it
    (for W = 0 with a point's mass split in two the certificate's summation bound leaves an upper bound of
    rounding size, as for dense emd: it must be that small)."""
    p = inst.problem()
    w = exact_w(p.x, p.a, p.y, p.b, power=1)
    r = solve(p, name, shared=True)
    assert r.lower <= r.upper
    assert w.below(r.lower) and w.above(r.upper), (r.lower, r.upper, float(w.w))
    if w.w == 0:
        assert r.lower == 0 and r.upper <= 1e-12 * p.total * p.cost_scale, (r.lower, r.upper)
        return
    assert r.status == "optimal" and w.relative_error(r.value) <= OPTIMAL_RTOL, (r.status, r.value, float(w.w))


@SETTINGS
@given(shared_point_instances())
def test_the_lifted_plan_keeps_the_marginals(inst):
    """The reduced problem's optimal plan, lifted, has the given masses as its row and column sums
    (repeated points included), and only nonnegative entries."""
    p = inst.problem()
    sh = SharedMass(p)
    assume(sh.applies)
    plan = None
    if sh.problem is not None:
        plan = solve(sh.problem, "emd").plan
    lifted = sh.plan_out(plan).tocsr()
    tol = 1e-12 * p.total
    assert lifted.data.min(initial=0.0) >= 0
    np.testing.assert_allclose(np.asarray(lifted.sum(axis=1)).ravel(), p.a, atol=tol)
    np.testing.assert_allclose(np.asarray(lifted.sum(axis=0)).ravel(), p.b, atol=tol)


def test_equal_measures_give_zero_without_a_solve():
    """``a == b`` on the same points (an image against itself, a huge offset): W1 = 0, certified optimal."""
    p0 = images(6, 1)
    p = TransportProblem(p0.x + 1e9, p0.a, p0.x + 1e9, p0.a)
    sh = SharedMass(p)
    assert sh.applies and sh.problem is None and sh.sizes() == (0, 0)
    r = solve(p)
    assert r.status == "optimal" and r.value == 0.0 and r.lower == 0.0 and r.upper == 0.0
    assert r.info["shared"]["n"] == 0


def test_images_reduce_to_disjoint_sources_and_sinks():
    """On one pixel grid the reduced problem's sources and sinks are disjoint pixels, and each side keeps
    only the pixels where its mass exceeds the other's."""
    p = images(8, 2)
    sh = SharedMass(p)
    src = {tuple(r) for r in sh.problem.x}
    snk = {tuple(r) for r in sh.problem.y}
    assert not (src & snk)
    assert len(src) == int((p.a > p.b).sum()) and len(snk) == int((p.b > p.a).sum())
    assert sh.shared == pytest.approx(np.minimum(p.a, p.b).sum(), rel=1e-12)


def test_the_shared_mass_is_refused_for_the_squared_cost():
    """W2² is not a metric: the reduction refuses it with one line naming the cost."""
    with pytest.raises(ValueError, match="cost must be 'euclidean'"):
        SharedMass(images(3, cost="sqeuclidean"))


def test_default_exact_reduces_w1_and_agrees_with_dense_emd():
    """solve(p) on two images (W1) runs emd on the reduced problem (its sizes in info) and gives dense
    emd's value on the whole problem; W2² is solved whole."""
    p = images(12, 3)
    assert exact_choice(p) == ("emd", {"shared": True})
    r, ref = solve(p), solve(p, "emd")
    assert r.certified and ref.certified and r.solver == "emd"
    assert r.info["shared"]["n"] < p.n and r.info["shared"]["m"] < p.m
    assert abs(r.value - ref.value) <= 1e-9 * ref.value
    q = images(12, 3, cost="sqeuclidean")
    assert exact_choice(q) == ("emd", {})
    assert "shared" not in solve(q).info


def test_default_exact_takes_the_multilevel_shortlist_beyond_dense_pairs():
    """Past DENSE_PAIRS pairs (after the reduction) "exact" picks emd-shortlist with multilevel potentials;
    within it, emd, or the shortlist when the dense matrices do not fit the memory budget."""
    rng = np.random.default_rng(4)
    side = int(np.sqrt(DENSE_PAIRS)) + 10
    big = TransportProblem.from_arrays(rng.random((side, 2)), None, rng.random((side, 2)), None,
                                       cost="sqeuclidean")
    assert exact_choice(big) == ("emd-shortlist", {"init": "multilevel"})
    small = images(10, 5)
    assert pick_exact(small) == "emd" and pick_exact(small, memory_bytes=1000) == "emd-shortlist"
    r = solve(small, memory_bytes=1000)
    assert r.solver == "emd-shortlist" and r.certified and "shared" in r.info


def test_a_warm_start_solves_the_whole_problem():
    """potentials_init is in the whole problem's indices: with one, shared=True solves it unreduced, same W."""
    p = images(7, 6)
    ref = solve(p, "emd")
    r = solve(p, "emd", shared=True, potentials_init=ref.potentials)
    assert r.certified and "shared" not in r.info and abs(r.value - ref.value) <= 1e-9 * ref.value


def test_default_exact_takes_the_multiscale_shortlist_for_mid_sized_reduced_images():
    """Two 32 x 32 images (W1): reduced to between SHARED_DENSE_PAIRS and MULTISCALE_PAIRS pairs, "exact" picks
    emd-shortlist from a coarse plan (init multiscale) on the reduced problem, certified optimal and equal to
    dense emd on the whole problem to 1e-9; W2² of the same images is not reduced and takes no multiscale start."""
    from otbench.transport.solve import MULTISCALE_PAIRS, SHARED_DENSE_PAIRS

    p = images(32, 7)
    solver, params = exact_choice(p)
    assert (solver, params) == ("emd-shortlist", {"shared": True, "init": "multiscale"})
    r, ref = solve(p), solve(p, "emd")
    assert SHARED_DENSE_PAIRS < r.info["shared"]["n"] * r.info["shared"]["m"] <= MULTISCALE_PAIRS
    assert r.status == "optimal" and r.info["init"] == "multiscale"
    assert abs(r.value - ref.value) <= 1e-9 * ref.value
    assert exact_choice(p.with_cost("sqeuclidean"))[1].get("init") != "multiscale"
