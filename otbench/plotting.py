"""Figures: the paper's Fig. 5 and the distribution of T over seeds.

Every function takes results or tables and returns a matplotlib ``Figure``;
saving is the caller's (or :func:`save_figure`'s) business.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

import numpy as np

from .result import ExplorationResult

__all__ = [
    "AGENT_COLOURS", "default_snapshots", "figure_paper", "plot_T_distribution", "plot_bound_records", "save_figure",
]

#: The paper's colours: agent 0 (start (1000, 200)) is red, 1 blue, 2 black.
AGENT_COLOURS = ("tab:red", "tab:blue", "black", "tab:purple", "tab:orange", "tab:cyan", "tab:brown", "tab:olive")

PAPER_SNAPSHOTS = (0, 600, 800, 1000)


def _pyplot():
    import matplotlib

    if not os.environ.get("MPLBACKEND"):
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def default_snapshots(T: int) -> tuple[int, ...]:
    """The paper's snapshot steps (0, 600, 800, 1000, T) when they fit, else five evenly spaced steps."""
    if T > PAPER_SNAPSHOTS[-1]:
        return (*PAPER_SNAPSHOTS, T)
    return tuple(sorted({int(round(f * T)) for f in (0, 0.25, 0.5, 0.75, 1.0)}))


def _colour(k: int) -> str:
    return AGENT_COLOURS[k % len(AGENT_COLOURS)]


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
        Steps to draw (default :func:`default_snapshots`); each is clipped to ``[0, T]``.
    agent : int
        Whose ``W_UB`` curve to draw (the paper shows the red agent, 0).

    Returns
    -------
    matplotlib.figure.Figure
        Samples still holding weight in green, depleted (in some agent's view)
        in grey, each agent's path up to the step in its colour with its start
        as a cross; the last panel is ``W_UB^agent(t)`` with that agent's
        contact events marked.
    """
    plt = _pyplot()
    sc = result.scenario
    if not 0 <= agent < sc.n_agents:
        raise ValueError(f"agent must be in [0, {sc.n_agents - 1}], got {agent}")
    steps = default_snapshots(result.T) if snapshots is None else tuple(int(s) for s in snapshots)
    steps = tuple(min(max(s, 0), result.T) for s in steps)
    n_panels = len(steps) + 1
    ncols = 3
    nrows = math.ceil(n_panels / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 4.6 * nrows), squeeze=False)
    axes = axes.ravel()
    Y = result.samples
    dep = result.depleted_at
    paths = [result.positions(k) for k in range(sc.n_agents)]
    for ax, s in zip(axes, steps):
        grey = (dep >= 0) & (dep <= s)
        ax.scatter(Y[~grey, 0], Y[~grey, 1], s=3, c="tab:green", linewidths=0)
        ax.scatter(Y[grey, 0], Y[grey, 1], s=3, c="0.75", linewidths=0)
        for k, p in enumerate(paths):
            upto = p[: s + 1]
            ax.plot(upto[:, 0], upto[:, 1], "-", color=_colour(k), lw=0.8)
            ax.plot(*p[0], "x", color=_colour(k), ms=8, mew=2)
            ax.plot(*upto[-1], "o", color=_colour(k), ms=4)
        ax.set_xlim(0, sc.domain[0])
        ax.set_ylim(0, sc.domain[1])
        ax.set_aspect("equal")
        ax.set_title(f"t = {s}")
        ax.tick_params(labelsize=7)
    ax = axes[len(steps)]
    t, w = result.w_ub(agent)
    ax.plot(t, w, color=_colour(agent), lw=1.2)
    for s in sorted({e.step for e in result.contacts if agent in e.members and len(e.members) > 1}):
        ax.axvline(s, color="0.85", lw=0.5, zorder=0)
    ax.set_yscale("log")
    ax.set_xlabel("t")
    ax.set_ylabel(r"$W_{UB}$ (mass $\times$ distance)")
    ax.set_title(f"$W_{{UB}}$ of agent {agent}: final {w[-1]:.4g}")
    for extra in axes[n_panels:]:
        extra.set_visible(False)
    fig.suptitle(
        f"{sc.n_agents} agents, M = {sc.M}, N = {sc.N}, h = {sc.h}, r_comm = {sc.r_comm:g}, seed = {sc.seed}: "
        f"T = {result.T}",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def plot_T_distribution(T_values: Sequence[int], *, M: int, n_agents: int, paper_T: int | None = 1092, ax=None):
    """Histogram of the exploration time ``T`` over runs, with the bounds ``M/n_a`` and ``M`` marked.

    Returns the matplotlib ``Figure``.
    """
    plt = _pyplot()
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
    """Save ``fig`` to ``path`` atomically and close it."""
    from .io import write_atomic

    plt = _pyplot()
    fmt = os.path.splitext(str(path))[1].lstrip(".") or "png"
    write_atomic(path, lambda p: fig.savefig(p, dpi=dpi, format=fmt))
    plt.close(fig)


def plot_bound_records(records, *, title: str = ""):
    """``W^k(t)`` and ``W_UB^k(t)`` against ``t`` for each agent of one instance.

    Parameters
    ----------
    records : DataFrame
        :meth:`otbench.bound.BoundObserver.frame` output.

    Returns
    -------
    matplotlib.figure.Figure
        Solid lines: ``W_UB``; dots: the exact ``W``; violations ringed in red.
    """
    plt = _pyplot()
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
