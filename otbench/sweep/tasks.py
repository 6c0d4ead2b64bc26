"""Running one sweep task: its scenario, its kind's runner (:data:`otbench.sweep.kinds.KINDS`) and its record."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from typing import Any

from ..errors import InputError
from .kinds import KINDS
from .spec import _READING_KEYS, _SCENARIO_KEYS

__all__ = ["run_task"]


def _scenario(base: Mapping[str, Any], params: Mapping[str, Any]):
    from ..scenario import Scenario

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
    from .._checks import check_run_size

    params = task["params"]
    sc = _scenario(task["base"], params)
    check_run_size(sc.M, sc.N, sc.n_agents)
    return KINDS[task["kind"]].run(sc, params, task["index"])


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
    from ..provenance import provenance

    return {
        "id": task["id"], "index": task["index"], "kind": task["kind"], "params": task["params"],
        "config": task["config"], "status": status, "row": row, "error": error, "seconds": float(seconds),
        **provenance().as_dict(),  # of the process that ran the task (or, for a failure it saw, the coordinator)
    }
