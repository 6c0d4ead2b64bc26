"""Does any normalisation turn our final W_UB into the paper's 0.1609?

The paper (Kabir & Lee 2020, Fig. 5(f)) reports W_UB = 0.1609 at T = 1092 for
the red agent and gives no normalisation. Ours is Theorem 1's expression
(eq. 7) in distance units with each agent's total mass 1. This script runs the
paper preset (the red agent is agent 0: it starts at (1000, 200), nearest the
lower-middle cluster, and meets blue, agent 1, first), takes its W_UB^0(T)
(``ExplorationResult.final_w_ub``) and divides it by each candidate
normalisation: the domain's diagonal, width, height and sqrt(area); N, M and
n_a; W_UB^0(0); and the obvious products and quotients of one length and one
count. It writes ``results/paper_wub_normalisation.csv`` with, per seed and
candidate, ``ours / normalisation``, its ratio to 0.1609 and the factor
``max(ratio, 1/ratio)``, sorted by that factor.

Usage::

    python benchmarks/paper_wub_normalisation.py [--seeds 36 17]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
OUT_CSV = ROOT / "results" / "paper_wub_normalisation.csv"

#: The paper's final W_UB of the red agent (Fig. 5(f), t = 1092).
PAPER_WUB = 0.1609
RED = 0


def candidates(scenario, w_ub0: float) -> dict[str, float]:
    """Each candidate normalisation by name: lengths, counts, W_UB(0), and one length times or over one count."""
    width, height = scenario.domain
    lengths = {"diagonal": math.hypot(width, height), "width": width, "height": height,
               "sqrt_area": math.sqrt(width * height), "W_UB(0)": w_ub0}
    counts = {"N": scenario.N, "M": scenario.M, "n_a": scenario.n_agents}
    out = {"1 (none)": 1.0, **lengths, **counts}
    for ln, lv in lengths.items():
        for cn, cv in counts.items():
            out[f"{ln}*{cn}"] = lv * cv
            out[f"{ln}/{cn}"] = lv / cv
    out.update({"M/N": scenario.M / scenario.N, "N/M": scenario.N / scenario.M,
                "M/n_a": scenario.M / scenario.n_agents, "N*M": scenario.N * scenario.M})
    return out


def table_for_seed(seed: int) -> pd.DataFrame:
    """The rows of one seed: our W_UB^red(T) over every candidate, and the factor to the paper's value."""
    from otbench.engine import explore
    from otbench.scenario import paper_scenario

    sc = paper_scenario().replace(seed=seed)
    r = explore(sc)
    ours = r.final_w_ub()[RED]
    w_ub0 = float(r.w_ub(RED)[1][0])
    rows = []
    for name, value in candidates(sc, w_ub0).items():
        scaled = ours / value
        ratio = scaled / PAPER_WUB
        rows.append({"seed": seed, "T": r.T, "w_ub_red_T": ours, "normalisation": name, "value": value,
                     "ours_normalised": scaled, "ratio_to_paper": ratio, "factor": max(ratio, 1 / ratio)})
    return pd.DataFrame(rows)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[36, 17])
    args = parser.parse_args(argv)
    table = pd.concat([table_for_seed(s) for s in args.seeds], ignore_index=True)
    table = table.sort_values(["seed", "factor"], key=lambda c: c if c.name == "factor" else c.map(args.seeds.index))
    table.to_csv(OUT_CSV, index=False)
    for seed, part in table.groupby("seed", sort=False):
        print(f"seed {seed}: T = {part['T'].iloc[0]}, W_UB^red(T) = {part['w_ub_red_T'].iloc[0]:.4f}, "
              f"W_UB^red(0) = {part.loc[part.normalisation == 'W_UB(0)', 'value'].iloc[0]:.2f}; paper {PAPER_WUB}")
        print(part[["normalisation", "value", "ours_normalised", "ratio_to_paper", "factor"]].head(8)
              .to_string(index=False))
    print(f"wrote {OUT_CSV.relative_to(ROOT)} ({len(table)} rows)")


if __name__ == "__main__":
    main()
