"""Every committed strategy-comparison table is what the code at HEAD computes (one seed per table, re-run).

For each folder of ``results/compare/`` holding ``compare.json`` and ``runs.parquet``, one of its seeds (the
middle one) is run again, every strategy of the table, with the table's scenario and settings; only the
curves' step grid is coarsened to ``M`` alone (the run is the same; the grid decides only which steps are
measured along the way). Every value of ``runs.parquet`` at step ``M`` must agree: counts exactly, exact W
values to 2e-9 relative (each is certified to 1e-9), the rest to 1e-9. A committed number that the code
does not reproduce fails here, with the strategy, the seed and both values.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
TABLES = sorted(p.parent for p in (ROOT / "results" / "compare").glob("*/compare.json")
                if (p.parent / "runs.parquet").exists())
#: Columns compared exactly, and to a relative tolerance.
EXACT = ("T", "contacts", "first_contact", "agent_steps")
CLOSE = {"w": 2e-9, "w2": 2e-9, "w_agent_mean": 2e-9, "ergodic": 1e-9, "coverage": 1e-12, "path_length": 1e-12}


def test_there_are_committed_comparison_tables():
    """The check has something to check: at least the full-size and the reduced-size comparison."""
    assert len(TABLES) >= 2, TABLES


@pytest.mark.parametrize("folder", TABLES, ids=[t.name for t in TABLES])
def test_committed_comparison_table_is_reproduced_at_head(folder):
    """One seed of the table, re-run with its scenario, strategies and settings, gives the committed values."""
    import pandas as pd

    from otbench.compare.runner import CompareSettings, compare
    from otbench.scenario import Scenario

    meta = json.loads((folder / "compare.json").read_text())
    scenario = Scenario.from_dict(meta["scenario"])
    seeds = list(meta["seeds"])
    seed = seeds[len(seeds) // 2]
    settings = CompareSettings(**{**meta["settings"], "every": scenario.M})
    want = pd.read_parquet(folder / "runs.parquet")
    want = want[want["seed"] == seed].set_index("strategy")
    got = compare(scenario, list(want.index), [seed], settings).runs.set_index("strategy")
    assert sorted(got.index) == sorted(want.index)
    bad = []
    for name in want.index:
        for col in EXACT:
            if col in want and not (want.at[name, col] == got.at[name, col]
                                    or (pd.isna(want.at[name, col]) and pd.isna(got.at[name, col]))):
                bad.append((name, col, want.at[name, col], got.at[name, col]))
        for col, rtol in CLOSE.items():
            a, b = float(want.at[name, col]), float(got.at[name, col])
            if np.isnan(a) and np.isnan(b):
                continue
            if not abs(a - b) <= rtol * max(abs(a), abs(b)):
                bad.append((name, col, a, b))
    assert not bad, f"{folder.name}, seed {seed}: (strategy, column, committed, HEAD): {bad}"
