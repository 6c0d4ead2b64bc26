"""Tests of otbench.transport.certificate: c-transforms, rounding onto marginals, bounds."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis_strategies import transport_problems

from otbench.transport import TransportProblem, certificate, solve
from otbench.transport.certificate import (
    certify,
    feasible_potentials,
    northwest_corner,
    reduced_cost_violations,
    round_to_marginals,
)


def numpy_only(monkeypatch):
    """Force the numpy reference path (no numba kernels)."""
    monkeypatch.setattr(certificate, "_kern", lambda: None)


@given(transport_problems(max_points=10), st.integers(0, 2**31))
def test_c_transformed_potentials_are_feasible_for_every_pair(p, seed):
    """feasible_potentials(any v) satisfies u_i + v_j <= C_ij over all pairs (to rounding)."""
    rng = np.random.default_rng(seed)
    v = rng.normal(size=p.m) * p.cost_scale
    u, v2 = feasible_potentials(p, v=v)
    C = p.cost_matrix()
    assert np.all(u[:, None] + v2[None, :] <= C + 1e-12 * p.cost_scale)
    u3, v3 = feasible_potentials(p, u=rng.normal(size=p.n) * p.cost_scale)
    assert np.all(u3[:, None] + v3[None, :] <= C + 1e-12 * p.cost_scale)


@pytest.mark.parametrize("cost", ["euclidean", "sqeuclidean"])
def test_compiled_and_numpy_c_transforms_agree(monkeypatch, cost):
    """The numba kernels give the numpy reference's c-transforms and violations (to an ulp of the costs), for
    either cost."""
    rng = np.random.default_rng(0)
    p = TransportProblem.from_arrays(rng.random((70, 2)), None, rng.random((90, 2)), None, cost=cost)
    v = rng.random(90)
    u_fast, v_fast = feasible_potentials(p, v=v)
    r_fast = reduced_cost_violations(p, u_fast * 0 + 0.3, v_fast * 0 + 0.3, 1e-12, per_row=5)
    numpy_only(monkeypatch)
    u_ref, v_ref = feasible_potentials(p, v=v)
    r_ref = reduced_cost_violations(p, u_fast * 0 + 0.3, v_fast * 0 + 0.3, 1e-12, per_row=5)
    assert np.allclose(u_fast, u_ref, atol=1e-14) and np.allclose(v_fast, v_ref, atol=1e-14)
    assert len(r_fast[0]) == len(r_ref[0]) > 0
    assert set(zip(r_fast[0].tolist(), r_fast[1].tolist())) == set(zip(r_ref[0].tolist(), r_ref[1].tolist()))


MASS = st.one_of(st.just(0.0), st.floats(1e-6, 10.0))


@given(st.lists(MASS, min_size=1, max_size=12), st.lists(MASS, min_size=1, max_size=12))
def test_northwest_corner_is_feasible(p, q):
    """The north-west-corner plan has marginals p and q (q rescaled to p's total)."""
    p, q = np.array(p), np.array(q)
    if p.sum() == 0 or q.sum() == 0:
        return
    q = q * p.sum() / q.sum()
    i, j, mass = northwest_corner(p, q)
    assert np.all(mass > 0) and len(mass) <= len(p) + len(q) - 1
    assert np.allclose(np.bincount(i, mass, len(p)), p, atol=1e-12 * p.sum())
    assert np.allclose(np.bincount(j, mass, len(q)), q, atol=1e-12 * p.sum())


@settings(deadline=None)
@given(transport_problems(max_points=10), st.integers(0, 2**31))
def test_rounding_any_plan_gives_a_feasible_plan_and_an_upper_bound(p, seed):
    """AWR rounding of a random non-negative matrix lands on the marginals, and its cost is >= W."""
    rng = np.random.default_rng(seed)
    raw = rng.random((p.n, p.m)) * p.total / (p.n * p.m) * rng.choice([0.1, 1.0, 10.0])
    coo, err = round_to_marginals(p, raw)
    dense = coo.toarray()
    assert np.all(dense >= 0)
    assert np.allclose(dense.sum(1), p.a, rtol=0, atol=1e-12 * p.total)
    assert np.allclose(dense.sum(0), p.b, rtol=0, atol=1e-12 * p.total)
    assert err == pytest.approx(np.abs(raw.sum(1) - p.a).sum() + np.abs(raw.sum(0) - p.b).sum())
    w = solve(p, "emd").value
    cert = certify(p, raw, (None, rng.normal(size=p.m) * p.cost_scale))
    tol = 1e-9 * max(w, 1e-6 * p.total * p.cost_scale)
    assert cert.lower <= w + tol <= cert.upper + 2 * tol


def test_large_residual_is_routed_sparsely():
    """When the rank-one correction would be large, the leftovers go by a sparse north-west-corner plan."""
    rng = np.random.default_rng(1)
    p = TransportProblem.from_arrays(rng.random((600, 2)), None, rng.random((500, 2)), None)
    coo, _ = round_to_marginals(p, np.zeros((600, 500)))
    assert coo.nnz <= p.n + p.m - 1
    d = coo.toarray()
    assert np.allclose(d.sum(1), p.a) and np.allclose(d.sum(0), p.b)


def test_certify_without_anything_is_the_trivial_interval():
    """No plan and no potentials: lower = -inf, upper = inf."""
    p = TransportProblem.from_arrays([[0.0, 0.0]], None, [[1.0, 0.0]], None)
    c = certify(p)
    assert c.lower == -np.inf and c.upper == np.inf


def test_northwest_corner_has_no_extra_piece_when_the_rescaled_total_rounds_off():
    """The smallest counterexample hypothesis found: q's rescaled total one ulp from p's gave n + m pieces."""
    p, q = np.array([1.8804493483947209]), np.array([1.75, 0.5])
    q = q * p.sum() / q.sum()
    i, j, mass = northwest_corner(p, q)
    assert len(mass) <= len(p) + len(q) - 1 and np.all(mass > 0)
    assert np.isclose(mass.sum(), p.sum(), rtol=1e-15)


def test_squared_cost_certificate_margin_is_absolute_2_to_minus_1060():
    """For W2^2 at tiny scales (coordinates 1e-100, costs 1e-200) the interval still closes to "optimal": the
    squared cost's underflow margin is 2**-1060, not the distance's 2**-500 (which would swamp every cost)."""
    rng = np.random.default_rng(3)
    p = TransportProblem.from_arrays(rng.random((6, 2)) * 1e-100, None, rng.random((5, 2)) * 1e-100, None,
                                     cost="sqeuclidean")
    r = solve(p, "emd")
    assert r.status == "optimal" and 0 < r.lower <= r.upper < 1e-199
