"""Statistics over seeds and the markdown report of a comparison (pandas in, pandas or text out)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["mean_ci", "summary_table", "band", "report_markdown", "paired_table", "paired_markdown", "curve_markdown",
           "SUMMARY_METRICS"]

#: The per-run metrics the summary shows, with their label (direction: lower or higher is better).
SUMMARY_METRICS = {
    "w": "W1 team (lower)",
    "w2": "W2 team (lower)",
    "w_agent_mean": "W1 per agent, mean (lower)",
    "ergodic": "ergodic metric (lower)",
    "coverage": "coverage (higher)",
    "path_length": "path length, team",
    "contacts": "contact events",
    "T": "T (last step with a hand-out)",
    "us_per_agent_step": "µs per agent-step",
}


def mean_ci(values, level: float = 0.95) -> tuple[float, float, float, int]:
    """Mean and the two-sided Student-t confidence interval of the mean over the finite ``values``."""
    from scipy import stats

    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    n = len(v)
    if n == 0:
        return math.nan, math.nan, math.nan, 0
    m = float(v.mean())
    if n == 1:
        return m, math.nan, math.nan, 1
    half = float(stats.t.ppf(0.5 + level / 2, n - 1) * v.std(ddof=1) / math.sqrt(n))
    return m, m - half, m + half, n


def summary_table(runs, level: float = 0.95):
    """One row per strategy: for each metric its mean and CI over seeds; ``time_to_eps`` as reached/total."""
    import pandas as pd

    rows = []
    for name, g in runs.groupby("strategy", sort=False):
        row = {"strategy": name, "seeds": len(g)}
        for col in SUMMARY_METRICS:
            m, lo, hi, _ = mean_ci(g[col], level)
            row[col], row[f"{col}_lo"], row[f"{col}_hi"] = m, lo, hi
        reached = g["time_to_eps"].dropna()
        row["eps_reached"] = len(reached)
        row["time_to_eps_median"] = float(reached.median()) if len(reached) else math.nan
        rows.append(row)
    return pd.DataFrame(rows)


def band(curves, column: str = "w", level: float = 0.95):
    """Per (strategy, step): the mean of ``column`` over seeds and its CI (the figure's band)."""
    import pandas as pd

    rows = []
    for (name, step), g in curves.groupby(["strategy", "step"], sort=False):
        m, lo, hi, n = mean_ci(g[column], level)
        rows.append({"strategy": name, "step": step, "mean": m, "lo": lo, "hi": hi, "n": n,
                     "min": float(g[column].min()), "max": float(g[column].max())})
    return pd.DataFrame(rows)


def _fmt(v: float, lo: float, hi: float, digits: int) -> str:
    if not math.isfinite(v):
        return "–"
    if not math.isfinite(lo):
        return f"{v:.{digits}f}"
    return f"{v:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def report_markdown(summary, settings, scenario: dict, seeds, command: str, paired=None, bands=None,
                    code=None) -> str:
    """The comparison table (mean and 95 % CI over seeds) with what was run and how it was measured, and the
    paired differences to the paper's method (:func:`paired_table`) and W1 along the run
    (:func:`curve_markdown` of :func:`band`'s table) when given; ``code``: the runs' ``git_commit``,
    ``git_dirty`` and ``git_source`` (:func:`otbench.compare.io.runs_provenance`; missing: "unknown")."""
    from ..provenance import provenance_text

    digits = {"coverage": 3, "ergodic": 4, "contacts": 0, "T": 0, "path_length": 0, "us_per_agent_step": 0}
    head = ["strategy", *[SUMMARY_METRICS[c] for c in SUMMARY_METRICS], f"steps to W1 ≤ {settings.eps:g} (reached)"]
    lines = [
        "# Strategy comparison",
        "",
        f"Command: `{command}`",
        "",
        f"Code: {provenance_text(code or {})}.",
        "",
        f"Scenario: N = {scenario['N']}, M = {scenario['M']}, {len(scenario['starts'])} agents, "
        f"u_max = {scenario['u_max']}, dt = {scenario['dt']}, r_comm = {scenario['r_comm']}, "
        f"comm = {scenario['readings']['comm']}; seeds {min(seeds)}-{max(seeds)} ({len(seeds)}); each seed draws "
        "one map that every strategy sees.",
        f"Metrics (docs/compare.md): exact W1 on the grid of every {settings.every}th step and M; "
        f"{'W2, ' if getattr(settings, 'w2', True) else '(W2 not computed: --no-w2) '}"
        f"{'per-agent W1, ' if getattr(settings, 'agent_w', True) else '(per-agent W1 not computed: --no-agent-w) '}"
        f"ergodic metric (K = {settings.K}) and coverage (radius {settings.radius:g}) at step M. "
        "Cells: mean [95 % Student-t CI] over seeds.",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for _, r in summary.iterrows():
        cells = [str(r["strategy"])]
        for c in SUMMARY_METRICS:
            cells.append(_fmt(r[c], r[f"{c}_lo"], r[f"{c}_hi"], digits.get(c, 1)))
        med = r["time_to_eps_median"]
        cells.append(f"{med:.0f} ({r['eps_reached']}/{r['seeds']})" if math.isfinite(med) else f"– (0/{r['seeds']})")
        lines.append("| " + " | ".join(cells) + " |")
    if paired is not None and len(paired):
        lines += ["", paired_markdown(paired)]
    if bands is not None and len(bands):
        lines += ["", curve_markdown(bands)]
    return "\n".join(lines) + "\n"


def paired_table(runs, reference: str = "paper", columns=("w", "w2", "ergodic", "coverage"), level: float = 0.95):
    """Per strategy and metric: ``reference − strategy`` on the same seed (same map), its mean and CI over
    seeds, and on how many seeds the reference is better (lower, or higher for ``coverage``)."""
    import pandas as pd

    ref = runs[runs["strategy"] == reference].set_index("seed")
    rows = []
    for name, g in runs[runs["strategy"] != reference].groupby("strategy", sort=False):
        g = g.set_index("seed")
        seeds = ref.index.intersection(g.index)
        row = {"strategy": name, "seeds": len(seeds)}
        for c in columns:
            d = (ref.loc[seeds, c] - g.loc[seeds, c]).to_numpy(dtype=float)
            m, lo, hi, _ = mean_ci(d, level)
            better = (d > 0) if c == "coverage" else (d < 0)
            row[c], row[f"{c}_lo"], row[f"{c}_hi"], row[f"{c}_wins"] = m, lo, hi, int(better.sum())
        rows.append(row)
    return pd.DataFrame(rows)


def paired_markdown(paired, reference: str = "paper") -> str:
    """:func:`paired_table` as a markdown table (cells: mean [CI] of the difference, wins of the reference)."""
    cols = [c for c in ("w", "w2", "ergodic", "coverage") if c in paired]
    lines = [f"Paired over seeds (the same map): `{reference}` minus each strategy; mean [95 % CI] of the "
             f"difference, and the seeds where `{reference}` is better.", "",
             "| strategy | " + " | ".join(f"Δ {SUMMARY_METRICS[c]}" for c in cols) + " |", "|" + "---|" * (len(cols) + 1)]
    for _, r in paired.iterrows():
        cells = [f"{_fmt(r[c], r[f'{c}_lo'], r[f'{c}_hi'], 3 if c in ('coverage', 'ergodic') else 1)}, "
                 f"better on {r[f'{c}_wins']}/{r['seeds']}" for c in cols]
        lines.append(f"| {r['strategy']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def curve_markdown(bands, n_steps: int = 6) -> str:
    """W1 at ``n_steps`` steps of the grid spread evenly over it (mean [95 % CI] over seeds), one row per strategy."""
    steps = np.unique(bands["step"].to_numpy())
    pick = steps[np.unique(np.linspace(0, len(steps) - 1, min(n_steps, len(steps))).round().astype(int))]
    lines = ["W1 (team) along the run, mean [95 % CI] over seeds:", "",
             "| strategy | " + " | ".join(f"t = {int(t)}" for t in pick) + " |", "|" + "---|" * (len(pick) + 1)]
    for name, g in bands.groupby("strategy", sort=False):
        g = g.set_index("step")
        lines.append(f"| {name} | " + " | ".join(_fmt(g.loc[t, "mean"], g.loc[t, "lo"], g.loc[t, "hi"], 1)
                                                  for t in pick) + " |")
    return "\n".join(lines) + "\n"
