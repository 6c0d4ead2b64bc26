"""The record store of a sweep folder: every finished task's record in one parquet file, ``out/records.parquet``,
the sweep's copy in ``out/sweep.toml``, and the counts by status.

One row per recorded task: ``id``, ``index``, ``kind``, ``config``, ``status``, ``error``, ``seconds``, the
provenance fields, and the task's ``params`` and ``row`` as JSON text (their keys differ between task kinds,
and a row holds lists: JSON keeps each record exactly as :func:`otbench.sweep.run_task` returned it, NaN and
infinities included). The driver adds records as they arrive (:class:`RecordStore`) and rewrites the file
atomically at most every :data:`FLUSH_SECONDS` and when the sweep ends or is interrupted, so a sweep killed
outright loses at most the last seconds of finished tasks, which a re-run then runs again.

Folders written with one JSON file per task (``out/tasks/<id>.json``) are still read; :func:`pack_task_files`
moves such files into the parquet store.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from ..errors import InputError
from .spec import SweepSpec, Task, expand, load_sweep

__all__ = ["RECORDS_FILE", "FLUSH_SECONDS", "RecordStore", "read_records", "sweep_status", "pack_task_files"]

#: The store's file name inside a sweep folder.
RECORDS_FILE = "records.parquet"
#: Longest wait, in seconds, between a finished task and its record reaching the file.
FLUSH_SECONDS = 1.0

_PLAIN = ("id", "index", "kind", "config", "status", "error", "seconds", "git_commit", "git_dirty", "git_source")
_JSON = ("params", "row")


def _legacy_records(out: Path) -> dict[str, dict]:
    """The records of ``out/tasks/*.json`` (one file per task; unreadable files count as pending)."""
    recs = {}
    folder = out / "tasks"
    if folder.is_dir():
        for p in sorted(folder.glob("*.json")):
            try:
                rec = json.loads(p.read_text(encoding="utf-8"))
            except (OSError, ValueError):
                continue
            if isinstance(rec, dict) and rec.get("id") == p.stem:
                recs[rec["id"]] = rec
    return recs


def _parquet_records(out: Path) -> dict[str, dict]:
    import pandas as pd

    path = out / RECORDS_FILE
    if not path.is_file():
        return {}
    table = pd.read_parquet(path)
    recs = {}
    for row in table.to_dict("records"):
        rec = {k: (None if k in ("error", "git_commit", "git_dirty", "git_source") and pd.isna(v) else v)
               for k, v in row.items() if k not in _JSON}
        rec["index"], rec["seconds"] = int(rec["index"]), float(rec["seconds"])
        for k in _JSON:
            rec[k] = json.loads(row[k]) if isinstance(row.get(k), str) else None
        recs[rec["id"]] = rec
    return recs


def _stored(out: Path) -> dict[str, dict]:
    """Every record in ``out``: the parquet store's, and those of task files it does not hold."""
    recs = _legacy_records(out)
    recs.update(_parquet_records(out))
    return recs


def read_records(out: str | os.PathLike, tasks: Sequence[Task]) -> list[dict]:
    """The records of ``tasks`` found in ``out`` (in the order of ``tasks``; tasks without one are left out)."""
    recs = _stored(Path(out))
    return [recs[t.id] for t in tasks if t.id in recs]


def _frame(records: Iterable[Mapping[str, Any]]):
    import pandas as pd

    rows = []
    for rec in sorted(records, key=lambda r: r["index"]):
        d = {k: rec.get(k) for k in _PLAIN}
        d.update({k: None if rec.get(k) is None else json.dumps(rec[k], sort_keys=True) for k in _JSON})
        rows.append(d)
    table = pd.DataFrame(rows, columns=[*_PLAIN, *_JSON])
    return table.astype({"index": "int64", "seconds": "float64"})


def _write(out: Path, records: Iterable[Mapping[str, Any]]) -> None:
    from ..io import write_atomic

    table = _frame(records)
    write_atomic(out / RECORDS_FILE, lambda p: table.to_parquet(p, index=False))


class RecordStore:
    """The records of one sweep folder while a sweep runs: :meth:`add` each finished task, :meth:`flush` at the end.

    Parameters
    ----------
    out : path
        The sweep folder; the records already there (parquet store and task files) are loaded.
    flush_seconds : float
        Write the file when this long has passed since the last write (:data:`FLUSH_SECONDS`).
    """

    def __init__(self, out: str | os.PathLike, flush_seconds: float = FLUSH_SECONDS) -> None:
        self.out = Path(out)
        self.records = _stored(self.out)
        self.flush_seconds = float(flush_seconds)
        self._dirty = False
        self._last = time.monotonic()

    def add(self, rec: Mapping[str, Any]) -> None:
        """Record one finished task (replacing an earlier record of it), written within ``flush_seconds``."""
        self.records[rec["id"]] = dict(rec)
        self._dirty = True
        if time.monotonic() - self._last >= self.flush_seconds:
            self.flush()

    def flush(self) -> None:
        """Write every record to ``out/records.parquet`` now (atomically), if any arrived since the last write."""
        if self._dirty:
            _write(self.out, self.records.values())
            self._dirty = False
        self._last = time.monotonic()


def pack_task_files(out: str | os.PathLike) -> int:
    """Move the one-file-per-task records of ``out/tasks/`` into ``out/records.parquet``.

    The parquet store's own records win over a task file of the same task; the task files and the emptied
    ``tasks/`` folder are removed once the parquet file is written.

    Returns
    -------
    int
        How many task files were moved.
    """
    out = Path(out)
    _sweep_of(out)  # (a sweep folder, or a clear error)
    legacy = _legacy_records(out)
    if not legacy:
        return 0
    _write(out, {**legacy, **_parquet_records(out)}.values())
    for tid in legacy:
        (out / "tasks" / f"{tid}.json").unlink()
    try:
        (out / "tasks").rmdir()
    except OSError:
        pass  # (other files there: left alone)
    return len(legacy)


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
    return expand(spec)
