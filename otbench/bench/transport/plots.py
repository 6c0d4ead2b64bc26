"""Matplotlib figures of the transport bench (error against time, performance profiles)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ERROR_FLOOR", "plot_error_time", "plot_profiles"]

#: Relative errors below this are drawn at it (a log axis has no 0).
ERROR_FLOOR = 1e-16


def _colours(names):
    from ...plotting import bench_colours

    return bench_colours(sorted(names))


def plot_error_time(table, *, ncols: int = 3):
    """Relative error against time, one panel per family, every measured run of every solver.

    Runs of one solver on one instance at one ε are joined in budget order
    (benchopt's convergence curves); exact solvers are single points. Errors
    below :data:`ERROR_FLOOR` (exact answers) are drawn at the floor.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ...plotting import pyplot_module
    from .hits import hits_frame

    plt = pyplot_module()
    hits = hits_frame(table)
    fams = list(dict.fromkeys(hits["family"])) or ["(no runs)"]
    nrows = math.ceil(len(fams) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(5.2 * ncols, 3.9 * nrows), squeeze=False)
    colours = _colours(hits["solver"].unique())
    params = table.drop_duplicates(["instance", "solver", "sample"]).set_index(["instance", "solver", "sample"])["epsilon"]
    for ax, fam in zip(axes.ravel(), fams):
        h = hits[hits["family"] == fam]
        for s, g in h.groupby("solver"):
            eps = [params.get((i, s, j), np.nan) for i, j in zip(g["instance"], g["sample"])]
            g = g.assign(eps=eps)
            first = True
            for _, line in g.groupby(["instance", "eps"], dropna=False):
                line = line.sort_values("seconds")
                ax.plot(line["seconds"], np.maximum(line["rel_error"].astype(float), ERROR_FLOOR),
                        "o-" if len(line) > 1 else "o", color=colours[s], ms=3, lw=0.7, alpha=0.7,
                        label=s if first else None)
                first = False
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(fam, fontsize=10)
        ax.set_xlabel("seconds per run")
        ax.set_ylabel("|Ŵ − W*| / W*")
        ax.grid(True, which="both", alpha=0.25)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6, loc="best", framealpha=0.6)
    for extra in axes.ravel()[len(fams):]:
        extra.set_visible(False)
    fig.suptitle(f"Accuracy against time (errors < {ERROR_FLOOR:g} drawn at it)", fontsize=11)
    fig.tight_layout()
    return fig


def plot_profiles(profiles):
    """Dolan-Moré profiles, one panel per target (``{label: frame}`` of :func:`~otbench.bench.transport.report.profiles`).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ...plotting import pyplot_module

    plt = pyplot_module()
    labels = list(profiles) or ["(none)"]
    fig, axes = plt.subplots(1, len(labels), figsize=(5.2 * len(labels), 3.9), squeeze=False)
    names = sorted({s for p in profiles.values() for s in p["solver"]})
    colours = _colours(names)
    for ax, lab in zip(axes.ravel(), labels):
        p = profiles.get(lab)
        if p is not None and len(p):
            top = max(2.0, float(p["tau"].max()) * 1.5)
            for s, g in p.groupby("solver"):
                if not float(g["rho"].max()) > 0:
                    continue
                tau = np.append(g["tau"].to_numpy(), top)
                rho = np.append(g["rho"].to_numpy(), g["rho"].iloc[-1])
                ax.step(tau, rho, where="post", color=colours[s], label=s, lw=1.3)
            ax.set_xscale("log")
            n = p.attrs.get("problems", 0)
            ax.set_title(f"target {lab} ({n} instances)", fontsize=10)
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("τ (time / best time on the instance)")
        ax.set_ylabel("fraction of instances within τ")
        ax.grid(True, which="both", alpha=0.25)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6, loc="lower right")
    fig.tight_layout()
    return fig
