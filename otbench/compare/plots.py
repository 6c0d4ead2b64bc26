"""The figure of a comparison: W1(t) per strategy, the mean over seeds with its 95 % band (matplotlib)."""

from __future__ import annotations

__all__ = ["plot_w_curves"]


def plot_w_curves(bands, path, *, title: str = "", column_label: str = "W1 (team trajectory vs map)") -> None:
    """Write the figure of :func:`otbench.compare.report.band`'s table to ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.5), dpi=120)
    for name, g in bands.groupby("strategy", sort=False):
        (line,) = ax.plot(g["step"], g["mean"], label=name, lw=1.6)
        ax.fill_between(g["step"], g["lo"].fillna(g["mean"]), g["hi"].fillna(g["mean"]), color=line.get_color(),
                        alpha=0.2, lw=0)
    ax.set_xlabel("step t")
    ax.set_ylabel(column_label)
    ax.set_title(title or "mean over seeds, band: 95 % CI of the mean")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
