"""Tests of otbench.transport.problem: validation and units of TransportProblem."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis_strategies import transport_problems

from otbench.transport import TransportProblem


def make(**kw):
    """A 2 x 1 problem with fields overridden by ``kw``."""
    base = {"x": [[0.0, 0.0], [1.0, 0.0]], "a": [0.5, 0.5], "y": [[0.0, 1.0]], "b": [1.0]}
    base.update(kw)
    return TransportProblem(**base)


@pytest.mark.parametrize("kw, field", [
    ({"x": [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]}, "x must have shape"),
    ({"y": np.zeros((0, 2))}, "y must have shape"),
    ({"a": [0.5, 0.5, 0.0]}, "a must have shape"),
    ({"a": [np.nan, 1.0]}, "a must be finite"),
    ({"x": [[np.inf, 0.0], [1.0, 0.0]]}, "x must be finite"),
    ({"b": [-1.0]}, "b must be >= 0"),
    ({"a": [0.0, 0.0], "b": [0.0]}, "must be > 0"),
    ({"b": [1.0 + 1e-6]}, "equal totals"),
])
def test_bad_input_is_a_value_error_naming_the_field(kw, field):
    """Each kind of bad input raises ValueError whose message names the field and the rule."""
    with pytest.raises(ValueError, match=field):
        make(**kw)


def test_totals_within_1e9_are_balanced_not_refused():
    """Totals differing by 1e-12 relative are accepted, with b rescaled to a's total exactly."""
    p = make(b=[1.0 + 1e-12])
    assert p.b.sum() == p.a.sum()


def test_arrays_are_read_only_copies():
    """The problem copies its inputs and makes them read-only."""
    x = np.array([[0.0, 0.0], [1.0, 0.0]])
    p = make(x=x)
    x[0, 0] = 5.0
    assert p.x[0, 0] == 0.0
    with pytest.raises(ValueError):
        p.x[0, 0] = 1.0


def test_from_arrays_none_means_uniform_unit_mass():
    """from_arrays with a or b None gives uniform masses of total 1."""
    p = TransportProblem.from_arrays([[0, 0], [1, 1], [2, 2]], None, [[0, 1]], None)
    assert np.allclose(p.a, 1 / 3) and p.b.tolist() == [1.0] and p.total == pytest.approx(1.0)


@given(transport_problems(max_points=10))
def test_cost_scale_bounds_every_cost(p):
    """cost_scale is >= every distance between points that carry mass (the entropic epsilon is relative to it)."""
    C = p.cost_matrix()[np.ix_(p.a > 0, p.b > 0)]
    assert C.max() <= p.cost_scale * (1 + 1e-12)


def test_far_zero_mass_point_does_not_change_the_cost_scale():
    """A zero-mass point at (1e12, 1e12) leaves cost_scale (and so every relative epsilon) as it was."""
    x, y = np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([[0.0, 1.0]])
    far = TransportProblem(np.vstack([x, [[1e12, 1e12]]]), [0.5, 0.5, 0.0], y, [1.0])
    assert far.cost_scale == TransportProblem(x, [0.5, 0.5], y, [1.0]).cost_scale == np.sqrt(2.0)


@given(transport_problems(max_points=10))
def test_normalized_problem_has_unit_scale_and_total(p):
    """normalized() has cost_scale 1 (or all points coincide) and total 1, and the same costs up to the scale."""
    u = p.normalized()
    assert u.total == pytest.approx(1.0, rel=1e-12)
    assert u.cost_scale == pytest.approx(1.0, rel=1e-9) or p.cost_matrix().max() == 0
    assert np.allclose(u.cost_matrix() * p.cost_scale, p.cost_matrix(), rtol=1e-9, atol=1e-9 * p.cost_scale)


@pytest.mark.parametrize("field, kwargs, match", [
    ("x", dict(x=[[1e300, 0.0]]), r"x must have coordinates within \[-1e\+150, 1e\+150\]"),
    ("y", dict(y=[[0.0, -2e150]]), r"y must have coordinates within"),
    ("a", dict(a=[1e200], b=[1e200]), r"a must be in \[0, 1e\+150\]"),
])
def test_coordinates_and_masses_beyond_the_certified_range_are_refused(field, kwargs, match):
    """Coordinates beyond 1e150 (squares would overflow) and masses beyond 1e150 get one ValueError naming the
    field and the range."""
    args = {**dict(x=[[0.0, 0.0]], a=[1.0], y=[[1.0, 1.0]], b=[1.0]), **kwargs}
    with pytest.raises(ValueError, match=match):
        TransportProblem(**args)


def test_cost_field_gives_power_quantity_and_squared_scale():
    """cost="sqeuclidean" has power 2, quantity W2^2, squared costs and cost_scale = diameter**2; the default is W1."""
    e, s = make(), make(cost="sqeuclidean")
    assert (e.cost, e.power, e.quantity) == ("euclidean", 1, "W1")
    assert (s.cost, s.power, s.quantity) == ("sqeuclidean", 2, "W2^2")
    assert s.cost_matrix().tolist() == [[1.0], [2.0]] and e.cost_matrix()[1, 0] == np.sqrt(2.0)
    assert s.diameter == e.diameter == e.cost_scale and s.cost_scale == e.diameter ** 2


@given(transport_problems(max_points=8))
def test_normalized_swapped_and_from_arrays_keep_the_cost(p):
    """normalized(), swapped(), with_cost() and from_arrays(cost=) carry the cost; potentials scale by cost_scale."""
    assert p.normalized().cost == p.swapped().cost == p.cost
    assert TransportProblem.from_arrays(p.x, p.a, p.y, p.b, cost=p.cost).cost == p.cost
    other = "euclidean" if p.cost == "sqeuclidean" else "sqeuclidean"
    assert p.with_cost(other).cost == other and p.with_cost(other).diameter == p.diameter


@pytest.mark.parametrize("cost", ["Euclidean", "l2", "", None, 2])
def test_unknown_cost_is_a_value_error_naming_the_field_and_the_costs(cost):
    """An unknown cost (constructor or from_arrays) is one ValueError naming cost and both allowed values."""
    for build in (lambda: make(cost=cost), lambda: TransportProblem.from_arrays([[0, 0]], None, [[1, 1]], None,
                                                                                 cost=cost)):
        with pytest.raises(ValueError, match=r"cost must be one of euclidean, sqeuclidean, got"):
            build()


def test_squared_cost_has_a_tighter_coordinate_limit():
    """Coordinates of 1e100 are fine for W1 but refused for W2^2 (limit 1e74: mass x cost products stay finite)."""
    args = dict(x=[[1e100, 0.0]], a=[1.0], y=[[0.0, 0.0]], b=[1.0])
    assert TransportProblem(**args).cost_scale == 1e100
    with pytest.raises(ValueError, match=r"x must have coordinates within \[-1e\+74, 1e\+74\] \(cost sqeuclidean\)"):
        TransportProblem(**args, cost="sqeuclidean")
    big = TransportProblem(x=[[1e74, -1e74]], a=[1e150], y=[[-1e74, 1e74]], b=[1e150], cost="sqeuclidean")
    from otbench.transport import solve

    r = solve(big, "emd")
    assert r.status == "optimal" and r.value == pytest.approx(8e148 * 1e150, rel=1e-12) and np.isfinite(r.upper)
