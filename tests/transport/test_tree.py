"""Potentials solved again on a plan's support (otbench/transport/tree.py) and the W2² certificates they close."""

import numpy as np
import pytest

from otbench.transport.problem import TransportProblem, cost_between
from otbench.transport import solve
from otbench.transport.tree import support_potentials


def _white_noise(k: int, seed: int) -> TransportProblem:
    g = np.stack(np.meshgrid(np.arange(k), np.arange(k), indexing="ij"), -1).reshape(-1, 2).astype(float)
    rng = np.random.default_rng(seed)
    a, b = rng.random(k * k), rng.random(k * k)
    return TransportProblem(g, a / a.sum(), g, b / b.sum(), cost="sqeuclidean")


def test_support_potentials_are_tight_on_a_forest_and_keep_each_roots_offset():
    """On integer costs the recomputed potentials satisfy u_i + v_j = C_ij exactly on every arc of a forest,
    each component keeping its root's given potential, and a point on no arc keeping its own."""
    x = np.array([[0.0, 0.0], [1.0, 0.0], [5.0, 2.0], [9.0, 9.0]])
    y = np.array([[0.0, 1.0], [3.0, 0.0], [6.0, 2.0], [2.0, 2.0]])
    p = TransportProblem(x, np.full(4, 0.25), y, np.full(4, 0.25), cost="sqeuclidean")
    rows, cols = np.array([0, 1, 1, 2]), np.array([0, 0, 1, 2])  # components {x0,x1,y0,y1}, {x2,y2}; x3, y3 alone
    u0, v0 = np.array([0.5, 7.0, -3.0, 11.0]), np.array([1.0, 2.0, 4.0, -8.0])
    u, v = support_potentials(p, rows, cols, u0, v0)
    C = cost_between(x, y, 2)
    assert np.array_equal(u[rows] + v[cols], C[rows, cols])
    assert (u[0], u[2], u[3], v[3]) == (0.5, -3.0, 11.0, -8.0)


def test_emd_certifies_w2_on_a_white_noise_grid_where_pots_own_potentials_do_not():
    """32² random grid masses, squared cost (DOTmark WhiteNoise's kind): POT's potentials, made feasible, leave
    a relative gap of 1.8e-9 (> 1e-9); re-solved on the plan's support they close it, so emd says optimal."""
    pytest.importorskip("ot")
    from otbench.transport import solve

    p = _white_noise(32, 0)
    r = solve(p, "emd")
    assert r.status == "optimal"
    assert r.upper - r.lower <= 1e-10 * r.lower
    C = p.cost_matrix()
    u, v = r.potentials
    assert np.all(C - u[:, None] - v[None, :] >= 0)  # the certificate's potentials stay exactly feasible


@pytest.mark.parametrize("near", [None, "knn"])
def test_balance_components_undoes_drifted_offsets_of_a_degenerate_basis(near, monkeypatch):
    """An assignment's support is a perfect matching, so each matched pair's offset is the solver's: drifted by
    1e-6 per pair the certified gap is far open; shifted by balance_components it closes, with the same value,
    whether its first constraints come from all-pairs passes or from given near pairs (each point's 8 nearest
    partners both ways and the matching, as a shortlist solver's arcs)."""
    pytest.importorskip("ot")
    import ot

    from otbench.transport.certificate import certify, dual_value
    from otbench.transport.tree import balance_components

    rng = np.random.default_rng(3)
    x, y = rng.random((40, 2)), rng.random((40, 2))
    p = TransportProblem.from_arrays(x, None, y, None, cost="sqeuclidean")
    G, log = ot.emd(p.a, p.b, p.cost_matrix(), log=True)
    rows, cols = np.nonzero(G)
    assert len(rows) == 40  # degenerate: 40 components of one arc each
    drift = np.zeros(40)
    drift[rows] = rng.normal(scale=1e-6, size=40)
    u, v = log["u"] + drift, log["v"].copy()
    v[cols] -= drift[rows]
    before = certify(p, G, (u, v))
    assert before.upper - before.lower > 1e-6 * before.upper
    arcs = None
    if near == "knn":
        d = ((x[:, None, :] - y[None, :, :]) ** 2).sum(-1)
        ki, kj = np.repeat(np.arange(40), 8), np.argsort(d, axis=1)[:, :8].ravel()
        li, lj = np.argsort(d, axis=0)[:8].ravel(), np.tile(np.arange(40), 8)
        arcs = (np.concatenate([ki, li, rows]), np.concatenate([kj, lj, cols]))
    from otbench.transport import certificate

    tols, scan = [], certificate.reduced_cost_violations
    monkeypatch.setattr(certificate, "reduced_cost_violations", lambda q, a, b, tol, **kw: tols.append(tol) or
                        scan(q, a, b, tol, **kw))
    ub, vb = balance_components(p, rows, cols, u, v, arcs=arcs)
    assert tols and all(t == (-np.inf if near is None else 0.0) for t in tols)  # (with arcs: violated pairs only)
    assert np.allclose(ub[rows] + vb[cols], u[rows] + v[cols], rtol=0, atol=1e-14)  # the arcs stay tight
    assert abs(dual_value(p, ub, vb) - dual_value(p, u, v)) <= 1e-12
    after = certify(p, G, (ub, vb))
    assert after.upper - after.lower <= 1e-9 * after.lower


def _clusters(n, rng):
    c = rng.random((5, 2))
    return c[rng.integers(0, 5, n)] + 0.02 * rng.standard_normal((n, 2))


def test_shortlist_certifies_w1_between_clustered_clouds_where_balancing_loses_the_offsets():
    """An assignment between two clustered clouds (W1): the shortlist's plan support has many components that
    the balancing does not reconcile (relative gap 1e-5 with its potentials); the solver's own potentials are
    kept and the answer is certified optimal."""
    rng = np.random.default_rng(0)
    p = TransportProblem(_clusters(1000, rng), np.ones(1000), _clusters(1000, rng), np.ones(1000))
    r = solve(p, "emd-shortlist")
    assert r.status == "optimal", (r.message, r.lower, r.upper)
    assert abs(r.value - solve(p, "emd").value) <= 1e-9 * r.value


def test_certified_bound_ranks_the_optimal_potentials_above_shifted_ones():
    """The bound plan_potentials chooses by: the optimal potentials' is above a copy with one component
    shifted, and a v that is not finite on a point with mass gives -inf."""
    from otbench.transport.tree import certified_bound

    rng = np.random.default_rng(1)
    p = TransportProblem(rng.random((30, 2)), np.ones(30), rng.random((30, 2)), np.ones(30))
    r = solve(p, "emd")
    good = r.potentials[1]
    bad = good - np.where(np.arange(30) < 10, 0.5, 0.0)
    assert certified_bound(p, good) > certified_bound(p, bad)
    assert certified_bound(p, np.full(30, np.nan)) == -np.inf


@pytest.mark.parametrize("seed", range(6))
def test_relax_kernel_gives_the_numpy_sweeps_bits(monkeypatch, seed):
    """The compiled Bellman-Ford sweeps of balance_components give the numpy reference's distances bit for bit,
    on drawn difference constraints with and without a negative cycle (where both stop after the same sweeps),
    with repeated arcs and ties."""
    from otbench.transport import _kernels
    from otbench.transport.tree import _relax

    if _kernels.load() is None:
        pytest.skip("numba kernels disabled")
    rng = np.random.default_rng(seed)
    n_comp, n_arcs = int(rng.integers(2, 60)), int(rng.integers(1, 400))
    k, ell = rng.integers(0, n_comp, n_arcs), rng.integers(0, n_comp, n_arcs)
    red = rng.choice([rng.random(n_arcs), np.round(rng.random(n_arcs), 1)]) - (0.02 if seed % 2 else 0.0)
    if seed % 3 == 0:  # a DAG's constraints (no negative cycle): the sweeps converge
        k, ell = np.maximum(k, ell), np.minimum(k, ell)
        red = red - 0.5
    got = _relax(np.zeros(n_comp), k, ell, red, 50)
    monkeypatch.setattr(_kernels, "load", lambda: None)  # the numpy sweeps of _relax
    want = _relax(np.zeros(n_comp), k, ell, red, 50)
    assert got.tobytes() == want.tobytes()
    assert np.all(got <= 0)
