"""The sweep's task kinds, as a registry: each kind's grid keys, its runner (one task's row) and its summary.

:data:`KINDS` maps a kind's name to its :class:`TaskKind`; :data:`TASK_KINDS` is their names, in order.
A new kind is one :class:`TaskKind` added to :data:`KINDS`: :func:`otbench.sweep.parse_sweep` takes its keys,
:func:`otbench.sweep.run_task` calls its runner and :func:`otbench.sweep.summary_markdown` its summary.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["TaskKind", "KINDS", "TASK_KINDS", "EXPLORE_COLUMNS", "COMPARE_COLUMNS", "TRANSPORT_ROW_COLUMNS",
           "ONLY"]


@dataclass(frozen=True)
class TaskKind:
    """One kind of sweep task.

    Attributes
    ----------
    name : str
        What ``task = ...`` names in a sweep file.
    keys : tuple of str
        The grid keys that apply to this kind only (or to it and some other kinds), besides the scenario's.
    run : callable
        ``run(scenario, params, index) -> dict``: one task's row.
    columns : tuple of str or None
        The row's columns (None: as the runner returns them).
    head : str
        The header of the summary table (Markdown).
    tail : callable
        ``tail(rows) -> str``: the summary cells after ``pending`` for a configuration's finished rows.
    tail_cells : int
        How many cells :attr:`tail` writes (a configuration with no finished task gets as many ``-``).
    """

    name: str
    keys: tuple[str, ...]
    run: Callable[[Any, Mapping[str, Any], int], dict]
    columns: tuple[str, ...] | None
    head: str
    tail: Callable[[Sequence[Mapping[str, Any]]], str]
    tail_cells: int


#: Columns of an ``explore`` task's row.
EXPLORE_COLUMNS = (
    "T", "steps_per_agent", "first_contact_t", "final_w_ub_mean", "wall_seconds", "M", "n_agents", "run_status",
)


def _explore_row(sc, params: Mapping[str, Any], index: int) -> dict:
    """An ``explore`` task's row: one run of the engine."""
    from ..engine import explore

    r = explore(sc, solver=params.get("solver", "greedy"))
    w = r.final_w_ub()
    return {
        "T": r.T, "steps_per_agent": [int(s) for s in r.steps_per_agent], "first_contact_t": r.first_contact_t,
        "final_w_ub_mean": float(sum(w) / len(w)), "wall_seconds": float(r.timings["wall_seconds"]),
        "M": sc.M, "n_agents": sc.n_agents, "run_status": r.status,
    }


def _explore_tail(rows: Sequence[Mapping[str, Any]]) -> str:
    import statistics

    Ts = [r["T"] for r in rows]
    share = sum(r["T"] < 1.5 * r["M"] / r["n_agents"] for r in rows) / len(rows)
    return f" {min(Ts)} | {statistics.median(Ts):g} | {max(Ts)} | {share:.2f} |"


def _bound_row(sc, params: Mapping[str, Any], index: int) -> dict:
    """A ``validate-bound`` task's row: W beside W_UB along one run (:func:`otbench.bound.validate.bound_row`)."""
    from ..bound.observer import BoundObserver
    from ..bound.validate import bound_row
    from ..engine import explore
    from ..scenario import draw_samples

    definition = params.get("definition", "share")
    samples = draw_samples(sc)
    obs = BoundObserver.for_scenario(sc, samples, definition=definition, every=params.get("every", 1),
                                     solver=params.get("solver", "exact"))
    result = explore(sc, samples, observers=[obs])
    row = bound_row(index, "sweep", definition, sc, result, obs.frame())
    return {k: (v.item() if hasattr(v, "item") else v) for k, v in row.items()}


def _bound_tail(rows: Sequence[Mapping[str, Any]]) -> str:
    from ..bound.validate import what_a_zero_shows

    gaps = [r["max_w_minus_ub"] for r in rows if r["max_w_minus_ub"] == r["max_w_minus_ub"]]
    meaning = what_a_zero_shows(rows[0]["definition"], [r["n_agents"] for r in rows])
    return (f" {sum(r['steps_checked'] for r in rows)} | {sum(r['violations'] for r in rows)} | "
            f"{sum(r['violations'] > 0 for r in rows)} | {max(gaps) if gaps else float('nan'):.3g} | {meaning} |")


def _bound_trace_row(sc, params: Mapping[str, Any], index: int) -> dict:
    """A ``bound-trace`` task's row: the literal reading's failures and the team bound's tightness."""
    from ..bound.trace import bound_trace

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


def _trace_tail(rows) -> str:
    """The bound-trace cells of :func:`summary_markdown`, from :func:`otbench.bound.statistics.sweep_statistics`."""
    import pandas as pd

    from ..bound.statistics import sweep_statistics

    if not rows:
        return " - | - | - | - |"
    s = sweep_statistics(pd.DataFrame(list(rows)).assign(status="done"))
    med = [f"{s[key]:.3g}" if key in s else "-" for key in ("team_assumption1_median", "team_empirical_median")]
    excess = f"{s['largest_excess']:.4g}" if s["largest_excess"] == s["largest_excess"] else "-"
    return f" {s['runs_failing']} of {s['runs']} | {s['literal_share']:.3f} | {excess} | {med[0]}, {med[1]} |"


#: Columns of a ``compare`` task's row (besides ``w_curve``, the team's exact W1 on the grid, as a list).
COMPARE_COLUMNS = ("T", "w", "w2", "ergodic", "coverage", "time_to_eps", "path_length", "contacts", "wall_seconds",
                   "M", "n_agents", "run_status")


def _compare_row(sc, params: Mapping[str, Any], index: int) -> dict:
    """One strategy on one map, measured as ``otbench compare`` does (the grid: every ``every``-th step, default 25)."""
    from ..compare.metrics import run_metrics, step_grid
    from ..engine import explore

    r = explore(sc, strategy=params.get("strategy", "paper"))
    grid = step_grid(sc.M, params.get("every", 25))
    rm = run_metrics(r, grid, radius=float(params.get("radius", 50.0)), eps=float(params.get("eps", 100.0)))
    return {"T": r.T, "w": float(rm.w[-1]), "w2": float(rm.w2), "ergodic": float(rm.ergodic[-1]),
            "coverage": float(rm.coverage[-1]), "time_to_eps": None if math.isnan(rm.time_to_eps) else rm.time_to_eps,
            "path_length": float(rm.path_length.sum()), "contacts": rm.contacts,
            "wall_seconds": float(r.timings["wall_seconds"]), "M": sc.M, "n_agents": sc.n_agents,
            "run_status": r.status, "w_curve": [float(v) for v in rm.w]}


def _compare_tail(rows: Sequence[Mapping[str, Any]]) -> str:
    import statistics

    ws = [r["w"] for r in rows]
    return (f" {min(ws):.4g} | {statistics.median(ws):.4g} | {max(ws):.4g} | "
            f"{statistics.median(r['coverage'] for r in rows):.3f} |")


#: Columns of a ``transport`` task's row.
TRANSPORT_ROW_COLUMNS = ("family", "cost", "solver", "n", "m", "instances", "rows", "statuses", "certified_rows",
                         "w_star", "best_rel_error", "solver_seconds_median", "rss_peak_max_mb", "message")


def _transport_row(sc, params: Mapping[str, Any], index: int) -> dict:
    """One ``otbench bench transport`` cell (family x cost x size x solver x seed), summarised in one row."""
    import statistics

    from ..bench.transport.bench import bench_transport

    family, solver = params.get("family", "uniform"), params.get("solver", "emd-shortlist")
    cost = params.get("cost", "euclidean")
    group = "inloop" if family.startswith("inloop-") else family
    limit = float(params.get("time_limit", 600.0))
    df = bench_transport([family], sizes={group: (int(params.get("size", 1000)),)}, solvers=[solver],
                         repeats=int(params.get("repeats", 1)), time_limit=limit, cell_budget=limit,
                         total_budget=1e9, seed=int(params.get("seed", 0)), costs=[cost], scenario=sc,
                         progress=False)
    rows = df[df["role"] == "solver"]
    if rows.empty:
        raise RuntimeError(f"the transport bench returned no row for {solver!r} on {family!r}")
    ok = rows[rows["status"].isin(("optimal", "approximate"))]

    def num(v):
        return None if v is None or v != v else float(v)

    msgs = [m for m in rows["message"].astype(str) if m and m != "nan"]
    return {"family": family, "cost": cost, "solver": solver, "n": int(rows["n"].iloc[0]),
            "m": int(rows["m"].iloc[0]),
            "instances": int(rows["instance"].nunique()), "rows": len(rows),
            "statuses": ",".join(sorted(set(rows["status"].astype(str)))),
            "certified_rows": int((rows["status"] == "optimal").sum()), "w_star": num(rows["w_star"].iloc[0]),
            "best_rel_error": num(ok["rel_error"].min()) if len(ok) else None,
            "solver_seconds_median": num(statistics.median(ok["solver_seconds"])) if len(ok) else None,
            "rss_peak_max_mb": num(ok["rss_peak"].max() / 2**20) if len(ok) else None,
            "message": msgs[0][:200] if msgs else ""}


def _transport_tail(rows) -> str:
    import statistics

    def worst(key, f):
        vals = [r[key] for r in rows if r.get(key) is not None]
        return f"{f(vals):.3g}" if vals else "-"

    return (f" {sum(r['certified_rows'] for r in rows)} / {sum(r['rows'] for r in rows)} | "
            f"{worst('best_rel_error', max)} | {worst('solver_seconds_median', statistics.median)} | "
            f"{worst('rss_peak_max_mb', max)} |")


#: The task kinds by name, in the order of their documentation.
KINDS: dict[str, TaskKind] = {k.name: k for k in (
    TaskKind("explore", ("solver",), _explore_row, EXPLORE_COLUMNS,
             "| configuration | tasks | done | failed | timeout | pending | T min | T median | T max "
             "| share T < 1.5 M/n_a |", _explore_tail, 4),
    TaskKind("validate-bound", ("definition", "every", "solver"), _bound_row, None,
             "| configuration | tasks | done | failed | timeout | pending | steps checked | violations "
             "| instances violating | max W - W_UB | what a zero shows |", _bound_tail, 5),
    TaskKind("bound-trace", ("every", "rtol", "team_rtol", "series"), _bound_trace_row, None,
             "| configuration | tasks | done | failed | timeout | pending | runs with a literal violation "
             "| share of sampled literal steps violating | largest excess | team bound / W median "
             "(assumption1, empirical) |", _trace_tail, 4),
    TaskKind("compare", ("every", "strategy", "radius", "eps"), _compare_row, COMPARE_COLUMNS,
             "| configuration | tasks | done | failed | timeout | pending | W1 min | W1 median | W1 max "
             "| coverage median |", _compare_tail, 4),
    TaskKind("transport", ("solver", "family", "cost", "size", "repeats", "time_limit"), _transport_row,
             TRANSPORT_ROW_COLUMNS,
             "| configuration | tasks | done | failed | timeout | pending | certified rows / rows "
             "| best relative error (max over tasks) | solver seconds median | peak RSS max (MB) |",
             _transport_tail, 4),
)}

#: The task kinds' names.
TASK_KINDS = tuple(KINDS)

#: Grid key -> the kinds it applies to (a key not here applies to every kind).
ONLY: dict[str, tuple[str, ...]] = {}
for _kind in KINDS.values():
    for _key in _kind.keys:
        ONLY[_key] = (*ONLY.get(_key, ()), _kind.name)
del _kind, _key
