"""Experiments as tables: runs over seeds (the bound-validation batch is :mod:`otbench.bound.validate`)."""

from __future__ import annotations

from collections.abc import Iterable

from .engine import explore
from .scenario import Scenario

__all__ = ["run_seeds", "SEED_COLUMNS"]

SEED_COLUMNS = ("seed", "T", "first_contact_t", "all_connected_t", "steps_min", "steps_max", "final_w_ub_mean", "wall_seconds")


def run_seeds(scenario: Scenario, seeds: Iterable[int], *, solver: str = "greedy", progress: bool = False):
    """Run ``scenario`` once per seed (the seed draws the samples) and tabulate the runs.

    Returns
    -------
    pandas.DataFrame
        One row per seed with the columns of :data:`SEED_COLUMNS`:
        ``all_connected_t`` is the first step at which every pair of agents had
        exchanged views (directly or by relay), ``None`` if some pair never did.
    """
    import pandas as pd
    from tqdm.auto import tqdm

    from .engine.warmup import warm_up_batch

    rows = []
    seeds = list(seeds)
    # (many runs in one process: compile the kernels first where the batch repays it, path="auto"'s rule)
    warm_up_batch([scenario.replace(seed=int(s)) for s in seeds], solver=solver)
    for seed in tqdm(seeds, desc="seeds", disable=not progress):
        r = explore(scenario.replace(seed=int(seed)), solver=solver)
        pairs = r.first_contact_pairs()
        n_pairs = scenario.n_agents * (scenario.n_agents - 1) // 2
        w = r.final_w_ub()
        rows.append(
            {
                "seed": int(seed),
                "T": r.T,
                "first_contact_t": r.first_contact_t,
                "all_connected_t": max(pairs.values()) if len(pairs) == n_pairs and n_pairs else None,
                "steps_min": min(r.steps_per_agent),
                "steps_max": max(r.steps_per_agent),
                "final_w_ub_mean": sum(w) / len(w),
                "wall_seconds": r.timings["wall_seconds"],
            }
        )
    return pd.DataFrame(rows, columns=list(SEED_COLUMNS))
