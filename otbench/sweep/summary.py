"""Summaries of a sweep: the results table (:func:`records_frame`), the Markdown summary by configuration
(:func:`summary_markdown`, each kind's cells from :data:`otbench.sweep.kinds.KINDS`) and the files of
``otbench sweep summarize`` (:func:`summarize_sweep`)."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .kinds import KINDS
from .spec import Task, _canonical
from .store import _sweep_of, read_records

__all__ = ["records_frame", "summary_markdown", "summarize_sweep"]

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
    heads = KINDS[kind].head
    lines = [f"# Sweep summary ({kind}, {len(tasks)} tasks)", "", heads, "|" + " --- |" * (heads.count("|") - 1)]
    for cfg, ts in configs.items():
        recs = [by_id[t.id] for t in ts if t.id in by_id]
        counts = {s: sum(r["status"] == s for r in recs) for s in ("done", "failed", "timeout")}
        pending = len(ts) - len(recs)
        rows = [r["row"] for r in recs if r["status"] == "done"]
        head = f"| {cfg} | {len(ts)} | {counts['done']} | {counts['failed']} | {counts['timeout']} | {pending} |"
        lines.append(head + (KINDS[kind].tail(rows) if rows else " - |" * KINDS[kind].tail_cells))
    return "\n".join(lines) + "\n"


def summarize_sweep(out: str | os.PathLike) -> dict[str, Path]:
    """Gather the records of ``out`` into ``results.parquet``/``results.csv`` (one flat row per task) and ``summary.md``.

    Returns
    -------
    dict
        ``name -> path`` of the files written.
    """
    from ..io import write_atomic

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
