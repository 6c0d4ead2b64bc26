"""The whole-exploration bench (:func:`bench_explore`): :func:`otbench.explore` end to end per exact solver.

Each cell (one solver on one scenario) runs in a child process
(:mod:`otbench.bench.harness`) with :class:`ExploreWorker`.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .._checks import check_int
from .benches import default_settings, solver_choice, table_columns
from .harness import Cell, Run, check_pairs, checked_limits, guard, import_requirements

__all__ = ["ExploreWorker", "bench_explore"]

_WORKER = f"{__name__}:ExploreWorker"


class ExploreWorker:
    """The child's side of an explore cell: whole runs of one scenario with one solver (built from the payload).

    ``warmup`` runs the scenario at ``N = 40, M = 20``; ``measure`` times one
    :func:`otbench.explore` and hashes its positions.
    """

    disable_gc = False  # (whole runs: timed as a user runs them, collector on)

    def __init__(self, p: dict) -> None:
        from ..engine import explore
        from ..registry import get_solver
        from ..scenario import Scenario, draw_samples

        self.explore = explore
        self.name = p["solver"]
        import_requirements(get_solver(self.name))  # unavailable or unknown: a clear error here
        self.scenario = Scenario.from_dict(p["scenario"])
        self.samples = draw_samples(self.scenario)
        self.n_warm = p["warmup"]

    def warmup(self) -> dict:
        tiny = self.scenario.replace(N=40, M=20)
        info = {"warmup_seconds": float("nan")}
        for i in range(self.n_warm):
            t0 = time.perf_counter()
            self.explore(tiny, solver=self.name)
            if i == 0:
                info["warmup_seconds"] = time.perf_counter() - t0
        return info

    def measure(self, key) -> dict:
        t0 = time.perf_counter()
        r = self.explore(self.scenario, self.samples, solver=self.name)
        seconds = time.perf_counter() - t0
        steps = int(sum(r.steps_per_agent))
        h = hashlib.sha1()
        for c in ("step", "agent", "x", "y"):
            h.update(np.ascontiguousarray(r.steps[c]).tobytes())
        return {
            "seconds": seconds, "status": r.status, "message": r.message, "T": int(r.T), "agent_steps": steps,
            "loop_seconds": float(r.timings.get("wall_seconds", float("nan"))),
            "solve_seconds": float(r.timings.get("solve_seconds", float("nan"))),
            "seconds_per_agent_step": seconds / steps if steps else float("nan"),
            "positions_sha1": h.hexdigest(),
        }


def _explore_name(N: int, M: int) -> str:
    return "paper" if (N, M) == (1600, 3000) else f"paper-N{N}-M{M}"


def bench_explore(
    sizes: Sequence[tuple[int, int] | int] | None = None,
    *,
    solvers: Sequence[str] | None = None,
    repeats: int | None = None,
    warmup: int = 1,
    time_limit: float | None = None,
    cell_budget: float | None = None,
    seed: int | None = None,
    quick: bool = False,
    progress: bool | None = None,
    checkpoint: Callable[[Any], None] | None = None,
    command: str = "",
):
    """Time whole explorations (:func:`otbench.explore`) with every exact per-step solver.

    Parameters
    ----------
    sizes : sequence of (N, M) or int, optional
        The paper scenario with ``N`` samples and ``M`` robot points (an int is
        ``(N, 3000)``); default ``(1600, 3000)`` (the paper's, instance
        ``"paper"``) and ``(6400, 3000)``; quick ``(200, 150)``, ``(400, 150)``.
    solvers : sequence of str, optional
        Default: every registered solver that claims ``exact`` (available or not).
    repeats, warmup, time_limit, cell_budget, quick, progress, checkpoint, command
        As in :func:`bench_steplp` (defaults: 3 runs, 100 s per run, 60 s per
        cell; quick 1, 30 s, 10 s). ``time_limit`` is per run. Each warm-up
        call is a run at ``N = 40, M = 20``.
    seed : int, optional
        Seed of the sample draw (default: the paper preset's, 36).

    Returns
    -------
    pandas.DataFrame
        Columns :func:`table_columns` ``("explore")``: one row per solver x
        scenario x repeat; ``identical_to_greedy`` compares every position of
        the run with greedy's run of the same scenario (NA when either is
        missing).
    """
    from ..scenario import paper_scenario

    d = default_settings("explore", quick)
    sizes = check_pairs(d["sizes"] if sizes is None else sizes, "sizes", "(N, M)")
    repeats, time_limit, cell_budget = checked_limits(d, repeats, warmup, time_limit, cell_budget)
    base_sc = paper_scenario()
    if seed is not None:
        base_sc = base_sc.replace(seed=check_int("seed", seed, low=0))
    infos = solver_choice(solvers, exact_only=True)
    run = Run("explore", columns=table_columns("explore"), time_limit=time_limit, cell_budget=cell_budget,
              warmup=warmup, command=command,
              checkpoint=checkpoint, progress=progress, total=len(sizes) * len(infos) * repeats)

    def body() -> None:
        for N, M in sorted(sizes):
            sc = base_sc.replace(N=N, M=M)
            name = _explore_name(N, M)
            keys = [(name, r) for r in range(repeats)]
            for info in infos:
                base = {"solver": info.name, "solver_version": info.version, "size": N, "N": N, "M": M, "n_agents": sc.n_agents, "seed": sc.seed}
                payload = {"solver": info.name, "scenario": sc.to_dict(), "warmup": warmup}
                run.cell(Cell(_WORKER, info.name, N, keys, payload, base), info)
        ref = {}
        for r in run.rows:
            if r["solver"] == "greedy" and r.get("status") == "completed":
                ref.setdefault(r["instance"], r.get("positions_sha1"))
        for r in run.rows:
            if r.get("status") == "completed" and r["instance"] in ref:
                r["identical_to_greedy"] = r.get("positions_sha1") == ref[r["instance"]]

    return guard(run, body)
