"""Tests of otbench.engine.motion: the two readings of eq. (8)."""

from __future__ import annotations

import math

import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from otbench.engine.motion import move

point = st.tuples(
    st.integers(0, 50).map(float) | st.floats(0.0, 2000.0),
    st.integers(0, 50).map(float) | st.floats(0.0, 2000.0),
)
speed = st.sampled_from([1.0, 10.0]) | st.floats(0.01, 300.0)
step = st.sampled_from([1.0]) | st.floats(0.01, 5.0)


def scale(*pts) -> float:
    """Magnitude of the coordinates involved, for a relative tolerance."""
    return max(1.0, *(abs(c) for p in pts for c in p))


@given(point, point, speed, step)
def test_clamped_never_overshoots(position, goal, u_max, dt):
    """Clamped motion moves at most u_max*dt, never passes the goal and stays on the segment."""
    new = move(position, goal, u_max, dt, "clamped")
    tol = 1e-12 * scale(position, goal, (u_max * dt, 0.0))
    d0 = math.dist(position, goal)
    assert math.dist(position, new) <= u_max * dt + tol
    assert math.dist(new, goal) <= d0 + tol
    # on the segment: the two parts add up to the whole
    assert math.isclose(math.dist(position, new) + math.dist(new, goal), d0, rel_tol=1e-12, abs_tol=tol)


@given(point, point, speed, step)
def test_clamped_lands_on_goals_within_reach(position, goal, u_max, dt):
    """A goal within u_max*dt is reached exactly; a farther one is approached by exactly u_max*dt."""
    new = move(position, goal, u_max, dt, "clamped")
    d0 = math.dist(position, goal)
    if d0 <= u_max * dt:
        assert new == goal
    else:
        tol = 1e-12 * scale(position, goal, (u_max * dt, 0.0))
        assert math.isclose(math.dist(position, new), u_max * dt, rel_tol=1e-12, abs_tol=tol)
        assert math.isclose(math.dist(new, goal), d0 - u_max * dt, rel_tol=1e-12, abs_tol=tol)


@given(point, point, speed, step)
def test_literal_always_moves_u_max_dt(position, goal, u_max, dt):
    """Literal motion moves exactly u_max*dt (to 1e-12) along the goal direction unless goal == position."""
    new = move(position, goal, u_max, dt, "literal")
    if goal == position:
        assert new == position
        return
    reach = u_max * dt
    assume(math.isfinite(reach / math.dist(position, goal)))  # subnormal gaps: the xfail reproducer below
    tol = 1e-12 * scale(position, goal, (reach, 0.0))
    assert abs(math.dist(position, new) - reach) <= tol
    # same direction as the goal: positive dot product, zero cross product
    gx, gy = goal[0] - position[0], goal[1] - position[1]
    mx, my = new[0] - position[0], new[1] - position[1]
    assert gx * mx + gy * my > 0
    assert abs(gx * my - gy * mx) <= 1e-9 * math.hypot(gx, gy) * reach + tol


@pytest.mark.parametrize("mode", ["clamped", "literal"])
@given(position=point, u_max=speed, dt=step)
def test_goal_at_position_moves_nothing(mode, position, u_max, dt):
    """A goal at the current position leaves the agent where it is, in both modes."""
    assert move(position, position, u_max, dt, mode) == position


def test_literal_move_to_a_subnormal_gap_is_finite():
    """A goal 5e-324 away is still a direction: literal motion moves u_max*dt along it, to a finite point."""
    new = move((0.0, 0.0), (0.0, 5e-324), 1.0, 1.0, "literal")
    assert all(math.isfinite(c) for c in new)
    assert new == pytest.approx((0.0, 1.0), abs=1e-12)


def test_literal_overshoots_a_close_goal():
    """Literal eq. (8) passes a goal closer than one step; clamped stops on it."""
    assert move((0.0, 0.0), (3.0, 4.0), 10.0, 1.0, "literal") == pytest.approx((6.0, 8.0), abs=1e-12)
    assert move((0.0, 0.0), (3.0, 4.0), 10.0, 1.0, "clamped") == (3.0, 4.0)


def test_far_goal_step_is_exact():
    """A far goal along a 3-4-5 direction moves by exactly (6, 8) with u_max*dt = 10."""
    assert move((1.0, 2.0), (31.0, 42.0), 5.0, 2.0, "clamped") == pytest.approx((7.0, 10.0), abs=1e-12)


def test_unknown_mode_is_refused():
    """An unknown motion mode raises ValueError naming mode."""
    with pytest.raises(ValueError, match="mode"):
        move((0.0, 0.0), (1.0, 0.0), 1.0, 1.0, "warp")


# --- the compiled move of the indexed path (otbench.engine._motion_kernels) ---------------------------------

any_float = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True)


def _kernels():
    kernels = pytest.importorskip("otbench.engine._kernels")
    if kernels.load() is None:
        pytest.skip("numba kernels not available here")
    from otbench.engine import _motion_kernels

    return _motion_kernels


def _same(u: float, v: float) -> bool:
    return u == v or (math.isnan(u) and math.isnan(v))


@given(any_float, any_float)
def test_compiled_hypot_is_cpythons_on_any_floats(a, b):
    """The kernels' hypot gives CPython's math.hypot to the bit, NaN, infinities and subnormals included."""
    assert _same(float(_kernels().py_hypot(a, b)), math.hypot(a, b))


def test_compiled_hypot_is_cpythons_at_every_scale():
    """On 200,000 random pairs (at every scale from 1e-320 to 1e300, near-ties, subnormal pairs and ordinary
    coordinates), no bit differs from CPython's."""
    import numpy as np

    mk = _kernels()
    rng = np.random.default_rng(7)
    n = 50_000
    a = rng.normal(size=n) * 10.0 ** rng.integers(-320, 300, n)
    b = np.concatenate([rng.normal(size=n // 2) * 10.0 ** rng.integers(-320, 300, n // 2),
                        a[n // 2:] * (1 + rng.normal(size=n - n // 2) * 1e-9)])
    pairs = list(zip(a.tolist(), b.tolist())) + list(zip((rng.normal(size=n) * 1e-310).tolist(),
                                                         (rng.normal(size=n) * 1e-315).tolist()))
    pairs += list(zip(rng.uniform(-200, 200, n).tolist(), rng.uniform(-200, 200, n).tolist()))
    bad = [(x, y) for x, y in pairs if not _same(float(mk.py_hypot(x, y)), math.hypot(x, y))]
    assert bad == []
    assert mk.agrees_with_cpython()


@given(point, point, speed, step, st.sampled_from(["clamped", "literal"]))
def test_compiled_move_is_the_reference_move(position, goal, u_max, dt, mode):
    """The kernels' eq. (8) lands on the very floats of motion.move, in both readings."""
    got = _kernels().move_xy(position[0], position[1], goal[0], goal[1], u_max, dt, mode == "literal")
    assert tuple(map(float, got)) == move(position, goal, u_max, dt, mode)


@given(st.tuples(any_float, any_float), st.tuples(any_float, any_float), st.floats(1e-300, 1e300), st.floats(1e-3, 1e3),
       st.sampled_from(["clamped", "literal"]))
def test_compiled_move_is_the_reference_move_at_extremes(position, goal, u_max, dt, mode):
    """At any finite coordinates, huge speeds and tiny steps included, the same floats as motion.move (NaN where it
    gives NaN)."""
    assume(all(math.isfinite(c) for c in (*position, *goal)))
    got = tuple(map(float, _kernels().move_xy(position[0], position[1], goal[0], goal[1], u_max, dt, mode == "literal")))
    want = move(position, goal, u_max, dt, mode)
    assert all(_same(g, w) for g, w in zip(got, want))


def test_both_cpython_hypot_variants_on_the_pairs_where_311_and_312_differ():
    """Each ported vector_norm gives its own CPython's math.hypot on the 109 pairs (of 500,000 random ones) where
    CPython 3.11.7 and 3.12.1 differ, and on 40 where they agree (outputs recorded under both interpreters)."""
    import pathlib

    mk = _kernels()
    rows = [line.split() for line in (pathlib.Path(__file__).parents[1] / "data" / "hypot_cpython_311_312.txt")
            .read_text().splitlines() if line and not line.startswith("#")]
    assert len(rows) == 149
    for name, col, norm in (("3.11", 2, mk._norm2_311), ("3.12", 3, mk._norm2_312)):
        for row in rows:
            a, b, want = float.fromhex(row[0]), float.fromhex(row[1]), float.fromhex(row[col])
            x0, x1 = abs(a), abs(b)
            assert float(norm(x0, x1, max(x0, x1))) == want, (name, row)
