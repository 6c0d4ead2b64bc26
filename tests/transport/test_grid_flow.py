"""grid-flow (solvers/transport/grid.py): exact W2² on image grids by LEMON on the three-layer graph."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis_strategies import lattice_problems
from transport_oracle import exact_w

from otbench.errors import InputError
from otbench.transport import TransportProblem, solve
from otbench.transport.grid_levels import cost_scale, pyramid
from otbench.transport.result import OPTIMAL_RTOL

pytest.importorskip("pylmcf")

FEW = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _image(seed: int, side: int, smooth: bool = True):
    """Two random images of side ``side`` as a squared-cost problem (pixel coordinates, masses summing to 1)."""
    rng = np.random.default_rng(seed)
    g = np.array([(i, j) for i in range(side) for j in range(side)], float)
    a, b = rng.random(len(g)), rng.random(len(g))
    if smooth:
        a, b = a + np.sin(g[:, 0] / 3) + 1, b + np.cos(g[:, 1] / 4) + 1
    return TransportProblem(g, a / a.sum(), g, b / b.sum(), cost="sqeuclidean")


@FEW
@given(lattice_problems(), st.sampled_from([10**9, 40, 4]), st.sampled_from([(4, 3), (1, 1), (2, 1)]))
def test_grid_flow_is_optimal_and_equals_the_exact_w(p, coarsest, shortlist):
    """On lattices (real spacings, zero masses, duplicates included), from one level or many, with tiny shortlists
    and pools (rebuilds), grid-flow certifies the optimum and its value is the exact rational W2² to 1e-9."""
    k, pool = shortlist
    r = solve(p, "grid-flow", coarsest_arcs=coarsest, k=k, pool=pool)
    w = exact_w(p.x, p.a, p.y, p.b, power=2)
    assert w.below(r.lower) and w.above(r.upper), (r.lower, float(w.w), r.upper)
    assert r.status == "optimal", (r.message, r.gap, r.info)
    assert w.relative_error(r.value) <= OPTIMAL_RTOL


@pytest.mark.parametrize("seed,side,smooth", [(0, 24, True), (1, 20, False), (2, 33, True)])
def test_grid_flow_equals_dense_emd_on_images_through_several_levels(seed, side, smooth):
    """Images of 400-1089 pixels solved coarse to fine (several levels, the shortlist grown by the exact check)
    give POT's dense W2² to 1e-9 relative."""
    p = _image(seed, side, smooth)
    r = solve(p, "grid-flow", coarsest_arcs=2000)
    ref = solve(p, "emd")
    assert len(r.info["levels"]) >= 2
    assert r.status == "optimal" and abs(r.value - ref.value) <= OPTIMAL_RTOL * ref.value, (r.value, ref.value)


def test_grid_flow_levels_shrink_by_two_per_axis():
    """pyramid bins the points 2 x 2 per level until the graph is at most coarsest_arcs, masses kept."""
    p = _image(3, 32)
    levels = pyramid(p.x, p.a, p.y, p.b, 2000)
    assert [len(lev[0]) for lev in levels] == [1024, 256, 64]
    assert all(abs(lev[1].sum() - 1) < 1e-12 and abs(lev[3].sum() - 1) < 1e-12 for lev in levels)
    assert all(lev[4].max() == len(nxt[0]) - 1 for lev, nxt in zip(levels, levels[1:]))


def test_integer_grids_get_exact_integer_costs():
    """Integer coordinates keep the costs exact (scale 1); real spacings are scaled to 2**cost_bits."""
    g = np.array([[0.0, 0.0], [3.0, 1.0]])
    assert cost_scale(g, g, 40) == 1.0
    assert cost_scale(g * 0.5, g, 40) == 2.0**40 / 9.0


def test_grid_flow_refuses_the_euclidean_cost_in_one_line():
    """W1 is not separable: asking grid-flow for it is one InputError naming the solver and the cost."""
    p = _image(0, 4)
    with pytest.raises(InputError, match=r"solver 'grid-flow' cannot take cost 'euclidean'"):
        solve(TransportProblem(p.x, p.a, p.y, p.b), "grid-flow")


def test_grid_flow_time_limit_keeps_a_certified_interval():
    """A time limit reached after the first solve stops the rounds; the answer still brackets the exact W2²."""
    p = _image(4, 24)
    r = solve(p, "grid-flow", coarsest_arcs=2000, k=1, pool=1, time_limit=1e-9)
    ref = solve(p, "emd")
    assert r.lower <= ref.value * (1 + 1e-12) and r.upper >= ref.value * (1 - 1e-12)
    assert r.status in {"optimal", "timeout"}


def test_grid_flow_fits_counts_the_three_layer_arcs():
    """fits refuses a problem whose graph exceeds the memory budget and names the graph."""
    from otbench.registry import get_solver

    ok, why = get_solver("grid-flow").fits(_image(0, 16), memory_bytes=1000)
    assert not ok and "three-layer graph" in why
    assert get_solver("grid-flow").fits(_image(0, 16))[0]
