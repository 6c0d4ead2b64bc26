"""Solver timing reports on disk: the tables of :mod:`otbench.bench`, a markdown report and log-log plots.

Layout of a report folder for one bench (``otbench bench steplp --out DIR``)::

    DIR/steplp.parquet, DIR/steplp.csv     the tidy table (one row per solver x size x instance x repeat)
    DIR/steplp_summary.csv                 median, quartiles, min, max and statuses per solver x size x instance
    DIR/steplp_time.png, ...               log-log plots of time against size
    DIR/report.md                          date, machine, command, summary tables, slopes, plots, findings
    DIR/notes.md                           (optional, written by hand) pasted into report.md as it is

``otbench bench all --out DIR`` writes one such folder per bench
(``DIR/steplp/``, ``DIR/explore/``) and ``DIR/report.md``
with both sections (and ``DIR/notes.md`` if present). While a bench runs,
the rows so far are kept in ``DIR/<bench>.partial.parquet`` (and ``.csv``),
rewritten after every cell and removed when the bench finishes; an interrupted
run leaves them behind.

The markdown is :mod:`otbench.bench.markdown`'s, the tables on disk
:mod:`otbench.bench.tables`'.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .benches import BENCHES
from .run import run_bench
from .markdown import agent_steps, report_markdown
from .tables import load_tables, summary_table, write_table

__all__ = ["write_report", "run_and_write", "run_all"]


def _write_figures(table, out: Path) -> dict[str, Path]:
    from ..plotting import plot_bench_panels, plot_bench_times, save_figure

    bench = str(table["bench"].iloc[0])
    written = {}
    if bench == "steplp":
        fig = plot_bench_times(table, xlabel="N (sample points)", ylabel="seconds per solve (median, range shaded)",
                               title="Per-step LP (eq. 7): time against N, all instances")
        save_figure(fig, out / "steplp_time.png")
        written["steplp_time"] = out / "steplp_time.png"
        fig = plot_bench_panels(table, facet="instance", xlabel="N", ylabel="seconds per solve",
                                title="Per-step LP by instance kind")
        save_figure(fig, out / "steplp_time_by_instance.png")
        written["steplp_time_by_instance"] = out / "steplp_time_by_instance.png"
    else:
        steps = agent_steps(table)
        size_of = table.groupby("instance")["size"].first().to_dict()
        bound = {int(size_of[i]): float(table["time_limit"].max()) / n for i, n in steps.items() if n}
        fig = plot_bench_times(table, y="seconds_per_agent_step", xlabel="N (sample points)",
                               ylabel="seconds per agent-step (median, range)", timeout_y=bound,
                               title="Whole explorations: wall time per agent-step against N")
        save_figure(fig, out / "explore_time.png")
        written["explore_time"] = out / "explore_time.png"
    return written


def _read_notes(folder: Path) -> str | None:
    p = folder / "notes.md"
    return p.read_text(encoding="utf-8") if p.is_file() else None


def write_report(out_dir: str | os.PathLike, tables: Mapping[str, Any] | None = None, *,
                 figures: bool = True) -> dict[str, Path]:
    """Write the figures, summaries and ``report.md`` of the tables in ``out_dir``.

    With ``tables`` omitted they are read from ``out_dir`` (see :func:`load_tables`).
    A folder with one bench's table gets that bench's report; a folder whose
    benches sit in sub-folders (``otbench bench all``) gets each sub-report
    rebuilt and a combined ``report.md``. ``notes.md`` beside a report is
    included in it. ``figures=False`` rewrites the markdown only (the plots and
    summary CSVs are left as they are).

    Returns
    -------
    dict of str to Path
        What was written.
    """
    from ..io import write_atomic

    out = Path(out_dir)
    if tables is None:
        tables = load_tables(out)
    written: dict[str, Path] = {}
    nested = {b: (out / b).is_dir() and any((out / b / f"{b}.{e}").is_file() for e in ("parquet", "csv"))
              for b in tables}
    for b, t in tables.items():
        folder = out / b if nested[b] else out
        if figures:
            written.update(_write_figures(t, folder))
            summ = summary_table(t, by=("solver", "size", "instance"),
                                 y="seconds_per_agent_step" if b == "explore" else "seconds")
            write_atomic(folder / f"{b}_summary.csv", lambda p, s=summ: s.to_csv(p, index=False))
            written[f"{b}_summary"] = folder / f"{b}_summary.csv"
        if nested[b]:
            text = report_markdown({b: t}, notes=_read_notes(folder), title=f"Solver timing report: {b}")
            write_atomic(folder / "report.md", lambda p, s=text: p.write_text(s, encoding="utf-8"))
            written[f"{b}_report"] = folder / "report.md"
    if all(nested.values()) or len(set(nested.values())) > 1:
        prefixes = {b: f"{b}/" if nested[b] else "" for b in tables}
    else:
        prefixes = {b: "" for b in tables}
    text = report_markdown(tables, figure_prefixes=prefixes, notes=_read_notes(out))
    write_atomic(out / "report.md", lambda p: p.write_text(text, encoding="utf-8"))
    written["report"] = out / "report.md"
    return written


def run_and_write(bench: str, out_dir: str | os.PathLike, *, report: bool = True,
                  **options: Any) -> tuple[Any, dict[str, Path]]:
    """Run one bench (:func:`otbench.bench.run_bench`) and write its table (and report) in ``out_dir``.

    ``report=False`` writes the table only. While it runs, the rows so far are kept in ``<bench>.partial.parquet`` /
    ``.csv`` (rewritten after every cell, also when interrupted), removed at
    the end.

    Returns
    -------
    (DataFrame, dict of str to Path)
        The table and what was written.
    """
    out = Path(out_dir)
    partial = f"{bench}.partial"

    def checkpoint(frame) -> None:
        if len(frame):
            write_table(frame, out, partial)

    table = run_bench(bench, checkpoint=checkpoint, **options)
    written = write_table(table, out, bench)
    for ext in ("parquet", "csv"):
        (out / f"{partial}.{ext}").unlink(missing_ok=True)
    if report:
        written.update(write_report(out, {bench: table}))
    return table, written


def run_all(out_dir: str | os.PathLike, *, benches: Sequence[str] = BENCHES, options: Mapping[str, Mapping] | None = None,
            **common: Any) -> tuple[dict[str, Any], dict[str, Path]]:
    """Run several benches into ``out_dir/<bench>/`` and write the combined ``out_dir/report.md``.

    Parameters
    ----------
    out_dir : path
    benches : sequence of str
        Which benches, in order.
    options : mapping, optional
        Per-bench options, e.g. ``{"steplp": {"solvers": ["greedy", "highs"]}}``.
    **common
        Options for every bench (``quick``, ``repeats``, ``time_limit``, ``progress``, ``command`` ...).

    Returns
    -------
    (dict of str to DataFrame, dict of str to Path)
    """
    out = Path(out_dir)
    options = options or {}
    tables, written = {}, {}
    for b in benches:
        t, w = run_and_write(b, out / b, **{**common, **options.get(b, {})})
        tables[b] = t
        written.update({f"{b}_{k}" if not k.startswith(b) else k: v for k, v in w.items()})
    written.update(write_report(out, tables, figures=False))  # (each bench drew its own just now)
    return tables, written
