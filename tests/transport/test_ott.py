"""Tests of the ott-sinkhorn solver (solvers/transport/ott.py): unavailability, certificate, budget, precision.

Each solve of a new shape or loop shape pays a jax compilation (about a second on CPU), so the problems are
small and shared, and the tests few.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from otbench.registry import list_solvers
from otbench.transport import TransportProblem, solve


def _cloud(cost: str) -> TransportProblem:
    """30 sources and 25 targets with random masses, in boxes that overlap but do not coincide."""
    rng = np.random.default_rng(3)
    a, b = rng.random(30) + 0.1, rng.random(25) + 0.1
    return TransportProblem.from_arrays(rng.random((30, 2)) * 5, a, rng.random((25, 2)) * 5 + 1, b * (a.sum() / b.sum()),
                                        cost=cost)


def test_ott_is_unavailable_without_its_packages(monkeypatch):
    """Without ott and jax importable, ott-sinkhorn is listed unavailable naming them, and solving with it is a
    ValueError (no crash, nothing imported)."""
    monkeypatch.setitem(sys.modules, "ott", None)  # importlib.util.find_spec then answers None
    monkeypatch.setitem(sys.modules, "jax", None)
    info = {i.name: i for i in list_solvers(problem="transport")}["ott-sinkhorn"]
    assert not info.available and "ott" in info.reason and "jax" in info.reason
    with pytest.raises(ValueError, match="unavailable"):
        solve(TransportProblem.from_arrays([[0.0, 0.0]], None, [[1.0, 0.0]], None), "ott-sinkhorn")


@pytest.mark.parametrize("cost", ["euclidean", "sqeuclidean"])
def test_ott_interval_contains_the_exact_value(cost):
    """For W1 and W2², the certified interval of ott-sinkhorn (converged at epsilon 1e-3) holds emd's W and is
    within 2 % of it, and a 100-iteration budget (not converged) still gives an interval that holds W."""
    pytest.importorskip("ott")
    p = _cloud(cost)
    w = solve(p, "emd").value
    r = solve(p, "ott-sinkhorn", epsilon=1e-3, max_iter=5000)
    assert r.lower <= w <= r.upper and r.upper - r.lower <= 2e-2 * w, (r.lower, w, r.upper, r.message)
    assert "converged" in r.message and r.potentials[0].dtype == np.float64
    short = solve(p, "ott-sinkhorn", epsilon=1e-3, max_iter=100)
    assert short.lower <= w <= short.upper and short.iterations == 100 and "iteration budget" in short.message


def test_ott_chunks_continue_the_same_iterations():
    """The iterations run in warm-started compiled calls (the epsilon schedule carried on): 40 iterations as five
    calls of 8 give the potentials of calls of 32 and 8 to 1e-9 of their range; a time budget already
    spent stops after the first call, as "timeout", with an interval that still holds W."""
    pytest.importorskip("ott")
    p = _cloud("sqeuclidean")
    kw = {"epsilon": 1e-3, "max_iter": 40, "epsilon_init": 50.0, "epsilon_decay": 0.9, "threshold": 0.0}
    one = solve(p, "ott-sinkhorn", **kw)
    parts = solve(p, "ott-sinkhorn", **kw, chunk=8)
    assert one.iterations == parts.iterations == 40
    assert np.ptp(one.potentials[0] - parts.potentials[0]) <= 1e-9 * np.ptp(one.potentials[0])
    w = solve(p, "emd").value
    cut = solve(p, "ott-sinkhorn", **kw, time_limit=1e-9, chunk=8)
    assert cut.status == "timeout" and cut.iterations == 8 and cut.lower <= w <= cut.upper


def test_ott_runs_in_float64_whatever_the_global_x64_setting():
    """A solve gives the same answer with jax's global jax_enable_x64 off or on (another module may set it) and
    leaves that setting as it found it."""
    jax = pytest.importorskip("jax")
    pytest.importorskip("ott")
    p = _cloud("euclidean")
    before = jax.config.jax_enable_x64
    try:
        out = {}
        for flag in (False, True):
            jax.config.update("jax_enable_x64", flag)
            out[flag] = solve(p, "ott-sinkhorn", epsilon=1e-3, max_iter=5000)
            assert jax.config.jax_enable_x64 is flag
        assert out[False].upper == out[True].upper and out[False].lower == out[True].lower
    finally:
        jax.config.update("jax_enable_x64", before)
