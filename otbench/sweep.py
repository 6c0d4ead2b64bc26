"""Sweeps: grids of explorations or bound checks, run on Dask, resumable.

A sweep is a TOML file with three parts::

    task = "explore"            # or "validate-bound", "bound-trace", "compare", "transport"
    task_timeout = 600          # optional: seconds per task (the CLI's --task-timeout wins)

    [base]                      # the base scenario: any key of Scenario.from_dict
    preset = "paper"            # (preset, N, M, h, starts, r_comm, [base.readings] ...)
    N = 400

    [grid]                      # the axes; the tasks are their Cartesian product
    seed = { start = 0, stop = 100 }      # a range (stop excluded, optional step) ...
    r_comm = [50.0, 100.0, 200.0, 400.0, inf]   # ... or a list, or one value

Grid keys (a key may appear once; ``seeds`` is accepted for ``seed``):

* scenario fields: ``seed``, ``N``, ``M``, ``h``, ``r0``, ``delta``, ``u_max``,
  ``dt``, ``r_comm`` (a number, TOML ``inf`` or ``"inf"``), ``starts`` (a list of
  start lists, one per grid value);
* readings: ``neighbours``, ``motion``, ``comm``, ``bound``, ``max_candidates``,
  ``finished_agents_communicate``;
* ``n_agents``: keep the first ``n_agents`` of the base scenario's starts (more
  than it has is an error of that task);
* ``explore`` only: ``solver`` (default ``"greedy"``);
* ``validate-bound`` only: ``definition`` (default ``"share"``), ``every``
  (default 1); ``solver`` there is the exact transport solver of each W
  (default ``"exact"``, :func:`otbench.transport.solve`);
* ``bound-trace`` only: ``every`` (default 1), ``rtol`` (default 2e-3),
  ``team_rtol`` (default 1e-2) and ``series`` (comma-separated names of
  :data:`otbench.bound.trace.SERIES`, default all) of
  :func:`otbench.bound.trace.bound_trace`.
* ``compare`` only: ``strategy`` (default ``"paper"``; see ``strategies/``),
  ``every`` (the W1 grid, default 25), ``radius`` (default 50), ``eps``
  (default 100): one strategy on one map measured as ``otbench compare`` does
  (``docs/compare.md``).
* ``transport`` only: ``family`` (one of
  :data:`otbench.bench.transport.families.FAMILIES`, default ``"uniform"``), ``size``
  (the generator's size: n = m for clouds, the step for in-loop families, the
  resolution for dotmark; default 1000), ``solver`` (a transport solver, default
  ``"emd-shortlist"``), ``seed`` (the clouds' and images' seed, and the base
  scenario's for in-loop families), ``repeats`` (default 1) and ``time_limit``
  (seconds one solver call may take, default 600): one cell of
  ``otbench bench transport`` (:func:`otbench.bench.transport.bench.bench_transport`,
  each call in its own child process, peak RSS measured there).

Limits: a sweep of more than :data:`DEFAULT_MAX_TASKS` tasks (or the file's
``max_tasks``, or ``run_sweep(max_tasks=...)`` / ``--max-tasks``) is refused when
the file is read, before anything is expanded or written; the count is the
product of the axis lengths and a range axis stays a ``range``
(:func:`iter_tasks` builds each task from its index). A task whose run is
outside :data:`otbench._checks.RUN_LIMITS` fails with that error.

Exit codes of ``otbench sweep``: :data:`EXIT_DONE` (0) every task done,
:data:`EXIT_USAGE` (2) a user error, :data:`EXIT_TASKS_FAILED` (3) some tasks
recorded failed or timed out.

Types are checked when the file is read (an unknown key or a wrong type is an
error naming it); value ranges are checked by :class:`otbench.Scenario` inside
each task, so an impossible combination (``h = 11``, ``n_agents`` beyond the
starts) fails that task only, recorded as ``"failed"`` with its error text.

Tasks and their ids
-------------------
Each grid point is one task, in the order of the grid keys as written (the last
key varies fastest). Its id is the first 16 hex digits of the SHA-1 of the
canonical JSON (sorted keys, no spaces) of ``{"task", "base", "params"}``,
where ``base`` is the fully resolved base scenario (``Scenario.to_dict``) and
``params`` the grid point with its values normalised (integers as integers,
reals as floats, ``inf`` as ``"inf"``). Equal parameters give equal ids on any
machine; a change to the base scenario changes every id.

Seeds: a task's only randomness is the draw of its sample points,
``numpy.random.default_rng(seed)`` in :func:`otbench.scenario.draw_samples`,
where ``seed`` is the task's ``seed`` grid value (or the base scenario's seed
when the grid has no ``seed`` axis). Nothing is derived from worker, order or
time, so a task gives the same row wherever and whenever it runs (up to its
timing fields ``wall_seconds``, ``solver_seconds`` and the record's ``seconds``).

Rows
----
``compare``: :data:`COMPARE_COLUMNS` and ``w_curve`` (the team's exact W1 on the
grid, written as comma-separated text). ``explore``: :data:`EXPLORE_COLUMNS` (``T``, ``steps_per_agent``,
``first_contact_t``, ``final_w_ub_mean``, ``wall_seconds``, and ``M``,
``n_agents``, ``run_status`` for the summary). ``validate-bound``: the fields of
:func:`otbench.bound.validate.bound_row` (``instance`` is the task's index in the
grid, ``kind`` is ``"sweep"``). ``bound-trace``: per run, the literal reading's
steps, violations (certified), agents failing, largest excess and first
violation, and the steps and violations on the grid alone (``literal_grid_*``:
steps divisible by ``every``, a systematic sample without the last rows each
series adds); the team bound's median and largest ratio to the exact team W
under each reading; exact solves and seconds.
``transport``: :data:`TRANSPORT_ROW_COLUMNS` (the cell's rows of the transport
bench summarised: statuses, certified rows, W*, the best relative error, the
median solver seconds, the largest peak RSS, the first message, e.g. why
``fits`` refused the problem: such rows are ``skipped``, not failed).

Files
-----
``DIR/sweep.lock`` (pid, host, start) exists while a sweep runs there: a second
sweep on ``DIR`` is refused naming them; a lock of a dead pid on this host is
stale and taken over (:func:`otbench.outdir.sweep_lock`).
``DIR/sweep.toml`` is a copy of the sweep (so ``status`` knows every task);
``DIR/tasks/<id>.json`` holds one finished task (status ``done``, ``failed`` or
``timeout``), written atomically by the driver as its result arrives. A re-run
skips every task whose file exists (``retry=True`` redoes failed and timed-out
ones). ``summarize`` writes ``DIR/results.parquet``, ``DIR/results.csv`` and
``DIR/summary.md``.

Time limit: with a limit set, the driver keeps at most one task per worker
thread in flight (two without one), so a task starts when it is submitted;
one still running ``task_timeout`` seconds after submission is cancelled and
recorded ``"timeout"``. Dask cannot interrupt
a running Python function, so a timed-out computation still runs to its end on
its worker (its result is discarded).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import InputError, InputTypeError

__all__ = [
    "TASK_KINDS", "GRID_KEYS", "EXPLORE_COLUMNS", "COMPARE_COLUMNS", "TRANSPORT_ROW_COLUMNS", "TIMING_FIELDS", "SweepSpec", "Task",
    "parse_sweep", "load_sweep", "expand", "iter_tasks", "task_id", "run_task", "check_task_limit",
    "DEFAULT_MAX_TASKS", "EXIT_DONE", "EXIT_USAGE", "EXIT_TASKS_FAILED",
    "records_frame", "summary_markdown",
    "run_sweep", "sweep_status", "summarize_sweep", "read_records",
]

TASK_KINDS = ("explore", "validate-bound", "bound-trace", "compare", "transport")

#: Largest sweep run without ``--max-tasks`` (or ``max_tasks`` in the file): a grid over it is
#: refused before anything is expanded or written. Each task leaves a file of about 1 KB.
DEFAULT_MAX_TASKS = 100_000

#: Exit codes of ``otbench sweep``: every task done; a user error (bad file or option, a grid over the
#: task limit, a folder in use by another sweep); some tasks recorded failed or timed out.
EXIT_DONE, EXIT_USAGE, EXIT_TASKS_FAILED = 0, 2, 3

_INT_KEYS = ("seed", "N", "M", "h", "max_candidates", "n_agents", "every", "size", "repeats")
_FLOAT_KEYS = ("r0", "delta", "u_max", "dt", "r_comm", "rtol", "team_rtol", "radius", "eps", "time_limit")
_STR_KEYS = ("neighbours", "motion", "comm", "bound", "solver", "definition", "strategy", "family",
             "series")
_BOOL_KEYS = ("finished_agents_communicate",)
_POINTS_KEYS = ("starts",)
_ONLY = {"solver": ("explore", "validate-bound", "transport"), "family": ("transport",), "size": ("transport",),
         "repeats": ("transport",), "time_limit": ("transport",), "definition": ("validate-bound",),
         "every": ("validate-bound", "bound-trace", "compare"),
         "rtol": ("bound-trace",), "team_rtol": ("bound-trace",), "series": ("bound-trace",),
         "strategy": ("compare",), "radius": ("compare",), "eps": ("compare",)}

#: Every key a grid may hold.
GRID_KEYS = _INT_KEYS + _FLOAT_KEYS + _STR_KEYS + _BOOL_KEYS + _POINTS_KEYS

#: Columns of an ``explore`` task's row.
EXPLORE_COLUMNS = (
    "T", "steps_per_agent", "first_contact_t", "final_w_ub_mean", "wall_seconds", "M", "n_agents", "run_status",
)

#: Fields of a record or row that depend on timing, not on the parameters.
TIMING_FIELDS = ("seconds", "wall_seconds", "solver_seconds")

_READING_KEYS = ("neighbours", "motion", "comm", "bound", "max_candidates", "finished_agents_communicate")
_SCENARIO_KEYS = ("seed", "N", "M", "h", "r0", "delta", "u_max", "dt", "r_comm", "starts")


@dataclass(frozen=True)
class Task:
    """One grid point: what to run, fully determined by its parameters.

    Attributes
    ----------
    id : str
        Stable id (see the module docstring).
    index : int
        Position in the grid.
    kind : str
        ``"explore"`` or ``"validate-bound"``.
    base : dict
        The resolved base scenario (``Scenario.to_dict``).
    params : dict
        The grid point (normalised values).
    config : str
        The point's configuration label: the varying keys other than ``seed``.
    """

    id: str
    index: int
    kind: str
    base: dict
    params: dict
    config: str

    def payload(self) -> dict:
        """The plain dict sent to a worker (JSON-able)."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep file.

    Attributes
    ----------
    kind : str
        Task kind.
    base : dict
        Resolved base scenario (``Scenario.to_dict``).
    grid : dict
        Key -> tuple of normalised values (a ``range`` for a range axis), in file order.
    task_timeout : float or None
        Default per-task time limit in seconds.
    max_tasks : int or None
        The file's task limit (default :data:`DEFAULT_MAX_TASKS`).
    """

    kind: str
    base: dict
    grid: dict
    task_timeout: float | None = None
    max_tasks: int | None = None

    @property
    def n_tasks(self) -> int:
        """The number of tasks, the product of the axis lengths (nothing is expanded)."""
        return math.prod(len(v) for v in self.grid.values())

    def canonical(self) -> str:
        """Canonical JSON of the spec (two files with equal specs give equal strings)."""
        return _canonical({"kind": self.kind, "base": self.base, "grid": {k: list(v) for k, v in self.grid.items()}})


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _norm_value(key: str, i: int, v: Any) -> Any:
    name = f"grid.{key}[{i}]"
    if key in _INT_KEYS:
        if isinstance(v, bool) or not isinstance(v, int):
            if isinstance(v, float) and v.is_integer():
                return int(v)
            raise InputTypeError(f"{name} must be an integer, got {v!r}")
        return int(v)
    if key in _FLOAT_KEYS:
        if isinstance(v, str) and v.strip().lower() in ("inf", "infinity"):
            return "inf"
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise InputTypeError(f"{name} must be a number" + (" or 'inf'" if key == "r_comm" else "") + f", got {v!r}")
        if math.isnan(v):
            raise InputError(f"{name} must be a number, got NaN")
        return "inf" if math.isinf(v) and v > 0 else float(v)
    if key in _STR_KEYS:
        if not isinstance(v, str):
            raise InputTypeError(f"{name} must be a string, got {v!r}")
        if key == "series":
            _check_series(name, v)
        return v
    if key in _BOOL_KEYS:
        if not isinstance(v, bool):
            raise InputTypeError(f"{name} must be true or false, got {v!r}")
        return v
    # starts: a list of (x, y) pairs
    try:
        pts = [[float(a), float(b)] for a, b in v]
    except (TypeError, ValueError):
        raise InputTypeError(f"{name} must be a list of [x, y] starts, got {v!r}") from None
    if not pts:
        raise InputError(f"{name} must hold at least one start")
    return pts


def _check_series(name: str, value: str) -> None:
    from .bound.trace import SERIES

    names = [x.strip() for x in value.split(",")]
    if not names or any(x not in SERIES for x in names) or len(set(names)) < len(names):
        raise InputError(f"{name} must be distinct comma-separated names among {', '.join(SERIES)}, got {value!r}")


def _axis(key: str, spec: Any) -> tuple | range:
    if isinstance(spec, Mapping):
        unknown = set(spec) - {"start", "stop", "step"}
        if unknown or "stop" not in spec:
            raise InputError(f"grid.{key} as a table must be a range {{start, stop[, step]}}, got {dict(spec)!r}")
        if key not in _INT_KEYS:
            raise InputTypeError(f"grid.{key} is not an integer key; give a list of values")
        parts = {}
        for part in ("start", "stop", "step"):
            v = spec.get(part, {"start": 0, "step": 1}.get(part))
            if isinstance(v, bool) or not isinstance(v, int):
                raise InputTypeError(f"grid.{key}.{part} must be an integer, got {v!r}")
            parts[part] = v
        if parts["step"] == 0:
            raise InputError(f"grid.{key}.step must not be 0")
        values = range(parts["start"], parts["stop"], parts["step"])
        if not values:
            raise InputError(f"grid.{key} is empty")
        return values  # integers without repeats: kept lazy, never listed before the task limit is checked
    elif isinstance(spec, list):  # for starts: a list of start lists, one per grid value
        values = spec
    else:
        values = [spec]
    if not values:
        raise InputError(f"grid.{key} is empty")
    out = tuple(_norm_value(key, i, v) for i, v in enumerate(values))
    seen = set()
    for v in out:
        c = _canonical(v)
        if c in seen:
            raise InputError(f"grid.{key} repeats the value {v!r}")
        seen.add(c)
    return out


def parse_sweep(data: Mapping[str, Any]) -> SweepSpec:
    """Validate a parsed sweep file and resolve its base scenario.

    Parameters
    ----------
    data : mapping
        The TOML document (see the module docstring).

    Returns
    -------
    SweepSpec

    Raises
    ------
    ValueError, TypeError
        Naming the offending key: unknown top-level or grid key, wrong task kind,
        wrong value type, an invalid base scenario.
    """
    from .scenario import Scenario

    unknown = set(data) - {"task", "base", "grid", "task_timeout", "max_tasks"}
    if unknown:
        raise InputError(f"unknown sweep key(s): {', '.join(sorted(unknown))}; "
                         "allowed: task, base, grid, task_timeout, max_tasks")
    kind = data.get("task")
    if kind not in TASK_KINDS:
        raise InputError(f"task must be one of {', '.join(TASK_KINDS)}, got {kind!r}")
    base = data.get("base", {"preset": "paper"})
    if not isinstance(base, Mapping):
        raise InputTypeError(f"base must be a table of scenario fields, got {base!r}")
    try:
        base_sc = Scenario.from_dict(base)
    except (TypeError, ValueError) as exc:
        raise type(exc)(f"base: {exc}") from None
    grid_in = data.get("grid", {})
    if not isinstance(grid_in, Mapping):
        raise InputTypeError(f"grid must be a table, got {grid_in!r}")
    grid_in = dict(grid_in)
    if "seeds" in grid_in:
        if "seed" in grid_in:
            raise InputError("grid has both seed and seeds; give one")
        grid_in = {("seed" if k == "seeds" else k): v for k, v in grid_in.items()}  # keeps the key's place
    unknown = set(grid_in) - set(GRID_KEYS)
    if unknown:
        raise InputError(f"unknown grid key(s): {', '.join(sorted(unknown))}; allowed: seeds, {', '.join(GRID_KEYS)}")
    for key in grid_in:
        if key in _ONLY and kind not in _ONLY[key]:
            allowed = " or ".join(map(repr, _ONLY[key]))
            raise InputError(f"grid.{key} applies only to task = {allowed}, not {kind!r}")
    grid = {key: _axis(key, spec) for key, spec in grid_in.items()}
    timeout = data.get("task_timeout")
    if timeout is not None:
        if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not timeout > 0:
            raise InputError(f"task_timeout must be a number of seconds > 0, got {timeout!r}")
        timeout = float(timeout)
    max_tasks = data.get("max_tasks")
    if max_tasks is not None and (isinstance(max_tasks, bool) or not isinstance(max_tasks, int) or max_tasks < 1):
        raise InputError(f"max_tasks must be an integer >= 1, got {max_tasks!r}")
    return SweepSpec(kind=kind, base=base_sc.to_dict(), grid=grid, task_timeout=timeout, max_tasks=max_tasks)


def check_task_limit(spec: SweepSpec, max_tasks: int | None = None) -> int:
    """Refuse a sweep of more than ``max_tasks`` tasks (default: the file's, else :data:`DEFAULT_MAX_TASKS`).

    The count is the product of the axis lengths; nothing is expanded.

    Returns
    -------
    int
        The number of tasks.

    Raises
    ------
    ValueError
        Naming the count, each axis's length and the limit.
    """
    limit = max_tasks if max_tasks is not None else (spec.max_tasks or DEFAULT_MAX_TASKS)
    n = spec.n_tasks
    if n > limit:
        axes = " x ".join(f"{k} {len(v):,}" for k, v in spec.grid.items())
        raise InputError(f"the sweep has {n:,} tasks ({axes}), over the task limit of {limit:,}; "
                         "narrow the grid, or raise the limit with --max-tasks N (or max_tasks = N in the file)")
    return n


def load_sweep(path: str | os.PathLike) -> SweepSpec:
    """Read and validate a sweep TOML file.

    Raises
    ------
    ValueError
        When the file is missing or not valid TOML, or as :func:`parse_sweep`.
    """
    from .io import read_toml

    return parse_sweep(read_toml(path, "sweep file"))


def task_id(kind: str, base: Mapping[str, Any], params: Mapping[str, Any]) -> str:
    """The stable id of a task: SHA-1 (16 hex digits) of its canonical JSON."""
    return hashlib.sha1(_canonical({"task": kind, "base": base, "params": params}).encode()).hexdigest()[:16]


def _label(params: Mapping[str, Any], keys: Sequence[str]) -> str:
    if not keys:
        return "all"
    return ", ".join(f"{k}={_canonical(params[k]).strip(chr(34))}" for k in keys)


def iter_tasks(spec: SweepSpec) -> Iterator[Task]:
    """The tasks of a sweep one at a time: the Cartesian product of its grid, in file order."""
    keys = list(spec.grid)
    axes = [spec.grid[k] for k in keys]
    varying = [k for k in keys if k != "seed" and len(spec.grid[k]) > 1]
    for i in range(spec.n_tasks):  # itertools.product would first copy every axis (a range) into a tuple
        params, rest = {}, i
        for k, axis in zip(reversed(keys), reversed(axes)):  # the last key varies fastest
            rest, j = divmod(rest, len(axis))
            params[k] = axis[j]
        params = {k: params[k] for k in keys}
        tid = task_id(spec.kind, spec.base, params)
        yield Task(tid, i, spec.kind, spec.base, params, _label(params, varying))


def expand(spec: SweepSpec) -> list[Task]:
    """The tasks of a sweep: the Cartesian product of its grid, in file order.

    Returns
    -------
    list of Task
        One per grid point, each with its stable id and configuration label.
        (:func:`iter_tasks` gives them one at a time.)
    """
    return list(iter_tasks(spec))


def _scenario(base: Mapping[str, Any], params: Mapping[str, Any]):
    from .scenario import Scenario

    sc = Scenario.from_dict(base)
    changes = {k: params[k] for k in _SCENARIO_KEYS + _READING_KEYS if k in params}
    if changes.get("r_comm") == "inf":
        changes["r_comm"] = math.inf
    if "starts" in changes:
        changes["starts"] = tuple(tuple(p) for p in changes["starts"])
    if "n_agents" in params:
        n = params["n_agents"]
        starts = changes.get("starts", sc.starts)
        if not 1 <= n <= len(starts):
            raise InputError(f"n_agents must be in [1, {len(starts)}] (the base scenario's starts), got {n}")
        changes["starts"] = tuple(starts[:n])
    return sc.replace(**changes)


def _execute(task: Mapping[str, Any]) -> dict:
    from ._checks import check_run_size

    params = task["params"]
    sc = _scenario(task["base"], params)
    check_run_size(sc.M, sc.N, sc.n_agents)
    if task["kind"] == "explore":
        from .engine import explore

        r = explore(sc, solver=params.get("solver", "greedy"))
        w = r.final_w_ub()
        return {
            "T": r.T, "steps_per_agent": [int(s) for s in r.steps_per_agent], "first_contact_t": r.first_contact_t,
            "final_w_ub_mean": float(sum(w) / len(w)), "wall_seconds": float(r.timings["wall_seconds"]),
            "M": sc.M, "n_agents": sc.n_agents, "run_status": r.status,
        }
    if task["kind"] == "bound-trace":
        return _bound_trace_row(sc, params)
    if task["kind"] == "compare":
        return _compare_row(sc, params)
    if task["kind"] == "transport":
        return _transport_row(sc, params)
    from .bound.observer import BoundObserver
    from .bound.validate import bound_row
    from .engine import explore
    from .scenario import draw_samples

    definition = params.get("definition", "share")
    samples = draw_samples(sc)
    obs = BoundObserver.for_scenario(sc, samples, definition=definition, every=params.get("every", 1),
                                     solver=params.get("solver", "exact"))
    result = explore(sc, samples, observers=[obs])
    row = bound_row(task["index"], "sweep", definition, sc, result, obs.frame())
    return {k: (v.item() if hasattr(v, "item") else v) for k, v in row.items()}


def _bound_trace_row(sc, params: Mapping[str, Any]) -> dict:
    """A ``bound-trace`` task's row: the literal reading's failures and the team bound's tightness."""
    from .bound.trace import bound_trace

    series = [x.strip() for x in params["series"].split(",")] if "series" in params else None
    every = int(params.get("every", 1))
    tr = bound_trace(sc, every=every, rtol=float(params.get("rtol", 2e-3)),
                     team_rtol=float(params.get("team_rtol", 1e-2)), **({"series": series} if series else {}))
    f = tr.frame
    lit, row = f[f["reading"] == "literal"], {"T": int(f["step"].max()), "n_agents": sc.n_agents}
    bad = lit[lit["violation"]]
    row.update({
        "literal_steps": len(lit), "literal_violations": len(bad),
        # on the grid alone (steps divisible by ``every``; without each series' added last rows): a systematic
        # sample of the steps, for an unbiased share of failing steps
        "literal_grid_steps": int((lit["step"] % every == 0).sum()),
        "literal_grid_violations": int((bad["step"] % every == 0).sum()),
        "literal_agents_failing": int(bad["agent"].nunique()),
        "literal_max_excess": float((lit["w_lower"] - lit["bound"]).clip(lower=0).max()),
        "literal_first_violation": int(bad["step"].min()) if len(bad) else None,
        "first_contact": int(f.loc[f["contact"], "step"].min()) if f["contact"].any() else None,
    })
    for reading in ("assumption1", "empirical"):  # NaN / None for a series not traced
        g = f[f["reading"] == reading]
        row[f"team_{reading}_ratio_median"] = float(g["ratio"].median()) if len(g) else math.nan
        row[f"team_{reading}_ratio_max"] = float(g["ratio"].max()) if len(g) else math.nan
        row[f"team_{reading}_violations"] = int(g["violation"].sum()) if len(g) else None
    row.update({"exact_solves": int(f["solved"].sum()), "rows": len(f),
                "wall_seconds": float(tr.seconds["explore"] + tr.seconds["certify"])})
    return row


#: Columns of a ``compare`` task's row (besides ``w_curve``, the team's exact W1 on the grid, as a list).
COMPARE_COLUMNS = ("T", "w", "w2", "ergodic", "coverage", "time_to_eps", "path_length", "contacts", "wall_seconds",
                   "M", "n_agents", "run_status")


def _compare_row(sc, params: Mapping[str, Any]) -> dict:
    """One strategy on one map, measured as ``otbench compare`` does (the grid: every ``every``-th step, default 25)."""
    from .compare.metrics import run_metrics, step_grid
    from .engine import explore

    r = explore(sc, strategy=params.get("strategy", "paper"))
    grid = step_grid(sc.M, params.get("every", 25))
    rm = run_metrics(r, grid, radius=float(params.get("radius", 50.0)), eps=float(params.get("eps", 100.0)))
    return {"T": r.T, "w": float(rm.w[-1]), "w2": float(rm.w2), "ergodic": float(rm.ergodic[-1]),
            "coverage": float(rm.coverage[-1]), "time_to_eps": None if math.isnan(rm.time_to_eps) else rm.time_to_eps,
            "path_length": float(rm.path_length.sum()), "contacts": rm.contacts,
            "wall_seconds": float(r.timings["wall_seconds"]), "M": sc.M, "n_agents": sc.n_agents,
            "run_status": r.status, "w_curve": [float(v) for v in rm.w]}


#: Columns of a ``transport`` task's row.
TRANSPORT_ROW_COLUMNS = ("family", "solver", "n", "m", "instances", "rows", "statuses", "certified_rows", "w_star",
                         "best_rel_error", "solver_seconds_median", "rss_peak_max_mb", "message")


def _transport_row(sc, params: Mapping[str, Any]) -> dict:
    """One ``otbench bench transport`` cell (family x size x solver x seed), summarised in one row."""
    import statistics

    from .bench.transport.bench import bench_transport

    family, solver = params.get("family", "uniform"), params.get("solver", "emd-shortlist")
    group = "inloop" if family.startswith("inloop-") else family
    limit = float(params.get("time_limit", 600.0))
    df = bench_transport([family], sizes={group: (int(params.get("size", 1000)),)}, solvers=[solver],
                         repeats=int(params.get("repeats", 1)), time_limit=limit, cell_budget=limit,
                         total_budget=1e9, seed=int(params.get("seed", 0)), scenario=sc, progress=False)
    rows = df[df["role"] == "solver"]
    if rows.empty:
        raise RuntimeError(f"the transport bench returned no row for {solver!r} on {family!r}")
    ok = rows[rows["status"].isin(("optimal", "approximate"))]

    def num(v):
        return None if v is None or v != v else float(v)

    msgs = [m for m in rows["message"].astype(str) if m and m != "nan"]
    return {"family": family, "solver": solver, "n": int(rows["n"].iloc[0]), "m": int(rows["m"].iloc[0]),
            "instances": int(rows["instance"].nunique()), "rows": len(rows),
            "statuses": ",".join(sorted(set(rows["status"].astype(str)))),
            "certified_rows": int((rows["status"] == "optimal").sum()), "w_star": num(rows["w_star"].iloc[0]),
            "best_rel_error": num(ok["rel_error"].min()) if len(ok) else None,
            "solver_seconds_median": num(statistics.median(ok["solver_seconds"])) if len(ok) else None,
            "rss_peak_max_mb": num(ok["rss_peak"].max() / 2**20) if len(ok) else None,
            "message": msgs[0][:200] if msgs else ""}


def run_task(task: Mapping[str, Any]) -> dict:
    """Run one task (a :meth:`Task.payload`) and return its record; never raises.

    Returns
    -------
    dict
        ``id``, ``index``, ``kind``, ``params``, ``config``, ``status`` (``"done"``
        or ``"failed"``), ``row`` (dict or None), ``error`` (text or None) and
        ``seconds`` (wall time of the task).
    """
    t0 = time.perf_counter()
    try:
        row, status, error = _execute(task), "done", None
    except Exception as exc:  # a task's failure is data, not a crash of the sweep
        row, status, error = None, "failed", f"{type(exc).__name__}: {exc}"
    return _record(task, status, row, error, time.perf_counter() - t0)


def _record(task: Mapping[str, Any], status: str, row, error, seconds: float) -> dict:
    from .provenance import provenance

    return {
        "id": task["id"], "index": task["index"], "kind": task["kind"], "params": task["params"],
        "config": task["config"], "status": status, "row": row, "error": error, "seconds": float(seconds),
        **provenance().as_dict(),  # of the process that ran the task (or, for a failure it saw, the coordinator)
    }


_PROVENANCE_KEYS = ("git_commit", "git_dirty", "git_source")


def records_frame(records: Sequence[Mapping[str, Any]]):
    """The results table: one row per record (parameters, status, row fields, the code's commit and tree state).

    ``steps_per_agent`` is written as comma-separated text.
    """
    import pandas as pd

    rows = []
    param_keys: list[str] = []
    row_keys: list[str] = []
    for rec in records:
        for k in rec["params"]:
            if k not in param_keys:
                param_keys.append(k)
        for k in rec["row"] or {}:
            if k not in row_keys:
                row_keys.append(k)
    for rec in sorted(records, key=lambda r: r["index"]):
        d = {"id": rec["id"], "index": rec["index"], "config": rec["config"], "status": rec["status"]}
        for k in param_keys:
            v = rec["params"].get(k)
            d[f"param_{k}"] = _canonical(v) if isinstance(v, list) else (math.inf if v == "inf" else v)
        for k in row_keys:
            v = (rec["row"] or {}).get(k)
            d[k] = ",".join(map(str, v)) if isinstance(v, list) else v
        d["error"] = rec["error"]
        d["seconds"] = rec["seconds"]
        for k in _PROVENANCE_KEYS:  # records written before they were recorded: "unknown"
            d[k] = rec.get(k) or "unknown"
        rows.append(d)
    cols = (["id", "index", "config", "status"] + [f"param_{k}" for k in param_keys] + row_keys
            + ["error", "seconds", *_PROVENANCE_KEYS])
    return pd.DataFrame(rows, columns=cols)


_SUMMARY_HEADS = {
    "explore": "| configuration | tasks | done | failed | timeout | pending | T min | T median | T max "
               "| share T < 1.5 M/n_a |",
    "validate-bound": "| configuration | tasks | done | failed | timeout | pending | steps checked | violations "
                      "| instances violating | max W - W_UB | what a zero shows |",
    "bound-trace": "| configuration | tasks | done | failed | timeout | pending | runs with a literal violation "
                   "| share of sampled literal steps violating | largest excess | team bound / W median "
                   "(assumption1, empirical) |",
    "compare": "| configuration | tasks | done | failed | timeout | pending | W1 min | W1 median | W1 max "
               "| coverage median |",
    "transport": "| configuration | tasks | done | failed | timeout | pending | certified rows / rows "
                 "| best relative error (max over tasks) | solver seconds median | peak RSS max (MB) |",
}


#: Cells after ``pending`` in each kind's summary row.
_TAIL_CELLS = {"explore": 4, "validate-bound": 5, "bound-trace": 4, "compare": 4, "transport": 4}


def _summary_tail(kind: str, rows: Sequence[Mapping[str, Any]]) -> str:
    """The cells after ``pending`` of a configuration's summary row (``rows``: its finished tasks' rows)."""
    import statistics

    from .bound.validate import what_a_zero_shows

    if kind == "bound-trace":
        return _trace_tail(rows)
    if kind == "explore":
        Ts = [r["T"] for r in rows]
        share = sum(r["T"] < 1.5 * r["M"] / r["n_agents"] for r in rows) / len(rows)
        return f" {min(Ts)} | {statistics.median(Ts):g} | {max(Ts)} | {share:.2f} |"
    if kind == "transport":
        return _transport_tail(rows)
    if kind == "compare":
        ws = [r["w"] for r in rows]
        return (f" {min(ws):.4g} | {statistics.median(ws):.4g} | {max(ws):.4g} | "
                f"{statistics.median(r['coverage'] for r in rows):.3f} |")
    gaps = [r["max_w_minus_ub"] for r in rows if r["max_w_minus_ub"] == r["max_w_minus_ub"]]
    meaning = what_a_zero_shows(rows[0]["definition"], [r["n_agents"] for r in rows])
    return (f" {sum(r['steps_checked'] for r in rows)} | {sum(r['violations'] for r in rows)} | "
            f"{sum(r['violations'] > 0 for r in rows)} | {max(gaps) if gaps else float('nan'):.3g} | {meaning} |")


def summary_markdown(kind: str, tasks: Sequence[Task], records: Sequence[Mapping[str, Any]]) -> str:
    """The sweep summary as Markdown: one table row per configuration.

    ``explore``: the distribution of ``T`` over the finished runs (count, min,
    median, max) and the share of runs with ``T < 1.5 M / n_agents``.
    ``validate-bound``: instances, steps checked, violations, instances with a
    violation, the largest ``W - W_UB`` and what zero violations there show
    (:func:`otbench.bound.validate.what_a_zero_shows`: Theorem 1, or a
    consistency check that holds by construction). ``bound-trace``: runs and
    share of sampled literal steps where Theorem 1 fails, the largest excess,
    the team bound's median ratio to W. ``compare``: the team's exact W1 at
    step ``M`` (min, median, max) and the median coverage ``transport``: certified rows,
    the worst best-relative-error, the median solver seconds and the largest peak RSS.
    """
    by_id = {r["id"]: r for r in records}
    configs: dict[str, list[Task]] = {}
    for t in tasks:
        configs.setdefault(t.config, []).append(t)
    heads = _SUMMARY_HEADS[kind]
    lines = [f"# Sweep summary ({kind}, {len(tasks)} tasks)", "", heads, "|" + " --- |" * (heads.count("|") - 1)]
    for cfg, ts in configs.items():
        recs = [by_id[t.id] for t in ts if t.id in by_id]
        counts = {s: sum(r["status"] == s for r in recs) for s in ("done", "failed", "timeout")}
        pending = len(ts) - len(recs)
        rows = [r["row"] for r in recs if r["status"] == "done"]
        head = f"| {cfg} | {len(ts)} | {counts['done']} | {counts['failed']} | {counts['timeout']} | {pending} |"
        lines.append(head + (_summary_tail(kind, rows) if rows else " - |" * _TAIL_CELLS[kind]))
    return "\n".join(lines) + "\n"


def _transport_tail(rows) -> str:
    import statistics

    def worst(key, f):
        vals = [r[key] for r in rows if r.get(key) is not None]
        return f"{f(vals):.3g}" if vals else "-"

    return (f" {sum(r['certified_rows'] for r in rows)} / {sum(r['rows'] for r in rows)} | "
            f"{worst('best_rel_error', max)} | {worst('solver_seconds_median', statistics.median)} | "
            f"{worst('rss_peak_max_mb', max)} |")


def _trace_tail(rows) -> str:
    """The bound-trace cells of :func:`summary_markdown`, from :func:`otbench.bound.trace.sweep_statistics`."""
    import pandas as pd

    from .bound.trace import sweep_statistics

    if not rows:
        return " - | - | - | - |"
    s = sweep_statistics(pd.DataFrame(list(rows)).assign(status="done"))
    med = [f"{s[key]:.3g}" if key in s else "-" for key in ("team_assumption1_median", "team_empirical_median")]
    excess = f"{s['largest_excess']:.4g}" if s["largest_excess"] == s["largest_excess"] else "-"
    return f" {s['runs_failing']} of {s['runs']} | {s['literal_share']:.3f} | {excess} | {med[0]}, {med[1]} |"


# -- I/O: files and the cluster ------------------------------------------------

def _task_path(out: Path, tid: str) -> Path:
    return out / "tasks" / f"{tid}.json"


def read_records(out: str | os.PathLike, tasks: Sequence[Task]) -> list[dict]:
    """The records of ``tasks`` found in ``out/tasks`` (unreadable files count as pending)."""
    recs = []
    for t in tasks:
        p = _task_path(Path(out), t.id)
        try:
            recs.append(json.loads(p.read_text(encoding="utf-8")))
        except (OSError, ValueError):
            continue
    return recs


def _write_record(out: Path, rec: Mapping[str, Any]) -> None:
    from .io import write_atomic

    text = json.dumps(rec, indent=1, sort_keys=True)
    write_atomic(_task_path(out, rec["id"]), lambda p: p.write_text(text, encoding="utf-8"))


def _sweep_of(out: Path) -> tuple[SweepSpec, list[Task]]:
    path = Path(out) / "sweep.toml"
    if not path.is_file():
        raise InputError(
            f"{str(out)!r} holds no sweep (no sweep.toml); start one with `otbench sweep FILE.toml --out DIR`"
        )
    spec = load_sweep(path)
    return spec, expand(spec)


def sweep_status(out: str | os.PathLike) -> dict[str, int]:
    """Count the tasks of the sweep in ``out`` by status.

    Returns
    -------
    dict
        ``total``, ``done``, ``failed``, ``timeout`` and ``pending``.
    """
    _, tasks = _sweep_of(Path(out))
    counts = {"total": len(tasks), "done": 0, "failed": 0, "timeout": 0}
    for rec in read_records(out, tasks):
        if rec.get("status") in counts:
            counts[rec["status"]] += 1
    counts["pending"] = len(tasks) - counts["done"] - counts["failed"] - counts["timeout"]
    return counts


def summarize_sweep(out: str | os.PathLike) -> dict[str, Path]:
    """Gather the task files of ``out`` into ``results.parquet``/``results.csv`` and ``summary.md``.

    Returns
    -------
    dict
        ``name -> path`` of the files written.
    """
    from .io import write_atomic

    out = Path(out)
    spec, tasks = _sweep_of(out)
    records = read_records(out, tasks)
    table = records_frame(records)
    written = {"parquet": out / "results.parquet", "csv": out / "results.csv", "summary": out / "summary.md"}
    write_atomic(written["parquet"], lambda p: table.to_parquet(p, index=False))
    write_atomic(written["csv"], lambda p: table.to_csv(p, index=False))
    text = summary_markdown(spec.kind, tasks, records)
    write_atomic(written["summary"], lambda p: p.write_text(text, encoding="utf-8"))
    return written


def _prepare(path: Path, out: Path, spec: SweepSpec) -> list[Task]:
    """Copy the sweep into ``out`` (refusing a different one already there); its tasks."""
    from .io import write_atomic

    copy = out / "sweep.toml"
    if copy.is_file():
        try:
            old = load_sweep(copy).canonical()
        except (TypeError, ValueError):
            old = None
        if old != spec.canonical():
            raise InputError(f"{str(out)!r} already holds a different sweep ({copy}); use another --out")
    else:
        text = path.read_text(encoding="utf-8")
        write_atomic(copy, lambda p: p.write_text(text, encoding="utf-8"))
    (out / "tasks").mkdir(parents=True, exist_ok=True)
    return expand(spec)


def _check_run_options(workers, scheduler, task_timeout, max_tasks) -> tuple[int | None, float | None, int | None]:
    """``workers``, ``task_timeout`` and ``max_tasks`` checked (None where not given), before anything is read."""
    from ._checks import check_float, check_int

    if workers is not None:
        workers = check_int("--workers", workers, low=1)
        if scheduler is not None:
            raise InputError("--workers applies to the local cluster only, not with --scheduler")
    if task_timeout is not None:
        task_timeout = check_float("--task-timeout", task_timeout, low=0.0, low_open=True)
    if max_tasks is not None:
        max_tasks = check_int("--max-tasks", max_tasks, low=1)
    return workers, task_timeout, max_tasks


def _run_pending(path: Path, out: Path, spec: SweepSpec, task_timeout, retry: bool, log, cluster: dict) -> bool:
    """Copy the sweep into ``out``, run its unrecorded tasks (``retry``: failed, timed-out ones too); whether any."""
    tasks = _prepare(path, out, spec)
    timeout = task_timeout if task_timeout is not None else spec.task_timeout
    done = {r["id"]: r["status"] for r in read_records(out, tasks)}
    pending = [t for t in tasks if t.id not in done or (retry and done[t.id] in ("failed", "timeout"))]
    if not pending:
        log(f"all {len(tasks)} tasks already recorded in {out / 'tasks'}")
        return False
    log(f"{len(pending)} of {len(tasks)} tasks to run ({len(tasks) - len(pending)} already recorded)")
    _run_on_cluster(out, pending, len(tasks), timeout, log=log, **cluster)
    return True


def run_sweep(path: str | os.PathLike, out: str | os.PathLike, *, scheduler: str | None = None,
              workers: int | None = None, task_timeout: float | None = None, retry: bool = False,
              progress: bool | None = None, dashboard_address: str | None = ":8787", log: Callable[[str], None] = print,
              max_tasks: int | None = None, warn: Callable[[str], None] | None = None) -> dict[str, int]:
    """Run (or resume) the sweep in ``path``, writing one file per task into ``out/tasks``.

    Parameters
    ----------
    path : path
        The sweep TOML file.
    out : path
        Output folder; tasks whose file exists there are skipped. It is locked
        (``out/sweep.lock``, see :func:`otbench.outdir.sweep_lock`) while the sweep runs.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://HOST:PORT``); by default a
        ``LocalCluster`` with ``workers`` single-threaded worker processes.
    workers : int, optional
        Local workers (default: the number of cores). Not allowed with ``scheduler``.
    task_timeout : float, optional
        Seconds per task (default: the file's ``task_timeout``, else none).
    retry : bool
        Also redo tasks recorded ``failed`` or ``timeout``.
    progress : bool, optional
        Progress bar on stderr; by default only when stderr is a terminal.
    dashboard_address : str or None
        Dashboard of the local cluster (``None``: none, ``":0"``: any free port).
    log : callable
        Where the one-line messages go (dashboard link, counts).
    max_tasks : int, optional
        Task limit (default: the file's ``max_tasks``, else :data:`DEFAULT_MAX_TASKS`),
        checked before the grid is expanded or anything is written.
    warn : callable, optional
        Where the one line per timed-out task goes (default: stderr).

    Returns
    -------
    dict
        :func:`sweep_status` counts after the run.

    Raises
    ------
    ValueError
        On a bad option or file, a grid over the task limit, an output folder
        that cannot be written, or a folder in use by another sweep.
    """
    from .outdir import check_out_dir, sweep_lock

    out = Path(out)
    workers, task_timeout, max_tasks = _check_run_options(workers, scheduler, task_timeout, max_tasks)
    spec = load_sweep(path)
    check_task_limit(spec, max_tasks)
    check_out_dir(out)
    warn = warn or (lambda m: print(m, file=sys.stderr, flush=True))
    cluster = dict(progress=progress, scheduler=scheduler, workers=workers, dashboard_address=dashboard_address,
                   warn=warn)
    with sweep_lock(out, log=log):
        if not _run_pending(Path(path), out, spec, task_timeout, retry, log, cluster):
            return sweep_status(out)  # (nothing to run: counted while the folder is still locked)
    return sweep_status(out)


def _run_on_cluster(out, pending, total, timeout, progress, scheduler, workers, dashboard_address, log, warn):
    import logging
    from contextlib import ExitStack

    from dask.distributed import Client, LocalCluster

    with ExitStack() as stack:
        # Cancelling a running task makes Dask log a warning per task (workers and scheduler);
        # the sweep prints one line per timed-out task instead.
        stack.enter_context(_QuietLoggers(("distributed", "tornado", "asyncio"), logging.ERROR))
        if scheduler is None:
            cluster = stack.enter_context(LocalCluster(
                n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                dashboard_address=dashboard_address, silence_logs=logging.ERROR,
            ))
            client = stack.enter_context(Client(cluster))
        else:
            try:
                client = stack.enter_context(Client(scheduler, timeout=10))
            except (OSError, TimeoutError) as exc:
                raise InputError(f"could not connect to the scheduler {scheduler!r}: {exc}") from None
        try:
            import bokeh  # noqa: F401

            log(f"dashboard: {client.dashboard_link}")
        except ImportError:
            log(f"dashboard: {client.dashboard_link} (needs `pip install bokeh`)")
        _drive(client, out, pending, total, timeout, progress, warn)


def _progress_seconds() -> float:
    """:func:`otbench._checks.progress_seconds`, or its default where the variable is not a number >= 0 (a
    sweep already under way prints on rather than stop)."""
    from ._checks import PROGRESS_SECONDS, progress_seconds

    try:
        return progress_seconds()
    except ValueError:
        return PROGRESS_SECONDS


class _QuietLoggers:
    """Raise the level of some loggers for the duration of a ``with`` block."""

    def __init__(self, names, level):
        import logging

        self.loggers = [logging.getLogger(n) for n in names]
        self.level = level

    def __enter__(self):
        self.old = [lg.level for lg in self.loggers]
        for lg in self.loggers:
            lg.setLevel(self.level)
        return self

    def __exit__(self, *exc):
        for lg, old in zip(self.loggers, self.old):
            lg.setLevel(old)
        return False


def _drive(client, out: Path, pending: list[Task], total: int, timeout: float | None, progress: bool | None,
           warn: Callable[[str], None]) -> None:
    from dask.distributed import wait
    from tqdm.auto import tqdm

    # With a time limit, one task per worker thread so that a task starts when submitted (its clock starts
    # then); without one, two per thread so that no worker waits for the driver's round trip.
    slots = max(1, sum(client.nthreads().values())) * (1 if timeout is not None else 2)
    queue = iter(pending)
    inflight: dict = {}  # future -> (task, submitted at)
    disable = not sys.stderr.isatty() if progress is None else not progress
    lines = progress is None and disable  # off a terminal: a line every PROGRESS_SECONDS instead of a bar
    clock = {"t0": time.monotonic(), "last": time.monotonic(), "done": total - len(pending)}
    with tqdm(total=total, initial=total - len(pending), desc="tasks", unit="task", disable=disable,
              file=sys.stderr) as bar:

        def refill() -> None:
            while len(inflight) < slots:
                t = next(queue, None)
                if t is None:
                    return
                f = client.submit(run_task, t.payload(), key=f"otbench-{t.id}-{time.time_ns()}", pure=False)
                inflight[f] = (t, time.monotonic())

        def finish(f, rec) -> None:
            _write_record(out, rec)
            del inflight[f]
            bar.update()
            clock["done"] += 1
            now = time.monotonic()
            if lines and now - clock["last"] >= _progress_seconds():
                clock["last"] = now
                warn(f"otbench: {clock['done']} of {total} tasks recorded, {now - clock['t0']:.0f} s")

        refill()
        while inflight:
            now = time.monotonic()
            wait_for = 5.0
            if timeout is not None:
                wait_for = max(0.0, min(wait_for, min(s + timeout for _, s in inflight.values()) - now))
            try:
                wait(list(inflight), timeout=wait_for, return_when="FIRST_COMPLETED")
            except TimeoutError:
                pass
            now = time.monotonic()
            for f, (t, start) in list(inflight.items()):
                if f.status == "finished":
                    finish(f, f.result())
                elif f.status in ("error", "cancelled", "lost"):
                    try:
                        exc = f.exception()
                        err = f"{type(exc).__name__}: {exc}"
                    except Exception as e2:  # cancelled futures raise on .exception()
                        err = f"{type(e2).__name__}: {e2}"
                    finish(f, _record(t.payload(), "failed", None, err, now - start))
                elif timeout is not None and now - start >= timeout:
                    f.cancel()
                    finish(f, _record(t.payload(), "timeout", None, f"no result within {timeout:g} s", now - start))
                    warn(f"otbench: task {t.index} ({t.id}, {t.config}) timed out after {timeout:g} s")
            refill()
