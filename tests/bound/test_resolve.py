"""The warm re-solve along a trace: its certificates hold the exact W whatever it starts from, and a trace
with it gives the verdicts and exact values of the cold one."""

from __future__ import annotations

import numpy as np
import ot
import pytest

import otbench
from otbench.bound.resolve import WarmSolve
from otbench.bound.trace import bound_trace
from otbench.transport import TransportProblem, solve
from otbench.transport.certificate import as_coo_parts
from otbench.transport.result import gap_tolerance


def _cold(problem) -> float:
    return float(ot.emd2(problem.a, problem.b, problem.cost_matrix(), numItermax=10**8))


def _problem(seed: int, n: int = 30, m: int = 40, zero_row: bool = True) -> TransportProblem:
    rng = np.random.default_rng(seed)
    a = rng.uniform(0.2, 1.0, n)
    if zero_row:
        a[1] = 0.0  # a point without mass, as the literal series' row 0 at the end of the budget
    return TransportProblem(rng.uniform(0, 100, (n, 2)), a / a.sum(), rng.uniform(0, 100, (m, 2)),
                            np.full(m, 1.0 / m))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_every_round_certifies_an_interval_holding_w_and_the_last_closes_it(seed):
    """From a neighbouring problem's plan and potentials, each round's certificate holds the cold W, and once the
    shortlist holds every violated pair the gap is within the optimality tolerance."""
    p = _problem(seed)
    q = TransportProblem(p.x + np.random.default_rng(seed + 10).normal(0, 3, p.x.shape), p.a, p.y, p.b)
    prev = solve(q, "emd-shortlist")
    r, c, _ = as_coo_parts(prev.plan)
    ws = WarmSolve(p, r, c, prev.potentials, k=3)
    w = _cold(p)
    while True:
        closed = ws.round()
        cert = ws.certificate()
        assert cert.lower <= w * (1 + 1e-12) and w <= cert.upper * (1 + 1e-12)
        if closed:
            break
    assert ws.ok and cert.upper - cert.lower <= gap_tolerance(cert.lower)


def test_a_wild_warm_start_changes_the_work_not_the_answer():
    """Random potentials far from any optimum as the warm start: the closed certificate still holds W to 1e-9."""
    p = _problem(5, zero_row=False)
    rng = np.random.default_rng(6)
    ws = WarmSolve(p, None, None, (rng.normal(0, 1e3, p.n), rng.normal(0, 1e3, p.m)), k=2)
    while not ws.round():
        pass
    cert = ws.certificate()
    assert cert.cost == pytest.approx(_cold(p), rel=1e-9)
    assert cert.lower <= _cold(p) * (1 + 1e-12) <= cert.upper * (1 + 2e-12)


@pytest.fixture(scope="module")
def warm_and_cold():
    sc = otbench.paper_scenario().replace(M=30, N=30, seed=4, r_comm=500.0)
    Y = otbench.draw_samples(sc)
    return [bound_trace(sc, Y, warm=w, rtol=0.0, team_rtol=0.0).frame for w in (True, False)]


def test_warm_and_cold_traces_solved_exactly_agree_to_1e9_with_the_same_verdicts(warm_and_cold):
    """rtol = 0 solves every row exactly: the warm trace's values equal the cold trace's (the registered solver,
    no warm potentials) to 1e-9 relative, and every verdict is the same."""
    warm, cold = warm_and_cold
    assert len(warm) == len(cold) and warm["solved"].all() and cold["solved"].all()
    assert (warm[["step", "agent", "reading"]].values == cold[["step", "agent", "reading"]].values).all()
    assert np.allclose(warm["w"], cold["w"], rtol=1e-9, atol=0)
    assert (warm["decided"].values == cold["decided"].values).all()
    assert (warm["violation"].values == cold["violation"].values).all()
    assert warm["violation"].any() and not warm["violation"].all()  # (both verdicts occur: not a vacuous check)


def test_warm_and_cold_traces_at_the_default_tolerances_decide_alike():
    """At the default rtol the rows' intervals differ, but both are certified: same verdicts, overlapping
    intervals."""
    sc = otbench.paper_scenario().replace(M=30, N=30, seed=7, r_comm=500.0)
    Y = otbench.draw_samples(sc)
    warm, cold = (bound_trace(sc, Y, warm=w).frame for w in (True, False))
    assert (warm["violation"].values == cold["violation"].values).all()
    assert (warm["decided"].values == cold["decided"].values).all()
    assert ((warm["w_lower"] <= cold["w_upper"]) & (cold["w_lower"] <= warm["w_upper"])).all()


def test_warm_with_the_full_carry_is_refused_before_any_work():
    """warm needs the incremental carry's potentials: warm=True with carry='full' is one ValueError naming both."""
    with pytest.raises(ValueError, match="warm.*carry"):
        bound_trace(otbench.paper_scenario().replace(M=20, N=20), carry="full", warm=True)
