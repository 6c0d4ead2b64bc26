"""Tests of otbench.engine.neighbours: candidate selection against brute force."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from otbench.engine.neighbours import count_in_circle, search_radius, select_candidates
from hypothesis_strategies import distance_vectors, weight_vectors


def brute_sorted_positive(d: np.ndarray, w: np.ndarray) -> list[int]:
    """Indices of positive-weight points, fully sorted by (distance, index)."""
    return sorted((j for j in range(len(d)) if w[j] > 0), key=lambda j: (d[j], j))


def brute_radius(d: np.ndarray, w: np.ndarray, h: int, r0: float, delta: float, cap: int) -> list[int]:
    """The paper's loop written plainly: grow r = r0 + i*delta until it holds min(h, #positive) points."""
    pos = brute_sorted_positive(d, w)
    if not pos:
        return []
    need = min(h, len(pos))
    i = 0
    while True:
        r = r0 + i * delta
        inside = [j for j in pos if d[j] <= r]
        if len(inside) >= need:
            return inside[:cap]
        i += 1


@st.composite
def views(draw, max_n: int = 40):
    """``(distances, weights)`` of one length, with ties and zeros."""
    n = draw(st.integers(1, max_n))
    return draw(distance_vectors(n)), draw(weight_vectors(n))


@given(views(), st.integers(1, 12))
def test_knn_equals_brute_force(dw, h):
    """knn returns the h positive-weight points with the smallest (distance, index), in that order."""
    d, w = dw
    got = select_candidates(d, w, h, mode="knn")
    assert got.tolist() == brute_sorted_positive(d, w)[:h]
    assert got.dtype == np.int64


@given(views(), st.integers(1, 12))
def test_knn_with_precomputed_mask_agrees(dw, h):
    """Passing the caller's masked distances gives the same answer as letting the function build them."""
    d, w = dw
    masked = np.where(w > 0, d, np.inf)
    assert select_candidates(d, w, h, masked=masked).tolist() == brute_sorted_positive(d, w)[:h]


@given(
    views(),
    st.integers(1, 6),
    st.sampled_from([0.0, 0.5, 3.0]) | st.floats(0.0, 50.0),
    st.sampled_from([0.5, 1.0, 4.0]) | st.floats(0.01, 20.0),
    st.integers(1, 10),
)
def test_radius_equals_brute_force(dw, h, r0, delta, cap):
    """radius mode returns every positive point inside the first circle r0+i*delta holding >= h of them,
    capped at max(h, max_candidates)."""
    d, w = dw
    got = select_candidates(d, w, h, mode="radius", r0=r0, delta=delta, max_candidates=cap)
    assert got.tolist() == brute_radius(d, w, h, r0, delta, max(h, cap))


@given(st.integers(0, 400), st.sampled_from([0.0, 0.5, 10.0, 3.25]), st.sampled_from([0.25, 0.5, 1.0, 2.0]))
def test_radius_with_a_point_exactly_on_a_circle(n, r0, delta):
    """A point lying exactly on circle r0+n*delta is reached by that circle (d <= r), not the next one."""
    on_circle = r0 + n * delta  # dyadic values: exact in floating point
    between = on_circle + delta / 2  # strictly between circle n and circle n+1
    d = np.array([on_circle, between])
    w = np.array([1, 1])
    got = select_candidates(d, w, 1, mode="radius", r0=r0, delta=delta)
    assert got.tolist() == brute_radius(d, w, 1, r0, delta, 8) == [0]


BUG_ROUNDED_CIRCLE = (
    "package bug: search_radius computes i = ceil((kth - r0) / delta); when kth equals r0 + n*delta "
    "in floating point the division can round above n, so it returns circle n+1 (one delta too big) "
    "and radius mode takes extra candidates"
)


def test_radius_point_on_a_non_dyadic_circle_reproducer():
    """With r0=0, delta=0.1 a point at 3*0.1 is reached by circle 3, so a point at 0.35 is not a candidate."""
    d = np.array([3 * 0.1, 0.35])
    w = np.array([1, 1])
    assert brute_radius(d, w, 1, 0.0, 0.1, 8) == [0]
    assert select_candidates(d, w, 1, mode="radius", r0=0.0, delta=0.1).tolist() == [0]


@pytest.mark.parametrize("mode", ["knn", "radius"])
@given(dw=views(), extra=st.integers(0, 5))
def test_fewer_positive_than_h_gives_all_of_them(mode, dw, extra):
    """With fewer than h positive points, every positive point is a candidate (sorted by distance, index)."""
    d, w = dw
    pos = brute_sorted_positive(d, w)
    assume(pos)
    h = len(pos) + 1 + extra
    got = select_candidates(d, w, h, mode=mode, r0=0.0, delta=1.0, max_candidates=10)
    assert got.tolist() == pos  # the radius cap is never below h


@pytest.mark.parametrize("mode", ["knn", "radius"])
@given(d=distance_vectors(7), h=st.integers(1, 5))
def test_no_positive_point_gives_empty(mode, d, h):
    """An all-zero view gives no candidate at all."""
    got = select_candidates(d, np.zeros(7, np.int64), h, mode=mode)
    assert got.size == 0 and got.dtype == np.int64


def test_radius_may_overshoot_h():
    """radius mode keeps every positive point inside the circle, even more than h (up to the cap)."""
    d = np.array([5.0, 1.0, 1.5, 1.9, 7.0])
    w = np.array([1, 1, 1, 1, 1])
    got = select_candidates(d, w, 1, mode="radius", r0=2.0, delta=1.0, max_candidates=8)
    assert got.tolist() == [1, 2, 3]
    capped = select_candidates(d, w, 1, mode="radius", r0=2.0, delta=1.0, max_candidates=2)
    assert capped.tolist() == [1, 2]


def test_zero_weight_points_are_never_candidates():
    """A point with zero weight is skipped even when it is the nearest."""
    d = np.array([0.0, 1.0, 2.0])
    w = np.array([0, 3, 3])
    assert select_candidates(d, w, 1).tolist() == [1]
    assert select_candidates(d, w, 5, mode="radius", r0=0.0, delta=0.5).tolist() == [1, 2]


def test_distance_ties_break_by_index():
    """Equal distances go to the lower sample index."""
    d = np.array([2.0, 1.0, 1.0, 1.0, 0.5])
    w = np.array([1, 1, 1, 1, 0])
    assert select_candidates(d, w, 2).tolist() == [1, 2]


def test_unknown_mode_is_refused():
    """An unknown mode raises ValueError naming mode."""
    with pytest.raises(ValueError, match="mode"):
        select_candidates(np.array([1.0]), np.array([1]), 1, mode="nearest")


def test_radius_never_returns_fewer_than_h_when_enough_points():
    """radius mode returns at least min(h, #positive) candidates, as select_candidates documents."""
    d = np.arange(10, dtype=float)
    w = np.ones(10, np.int64)
    got = select_candidates(d, w, 4, mode="radius", r0=0.0, delta=1.0, max_candidates=2)
    assert got.size >= 4


# -- search_radius ------------------------------------------------------------


@given(
    st.floats(0.0, 1e4),
    st.sampled_from([0.0, 1.0, 10.0]) | st.floats(0.0, 100.0),
    st.sampled_from([0.1, 1.0, 3.0]) | st.floats(0.01, 50.0),
)
def test_search_radius_is_the_first_circle_reaching(kth, r0, delta):
    """search_radius returns r0+i*delta for the smallest i >= 0 with r0+i*delta >= kth."""
    ratio = (kth - r0) / delta
    assume(abs(ratio - round(ratio)) > 1e-6)  # the exact-circle case is the xfail reproducer below
    i = 0
    while r0 + i * delta < kth:
        i += 1
    assert search_radius(kth, r0, delta) == r0 + i * delta


def test_search_radius_exact_multiple_reproducer():
    """A distance equal to r0 + 3*delta (0 + 3*0.1) needs circle 3, not circle 4."""
    assert search_radius(3 * 0.1, 0.0, 0.1) == 3 * 0.1


@given(st.data())
def test_count_in_circle_is_the_radius_readings_prefix(data):
    """On the sorted list of nearest positive distances, count_in_circle gives select_candidates' radius answer."""
    n = data.draw(st.integers(1, 40))
    d = data.draw(distance_vectors(n))
    w = data.draw(weight_vectors(n))
    h = data.draw(st.integers(1, 4))
    max_c = data.draw(st.integers(h, 8))
    r0 = data.draw(st.sampled_from([0.0, 1.0, 5.0]))
    delta = data.draw(st.sampled_from([0.5, 1.0, 3.0]))
    want = select_candidates(d, w, h, mode="radius", r0=r0, delta=delta, max_candidates=max_c)
    pos = np.flatnonzero(w > 0)
    if len(pos) == 0:
        return
    nearest = pos[np.lexsort((pos, d[pos]))][:max_c]
    got = nearest[: min(count_in_circle(d[nearest].tolist(), h, r0, delta), max_c)]
    assert got.tolist() == want.tolist()
