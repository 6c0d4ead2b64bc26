"""Sweep files: parsing and validation (:func:`parse_sweep`, :func:`load_sweep`) and the tasks of a grid
(:func:`iter_tasks`, :func:`expand`, :func:`task_id`)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import InputError, InputTypeError
from .kinds import ONLY as _ONLY
from .kinds import TASK_KINDS

__all__ = ["GRID_KEYS", "TIMING_FIELDS", "DEFAULT_MAX_TASKS", "SweepSpec", "Task", "parse_sweep", "load_sweep",
           "expand", "iter_tasks", "task_id", "check_task_limit"]

#: Largest sweep run without ``--max-tasks`` (or ``max_tasks`` in the file): a grid over it is
#: refused before anything is expanded or written. Each task leaves a record of about 1 KB.
DEFAULT_MAX_TASKS = 100_000

_INT_KEYS = ("seed", "N", "M", "h", "max_candidates", "n_agents", "every", "size", "repeats")
_FLOAT_KEYS = ("r0", "delta", "u_max", "dt", "r_comm", "rtol", "team_rtol", "radius", "eps", "time_limit")
_STR_KEYS = ("neighbours", "motion", "comm", "bound", "solver", "definition", "strategy", "family",
             "series", "cost")
_BOOL_KEYS = ("finished_agents_communicate",)
_POINTS_KEYS = ("starts",)

#: Every key a grid may hold.
GRID_KEYS = _INT_KEYS + _FLOAT_KEYS + _STR_KEYS + _BOOL_KEYS + _POINTS_KEYS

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
        if key == "cost":
            _check_cost(name, v)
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
    from ..bound.trace import SERIES

    names = [x.strip() for x in value.split(",")]
    if not names or any(x not in SERIES for x in names) or len(set(names)) < len(names):
        raise InputError(f"{name} must be distinct comma-separated names among {', '.join(SERIES)}, got {value!r}")


def _check_cost(name: str, value: str) -> None:
    from ..transport.problem import COSTS

    if value not in COSTS:
        raise InputError(f"{name} must be one of {', '.join(COSTS)}, got {value!r}")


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
    from ..scenario import Scenario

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
    from ..io import read_toml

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
