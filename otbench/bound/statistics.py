"""Theorem 1 over a ``bound-trace`` sweep (many draws of the map): the sweep's results table in figures."""

from __future__ import annotations

import math
from typing import Any

from .team import TEAM_READINGS

__all__ = ["sweep_statistics"]


def _share(num: float, den: float) -> float:
    return float(num) / float(den) if den else math.nan


def sweep_statistics(runs) -> dict[str, Any]:
    """Theorem 1 over a ``bound-trace`` sweep: its results table (``otbench sweep summarize``) in figures.

    Parameters
    ----------
    runs : pandas.DataFrame
        ``results.parquet`` of a bound-trace sweep (one row per task).

    Returns
    -------
    dict
        ``runs`` (done), ``failed``; ``runs_failing`` (some agent's literal W above its W_UB, certified)
        and ``agents_failing`` (how many runs had 1, 2, ... failing agents); ``literal_rows`` /
        ``literal_violations`` / ``literal_share`` over every traced row (each series' added last rows
        included, so the end of a run weighs more), and where the rows hold them the systematic sample
        on the grid alone (``grid_rows``, ``grid_violations``, ``grid_share``, and the per-run share's
        ``grid_share_median``/``_min``/``_max``); ``largest_excess`` (W - W_UB); per team reading that
        was traced, ``team_<reading>_median`` (the median over runs of each run's median bound / W),
        ``_min``/``_max`` of those medians, ``_largest`` (any row) and ``_violations`` (a consistency
        check: the team bound is a feasible plan's cost).
    """
    d = runs[runs["status"] == "done"]
    out: dict[str, Any] = {"runs": int(len(d)), "failed": int((runs["status"] != "done").sum()),
                           "runs_failing": int((d["literal_violations"] > 0).sum()),
                           "agents_failing": {int(k): int(v) for k, v in
                                              d["literal_agents_failing"].value_counts().sort_index().items()},
                           "literal_rows": int(d["literal_steps"].sum()),
                           "literal_violations": int(d["literal_violations"].sum())}
    out["literal_share"] = _share(out["literal_violations"], out["literal_rows"])
    if "literal_grid_steps" in d:
        per_run = d["literal_grid_violations"] / d["literal_grid_steps"]
        out.update({"grid_rows": int(d["literal_grid_steps"].sum()),
                    "grid_violations": int(d["literal_grid_violations"].sum()),
                    "grid_share_median": float(per_run.median()), "grid_share_min": float(per_run.min()),
                    "grid_share_max": float(per_run.max())})
        out["grid_share"] = _share(out["grid_violations"], out["grid_rows"])
    out["largest_excess"] = float(d["literal_max_excess"].max())
    for reading in TEAM_READINGS:
        med = d[f"team_{reading}_ratio_median"].dropna()
        if len(med):
            out.update({f"team_{reading}_median": float(med.median()), f"team_{reading}_min": float(med.min()),
                        f"team_{reading}_max": float(med.max()),
                        f"team_{reading}_largest": float(d[f"team_{reading}_ratio_max"].max()),
                        f"team_{reading}_violations": int(d[f"team_{reading}_violations"].dropna().sum())})
    return out
