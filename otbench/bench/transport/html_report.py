"""A self-contained, interactive HTML report of the transport bench (plotly, the library inlined: no CDN).

:func:`html_report` returns one HTML page holding the one-table answer, the
interactive figures (relative error against time per family, Dolan-Moré
profiles, exact solvers' time against size) and the hand-written notes. The
plotly.js bundle is inlined once in the page (``include_plotlyjs=True``), so it
opens without a network connection.
"""

from __future__ import annotations

import html
import math

import numpy as np

from ...provenance import provenance_text

__all__ = ["html_report", "figures"]

_FLOOR = 1e-16


def _error_time_figure(table):
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    from .hits import hits_frame

    hits = hits_frame(table)
    fams = list(dict.fromkeys(hits["family"])) or ["(no runs)"]
    ncols = min(3, len(fams))
    nrows = math.ceil(len(fams) / ncols)
    fig = make_subplots(rows=nrows, cols=ncols, subplot_titles=fams, horizontal_spacing=0.06, vertical_spacing=0.09)
    solvers = sorted(hits["solver"].unique())
    palette = _palette(solvers)
    params = table.drop_duplicates(["instance", "solver", "sample"]).set_index(["instance", "solver", "sample"])
    for k, fam in enumerate(fams):
        row, col = k // ncols + 1, k % ncols + 1
        h = hits[hits["family"] == fam]
        for s in solvers:
            g = h[h["solver"] == s].sort_values(["instance", "seconds"])
            if not len(g):
                continue
            text = [f"{s}<br>{i}<br>{params.loc[(i, s, j), 'params'] if (i, s, j) in params.index else ''}"
                    for i, j in zip(g["instance"], g["sample"])]
            fig.add_trace(go.Scatter(
                x=g["seconds"], y=np.maximum(g["rel_error"].astype(float), _FLOOR), mode="markers", name=s,
                legendgroup=s, showlegend=k == 0, marker={"color": palette[s], "size": 6}, text=text,
                hovertemplate="%{text}<br>%{x:.3g} s, rel. error %{y:.2e}<extra></extra>"), row=row, col=col)
        fig.update_xaxes(type="log", title_text="seconds", row=row, col=col)
        fig.update_yaxes(type="log", title_text="|Ŵ−W*|/W*", row=row, col=col)
    fig.update_layout(height=330 * nrows + 80, title="Accuracy against time (click a legend entry to hide a solver)")
    return fig


def _profiles_figure(profs):
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    labels = list(profs) or ["(none)"]
    fig = make_subplots(rows=1, cols=len(labels), subplot_titles=[f"target {lab}" for lab in labels])
    solvers = sorted({s for p in profs.values() for s in p["solver"]})
    palette = _palette(solvers)
    for k, lab in enumerate(labels):
        p = profs.get(lab)
        if p is None or not len(p):
            continue
        for s, g in p.groupby("solver"):
            fig.add_trace(go.Scatter(x=g["tau"], y=g["rho"], mode="lines", line={"shape": "hv", "color": palette[s]},
                                     name=s, legendgroup=s, showlegend=k == 0), row=1, col=k + 1)
        fig.update_xaxes(type="log", title_text="τ", row=1, col=k + 1)
        fig.update_yaxes(range=[-0.02, 1.02], row=1, col=k + 1)
    fig.update_layout(height=380, title="Dolan–Moré performance profiles: fraction of instances within τ × the best")
    return fig


def _time_size_figure(table):
    import plotly.graph_objects as go

    ex = table[(table["role"] == "solver") & table["exact"] & (table["status"] == "optimal")]
    fig = go.Figure()
    solvers = sorted(ex["solver"].unique())
    palette = _palette(solvers)
    for (s, fam), g in ex.groupby(["solver", "family"]):
        med = g.groupby("size")["seconds"].median().sort_index()
        fig.add_trace(go.Scatter(x=med.index, y=med.to_numpy(), mode="lines+markers", name=f"{s} · {fam}",
                                 line={"color": palette[s]}))
    fig.update_xaxes(type="log", title_text="max(n, m)")
    fig.update_yaxes(type="log", title_text="median seconds")
    fig.update_layout(height=450, title="Exact solvers: time against size, per family")
    return fig


def _palette(names):
    import plotly.express as px

    cols = px.colors.qualitative.D3 + px.colors.qualitative.Set2
    return {n: cols[i % len(cols)] for i, n in enumerate(sorted(names))}


def figures(table, profiles):
    """The three plotly figures of the report (error-time, the ``profiles`` frame, time-size)."""
    return [_error_time_figure(table), _profiles_figure(profiles), _time_size_figure(table)]


def _table_html(fast) -> str:
    from ..tables import format_seconds

    head = "<tr><th>family</th><th>cost</th>" \
           "<th>size</th><th>target</th><th>fastest</th><th>time</th><th>peak RSS</th>" \
           "<th>runner-up</th><th>fastest approximate</th><th>its time</th></tr>"
    body = []
    for _, r in fast.iterrows():
        mem = r["rss_peak"]
        mem = f"{mem / 2**20:.0f} MiB" if isinstance(mem, float) and np.isfinite(mem) else "-"
        body.append("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in (
            r["family"], r.get("cost", "euclidean"),
            f"{r['size_class']} ({r['sizes']})", r["target"], r["solver"] or "none on every instance",
            format_seconds(r["seconds"]), mem, r["runner_up"] or "-", r["approximate"] or "none on every instance",
            format_seconds(r["approximate_seconds"]))) + "</tr>")
    return f'<table id="fastest">{head}{"".join(body)}</table>'


def html_report(table, fastest, profiles, *, notes: str | None = None,
                title: str = "otbench: transport solvers") -> str:
    """The whole report as one self-contained HTML page (plotly.js inlined once).

    ``fastest`` and ``profiles`` are :func:`otbench.bench.transport.report.answer_table`
    and :func:`~otbench.bench.transport.report.profiles` of ``table``: this module only
    renders what the report computed.
    """
    first = table.iloc[0]
    parts = []
    for k, fig in enumerate(figures(table, profiles)):
        parts.append(fig.to_html(full_html=False, include_plotlyjs=k == 0, div_id=f"fig{k}",
                                 config={"responsive": True}))
    machine = html.escape(f"{first['cpu']}, affinity CPU {first['cpu_affinity']}, Python {first['python']}, "
                          f"POT {first['pot']}, numpy {first['numpy']}, {provenance_text(first)}; "
                          f"run {first['run_id']} at {first['timestamp']}; command: {first['command']}")
    notes_html = f"<h2>Notes</h2><pre>{html.escape(notes)}</pre>" if notes else ""
    style = ("body{font-family:sans-serif;margin:1.5em;max-width:1500px}table{border-collapse:collapse}"
             "td,th{border:1px solid #bbb;padding:2px 6px;font-size:13px}pre{white-space:pre-wrap}")
    return (f'<!DOCTYPE html><html><head><meta charset="utf-8"><title>{html.escape(title)}</title>'
            f"<style>{style}</style></head><body><h1>{html.escape(title)}</h1><p>{machine}</p>"
            f"<h2>Fastest solver per family, size and accuracy</h2>{_table_html(fastest)}"
            f"<h2>Figures</h2>{''.join(parts)}{notes_html}</body></html>")
