"""Experiments as tables: runs over seeds, and the bound-validation batch."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from .engine import explore
from .scenario import Scenario

__all__ = [
    "run_seeds", "SEED_COLUMNS", "random_scenario", "check_bound", "validate_bound_batch", "BOUND_COLUMNS",
    "bound_summary", "what_a_zero_shows",
]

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


#: Columns of the bound-validation table, one row per instance.
BOUND_COLUMNS = (
    "instance", "kind", "definition", "n_agents", "N", "M", "h", "r_comm", "comm", "seed", "T",
    "steps_checked", "violations", "max_w_minus_ub", "ratio_min", "ratio_median", "ratio_max", "solver_seconds",
)

R_COMM_CHOICES = (0.0, 50.0, 100.0, 200.0, 400.0, float("inf"))


def random_scenario(seed: int, *, n_agents: tuple[int, int] = (1, 4), size: tuple[int, int] = (10, 120)) -> Scenario:
    """A small random scenario on the paper's mixture, fully determined by ``seed``.

    Agents in ``n_agents`` (inclusive range), ``N`` and ``M`` drawn log-uniformly
    from ``size``, ``h`` in 1..3, ``r_comm`` from :data:`R_COMM_CHOICES`, ``comm``
    relay or pairwise, starts uniform in the domain.
    """
    from .scenario import paper_scenario

    rng = np.random.default_rng([seed, 20090214])
    base = paper_scenario()
    lo, hi = size
    n = int(rng.integers(n_agents[0], n_agents[1] + 1))
    N, M = (int(round(np.exp(rng.uniform(np.log(lo), np.log(hi))))) for _ in range(2))
    starts = tuple((float(a), float(b)) for a, b in rng.uniform((0, 0), base.domain, size=(n, 2)))
    return base.replace(
        N=N, M=M, starts=starts, h=int(rng.integers(1, 4)), seed=int(seed),
        r_comm=float(rng.choice(R_COMM_CHOICES)), comm=str(rng.choice(["relay", "pairwise"])),
    )


def check_bound(scenario: Scenario, *, definition: str = "share", every: int = 1, backend: str = "pot"):
    """Run ``scenario`` with a :class:`otbench.transport.bound.BoundObserver` attached.

    Returns
    -------
    (result, records)
        The :class:`ExplorationResult` and the observer's records as a DataFrame.
    """
    from .transport.bound import BoundObserver
    from .scenario import draw_samples

    samples = draw_samples(scenario)
    obs = BoundObserver.for_scenario(scenario, samples, definition=definition, every=every, backend=backend)
    result = explore(scenario, samples, observers=[obs])
    return result, obs.frame()


def bound_row(instance: int, kind: str, definition: str, scenario: Scenario, result, records) -> dict:
    """Summarise one instance's checks as a row of :data:`BOUND_COLUMNS`."""
    ratio = records["ratio"][np.isfinite(records["ratio"])]
    return {
        "instance": instance, "kind": kind, "definition": definition, "n_agents": scenario.n_agents,
        "N": scenario.N, "M": scenario.M, "h": scenario.h, "r_comm": scenario.r_comm,
        "comm": scenario.readings.comm, "seed": scenario.seed, "T": result.T,
        "steps_checked": len(records), "violations": int(records["violation"].sum()),
        "max_w_minus_ub": float((records["w"] - records["w_ub"]).max()) if len(records) else float("nan"),
        "ratio_min": float(ratio.min()) if len(ratio) else float("nan"),
        "ratio_median": float(ratio.median()) if len(ratio) else float("nan"),
        "ratio_max": float(ratio.max()) if len(ratio) else float("nan"),
        "solver_seconds": float(records["seconds"].sum()),
    }


def validate_bound_batch(
    n_random: int,
    *,
    definitions: Iterable[str] = ("share",),
    n_agents: tuple[int, int] = (1, 4),
    size: tuple[int, int] = (10, 120),
    paper_sizes: Iterable[tuple[int, int]] = ((160, 150),),
    every: int = 1,
    backend: str = "pot",
    first_seed: int = 0,
    keep_records: Iterable[int] = (0,),
    progress=False,
):
    """The bound-validation batch: random small scenarios plus the paper preset at reduced size.

    Parameters
    ----------
    n_random : int
        How many random scenarios (seeds ``first_seed ..``), see :func:`random_scenario`.
    definitions : iterable of str
        Readings of ``W^k(t)`` to check (see :mod:`otbench.transport.bound`).
    paper_sizes : iterable of (N, M)
        The paper preset at these sizes (seed 0), checked too.
    keep_records : iterable of int
        Instances whose per-step records are returned (for plots).
    progress : bool or callable
        ``True``: a progress bar on stderr; a callable is called with
        ``(checks done, checks in all)`` after each instance and definition.

    Returns
    -------
    (table, records)
        The per-instance table (:data:`BOUND_COLUMNS`) and a dict
        ``(instance, definition) -> per-step records`` for ``keep_records``.
    """
    import pandas as pd
    from tqdm.auto import tqdm

    from .scenario import paper_scenario

    jobs = [("random", random_scenario(first_seed + i, n_agents=n_agents, size=size)) for i in range(n_random)]
    jobs += [("paper", paper_scenario().replace(N=N, M=M)) for N, M in paper_sizes]
    definitions = tuple(definitions)
    keep = set(keep_records)
    rows, kept = [], {}
    report = progress if callable(progress) else None
    total = len(jobs) * len(definitions)
    with tqdm(total=total, desc="instances", disable=report is not None or not progress) as bar:
        for i, (kind, sc) in enumerate(jobs):
            for d in definitions:
                result, rec = check_bound(sc, definition=d, every=every, backend=backend)
                rows.append(bound_row(i, kind, d, sc, result, rec))
                if i in keep:
                    kept[(i, d)] = rec
                bar.update()
                if report is not None:
                    report(len(rows), total)
    return pd.DataFrame(rows, columns=list(BOUND_COLUMNS)), kept


def what_a_zero_shows(definition: str, n_agents) -> str:
    """What zero violations of ``definition`` over instances with these agent counts show.

    With one agent every reading is Assumption 1's LP, and ``W <= W_UB`` is
    Theorem 1. With several, ``"share"`` takes its reference from the marginals
    of the bound's own plan and ``"team"`` sums ``"share"`` problems, so a zero
    holds by construction (a consistency check); ``"trajectory"`` is Theorem 1
    read literally, which merges can break (``docs/bound.md``).
    """
    counts = {int(n) for n in n_agents}
    if counts <= {1}:
        return "Theorem 1 (one agent, Assumption 1)"
    if definition == "trajectory":
        return "Theorem 1 as stated (literal reading; may fail after merges)"
    several = "consistency check (holds by construction)"
    return f"Theorem 1 where one agent; {several} where several" if 1 in counts else several


def bound_summary(table):
    """One row per reading of a :data:`BOUND_COLUMNS` table: counts, the largest excess and the tightness.

    ``median_of_instance_medians`` is the median over instances of each
    instance's median ``W_UB / W`` (not the median over all steps);
    ``ratio_min`` / ``ratio_max`` are the smallest and largest ``W_UB / W`` of
    any checked step; ``what_a_zero_shows`` says whether zero violations there
    are evidence for Theorem 1 or a consistency check (:func:`what_a_zero_shows`).
    """
    g = table.groupby("definition").agg(
        instances=("instance", "count"), steps=("steps_checked", "sum"), violations=("violations", "sum"),
        instances_violated=("violations", lambda v: int((v > 0).sum())),
        max_w_minus_ub=("max_w_minus_ub", "max"), ratio_min=("ratio_min", "min"),
        median_of_instance_medians=("ratio_median", "median"), ratio_max=("ratio_max", "max"),
        solver_seconds=("solver_seconds", "sum"),
    )
    agents = table.groupby("definition")["n_agents"]
    g["what_a_zero_shows"] = [what_a_zero_shows(d, agents.get_group(d)) for d in g.index]
    return g
