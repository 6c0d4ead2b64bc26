"""The compiled certificate passes (otbench/transport/_kernels.py) against the numpy reference, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis_strategies import summands

from otbench.transport import TransportProblem, certificate


@pytest.mark.parametrize("cost", ["euclidean", "sqeuclidean"])
@pytest.mark.parametrize("m", [1, 3, 4, 7, 33])
def test_compiled_c_transforms_give_the_numpy_references_bits(monkeypatch, cost, m):
    """Row and column c-transforms by the kernels equal the numpy reference's floats exactly (sizes around the
    kernels' four-way minimum), with duplicate points (zero costs) and potentials of both signs."""
    from otbench.transport import _kernels

    if _kernels.load() is None:
        pytest.skip("numba kernels disabled")
    rng = np.random.default_rng(m)
    x = rng.random((23, 2))
    y = np.vstack([x[:2], rng.random((m, 2))])[:m]  # the first columns coincide with rows: zero costs
    p = TransportProblem.from_arrays(x, None, y, None, cost=cost)
    v = rng.normal(size=m) * p.cost_scale
    u = rng.normal(size=23) * p.cost_scale
    fast = certificate.c_transform_rows(p, v), certificate.c_transform_cols(p, u)
    monkeypatch.setattr(certificate, "_kern", lambda: None)
    ref = certificate.c_transform_rows(p, v), certificate.c_transform_cols(p, u)
    assert fast[0].tobytes() == ref[0].tobytes() and fast[1].tobytes() == ref[1].tobytes()


@pytest.mark.parametrize("cost", ["euclidean", "sqeuclidean"])
def test_compiled_violations_pick_the_numpy_references_pairs(monkeypatch, cost):
    """The kernel's worst violation is the numpy reference's float, and its per-row/per-column picks the same
    set of pairs."""
    rng = np.random.default_rng(5)
    p = TransportProblem.from_arrays(rng.random((41, 2)), None, rng.random((37, 2)), None, cost=cost)
    u, v = rng.random(41) * 0.4, rng.random(37) * 0.4
    fast = certificate.reduced_cost_violations(p, u, v, 1e-12, per_row=3)
    monkeypatch.setattr(certificate, "_kern", lambda: None)
    ref = certificate.reduced_cost_violations(p, u, v, 1e-12, per_row=3)
    assert fast[2] == ref[2] < 0
    assert set(zip(fast[0].tolist(), fast[1].tolist())) == set(zip(ref[0].tolist(), ref[1].tolist()))


@settings(max_examples=400, deadline=None)
@given(values=summands)
def test_compiled_exact_sum_is_math_fsum_or_defers_to_it(values):
    """Where the kernel decides, its total is ``math.fsum``'s float bit for bit (every scale, cancellations,
    half-way ties); it defers exactly where ``math.fsum`` raises or a summand is not finite."""
    from otbench.transport import _kernels

    if _kernels.load() is None:
        pytest.skip("numba kernels disabled")
    total, ok = _kernels.exact_sum(np.array(values, dtype=np.float64))
    try:
        ref = math.fsum(values)
    except (OverflowError, ValueError):
        assert not ok
        return
    if all(math.isfinite(x) for x in values):
        assert ok and np.float64(total).tobytes() == np.float64(ref).tobytes()
    else:
        assert not ok


def test_rounded_plan_is_coo_sum_duplicates_bit_for_bit():
    """The rounded plan's duplicates added by one stable key sort equal scipy's ``sum_duplicates`` of the same
    entries: coordinates, order and every value's bits (unsorted entries, repeated pairs)."""
    import scipy.sparse as sp

    rng = np.random.default_rng(3)
    rows, cols = rng.integers(0, 40, 3000), rng.integers(0, 30, 3000)
    vals = rng.random(3000) * 10.0 ** rng.integers(-12, 3, 3000)
    ours = certificate._summed_coo(rows, cols, vals, (40, 30))
    ref = sp.coo_array((vals, (rows, cols)), shape=(40, 30))
    ref.sum_duplicates()
    assert ours.has_canonical_format and ours.nnz == ref.nnz < 3000
    assert np.array_equal(ours.row, ref.row) and np.array_equal(ours.col, ref.col)
    assert ours.data.tobytes() == ref.data.tobytes()
