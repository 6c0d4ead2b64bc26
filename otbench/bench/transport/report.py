"""The transport bench on disk: its table, summaries, plots, ``report.md`` and ``report.html``.

Layout of ``otbench bench transport --out DIR``::

    DIR/transport.parquet, DIR/transport.csv   the tidy table (:func:`otbench.bench.transport.bench.bench_transport`)
    DIR/transport_fastest.csv                  the one-table answer (:func:`fastest_table`)
    DIR/transport_error_time.png               relative error against time, one panel per family
    DIR/transport_profiles.png                 Dolan-Moré profiles at each target
    DIR/transport_time_size.png                exact solvers: time against size, fitted slopes, per family
    DIR/report.md, DIR/report.html             the report (HTML: interactive, self-contained)
    DIR/notes.md                               (optional, by hand) included in both reports

While the bench runs, the rows so far are kept in ``DIR/transport.partial.parquet``
(and ``.csv``), rewritten after every cell and removed at the end.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import InputError
from ..tables import format_seconds, machine_md, md_table, slopes_table, write_table
from .bench import SIZE_CLASSES, TARGETS, TRANSPORT_OK, bench_transport
from .hits import EXACT_RTOL, cost_panels, costed, hits_frame
from .profiles import performance_profile, time_to_target

__all__ = ["read_combined", "combine_runs", "target_label", "hits_frame", "fastest_table", "answer_table", "profiles", "report_markdown", "write_report",
           "run_and_write", "read_transport_table", "EXACT_RTOL", "fastest_markdown"]

def read_combined(folder: str | os.PathLike):
    """The table of ``folder`` combined (:func:`combine_runs`) with the supplementary runs in ``folder/runs/*/``.

    A supplementary run is a further ``otbench bench transport --out
    FOLDER/runs/NAME`` (e.g. exact solvers at 10⁴ with a longer time limit);
    they are applied in the order of their folder names.
    """
    import pandas as pd

    folder = Path(folder)
    extra = [pd.read_parquet(p) for p in sorted((folder / "runs").glob("*/transport.parquet"))]
    return combine_runs([read_transport_table(folder), *extra])


def combine_runs(tables: Sequence[Any]):
    """Several transport tables as one: a later run's rows replace an earlier run's for the same (solver, instance).

    For a supplementary run (e.g. the exact solvers at 10⁴ with a longer time
    limit) on top of the main one. Every row keeps its own ``run_id``,
    ``command`` and machine columns; W*, the errors and ``interval_ok`` are
    recomputed over the combined rows (W* from any run's certified exact answer).
    """
    import pandas as pd

    if not tables:
        raise InputError("combine_runs needs at least one table")
    from ..harness import frame
    from .bench import TRANSPORT_COLUMNS, attach_reference

    out = tables[0]
    for t in tables[1:]:
        pairs = set(zip(t["solver"], t["instance"]))
        keep = [(s, i) not in pairs for s, i in zip(out["solver"], out["instance"])]
        out = pd.concat([out[keep], t], ignore_index=True)
    if len(tables) == 1:
        return out
    rows = out.to_dict("records")
    attach_reference(rows)  # W* from the certified exact answers of every run
    return frame(rows, TRANSPORT_COLUMNS)


def target_label(target: float) -> str:
    """``"1e-02"``-style text, ``"exact"`` for 0."""
    return "exact" if target == 0 else f"{target:.0e}"


def read_transport_table(folder: str | os.PathLike):
    """The transport table in ``folder`` (``transport.parquet``, else ``transport.csv``)."""
    import pandas as pd

    folder = Path(folder)
    if (folder / "transport.parquet").is_file():
        return pd.read_parquet(folder / "transport.parquet")
    if (folder / "transport.csv").is_file():
        return pd.read_csv(folder / "transport.csv", keep_default_na=False, na_values=[""])
    raise InputError(f"{str(folder)!r} holds no transport table (transport.parquet or transport.csv)")


def _target_value(target: float) -> float:
    return EXACT_RTOL if target == 0 else float(target)


def _best_in(hits, target: float) -> dict[str, Any] | None:
    """The solver with the least median time-to-target among those that reach it on every instance of ``hits``."""
    thr = _target_value(target)
    times = time_to_target(hits, thr, error="error")
    if times.empty:
        return None
    finite = np.isfinite(times)
    full = [s for s in times.columns if finite[s].all()]
    if not full:
        return {"solver": "", "reached": int(finite.any(axis=1).sum()), "instances": len(times)}
    med = {s: float(np.median(times[s])) for s in full}
    best = min(full, key=lambda s: (med[s], s))
    mem = []
    for inst, tt in times[best].items():
        sel = hits[(hits["instance"] == inst) & (hits["solver"] == best) & (hits["error"] <= thr)
                   & (hits["seconds"] == tt)]
        mem.append(float(sel["rss_peak"].max()) if len(sel) else np.nan)
    runner = sorted((med[s], s) for s in full if s != best)
    return {"solver": best, "seconds": med[best], "rss_peak": float(np.nanmax(mem)) if mem else np.nan,
            "instances": len(times), "runner_up": runner[0][1] if runner else "",
            "runner_up_seconds": runner[0][0] if runner else np.nan}


def fastest_table(table, classes=None):
    """The one-table answer: per family, cost and size class, the fastest solver to 1e-2, 1e-4 and the exact value.

    "Reach" means a run whose relative error to W* is at most the target
    (the exact value: at most 1e-9 with a certified interval) on every instance
    of the cell; its time is the median over the instances of the least time
    of such a run; memory is the largest peak RSS of those runs.

    The cells are the table's ``size_class`` labels (paper, 1e4:
    :data:`~otbench.bench.transport.bench.SIZE_CLASSES`); ``classes``, a mapping of
    label to a ``(low, high)`` range of ``max(n, m)``, replaces them.

    Returns
    -------
    pandas.DataFrame
        Columns ``family``, ``cost``, ``size_class``, ``sizes`` (the n x m range),
        ``instances``, ``target``, ``solver`` ("" if none reached it everywhere),
        ``seconds``, ``rss_peak``, ``runner_up``, ``runner_up_seconds``, and the
        same for the fastest approximate (non-exact) solver: ``approximate``,
        ``approximate_seconds``, ``approximate_rss_peak``.
    """
    import pandas as pd

    hits = hits_frame(table)
    big = np.maximum(hits["n"].to_numpy(dtype=float), hits["m"].to_numpy(dtype=float))
    if classes is None:
        masks = {c: (hits["size_class"] == c).to_numpy() for c in SIZE_CLASSES}
    else:
        masks = {c: (big >= lo) & (big <= hi) for c, (lo, hi) in classes.items()}
    rows = []
    table = costed(table)
    solver_rows = table[table["role"] == "solver"]
    for fam, cost in dict.fromkeys(zip(solver_rows["family"], solver_rows["cost"])):
        for cls, mask in masks.items():
            h = hits[(hits["family"] == fam).to_numpy() & (hits["cost"] == cost).to_numpy() & mask]
            if not len(h):
                continue
            dims = sorted({(int(a), int(b)) for a, b in zip(h["n"], h["m"])})
            sizes = f"{dims[0][0]}×{dims[0][1]}" + (f" … {dims[-1][0]}×{dims[-1][1]}" if len(dims) > 1 else "")
            for target in TARGETS:
                best = _best_in(h, target) or {"solver": "", "instances": h["instance"].nunique()}
                approx = _best_in(h[~h["exact"].astype(bool)], target) or {}
                rows.append({"family": fam, "cost": cost, "size_class": cls, "sizes": sizes,
                             "target": target_label(target),
                             **{k: best.get(k, np.nan if k.endswith(("seconds", "peak")) else "")
                                for k in ("solver", "seconds", "rss_peak", "instances", "runner_up",
                                          "runner_up_seconds")},
                             "approximate": approx.get("solver", ""), "approximate_seconds": approx.get("seconds", np.nan),
                             "approximate_rss_peak": approx.get("rss_peak", np.nan)})
    cols = ["family", "cost", "size_class", "sizes", "instances", "target", "solver", "seconds", "rss_peak",
            "runner_up",
            "runner_up_seconds", "approximate", "approximate_seconds", "approximate_rss_peak"]
    return pd.DataFrame(rows, columns=cols)


def answer_table(table):
    """:func:`fastest_table` over the report's size classes, or over all sizes when none falls in them (``--quick``)."""
    fast = fastest_table(table)
    return fast if len(fast) else fastest_table(table, {"all sizes": (1, math.inf)})


def profiles(table, targets: Sequence[float] = TARGETS):
    """Dolan-Moré profiles over every instance, one per target: ``{label: DataFrame(solver, tau, rho)}``."""
    hits = hits_frame(table)
    out = {}
    for target in targets:
        times = time_to_target(hits, _target_value(target), error="error")
        out[target_label(target)] = performance_profile(times)
    return out


def _mem(b: float) -> str:
    if b is None or not np.isfinite(b):
        return "-"
    return f"{b / 2**20:.0f} MiB" if b < 2**30 else f"{b / 2**30:.2f} GiB"


def fastest_markdown(fast) -> str:
    """The one-table answer (:func:`answer_table`) as markdown: per family, cost and size, the fastest solver to each
    target."""
    rows = []
    fast = costed(fast)
    for (fam, cost, cls), g in fast.groupby(["family", "cost", "size_class"], sort=False):
        cells = []
        for target in ("1e-02", "1e-04", "exact"):
            r = g[g["target"] == target]
            if not len(r) or not r["solver"].iloc[0]:
                cells.append("none on every instance")
                continue
            r = r.iloc[0]
            cells.append(f"`{r['solver']}` {format_seconds(r['seconds'])}, {_mem(r['rss_peak'])}")
        a = g[g["target"] == "1e-02"]
        a = a.iloc[0] if len(a) else None
        cells.append(f"`{a['approximate']}` {format_seconds(a['approximate_seconds'])}"
                     if a is not None and a["approximate"] else "none on every instance")
        rows.append([fam, cost, f"{cls} ({g['sizes'].iloc[0]}, {int(g['instances'].iloc[0])} inst.)", *cells])
    if not rows:
        return "(No instance of this run falls in a size class.)"
    return md_table(["family", "cost", "size (n×m, instances)", "fastest to 1e-2", "fastest to 1e-4",
                     "fastest to exact", "fastest approximate solver to 1e-2"], rows, align="lllllll")


def _checks_md(table) -> str:
    t = table[table["status"].isin(TRANSPORT_OK)]
    ok = t["interval_ok"].dropna().astype(bool)
    bad = t[t["interval_ok"].eq(False)]
    ex = t[t["exact"] & (t["status"] == "optimal")]
    worst = float(ex["rel_error"].max()) if len(ex) else float("nan")
    lines = [f"- Certified intervals checked against W*: {int(ok.sum())} of {len(ok)} contain it"
             + (f"; **{len(bad)} do not** (largest excess {_excess(bad):.3g} relative)" if len(bad) else "") + ".",
             f"- Exact solvers' certified answers agree with W* to a relative {worst:.1e} at worst "
             f"({len(ex)} answers)." if len(ex) else "- No certified exact answer in this table."]
    counts = table["status"].value_counts().to_dict()
    lines.append("- Row statuses: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items(), key=lambda kv: -kv[1]))
                 + ".")
    return "\n".join(lines)


def _excess(bad) -> float:
    w = bad["w_star"].astype(float)
    return float(np.nanmax(np.maximum(bad["lower"] - w, w - bad["upper"]) / w.abs()))


def _profiles_md(profs) -> str:
    rows = []
    solvers = sorted({s for p in profs.values() for s in p["solver"]})
    for s in solvers:
        cells = []
        for lab, p in profs.items():
            g = p[p["solver"] == s]
            if not len(g) or not p.attrs.get("problems"):
                cells += ["-", "-"]
                continue
            at1 = float(g.loc[g["tau"] == g["tau"].min(), "rho"].iloc[0])
            cells += [f"{at1:.2f}", f"{float(g['rho'].max()):.2f}"]
        rows.append([f"`{s}`", *cells])
    header = ["solver"] + [f"{h} {lab}" for lab in profs for h in ("ρ(1)", "ρ(∞)")]
    note = ", ".join(f"{lab}: {p.attrs.get('problems', 0)} instances ({p.attrs.get('unsolved', 0)} reached by no solver)"
                     for lab, p in profs.items())
    return md_table(header, rows) + f"\n\nρ(1): share of instances on which the solver is fastest; ρ(∞): share it " \
                                     f"reaches at all. {note}."


def _slopes_section(table) -> str:
    ex = table[(table["role"] == "solver") & table["exact"] & (table["status"] == "optimal")].copy()
    if not len(ex):
        return "No exact solver was measured."
    ex["bench"] = "transport"
    rows = []
    for fam, g in ex.groupby("family", sort=False):
        sl = slopes_table(g, y="seconds")
        for _, r in sl.iterrows():
            if not r["n_sizes"] or r["n_sizes"] < 3:
                continue
            rows.append([fam, f"`{r['solver']}`", f"{r['slope']:.2f}", f"{int(r['size_min'])} … {int(r['size_max'])}",
                         int(r["n_sizes"]), f"{r['r2']:.3f}" if np.isfinite(r["r2"]) else "-"])
    if not rows:
        return "Fewer than three sizes per family and solver: no slope."
    return md_table(["family", "solver", "slope", "sizes (max(n, m))", "n", "r²"], rows, align="llrlrr")


def report_markdown(table, *, notes: str | None = None, figure_prefix: str = "") -> str:
    """The transport report (markdown): machine, the one-table answer, profiles, slopes, checks, figures, notes."""
    t = table.copy()
    first = t.iloc[0]
    fast = answer_table(t)
    runs = {f"run {k + 1}": g for k, (_, g) in enumerate(t.groupby("run_id", sort=False))}
    parts = [
        "# Transport solvers: accuracy against time", "",
        f"Measured {str(first['timestamp'])[:10]} ({len(runs)} run(s): "
        + ", ".join(f"`{rid}`" for rid in t["run_id"].unique()) + ").", "",
        machine_md(runs), "",
        "Each approximate solver is run once per point of its `sampling` schedule (ε relative to the cost scale × "
        "iteration budget); exact solvers are timed per instance (median of repeats). Relative error is "
        "|Ŵ − W*| / W* with W* the certified exact value of the instance. Timings come from one run on a shared "
        "machine and are not asserted anywhere; the table is `transport.parquet` / `.csv` (with supplementary runs "
        "under `runs/`: `transport_all.parquet` / `.csv`, a later run's rows replacing the main run's for the same "
        "solver and instance).", "",
        "## The answer: fastest solver per family and accuracy", "",
        "Size classes: *paper* = every in-loop W^k(t) captured from the paper's run (N = 1600 samples against "
        "t + 1 or, for `team`, a group's worth of robot points), clouds with n = m = 1600, DOTmark-style pairs at "
        "32² pixels (the real DOTmark files, `dotmark-files`, too); *1e4* = clouds with n = m = 10⁴, DOTmark pairs "
        "at 128² (≈ 1.6·10⁴ pixels). Each cost is its own row: `euclidean` (W1) and `sqeuclidean` (W2², the "
        "value of the squared-distance cost). "
        "A solver counts when it reaches the target on every instance of the cell; time "
        "is the median over instances of its cheapest run that does, memory the largest peak RSS of those runs "
        "(the whole child process, about 250 MiB of it Python, numpy, scipy and POT).", "",
        fastest_markdown(fast), "",
        "## Performance profiles (Dolan–Moré, over every instance)", "", _profiles_md(profiles(t)), "",
        "## Exact solvers: fitted slopes of time against size", "",
        "Least squares of log10(median time) on log10(max(n, m)), per family, over the sizes where the solver "
        "certified the optimum and no call timed out (at least three sizes).", "", _slopes_section(cost_panels(t)), "",
        "## Checks", "", _checks_md(t), "",
    ]
    for name, caption in (("transport_error_time.png", "relative error against time, per family"),
                          ("transport_profiles.png", "performance profiles"),
                          ("transport_time_size.png", "exact solvers: time against size")):
        parts += [f"![{caption}]({figure_prefix}{name})", ""]
    if notes:
        parts += ["## Observations (written by hand, from this run)", "", notes.strip(), ""]
    return "\n".join(parts)


def _figures(table, out: Path) -> dict[str, Path]:
    from ...plotting import plot_bench_panels, save_figure
    from .plots import plot_error_time, plot_profiles

    written = {}
    fig = plot_error_time(table)
    save_figure(fig, out / "transport_error_time.png")
    written["transport_error_time"] = out / "transport_error_time.png"
    fig = plot_profiles(profiles(table))
    save_figure(fig, out / "transport_profiles.png")
    written["transport_profiles"] = out / "transport_profiles.png"
    ex = table[(table["role"] == "solver") & table["exact"]].copy()
    if len(ex):
        ex["bench"] = "transport"
        fig = plot_bench_panels(ex, facet="family", xlabel="max(n, m)", ylabel="seconds per solve",
                                title="Exact transport solvers: time against size (fitted slope in legend)")
        save_figure(fig, out / "transport_time_size.png")
        written["transport_time_size"] = out / "transport_time_size.png"
    return written


def write_report(out_dir: str | os.PathLike, table=None, *, figures: bool = True, html: bool = True) -> dict[str, Path]:
    """Write the summaries, figures, ``report.md`` and ``report.html`` of the transport table in ``out_dir``.

    With ``table`` omitted it is read from ``out_dir`` with its supplementary
    runs (:func:`read_combined`); when there are any, the combined table is
    also written as ``transport_all.parquet`` / ``.csv``.
    """
    from ...io import write_atomic
    from .html_report import html_report

    out = Path(out_dir)
    written: dict[str, Path] = {}
    if table is None:
        table = read_combined(out)
        if table["run_id"].nunique() > 1:  # the combined table the report is made of, beside the main run's own
            written.update(write_table(table, out, "transport_all"))
    notes_path = out / "notes.md"
    notes = notes_path.read_text(encoding="utf-8") if notes_path.is_file() else None
    fast = answer_table(table)
    write_atomic(out / "transport_fastest.csv", lambda p: fast.to_csv(p, index=False))
    written["fastest"] = out / "transport_fastest.csv"
    if figures:
        written.update(_figures(cost_panels(table), out))  # (a family's W2² rows: their own panels)
    text = report_markdown(table, notes=notes)
    write_atomic(out / "report.md", lambda p: p.write_text(text, encoding="utf-8"))
    written["report"] = out / "report.md"
    if html:
        page = html_report(cost_panels(table), fast, profiles(table), notes=notes)
        write_atomic(out / "report.html", lambda p: p.write_text(page, encoding="utf-8"))
        written["html"] = out / "report.html"
    return written


def run_and_write(out_dir: str | os.PathLike, *, report: bool = True, **options: Any):
    """Run :func:`~otbench.bench.transport.bench.bench_transport` into ``out_dir`` (checkpointed) and write the report.

    Returns
    -------
    (DataFrame, dict of str to Path)
    """
    out = Path(out_dir)

    def checkpoint(frame) -> None:
        if len(frame):
            out.mkdir(parents=True, exist_ok=True)
            write_table(frame, out, "transport.partial")

    table = bench_transport(checkpoint=checkpoint, **options)  # (bad options raise before anything is written)
    out.mkdir(parents=True, exist_ok=True)
    written = write_table(table, out, "transport")
    for ext in ("parquet", "csv"):
        (out / f"transport.partial.{ext}").unlink(missing_ok=True)
    if report:
        written.update(write_report(out, table))
    return table, written
