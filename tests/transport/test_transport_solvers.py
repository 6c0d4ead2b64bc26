"""Property tests of every transport solver: certified intervals contain the exact W.

The reference W of each instance is computed independently of otbench's
transport layer: scipy's ``linprog`` (HiGHS) on the dense LP (eq. 1), in units
where the largest cost and the total are 1.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis_strategies import transport_problems

from otbench.transport import TransportProblem, solve

EXACT = ("emd", "emd-shortlist", "highs-ot", "clarabel-ot")
ENTROPIC = ("sinkhorn-log", "sinkhorn-eps-scaling", "greenkhorn", "screenkhorn")
#: Hundreds of examples in the default profile (25 x 8), more in CI.
MANY = settings(max_examples=8 * settings.default.max_examples, deadline=None,
                suppress_health_check=[HealthCheck.too_slow])


def reference_w(p: TransportProblem) -> float:
    """W by scipy linprog (HiGHS) on the dense LP, normalised to unit largest cost and total."""
    from scipy.optimize import linprog

    x, y = np.asarray(p.x), np.asarray(p.y)
    C = ((x[:, None, :] - y[None, :, :]) ** 2).sum(-1)
    C = np.sqrt(C) if p.cost == "euclidean" else C
    cmax = C.max() if C.max() > 0 else 1.0
    a, b = p.a / p.a.sum(), p.b / p.b.sum()
    n, m = C.shape
    A = np.zeros((n + m, n * m))
    for i in range(n):
        A[i, i * m:(i + 1) * m] = 1.0
    for j in range(m):
        A[n + j, j::m] = 1.0
    res = linprog((C / cmax).ravel(), A_eq=A, b_eq=np.concatenate([a, b]), bounds=(0, None), method="highs")
    assert res.status == 0, res.message
    return float(res.fun) * cmax * p.total


def slack(p: TransportProblem, w: float) -> float:
    """How far a bound may sit on the wrong side of linprog's W: linprog's own tolerance (HiGHS's absolute
    1e-9 on the scaled LP), not the certificate's (tests/transport/test_adversarial.py checks the bounds
    against an exact rational W)."""
    return 1e-9 * p.total * p.cost_scale


def assert_contains(p: TransportProblem, r, w: float) -> None:
    """``r.lower <= w <= r.upper`` up to rounding-level slack."""
    s = slack(p, w)
    assert r.lower <= w + s, (r.solver, r.lower, w)
    assert r.upper >= w - s, (r.solver, r.upper, w)


@MANY
@given(transport_problems(max_points=8))
def test_exact_solvers_are_certified_and_equal_the_reference(p):
    """emd, emd-shortlist and highs-ot certify the optimum and agree with linprog to 1e-9 relative."""
    w = reference_w(p)
    for name in ("emd", "emd-shortlist", "highs-ot"):
        r = solve(p, name)
        assert r.status == "optimal", (name, r.message, r.gap)
        assert r.gap <= slack(p, r.upper)
        assert abs(r.value - w) <= slack(p, w), (name, r.value, w)
        assert_contains(p, r, w)


@settings(max_examples=2 * settings.default.max_examples, deadline=None)
@given(transport_problems(max_points=6))
def test_clarabel_interval_contains_w(p):
    """clarabel-ot (interior point, plan rounded) returns a valid interval, certified or not."""
    w = reference_w(p)
    r = solve(p, "clarabel-ot")
    assert r.status in ("optimal", "approximate")
    assert_contains(p, r, w)


@settings(max_examples=2 * settings.default.max_examples, deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(transport_problems(max_points=6))
def test_entropic_intervals_contain_w(p):
    """Every entropic solver's certified interval (rounded plan, c-transformed duals) contains W."""
    w = reference_w(p)
    for name in ENTROPIC:
        r = solve(p, name, epsilon=0.05, max_iter=50)
        if r.status == "failed":
            assert r.upper == np.inf or r.upper >= w - slack(p, w)
            continue
        assert_contains(p, r, w)
        assert r.lower <= r.value <= r.upper  # (the rounded plan's cost, within its certified bound)


@settings(max_examples=2 * settings.default.max_examples, deadline=None)
@given(transport_problems(max_points=10))
def test_assignment_equals_emd_when_it_fits(p):
    """assignment on the uniform square version of a problem equals emd; otherwise fits() says why not."""
    from otbench.registry import get_solver

    ok, why = get_solver("assignment").fits(p)
    if not ok:
        assert why and ("n == m" in why or "uniform" in why)
        with pytest.raises(ValueError, match="cannot solve"):
            solve(p, "assignment")
    k = min(p.n, p.m)
    sq = TransportProblem.from_arrays(p.x[:k], None, p.y[:k], None, cost=p.cost)
    r, e = solve(sq, "assignment"), solve(sq, "emd")
    assert r.status == "optimal" and abs(r.value - e.value) <= slack(sq, e.value)


def test_shortlist_equals_dense_on_hard_instances():
    """emd-shortlist equals dense emd to 1e-9 relative on clouds with one heavy point (the trajectory reading)."""
    rng = np.random.default_rng(11)
    for n, m in ((300, 400), (50, 600)):
        x = rng.random((n, 2)) * 1000
        a = np.full(n, 1.0 / (3 * n))
        a[-1] += 2.0 / 3.0
        p = TransportProblem.from_arrays(x, a / a.sum(), rng.random((m, 2)) * 1000, None)
        d, s = solve(p, "emd"), solve(p, "emd-shortlist", k=5)
        assert d.status == s.status == "optimal"
        assert abs(d.value - s.value) <= 1e-9 * d.value
        assert s.info["rounds"] >= 1 and s.info["arcs"] < n * m


def test_entropic_interval_tightens_with_epsilon():
    """Smaller epsilon (with enough iterations) gives a tighter certified interval around W."""
    rng = np.random.default_rng(5)
    p = TransportProblem.from_arrays(rng.random((60, 2)), None, rng.random((50, 2)), None)
    gaps = [solve(p, "sinkhorn-log", epsilon=eps, max_iter=3000).relative_gap for eps in (0.1, 0.01)]
    assert gaps[1] < gaps[0]


def test_greenkhorn_underflow_is_reported_failed_not_raised():
    """Greenkhorn (not log-domain) at a tiny epsilon underflows: status failed with a message, never an exception."""
    rng = np.random.default_rng(6)
    p = TransportProblem.from_arrays(rng.random((30, 2)), None, rng.random((30, 2)), None)
    r = solve(p, "greenkhorn", epsilon=1e-5, max_iter=100)
    assert r.status in ("failed", "approximate", "optimal")
    if r.status == "failed":
        assert "NaN" in r.message or "mass" in r.message
    w = solve(p, "emd").value
    assert r.lower <= w + slack(p, w)


def test_sinkhorn_time_limit_stops_early():
    """sinkhorn-log with a tiny time budget stops after one chunk and says so."""
    rng = np.random.default_rng(7)
    p = TransportProblem.from_arrays(rng.random((80, 2)), None, rng.random((80, 2)), None)
    r = solve(p, "sinkhorn-log", epsilon=1e-3, max_iter=100000, time_limit=1e-9, chunk=10)
    assert r.iterations <= 11 and "time budget" in r.message


@pytest.mark.parametrize("cost", ["euclidean", "sqeuclidean"])
def test_shortlist_past_its_time_limit_keeps_the_simplex_potentials(monkeypatch, cost):
    """emd-shortlist past its time_limit does not re-solve the potentials on the plan's support (all-pairs passes
    after the budget), and without a limit it does; either way its certified interval holds dense emd's W."""
    from otbench.transport import tree

    rng = np.random.default_rng(3)
    p = TransportProblem.from_arrays(rng.random((300, 2)), None, rng.random((250, 2)) + 0.3, None, cost=cost)
    w = solve(p, "emd").value
    calls = []
    real = tree.plan_potentials
    monkeypatch.setattr(tree, "plan_potentials", lambda *a, **k: calls.append(1) or real(*a, **k))
    timed = solve(p, "emd-shortlist", k=2, add_per_row=1, time_limit=1e-9)
    assert calls == [] and timed.iterations == 1 and timed.lower <= w <= timed.upper
    full = solve(p, "emd-shortlist", k=2, add_per_row=1)
    assert calls == [1] and full.status == "optimal" and abs(full.value - w) <= 1e-9 * w


def test_geomloss_is_unavailable_with_a_reason():
    """geomloss (needs torch, not installed here) is listed unavailable with the missing modules; solving it is a ValueError."""
    import importlib.util

    from otbench.registry import list_solvers

    info = {i.name: i for i in list_solvers(problem="transport")}["geomloss"]
    if importlib.util.find_spec("torch") is not None and importlib.util.find_spec("geomloss") is not None:
        pytest.skip("geomloss and torch are installed here")
    assert not info.available and "torch" in info.reason
    with pytest.raises(ValueError, match="unavailable"):
        solve(TransportProblem.from_arrays([[0.0, 0.0]], None, [[1.0, 0.0]], None), "geomloss")


def test_geomloss_is_installed_where_ci_runs():
    """In CI (env CI set) the README's test command installs the geomloss extra (CPU torch): geomloss is available
    there, so its tests and bench rows run instead of skipping."""
    import os

    from otbench.registry import list_solvers

    if not os.environ.get("CI"):
        pytest.skip("outside CI the geomloss extra is optional")
    info = {i.name: i for i in list_solvers(problem="transport")}["geomloss"]
    assert info.available, f"geomloss unavailable in CI ({info.reason}): .ci/run installs \".[test,docs,geomloss]\""


@pytest.mark.parametrize("cost", ["euclidean", "sqeuclidean"])
def test_geomloss_potentials_are_those_of_the_problem_cost(cost):
    """geomloss solves the problem's own entropic OT (p = 2: half cost, blur sqrt(eps / 2), doubled potentials):
    its potentials equal sinkhorn-log's at the same epsilon to 1e-2 of their range, and its interval holds W."""
    pytest.importorskip("geomloss")
    pytest.importorskip("torch")
    rng = np.random.default_rng(1)
    p = TransportProblem.from_arrays(rng.random((40, 2)) * 5, None, rng.random((30, 2)) * 5 + 1, None, cost=cost)
    g = solve(p, "geomloss", epsilon=0.05, scaling=0.99)
    s = solve(p, "sinkhorn-log", epsilon=0.05, max_iter=20000, stop_threshold=1e-13)
    w = solve(p, "emd").value
    assert g.lower <= w <= g.upper
    fg = g.potentials[0] - g.potentials[0].mean()
    fs = s.potentials[0] - s.potentials[0].mean()
    assert np.ptp(fg - fs) <= 1e-2 * np.ptp(fs)


def _far_heavy_duplicates(rng, n: int, m: int) -> TransportProblem:
    """Far-apart clouds: a source blob with repeated points and one heavy point, targets in two distant blobs."""
    x = np.vstack([rng.normal(0.0, 1.0, (n - 3, 2)), [[0.25, 0.25]] * 3])
    a = rng.random(n)
    a[0] = 0.5 * a.sum()
    y = np.vstack([rng.normal(0.0, 1.0, (m // 2, 2)) + [40.0, 5.0], rng.normal(0.0, 2.0, (m - m // 2, 2)) - [15.0, 30.0]])
    y[1] = y[0]
    b = rng.random(m)
    return TransportProblem(x, a, y, b * (a.sum() / b.sum()))


def test_multiscale_shortlist_equals_dense_on_far_apart_heavy_duplicate_clouds():
    """init="multiscale" certifies the dense emd value to 1e-9 relative on far-apart clouds with a heavy point and
    duplicates, for coarse grids from one cell (every pair) to more cells than points, and so does init="knn"."""
    rng = np.random.default_rng(23)
    for n, m in ((40, 300), (150, 120)):
        p = _far_heavy_duplicates(rng, n, m)
        d = solve(p, "emd")
        assert d.status == "optimal"
        for kw in ({"init": "knn", "k": 3}, *({"init": "multiscale", "cells": c, "k": 3} for c in (None, 1, 4, 30, 5000))):
            s = solve(p, "emd-shortlist", **kw)
            assert s.status == "optimal", (kw, s.message)
            assert abs(s.value - d.value) <= 1e-9 * d.value, kw
            assert s.info["init"] == kw["init"]


@pytest.mark.parametrize("init,max_cells", [("multiscale", 12), ("multilevel", 4)])
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(p=transport_problems(max_points=10), cells=st.data())
def test_coarse_shortlists_equal_the_reference(init, max_cells, p, cells):
    """emd-shortlist with init="multiscale" or "multilevel" (any coarse or coarsest grid) certifies the linprog
    value to 1e-9 relative."""
    w = reference_w(p)
    r = solve(p, "emd-shortlist", init=init, cells=cells.draw(st.integers(1, max_cells)), k=2)
    assert r.status == "optimal", r.message
    assert abs(r.value - w) <= max(1e-9 * abs(w), slack(p, w))


def test_multiscale_grid_cells_sum_the_masses():
    """grid_cells: every point in exactly one cell, the cell masses sum to the points' masses, centroids inside."""
    import sys

    from otbench.registry import get_solver

    module = sys.modules[type(get_solver("emd-shortlist")).__module__]
    rng = np.random.default_rng(3)
    x, w = rng.random((500, 2)) * [3.0, 1.0], rng.random(500)
    w[:50] = 0.0
    centres, mass, lab = module.grid_cells(x, w, 40)
    assert 28 <= len(mass) <= 500 and lab.shape == (500,)
    np.testing.assert_allclose(np.bincount(lab, w, minlength=len(mass)), mass)
    assert abs(mass.sum() - w.sum()) <= 1e-12 * w.sum()
    assert np.all(centres >= x.min(axis=0) - 1e-12) and np.all(centres <= x.max(axis=0) + 1e-12)


def test_shortlist_bad_init_or_cells_is_a_value_error():
    """init other than knn/multiscale, or cells outside [1, 10000], is a ValueError naming the parameter."""
    p = TransportProblem.from_arrays([[0.0, 0.0], [1.0, 0.0]], None, [[0.0, 1.0]], None)
    with pytest.raises(ValueError, match="init must be"):
        solve(p, "emd-shortlist", init="grid")
    for bad in (0, 10_001, 2.5, True):
        with pytest.raises(ValueError, match="cells must be"):
            solve(p, "emd-shortlist", init="multiscale", cells=bad)


def _shortlist_module():
    import sys

    from otbench.registry import get_solver

    return sys.modules[type(get_solver("emd-shortlist")).__module__]


def _degenerate_grid(rng, n: int, m: int) -> TransportProblem:
    """Exact ties for W1: sources on a short segment of integer points, targets on a far integer grid (collinear
    triples, equal distances, duplicated targets), uniform masses."""
    x = np.stack([np.arange(n, dtype=float), np.zeros(n)], axis=1)
    g = int(np.ceil(np.sqrt(m)))
    y = np.stack(np.divmod(np.arange(m), g), axis=1).astype(float) * 3.0 + [0.0, 20.0]
    y[m // 2:m // 2 + 5] = y[0]
    return TransportProblem(x, np.full(n, 1.0 / n), y, np.full(m, 1.0 / m))


def test_multilevel_shortlist_equals_dense_on_far_and_degenerate_instances():
    """init="multilevel" (several levels forced by a small ``cells``, either side the larger, warm starts on or
    off) certifies the dense emd value to 1e-9 relative on far-apart clouds with a heavy point and duplicates and
    on collinear integer grids full of exact ties."""
    rng = np.random.default_rng(29)
    probs = [_far_heavy_duplicates(rng, 40, 300), _degenerate_grid(rng, 12, 400)]
    for p in probs + [q.swapped() for q in probs]:
        d = solve(p, "emd")
        assert d.status == "optimal"
        for kw in ({"cells": 1}, {"cells": 5, "warm_start": False}, {"cells": 20, "k": 2}, {}):
            s = solve(p, "emd-shortlist", init="multilevel", **kw)
            assert s.status == "optimal", (kw, s.message)
            assert abs(s.value - d.value) <= 1e-9 * d.value, kw
            assert s.info["init"] == "multilevel"
            assert (len(s.info["levels"]) >= 2) == ("cells" in kw), kw


def test_multilevel_level_targets_shrink_by_four_to_the_coarsest():
    """level_targets: sizes ascending, each about 4x the one before, the first at most ``coarsest``, none when the
    larger side is already at most ``coarsest``."""
    module = _shortlist_module()
    t = module.level_targets(100_000, 390)
    assert t == [390, 1562, 6250, 25000]
    assert module.level_targets(300, 300) == [] and module.level_targets(300, 1000) == []
    assert module.level_targets(5, 1) == [1]


def test_shortlist_warm_start_reaches_the_cold_optimum():
    """POT's sparse simplex here takes warm-start potentials (else warm_start would silently run cold), and a solve
    warm-started from rough potentials reaches the cold solve's optimal cost on the same arcs."""
    from otbench.transport.arcs import initial_arcs, sparse_emd, warm_sparse_entry

    assert warm_sparse_entry()[0] is not None
    p = _far_heavy_duplicates(np.random.default_rng(5), 30, 200).normalized()
    keys = initial_arcs(p, 4, 10_000)
    G0, u, v, log0 = sparse_emd(p, keys, 10**9)
    rng = np.random.default_rng(6)
    G1, _, _, log1 = sparse_emd(p, keys, 10**9, warm=(u + rng.normal(0, 0.1, p.n), v))
    assert log0["warning"] is None and log1["warning"] is None
    assert abs(log1["cost"] - log0["cost"]) <= 1e-12 * log0["cost"]
    np.testing.assert_allclose(G1.sum(axis=1), p.a, atol=1e-12)


def test_shortlist_bad_warm_start_is_a_value_error():
    """warm_start other than True/False is a ValueError naming it, and the init message lists multilevel."""
    p = TransportProblem.from_arrays([[0.0, 0.0], [1.0, 0.0]], None, [[0.0, 1.0]], None)
    for bad in (1, "yes", None):
        with pytest.raises(ValueError, match="warm_start must be"):
            solve(p, "emd-shortlist", warm_start=bad)
    with pytest.raises(ValueError, match="multilevel"):
        solve(p, "emd-shortlist", init="grid")


def test_every_transport_parameter_has_a_schema_entry():
    """Each transport solver declares every parameter once, in its schema (kind, range, doc), and parameters
    are the schema's defaults."""
    from otbench.plugin import KINDS, defaults
    from otbench.registry import solver_class
    from otbench.transport.solve import transport_solvers

    for info in transport_solvers():
        if not info.available:
            continue
        cls = solver_class(info.name)
        assert cls.schema and cls.parameters == defaults(cls.schema), info.name
        for key, spec in cls.schema.items():
            assert spec.kind in KINDS and spec.doc, (info.name, key)
            spec.check(info.name, key, spec.default)  # (every default is allowed)


def test_shortlist_from_given_potentials_reaches_the_same_certified_optimum():
    """emd-shortlist started from the potentials of the previous problem (one target point moved, as between two
    steps of a run) reaches the cold solve's certified optimum; malformed starts are refused before any work."""
    rng = np.random.default_rng(11)
    x, y = rng.random((300, 2)), rng.random((200, 2))
    first = solve(TransportProblem.from_arrays(x, None, y, None), "emd-shortlist")
    y2 = y.copy()
    y2[17] = rng.random(2)
    p2 = TransportProblem.from_arrays(x, None, y2, None)
    cold = solve(p2, "emd-shortlist")
    warm = solve(p2, "emd-shortlist", potentials_init=first.potentials)
    assert cold.status == warm.status == "optimal"
    assert warm.lower <= cold.value <= warm.upper and abs(warm.value - cold.value) <= 1e-9 * cold.value
    for bad in ((first.potentials[0], None), (first.potentials[0][:-1], first.potentials[1]),
                (np.full(300, np.nan), first.potentials[1]), "uv"):
        with pytest.raises(ValueError, match="potentials_init"):
            solve(p2, "emd-shortlist", potentials_init=bad)
