"""The child's side of the transport bench: :class:`TransportWorker` (one solver on one cell's problems).

Named to the harness (:mod:`otbench.bench.harness`) as
``"otbench.bench.transport.worker:TransportWorker"``. Besides the time, each
call's peak resident memory is read from ``/proc/self/status`` (``VmHWM``,
after resetting it through ``/proc/self/clear_refs``).
"""

from __future__ import annotations

import importlib
import time

import numpy as np

__all__ = ["TransportWorker", "WORKER_KIND"]

#: The worker's name to the harness.
WORKER_KIND = f"{__name__}:TransportWorker"


def _status_kb(field_: str) -> int:
    with open("/proc/self/status", encoding="ascii") as fh:
        for line in fh:
            if line.startswith(field_ + ":"):
                return int(line.split()[1]) * 1024
    return -1


def _reset_peak() -> bool:
    try:
        with open("/proc/self/clear_refs", "w", encoding="ascii") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


class TransportWorker:
    """The child's side of a transport cell: a solver on a set of problems, each at each schedule point (or repeat).

    Built from the payload of :func:`otbench.bench.transport.bench.bench_transport`'s
    cells (the solver's name, ``"exact"`` for the reference solves, the problems'
    arrays and cost, the schedule); ``measure(((instance, sample), repeat))`` times one
    call and records its certified interval and peak memory.
    """

    def __init__(self, p: dict) -> None:
        from ...registry import get_solver
        from ...transport.problem import TransportProblem

        self.solver = get_solver(p["solver"]) if p["solver"] != "exact" else None
        if self.solver is not None:
            for mod in type(self.solver).requirements:
                importlib.import_module(mod)
        self.problems = {k: TransportProblem(*arrs[:4], cost=arrs[4]) for k, arrs in p["problems"].items()}
        self.points = p["points"]  # sample index -> params
        self.budget_key = p["budget_key"]
        self.solver_time_limit = p["solver_time_limit"]
        self.run_cap = p["run_cap"]
        self.n_warm = p["warmup"]
        self.stopped: dict[tuple, str] = {}  # (instance, other params) -> why the larger budgets are skipped
        self.history: dict[tuple, list] = {}  # (instance, other params) -> [(budget, seconds), ...]
        self.time_limit = p["time_limit"]
        rng = np.random.default_rng(5)
        self.warm = TransportProblem(rng.random((10, 2)), np.full(10, 0.1), rng.random((12, 2)), np.full(12, 1 / 12),
                                     cost=p.get("cost", "euclidean"))  # (the cell's cost: its kernels are compiled)

    def _call(self, problem, params: dict):
        from ...transport.solve import solve

        if self.solver is None:
            return solve(problem, "exact", **params)
        return self.solver.solve(problem, **params)

    def warmup(self) -> dict:
        info = {"warmup_seconds": float("nan")}
        params = dict(self.points[0]) if self.points else {}
        for i in range(self.n_warm):
            t0 = time.perf_counter()
            self._call(self.warm, params)
            if i == 0:
                info["warmup_seconds"] = time.perf_counter() - t0
        return info

    def _too_long(self, group, budget, seconds: float, nxt) -> str:
        """Why the next budget is not run, predicted from the runs so far ("" to run it).

        With two runs or more: a straight line through the first and the last
        (a fixed cost plus a cost per unit of budget) must stay under
        ``run_cap``. After the first run only: the time scaled by the budget
        ratio must stay under 80 % of ``time_limit`` (so that the child is not killed).
        """
        seen = self.history.setdefault(group, [])
        seen.append((float(budget), seconds))
        if nxt is None or not budget:
            return ""
        if len(seen) >= 2:
            (b0, t0), (b1, t1) = seen[0], seen[-1]
            pred = t1 + max(t1 - t0, 0.0) / (b1 - b0) * (nxt - b1) if b1 > b0 else t1
            limit, what = self.run_cap, f"run_cap {self.run_cap:g} s"
        else:
            pred = seconds * nxt / budget
            limit, what = 0.8 * self.time_limit, f"80 % of the time limit {self.time_limit:g} s"
        if pred > limit:
            return f"not run: budget {nxt:g} would take about {pred:.3g} s (extrapolated) > {what}"
        return ""

    def _next_budget(self, sample: int):
        """The budget of the next schedule point if it only differs from ``sample``'s in its budget."""
        if sample + 1 >= len(self.points):
            return None
        a, b = dict(self.points[sample]), dict(self.points[sample + 1])
        ba, bb = a.pop(self.budget_key, None), b.pop(self.budget_key, None)
        return bb if a == b and isinstance(ba, int | float) and isinstance(bb, int | float) and bb > ba else None

    def measure(self, key) -> dict:
        (inst, sample), _rep = key
        params = dict(self.points[sample])
        group = (inst, tuple((k, v) for k, v in params.items() if k != self.budget_key))
        if group in self.stopped:
            return {"status": "skipped", "message": self.stopped[group]}
        if self.solver_time_limit and "time_limit" not in params:
            params["time_limit"] = float(self.run_cap)
        before = _status_kb("VmRSS")
        reset = _reset_peak()
        t0 = time.perf_counter()
        r = self._call(self.problems[inst], params)
        seconds = time.perf_counter() - t0
        peak = _status_kb("VmHWM") if reset else float("nan")
        if self.budget_key is not None:
            budget = params.get(self.budget_key)
            nxt = self._next_budget(sample)
            if r.status in ("failed", "timeout"):
                self.stopped[group] = f"not run: the smaller budget ended {r.status}"
            elif seconds > self.run_cap:
                self.stopped[group] = f"not run: the smaller budget took {seconds:.3g} s > run_cap {self.run_cap:g} s"
            elif self.budget_key == "max_iter" and r.iterations is not None and budget is not None \
                    and r.iterations < budget - 1:  # (tolerates a count that stops one short of the budget)
                self.stopped[group] = f"not run: converged in {r.iterations} < {budget} iterations"
            else:
                why = self._too_long(group, budget, seconds, nxt)
                if why:
                    self.stopped[group] = why
        return {
            "seconds": seconds, "status": r.status, "message": str(r.message)[:500], "value": float(r.value),
            "lower": float(r.lower), "upper": float(r.upper), "certified": r.status == "optimal",
            "rel_gap": float(r.relative_gap), "marginal_error": float(r.marginal_error),
            "iterations": None if r.iterations is None else int(r.iterations), "solver_seconds": float(r.seconds),
            "certificate_seconds": float(r.certificate_seconds), "rss_peak": float(peak),
            "rss_delta": float(peak - before) if reset else float("nan"),
        }
