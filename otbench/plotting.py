"""Figures: the paper's Fig. 5, the distribution of T over seeds, and solver timings.

Every function takes results or tables and returns a matplotlib ``Figure``;
saving is the caller's (or :func:`save_figure`'s) business.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence

import numpy as np

from .errors import InputError
from .result import ExplorationResult

__all__ = [
    "AGENT_COLOURS", "default_snapshots", "figure_paper", "render_png", "plot_T_distribution", "plot_bound_records", "save_figure",
    "plot_bench_times", "plot_bench_panels", "bench_colours", "pyplot_module",
]

#: The paper's colours: agent 0 (start (1000, 200)) is red, 1 blue, 2 black; ten in all (agent k takes
#: colour k mod 10).
AGENT_COLOURS = ("tab:red", "tab:blue", "black", "tab:purple", "tab:orange", "tab:cyan", "tab:brown", "tab:olive",
                 "tab:pink", "navy")

PAPER_SNAPSHOTS = (0, 600, 800, 1000)


def pyplot_module():
    """``matplotlib.pyplot``, on the Agg backend unless ``MPLBACKEND`` names another.

    Returns
    -------
    module
    """
    import matplotlib

    if not os.environ.get("MPLBACKEND"):
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _figure(figsize):
    """A figure on the Agg canvas without importing pyplot (half the import time of the command)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def default_snapshots(T: int) -> tuple[int, ...]:
    """The paper's snapshot steps (0, 600, 800, 1000, T) when they fit, else five evenly spaced steps."""
    if T > PAPER_SNAPSHOTS[-1]:
        return (*PAPER_SNAPSHOTS, T)
    return tuple(sorted({int(round(f * T)) for f in (0, 0.25, 0.5, 0.75, 1.0)}))


def _colour(k: int) -> str:
    return AGENT_COLOURS[k % len(AGENT_COLOURS)]


def _grid(n_panels: int) -> tuple[int, int]:
    """Rows and columns for ``n_panels`` panels: at most three a row, at most one cell left over."""
    ncols = n_panels if n_panels <= 3 else (2 if n_panels == 4 else 3)
    return math.ceil(n_panels / ncols), ncols


def _snapshot_panel(ax, result: ExplorationResult, s: int, paths, asked: int) -> None:
    sc = result.scenario
    Y, dep = result.samples, result.depleted_at
    grey = (dep >= 0) & (dep <= s)
    ms = 4 if len(Y) <= 5000 else 1
    ax.scatter(Y[~grey, 0], Y[~grey, 1], s=ms, c="tab:green", linewidths=0)
    ax.scatter(Y[grey, 0], Y[grey, 1], s=ms, c="0.78", linewidths=0)
    from matplotlib.collections import LineCollection

    # one artist each for all the paths, the starts and the positions (fewer artists: less to build and draw)
    colours = [_colour(k) for k in range(len(paths))]
    ax.add_collection(LineCollection([p[: s + 1] for p in paths], colors=colours, linewidths=0.7, alpha=0.8))
    ax.scatter([p[0, 0] for p in paths], [p[0, 1] for p in paths], marker="x", s=81, c=colours, linewidths=2.2,
               zorder=4)
    ends = [p[: s + 1][-1] for p in paths]
    ax.scatter([e[0] for e in ends], [e[1] for e in ends], marker="o", s=81, c=colours, edgecolors="white",
               linewidths=1.6, zorder=5)
    ax.set_xlim(0, sc.domain[0])
    ax.set_ylim(0, sc.domain[1])
    ax.set_aspect("equal")
    ax.set_title(f"t = {s}" + ("" if asked == s else f" (= T; {asked} asked)"), fontsize=11, y=1.0, pad=4)
    ax.set_xlabel("x (domain units)", fontsize=9)
    ax.set_ylabel("y (domain units)", fontsize=9)
    from matplotlib.ticker import MaxNLocator

    for axis in (ax.xaxis, ax.yaxis):  # few tick labels: readable at this size, and text is most of the drawing
        axis.set_major_locator(MaxNLocator(nbins=4, steps=[1, 2, 2.5, 5, 10]))
    ax.tick_params(labelsize=8)


def _bound_panel(ax, result: ExplorationResult, agent: int) -> None:
    t, w = result.w_ub(agent)
    final = result.final_w_ub()[agent]  # W_UB at T (a merge after the agent's last step can lower it)
    ax.plot(t, w, color=_colour(agent), lw=1.4)
    if final != w[-1] or t[-1] != result.T:
        ax.plot([t[-1], result.T], [w[-1], final], ":", color=_colour(agent), lw=1.0)
        ax.plot([result.T], [final], "o", color=_colour(agent), ms=3)
    spans = _runs(sorted({e.step for e in result.contacts if agent in e.members and len(e.members) > 1}))
    if spans:  # one collection of merged bands, not one patch per step (211 patches took 0.17 s)
        ax.broken_barh([(a - 0.5, b - a + 1) for a, b in spans], (0, 1), transform=ax.get_xaxis_transform(),
                       color="0.8", lw=0, zorder=0)
    ax.set_yscale("log")
    _plain_log_labels(ax)
    ax.set_xlim(0, max(result.T, 1))
    ax.set_xlabel("time step t", fontsize=9)
    ax.set_ylabel("W_UB (mass \u00d7 domain units, log scale)", fontsize=9)
    ax.set_title(f"bound W_UB of agent {agent}: {final:.4g} at T = {result.T}", fontsize=11, y=1.0, pad=4)
    ax.tick_params(labelsize=8)
    ax.grid(True, which="major", alpha=0.3)


def _runs(steps: Sequence[int]) -> list[tuple[int, int]]:
    """Sorted steps as maximal runs of consecutive steps ``(first, last)``."""
    runs: list[list[int]] = []
    for s in steps:
        if runs and s == runs[-1][1] + 1:
            runs[-1][1] = s
        else:
            runs.append([s, s])
    return [(a, b) for a, b in runs]


def _plain_log_labels(ax) -> None:
    """Log-axis tick labels as plain numbers (no mathtext: clearer, and drawn in a fraction of the time)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter, NullLocator

    ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.yaxis.set_minor_locator(NullLocator())  # (the labelled 1-2-5 ticks and their grid are enough)


def _legend_handles(result: ExplorationResult, agent: int) -> list:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    n = result.scenario.n_agents
    h = [Line2D([], [], ls="", marker="o", ms=6, color="tab:green", label="sample point with weight left"),
         Line2D([], [], ls="", marker="o", ms=6, color="0.78", label="sample point depleted (in some agent's view)")]
    nc = len(AGENT_COLOURS)
    for k in range(min(n, nc)):
        more = f" (and agents {k + nc}, {k + 2 * nc}, ...)" if n > k + nc else ""
        h.append(Line2D([], [], color=_colour(k), lw=1.2, label=f"agent {k}{more}: path so far"))
    h += [Line2D([], [], ls="", marker="x", ms=8, mew=2, color="0.3", label="start"),
          Line2D([], [], ls="", marker="o", ms=8, mec="white", mew=1.4, color="0.3", label="position at t"),
          Patch(color="0.8", label=f"step where agent {agent} exchanged views (W_UB panel)")]
    return h


def _caption(result: ExplorationResult) -> str:
    sc = result.scenario
    if sc.samples_file:
        source = f"samples from file {os.path.basename(sc.samples_file)}"
    else:
        source = f"samples drawn from the mixture with seed {sc.seed}"
    r = "inf (contact everywhere)" if math.isinf(sc.r_comm) else f"{sc.r_comm:g} domain units"
    return (f"{sc.n_agents} agents, M = {sc.M} robot points each, N = {sc.N} sample points ({source}), h = {sc.h}, "
            f"r_comm = {r}; run finished at T = {result.T} steps ({result.status})")


def figure_paper(
    result: ExplorationResult,
    *,
    snapshots: Sequence[int] | None = None,
    agent: int = 0,
):
    """Fig. 5 of the paper: snapshots of the exploration and one agent's ``W_UB``.

    Parameters
    ----------
    result : ExplorationResult
        A finished run.
    snapshots : sequence of int, optional
        Steps to draw (default :func:`default_snapshots`); a step beyond ``T``
        is drawn at ``T`` (its title says so), repeats are drawn once.
    agent : int
        Whose ``W_UB`` curve to draw (the paper shows the red agent, 0).

    Returns
    -------
    matplotlib.figure.Figure
        Samples still holding weight in green, depleted (in some agent's view)
        in grey, each agent's path up to the step in its colour, its start as
        a cross and its position at the step as a large ringed dot; the last
        panel is ``W_UB^agent(t)`` (mass x domain units, log scale) with the
        steps where that agent exchanged views shaded grey. A legend and a
        caption line (agents, sizes, where the samples came from, ``h``,
        ``r_comm``, ``T``) make it readable on its own. The figure is on the
        Agg canvas, not registered with pyplot.
    """
    sc = result.scenario
    if not 0 <= agent < sc.n_agents:
        raise InputError(f"agent must be in [0, {sc.n_agents - 1}], got {agent}")
    asked = default_snapshots(result.T) if snapshots is None else tuple(int(s) for s in snapshots)
    pairs = list(dict.fromkeys((min(max(s, 0), result.T), s) for s in asked))
    pairs = [p for i, p in enumerate(pairs) if p[0] not in {q[0] for q in pairs[:i]}]
    n_panels = len(pairs) + 1
    nrows, ncols = _grid(n_panels)
    spare = nrows * ncols > n_panels
    legend_h = 0.0 if spare else 0.9
    fig = _figure((4.3 * ncols, 4.6 * nrows + 0.5 + legend_h))
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    paths = [result.positions(k) for k in range(sc.n_agents)]
    for ax, (s, a) in zip(axes, pairs):
        _snapshot_panel(ax, result, s, paths, a)
    _bound_panel(axes[len(pairs)], result, agent)
    height = fig.get_figheight()
    fig.subplots_adjust(left=0.07 if ncols > 1 else 0.16, right=0.97, top=1 - 0.75 / height,
                        bottom=(legend_h + 0.55) / height, wspace=0.32, hspace=0.3)
    handles = _legend_handles(result, agent)
    if spare:
        for extra in axes[n_panels + 1:]:
            extra.set_visible(False)
        axes[n_panels].axis("off")
        axes[n_panels].legend(handles=handles, loc="center", fontsize=9, frameon=False)
    else:
        fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=9, frameon=False,
                   bbox_to_anchor=(0.5, 0.0))
    fig.suptitle(f"Decentralized exploration by optimal transport: T = {result.T}", fontsize=12,
                 y=1 - 0.12 / height)
    fig.text(0.5, 1 - 0.42 / height, _caption(result), ha="center", va="center", fontsize=9)
    return fig


def render_png(fig, path: str | os.PathLike, dpi: int = 110) -> None:
    """Write ``fig`` as a PNG at ``path`` (fast zlib level: a third of the default's time, a slightly larger file)."""
    fig.savefig(path, dpi=dpi, format="png", pil_kwargs={"compress_level": 1})


def plot_T_distribution(T_values: Sequence[int], *, M: int, n_agents: int, paper_T: int | None = 1092, ax=None):
    """Histogram of the exploration time ``T`` over runs, with the bounds ``M/n_a`` and ``M`` marked.

    Returns the matplotlib ``Figure``.
    """
    plt = pyplot_module()
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 3.6))
    else:
        fig = ax.figure
    T_values = np.asarray(T_values)
    lo, hi = math.ceil(M / n_agents), M
    bins = np.linspace(lo, hi, 41)
    ax.hist(T_values, bins=bins, color="tab:blue", alpha=0.8, label=f"{len(T_values)} runs")
    ax.axvline(lo, color="k", ls="--", lw=1, label=f"M/n_a = {lo}")
    ax.axvline(hi, color="k", ls=":", lw=1, label=f"M = {hi}")
    if paper_T is not None:
        ax.axvline(paper_T, color="tab:red", lw=1.5, label=f"paper: T = {paper_T}")
    ax.set_xlabel("exploration time T (steps)")
    ax.set_ylabel("runs")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def save_figure(fig, path: str | os.PathLike, dpi: int = 130) -> None:
    """Save ``fig`` to ``path`` atomically (permissions from the umask) and close it."""
    import sys

    from .io import write_atomic

    fmt = os.path.splitext(str(path))[1].lstrip(".") or "png"
    write_atomic(path, lambda p: fig.savefig(p, dpi=dpi, format=fmt))
    if "matplotlib.pyplot" in sys.modules:  # a figure made without pyplot needs no closing
        sys.modules["matplotlib.pyplot"].close(fig)


def plot_bound_records(records, *, title: str = ""):
    """``W^k(t)`` and ``W_UB^k(t)`` against ``t`` for each agent of one instance.

    Parameters
    ----------
    records : DataFrame
        :meth:`otbench.bound.observer.BoundObserver.frame` output.

    Returns
    -------
    matplotlib.figure.Figure
        Solid lines: ``W_UB``; dots: the exact ``W``; violations ringed in red.
    """
    plt = pyplot_module()
    fig, ax = plt.subplots(figsize=(7, 3.8))
    for k, g in records.groupby("agent"):
        ax.plot(g["step"], g["w_ub"], "-", color=_colour(int(k)), lw=1.2, label=f"$W_{{UB}}$ agent {k}")
        ax.plot(g["step"], g["w"], ".", color=_colour(int(k)), ms=3, label=f"$W$ agent {k}")
    bad = records[records["violation"]]
    if len(bad):
        ax.plot(bad["step"], bad["w"], "o", mfc="none", mec="red", ms=7, label=f"violations ({len(bad)})")
    ax.set_xlabel("t")
    ax.set_ylabel("mass x distance")
    values = np.concatenate([records["w"].to_numpy(), records["w_ub"].to_numpy()])
    if len(values) and values.min() > 0:
        ax.set_yscale("log")
    else:  # W is 0 where the trajectory matches its share exactly
        ax.set_yscale("symlog", linthresh=max(1e-6, float(np.percentile(values[values > 0], 5))) if (values > 0).any() else 1e-3)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig


# ---------------------------------------------------------------------------
# Solver timing reports (otbench.bench tables)

_FAILED = ("failed", "infeasible", "solver_failed")


def bench_colours(names: Sequence[str]) -> dict[str, object]:
    """One fixed colour per name (sorted), the same in every figure of a table.

    Parameters
    ----------
    names : sequence of str
        Solver (or other line) names.

    Returns
    -------
    dict of str to colour
        From ``tab10`` (up to ten names) or ``tab20``.
    """
    plt = pyplot_module()
    cmap = plt.get_cmap("tab10" if len(names) <= 10 else "tab20")
    return {n: cmap(i % cmap.N) for i, n in enumerate(sorted(names))}


def _median_band(ax, ok, x: str, y: str, colour, label: str) -> None:
    """Draw the median of the measured rows at each size, shaded from the fastest to the slowest call."""
    stats = ok.groupby(x)[y].agg(["median", "min", "max"]).sort_index()
    ax.plot(stats.index, stats["median"], "o-", color=colour, ms=4, lw=1.4, label=label)
    ax.fill_between(stats.index, stats["min"], stats["max"], color=colour, alpha=0.15, lw=0)


def _timeout_marks(ax, timeout_sizes: list, colour, limit: float, timeout_y, dodge: dict, label) -> None:
    """Draw an open triangle at the time limit (or ``timeout_y``) at each size where a call timed out."""
    xs = []
    for size in timeout_sizes:
        if isinstance(timeout_y, Mapping) and size not in timeout_y:
            continue
        k = dodge.get(size, 0)
        dodge[size] = k + 1
        xs.append(size * 1.03 ** ((k + 1) // 2 * (1 if k % 2 else -1)))
    ys = [timeout_y[s] if isinstance(timeout_y, Mapping) else (limit if timeout_y is None else timeout_y)
          for s in timeout_sizes if not isinstance(timeout_y, Mapping) or s in timeout_y]
    ax.plot(xs, ys, "^", mfc="none", mec=colour, ms=8, mew=1.5, label=label)


def _failed_marks(ax, g, ok, timeout_sizes: list, x: str, y: str, colour) -> bool:
    """Draw a cross at the median time of each size where every call failed; whether any was drawn."""
    failed = g[g["status"].isin(_FAILED)]
    only_failed = [s for s in sorted(set(failed[x])) if s not in set(ok[x]) and s not in timeout_sizes]
    if only_failed:
        med = failed[failed[x].isin(only_failed)].groupby(x)[y].median()
        med = med[np.isfinite(med.astype(float))]
        if len(med):
            ax.plot(med.index, med.to_numpy(), "x", color=colour, ms=8, mew=2)
            return True
    return False


def _bench_line(ax, g, name: str, colour, *, x: str, y: str, slope: float, limit: float, timeout_y,
                dodge: dict) -> tuple[bool, bool]:
    """Draw one line's rows (median and band, timeouts, all-failed sizes); whether timeouts, failures were drawn."""
    from .bench.harness import OK_STATUSES

    ok = g[g["status"].isin(OK_STATUSES) & np.isfinite(g[y].astype(float))]
    timeout_sizes = sorted(set(g.loc[g["status"] == "timeout", x]))
    if len(ok):
        _median_band(ax, ok, x, y, colour, f"{name} (slope {slope:.2f})" if np.isfinite(slope) else f"{name}")
    timed_out = bool(timeout_sizes and np.isfinite(limit))
    if timed_out:
        _timeout_marks(ax, timeout_sizes, colour, limit, timeout_y, dodge, None if len(ok) else f"{name}")
    return timed_out, _failed_marks(ax, g, ok, timeout_sizes, x, y, colour)


def _bench_axes(ax, *, x: str, xlabel: str | None, ylabel: str, title: str, n_lines: int, limit: float, timeout_y,
                shown_timeout: bool, shown_failed: bool) -> None:
    """Log-log axes with labels, grid, title and a legend (with the timeout and failure markers when drawn)."""
    if shown_timeout:
        where = f"limit {limit:g} s" if timeout_y is None else "a lower bound"
        ax.plot([], [], "^", mfc="none", mec="0.4", ms=8, label=f"timed out (at {where})")
    if shown_failed:
        ax.plot([], [], "x", color="0.4", ms=8, mew=2, label="every call failed")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.25)
    ax.set_xlabel(xlabel or x)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=10)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="upper left", ncol=1 if n_lines <= 6 else 2)


def plot_bench_times(table, *, x: str = "size", y: str = "seconds", by: str = "solver", slopes=None, ax=None,
                     title: str = "", xlabel: str | None = None, ylabel: str = "seconds per call",
                     colours: dict | None = None, timeout_y=None):
    """Time against size on log-log axes, one line per solver, with the fitted slope in the legend.

    Parameters
    ----------
    table : DataFrame
        A table of :mod:`otbench.bench` (one bench).
    x, y : str
        Size and time columns.
    by : str
        The column naming the lines (default ``solver``).
    slopes : DataFrame, optional
        :func:`otbench.bench.fit_slopes` output for the same grouping
        (computed over every measured size when omitted).
    ax : matplotlib Axes, optional
        Draw there (else a new figure).
    title, xlabel, ylabel : str
    colours : dict, optional
        Colour per line name.
    timeout_y : float or mapping of size to float, optional
        Where to draw a timeout (default: the table's ``time_limit``); a
        mapping gives a lower bound per size, e.g. the limit divided by the
        agent-steps of a run when ``y`` is the time per agent-step.

    Returns
    -------
    matplotlib.figure.Figure
        Lines through the median of the measured rows at each size, shaded
        from the fastest to the slowest call; a size where a call timed out is
        an open triangle at the time limit (the time is only known to exceed
        it); a size where every call failed is a cross at their median time.
    """
    from .bench.slopes import fit_slopes

    plt = pyplot_module()
    if ax is None:
        fig, ax = plt.subplots(figsize=(7.5, 4.8))
    else:
        fig = ax.figure
    if slopes is None:
        slopes = fit_slopes(table, by=by, x=x, y=y)
    slope_of = {r[by]: r["slope"] for _, r in slopes.iterrows()} if len(slopes) else {}
    names = sorted(table[by].unique())
    colours = colours or bench_colours(names)
    limit = float(table["time_limit"].max()) if "time_limit" in table and len(table) else float("nan")
    shown_timeout = shown_failed = False
    dodge = {}  # timeouts of several solvers at one size: spread the triangles a little
    for name in names:
        timed_out, failed = _bench_line(ax, table[table[by] == name], name, colours.get(name, "k"), x=x, y=y,
                                        slope=slope_of.get(name, float("nan")), limit=limit, timeout_y=timeout_y,
                                        dodge=dodge)
        shown_timeout, shown_failed = shown_timeout or timed_out, shown_failed or failed
    _bench_axes(ax, x=x, xlabel=xlabel, ylabel=ylabel, title=title, n_lines=len(names), limit=limit,
                timeout_y=timeout_y, shown_timeout=shown_timeout, shown_failed=shown_failed)
    fig.tight_layout()
    return fig


def plot_bench_panels(
    table,
    *,
    facet: str = "instance",
    x: str = "size",
    y: str = "seconds",
    by: str = "solver",
    ncols: int = 2,
    xlabel: str | None = None,
    ylabel: str = "seconds per call",
    title: str = "",
):
    """:func:`plot_bench_times` once per value of ``facet`` (e.g. per instance kind), on shared axes.

    The slope in each panel's legend is fitted on that panel's rows.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from .bench.slopes import fit_slopes

    plt = pyplot_module()
    values = list(dict.fromkeys(table[facet]))
    nrows = math.ceil(len(values) / ncols) or 1
    fig, axes = plt.subplots(nrows, ncols, figsize=(6.2 * ncols, 4.3 * nrows), squeeze=False, sharex=True, sharey=True)
    colours = bench_colours(sorted(table[by].unique()))
    for ax, v in zip(axes.ravel(), values):
        sub = table[table[facet] == v]
        plot_bench_times(sub, x=x, y=y, by=by, slopes=fit_slopes(sub, by=by, x=x, y=y), ax=ax,
                         title=f"{facet} = {v}", xlabel=xlabel, ylabel=ylabel, colours=colours)
    for extra in axes.ravel()[len(values):]:
        extra.set_visible(False)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return fig


def plot_bound_trace(frame, *, title: str = ""):
    """Theorem 1 at every step: per agent ``W_UB`` and the literal ``W``; the team's ``W`` and its bound.

    ``frame`` is :attr:`otbench.bound.trace.BoundTrace.frame`. The true W is
    drawn as its certified interval (a line where the interval is narrow);
    steps with a merge (contact) are marked along the bottom of each panel.
    Returns a matplotlib ``Figure`` (Agg canvas, no pyplot).
    """
    agents = sorted(int(a) for a in frame["agent"].unique() if a >= 0)
    team = frame[frame["agent"] < 0]
    panels = len(agents) + (1 if len(team) else 0)
    fig = _figure((6.4, 2.3 * max(1, panels)))
    axes = [fig.add_subplot(max(1, panels), 1, i + 1) for i in range(max(1, panels))]
    for ax, k in zip(axes, agents):
        g = frame[frame["agent"] == k].sort_values("step")
        _trace_panel(ax, g, _colour(k), f"agent {k}: W_UB (eq. 7)", f"agent {k}: literal W (Assumption 1)")
        viol = g[g["violation"]]
        if len(viol):
            ax.set_title(f"agent {k}: W_UB fails at {len(viol)} of {len(g)} steps (from t = {int(viol['step'].min())})",
                         fontsize=8)
    if len(team):
        ax = axes[len(agents)]
        for reading, colour, w_colour in (("assumption1", "tab:purple", "plum"), ("empirical", "tab:brown", "tan")):
            g = team[team["reading"] == reading].sort_values("step")
            if len(g):
                _trace_panel(ax, g, colour, f"team bound ({reading})", f"team W ({reading})", w_colour,
                             marks=reading == "empirical" or "empirical" not in set(team["reading"]))
    for ax in axes:
        ax.set_yscale("log")
        ax.set_ylabel("mass x distance", fontsize=8)
        ax.legend(fontsize=7, loc="lower left", framealpha=0.7)
        ax.tick_params(labelsize=7)
    axes[-1].set_xlabel("step t", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def _trace_panel(ax, g, colour, bound_label, w_label, w_colour="tab:gray", marks=True) -> None:
    steps = g["step"].to_numpy()
    ax.plot(steps, g["bound"], color=colour, lw=1.2, label=bound_label)
    ax.plot(steps, g["w"], color=w_colour, lw=1.0, ls="--", label=w_label)
    ax.fill_between(steps, g["w_lower"], g["w_upper"], color="0.6", alpha=0.4, lw=0)
    contact = steps[g["contact"].to_numpy(bool)]
    if marks and len(contact):
        ax.plot(contact, np.full(len(contact), 0.02), transform=ax.get_xaxis_transform(), ls="none",
                marker="|", color="tab:red", ms=4, label="contact (merge)")
