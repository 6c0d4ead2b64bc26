"""The figure of a comparison: a metric against the step per strategy, the mean over seeds with its 95 % band."""

from __future__ import annotations

__all__ = ["plot_w_curves", "save_w_curves"]


def plot_w_curves(bands, *, ax=None, title: str = "", ylabel: str = "W1 (team trajectory vs map)"):
    """Draw :func:`otbench.compare.report.band`'s table: one line per strategy, its CI shaded; return the axes."""
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7.5, 4.5), dpi=110)
    for name, g in bands.groupby("strategy", sort=False):
        (line,) = ax.plot(g["step"], g["mean"], label=name, lw=1.6)
        ax.fill_between(g["step"], g["lo"].fillna(g["mean"]), g["hi"].fillna(g["mean"]), color=line.get_color(),
                        alpha=0.2, lw=0)
    ax.set_xlabel("step t")
    ax.set_ylabel(ylabel)
    ax.set_title(title or "mean over seeds; band: 95 % CI of the mean")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def save_w_curves(bands, path, **kwargs) -> None:
    """:func:`plot_w_curves` into a PNG file (a figure of its own, whatever pyplot's backend)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, 4.5), dpi=120)
    plot_w_curves(bands, ax=fig.add_subplot(), **kwargs)
    fig.tight_layout()
    fig.savefig(path, format="png")
