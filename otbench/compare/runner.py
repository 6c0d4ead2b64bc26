"""Run several strategies over several seeds of one scenario and measure every run the same way.

:func:`compare` is the Python API behind ``otbench compare``: for each seed it
draws the map once (the scenario's mixture with that seed), runs every strategy
on it with the same agents, starts, ``u_max``, ``dt``, ``M``, ``r_comm`` and
communication model, and computes :func:`otbench.compare.metrics.run_metrics`
on one step grid. Results are tidy tables (pandas, imported when called).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .._checks import check_int
from ..errors import InputError, InputTypeError
from ..provenance import provenance

__all__ = ["CompareSettings", "Comparison", "compare", "check_strategies", "concat"]


@dataclass(frozen=True)
class CompareSettings:
    """How the runs are measured.

    Attributes
    ----------
    every : int
        The curves' step grid: every ``every``-th step and ``M`` (:func:`~otbench.compare.metrics.step_grid`).
    radius : float
        Coverage radius (domain units).
    eps : float
        The threshold of the time to reach ``W <= eps`` (domain units).
    K : int
        Modes per axis of the ergodic metric.
    agent_curves : bool
        Each agent's exact W on the whole grid (else at the last grid step only).
    w2 : bool
        Compute the exact W2 at the last grid step (else NaN: at the paper's size one W2 took 1-5 s,
        ``results/compare/metric_cost/after.txt``).
    agent_w : bool
        Compute each agent's exact W1 (else NaN: at the paper's size 0.3-1 s an agent, same file).
    """

    every: int = 25
    radius: float = 50.0
    eps: float = 100.0
    K: int = 20
    agent_curves: bool = False
    w2: bool = True
    agent_w: bool = True

    def __post_init__(self) -> None:
        check_int("every", self.every, low=1)
        check_int("K", self.K, low=1, high=200)
        for name in ("radius", "eps"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (v > 0 and math.isfinite(v)):
                raise InputError(f"{name} must be a finite number > 0, got {v!r}")


@dataclass(frozen=True, eq=False)
class Comparison:
    """The tables of a comparison (pandas DataFrames).

    Attributes
    ----------
    curves : DataFrame
        One row per (strategy, seed, grid step): ``w`` (team's exact W1), ``ergodic``, ``coverage`` and
        ``w_agent<k>`` (NaN off the last step unless ``agent_curves``).
    runs : DataFrame
        One row per (strategy, seed): the summary metrics and the run's computation time.
    trajectories : DataFrame
        One row per agent-step of every run: ``strategy, seed, step, agent, x, y``.
    settings : CompareSettings
    scenario : dict
        The base scenario (``Scenario.to_dict()``; the seed varies per run).
    """

    curves: object
    runs: object
    trajectories: object
    settings: CompareSettings
    scenario: dict


def check_strategies(names: Sequence[str] | None) -> list[str]:
    """The strategies to run (all registered when ``None``): each must be registered; none twice."""
    from ..engine.strategy import get_strategy, list_strategies

    known = list(list_strategies())
    if names is None:
        return known
    names = list(names)
    if not names:
        raise InputError("strategies: give at least one strategy name")
    for n in names:
        get_strategy(n)  # (raises ValueError naming an unknown or unavailable one)
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"strategies: {', '.join(dup)} given more than once")
    return names


def _run_row(name, seed, res, rm, run_s, metric_s) -> dict:
    turns = int((res.steps["step"] >= 1).sum())
    return {"strategy": name, "seed": seed, "T": rm.T, "w": rm.w[-1], "w2": rm.w2, "ergodic": rm.ergodic[-1],
            "coverage": rm.coverage[-1], "time_to_eps": rm.time_to_eps,
            "w_agent_mean": float(np.mean(rm.w_agents[-1])), "path_length": float(rm.path_length.sum()),
            "contacts": rm.contacts, "first_contact": rm.first_contact, "agent_steps": turns,
            "run_seconds": run_s, "us_per_agent_step": 1e6 * run_s / max(turns, 1),
            "metric_seconds": metric_s, "exact_solves": rm.solves}


def _curve_rows(name, seed, rm) -> dict:
    cols = {"strategy": [name] * len(rm.steps), "seed": [seed] * len(rm.steps), "step": rm.steps, "w": rm.w,
            "ergodic": rm.ergodic, "coverage": rm.coverage}
    for k in range(rm.w_agents.shape[1]):
        cols[f"w_agent{k}"] = rm.w_agents[:, k]
    return cols


def compare(scenario, strategies: Sequence[str] | None = None, seeds: Sequence[int] = (0,),
            settings: CompareSettings = CompareSettings(), *, path: str = "auto",
            progress: Callable[[str], None] | None = None) -> Comparison:
    """Run every strategy on every seed of ``scenario`` and measure the runs (see the module docstring).

    ``run_seconds`` is the exploration loop's ``wall_seconds`` (kernel compilation excluded); the
    per-strategy speed path is ``path`` (``"auto"``: the fastest each strategy runs on; where the batch's runs
    of a strategy repay compiling its kernels, :func:`otbench.engine.warmup.warm_up_batch` compiles them first,
    the rule of ``path="auto"`` applied to the batch).
    """
    import pandas as pd

    from ..engine.loop import explore
    from ..scenario import Scenario, draw_samples
    from .metrics import run_metrics, step_grid

    if not isinstance(scenario, Scenario):
        raise InputTypeError(f"scenario must be a Scenario, got {type(scenario).__name__}")
    names = check_strategies(strategies)
    seeds = [check_int("seed", s, low=0) for s in seeds]
    if not seeds:
        raise InputError("seeds: give at least one seed")
    grid = step_grid(scenario.M, settings.every)
    if path == "auto":  # (many runs in one process: compile a strategy's kernels first where its runs repay it)
        from ..engine.warmup import warm_up_batch

        for name in names:
            warm_up_batch([scenario.replace(seed=s) for s in seeds], strategy=name)
    curves, runs, trajs = [], [], []
    for seed in seeds:
        sc = scenario.replace(seed=seed)
        Y = draw_samples(sc)
        for name in names:
            res = explore(sc, Y, strategy=name, path=path)
            if res.status != "completed":
                raise RuntimeError(f"strategy {name!r}, seed {seed}: run stopped ({res.status}): {res.message}")
            t0 = time.perf_counter()
            rm = run_metrics(res, grid, radius=settings.radius, eps=settings.eps, K=settings.K,
                             agent_curves=settings.agent_curves, with_w2=settings.w2,
                             with_agents=settings.agent_w)
            metric_s = time.perf_counter() - t0
            runs.append({**_run_row(name, seed, res, rm, res.timings["wall_seconds"], metric_s),
                         **provenance().as_dict()})  # per run, so that resumed parts keep their own
            curves.append(pd.DataFrame(_curve_rows(name, seed, rm)))
            st = res.steps
            trajs.append(pd.DataFrame({"strategy": name, "seed": seed, "step": st["step"], "agent": st["agent"],
                                       "x": st["x"], "y": st["y"]}))
            if progress is not None:
                progress(f"seed {seed} {name}: T = {rm.T}, W1 = {rm.w[-1]:.2f}, metrics {metric_s:.1f} s")
    return Comparison(pd.concat(curves, ignore_index=True), pd.DataFrame(runs), pd.concat(trajs, ignore_index=True),
                      settings, scenario.to_dict())


def concat(parts: Sequence[Comparison]) -> Comparison:
    """One comparison of several (e.g. one per seed) made with the same settings and scenario."""
    import pandas as pd

    if not parts:
        raise InputError("concat: give at least one comparison")
    first = parts[0]
    for p in parts[1:]:
        if p.settings != first.settings or p.scenario != first.scenario:
            raise InputError("concat: the comparisons differ in settings or scenario")
    return Comparison(*(pd.concat([getattr(p, name) for p in parts], ignore_index=True)
                        for name in ("curves", "runs", "trajectories")), first.settings, first.scenario)
