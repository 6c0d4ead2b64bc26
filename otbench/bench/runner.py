"""Solver timing benchmarks: the per-step LP, the exact W, and whole explorations.

Three benches, each returning one tidy table (a pandas ``DataFrame``, one row
per solver x size x instance x repeat, with the machine and the package
versions on every row):

:func:`bench_steplp`
    Every registered per-step solver (``solvers/``) on LP (7) over a range of
    ``N``. Instances are ``"early"``, ``"mid"`` and ``"late"`` problems captured
    from a real exploration of the paper's map with ``N`` samples
    (:func:`capture_problems`: the LP solved at the first agent-step after
    which the acting agent's view holds at most 90 %, 50 %, 10 % of the mass),
    plus a ``"random"`` one (:func:`random_problem`: uniform points, about half
    the weights depleted, the rest random).
:func:`bench_exact`
    Every backend of :func:`otbench.transport.exact.wasserstein` on uniform clouds
    in the paper's 1500 x 1800 domain (:func:`exact_instance`).
:func:`bench_explore`
    :func:`otbench.explore` end to end with every exact per-step solver, on the
    paper scenario and on the paper's map with more samples.

How a measurement is made
-------------------------
Each cell (one solver at one size) runs in a fresh child process
(``python -c``, fed its job on stdin, reporting each call on a pipe). The child
imports what the solver needs,
makes ``warmup`` untimed calls at the cell's size (for the per-step LP on a
further random instance, so that a kept model is warm but not on the answer;
cvxpy compiles its problem there, and its compile time is reported apart in
``warmup_compile_time``), then times one call per row with
``time.perf_counter`` (garbage collected once before the first, and no
collection during the timed calls, as ``timeit`` does; whole explorations
run with the collector on, as a user runs them). The rows of a
cell cycle through its instances (``early, mid, late, random, early, ...``), so
a solver that keeps a model from call to call (``highs-direct``, ``osqp``,
cvxpy) always starts from a different problem, as it does inside the engine.

Time limits
-----------
``time_limit`` applies to every single call (a warm-up or a measurement): the
parent waits that long for the child's next answer, then kills the child and
records the call ``"timeout"``; the rest of the cell is ``"skipped"``, and so
is every larger size of that solver (times grow with size). ``cell_budget``
bounds a cell: once it is used up no further measurement starts (at least one
always runs) and the remaining rows are ``"skipped"``. A solver that raises,
returns a non-optimal status, or returns a plan that
:func:`otbench.steplp.check_plan` rejects is recorded with that status
(``"failed"`` for the last two kinds) and its message, and the bench goes on. A
solver whose requirements are missing (or whose file does not load) appears
with status ``"unavailable"`` in every row it would have had.

Statuses of a row: ``"optimal"`` (steplp and exact), ``"completed"``
(explore), ``"infeasible"``, ``"failed"``, ``"solver_failed"`` (explore),
``"timeout"``, ``"skipped"``, ``"unavailable"``; :data:`OK_STATUSES` are the
measured ones.

The numerics stay in this module: it writes no files (see
:mod:`otbench.bench.report` for the tables and report on disk).
"""

from __future__ import annotations

import gc
import hashlib
import importlib.metadata
import importlib.util
import math
import os
import pickle
import platform
import select
import struct
import subprocess
import sys
import time
import uuid
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from .._checks import check_float, check_int
from ..errors import InputError, InputTypeError
from ..provenance import provenance
from ..steplp import StepProblem

__all__ = [
    "BENCHES", "OK_STATUSES", "ROW_STATUSES", "STEPLP_INSTANCES", "VERSION_PACKAGES",
    "COMMON_COLUMNS", "MACHINE_COLUMNS", "BENCH_COLUMNS", "table_columns", "default_settings",
    "StepInstance", "capture_problems", "random_problem", "greedy_objective", "steplp_instances", "exact_instance",
    "bench_steplp", "bench_exact", "bench_explore", "run_bench", "machine_info", "fit_slopes",
]

#: The three benches, in the order ``otbench bench all`` runs them.
BENCHES = ("steplp", "exact", "explore")

#: Statuses of a row that was measured and succeeded.
OK_STATUSES = ("optimal", "completed")

#: Every status a row can have.
ROW_STATUSES = ("optimal", "completed", "infeasible", "failed", "solver_failed", "timeout", "skipped", "unavailable")

#: Instance kinds of the per-step LP bench.
STEPLP_INSTANCES = ("early", "mid", "late", "random")

#: Fraction of the mass left in the acting agent's view at which each realistic instance is captured.
CAPTURE_FRACTIONS = {"early": 0.9, "mid": 0.5, "late": 0.1}

#: Distributions whose versions are recorded on every row (column name -> distribution).
VERSION_PACKAGES = {
    "otbench": "otbench", "numpy": "numpy", "scipy": "scipy", "pandas": "pandas", "pyarrow": "pyarrow",
    "numba": "numba", "cvxpy": "cvxpy", "clarabel": "clarabel", "osqp": "osqp", "scs": "scs",
    "highspy": "highspy", "pot": "POT", "matplotlib": "matplotlib",
}

_S, _F, _I, _NI, _B, _NB = "str", "float64", "int64", "Int64", "bool", "boolean"

#: Columns every bench's table starts with (name -> pandas dtype).
COMMON_COLUMNS = {
    "run_id": _S,  # one id per bench call
    "timestamp": _S,  # when the bench started (UTC, ISO 8601)
    "bench": _S,  # steplp | exact | explore
    "solver": _S,  # registry name; for exact, the backend (pot, highs, clarabel)
    "solver_version": _S,  # version of the solver's first requirement (exact: of the backend's package)
    "instance": _S,  # steplp: early | mid | late | random; exact: uniform; explore: the scenario
    "size": _I,  # the x axis of the plots and slopes: N (steplp, explore) or m*n (exact)
    "repeat": _I,  # 0 .. repeats-1
    "seconds": _F,  # wall time of the call (NaN when not measured)
    "status": _S,  # see ROW_STATUSES
    "message": _S,  # the solver's status text, the error, or why the row was not run
    "time_limit": _F,  # seconds allowed to one call
    "cell_budget": _F,  # seconds allowed to the cell (solver x size)
    "warmup_calls": _I,  # untimed calls per cell before the timed ones
}

#: Columns of each bench after the common ones.
BENCH_COLUMNS = {
    "steplp": {
        "N": _I,
        "step": _I,  # exploration step the instance was captured at (-1: random)
        "n_positive": _I,  # points with positive weight (the LP's real size)
        "exact": _B,  # the solver's own claim (SolverInfo.exact)
        "tolerance": _F,  # the relative gap it promises
        "solve_time": _F,  # the result's own solve_time
        "compile_time": _F,  # the result's own compile_time (model building; cvxpy: 0 after the first call)
        "warmup_seconds": _F,  # wall time of the first warm-up call of the cell
        "warmup_compile_time": _F,  # compile_time reported by that call (cvxpy's compilation)
        "objective": _F,  # units x distance (NaN unless optimal)
        "greedy_objective": _F,  # Proposition 1's optimum of the same instance
        "gap": _F,  # (objective - greedy_objective) / greedy_objective
        "float_violation": _F,  # the float answer's constraint residual (certify.finish), NaN if none
        "dual_gap": _F,  # the dual certificate's gap (certify.finish), NaN if none
        "plan_error": _S,  # what check_plan found wrong with the plan ("" if nothing)
        "nit": _NI,
        "capture_seconds": _F,  # time to build this size's instances (the exploration run, for captured ones)
    },
    "exact": {
        "m": _I,
        "n": _I,
        "value": _F,  # W (mass x distance)
        "backend_seconds": _F,  # WassersteinResult.seconds (cost matrix included)
        "pot_value": _F,  # POT's value on the same instance
        "rel_diff_to_pot": _F,  # |value - pot_value| / pot_value
        "warmup_seconds": _F,
    },
    "explore": {
        "N": _I,
        "M": _I,
        "n_agents": _I,
        "seed": _I,
        "T": _NI,
        "agent_steps": _NI,  # sum(steps_per_agent)
        "loop_seconds": _F,  # result.timings["wall_seconds"] (the main loop)
        "solve_seconds": _F,  # result.timings["solve_seconds"]
        "seconds_per_agent_step": _F,  # seconds / agent_steps
        "positions_sha1": _S,  # hash of every (step, agent, x, y) row
        "identical_to_greedy": _NB,  # positions equal to greedy's run of the same scenario
        "warmup_seconds": _F,
    },
}

#: Machine and version columns, the same on every row of one bench call.
MACHINE_COLUMNS = {
    "python": _S, "platform": _S, "cpu": _S, "n_cores": _I, "cpu_affinity": _S, "load_avg_1min": _F,
    "git_commit": _S, "git_dirty": _S, "git_source": _S, "command": _S,
    **{name: _S for name in VERSION_PACKAGES},
}

_DEFAULTS = {
    "steplp": {
        "full": dict(sizes=(100, 316, 1000, 1600, 3162, 10000, 31623, 100000), repeats=5, time_limit=60.0, cell_budget=30.0),
        "quick": dict(sizes=(100, 300, 1000), repeats=2, time_limit=20.0, cell_budget=5.0),
    },
    "exact": {
        "full": dict(sizes=((100, 100), (300, 300), (1000, 1000), (3300, 1600), (5000, 5000), (10000, 5000),
                            (10000, 10000)), repeats=3, time_limit=90.0, cell_budget=90.0),
        "quick": dict(sizes=((50, 50), (100, 100), (200, 200)), repeats=2, time_limit=20.0, cell_budget=5.0),
    },
    "explore": {
        "full": dict(sizes=((1600, 3000), (6400, 3000)), repeats=3, time_limit=100.0, cell_budget=60.0),
        "quick": dict(sizes=((200, 150), (400, 150)), repeats=1, time_limit=30.0, cell_budget=10.0),
    },
}


def default_settings(bench: str, quick: bool = False) -> dict[str, Any]:
    """The default ``sizes``, ``repeats``, ``time_limit`` and ``cell_budget`` of a bench.

    Parameters
    ----------
    bench : {"steplp", "exact", "explore"}
    quick : bool
        The small version (``--quick``, for CI) instead of the full one.

    Returns
    -------
    dict
        ``sizes`` is a tuple of ``N`` (steplp), of ``(m, n)`` (exact) or of
        ``(N, M)`` (explore).
    """
    _check_bench(bench)
    return dict(_DEFAULTS[bench]["quick" if quick else "full"])


def table_columns(bench: str) -> dict[str, str]:
    """Every column of a bench's table, in order, with its pandas dtype."""
    _check_bench(bench)
    return {**COMMON_COLUMNS, **BENCH_COLUMNS[bench], **MACHINE_COLUMNS}


def _check_bench(bench: str) -> None:
    if bench not in BENCHES:
        raise InputError(f"bench must be one of {', '.join(BENCHES)}; got {bench!r}")


# ---------------------------------------------------------------------------
# Machine description


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _ranges(values: Iterable[int]) -> str:
    vals = sorted(values)
    parts: list[str] = []
    i = 0
    while i < len(vals):
        j = i
        while j + 1 < len(vals) and vals[j + 1] == vals[j] + 1:
            j += 1
        parts.append(str(vals[i]) if i == j else f"{vals[i]}-{vals[j]}")
        i = j + 1
    return ",".join(parts)


def machine_info() -> dict[str, Any]:
    """The machine and the installed versions, as recorded on every row.

    Nothing heavy is imported: versions come from the installed distributions'
    metadata (``""`` when a package is not installed).

    Returns
    -------
    dict
        The keys of :data:`MACHINE_COLUMNS` except ``command`` (``python``, ``platform``, ``cpu`` (the model name from
        ``/proc/cpuinfo``), ``n_cores``, ``cpu_affinity`` (the CPUs this
        process may run on, e.g. ``"1"`` under ``taskset -c 1``),
        ``load_avg_1min``, ``git_commit``, ``git_dirty`` and ``git_source``
        (:func:`otbench.provenance.provenance`: the 40-hex commit, ``"true"``/``"false"`` and where they were
        found, each ``"unknown"`` when not found) and one entry per :data:`VERSION_PACKAGES`).
    """
    info: dict[str, Any] = {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "cpu": _cpu_model(),
        "n_cores": int(os.cpu_count() or 1),
        "cpu_affinity": _ranges(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else "",
        "load_avg_1min": float(os.getloadavg()[0]) if hasattr(os, "getloadavg") else float("nan"),
        **provenance().as_dict(),
    }
    for col, dist in VERSION_PACKAGES.items():
        try:
            info[col] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            info[col] = ""
    return info


# ---------------------------------------------------------------------------
# Instances


@dataclass(frozen=True, eq=False)
class StepInstance:
    """One per-step LP instance of the bench.

    Attributes
    ----------
    kind : str
        ``"early"``, ``"mid"``, ``"late"`` (captured) or ``"random"``.
    problem : StepProblem
        The LP, with its own copies of distances and weights (``nearest`` is
        ``None``: every solver sees the LP as stated).
    step : int
        Exploration step it was captured at (-1 for a random one).
    greedy_objective : float
        Its optimum by Proposition 1 (:func:`greedy_objective`).
    capture_seconds : float
        Seconds it took to build (for captured instances, the exploration run
        that captured all of them).
    """

    kind: str
    problem: StepProblem
    step: int
    greedy_objective: float
    capture_seconds: float = 0.0

    @property
    def n_positive(self) -> int:
        """Points of positive weight."""
        return int(np.count_nonzero(self.problem.weights))


class _CaptureDone(Exception):
    """Raised by the capturing observer to end the exploration early."""


def capture_problems(scenario, fractions: Mapping[str, float] | None = None, samples=None) -> dict[str, tuple[int, StepProblem]]:
    """Capture LP (7) instances from a real exploration of ``scenario``.

    The run (greedy solver) is watched by an observer; for each ``(name, f)``
    of ``fractions`` it keeps the problem of the first agent-step after which
    the acting agent's view holds at most ``f`` of the total mass, with its
    own copies of the distances and weights, and ends the run (by raising
    from the observer) once all are taken.

    Parameters
    ----------
    scenario : Scenario
    fractions : mapping of str to float, optional
        Default :data:`CAPTURE_FRACTIONS` (``early`` 0.9, ``mid`` 0.5, ``late`` 0.1).
    samples : array, optional
        The sample points (drawn from the scenario when omitted).

    Returns
    -------
    dict of str to (int, StepProblem)
        The step and the problem, by name (``nearest`` is ``None``).
    """
    from ..engine import explore

    fractions = dict(CAPTURE_FRACTIONS if fractions is None else fractions)
    for name, f in fractions.items():
        check_float(f"fractions[{name!r}]", f, low=0.0, high=1.0)
    pending = sorted(fractions.items(), key=lambda kv: -kv[1])
    total = scenario.M * scenario.N
    out: dict[str, tuple[int, StepProblem]] = {}

    def observe(state) -> None:
        left = int(state.views[state.agent].sum()) / total
        while pending and left <= pending[0][1]:
            name, _ = pending.pop(0)
            p = state.problem
            out[name] = (state.step, StepProblem(
                distances=np.array(p.distances, dtype=np.float64), weights=np.array(p.weights, dtype=np.int64),
                cap=int(p.cap), mass=int(p.mass)))
        if not pending:
            raise _CaptureDone

    try:
        explore(scenario, samples, observers=[observe])
    except _CaptureDone:
        pass
    missing = [name for name, _ in pending]
    if missing:  # (cannot happen: every view ends empty) -- kept as a clear error, not an assert
        raise RuntimeError(f"exploration ended before capturing {', '.join(missing)}")
    return out


def random_problem(N: int, *, seed: int = 0, M: int = 3000, depleted: float = 0.5,
                   domain: tuple[float, float] = (1500.0, 1800.0)) -> StepProblem:
    """A random LP (7) instance: uniform points, partly depleted integer weights.

    The agent and the ``N`` points are uniform in ``domain``; each weight is 0
    with probability ``depleted`` and uniform in ``1..M`` otherwise (integer
    units, a sample starting with ``M``); ``cap`` and ``mass`` are ``N`` (a
    full step). At least enough points keep weight to take the mass.

    Returns
    -------
    StepProblem
    """
    N = check_int("N", N, low=1)
    M = check_int("M", M, low=1)
    check_float("depleted", depleted, low=0.0, high=1.0)
    rng = np.random.default_rng([int(seed), N, 7])
    pts = rng.uniform((0.0, 0.0), domain, size=(N, 2))
    agent = rng.uniform((0.0, 0.0), domain)
    d = np.hypot(pts[:, 0] - agent[0], pts[:, 1] - agent[1])
    w = np.where(rng.random(N) < depleted, 0, rng.integers(1, M + 1, size=N)).astype(np.int64)
    order = rng.permutation(N)
    j = 0
    while int(np.minimum(w, N).sum()) < N:  # refill until the mass fits
        w[order[j]] = M
        j += 1
    return StepProblem(distances=d, weights=w, cap=N, mass=N)


def greedy_objective(problem: StepProblem) -> float:
    """The optimum of LP (7) by Proposition 1, computed here from a full sort.

    Points of positive weight are filled in increasing (distance, index) order,
    each up to ``min(n_j, cap)``; the objective is ``units . d`` over the plan's
    points in increasing index (the greedy solver's own expression). NaN when
    the capacity cannot take the mass.
    """
    d = np.asarray(problem.distances, dtype=np.float64)
    caps = np.minimum(np.asarray(problem.weights, dtype=np.int64), problem.cap)
    pos = np.flatnonzero(caps > 0)
    order = pos[np.lexsort((pos, d[pos]))]
    cum = np.cumsum(caps[order])
    if not len(cum) or cum[-1] < problem.mass:
        return float("nan")
    k = int(np.searchsorted(cum, problem.mass)) + 1
    idx = order[:k]
    units = caps[idx].copy()
    units[-1] -= int(cum[k - 1]) - problem.mass
    srt = np.argsort(idx)
    return float(np.dot(units[srt], d[idx[srt]]))


def steplp_instances(N: int, *, kinds: Sequence[str] = STEPLP_INSTANCES, seed: int = 0, scenario=None) -> list[StepInstance]:
    """The per-step LP instances of size ``N``, in the order of ``kinds``.

    Parameters
    ----------
    N : int
    kinds : sequence of str
        Any of :data:`STEPLP_INSTANCES`.
    seed : int
        Seed of the random instance.
    scenario : Scenario, optional
        The scenario the captured instances come from (default: the paper
        preset with ``N`` samples, seed 36); its ``N`` is set to ``N``.

    Returns
    -------
    list of StepInstance
    """
    from ..scenario import paper_scenario

    N = check_int("N", N, low=1)
    kinds = _check_kinds(kinds)
    sc = (paper_scenario() if scenario is None else scenario).replace(N=N)
    out: dict[str, StepInstance] = {}
    captured = [k for k in kinds if k in CAPTURE_FRACTIONS]
    if captured:
        t0 = time.perf_counter()
        got = capture_problems(sc, {k: CAPTURE_FRACTIONS[k] for k in captured})
        secs = time.perf_counter() - t0
        for k, (step, prob) in got.items():
            out[k] = StepInstance(k, prob, step, greedy_objective(prob), secs)
    if "random" in kinds:
        t0 = time.perf_counter()
        prob = random_problem(N, seed=seed, M=sc.M)
        out["random"] = StepInstance("random", prob, -1, greedy_objective(prob), time.perf_counter() - t0)
    return [out[k] for k in kinds]


def _check_kinds(kinds: Sequence[str]) -> tuple[str, ...]:
    kinds = tuple(kinds)
    bad = [k for k in kinds if k not in STEPLP_INSTANCES]
    if bad or not kinds or len(set(kinds)) != len(kinds):
        raise InputError(f"instances must be distinct names among {', '.join(STEPLP_INSTANCES)}; got {list(kinds)}")
    return kinds


def exact_instance(m: int, n: int, *, seed: int = 0, domain: tuple[float, float] = (1500.0, 1800.0)):
    """Two uniform point clouds in ``domain`` with uniform masses, for the exact-W bench.

    Returns
    -------
    (x, a, y, b)
        ``x`` shape ``(m, 2)``, ``a = 1/m``; ``y`` shape ``(n, 2)``, ``b = 1/n``.
    """
    m = check_int("m", m, low=1)
    n = check_int("n", n, low=1)
    rng = np.random.default_rng([int(seed), m, n, 11])
    x = rng.uniform((0.0, 0.0), domain, size=(m, 2))
    y = rng.uniform((0.0, 0.0), domain, size=(n, 2))
    return x, np.full(m, 1.0 / m), y, np.full(n, 1.0 / n)


# ---------------------------------------------------------------------------
# The child process: one cell


class _SteplpWorker:
    def __init__(self, p: dict) -> None:
        from ..registry import get_solver

        self.solver = get_solver(p["solver"])
        _import_requirements(self.solver)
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


class _ExactWorker:
    def __init__(self, p: dict) -> None:
        from ..transport.exact import wasserstein

        self.w = wasserstein
        self.backend = p["solver"]
        importlib.import_module(_BACKEND_MODULES[self.backend][0])
        self.inst = exact_instance(p["m"], p["n"], seed=p["seed"])
        self.limit = p["time_limit"]
        self.n_warm = p["warmup"]

    def warmup(self) -> dict:
        info = {"warmup_seconds": float("nan")}
        for i in range(self.n_warm):
            t0 = time.perf_counter()
            self.w(*exact_instance(10, 10, seed=1), backend=self.backend, time_limit=self.limit)
            if i == 0:
                info["warmup_seconds"] = time.perf_counter() - t0
        return info

    def measure(self, key) -> dict:
        t0 = time.perf_counter()
        r = self.w(*self.inst, backend=self.backend, time_limit=self.limit)
        seconds = time.perf_counter() - t0
        return {"seconds": seconds, "status": r.status, "message": r.message, "value": float(r.value),
                "backend_seconds": float(r.seconds)}


class _ExploreWorker:
    disable_gc = False  # (whole runs: timed as a user runs them, collector on)

    def __init__(self, p: dict) -> None:
        from ..engine import explore
        from ..registry import get_solver
        from ..scenario import Scenario, draw_samples

        self.explore = explore
        self.name = p["solver"]
        _import_requirements(get_solver(self.name))  # unavailable or unknown: a clear error here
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


def _import_requirements(solver) -> None:
    """Import a solver's modules at set-up, so that the warm-up times its first call, not the imports."""
    for mod in type(solver).requirements:
        importlib.import_module(mod)


_WORKERS = {"steplp": _SteplpWorker, "exact": _ExactWorker, "explore": _ExploreWorker}

#: exact backend -> (module imported at set-up, requirements)
_BACKEND_MODULES = {"pot": ("ot", ("ot",)), "highs": ("scipy.optimize", ("scipy",)),
                    "clarabel": ("clarabel", ("clarabel", "scipy"))}


def _error_text(exc: BaseException) -> str:
    text = f"{type(exc).__name__}: {exc}".strip()
    return text if len(text) <= 500 else text[:497] + "..."


class _Channel:
    """Length-prefixed pickles over a pipe (unbuffered, so ``select`` tells the truth)."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.buf = b""

    def send(self, obj: Any) -> None:
        data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
        data = struct.pack("<Q", len(data)) + data
        while data:
            n = os.write(self.fd, data)
            data = data[n:]

    def _read(self, n: int, deadline: float | None) -> bytes | None:
        """``n`` bytes, or ``None`` at the deadline; ``EOFError`` if the other end closed."""
        while len(self.buf) < n:
            if deadline is not None:
                wait = deadline - time.monotonic()
                if wait <= 0 or not select.select([self.fd], [], [], wait)[0]:
                    return None
            chunk = os.read(self.fd, max(1 << 16, n - len(self.buf)))
            if not chunk:
                raise EOFError("pipe closed")
            self.buf += chunk
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def recv(self, deadline: float | None = None) -> Any:
        """The next object, or ``_NOTHING`` if none arrived before ``deadline`` (``time.monotonic``)."""
        head = self._read(8, deadline)
        if head is None:
            return _NOTHING
        (n,) = struct.unpack("<Q", head)
        body = self._read(n, None)  # (the rest of a message follows its head)
        return pickle.loads(body)


_NOTHING = object()


def _worker_class(kind: str):
    """The worker of ``kind``: one of :data:`_WORKERS`, or ``"package.module:Class"`` (a bench defined elsewhere)."""
    if kind in _WORKERS:
        return _WORKERS[kind]
    module, _, name = kind.partition(":")
    return getattr(importlib.import_module(module), name)


def _child_main() -> None:
    """Entry point of a cell's child process (``python -c``): read the job from stdin, report on fd 3.

    Messages: ``("ready",)`` after set-up (imports, instance), ``("warm", info)``
    after the warm-up, ``("row", i, fields)`` after each measurement,
    ``("budget", i)`` when the cell budget stops it before row ``i``,
    ``("setup_failed", text)``, ``("done",)``.
    """
    out = _Channel(int(os.environ.pop("OTBENCH_BENCH_FD")))
    job = pickle.loads(sys.stdin.buffer.read())
    try:  # solvers that print banners on stdout would garble the progress bars
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
    except OSError:
        pass
    kind, payload, keys, budget = job["kind"], job["payload"], job["keys"], job["budget"]
    try:
        worker = _worker_class(kind)(payload)
    except BaseException as exc:  # noqa: BLE001 - reported to the parent, which records it
        out.send(("setup_failed", _error_text(exc)))
        return
    out.send(("ready",))
    t_cell = time.perf_counter()
    try:
        warm = worker.warmup()
    except BaseException as exc:  # noqa: BLE001 - the measurements will say what fails
        warm = {"warmup_error": _error_text(exc)}
    out.send(("warm", warm))
    gc.collect()
    if getattr(worker, "disable_gc", True):
        gc.disable()  # (as timeit does: no collection pause inside a timed call)
    for i, key in enumerate(keys):
        if i > 0 and time.perf_counter() - t_cell > budget:
            out.send(("budget", i))
            return
        try:
            fields = worker.measure(key)
        except BaseException as exc:  # noqa: BLE001 - a raising solver is a failed row
            fields = {"status": "failed", "message": _error_text(exc)}
        out.send(("row", i, fields))
    out.send(("done",))


#: How long a child may take to import what it needs and build its instance.
SETUP_SECONDS = 120.0


def _start_child(job: dict) -> tuple[subprocess.Popen, _Channel]:
    r, w = os.pipe()
    env = dict(os.environ)
    env["OTBENCH_BENCH_FD"] = str(w)
    pkg_root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = pkg_root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    try:
        proc = subprocess.Popen(
            [sys.executable, "-c", "from otbench.bench.runner import _child_main; _child_main()"],
            stdin=subprocess.PIPE, pass_fds=(w,), env=env,
        )
    finally:
        os.close(w)
    try:
        proc.stdin.write(pickle.dumps(job, protocol=pickle.HIGHEST_PROTOCOL))
        proc.stdin.close()
    except (BrokenPipeError, OSError):
        pass  # the child died at once: the parent sees the pipe close
    return proc, _Channel(r)


@dataclass
class _Cell:
    kind: str
    solver: str
    size: int
    keys: list  # (instance, repeat) per planned row, in run order
    payload: dict
    base: dict  # columns shared by the cell's rows
    per_instance: dict = field(default_factory=dict)  # instance -> its columns


def _run_cell(cell: _Cell, *, time_limit: float, cell_budget: float, on_row: Callable[[], None]) -> tuple[list[dict], bool]:
    """Run one cell in a child process; returns its rows (one per key) and whether a call timed out."""
    proc, chan = _start_child({"kind": cell.kind, "payload": cell.payload, "keys": cell.keys, "budget": cell_budget})
    results: dict[int, dict] = {}
    warm: dict = {}
    timed_out = False
    ticked = 0
    filler: tuple[int, str, str] | None = None  # (first row not run, status, message)
    try:
        phase, current = "setup", 0
        deadline = time.monotonic() + SETUP_SECONDS + time_limit
        while True:
            try:
                msg = chan.recv(deadline)
            except (EOFError, OSError, pickle.UnpicklingError):
                try:
                    code = proc.wait(10)
                except subprocess.TimeoutExpired:
                    code = None
                text = f"worker process died (exit code {code})"
                if phase == "measure":
                    results[current] = {"status": "failed", "message": text}
                    filler = (current + 1, "skipped", "not run: the worker died at an earlier call")
                else:
                    filler = (0, "failed", text + (" during the warm-up" if phase == "warm" else " while starting"))
                break
            if msg is _NOTHING:
                timed_out = phase != "setup"
                if phase == "setup":
                    filler = (0, "failed", f"worker did not start within {SETUP_SECONDS + time_limit:g} s")
                elif phase == "warm":
                    filler = (0, "timeout", f"warm-up call did not finish within the time limit of {time_limit:g} s")
                else:
                    results[current] = {"status": "timeout",
                                        "message": f"did not finish within the time limit of {time_limit:g} s"}
                    filler = (current + 1, "skipped", "not run: an earlier call of this cell timed out")
                break
            deadline = time.monotonic() + time_limit
            tag = msg[0]
            if tag == "ready":
                phase = "warm"
            elif tag == "warm":
                warm, phase = msg[1], "measure"
            elif tag == "row":
                results[msg[1]] = msg[2]
                current = msg[1] + 1
                ticked += 1
                on_row()
            elif tag == "budget":
                filler = (msg[1], "skipped",
                          f"not run: the cell budget of {cell_budget:g} s was used up after {msg[1]} measurement(s)")
                break
            elif tag == "setup_failed":
                filler = (0, "failed", f"could not set up: {msg[1]}")
                break
            elif tag == "done":
                break
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        os.close(chan.fd)
    if filler is not None:
        start, status, message = filler
        for i in range(start, len(cell.keys)):
            results.setdefault(i, {"status": status, "message": message})
    for _ in range(len(cell.keys) - ticked):
        on_row()
    warm_error = warm.pop("warmup_error", "")
    rows = []
    for i, (inst, rep) in enumerate(cell.keys):
        fields = dict(results.get(i, {"status": "failed", "message": "no result"}))
        if warm_error and fields.get("status") not in OK_STATUSES and "warm-up" not in fields.get("message", ""):
            fields["message"] = f"{fields.get('message', '')} (warm-up: {warm_error})".strip()
        rows.append({**cell.base, **cell.per_instance.get(inst, {}), "instance": inst, "repeat": rep, **warm, **fields})
    return rows, timed_out


# ---------------------------------------------------------------------------
# The benches


def _check_common(repeats: int, warmup: int, time_limit: float, cell_budget: float) -> None:
    check_int("repeats", repeats, low=1)
    check_int("warmup", warmup, low=0)
    check_float("time_limit", time_limit, low=0.0, low_open=True)
    check_float("cell_budget", cell_budget, low=0.0, low_open=True)


def _solver_choice(solvers: Sequence[str] | None, *, exact_only: bool) -> list:
    from ..registry import list_solvers

    infos = list_solvers()
    by_name = {i.name: i for i in infos}
    if solvers is None:
        return [i for i in infos if i.exact or not exact_only]
    if isinstance(solvers, str):
        solvers = [solvers]
    solvers = list(solvers)
    unknown = [s for s in solvers if s not in by_name]
    if unknown or not solvers or len(set(solvers)) != len(solvers):
        raise InputError(f"solvers must be distinct registered solver names; unknown: {', '.join(map(repr, unknown))}; "
                         f"known: {', '.join(sorted(by_name))}" if unknown else
                         f"solvers must be a non-empty list of distinct names, got {solvers!r}")
    return [by_name[s] for s in solvers]


def _check_sizes_int(sizes: Iterable[int], name: str = "sizes") -> tuple[int, ...]:
    try:
        sizes = tuple(sizes)
    except TypeError:
        raise InputTypeError(f"{name} must be a sequence of integers, got {sizes!r}") from None
    if not sizes:
        raise InputError(f"{name} must hold at least one size")
    return tuple(check_int(f"{name} (each size)", s, low=1) for s in sizes)


def _check_pairs(sizes: Iterable, name: str, what: str) -> tuple[tuple[int, int], ...]:
    out = []
    try:
        sizes = tuple(sizes)
    except TypeError:
        raise InputTypeError(f"{name} must be a sequence of {what} pairs, got {sizes!r}") from None
    if not sizes:
        raise InputError(f"{name} must hold at least one size")
    for s in sizes:
        if isinstance(s, int | np.integer) and not isinstance(s, bool):
            s = (s, s) if what == "(m, n)" else (s, 3000)
        try:
            a, b = s
        except (TypeError, ValueError):
            raise InputError(f"{name} must hold {what} pairs, got {s!r}") from None
        out.append((check_int(f"{name} (each size)", a, low=1), check_int(f"{name} (each size)", b, low=1)))
    return tuple(out)


class _Progress:
    def __init__(self, total: int, desc: str, progress: bool | None) -> None:
        from tqdm import tqdm

        disable = None if progress is None else not progress  # None: only on a terminal
        self.bar = tqdm(total=total, desc=desc, unit="call", file=sys.stderr, disable=disable, dynamic_ncols=True)

    def cell(self, text: str) -> None:
        self.bar.set_postfix_str(text, refresh=True)

    def tick(self, n: int = 1) -> None:
        self.bar.update(n)

    def close(self) -> None:
        self.bar.close()


class _Run:
    """Shared bookkeeping of one bench call: rows, metadata, checkpoint, progress."""

    def __init__(self, bench: str, *, time_limit: float, cell_budget: float, warmup: int, command: str, checkpoint,
                 progress, total: int) -> None:
        self.bench = bench
        now = datetime.now(UTC)
        self.meta = {
            "run_id": f"{bench}-{now:%Y%m%dT%H%M%SZ}-{uuid.uuid4().hex[:6]}",
            "timestamp": now.isoformat(timespec="seconds"),
            "bench": bench, "time_limit": float(time_limit), "cell_budget": float(cell_budget), "warmup_calls": warmup,
            **machine_info(), "command": command or "(python API)",
        }
        self.rows: list[dict] = []
        self.checkpoint = checkpoint
        self.time_limit, self.cell_budget = time_limit, cell_budget
        self.progress = _Progress(total, f"bench {bench}", progress)
        self.timed_out_at: dict[str, int] = {}

    def not_run(self, base: dict, keys: list, per_instance: dict, status: str, message: str) -> None:
        for inst, rep in keys:
            self.rows.append({**base, **per_instance.get(inst, {}), "instance": inst, "repeat": rep,
                              "status": status, "message": message})
        self.progress.tick(len(keys))

    def cell(self, cell: _Cell, info) -> None:
        """Run (or record as unavailable / skipped) one cell."""
        if info is not None and not info.available:
            self.not_run(cell.base, cell.keys, cell.per_instance, "unavailable", info.reason or "unavailable")
        elif cell.solver in self.timed_out_at:
            self.not_run(cell.base, cell.keys, cell.per_instance, "skipped",
                         f"not run: timed out at the smaller size {self.timed_out_at[cell.solver]}")
        else:
            self.progress.cell(f"{cell.solver} @ {cell.size}")
            rows, timed_out = _run_cell(cell, time_limit=self.time_limit, cell_budget=self.cell_budget,
                                        on_row=self.progress.tick)
            self.rows.extend(rows)
            if timed_out:
                self.timed_out_at[cell.solver] = cell.size
        if self.checkpoint is not None:
            self.checkpoint(self.frame())

    def frame(self):
        return _frame(self.bench, [{**self.meta, **r} for r in self.rows])


def _frame(bench: str, rows: list[dict], cols: dict[str, str] | None = None):
    import pandas as pd

    cols = table_columns(bench) if cols is None else cols
    df = pd.DataFrame(rows, columns=list(cols))
    for c, dt in cols.items():
        if dt == "str":
            df[c] = df[c].map(lambda v: "" if v is None or (isinstance(v, float) and math.isnan(v)) else str(v))
            df[c] = df[c].astype("str")
        elif dt in ("int64", "Int64"):
            df[c] = pd.array(df[c].tolist(), dtype="Int64")
            if dt == "int64":
                df[c] = df[c].fillna(-1).astype("int64")
        elif dt == "bool":
            df[c] = df[c].fillna(False).astype(bool)
        elif dt == "boolean":
            df[c] = pd.array([None if v is None or (isinstance(v, float) and math.isnan(v)) else bool(v)
                              for v in df[c].tolist()], dtype="boolean")
        else:
            df[c] = pd.to_numeric(df[c], errors="coerce").astype("float64")
    return df


def _finish(run: _Run):
    run.progress.close()
    return run.frame()


def _guard(run: _Run, body: Callable[[], None]):
    """Run ``body``; on an interrupt or error, hand the rows so far to the checkpoint first."""
    try:
        body()
    except BaseException:
        run.progress.close()
        if run.checkpoint is not None and run.rows:
            run.checkpoint(run.frame())
        raise
    return _finish(run)


def _limits(d: dict, repeats: int | None, warmup: int, time_limit: float | None,
            cell_budget: float | None) -> tuple[int, float, float]:
    """The repeats, time limit and cell budget asked for (``d``'s defaults where None), checked."""
    repeats = d["repeats"] if repeats is None else repeats
    time_limit = d["time_limit"] if time_limit is None else time_limit
    cell_budget = d["cell_budget"] if cell_budget is None else cell_budget
    _check_common(repeats, warmup, time_limit, cell_budget)
    return repeats, time_limit, cell_budget


def _steplp_cells(run: _Run, sizes, instances, seed: int, infos, warmup: int, keys: list) -> None:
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
            run.cell(_Cell("steplp", info.name, N, keys, payload, base, per_instance), info)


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
    sizes = _check_sizes_int(d["sizes"] if sizes is None else sizes)
    repeats, time_limit, cell_budget = _limits(d, repeats, warmup, time_limit, cell_budget)
    instances = _check_kinds(instances)
    seed = check_int("seed", seed, low=0)
    infos = _solver_choice(solvers, exact_only=False)
    keys = [(inst, r) for r in range(repeats) for inst in instances]
    run = _Run("steplp", time_limit=time_limit, cell_budget=cell_budget, warmup=warmup, command=command,
               checkpoint=checkpoint, progress=progress, total=len(sizes) * len(infos) * len(keys))

    def body() -> None:
        _steplp_cells(run, sizes, instances, seed, infos, warmup, keys)
        _add_gaps(run.rows)

    return _guard(run, body)


@dataclass(frozen=True)
class _BackendInfo:
    name: str
    available: bool
    reason: str
    version: str


def _backend_infos(backends: Sequence[str] | str | None) -> list[_BackendInfo]:
    """The exact-W backends asked for (default all), checked, each with its availability and version."""
    from ..transport.exact import BACKENDS

    if backends is None:
        backends = BACKENDS
    backends = [backends] if isinstance(backends, str) else list(backends)
    bad = [b for b in backends if b not in BACKENDS]
    if bad or not backends or len(set(backends)) != len(backends):
        raise InputError(f"backends must be distinct names among {', '.join(BACKENDS)}; got {backends!r}")
    infos = []
    for b in backends:
        missing = [m for m in _BACKEND_MODULES[b][1] if importlib.util.find_spec(m) is None]
        dist = {"pot": "POT", "highs": "scipy", "clarabel": "clarabel"}[b]
        try:
            version = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            version = ""
        infos.append(_BackendInfo(b, not missing, f"missing module(s): {', '.join(missing)}" if missing else "",
                                  version))
    return infos


def _compare_to_pot(rows: list[dict]) -> None:
    """Set ``pot_value`` and ``rel_diff_to_pot`` on each row of a size where POT found the optimum."""
    pot = {}
    for r in rows:
        if r["solver"] == "pot" and r.get("status") == "optimal":
            pot.setdefault((r["m"], r["n"]), r["value"])
    for r in rows:
        ref = pot.get((r["m"], r["n"]))
        if ref is not None:
            r["pot_value"] = ref
            v = r.get("value")
            if r.get("status") == "optimal" and v is not None and np.isfinite(v):
                r["rel_diff_to_pot"] = abs(v - ref) / abs(ref) if ref else abs(v - ref)


def bench_exact(sizes: Sequence[tuple[int, int] | int] | None = None, *, backends: Sequence[str] | None = None,
                repeats: int | None = None, warmup: int = 1, time_limit: float | None = None,
                cell_budget: float | None = None, seed: int = 0, quick: bool = False, progress: bool | None = None,
                checkpoint: Callable[[Any], None] | None = None, command: str = ""):
    """Time every exact-W backend on uniform clouds of growing size.

    Parameters
    ----------
    sizes : sequence of (m, n) or int, optional
        Cloud sizes (an int ``k`` is ``(k, k)``); default 100² ... 10000²
        through the paper's 3300 x 1600 (quick: 50², 100², 200²).
    backends : sequence of str, optional
        Any of :data:`otbench.transport.exact.BACKENDS` (default all).
    repeats, warmup, time_limit, cell_budget, seed, quick, progress, checkpoint, command
        As in :func:`bench_steplp` (defaults: 3 repeats, 90 s per call and per
        cell; quick 2, 20 s, 5 s). Each warm-up call is on 10 x 10 points.
        ``time_limit`` is also passed to the HiGHS and Clarabel backends.

    Returns
    -------
    pandas.DataFrame
        Columns :func:`table_columns` ``("exact")``: one row per backend x size
        x repeat; ``size`` is ``m * n`` and ``rel_diff_to_pot`` compares each
        value with POT's on the same instance.
    """
    d = default_settings("exact", quick)
    sizes = _check_pairs(d["sizes"] if sizes is None else sizes, "sizes", "(m, n)")
    repeats, time_limit, cell_budget = _limits(d, repeats, warmup, time_limit, cell_budget)
    seed = check_int("seed", seed, low=0)
    infos = _backend_infos(backends)
    keys = [("uniform", r) for r in range(repeats)]
    order = sorted(sizes, key=lambda s: (s[0] * s[1], s))
    run = _Run("exact", time_limit=time_limit, cell_budget=cell_budget, warmup=warmup, command=command,
               checkpoint=checkpoint, progress=progress, total=len(sizes) * len(infos) * len(keys))

    def body() -> None:
        for m, n in order:
            for info in infos:
                base = {"solver": info.name, "solver_version": info.version, "size": m * n, "m": m, "n": n}
                payload = {"solver": info.name, "m": m, "n": n, "seed": seed, "time_limit": float(time_limit),
                           "warmup": warmup}
                run.cell(_Cell("exact", info.name, m * n, keys, payload, base), info)
        _compare_to_pot(run.rows)

    return _guard(run, body)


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
    sizes = _check_pairs(d["sizes"] if sizes is None else sizes, "sizes", "(N, M)")
    repeats, time_limit, cell_budget = _limits(d, repeats, warmup, time_limit, cell_budget)
    base_sc = paper_scenario()
    if seed is not None:
        base_sc = base_sc.replace(seed=check_int("seed", seed, low=0))
    infos = _solver_choice(solvers, exact_only=True)
    run = _Run("explore", time_limit=time_limit, cell_budget=cell_budget, warmup=warmup, command=command,
               checkpoint=checkpoint, progress=progress, total=len(sizes) * len(infos) * repeats)

    def body() -> None:
        for N, M in sorted(sizes):
            sc = base_sc.replace(N=N, M=M)
            name = _explore_name(N, M)
            keys = [(name, r) for r in range(repeats)]
            for info in infos:
                base = {"solver": info.name, "solver_version": info.version, "size": N, "N": N, "M": M, "n_agents": sc.n_agents, "seed": sc.seed}
                payload = {"solver": info.name, "scenario": sc.to_dict(), "warmup": warmup}
                run.cell(_Cell("explore", info.name, N, keys, payload, base), info)
        ref = {}
        for r in run.rows:
            if r["solver"] == "greedy" and r.get("status") == "completed":
                ref.setdefault(r["instance"], r.get("positions_sha1"))
        for r in run.rows:
            if r.get("status") == "completed" and r["instance"] in ref:
                r["identical_to_greedy"] = r.get("positions_sha1") == ref[r["instance"]]

    return _guard(run, body)


_BENCH_FUNCS = {"steplp": bench_steplp, "exact": bench_exact, "explore": bench_explore}


def run_bench(bench: str, **options: Any):
    """Run the bench called ``bench`` (``"steplp"``, ``"exact"`` or ``"explore"``) with ``options``.

    For ``"exact"`` the option ``solvers`` is accepted as ``backends``.

    Returns
    -------
    pandas.DataFrame
    """
    _check_bench(bench)
    if bench == "exact" and "solvers" in options:
        options["backends"] = options.pop("solvers")
    return _BENCH_FUNCS[bench](**options)


# ---------------------------------------------------------------------------
# Empirical complexity


def fit_slopes(
    table,
    *,
    by: str | Sequence[str] = "solver",
    x: str = "size",
    y: str = "seconds",
    tail: int | None = None,
    min_size: float | None = None,
):
    """Fit ``log10(time) = slope * log10(size) + intercept`` per group (the empirical complexity).

    At each size the group's median ``y`` over its measured rows
    (:data:`OK_STATUSES`) is taken; sizes where any of the group's rows timed
    out are left out (their time is only known to exceed the limit), as are
    sizes with no measured row. Then an ordinary least-squares line through
    the points ``(log10 size, log10 median)``.

    Parameters
    ----------
    table : pandas.DataFrame
        A bench table (or any frame with the columns ``by``, ``x``, ``y`` and ``status``).
    by : str or sequence of str
        The grouping columns (default one fit per solver).
    x, y : str
        The size and time columns.
    tail : int, optional
        Fit only the ``tail`` largest sizes that qualify (the asymptotic regime).
    min_size : float, optional
        Fit only sizes ``>= min_size``.

    Returns
    -------
    pandas.DataFrame
        One row per group: the ``by`` columns, ``slope``, ``intercept``,
        ``r2``, ``n_sizes``, ``size_min``, ``size_max`` (NaN slope when fewer
        than two sizes qualify).
    """
    import pandas as pd

    by = [by] if isinstance(by, str) else list(by)
    if tail is not None:
        tail = check_int("tail", tail, low=2)
    missing = [c for c in [*by, x, y, "status"] if c not in table.columns]
    if missing:
        raise InputError(f"table lacks the column(s) {', '.join(missing)}")
    out = []
    for key, g in table.groupby(by, sort=True, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        censored = set(g.loc[g["status"] == "timeout", x])
        ok = g[g["status"].isin(OK_STATUSES) & np.isfinite(g[y].astype(float)) & (g[y].astype(float) > 0)]
        med = ok.groupby(x)[y].median()
        med = med[[s for s in med.index if s not in censored and (min_size is None or s >= min_size) and s > 0]]
        med = med.sort_index()
        if tail is not None:
            med = med.iloc[-tail:]
        row = dict(zip(by, key))
        if len(med) >= 2:
            lx, ly = np.log10(med.index.to_numpy(dtype=float)), np.log10(med.to_numpy(dtype=float))
            slope, intercept = np.polyfit(lx, ly, 1)
            resid = ly - (slope * lx + intercept)
            ss = float(np.sum((ly - ly.mean()) ** 2))
            r2 = 1.0 - float(np.sum(resid**2)) / ss if ss > 0 else float("nan")
        else:
            slope = intercept = r2 = float("nan")
        row.update(slope=float(slope), intercept=float(intercept), r2=r2, n_sizes=len(med),
                   size_min=float(med.index.min()) if len(med) else float("nan"),
                   size_max=float(med.index.max()) if len(med) else float("nan"))
        out.append(row)
    return pd.DataFrame(out, columns=[*by, "slope", "intercept", "r2", "n_sizes", "size_min", "size_max"])
