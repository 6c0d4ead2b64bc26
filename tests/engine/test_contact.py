"""Tests of otbench.engine.contact: the contact graph and eq. (9)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from otbench.engine.contact import component_of, contact_group, merge_views, neighbours_of
from hypothesis_strategies import views_and_group

positions_st = st.lists(
    st.tuples(st.integers(0, 10).map(float), st.integers(0, 10).map(float)) | st.tuples(st.floats(0, 50), st.floats(0, 50)),
    min_size=1,
    max_size=6,
)
r_comm_st = st.sampled_from([0.0, 1.0, 3.0, math.inf]) | st.floats(0.0, 60.0)


@st.composite
def graphs(draw):
    """``(k, positions, present, r_comm)`` for a small contact graph."""
    pos = draw(positions_st)
    present = draw(st.lists(st.booleans(), min_size=len(pos), max_size=len(pos)))
    k = draw(st.integers(0, len(pos) - 1))
    return k, pos, present, draw(r_comm_st)


def brute_component(k, pos, present, r):
    """Connected component of k by repeated relaxation over an explicit adjacency matrix."""
    n = len(pos)
    adj = [[a != b and present[b] and present[a] and math.dist(pos[a], pos[b]) <= r for b in range(n)] for a in range(n)]
    # k itself acts even if it is not "present" (present is about the others)
    for b in range(n):
        adj[k][b] = b != k and present[b] and math.dist(pos[k], pos[b]) <= r
    reach = {k}
    changed = True
    while changed:
        changed = False
        for a in list(reach):
            for b in range(n):
                if adj[a][b] and b not in reach:
                    reach.add(b)
                    changed = True
    return sorted(reach)


# -- the contact graph -------------------------------------------------------


@given(graphs())
def test_neighbours_of_equals_brute_force(g):
    """neighbours_of lists the present agents q != k with distance <= r_comm, in index order."""
    k, pos, present, r = g
    expected = [q for q in range(len(pos)) if q != k and present[q] and math.dist(pos[k], pos[q]) <= r]
    assert neighbours_of(k, pos, present, r) == expected


@given(graphs())
def test_component_of_equals_brute_force(g):
    """component_of is k's connected component of the present agents, sorted, k included."""
    k, pos, present, r = g
    assert component_of(k, pos, present, r) == brute_component(k, pos, present, r)


@given(graphs())
def test_contact_group_by_mode(g):
    """contact_group is [k] for off, k plus direct neighbours for pairwise, the component for relay."""
    k, pos, present, r = g
    assert contact_group(k, pos, present, r, "off") == [k]
    direct = sorted([k] + [q for q in range(len(pos)) if q != k and present[q] and math.dist(pos[k], pos[q]) <= r])
    assert contact_group(k, pos, present, r, "pairwise") == direct
    assert contact_group(k, pos, present, r, "relay") == brute_component(k, pos, present, r)


def test_relay_reaches_through_a_middle_agent():
    """Agents 0 and 2 out of range of each other are connected through agent 1 (the t = 799 event)."""
    pos = [(0.0, 0.0), (100.0, 0.0), (200.0, 0.0)]
    present = [True, True, True]
    assert contact_group(0, pos, present, 100.0, "relay") == [0, 1, 2]
    assert contact_group(0, pos, present, 100.0, "pairwise") == [0, 1]
    assert contact_group(0, pos, present, 99.999, "relay") == [0]


def test_zero_range_still_connects_agents_on_one_point():
    """r_comm = 0 is not "off": two agents on the same point are in contact (d <= r_comm)."""
    pos = [(5.0, 5.0), (5.0, 5.0), (5.0, 5.0 + 1e-12)]
    assert contact_group(0, pos, [True] * 3, 0.0, "relay") == [0, 1]


def test_absent_agents_are_not_neighbours():
    """An absent agent is neither a neighbour nor a relay."""
    pos = [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)]
    assert contact_group(0, pos, [True, False, True], 1.0, "relay") == [0]


def test_unknown_comm_is_refused():
    """An unknown comm mode raises ValueError naming comm."""
    with pytest.raises(ValueError, match="comm"):
        contact_group(0, [(0.0, 0.0)], [True], 1.0, "shout")
    with pytest.raises(ValueError, match="comm"):
        merge_views(np.zeros((2, 3), np.int64), 0, [0, 1], "off")


# -- merge_views ------------------------------------------------------------------


@given(views_and_group())
def test_relay_is_elementwise_min_over_the_group(vg):
    """Relay sets every group row to the element-wise minimum of the group's rows, others untouched."""
    views, k, group = vg
    before = views.copy()
    merge_views(views, k, group, "relay")
    n = views.shape[1]
    expected_row = [min(int(before[q, j]) for q in group) for j in range(n)]
    for q in range(views.shape[0]):
        if q in group:
            assert views[q].tolist() == expected_row
        else:
            assert views[q].tolist() == before[q].tolist()


@given(views_and_group())
def test_relay_merge_is_idempotent(vg):
    """Merging twice with the same group gives the same views as merging once (relay)."""
    views, k, group = vg
    merge_views(views, k, group, "relay")
    once = views.copy()
    merge_views(views, k, group, "relay")
    assert np.array_equal(views, once)


@given(views_and_group())
def test_pairwise_twice_equals_relay_once(vg):
    """Pairwise is not idempotent (earlier neighbours keep a partial minimum), but a second pass completes it to relay."""
    views, k, group = vg
    relay = views.copy()
    merge_views(relay, k, group, "relay")
    merge_views(views, k, group, "pairwise")
    merge_views(views, k, group, "pairwise")
    assert np.array_equal(views, relay)


def test_pairwise_leaves_earlier_neighbours_with_a_partial_minimum():
    """Eq. (9) in order: the first neighbour only learns k's view, not the later neighbour's."""
    views = np.array([[5, 5], [3, 5], [5, 1]], np.int64)
    merge_views(views, 0, [0, 1, 2], "pairwise")
    assert views.tolist() == [[3, 1], [3, 5], [3, 1]]


@given(views_and_group(), st.randoms(use_true_random=False))
def test_relay_is_commutative(vg, rnd):
    """Relay does not depend on the order of the group members nor on which member is k."""
    views, k, group = vg
    a = views.copy()
    merge_views(a, k, group, "relay")
    shuffled = list(group)
    rnd.shuffle(shuffled)
    b = views.copy()
    merge_views(b, rnd.choice(group), shuffled, "relay")
    assert np.array_equal(a, b)


@given(views_and_group())
def test_pairwise_is_eq9_applied_in_order(vg):
    """Pairwise applies n^k = n^q = min(n^k, n^q) for each q in the group in increasing order."""
    views, k, group = vg
    ref = [list(map(int, row)) for row in views]
    for q in sorted(group):
        if q == k:
            continue
        m = [min(a, b) for a, b in zip(ref[k], ref[q])]
        ref[k] = list(m)
        ref[q] = list(m)
    merge_views(views, k, group, "pairwise")
    assert views.tolist() == ref


@given(views_and_group())
def test_pairwise_leaves_k_with_the_group_minimum(vg):
    """After a pairwise exchange agent k's own view is the minimum over its group (it heard everyone)."""
    views, k, group = vg
    expected = np.minimum.reduce(views[group], axis=0)
    merge_views(views, k, group, "pairwise")
    assert np.array_equal(views[k], expected)


@pytest.mark.parametrize("comm", ["relay", "pairwise"])
@given(vg=views_and_group())
def test_merge_only_lowers_weights(comm, vg):
    """A merge never raises a weight and never makes one negative."""
    views, k, group = vg
    before = views.copy()
    merge_views(views, k, group, comm)
    assert np.all(views <= before) and np.all(views >= 0)


def test_singleton_group_is_a_no_op():
    """A group holding only k changes nothing."""
    views = np.array([[3, 0, 2], [1, 1, 1]], np.int64)
    merge_views(views, 1, [1], "relay")
    assert views.tolist() == [[3, 0, 2], [1, 1, 1]]


# -- the compiled counterparts (otbench.engine._kernels) -------------------------------------------


def _kernels():
    kernels = pytest.importorskip("otbench.engine._kernels")
    if kernels.load() is None:
        pytest.skip("numba kernels not available here")
    return kernels


@given(graphs(), st.sampled_from(["relay", "pairwise"]))
def test_contact_group_kernel_is_the_reference(graph, comm):
    """The compiled contact group is the reference's, member for member, for relay and pairwise."""
    kern = _kernels()
    k, pos, present, r = graph
    present = list(present)
    present[k] = True  # (the acting agent always takes part)
    got = kern.contact_group(np.array(pos, dtype=np.float64), np.array(present), k, r, comm == "relay")
    assert got.tolist() == contact_group(k, pos, present, r, comm)


@given(views_and_group(), st.data())
def test_logged_merge_equals_a_full_merge(vg, data):
    """Views equal at a log position, then changed only at logged entries, merge as a full relay merge does."""
    kern = _kernels()
    views, k, group = vg
    views = np.repeat(views[:1], len(views), axis=0)  # all equal: the state after a merge
    log = []
    for _ in range(data.draw(st.integers(0, 12))):  # hand-outs by any agent, members or not
        q = data.draw(st.integers(0, len(views) - 1))
        j = data.draw(st.integers(0, views.shape[1] - 1))
        views[q, j] -= data.draw(st.integers(0, int(views[q, j])))
        log.append(j)
    ref = views.copy()
    merge_views(ref, k, group, "relay")
    got, gotf = views.copy(), views.astype(np.float64)
    deltas = np.empty(len(group), np.int64)
    kern.merge_views_logged(got, gotf, np.array(group, np.int64), np.array(log + [0], np.int64), 0, len(log), deltas)
    assert np.array_equal(got, ref)
    assert np.array_equal(gotf, ref.astype(np.float64))
    assert deltas.tolist() == [int(views[q].sum() - ref[q].sum()) for q in group]
