"""Tests of otbench.result: the values a run reports at its end."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings

from otbench.engine import explore
from otbench.scenario import Scenario

from hypothesis_strategies import explorations


def _two_agents(seed: int = 17, **changes) -> Scenario:
    """Two agents, M = 20, N = 30 on a 100 x 100 domain: with seed 17 agent 0's last step (10) leaves mass in its
    view, and agent 1's merge later in step 10 empties both views."""
    rng = np.random.default_rng(seed)
    starts = tuple((float(x), float(y)) for x, y in rng.uniform(0, 100, (2, 2)))
    return Scenario(domain=(100.0, 100.0), means=((50.0, 50.0),), covariances=(((400.0, 0.0), (0.0, 400.0)),),
                    mixture_weights=(1.0,), N=30, M=20, starts=starts, h=3, u_max=5.0, seed=seed,
                    r_comm=30.0).replace(**changes)


class _LastState:
    """An observer keeping the engine's running sums of W~ after each agent-step."""

    def __init__(self) -> None:
        self.cum_w_tilde: tuple[float, ...] = ()

    def __call__(self, state) -> None:
        self.cum_w_tilde = tuple(state.cum_w_tilde)


def test_final_w_ub_is_the_bound_at_T_when_a_merge_empties_a_view_after_the_last_step():
    """An agent whose view a merge emptied after its last step reports W_UB^k(T) (its W~ sum: the view is empty),
    not the table's last value, which still counts the mass the merge removed."""
    obs = _LastState()
    r = explore(_two_agents(), observers=[obs])
    rows = np.flatnonzero(r.steps["agent"] == 0)
    assert r.steps["view_mass"][rows[-1]] > 0  # the scenario has the case: mass left after agent 0's last step
    assert r.status == "completed" and not r.final_weights.any()  # and every view is empty at T
    stale = float(r.steps["w_ub"][rows[-1]])
    final = r.final_w_ub()
    assert final[0] == pytest.approx(obs.cum_w_tilde[0], rel=1e-12)
    assert stale - final[0] > 0.1  # the old report (the last logged value) is off by the removed view's term
    assert final[1] == pytest.approx(obs.cum_w_tilde[1], rel=1e-12)


def test_final_w_ub_under_the_component_reading_sums_the_group_at_T():
    """With readings.bound = "component" each agent's W_UB(T) sums the W~ of its contact group at the end."""
    sc = _two_agents()
    sc = sc.replace(readings=dataclasses.replace(sc.readings, bound="component"))
    obs = _LastState()
    r = explore(sc, observers=[obs])
    ends = [r.positions(k)[-1] for k in range(2)]
    together = np.hypot(*(ends[0] - ends[1])) <= sc.r_comm
    want = [sum(obs.cum_w_tilde)] * 2 if together else list(obs.cum_w_tilde)
    assert r.final_w_ub() == pytest.approx(want, rel=1e-12)


@settings(max_examples=20)
@given(explorations())
def test_final_w_ub_never_exceeds_the_last_logged_value(ex):
    """Views only lose mass after an agent's last logged W_UB, so the value at T is at most that one (own reading),
    and equal to it when the agent's own hand-out emptied its view."""
    sc, Y = ex
    r = explore(sc, Y)
    for k, value in enumerate(r.final_w_ub()):
        rows = np.flatnonzero(r.steps["agent"] == k)
        last = float(r.steps["w_ub"][rows[-1]])
        if sc.readings.bound == "own" and r.status == "completed":
            assert value <= last * (1 + 1e-12) + 1e-12
            if r.steps["view_mass"][rows[-1]] == 0.0:
                assert value == pytest.approx(last, rel=1e-12, abs=1e-12)
