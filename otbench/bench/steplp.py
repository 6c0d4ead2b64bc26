"""The per-step LP bench (:func:`bench_steplp`): every registered per-step solver on LP (7) over a range of ``N``.

Instances are ``"early"``, ``"mid"`` and ``"late"`` problems captured from a
real exploration of the paper's map with ``N`` samples, plus a ``"random"``
one (:mod:`otbench.bench.instances`). Each cell runs in a child process
(:mod:`otbench.bench.harness`) with :class:`SteplpWorker`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .._checks import check_int
from ..steplp import StepProblem
from .benches import default_settings, solver_choice, table_columns
from .harness import Cell, Run, check_sizes, checked_limits, guard, import_requirements
from .instances import STEPLP_INSTANCES, check_kinds, random_problem, steplp_instances

__all__ = ["SteplpWorker", "bench_steplp"]

_WORKER = f"{__name__}:SteplpWorker"


class SteplpWorker:
    """The child's side of a steplp cell: one solver on the LPs of one ``N`` (built from the payload).

    ``warmup`` solves a further random LP; ``measure((instance, repeat))``
    times one solve and checks its plan (:func:`otbench.steplp.check_plan`).
    """

    def __init__(self, p: dict) -> None:
        from ..registry import get_solver

        self.solver = get_solver(p["solver"])
        import_requirements(self.solver)
        self.problems = {k: StepProblem(d, w, cap, mass) for k, (d, w, cap, mass) in p["problems"].items()}
        d, w, cap, mass = p["warm_problem"]
        self.warm = StepProblem(d, w, cap, mass)
        self.n_warm = p["warmup"]
        # One solve of a 10-point LP while setting up (under SETUP_SECONDS, not the per-call
        # limit): what a first call compiles or imports lazily (numba kernels on a cold cache
        # take seconds) is then not charged to the warm-up at size N. Errors show up later.
        tiny = StepProblem(np.linspace(1.0, 10.0, 10), np.full(10, 3, np.int64), 2, 5)
        try:
            self.solver.solve(tiny)
        except Exception:  # noqa: BLE001 - the measured calls will record it
            pass

    def warmup(self) -> dict:
        info = {"warmup_seconds": float("nan"), "warmup_compile_time": float("nan")}
        for i in range(self.n_warm):
            t0 = time.perf_counter()
            r = self.solver.solve(self.warm)
            if i == 0:
                info = {"warmup_seconds": time.perf_counter() - t0,
                        "warmup_compile_time": float(getattr(r, "compile_time", float("nan")))}
        return info

    def measure(self, key: tuple[str, int]) -> dict:
        from ..steplp import check_plan

        prob = self.problems[key[0]]
        t0 = time.perf_counter()
        r = self.solver.solve(prob)
        seconds = time.perf_counter() - t0
        status, message = str(r.status), str(r.message)
        err = check_plan(prob, r) if status == "optimal" else None
        if err is not None:
            status, message = "failed", f"plan check: {err} (solver said: {message})"
        extra = r.extra if isinstance(r.extra, dict) else {}
        return {
            "seconds": seconds, "status": status, "message": message,
            "solve_time": float(r.solve_time), "compile_time": float(r.compile_time),
            "objective": float(r.objective) if status == "optimal" else float("nan"),
            "float_violation": float(extra.get("float_violation", float("nan"))) + 0.0,  # (no -0.0)
            "dual_gap": float(extra.get("dual_gap", float("nan"))),
            "plan_error": err or "", "nit": int(r.nit),
        }


def _steplp_cells(run: Run, sizes, instances, seed: int, infos, warmup: int, keys: list) -> None:
    """Run every solver's cell at every ``N`` of bench steplp, smallest first, on that size's instances."""
    for N in sorted(sizes):
        run.progress.cell(f"instances @ N = {N}")
        insts = steplp_instances(N, kinds=instances, seed=seed)
        warm = random_problem(N, seed=seed + 1_000_003)
        per_instance = {i.kind: {"step": i.step, "n_positive": i.n_positive, "greedy_objective": i.greedy_objective,
                                 "capture_seconds": i.capture_seconds} for i in insts}
        payload_problems = {i.kind: (i.problem.distances, i.problem.weights, i.problem.cap, i.problem.mass)
                            for i in insts}
        for info in infos:
            base = {"solver": info.name, "solver_version": info.version, "size": N, "N": N, "exact": bool(info.exact),
                    "tolerance": float(info.tolerance)}
            payload = {"solver": info.name, "problems": payload_problems, "warmup": warmup,
                       "warm_problem": (warm.distances, warm.weights, warm.cap, warm.mass)}
            run.cell(Cell(_WORKER, info.name, N, keys, payload, base, per_instance), info)


def _add_gaps(rows: list[dict]) -> None:
    """Set each row's ``gap``: (objective - greedy's) / greedy's on its instance (absolute if 0), both finite."""
    for r in rows:
        ref, obj = r.get("greedy_objective", float("nan")), r.get("objective", float("nan"))
        if obj is not None and ref is not None and np.isfinite(obj) and np.isfinite(ref):
            r["gap"] = (obj - ref) / ref if ref != 0 else obj - ref


def bench_steplp(sizes: Sequence[int] | None = None, *, solvers: Sequence[str] | None = None,
                 instances: Sequence[str] = STEPLP_INSTANCES, repeats: int | None = None, warmup: int = 1,
                 time_limit: float | None = None, cell_budget: float | None = None, seed: int = 0,
                 quick: bool = False, progress: bool | None = None,
                 checkpoint: Callable[[Any], None] | None = None, command: str = ""):
    """Time every per-step solver on LP (7) over a range of ``N``.

    Parameters
    ----------
    sizes : sequence of int, optional
        Values of ``N`` (default :func:`default_settings`: 100 ... 100,000
        log-spaced, plus the paper's 1600; ``quick``: 100, 300, 1000).
    solvers : sequence of str, optional
        Registry names (default: every registered solver, available or not).
    instances : sequence of str
        Instance kinds (:data:`STEPLP_INSTANCES`); see :func:`steplp_instances`.
    repeats : int, optional
        Timed calls per instance (default 5; quick 2).
    warmup : int
        Untimed calls per cell first, on a further random instance.
    time_limit : float, optional
        Seconds allowed to one call (default 60; quick 20).
    cell_budget : float, optional
        Seconds allowed to one solver at one ``N`` (default 30; quick 5).
    seed : int
        Seed of the random instances.
    quick : bool
        Use the quick defaults.
    progress : bool or None
        Progress bar on stderr: ``None`` shows it on a terminal only.
    checkpoint : callable, optional
        Called with the table so far after every cell, and before an
        interruption or error propagates (to write partial results).
    command : str
        The command line to record (the CLI passes its own).

    Returns
    -------
    pandas.DataFrame
        Columns :func:`table_columns` ``("steplp")``: one row per solver x N x
        instance x repeat, in run order.
    """
    d = default_settings("steplp", quick)
    sizes = check_sizes(d["sizes"] if sizes is None else sizes)
    repeats, time_limit, cell_budget = checked_limits(d, repeats, warmup, time_limit, cell_budget)
    instances = check_kinds(instances)
    seed = check_int("seed", seed, low=0)
    infos = solver_choice(solvers, exact_only=False)
    keys = [(inst, r) for r in range(repeats) for inst in instances]
    run = Run("steplp", columns=table_columns("steplp"), time_limit=time_limit, cell_budget=cell_budget,
              warmup=warmup, command=command,
              checkpoint=checkpoint, progress=progress, total=len(sizes) * len(infos) * len(keys))
    run.meta.update(seed=seed, repeats=repeats)  # (every row: what re-running a cell needs beside the command)

    def body() -> None:
        _steplp_cells(run, sizes, instances, seed, infos, warmup, keys)
        _add_gaps(run.rows)

    return guard(run, body)
