"""The LEMON solvers (solvers/transport/lemon.py): exact W through pylmcf, certified on the real costs."""

from __future__ import annotations

import sys
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis_strategies import adversarial_transport_instances, transport_problems
from transport_oracle import exact_w

from otbench.errors import InputError
from otbench.registry import list_solvers
from otbench.transport import TransportProblem, solve
from otbench.transport.result import OPTIMAL_RTOL

pytest.importorskip("pylmcf")

LEMON = ("lemon-simplex", "lemon-costscaling")
ALL = LEMON + ("lemon-shortlist",)
FEW = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _lemon_module():
    from otbench.registry import solver_class

    return sys.modules[solver_class("lemon-simplex").__module__]


@pytest.mark.parametrize("name", LEMON)
@FEW
@given(transport_problems(max_points=8))
def test_lemon_agrees_with_emd_to_1e9(name, p):
    """Each LEMON solver certifies the optimum and its value is emd's to 1e-9 relative (both costs drawn)."""
    ref, r = solve(p, "emd"), solve(p, name)
    assert r.status == "optimal", (r.message, r.gap)
    assert abs(r.value - ref.value) <= OPTIMAL_RTOL * max(ref.value, 1e-300) + 1e-300, (r.value, ref.value)


@pytest.mark.parametrize("name", LEMON)
@FEW
@given(adversarial_transport_instances())
def test_lemon_interval_contains_the_exact_w(name, inst):
    """On zero masses, duplicates, ties, single points and mixed scales, for W1 and W2², the interval holds the
    rational W."""
    p = inst.problem()
    w = exact_w(p.x, p.a, p.y, p.b, p.power)
    r = solve(p, name)
    assert w.below(r.lower) and w.above(r.upper), (r.lower, r.upper, float(w.w))
    if r.status == "optimal":
        assert w.relative_error(r.value) <= OPTIMAL_RTOL


@pytest.mark.parametrize("name", LEMON)
def test_zero_masses_duplicates_and_single_points(name):
    """Zero masses, a duplicated point and a single source: optimal and equal to emd to 1e-9."""
    x = np.array([[0.0, 0.0], [0.3, 0.1], [0.3, 0.1], [5.0, 5.0]])
    a = np.array([0.25, 0.5, 0.25, 0.0])
    y = np.array([[0.3, 0.1], [1.0, 0.0], [0.0, 1.0]])
    b = np.array([0.0, 0.6, 0.4])
    for p in (TransportProblem(x, a, y, b), TransportProblem(x[:1], [1.0], y, b)):
        ref, r = solve(p, "emd"), solve(p, name)
        assert r.status == "optimal" and abs(r.value - ref.value) <= OPTIMAL_RTOL * ref.value, (r.value, ref.value)


@pytest.mark.parametrize("name", LEMON)
def test_identical_measures_are_polished_to_zero(name):
    """W = 0 needs a gap of 0, beyond any integer quantisation: the ot.emd polish certifies it exactly."""
    x = np.random.default_rng(3).random((15, 2))
    p = TransportProblem(x, np.full(15, 1 / 15), x, np.full(15, 1 / 15))
    r = solve(p, name)
    assert (r.status, r.value, r.info["polished"]) == ("optimal", 0.0, True)
    unpolished = solve(p, name, polish=False)
    assert unpolished.lower <= 0.0 <= unpolished.upper and not unpolished.info["polished"]


def test_quantisation_gap_is_measured_small():
    """On 300 random points the certified relative gap of the quantised answer is far below 1e-9, unpolished."""
    rng = np.random.default_rng(0)
    a = rng.random(300) + 0.1
    p = TransportProblem(rng.random((300, 2)), a, rng.random((280, 2)), np.full(280, a.sum() / 280))
    r = solve(p, "lemon-simplex", polish=False)
    assert r.status == "optimal" and r.gap <= 1e-11 * r.value, r.gap / r.value


@given(st.lists(st.floats(0, 1e6), min_size=1, max_size=40).filter(lambda w: sum(w) > 0), st.integers(16, 61))
@settings(max_examples=60, deadline=None)
def test_integer_masses_sum_exactly_and_round_each_mass(w, bits):
    """Integer masses are >= 0, sum to exactly 2**bits and are each within 1 + 2**(bits - 52) units of the
    exact w_i / sum(w) * 2**bits (one unit of rounding plus the float rounding of the scaled value)."""
    q = _lemon_module().integer_masses(np.array(w), bits)
    assert q.dtype == np.int64 and (q >= 0).all() and int(q.sum()) == 2**bits
    total = sum(Fraction(t) for t in w)
    for wi, qi in zip(w, q):
        assert abs(Fraction(wi) / total * 2**bits - int(qi)) <= 1 + 2.0 ** (bits - 52)


@pytest.mark.parametrize("params", [{"cost_bits": 99}, {"mass_bits": 3}, {"time_limit": -1.0}, {"polish": 2}])
def test_parameters_are_checked_before_work(params):
    """A parameter outside its range is one InputError naming it."""
    p = TransportProblem([[0.0, 0.0]], [1.0], [[1.0, 0.0]], [1.0])
    with pytest.raises((InputError, TypeError), match=next(iter(params))):
        solve(p, "lemon-simplex", **params)


def test_cost_scaling_caps_its_mass_bits():
    """Cost scaling refuses 2**60 supplies (measured to run for minutes), accepting at most 2**48."""
    p = TransportProblem([[0.0, 0.0]], [1.0], [[1.0, 0.0]], [1.0])
    with pytest.raises(InputError, match="mass_bits"):
        solve(p, "lemon-costscaling", mass_bits=60)


def test_time_limit_reached_is_a_timeout():
    """A time_limit already spent when the graph is built ends as "timeout", never "optimal"."""
    rng = np.random.default_rng(1)
    p = TransportProblem(rng.random((50, 2)), np.ones(50), rng.random((50, 2)), np.ones(50))
    assert solve(p, "lemon-simplex", time_limit=1e-9).status == "timeout"


def test_unavailable_without_pylmcf(monkeypatch):
    """Where pylmcf cannot be imported the three solvers are listed unavailable and a solve is one InputError."""
    monkeypatch.setitem(sys.modules, "pylmcf", None)
    infos = {i.name: i for i in list_solvers("transport")}
    for name in ALL:
        assert not infos[name].available and "pylmcf" in infos[name].reason
    p = TransportProblem([[0.0, 0.0]], [1.0], [[1.0, 0.0]], [1.0])
    with pytest.raises(InputError, match="unavailable"):
        solve(p, "lemon-simplex")


@pytest.mark.parametrize("warm", [True, False])
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(transport_problems(max_points=8))
def test_lemon_shortlist_agrees_with_emd_to_1e9(warm, p):
    """lemon-shortlist, warm between rounds or rebuilt cold, certifies the optimum and equals emd to 1e-9."""
    ref, r = solve(p, "emd"), solve(p, "lemon-shortlist", warm_start=warm, k=1)
    assert abs(r.value - ref.value) <= OPTIMAL_RTOL * ref.value + 1e-300, (r.value, ref.value)
    assert r.status == "optimal" or ref.value == 0.0, (r.status, r.message)


def test_lemon_shortlist_continues_warm_from_the_pool():
    """With k = 2 the first shortlist misses optimal arcs; arcs found in the pool are opened and re-solved warm."""
    rng = np.random.default_rng(2)
    p = TransportProblem(rng.random((300, 2)), np.ones(300), rng.random((300, 2)), np.ones(300))
    r = solve(p, "lemon-shortlist", k=2, pool=10, warm_start=True)
    assert r.status == "optimal" and abs(r.value - solve(p, "emd").value) <= OPTIMAL_RTOL * r.value
    assert r.info["rounds"] > 1 and r.info["warm_starts"] >= 1, r.info


def test_lemon_shortlist_first_shortlist_routes_the_integer_masses():
    """Masses of 1/5 round to integers that are not equal in x order; with k = 1 the first shortlist must still
    hold a plan of those integer masses (its north-west-corner arcs are built on them), so no solve is
    infeasible and each equals emd."""
    for seed in range(20):
        rng = np.random.default_rng(seed)
        p = TransportProblem.from_arrays(rng.random((5, 2)), None, rng.random((5, 2)), None)
        r, ref = solve(p, "lemon-shortlist", k=1), solve(p, "emd")
        assert r.status == "optimal" and abs(r.value - ref.value) <= OPTIMAL_RTOL * ref.value, (seed, r.message)


def test_lemon_shortlist_equal_measures_give_zero():
    """Equal measures whose masses (1/6) do not split evenly into LEMON's integer units: the integer plan moves
    a unit of mass off the diagonal, the polish on the shortlist gives W = 0 exactly, as emd does."""
    rng = np.random.default_rng(0)
    x = rng.random((6, 2)) * 1e-8
    a = np.full(6, 1 / 6)
    for cost in ("euclidean", "sqeuclidean"):
        p = TransportProblem(x, a, x.copy(), a.copy(), cost=cost)
        for warm in (False, True):
            r = solve(p, "lemon-shortlist", k=1, warm_start=warm)
            assert r.value == 0.0 and r.status == "optimal" and r.info["polished"], (r.value, r.status, r.info)


def _near_equal_with_outlier():
    """Two near-equal clouds and one far point in both: W is ~1e-7 of the cost scale, so the quantisation's
    a priori error exceeds the tolerance and the answer is polished."""
    rng = np.random.default_rng(3)
    x = np.vstack([rng.random((40, 2)), [[1000.0, 1000.0]]])
    y = x + np.vstack([rng.normal(0, 1e-3, (40, 2)), [[0.0, 0.0]]])
    return TransportProblem(x, np.full(41, 1 / 41), y, np.full(41, 1 / 41))


@pytest.mark.parametrize("name", ["lemon-simplex", "lemon-shortlist"])
def test_a_polish_that_stops_short_keeps_lemons_answer(name, monkeypatch):
    """POT's polish cut off after one iteration (its limit stops it short of the optimum on large shortlists):
    LEMON's own answer is kept, its interval holds the exact W and is as narrow as the quantisation allows."""
    import ot

    p = _near_equal_with_outlier()
    assert solve(p, name).info["polished"]  # (the instance does call for the polish)
    mod = _lemon_module()
    emd = ot.emd
    monkeypatch.setattr(mod, "POLISH_MAX_ITER", 1)
    monkeypatch.setattr(ot, "emd", lambda *a, **kw: emd(*a, **{**kw, "numItermax": 1}))
    r = solve(p, name)
    assert not r.info["polished"] and r.info["polish_stopped"], r.info
    w = exact_w(p.x, p.a, p.y, p.b, p.power)
    assert w.below(r.lower) and w.above(r.upper), (r.lower, r.upper, float(w.w))
    assert r.upper - r.lower <= r.info["a_priori_gap"], (r.upper - r.lower, r.info["a_priori_gap"])
