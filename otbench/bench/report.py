"""Solver timing reports on disk: the tables of :mod:`otbench.bench`, a markdown report and log-log plots.

Layout of a report folder for one bench (``otbench bench steplp --out DIR``)::

    DIR/steplp.parquet, DIR/steplp.csv     the tidy table (one row per solver x size x instance x repeat)
    DIR/steplp_summary.csv                 median, quartiles, min, max and statuses per solver x size x instance
    DIR/steplp_time.png, ...               log-log plots of time against size
    DIR/report.md                          date, machine, command, summary tables, slopes, plots, findings
    DIR/notes.md                           (optional, written by hand) pasted into report.md as it is

``otbench bench all --out DIR`` writes one such folder per bench
(``DIR/steplp/``, ``DIR/exact/``, ``DIR/explore/``) and ``DIR/report.md``
with all three sections (and ``DIR/notes.md`` if present). While a bench runs,
the rows so far are kept in ``DIR/<bench>.partial.parquet`` (and ``.csv``),
rewritten after every cell and removed when the bench finishes; an interrupted
run leaves them behind.

The findings paragraph ("What the numbers say") is generated from the table:
every number in it is read off the rows, not written in advance.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..provenance import provenance_text
from .runner import BENCHES, OK_STATUSES, fit_slopes, run_bench, table_columns

__all__ = [
    "write_table", "read_table", "load_tables", "summary_table", "slopes_table", "bench_markdown",
    "report_markdown", "write_report", "run_and_write", "run_all", "default_report_dir", "format_seconds",
]

_FIGURES = {
    "steplp": (("time", "per-step LP (eq. 7): solve time against N, all instances"),
               ("time_by_instance", "per-step LP: solve time against N, by instance kind")),
    "exact": (("time", "exact W: time against m x n"),),
    "explore": (("time", "whole explorations: wall time per agent-step against N"),),
}

_TITLES = {"steplp": "Per-step LP (eq. 6-7)", "exact": "Exact Wasserstein distance (eq. 1)",
           "explore": "Whole explorations (Algorithm 1)"}


def default_report_dir() -> Path:
    """``results/bench/`` of the checkout this package runs from (the committed full report)."""
    return Path(__file__).resolve().parents[2] / "results" / "bench"


# ---------------------------------------------------------------------------
# Tables on disk


def write_table(table, out_dir: str | os.PathLike, name: str | None = None) -> dict[str, Path]:
    """Write ``table`` as ``<name>.parquet`` and ``<name>.csv`` in ``out_dir``, atomically.

    ``name`` defaults to the table's bench. Returns the paths by kind.
    """
    from ..io import write_atomic

    out = Path(out_dir)
    name = name or str(table["bench"].iloc[0])
    paths = {"parquet": out / f"{name}.parquet", "csv": out / f"{name}.csv"}
    write_atomic(paths["parquet"], lambda p: table.to_parquet(p, index=False))
    write_atomic(paths["csv"], lambda p: table.to_csv(p, index=False))
    return paths


def read_table(path: str | os.PathLike, bench: str | None = None):
    """Read a bench table from a ``.parquet`` or ``.csv`` file, or from the folder holding it.

    A CSV is given the table's dtypes back. Raises ``ValueError`` when there is no table.
    """
    import pandas as pd

    path = Path(path)
    if path.is_dir():
        names = [bench] if bench else list(BENCHES)
        for b in names:
            for ext in ("parquet", "csv"):
                if (path / f"{b}.{ext}").is_file():
                    return read_table(path / f"{b}.{ext}")
        raise InputError(f"{str(path)!r} holds no bench table ({', '.join(f'{b}.parquet' for b in names)})")
    if not path.is_file():
        raise InputError(f"bench table {str(path)!r} does not exist")
    if path.suffix == ".parquet":
        return pd.read_parquet(path)
    text_cols = {c for b in BENCHES for c, dt in table_columns(b).items() if dt == "str"}
    df = pd.read_csv(path, keep_default_na=False, na_values=[""], dtype={c: str for c in text_cols})
    b = str(df["bench"].iloc[0]) if len(df) else (bench or "steplp")
    for c, dt in table_columns(b).items():
        if c not in df:
            continue
        if dt == "str":
            df[c] = df[c].fillna("").astype("str")
        elif dt == "boolean":
            df[c] = df[c].map(lambda v: pd.NA if pd.isna(v) else str(v).lower() == "true").astype("boolean")
        elif dt == "bool":
            df[c] = df[c].map(lambda v: str(v).lower() == "true").astype(bool)
        else:
            df[c] = df[c].astype(dt)
    return df


def load_tables(path: str | os.PathLike | None = None) -> dict[str, Any]:
    """Every bench table under ``path``: ``path/<bench>.parquet`` or ``path/<bench>/<bench>.parquet``.

    ``path`` defaults to :func:`default_report_dir`. Returns ``{bench: DataFrame}``
    in :data:`~otbench.bench.BENCHES` order; ``ValueError`` when none is found.
    """
    root = Path(path) if path is not None else default_report_dir()
    found = {}
    for b in BENCHES:
        for folder in (root, root / b):
            if any((folder / f"{b}.{e}").is_file() for e in ("parquet", "csv")):
                found[b] = read_table(folder, b)
                break
    if not found:
        raise InputError(f"no bench table under {str(root)!r} (run `otbench bench steplp|exact|explore|all --out {root}`, or `otbench bench transport --out {root}`)")
    return found


# ---------------------------------------------------------------------------
# Summaries


def format_seconds(s: float) -> str:
    """``s`` seconds as text with a unit (µs, ms, s), three significant digits."""
    if s is None or not np.isfinite(s):
        return "-"
    if s < 1e-3:
        return f"{s * 1e6:.3g} µs"
    if s < 1:
        return f"{s * 1e3:.3g} ms"
    return f"{s:.3g} s"


def _status_text(counts: Mapping[str, int]) -> str:
    return ", ".join(f"{k} {v}" for k, v in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


def summary_table(table, *, by: Sequence[str] = ("solver", "size"), y: str = "seconds"):
    """Per group: rows, measured rows, median, quartiles, min and max of ``y``, and the status counts.

    Returns
    -------
    pandas.DataFrame
        Columns: the ``by`` columns, ``rows``, ``measured``, ``median``,
        ``q25``, ``q75``, ``min``, ``max`` (over the measured rows,
        :data:`~otbench.bench.OK_STATUSES`) and ``statuses`` (e.g.
        ``"optimal 14, skipped 6"``).
    """
    import pandas as pd

    by = list(by)
    out = []
    for key, g in table.groupby(by, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        ok = g.loc[g["status"].isin(OK_STATUSES), y].astype(float)
        ok = ok[np.isfinite(ok)]
        out.append({**dict(zip(by, key)), "rows": len(g), "measured": len(ok),
                    "median": ok.median() if len(ok) else np.nan, "q25": ok.quantile(0.25) if len(ok) else np.nan,
                    "q75": ok.quantile(0.75) if len(ok) else np.nan, "min": ok.min() if len(ok) else np.nan,
                    "max": ok.max() if len(ok) else np.nan,
                    "statuses": _status_text(g["status"].value_counts().to_dict())})
    return pd.DataFrame(out, columns=[*by, "rows", "measured", "median", "q25", "q75", "min", "max", "statuses"])


def slopes_table(table, *, by: str | Sequence[str] = "solver", y: str = "seconds", tail: int = 3):
    """Slopes over every measured size and over the ``tail`` largest ones, side by side.

    Returns
    -------
    pandas.DataFrame
        The ``by`` columns, ``slope``, ``r2``, ``n_sizes``, ``size_min``,
        ``size_max`` (all sizes), and ``slope_tail``, ``tail_min``,
        ``tail_max`` (the largest ``tail`` sizes).
    """
    by = [by] if isinstance(by, str) else list(by)
    full = fit_slopes(table, by=by, y=y)
    t = fit_slopes(table, by=by, y=y, tail=tail)[[*by, "slope", "size_min", "size_max"]]
    t = t.rename(columns={"slope": "slope_tail", "size_min": "tail_min", "size_max": "tail_max"})
    return full.drop(columns=["intercept"]).merge(t, on=by, how="left")


def _md_table(header: Sequence[str], rows: Sequence[Sequence[Any]], align: str | None = None) -> str:
    align = align or ("l" + "r" * (len(header) - 1))
    sep = ["---:" if a == "r" else "---" for a in align]
    lines = ["| " + " | ".join(str(h) for h in header) + " |", "| " + " | ".join(sep) + " |"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _size_label(bench: str, table, size: int) -> str:
    if bench == "exact":
        r = table[table["size"] == size].iloc[0]
        return f"{int(r['m'])}×{int(r['n'])}"
    return f"{int(size):,}"


def _cell_text(g, y: str = "seconds") -> str:
    """One pivot cell: the median of the measured rows, or why there is none."""
    ok = g.loc[g["status"].isin(OK_STATUSES), y].astype(float)
    ok = ok[np.isfinite(ok)]
    statuses = g["status"].value_counts()
    if "timeout" in statuses and not len(ok):
        return f"timeout (> {float(g['time_limit'].iloc[0]):g} s)"
    if not len(ok):
        return str(statuses.index[0])
    text = format_seconds(float(ok.median()))
    bad = {s: n for s, n in statuses.items() if s not in OK_STATUSES and s != "skipped"}
    if bad:
        text += " (" + ", ".join(f"{n} {s}" for s, n in bad.items()) + ")"
    elif len(ok) < len(g):
        text += f" ({len(ok)}/{len(g)})"
    return text


def _pivot(table, bench: str, y: str = "seconds") -> str:
    sizes = sorted(table["size"].unique())
    solvers = _solver_order(table, y)
    rows = []
    for s in solvers:
        g = table[table["solver"] == s]
        rows.append([f"`{s}`"] + [_cell_text(g[g["size"] == n], y) if (g["size"] == n).any() else "" for n in sizes])
    return _md_table(["solver"] + [_size_label(bench, table, n) for n in sizes], rows)


def _solver_order(table, y: str = "seconds") -> list[str]:
    """Solvers by their median time at the largest size they share with most others (fastest first)."""
    ok = table[table["status"].isin(OK_STATUSES)]
    names = list(dict.fromkeys(table["solver"]))
    if not len(ok):
        return sorted(names)
    med = ok.groupby(["solver", "size"])[y].median().unstack()
    key = {}
    for n in names:
        if n in med.index:
            row = med.loc[n].dropna()
            key[n] = (0, -row.index.max(), float(row.iloc[-1]))  # largest measured size first, then faster
        else:
            key[n] = (1, 0, 0.0)
    return sorted(names, key=lambda n: (key[n], n))


def _slopes_md(table, y: str = "seconds") -> str:
    sl = slopes_table(table, y=y)
    rows = []
    bench = str(table["bench"].iloc[0])
    for s in _solver_order(table, y):
        r = sl[sl["solver"] == s]
        if not len(r) or not r["n_sizes"].iloc[0]:
            continue
        r = r.iloc[0]
        rng = (f"{_size_label(bench, table, int(r['size_min']))} … {_size_label(bench, table, int(r['size_max']))}"
               if r["n_sizes"] else "-")
        tail = (f"{r['slope_tail']:.2f} ({_size_label(bench, table, int(r['tail_min']))} … "
                f"{_size_label(bench, table, int(r['tail_max']))})" if np.isfinite(r["slope_tail"]) else "-")
        rows.append([f"`{s}`", f"{r['slope']:.2f}" if np.isfinite(r["slope"]) else "-", rng, int(r["n_sizes"]),
                     f"{r['r2']:.3f}" if np.isfinite(r["r2"]) else "-", tail])
    return _md_table(["solver", "slope (all sizes)", "sizes fitted", "n", "r²", "slope (largest 3)"], rows)


def _class(slope: float) -> str:
    if slope < 0.3:
        return "nearly flat"
    if slope < 0.85:
        return "sub-linear"
    if slope < 1.2:
        return "near-linear"
    if slope < 1.6:
        return "super-linear"
    return "about quadratic or worse" if slope < 2.5 else "worse than quadratic"


# ---------------------------------------------------------------------------
# Generated findings


def _largest_common(table, y: str = "seconds"):
    """The largest size at which at least two solvers were measured, and their medians there."""
    ok = table[table["status"].isin(OK_STATUSES)]
    med = ok.groupby(["size", "solver"])[y].median()
    for size in sorted(ok["size"].unique(), reverse=True):
        m = med.loc[size].sort_values()
        if len(m) >= 2:
            return size, m
    return None, None


def _ratio(r: float) -> str:
    return f"{r:,.0f}×" if r >= 10 else f"{r:.2g}×"


def _common_findings(table, bench: str, y: str = "seconds", noun: str = "call", run_noun: str = "call") -> list[str]:
    out = []
    size, m = _largest_common(table, y)
    if size is not None:
        label = _size_label(bench, table, size)
        out.append(f"At the largest size measured for at least two solvers ({label}), the fastest is "
                   f"`{m.index[0]}` ({format_seconds(m.iloc[0])} per {noun}, median) and the slowest `{m.index[-1]}` "
                   f"({format_seconds(m.iloc[-1])}), {_ratio(m.iloc[-1] / m.iloc[0])} slower.")
    sl = fit_slopes(table, y=y)
    tail = fit_slopes(table, y=y, tail=3)
    parts = []
    for s in _solver_order(table, y):
        r = sl[sl["solver"] == s]
        if not len(r) or not np.isfinite(r["slope"].iloc[0]):
            continue
        r = r.iloc[0]
        t = tail[tail["solver"] == s]
        ts = float(t["slope"].iloc[0]) if len(t) else float("nan")
        text = (f"`{s}` {r['slope']:.2f} ({_class(r['slope'])}) over {_size_label(bench, table, int(r['size_min']))}"
                f" … {_size_label(bench, table, int(r['size_max']))}")
        if np.isfinite(ts) and int(r["n_sizes"]) > 3:
            text += f", {ts:.2f} over the largest three"
        parts.append(text)
    if parts:
        out.append("Fitted slopes of log time on log size: " + "; ".join(parts) + ".")
    for s in _solver_order(table, y):
        g = table[table["solver"] == s]
        to = sorted(g.loc[g["status"] == "timeout", "size"].unique())
        if to:
            lim = float(g["time_limit"].iloc[0])
            sk = sorted(g.loc[(g["status"] == "skipped") & g["message"].str.contains("timed out at the smaller"),
                              "size"].unique())
            out.append(f"`{s}` timed out (one {run_noun} > {lim:g} s) at {_size_label(bench, table, to[0])}"
                       + (f"; the {len(sk)} larger size(s) were not run" if sk else "") + ".")
        bad = g[g["status"].isin(("failed", "infeasible", "solver_failed"))]
        if len(bad):
            by_size = bad.groupby("size").size()
            where = ", ".join(f"{_size_label(bench, table, k)} ({v} of {int((g['size'] == k).sum())})"
                              for k, v in by_size.items())
            msg = str(bad["message"].iloc[0])
            msg = msg if len(msg) <= 160 else msg[:157] + "..."
            out.append(f"`{s}` failed at {where}; e.g. “{msg}”.")
        un = g[g["status"] == "unavailable"]
        if len(un) == len(g) and len(g):
            out.append(f"`{s}` is unavailable here ({un['message'].iloc[0]}).")
    budget = table[(table["status"] == "skipped") & table["message"].str.contains("budget", regex=False)]
    if len(budget):
        cells = budget.groupby(["solver", "size"]).size()
        listed = ", ".join(f"`{s}` at {_size_label(bench, table, n)}" for (s, n) in cells.index[:8])
        more = f" and {len(cells) - 8} more" if len(cells) > 8 else ""
        out.append(f"The cell budget ({float(table['cell_budget'].iloc[0]):g} s per solver and size) cut the repeats "
                   f"short for {listed}{more}: their medians rest on fewer calls (counts in the table).")
    return out


def _steplp_findings(table) -> list[str]:
    out = _common_findings(table, "steplp")
    ok = table[table["status"] == "optimal"]
    for exact in (True, False):
        sub = ok[ok["exact"] == exact]
        if not len(sub):
            continue
        g = sub.groupby("solver")["gap"].apply(lambda s: float(np.nanmax(np.abs(s))) if s.notna().any() else np.nan)
        worst = g.sort_values(ascending=False)
        kind = "exact" if exact else "approximate (exact = False)"
        listed = ", ".join(f"`{k}` {v:.2g}" for k, v in worst.items() if np.isfinite(v))
        out.append(f"Largest relative objective gap to greedy among the {kind} solvers' optimal answers: {listed}.")
    neg = ok[ok["gap"] < -1e-9]
    if len(neg):
        out.append(f"{len(neg)} optimal answer(s) lie below greedy's objective by more than 1e-9 relative "
                   f"(min {neg['gap'].min():.3g}): Proposition 1 would be contradicted; check them.")
    fv = ok["float_violation"].astype(float)
    if fv.notna().any():
        w = ok.loc[fv.idxmax()]
        out.append(f"The largest float constraint residual of an accepted answer is {fv.max():.2g} (`{w['solver']}`, "
                   f"N = {int(w['N']):,}); every accepted plan passed the exact integer check.")
    comp = table[table["warmup_compile_time"].astype(float) > 0]
    if len(comp):
        big = comp.loc[comp.groupby("solver")["N"].idxmax()]
        parts = []
        for _, r in big.sort_values("warmup_compile_time", ascending=False).iterrows():
            med = ok[(ok["solver"] == r["solver"]) & (ok["N"] == r["N"])]["seconds"].median()
            rel = f", {r['warmup_compile_time'] / med:.3g}× its median call" if np.isfinite(med) and med > 0 else ""
            parts.append(f"`{r['solver']}` {format_seconds(float(r['warmup_compile_time']))} at N = {int(r['N']):,}{rel}")
        out.append("Compile / model-building time of the first (warm-up) call, at the largest N each reached: "
                   + "; ".join(parts[:6]) + ".")
    return out


def _exact_findings(table) -> list[str]:
    out = _common_findings(table, "exact")
    ok = table[table["status"] == "optimal"]
    rd = ok[ok["solver"] != "pot"].groupby("solver")["rel_diff_to_pot"].max()
    if len(rd):
        out.append("Largest relative difference of a value to POT's on the same instance: "
                   + ", ".join(f"`{k}` {v:.2g}" for k, v in rd.items() if np.isfinite(v)) + ".")
    paper = ok[(ok["m"] == 3300) & (ok["n"] == 1600)]
    if len(paper):
        med = paper.groupby("solver")["seconds"].median().sort_values()
        out.append("At the paper's size (3300 × 1600): " + ", ".join(f"`{k}` {format_seconds(v)}" for k, v in med.items())
                   + ".")
    return out


def _explore_findings(table) -> list[str]:
    out = _common_findings(table, "explore", y="seconds_per_agent_step", noun="agent-step", run_noun="run")
    ok = table[table["status"] == "completed"]
    for inst, g in ok.groupby("instance", sort=False):
        same = g.dropna(subset=["identical_to_greedy"])
        if len(same):
            diff = sorted(set(same.loc[~same["identical_to_greedy"].astype(bool), "solver"]))
            Ts = sorted({int(t) for t in g["T"].dropna()})
            out.append(f"`{inst}`: " + ("every completed run retraces greedy's positions exactly"
                                        if not diff else f"runs that differ from greedy: {', '.join(diff)}")
                       + f" (T = {', '.join(map(str, Ts))}).")
    return out


_FINDINGS = {"steplp": _steplp_findings, "exact": _exact_findings, "explore": _explore_findings}


# ---------------------------------------------------------------------------
# Markdown


def _what_steplp(table) -> str:
    r = table.iloc[0]
    sizes = sorted(table["N"].unique())
    kinds = list(dict.fromkeys(table["instance"]))
    steps = table[table["step"] >= 0].groupby(["N", "instance"])["step"].first().unstack()
    steps = steps[[k for k in kinds if k in steps.columns]]
    inst = ", ".join(f"`{k}`" for k in kinds)
    caps = table.groupby("N")["capture_seconds"].max()
    n_max = int(caps.index.max())
    return (
        f"Every registered per-step solver on LP (7) at N = {', '.join(f'{n:,}' for n in sizes)}. Instances ({inst}): "
        "`early`, `mid`, `late` are the LPs solved at the first agent-step after which the acting agent's view "
        "held at most 90 %, 50 %, 10 % of the mass, captured from a greedy exploration of the paper's map with N "
        "samples (M = 3000, seed 36); `random` has uniform points and about half the weights depleted. "
        f"{int(table['repeat'].max()) + 1} timed call(s) per instance after a warm-up call on another random "
        f"instance of the same N; one call may take {r['time_limit']:g} s (then `timeout`, and larger N are not "
        f"run), one solver at one N {r['cell_budget']:g} s (then the remaining calls are `skipped`). Times are "
        "the wall time of `solver.solve(problem)`; cells give the median over every measured call, with the "
        "count of calls that were not measured or failed. Capturing the instances (one exploration run per N, "
        f"ended at the last capture) took {format_seconds(float(caps.loc[n_max]))} at N = {n_max:,}."
        + (f" Steps captured ({'/'.join(steps.columns)}): "
           f"{'; '.join(f'N = {n:,}: ' + '/'.join(str(int(v)) for v in row.dropna()) for n, row in steps.iterrows())}."
           if len(steps) else "")
    )


def _what_exact(table) -> str:
    r = table.iloc[0]
    return (
        "`otbench.transport.exact.wasserstein` with each backend on two uniform clouds in the 1500 × 1800 domain "
        f"with uniform masses; {int(table['repeat'].max()) + 1} timed call(s) per size after a warm-up at 10 × 10; "
        f"a call may take {r['time_limit']:g} s (also passed to the HiGHS and Clarabel backends), a backend at one "
        f"size {r['cell_budget']:g} s. Times include building the m × n cost matrix. Sizes are m × n (the x axis "
        "of the plot and of the slopes is the number of cost-matrix entries m·n)."
    )


def _what_explore(table) -> str:
    r = table.iloc[0]
    sc = ", ".join(f"`{i}` (N = {int(g['N'].iloc[0]):,}, M = {int(g['M'].iloc[0]):,}, {int(g['n_agents'].iloc[0])} "
                   f"agents, seed {int(g['seed'].iloc[0])})" for i, g in table.groupby("instance", sort=False))
    return (
        f"`otbench.explore(scenario, samples, solver=name)` end to end for every exact per-step solver on {sc}; "
        f"{int(table['repeat'].max()) + 1} run(s) each after a warm-up run at N = 40, M = 20; a run may take "
        f"{r['time_limit']:g} s, a solver on one scenario {r['cell_budget']:g} s. Wall time per run is that of "
        "the `explore` call (samples drawn beforehand); per agent-step divides it by the number of agent-steps."
    )


def _agent_steps(table) -> dict:
    """Agent-steps of the completed runs per instance (the exact solvers retrace greedy, so one number)."""
    ok = table[table["status"] == "completed"]
    return {inst: int(g["agent_steps"].median()) for inst, g in ok.groupby("instance", sort=False)}


def _explore_table(table) -> str:
    steps = _agent_steps(table)
    rows = []
    for s in _solver_order(table, "seconds_per_agent_step"):
        for inst, g in table[table["solver"] == s].groupby("instance", sort=False):
            ok = g[g["status"] == "completed"]
            same = ok["identical_to_greedy"].dropna()
            ident = "-" if not len(same) else ("yes" if same.all() else "no")
            if s == "greedy" and len(ok):
                ident = "(reference)"
            rows.append([f"`{s}`", f"`{inst}`", f"{len(ok)}/{len(g)}",
                         ", ".join(sorted({str(int(t)) for t in ok["T"].dropna()})) or "-",
                         ", ".join(sorted({str(int(t)) for t in ok["agent_steps"].dropna()})) or "-",
                         _cell_text(g, "seconds"), _per_step_text(g, steps.get(inst)), ident,
                         _status_text(g["status"].value_counts().to_dict())])
    return _md_table(["solver", "scenario", "runs", "T", "agent-steps", "wall per run", "per agent-step",
                      "identical to greedy", "statuses"], rows, align="llrrrrrll")


def _per_step_text(g, steps: int | None) -> str:
    """Time per agent-step; for a run that timed out, the lower bound limit / agent-steps of the others."""
    ok = g[g["status"] == "completed"]
    if not len(ok) and (g["status"] == "timeout").any() and steps:
        return f"> {format_seconds(float(g['time_limit'].iloc[0]) / steps)} (timeout)"
    return _cell_text(g, "seconds_per_agent_step")


def _steplp_quality(table) -> str:
    rows = []
    for s in _solver_order(table):
        g = table[table["solver"] == s]
        ok = g[g["status"] == "optimal"]
        gap = np.abs(ok["gap"].astype(float))
        fv = ok["float_violation"].astype(float)
        dg = ok["dual_gap"].astype(float)
        rows.append([f"`{s}`", "yes" if bool(g["exact"].iloc[0]) else "no", f"{len(ok)}/{len(g)}",
                     f"{gap.max():.2g}" if gap.notna().any() else "-",
                     f"{gap.median():.2g}" if gap.notna().any() else "-",
                     f"{fv.max():.2g}" if fv.notna().any() else "-", f"{dg.max():.2g}" if dg.notna().any() else "-",
                     int((g["plan_error"] != "").sum()), _status_text(g["status"].value_counts().to_dict())])
    return _md_table(["solver", "exact", "optimal", "max abs gap", "median abs gap", "max float residual",
                      "max dual gap", "plans rejected", "statuses"], rows, align="llrrrrrrl")


def _steplp_compile(table) -> str:
    t = table[np.isfinite(table["warmup_seconds"].astype(float))]
    if not len(t):
        return ""
    sizes = sorted(t["N"].unique())
    rows = []
    for s in _solver_order(table):
        g = t[t["solver"] == s].groupby("N").first()
        if not len(g) or not (g["warmup_compile_time"].astype(float) > 0).any():
            continue
        rows.append([f"`{s}`"] + [
            f"{format_seconds(float(g.loc[n, 'warmup_compile_time']))} / {format_seconds(float(g.loc[n, 'warmup_seconds']))}"
            if n in g.index else "" for n in sizes])
    if not rows:
        return ""
    return _md_table(["solver"] + [f"{n:,}" for n in sizes], rows)


def _figure_names(bench: str) -> list[tuple[str, str]]:
    return [(f"{bench}_{k}.png", caption) for k, caption in _FIGURES[bench]]


def bench_markdown(table, *, figure_prefix: str = "", level: int = 2) -> str:
    """The report section of one bench table (markdown), figures linked as ``figure_prefix + name``."""
    bench = str(table["bench"].iloc[0])
    h = "#" * level
    y = "seconds_per_agent_step" if bench == "explore" else "seconds"
    parts = [f"{h} {_TITLES[bench]}", "", {"steplp": _what_steplp, "exact": _what_exact,
                                            "explore": _what_explore}[bench](table), ""]
    if bench == "explore":
        parts += [f"{h}# Runs", "", _explore_table(table), ""]
    else:
        parts += [f"{h}# Median time per call", "", _pivot(table, bench), ""]
    parts += [f"{h}# Fitted slopes (empirical complexity)", "",
              "Least squares of log10(median time) on log10(size) over the sizes where the solver was measured and "
              "no call timed out" + (" (time per agent-step against N)" if bench == "explore" else "") + ".", "",
              _slopes_md(table, y), ""]
    if bench == "steplp":
        parts += [f"{h}# Answers: objective gap to greedy and constraint residuals", "",
                  ("Relative gap `(objective − greedy) / greedy` of the optimal answers; float residual and dual gap "
                   "as reported by `otbench.certify.finish` (float solvers only); “plans rejected” counts answers "
                   "reported optimal that `check_plan` refused (recorded as failed)."), "", _steplp_quality(table), ""]
        comp = _steplp_compile(table)
        if comp:
            parts += [f"{h}# First-call compile / build time", "",
                      ("`compile_time` reported by the warm-up call / that call's wall time. cvxpy compiles its DPP "
                       "problem once per N (in the warm-up: the timed calls reuse it); the others build their model "
                       "in every call, and that is included in the times above. Each child solves a 10-point LP "
                       "while it sets up (not timed), so lazy imports and JIT compilation are not in the warm-up "
                       "(runs made before that change, 2026-12-13 13:06, include the plan check's numba import, "
                       "about 0.3–0.4 s)."), "",
                      comp, ""]
    if bench == "exact":
        ok = table[table["status"] == "optimal"]
        rd = ok[ok["solver"] != "pot"].groupby(["solver", "size"])["rel_diff_to_pot"].max().unstack()
        if len(rd):
            sizes = list(rd.columns)
            rows = [[f"`{s}`"] + [f"{rd.loc[s, n]:.1g}" if np.isfinite(rd.loc[s, n]) else "" for n in sizes]
                    for s in rd.index]
            parts += [f"{h}# Relative difference to POT", "",
                      _md_table(["backend"] + [_size_label(bench, table, n) for n in sizes], rows), ""]
    for name, caption in _figure_names(bench):
        parts += [f"![{caption}]({figure_prefix}{name})", ""]
    parts += [f"{h}# What the numbers say (generated from the table)", ""]
    parts += [f"- {s}" for s in _FINDINGS[bench](table)] + [""]
    return "\n".join(parts)


def _machine_md(tables: Mapping[str, Any]) -> str:
    first = next(iter(tables.values())).iloc[0]
    loads = ", ".join(f"{b} {float(t['load_avg_1min'].iloc[0]):.2f}" for b, t in tables.items())
    versions = ", ".join(f"{k} {first[k]}" for k in ("numpy", "scipy", "pandas", "numba", "cvxpy", "clarabel",
                                                       "osqp", "scs", "highspy", "pot") if first.get(k))
    pinned = str(first["cpu_affinity"])
    lines = [
        (f"- Machine: {first['cpu']}, {int(first['n_cores'])} cores, the benches pinned to CPU {pinned} "
         f"(affinity of the process); {first['platform']}; Python {first['python']}."),
        f"- Load average (1 min) at the start of each bench: {loads}.",
        f"- Code: otbench {first['otbench']}, {provenance_text(first)}.",
        f"- Versions: {versions}.",
    ]
    for b, t in tables.items():
        lines.append(f"- `{b}`: run `{t['run_id'].iloc[0]}` started {t['timestamp'].iloc[0]}, "
                     f"command `{t['command'].iloc[0]}`.")
    return "\n".join(lines)


def report_markdown(tables: Mapping[str, Any], *, figure_prefixes: Mapping[str, str] | None = None,
                    notes: str | None = None, title: str = "Solver timing report") -> str:
    """The whole report: header (date, machine, commands), one section per table, hand-written notes.

    Parameters
    ----------
    tables : mapping of str to DataFrame
        ``{bench: table}``.
    figure_prefixes : mapping of str to str, optional
        Path prefix of each bench's figures (e.g. ``"steplp/"``).
    notes : str, optional
        Markdown written by hand, included under its own heading.
    """
    figure_prefixes = figure_prefixes or {}
    stamps = sorted(str(t["timestamp"].iloc[0]) for t in tables.values())
    parts = [f"# {title}", "", f"Measured {stamps[0][:10]} ({', '.join(stamps)} UTC).", "", _machine_md(tables), "",
             "Timings are never asserted in tests; they depend on this machine and its load. Tables: "
             + ", ".join(f"`{figure_prefixes.get(b, '')}{b}.parquet` / `.csv`" for b in tables)
             + " (one row per solver × size × instance × repeat, machine and versions on every row).", ""]
    for b, t in tables.items():
        parts.append(bench_markdown(t, figure_prefix=figure_prefixes.get(b, "")))
    if notes:
        parts += ["## Observations (written by hand, from this run)", "", notes.strip(), ""]
    return "\n".join(parts)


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
    elif bench == "exact":
        fig = plot_bench_times(table, xlabel="m × n (cost-matrix entries)", ylabel="seconds per W (median, range)",
                               title="Exact W: time against m × n")
        save_figure(fig, out / "exact_time.png")
        written["exact_time"] = out / "exact_time.png"
    else:
        steps = _agent_steps(table)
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
