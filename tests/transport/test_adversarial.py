"""Certificates against an exact rational W on adversarial inputs (issue 22): every solver, every init, both costs.

Each drawn instance has the Euclidean cost (W1) or the squared one (W2², exact in rationals): the example
budget is split between the costs, not doubled.

The reference is :func:`transport_oracle.exact_w` (exact integer network simplex with its own exact
certificate; imports nothing of otbench), computed on the arrays the problem stores (``p.a``, ``p.b``:
the masses whose W the certificate claims to bound). Every comparison is exact (``Fraction``). The
contract checked, for every answer, whatever its status:

* ``lower <= W <= upper`` (no slack: the bounds are theorems in floating point);
* ``lower <= upper``;
* ``status == "optimal"`` implies ``|value - W| <= 1e-9 W``.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis_strategies import (
    adversarial_transport_instances,
    assignment_instances,
    entropic_parameters,
    far_zero_mass_instances,
    last_bit_total_instances,
    mixed_scale_instances,
    near_duplicate_instances,
    shifted_potentials,
    single_point_instances,
    tie_instances,
    with_costs,
)
from transport_oracle import exact_w

from otbench.transport import TransportProblem, solve
from otbench.transport.certificate import certify
from otbench.transport.result import OPTIMAL_RTOL
from otbench.transport.solve import transport_solvers

#: Examples per solver and property: 300 under CI (``CI`` set), fewer in a local run.
EXAMPLES = 300 if os.environ.get("CI") else 100
SETTINGS = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])

AVAILABLE = {i.name: i for i in transport_solvers() if i.available}
EXACT = sorted(n for n, i in AVAILABLE.items() if i.exact)
ENTROPIC = sorted(n for n, i in AVAILABLE.items() if not i.exact)
INITS = ("knn", "multiscale", "multilevel")


def taken(p: TransportProblem, name: str) -> TransportProblem:
    """``p``, or the same arrays under the one cost solver ``name`` takes when it cannot take ``p``'s (grid-flow:
    the squared cost only), so that every exact solver meets every family."""
    costs = AVAILABLE[name].costs
    return p if p.cost in costs else TransportProblem(p.x, p.a, p.y, p.b, cost=costs[0])


def oracle(p: TransportProblem):
    """The exact W of the problem's stored arrays, for its cost."""
    return exact_w(p.x, p.a, p.y, p.b, power=p.power)


def assert_contract(r, w) -> None:
    """The certificate's contract for answer ``r`` against the exact ``w`` (module docstring)."""
    where = f"{r.solver} {r.status}: lower {r.lower!r} value {r.value!r} upper {r.upper!r}, W {float(w.w)!r}"
    assert r.lower <= r.upper, "lower > upper: " + where
    if r.status == "failed":
        assert r.message, where
    assert w.below(r.lower), f"lower above W by {w.excess_below(r.lower):.3g} W: " + where
    assert w.above(r.upper), f"upper below W by {w.excess_above(r.upper):.3g} W: " + where
    if r.status == "optimal":
        assert w.relative_error(r.value) <= OPTIMAL_RTOL, (
            f"optimal but {w.relative_error(r.value):.3g} W off: " + where)


@pytest.mark.parametrize("name", [n for n in EXACT if n != "assignment"])
@SETTINGS
@given(adversarial_transport_instances())
def test_exact_solvers_certify_adversarial_instances(name, inst):
    """Every exact solver's interval contains the exact W, and "optimal" is within 1e-9 W of it."""
    p = taken(inst.problem(), name)
    assert_contract(solve(p, name), oracle(p))


@pytest.mark.skipif("assignment" not in AVAILABLE, reason="scipy's linear_sum_assignment is not available")
@SETTINGS
@given(assignment_instances())
def test_assignment_certifies_adversarial_square_instances(inst):
    """The assignment solver keeps the contract on every family cut to n == m with uniform masses."""
    p = inst.problem()
    assert_contract(solve(p, "assignment"), oracle(p))


@pytest.mark.parametrize("init", INITS)
@SETTINGS
@given(adversarial_transport_instances(), st.sampled_from([1, 2, 20]), st.sampled_from([None, 1, 2]))
def test_every_shortlist_init_certifies_adversarial_instances(init, inst, k, cells):
    """emd-shortlist under each init, few neighbours and tiny grids included, keeps the contract."""
    p = inst.problem()
    assert_contract(solve(p, "emd-shortlist", init=init, k=k, cells=cells), oracle(p))


@pytest.mark.parametrize("name", ENTROPIC)
@SETTINGS
@given(adversarial_transport_instances(), entropic_parameters(max_iter_high=300))
def test_entropic_solvers_certify_any_epsilon_and_budget(name, inst, params):
    """Entropic solvers at epsilon 1e-9 ... 1e12 and max_iter 1 ... 300 keep the contract (failures honest)."""
    p = inst.problem()
    if name == "sinkhorn-eps-scaling":
        params = {**params, "max_iter": min(params["max_iter"], 20), "inner_iter": 20}
    takes = AVAILABLE[name].parameters  # (geomloss has no max_iter: its budget is its scaling)
    assert_contract(solve(p, name, **{k: v for k, v in params.items() if k in takes}), oracle(p))


@SETTINGS
@given(adversarial_transport_instances(), st.data())
def test_certify_bounds_w_from_any_plan_and_shifted_potentials(inst, data):
    """certify itself: from the exact dual shifted by up to 1e12 and a random plan, lower <= W <= upper."""
    p = inst.problem()
    w = oracle(p)
    u, v = data.draw(shifted_potentials(inst))
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    plan = rng.random((p.n, p.m)) * rng.integers(0, 2, (p.n, p.m)) * p.total
    for pots in ((u, v), (None, v), (u, None)):
        cert = certify(p, plan, pots)
        assert w.below(cert.lower), (pots is None, w.excess_below(cert.lower))
        assert w.above(cert.upper), w.excess_above(cert.upper)
        assert cert.lower <= cert.upper


@pytest.mark.parametrize("name", [n for n in ("emd", "sinkhorn-log") if n in AVAILABLE])
@SETTINGS
@given(with_costs(st.one_of(far_zero_mass_instances(), near_duplicate_instances())), st.data())
def test_potentials_init_with_huge_offsets_keep_the_contract(name, inst, data):
    """A valid optimal dual shifted by up to 1e12 as potentials_init never lifts lower above W."""
    p = inst.problem()
    u, v = data.draw(shifted_potentials(inst))
    params = {"potentials_init": (u, v)}
    if name == "sinkhorn-log":
        params.update(data.draw(entropic_parameters(max_iter_high=100)))
    assert_contract(solve(p, name, **params), oracle(p))


def _resolvable_instances():
    """The adversarial families whose costs double precision resolves after normalisation (all but the
    near-duplicates with a far shared point, whose W2^2 can be 1e-40 of the cost scale)."""
    return st.one_of(far_zero_mass_instances(), last_bit_total_instances(), mixed_scale_instances(),
                     tie_instances(), single_point_instances())


@pytest.mark.parametrize("name", [n for n in ("emd", "emd-shortlist") if n in AVAILABLE])
@settings(max_examples=EXAMPLES // 2, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(with_costs(_resolvable_instances(), costs=("sqeuclidean",)))
def test_exact_solvers_reach_the_exact_w2_squared(name, inst):
    """For the squared cost (exact rational W2^2), the network simplex's value is within 1e-9 W2^2 of the exact
    value on duplicates, zero masses, single points, ties, totals one ulp apart and scales 1e-9 ... 1e12, with
    the contract kept, wherever the largest cost times the total is within 1e4 of W2^2. (Beyond, rounding-level
    errors of the simplex's flows, and the plan bound's marginal residuals routed at the largest cost, weigh
    that cost: the value may be 1e-8 off and the answer "approximate"; its interval still holds W2^2.)"""
    p = inst.problem()
    w = oracle(p)
    assume(float(p.cost_scale) * p.total <= 1e4 * float(w.w))
    r = solve(p, name)
    assert w.relative_error(r.value) <= OPTIMAL_RTOL, (r.status, r.message, r.value, float(w.w))
    assert_contract(r, w)


# -- the five examples of issue 22, as regression tests -------------------------------------------


def _unit_clouds(seed=0, n=20):
    rng = np.random.default_rng(seed)
    return rng.random((n, 2)), rng.random((n, 2)), np.full(n, 1 / n)


@pytest.mark.parametrize("name", EXACT)
def test_issue22_far_zero_mass_point_does_not_loosen_optimal(name):
    """Example 1: a zero-mass point at (1e12, 1e12) changes neither W nor what "optimal" means."""
    x, y, u = _unit_clouds()
    p = taken(TransportProblem(np.vstack([x, [[1e12, 1e12]]]), np.append(u, 0.0), y, u), name)
    r = solve(p, name)
    w = oracle(p)
    assert p.cost != "euclidean" or math.isclose(float(w.w), 0.2265995132508669, rel_tol=1e-15)
    assert r.status == "optimal", (r.status, r.message)
    assert_contract(r, w)
    assert r.plan.shape == (21, 20) and r.potentials[0].shape == (21,)


def test_issue22_assignment_near_duplicates_is_optimal_relative_to_w():
    """Example 2: y = x + 1e-8 noise with a far shared point: "optimal" is relative to W (8.3e-8), not the scale."""
    rng = np.random.default_rng(4)
    n = 43
    x = rng.random((n - 1, 2))
    y = x + 1e-8 * rng.standard_normal((n - 1, 2))
    x, y = np.vstack([x, [[1e4, 0.0]]]), np.vstack([y, [[1e4, 0.0]]])
    w_mass = np.full(n, 7.3 / n)
    p = TransportProblem(x, w_mass, y, w_mass)
    w = oracle(p)
    for name in [n for n in ("assignment", "emd", "emd-shortlist") if n in AVAILABLE]:
        assert_contract(solve(p, name), w)


def test_issue22_broken_entropic_certificate_is_never_optimal():
    """Example 3: sinkhorn-log at epsilon 1e6 and one iteration, with a far zero-mass point: lower <= W <= upper."""
    rng = np.random.default_rng(3)
    x, y = rng.random((18, 2)), rng.random((34, 2))
    x = np.vstack([x, [[1e9, 1e9]]])
    a, b = np.append(np.full(18, 1 / 18), 0.0), np.full(34, 1 / 34)
    p = TransportProblem(x, a, y, b)
    r = solve(p, "sinkhorn-log", epsilon=1e6, max_iter=1)
    assert r.status != "optimal" or r.upper - r.lower <= 1e-9 * r.upper
    assert_contract(r, oracle(p))


def test_issue22_shortlist_multilevel_k1_near_duplicates():
    """Example 3 (shortlist): init="multilevel", k=1, cells=2 on near-duplicates with a far shared point."""
    rng = np.random.default_rng(7)
    x = rng.random((12, 2))
    y = x + 1e-8 * rng.standard_normal((12, 2))
    x, y = np.vstack([x, [[1e6, 1e6]]]), np.vstack([y, [[1e6, 1e6]]])
    w_mass = np.full(13, 1 / 13)
    p = TransportProblem(x, w_mass, y, w_mass)
    assert_contract(solve(p, "emd-shortlist", init="multilevel", k=1, cells=2), oracle(p))


def test_issue22_eps_scaling_at_huge_epsilon_keeps_lower_below_w():
    """Example 4: sinkhorn-eps-scaling at epsilon 1e12 on 16 x 6 points: lower stays below W."""
    rng = np.random.default_rng(11)
    x, y = rng.random((16, 2)), rng.random((6, 2))
    p = TransportProblem(x, np.full(16, 1 / 16), y, np.full(6, 1 / 6))
    assert_contract(solve(p, "sinkhorn-eps-scaling", epsilon=1e12), oracle(p))


def test_issue22_offset_potentials_with_totals_one_ulp_apart():
    """Example 4: an optimal dual shifted by +-1e12, totals 1.0 against 0.9999999999999998: lower <= W."""
    rng = np.random.default_rng(5)
    x, y = rng.random((5, 2)), rng.random((7, 2))
    a = np.full(5, 0.2)
    b = np.full(7, 1 / 7)
    p = TransportProblem(x, a, y, b)
    w = oracle(p)
    u0, v0 = (np.array([float(t) for t in q]) for q in (w.u, w.v))
    for s in (1e12, -1e12):
        for pots in ((u0 + s, v0 - s), (u0 + s, None), (None, v0 + s)):
            assert w.below(certify(p, None, pots).lower)
        r = solve(p, "sinkhorn-log", potentials_init=(u0 + s, v0 - s), max_iter=1)
        assert_contract(r, w)


def test_issue22_zero_masses_do_not_break_entropic_solvers():
    """Example 5: a = [.5, .5, 0, 0] is solved on the support by every entropic solver, with finite bounds."""
    rng = np.random.default_rng(2)
    x = np.vstack([rng.random((6, 2)), [[5.0, 5.0], [0.5, 0.5]]])
    y = rng.random((5, 2))
    p = TransportProblem(x, np.array([0.5, 0.5, 1.0, 0.25, 0.25, 0.5, 0.0, 0.0]) / 3, y, np.full(5, 0.2))
    w = oracle(p)
    for name in ENTROPIC:
        r = solve(p, name)
        assert r.status != "failed" and math.isfinite(r.upper) and math.isfinite(r.lower), (name, r.message)
        assert_contract(r, w)
        assert r.plan.shape == (8, 5)
        plan = r.plan.toarray() if hasattr(r.plan, "toarray") else np.asarray(r.plan)
        assert not plan[6:].any()


@pytest.mark.parametrize("name", [n for n in ("emd", "emd-shortlist", "highs-ot") if n in AVAILABLE])
@settings(max_examples=EXAMPLES // 5, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(adversarial_transport_instances(max_points=12))
def test_exact_solvers_certify_larger_adversarial_instances(name, inst):
    """The same contract on instances of up to 12 points a side (more degenerate bases, more ties)."""
    p = inst.problem()
    assert_contract(solve(p, name), oracle(p))
