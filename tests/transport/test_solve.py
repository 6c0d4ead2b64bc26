"""Tests of otbench.transport.solve: the exact choice, registry integration, warm starts, errors."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from otbench.registry import get_solver, list_solvers
from otbench.transport import TransportProblem, TransportResult, solve, transport_solvers
from otbench.transport.solve import pick_exact

NAMES = {"emd", "emd-shortlist", "highs-ot", "clarabel-ot", "sinkhorn-log", "sinkhorn-eps-scaling",
         "greenkhorn", "screenkhorn", "geomloss", "assignment"}


def cloud(n: int, m: int, seed: int = 0) -> TransportProblem:
    """Uniform clouds on the unit square."""
    rng = np.random.default_rng(seed)
    return TransportProblem.from_arrays(rng.random((n, 2)), None, rng.random((m, 2)), None)


def test_registry_lists_both_kinds_and_the_default_stays_step():
    """list_solvers() keeps listing only step solvers; problem=None adds the transport ones, by their kind."""
    step = {i.name for i in list_solvers()}
    both = {i.name: i.problem for i in list_solvers(problem=None)}
    assert "greedy" in step and not (NAMES & step)
    assert NAMES <= set(both) and all(both[n] == "transport" for n in NAMES) and both["greedy"] == "step"
    assert {i.name for i in transport_solvers()} == {n for n, k in both.items() if k == "transport"}
    with pytest.raises(ValueError, match="problem must be one of"):
        list_solvers(problem="lp")


def test_exact_picks_emd_when_dense_fits_else_shortlist():
    """solve(..., "exact") takes emd within the memory budget and emd-shortlist beyond it, same value."""
    p = cloud(200, 150)
    assert pick_exact(p) == "emd"
    per_pair = sys.modules[type(get_solver("emd")).__module__].BYTES_PER_PAIR
    assert per_pair >= 40  # measured 40-41 B a pair (benchmarks/bench_emd_memory.py), not the 16 B of C and plan
    assert pick_exact(p, memory_bytes=per_pair * 200 * 150) == "emd-shortlist"
    r1, r2 = solve(p), solve(p, memory_bytes=1000)
    assert (r1.solver, r2.solver) == ("emd", "emd-shortlist")
    assert isinstance(r1, TransportResult) and r1.certified and r2.certified
    assert abs(r1.value - r2.value) <= 1e-9 * r1.value


def test_exact_picks_grid_flow_for_w2_on_images_only():
    """W2² on a 20 x 20 image goes to grid-flow (its graph 1/10 of the pairs), with the same value as dense emd;
    W1 on it, W2² on scattered points, and a call with a parameter grid-flow lacks stay off grid-flow."""
    rng = np.random.default_rng(0)
    g = np.array([(i, j) for i in range(20) for j in range(20)], float)
    a, b = rng.random(400), rng.random(400)
    img = TransportProblem(g, a / a.sum(), g, b / b.sum(), cost="sqeuclidean")
    assert pick_exact(img) == "grid-flow"
    r, ref = solve(img), solve(img, "emd")
    assert r.solver == "grid-flow" and r.status == "optimal" and abs(r.value - ref.value) <= 1e-9 * ref.value
    assert pick_exact(TransportProblem(g, a / a.sum(), g, b / b.sum())) != "grid-flow"
    scattered = cloud(300, 300)
    assert pick_exact(TransportProblem(scattered.x, scattered.a, scattered.y, scattered.b, cost="sqeuclidean")) == "emd"
    assert solve(img, potentials_init=ref.potentials).solver == "emd"


def test_warm_starts_give_the_same_certified_value():
    """emd's potentials_init and emd-shortlist's plan_init (a previous step's answer) keep the exact value."""
    p = cloud(300, 250, 1)
    prev = solve(p, "emd")
    q = TransportProblem.from_arrays(np.vstack([p.x, [[0.5, 0.5]]]), None, p.y, None)  # one more point
    ref = solve(q, "emd")
    u0 = np.append(prev.potentials[0], prev.potentials[0].mean())
    warm = solve(q, "emd", potentials_init=(u0, prev.potentials[1]))
    short = solve(q, "emd-shortlist", plan_init=prev.plan)
    for r in (warm, short):
        assert r.certified and abs(r.value - ref.value) <= 1e-9 * ref.value


def test_unknown_step_or_unavailable_solver_is_a_clear_value_error():
    """Unknown names, step-solver names and bad parameters raise ValueError saying what is wrong."""
    p = cloud(5, 5)
    with pytest.raises(ValueError, match="unknown solver"):
        solve(p, "no-such-solver")
    with pytest.raises(ValueError, match="per-step LP"):
        solve(p, "greedy")
    with pytest.raises(ValueError, match="unknown parameter"):
        solve(p, "emd", bogus=1)
    with pytest.raises(ValueError, match="epsilon must be"):
        solve(p, "sinkhorn-log", epsilon=-1.0)
    with pytest.raises(TypeError, match="TransportProblem"):
        get_solver("emd").solve("not a problem")


def test_emd_fits_reports_the_memory_it_needs():
    """emd.fits says no, with the GiB it would need, beyond the budget; emd-shortlist still fits."""
    p = cloud(100, 100)
    ok, why = get_solver("emd").fits(p, memory_bytes=1000)
    assert not ok and "GiB" in why
    assert get_solver("emd-shortlist").fits(p, memory_bytes=2**30)[0]


def test_result_gap_properties_and_dict():
    """gap, relative_gap and certified follow lower and upper; to_dict is JSON-ready."""
    import json

    r = solve(cloud(20, 30))
    assert r.gap == r.upper - r.lower and r.certified
    d = json.loads(json.dumps(r.to_dict()))
    assert d["status"] == "optimal" and d["value"] == r.value and d["solver"] == "emd"
    with pytest.raises(ValueError, match="status"):
        TransportResult(1.0, 0.0, 2.0, "great", "x")
    loose = TransportResult(1.5, 1.0, 2.0, "approximate", "x")
    assert loose.gap == 1.0 and loose.relative_gap == 0.5 and not loose.certified


def test_peak_memory_is_traced_only_when_tracemalloc_runs():
    """peak_memory is None normally and a positive byte count under tracemalloc."""
    import tracemalloc

    p = cloud(50, 60)
    assert solve(p).peak_memory is None
    tracemalloc.start()
    try:
        assert solve(p).peak_memory > 50 * 60 * 8
    finally:
        tracemalloc.stop()


def test_sinkhorn_warm_start_from_its_own_potentials_converges_at_once():
    """sinkhorn-log restarted from its own potentials (problem units) needs far fewer iterations."""
    rng = np.random.default_rng(8)
    p = TransportProblem.from_arrays(rng.random((40, 2)) * 100, None, rng.random((30, 2)) * 100, None)
    cold = solve(p, "sinkhorn-log", epsilon=0.05, max_iter=5000, stop_threshold=1e-10)
    import ot

    unit = p.normalized()
    _, log = ot.bregman.sinkhorn_log(unit.a, unit.b, unit.cost_matrix(), 0.05, numItermax=5000, stopThr=1e-10,
                                     log=True)
    f, g = 0.05 * log["log_u"] * p.cost_scale, 0.05 * log["log_v"] * p.cost_scale
    warm = solve(p, "sinkhorn-log", epsilon=0.05, max_iter=5000, stop_threshold=1e-10, potentials_init=(f, g))
    assert warm.iterations < cold.iterations / 3
    assert abs(warm.upper - cold.upper) <= 1e-6 * cold.upper


def test_solver_that_cannot_take_the_cost_is_refused_in_one_line(monkeypatch):
    """solve() refuses a solver whose costs lack the problem's cost, naming both, before any work."""
    from otbench.registry import solver_class

    p = TransportProblem.from_arrays([[0.0, 0.0]], None, [[3.0, 4.0]], None, cost="sqeuclidean")
    monkeypatch.setattr(solver_class("emd"), "costs", ("euclidean",))
    with pytest.raises(ValueError, match=r"solver 'emd' cannot take cost 'sqeuclidean' \(it takes: euclidean"):
        solve(p, "emd")
    with pytest.raises(ValueError, match="cannot take cost"):
        get_solver("emd").solve(p)


def test_every_transport_solver_declares_its_costs():
    """The registry lists each transport solver's costs, every one a known cost, and the exact ones take both."""
    from otbench.transport.problem import COSTS

    for info in transport_solvers():
        assert info.costs and set(info.costs) <= set(COSTS), info
    assert {"euclidean", "sqeuclidean"} <= set(next(i for i in transport_solvers() if i.name == "emd").costs)


def test_result_says_what_its_value_is_and_gives_the_distance():
    """A W2^2 solve has quantity "W2^2", distance sqrt(value) and an outward-rounded interval on W2 holding it;
    a W1 solve's distance is its value."""
    import math

    p = TransportProblem.from_arrays([[0.0, 0.0], [1.0, 0.0]], None, [[0.0, 1.0]], None, cost="sqeuclidean")
    r = solve(p)
    assert r.quantity == "W2^2" and r.distance_name == "W2" and r.value == pytest.approx(1.5)
    lo, hi = r.distance_interval
    assert lo <= math.sqrt(1.5) <= hi and r.distance == math.sqrt(r.value)
    assert lo * lo <= r.lower and hi * hi >= r.upper
    d = r.to_dict()
    assert d["quantity"] == "W2^2" and d["distance_name"] == "W2" and d["distance_upper"] == hi
    w1 = solve(p.with_cost("euclidean"))
    assert w1.quantity == "W1" and w1.distance == w1.value and w1.distance_interval == (w1.lower, w1.upper)
    with pytest.raises(ValueError, match="quantity must be one of"):
        TransportResult(1.0, 0.0, 2.0, "approximate", "x", quantity="W3")


def test_exact_falls_back_from_grid_flow_when_it_is_unavailable(monkeypatch):
    """Where grid-flow cannot be had (its requirement missing: the registry refuses it), W2² on an image goes to
    the next rule's solver instead of failing."""
    import otbench.registry as registry
    from otbench.errors import InputError

    rng = np.random.default_rng(1)
    g = np.array([(i, j) for i in range(20) for j in range(20)], float)
    a, b = rng.random(400), rng.random(400)
    img = TransportProblem(g, a / a.sum(), g, b / b.sum(), cost="sqeuclidean")
    real = registry.get_solver

    def refuse(name, **params):
        if name == "grid-flow":
            raise InputError("solver 'grid-flow' is unavailable: missing module(s) pylmcf")
        return real(name, **params)

    monkeypatch.setattr(registry, "get_solver", refuse)
    assert pick_exact(img) == "emd"
