"""Tests of otbench.engine.strategy: the strategy seam and its folder registry."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

import otbench
from otbench.engine import BaseStrategy, get_strategy, list_strategies
from otbench.engine import strategy as strategy_module


def test_the_papers_strategy_is_registered_and_the_default():
    """The folder registry lists 'paper', and explore(strategy='paper') is the default run."""
    assert "paper" in list_strategies()
    sc = otbench.paper_scenario().replace(N=200, M=100)
    a, b = otbench.explore(sc), otbench.explore(sc, strategy="paper")
    assert a.T == b.T and np.array_equal(a.steps["goal"], b.steps["goal"])


def test_unknown_strategy_and_parameter_are_clear_errors():
    """An unknown name or parameter raises one ValueError naming it."""
    with pytest.raises(ValueError, match="unknown strategy 'nope'"):
        get_strategy("nope")
    with pytest.raises(ValueError, match="takes no parameter"):
        get_strategy("paper", speed=3)
    with pytest.raises(TypeError, match="strategy must be"):
        get_strategy(3)


NEAREST = '''
from otbench.engine.motion import move
from otbench.engine.state import Turn
from otbench.engine.strategy import BaseStrategy


class Strategy(BaseStrategy):
    name = "nearest-first"
    description = "go to the nearest point of positive weight; hand out as the paper does"
    source = "a test"
    paths = ("reference", "compiled")

    def start(self, run, views, hand, planner):
        sc = run.scenario

        def turn(k, step):
            prev = run.positions[k]
            cands = views.candidates(k, 1, "knn", 0.0, 1.0, 1)
            goal = int(cands[0])
            new = move(prev, tuple(run.samples[goal]), sc.u_max, sc.dt, "clamped")
            mass = min(run.cap, run.totals[k])
            objective, fallback, problem, plan, failure = views.hand_out(k, step, new, prev, mass, hand)
            return Turn(prev, new, goal, 1, mass, objective, fallback, cands, problem, plan, failure)

        return turn
'''


def test_a_strategy_file_in_the_path_runs_without_engine_changes(tmp_path, monkeypatch):
    """A strategy dropped in OTBENCH_STRATEGIES_PATH runs through explore, is the h = 1 paper run, and spends all mass."""
    (tmp_path / "nearest.py").write_text(textwrap.dedent(NEAREST))
    monkeypatch.setenv("OTBENCH_STRATEGIES_PATH", str(tmp_path))
    strategy_module._registry.cache_clear()
    try:
        sc = otbench.paper_scenario().replace(N=150, M=60, h=1)
        r = otbench.explore(sc, strategy="nearest-first")
        assert r.status == "completed" and r.final_weights.sum() == 0
        paper = otbench.explore(sc)  # with h = 1 the paper's goal is the nearest positive point too
        assert np.array_equal(r.steps["goal"], paper.steps["goal"]) and r.T == paper.T
        kernels = pytest.importorskip("otbench.engine._kernels")
        if kernels.load() is None:  # (the indexed path is then refused for the missing kernels instead)
            pytest.skip("numba kernels not available here: the indexed path's refusal of the strategy is not checked")
        with pytest.raises(ValueError, match="runs on the path"):
            otbench.explore(sc, strategy="nearest-first", path="indexed")
    finally:
        monkeypatch.delenv("OTBENCH_STRATEGIES_PATH")
        strategy_module._registry.cache_clear()


def test_the_base_strategy_cannot_run_unfinished():
    """A strategy without a start method is not silently a no-op."""

    class Bare(BaseStrategy):
        name = "bare"

    with pytest.raises(NotImplementedError):
        Bare().start(None, None, None, "auto")


class _Teleport(BaseStrategy):
    """Jumps to a random sample each turn, far beyond u_max * dt (it does not declare bounded_moves)."""

    name = "teleport-test"
    paths = ("reference", "compiled")

    def start(self, run, views, hand, planner):
        from otbench.engine.turns import hand_out_turn

        rng = np.random.default_rng(0)

        def turn(k, step):
            j = int(rng.integers(run.N))
            return hand_out_turn(run, views, hand, k, step, run.positions[k], tuple(run.samples[j]), goal=j)

        return turn


def test_a_strategy_with_long_moves_gets_every_contact_test():
    """A strategy that moves farther than u_max * dt (not bounded_moves) is tested for contact at every turn on the
    compiled path, so its contacts are the numpy reference's, though skipping would have missed some."""
    kernels = pytest.importorskip("otbench.engine._kernels")
    if kernels.load() is None:
        pytest.skip("numba kernels not available here")
    from otbench.scenario import paper_scenario

    sc = paper_scenario().replace(N=200, M=40, u_max=0.5, r_comm=15.0)
    compiled = otbench.explore(sc, strategy=_Teleport(), path="compiled")
    reference = otbench.explore(sc, strategy=_Teleport(), path="reference")
    assert compiled.path == "compiled" and len(reference.contacts) > 0
    assert compiled.contacts == reference.contacts
    assert np.array_equal(compiled.final_weights, reference.final_weights)
