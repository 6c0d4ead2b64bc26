"""The record store of a sweep folder: one JSON file per task in ``out/tasks``, the sweep's copy in
``out/sweep.toml``, and the counts by status."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..errors import InputError
from .spec import SweepSpec, Task, expand, load_sweep

__all__ = ["read_records", "sweep_status"]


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
    from ..io import write_atomic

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


def _prepare(path: Path, out: Path, spec: SweepSpec) -> list[Task]:
    """Copy the sweep into ``out`` (refusing a different one already there); its tasks."""
    from ..io import write_atomic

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
