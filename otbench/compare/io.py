"""The files of a comparison (parquet tables, the summary, the figure, the report), as writers for
:func:`otbench.outdir.write_run`; and :func:`rewrite_report`, which re-renders the derived files of a saved
comparison from its tables."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

from ..errors import InputError

__all__ = ["comparison_writers", "derived_writers", "rewrite_report", "part_writers", "read_part", "runs_provenance"]


def derived_writers(curves, runs, settings, scenario: dict, seeds, command: str) -> dict[str, Callable[[Path], None]]:
    """The files computed from the tables: ``summary.csv``, ``paired.csv``, ``w_bands.csv``, the figure, the report."""
    from .plots import save_w_curves
    from .report import band, paired_table, report_markdown, summary_table

    summary = summary_table(runs)
    paired = paired_table(runs) if "paper" in set(runs["strategy"]) else None
    bands = band(curves, "w")
    text = report_markdown(summary, settings, scenario, seeds, command, paired, bands, code=runs_provenance(runs))
    out = {
        "summary.csv": lambda p: summary.to_csv(p, index=False),
        "w_bands.csv": lambda p: bands.to_csv(p, index=False),
        "w_curves.png": lambda p: save_w_curves(bands, p),
        "report.md": lambda p: p.write_text(text, encoding="utf-8"),
    }
    if paired is not None:
        out["paired.csv"] = lambda p: paired.to_csv(p, index=False)
    return out


def comparison_writers(result, seeds, command: str) -> dict[str, Callable[[Path], None]]:
    """File name -> writer for every file ``otbench compare`` leaves in its folder: a part's tables and
    ``compare.json`` (:func:`part_writers`) and the files derived from them."""
    return {**part_writers(result, seeds, command),
            **derived_writers(result.curves, result.runs, result.settings, result.scenario, seeds, command)}


def runs_provenance(runs) -> dict[str, str]:
    """``git_commit``, ``git_dirty`` and ``git_source`` of a comparison's runs: the value all runs share,
    ``"mixed"`` where resumed parts were computed from different code (``runs.parquet`` has each run's), and
    ``"unknown"`` for runs saved before they were recorded."""
    out = {}
    for key in ("git_commit", "git_dirty", "git_source"):
        values = set(runs[key].fillna("unknown").astype(str).replace("", "unknown")) if key in runs else {"unknown"}
        out[key] = values.pop() if len(values) == 1 else "mixed"
    return out


def _meta(result, seeds, command: str) -> dict:
    return {"command": command, "settings": asdict(result.settings), "scenario": result.scenario, "seeds": list(seeds),
            "strategies": list(dict.fromkeys(result.runs["strategy"])), **runs_provenance(result.runs)}


def part_writers(result, seeds, command: str) -> dict[str, Callable[[Path], None]]:
    """The tables and ``compare.json`` of one part of a resumable comparison (``otbench compare --resume``)."""
    meta = _meta(result, seeds, command)
    return {
        "curves.parquet": lambda p: result.curves.to_parquet(p, index=False),
        "runs.parquet": lambda p: result.runs.to_parquet(p, index=False),
        "trajectories.parquet": lambda p: result.trajectories.to_parquet(p, index=False),
        "compare.json": lambda p: p.write_text(json.dumps(meta, indent=2, default=str), encoding="utf-8"),
    }


def read_part(folder, settings, scenario: dict, strategies, seeds):
    """The :class:`~otbench.compare.runner.Comparison` saved by :func:`part_writers` in ``folder``, or ``None``
    when there is none; ``ValueError`` naming the folder when it was made with other settings, scenario,
    strategies or seeds."""
    import pandas as pd

    from .runner import Comparison

    folder = Path(folder)
    if not (folder / "compare.json").is_file() or not (folder / "runs.parquet").is_file():
        return None
    meta = json.loads((folder / "compare.json").read_text(encoding="utf-8"))
    from .runner import CompareSettings

    try:  # (settings added since the part was written take their defaults)
        meta["settings"] = asdict(CompareSettings(**meta.get("settings", {})))
    except (TypeError, ValueError):
        pass
    want = {"settings": asdict(settings), "scenario": json.loads(json.dumps(scenario, default=str)),
            "strategies": list(strategies), "seeds": list(seeds)}
    for key, value in want.items():
        if meta.get(key) != value:
            raise InputError(f"--resume: {folder} holds a comparison with other {key} ({meta.get(key)!r}, "
                             f"this command: {value!r}); use another --out")
    return Comparison(pd.read_parquet(folder / "curves.parquet"), pd.read_parquet(folder / "runs.parquet"),
                      pd.read_parquet(folder / "trajectories.parquet"), settings, scenario)


def rewrite_report(folder) -> list[str]:
    """Re-render the derived files of a saved comparison from its ``curves.parquet``, ``runs.parquet`` and
    ``compare.json`` (the tables are not touched); return the names written."""
    import pandas as pd

    from ..io import write_atomic
    from .runner import CompareSettings

    folder = Path(folder)
    meta = json.loads((folder / "compare.json").read_text(encoding="utf-8"))
    curves, runs = pd.read_parquet(folder / "curves.parquet"), pd.read_parquet(folder / "runs.parquet")
    writers = derived_writers(curves, runs, CompareSettings(**meta["settings"]), meta["scenario"], meta["seeds"],
                              meta["command"])
    for name, write in writers.items():
        write_atomic(folder / name, write)
    return sorted(writers)
