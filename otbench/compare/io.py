"""The files of a comparison (parquet tables, the summary, the figure, the report), as writers for
:func:`otbench.outdir.write_run`."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

__all__ = ["comparison_writers"]


def comparison_writers(result, seeds, command: str) -> dict[str, Callable[[Path], None]]:
    """File name -> writer for every file ``otbench compare`` leaves in its folder."""
    from .plots import save_w_curves
    from .report import band, report_markdown, summary_table

    summary = summary_table(result.runs)
    bands = band(result.curves, "w")
    text = report_markdown(summary, result.settings, result.scenario, seeds, command)
    meta = {"command": command, "settings": asdict(result.settings), "scenario": result.scenario, "seeds": list(seeds)}
    return {
        "curves.parquet": lambda p: result.curves.to_parquet(p, index=False),
        "runs.parquet": lambda p: result.runs.to_parquet(p, index=False),
        "trajectories.parquet": lambda p: result.trajectories.to_parquet(p, index=False),
        "summary.csv": lambda p: summary.to_csv(p, index=False),
        "w_bands.csv": lambda p: bands.to_csv(p, index=False),
        "w_curves.png": lambda p: save_w_curves(bands, p),
        "report.md": lambda p: p.write_text(text, encoding="utf-8"),
        "compare.json": lambda p: p.write_text(json.dumps(meta, indent=2, default=str), encoding="utf-8"),
    }
