"""The incremental carry: every interval holds the exact W, and a trace with it decides as the full carry does."""

from __future__ import annotations

import numpy as np
import ot
import pytest

import otbench
from otbench.bound.incremental import IncrementalCertificate
from otbench.bound.trace import Recorder, agent_series, certify_series, team_series
from otbench.transport import TransportProblem, solve


def _cold(problem) -> float:
    return float(ot.emd2(problem.a, problem.b, problem.cost_matrix(), numItermax=10**8))


def _walk(rng, steps: int, n0: int = 6, m: int = 25):
    """Problems like a run's: a heavy row that moves, a new row a step, masses renormalised, a zero-mass row."""
    y = rng.uniform(0, 100, (m, 2))
    b = np.full(m, 1.0 / m)
    pts = list(rng.uniform(0, 100, (n0, 2)))
    here = rng.uniform(0, 100, 2)
    for t in range(steps):
        here = here + rng.normal(0, 5, 2)
        pts.append(here.copy())
        x = np.vstack([here, rng.uniform(0, 100, 2), np.array(pts)])  # row 1: a far point of zero mass
        a = np.concatenate([[0.5 - 0.4 * t / steps, 0.0], np.full(len(pts), 1.0)])
        a[2:] *= (1.0 - a[0]) / a[2:].sum()
        yield TransportProblem(x, a, y, b)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_every_carried_interval_holds_the_exact_w(seed):
    """Carried from one solve over moving, growing, renormalised problems, lower <= W <= upper at every step."""
    rng = np.random.default_rng(seed)
    probs = list(_walk(rng, 12))
    inc = IncrementalCertificate()
    res = solve(probs[0], "emd-shortlist")
    inc.keep(probs[0], res.plan, res.potentials)
    for p in probs[1:]:
        lower, upper = inc.interval(p)
        w = _cold(p)
        assert lower <= w * (1 + 1e-12) + 1e-12 and w <= upper * (1 + 1e-12) + 1e-12
        assert upper - lower < 0.5 * w  # (close enough to be of use: not an empty statement)


def test_a_solve_without_both_potentials_is_refused():
    """keep() needs the certified, exactly feasible pair (u, v); a missing u is one ValueError naming it."""
    p = next(_walk(np.random.default_rng(3), 1))
    res = solve(p, "emd-shortlist")
    with pytest.raises(ValueError, match="potentials"):
        IncrementalCertificate().keep(p, res.plan, (None, res.potentials[1]))


def test_incremental_and_full_carry_give_the_same_verdicts_on_a_small_run():
    """On a small run, every row's verdict is the same with either carry, the two certified intervals of each row
    overlap (both hold the same W), and the two w (each within ``rtol`` of W) are within ``rtol`` of each other."""
    sc = otbench.paper_scenario().replace(M=60, N=50, seed=4, r_comm=500.0)
    Y = otbench.draw_samples(sc)
    rec = Recorder.for_scenario(sc)
    result = otbench.explore(sc, Y, observers=[rec])
    final = result.final_w_ub()
    series = [(list(agent_series(rec, k, Y, sc.M, final=(result.T, final[k]))), 2e-3) for k in range(sc.n_agents)]
    series += [(list(team_series(rec, r, Y, sc.M)), 1e-2) for r in ("assumption1", "empirical")]
    for items, rtol in series:
        inc = certify_series(items, rtol=rtol, carry="incremental", warm=False)  # (the same re-solves as "full")
        full = certify_series(items, rtol=rtol, carry="full")
        for a, b in zip(inc, full):
            assert (a["decided"], a["violation"]) == (b["decided"], b["violation"])
            assert b["w_lower"] <= a["w_upper"] * (1 + 1e-9) and a["w_lower"] <= b["w_upper"] * (1 + 1e-9)
            assert abs(a["w"] - b["w"]) <= rtol * max(a["w_upper"], b["w_upper"])


class _AttachedOnly(IncrementalCertificate):
    """The carry before the following candidate: the unshifted and the attached ``v`` only."""

    def _following(self, problem, moved, old, new):
        return self._attached(problem, moved, old, new)


def test_the_following_candidate_keeps_more_of_the_dual_when_heavy_rows_move():
    """Three heavy rows sharing a map each move a few units (the paper's agents' unspent masses): the carried
    lower bound with the candidate that follows them loses under a third of what the attached shift alone
    loses, summed over eight draws, and stays below the exact W."""
    lost = {"following": 0.0, "attached": 0.0}
    for seed in range(8):
        rng = np.random.default_rng(seed)
        y = rng.uniform(0, 100, (150, 2))
        x = np.vstack([rng.uniform(20, 80, (3, 2)), rng.uniform(0, 100, (30, 2))])
        a = np.concatenate([np.full(3, 0.25), np.full(30, 0.25 / 30)])
        p0 = TransportProblem(x, a, y, np.full(150, 1 / 150))
        x1 = x.copy()
        x1[:3] += rng.normal(0, 3, (3, 2))
        p1 = TransportProblem(x1, a, y, np.full(150, 1 / 150))
        res, w = solve(p0, "emd-shortlist"), _cold(p1)
        for name, carry in (("following", IncrementalCertificate()), ("attached", _AttachedOnly())):
            carry.keep(p0, res.plan, res.potentials)
            lower, _ = carry.interval(p1)
            assert lower <= w * (1 + 1e-12)
            lost[name] += (w - lower) / w
    assert lost["following"] < lost["attached"] / 3


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_nearest_completion_bounds_w_and_beats_the_rank_one_one_when_several_rows_are_added(seed):
    """Three points added and every mass renormalised (the empirical team series' step): the carried plan
    completed by sending each added row to its nearest columns gives an upper bound below AWR's rank-one
    completion's summed over four steps, each at or above the exact W."""
    from otbench.bound.incremental import nearest_completion
    from otbench.transport.certificate import awr_completion, round_to_marginals, upper_bound

    rng = np.random.default_rng(seed)
    y = rng.uniform(0, 100, (60, 2))
    pts = rng.uniform(0, 100, (30, 2))
    p0 = TransportProblem(pts, np.full(30, 1 / 30), y, np.full(60, 1 / 60))
    res = solve(p0, "emd-shortlist")
    gain = 0.0
    for step in range(1, 5):
        pts = np.vstack([pts, rng.uniform(0, 100, (3, 2))])
        p = TransportProblem(pts, np.full(len(pts), 1 / len(pts)), y, np.full(60, 1 / 60))
        w = _cold(p)
        up_near = upper_bound(p, round_to_marginals(p, res.plan, nearest_completion)[0])
        up_awr = upper_bound(p, round_to_marginals(p, res.plan, awr_completion)[0])
        assert w * (1 - 1e-12) <= up_near and w * (1 - 1e-12) <= up_awr
        gain += up_awr - up_near
    assert gain > 0
