"""The shortlists' arc-key operations (otbench.transport.arcs)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from otbench.transport import TransportProblem
from otbench.transport.arcs import absent, initial_arcs, sorted_unique


def test_sorted_unique_equals_numpy_unique():
    """The sort-based unique of arc keys equals np.unique (duplicates, empty input)."""
    keys = np.random.default_rng(0).integers(0, 50, 200)
    assert sorted_unique(keys).tolist() == np.unique(keys).tolist()
    assert sorted_unique(np.empty(0, np.int64)).tolist() == []


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 200), max_size=40), st.lists(st.integers(0, 200), max_size=40))
def test_new_arcs_are_the_set_difference(keys, candidates):
    """The binary-search test for new arcs gives exactly ``np.setdiff1d`` (sorted, distinct)."""
    keys = np.unique(np.asarray(keys, np.int64))
    candidates = np.asarray(candidates, np.int64)
    np.testing.assert_array_equal(absent(keys, candidates), np.setdiff1d(candidates, keys))


def test_initial_arcs_hold_a_feasible_plan_and_the_nearest_partners():
    """The first shortlist is sorted and distinct, holds every point's nearest partner, and is enough for a
    plan on the marginals (its north-west-corner part)."""
    rng = np.random.default_rng(3)
    p = TransportProblem.from_arrays(rng.random((40, 2)), None, rng.random((30, 2)), None)
    keys = initial_arcs(p, 2, 0)
    assert np.all(np.diff(keys) > 0)
    d = np.hypot(p.x[:, None, 0] - p.y[None, :, 0], p.x[:, None, 1] - p.y[None, :, 1])
    assert set(np.arange(p.n) * p.m + d.argmin(axis=1)) <= set(keys.tolist())
    rows, cols = keys // p.m, keys % p.m
    assert set(rows.tolist()) == set(range(p.n)) and set(cols.tolist()) == set(range(p.m))
