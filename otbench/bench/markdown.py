"""The markdown of the bench reports: tables of medians, fitted slopes and findings generated from the rows.

The findings ("What the numbers say") are read off the table: no number in
them is written in advance.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .harness import OK_STATUSES
from .slopes import fit_slopes
from .tables import format_seconds, machine_md, md_table, slopes_table, status_text

__all__ = ["FIGURES", "TITLES", "size_label", "cell_text", "pivot_markdown", "solver_order", "slopes_markdown",
           "agent_steps", "bench_markdown", "report_markdown"]

#: Figures of each bench's report: (name suffix, caption).
FIGURES = {
    "steplp": (("time", "per-step LP (eq. 7): solve time against N, all instances"),
               ("time_by_instance", "per-step LP: solve time against N, by instance kind")),
    "explore": (("time", "whole explorations: wall time per agent-step against N"),),
}

#: Section title of each bench.
TITLES = {"steplp": "Per-step LP (eq. 6-7)", "explore": "Whole explorations (Algorithm 1)"}


def size_label(bench: str, table, size: int) -> str:
    """A size as the report prints it (``1,600``)."""
    return f"{int(size):,}"


def cell_text(g, y: str = "seconds") -> str:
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


def pivot_markdown(table, bench: str, y: str = "seconds") -> str:
    """The median-time table of a bench (markdown): one row per solver (fastest first), one column per size.

    Parameters
    ----------
    table : pandas.DataFrame
        A bench table.
    bench : str
        Its bench (for the size labels).
    y : str
        The time column.

    Returns
    -------
    str
        Each cell is the median of the measured rows, or why there is none (:func:`cell_text`).
    """
    sizes = sorted(table["size"].unique())
    solvers = solver_order(table, y)
    rows = []
    for s in solvers:
        g = table[table["solver"] == s]
        rows.append([f"`{s}`"] + [cell_text(g[g["size"] == n], y) if (g["size"] == n).any() else "" for n in sizes])
    return md_table(["solver"] + [size_label(bench, table, n) for n in sizes], rows)


def solver_order(table, y: str = "seconds") -> list[str]:
    """Solvers by their median time at the largest size they were measured at (largest size, then fastest, first)."""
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


def slopes_markdown(table, y: str = "seconds") -> str:
    """The fitted-slopes table of a bench (markdown): all sizes and the largest three, per solver.

    Parameters
    ----------
    table : pandas.DataFrame
        A bench table.
    y : str
        The time column.

    Returns
    -------
    str
    """
    sl = slopes_table(table, y=y)
    rows = []
    bench = str(table["bench"].iloc[0])
    for s in solver_order(table, y):
        r = sl[sl["solver"] == s]
        if not len(r) or not r["n_sizes"].iloc[0]:
            continue
        r = r.iloc[0]
        rng = (f"{size_label(bench, table, int(r['size_min']))} … {size_label(bench, table, int(r['size_max']))}"
               if r["n_sizes"] else "-")
        tail = (f"{r['slope_tail']:.2f} ({size_label(bench, table, int(r['tail_min']))} … "
                f"{size_label(bench, table, int(r['tail_max']))})" if np.isfinite(r["slope_tail"]) else "-")
        rows.append([f"`{s}`", f"{r['slope']:.2f}" if np.isfinite(r["slope"]) else "-", rng, int(r["n_sizes"]),
                     f"{r['r2']:.3f}" if np.isfinite(r["r2"]) else "-", tail])
    return md_table(["solver", "slope (all sizes)", "sizes fitted", "n", "r²", "slope (largest 3)"], rows)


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
        label = size_label(bench, table, size)
        out.append(f"At the largest size measured for at least two solvers ({label}), the fastest is "
                   f"`{m.index[0]}` ({format_seconds(m.iloc[0])} per {noun}, median) and the slowest `{m.index[-1]}` "
                   f"({format_seconds(m.iloc[-1])}), {_ratio(m.iloc[-1] / m.iloc[0])} slower.")
    sl = fit_slopes(table, y=y)
    tail = fit_slopes(table, y=y, tail=3)
    parts = []
    for s in solver_order(table, y):
        r = sl[sl["solver"] == s]
        if not len(r) or not np.isfinite(r["slope"].iloc[0]):
            continue
        r = r.iloc[0]
        t = tail[tail["solver"] == s]
        ts = float(t["slope"].iloc[0]) if len(t) else float("nan")
        text = (f"`{s}` {r['slope']:.2f} ({_class(r['slope'])}) over {size_label(bench, table, int(r['size_min']))}"
                f" … {size_label(bench, table, int(r['size_max']))}")
        if np.isfinite(ts) and int(r["n_sizes"]) > 3:
            text += f", {ts:.2f} over the largest three"
        parts.append(text)
    if parts:
        out.append("Fitted slopes of log time on log size: " + "; ".join(parts) + ".")
    for s in solver_order(table, y):
        g = table[table["solver"] == s]
        to = sorted(g.loc[g["status"] == "timeout", "size"].unique())
        if to:
            lim = float(g["time_limit"].iloc[0])
            sk = sorted(g.loc[(g["status"] == "skipped") & g["message"].str.contains("timed out at the smaller"),
                              "size"].unique())
            out.append(f"`{s}` timed out (one {run_noun} > {lim:g} s) at {size_label(bench, table, to[0])}"
                       + (f"; the {len(sk)} larger size(s) were not run" if sk else "") + ".")
        bad = g[g["status"].isin(("failed", "infeasible", "solver_failed"))]
        if len(bad):
            by_size = bad.groupby("size").size()
            where = ", ".join(f"{size_label(bench, table, k)} ({v} of {int((g['size'] == k).sum())})"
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
        listed = ", ".join(f"`{s}` at {size_label(bench, table, n)}" for (s, n) in cells.index[:8])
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


_FINDINGS = {"steplp": _steplp_findings, "explore": _explore_findings}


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


def agent_steps(table) -> dict:
    """Agent-steps of the completed runs per instance (the exact solvers retrace greedy, so one number)."""
    ok = table[table["status"] == "completed"]
    return {inst: int(g["agent_steps"].median()) for inst, g in ok.groupby("instance", sort=False)}


def _explore_table(table) -> str:
    steps = agent_steps(table)
    rows = []
    for s in solver_order(table, "seconds_per_agent_step"):
        for inst, g in table[table["solver"] == s].groupby("instance", sort=False):
            ok = g[g["status"] == "completed"]
            same = ok["identical_to_greedy"].dropna()
            ident = "-" if not len(same) else ("yes" if same.all() else "no")
            if s == "greedy" and len(ok):
                ident = "(reference)"
            rows.append([f"`{s}`", f"`{inst}`", f"{len(ok)}/{len(g)}",
                         ", ".join(sorted({str(int(t)) for t in ok["T"].dropna()})) or "-",
                         ", ".join(sorted({str(int(t)) for t in ok["agent_steps"].dropna()})) or "-",
                         cell_text(g, "seconds"), _per_step_text(g, steps.get(inst)), ident,
                         status_text(g["status"].value_counts().to_dict())])
    return md_table(["solver", "scenario", "runs", "T", "agent-steps", "wall per run", "per agent-step",
                      "identical to greedy", "statuses"], rows, align="llrrrrrll")


def _per_step_text(g, steps: int | None) -> str:
    """Time per agent-step; for a run that timed out, the lower bound limit / agent-steps of the others."""
    ok = g[g["status"] == "completed"]
    if not len(ok) and (g["status"] == "timeout").any() and steps:
        return f"> {format_seconds(float(g['time_limit'].iloc[0]) / steps)} (timeout)"
    return cell_text(g, "seconds_per_agent_step")


def _steplp_quality(table) -> str:
    rows = []
    for s in solver_order(table):
        g = table[table["solver"] == s]
        ok = g[g["status"] == "optimal"]
        gap = np.abs(ok["gap"].astype(float))
        fv = ok["float_violation"].astype(float)
        dg = ok["dual_gap"].astype(float)
        rows.append([f"`{s}`", "yes" if bool(g["exact"].iloc[0]) else "no", f"{len(ok)}/{len(g)}",
                     f"{gap.max():.2g}" if gap.notna().any() else "-",
                     f"{gap.median():.2g}" if gap.notna().any() else "-",
                     f"{fv.max():.2g}" if fv.notna().any() else "-", f"{dg.max():.2g}" if dg.notna().any() else "-",
                     int((g["plan_error"] != "").sum()), status_text(g["status"].value_counts().to_dict())])
    return md_table(["solver", "exact", "optimal", "max abs gap", "median abs gap", "max float residual",
                      "max dual gap", "plans rejected", "statuses"], rows, align="llrrrrrrl")


def _steplp_compile(table) -> str:
    t = table[np.isfinite(table["warmup_seconds"].astype(float))]
    if not len(t):
        return ""
    sizes = sorted(t["N"].unique())
    rows = []
    for s in solver_order(table):
        g = t[t["solver"] == s].groupby("N").first()
        if not len(g) or not (g["warmup_compile_time"].astype(float) > 0).any():
            continue
        rows.append([f"`{s}`"] + [
            f"{format_seconds(float(g.loc[n, 'warmup_compile_time']))} / {format_seconds(float(g.loc[n, 'warmup_seconds']))}"
            if n in g.index else "" for n in sizes])
    if not rows:
        return ""
    return md_table(["solver"] + [f"{n:,}" for n in sizes], rows)


def _figure_names(bench: str) -> list[tuple[str, str]]:
    return [(f"{bench}_{k}.png", caption) for k, caption in FIGURES[bench]]


def bench_markdown(table, *, figure_prefix: str = "", level: int = 2) -> str:
    """The report section of one bench table (markdown), figures linked as ``figure_prefix + name``."""
    bench = str(table["bench"].iloc[0])
    h = "#" * level
    y = "seconds_per_agent_step" if bench == "explore" else "seconds"
    parts = [f"{h} {TITLES[bench]}", "", {"steplp": _what_steplp,
                                            "explore": _what_explore}[bench](table), ""]
    if bench == "explore":
        parts += [f"{h}# Runs", "", _explore_table(table), ""]
    else:
        parts += [f"{h}# Median time per call", "", pivot_markdown(table, bench), ""]
    parts += [f"{h}# Fitted slopes (empirical complexity)", "",
              "Least squares of log10(median time) on log10(size) over the sizes where the solver was measured and "
              "no call timed out" + (" (time per agent-step against N)" if bench == "explore" else "") + ".", "",
              slopes_markdown(table, y), ""]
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
    for name, caption in _figure_names(bench):
        parts += [f"![{caption}]({figure_prefix}{name})", ""]
    parts += [f"{h}# What the numbers say (generated from the table)", ""]
    parts += [f"- {s}" for s in _FINDINGS[bench](table)] + [""]
    return "\n".join(parts)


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
    parts = [f"# {title}", "", f"Measured {stamps[0][:10]} ({', '.join(stamps)} UTC).", "", machine_md(tables), "",
             "Timings are never asserted in tests; they depend on this machine and its load. Tables: "
             + ", ".join(f"`{figure_prefixes.get(b, '')}{b}.parquet` / `.csv`" for b in tables)
             + " (one row per solver × size × instance × repeat, machine and versions on every row).", ""]
    for b, t in tables.items():
        parts.append(bench_markdown(t, figure_prefix=figure_prefixes.get(b, "")))
    if notes:
        parts += ["## Observations (written by hand, from this run)", "", notes.strip(), ""]
    return "\n".join(parts)
