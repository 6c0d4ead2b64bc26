"""The bound-validation batch: Theorem 1's ``W_UB`` (eq. 7) against the certified W on many instances.

:func:`validate_bound_batch` runs random small scenarios (:func:`random_scenario`)
and the paper preset at reduced sizes, each with a
:class:`~otbench.bound.observer.BoundObserver` attached (:func:`check_bound`),
and tabulates one row per instance (:func:`bound_row`, :data:`BOUND_COLUMNS`);
:func:`bound_summary` condenses the table per reading of ``W^k(t)`` and
:func:`what_a_zero_shows` says what zero violations of a reading prove.
Every W is solved by :func:`otbench.transport.solve` with an exact transport
solver (default ``"exact"``) and recorded with its certified interval.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from .._checks import check_choice, check_int
from ..errors import InputError
from ..engine import explore
from ..scenario import Scenario
from .observer import DEFAULT_SOLVER, DEFINITIONS, check_solver

__all__ = [
    "random_scenario", "check_bound", "bound_row", "validate_bound_batch", "BOUND_COLUMNS", "R_COMM_CHOICES",
    "bound_summary", "what_a_zero_shows",
]

#: Columns of the bound-validation table, one row per instance. ``undecided``: checked steps whose certified
#: interval straddles ``W_UB + tol``; ``uncertified``: steps whose solve did not close its interval (status not
#: ``"optimal"``); ``solver``: the transport solver(s) that solved the steps.
BOUND_COLUMNS = (
    "instance", "kind", "definition", "n_agents", "N", "M", "h", "r_comm", "comm", "seed", "T",
    "steps_checked", "violations", "max_w_minus_ub", "ratio_min", "ratio_median", "ratio_max", "solver_seconds",
    "undecided", "uncertified", "solver",
)

#: The communication radii :func:`random_scenario` draws from.
R_COMM_CHOICES = (0.0, 50.0, 100.0, 200.0, 400.0, float("inf"))


def _int_range(name: str, value, low: int, high: int | None = None) -> tuple[int, int]:
    try:
        lo, hi = value
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a pair (low, high) of integers, got {value!r}") from None
    lo, hi = check_int(name, lo, low=low, high=high), check_int(name, hi, low=low, high=high)
    if lo > hi:
        raise InputError(f"{name} must have low <= high, got {value!r}")
    return lo, hi


def random_scenario(seed: int, *, n_agents: tuple[int, int] = (1, 4), size: tuple[int, int] = (10, 120)) -> Scenario:
    """A small random scenario on the paper's mixture, fully determined by ``seed``.

    Parameters
    ----------
    seed : int
        ``>= 0``; draws everything below and the scenario's samples.
    n_agents : (int, int)
        Inclusive range of the agent count, ``1 <= low <= high``.
    size : (int, int)
        Range of ``N`` and ``M``, each drawn log-uniformly, ``1 <= low <= high``.

    Returns
    -------
    Scenario
        ``h`` in 1..3, ``r_comm`` from :data:`R_COMM_CHOICES`, ``comm`` relay or
        pairwise, starts uniform in the domain.
    """
    from ..scenario import paper_scenario

    seed = check_int("seed", seed, low=0)
    n_agents = _int_range("n_agents", n_agents, 1)
    lo, hi = _int_range("size", size, 1)
    rng = np.random.default_rng([seed, 20090214])
    base = paper_scenario()
    n = int(rng.integers(n_agents[0], n_agents[1] + 1))
    N, M = (int(round(np.exp(rng.uniform(np.log(lo), np.log(hi))))) for _ in range(2))
    starts = tuple((float(a), float(b)) for a, b in rng.uniform((0, 0), base.domain, size=(n, 2)))
    return base.replace(
        N=N, M=M, starts=starts, h=int(rng.integers(1, 4)), seed=int(seed),
        r_comm=float(rng.choice(R_COMM_CHOICES)), comm=str(rng.choice(["relay", "pairwise"])),
    )


def check_bound(scenario: Scenario, *, definition: str = "share", every: int = 1, solver: str = DEFAULT_SOLVER,
                params: dict | None = None):
    """Run ``scenario`` with a :class:`~otbench.bound.observer.BoundObserver` attached.

    Parameters
    ----------
    scenario : Scenario
        Explored with the greedy per-step solver, on :func:`otbench.scenario.draw_samples`.
    definition : {"share", "trajectory", "team"}
        The reading of ``W^k(t)`` (:mod:`otbench.bound.observer`).
    every : int
        Check every ``every``-th step of each agent, ``>= 1``.
    solver : str
        The exact transport solver of each W (:func:`otbench.bound.observer.check_solver`).
    params : dict, optional
        Its parameters.

    Returns
    -------
    (result, records)
        The :class:`ExplorationResult` and the observer's records as a DataFrame
        (:data:`otbench.bound.observer.RECORD_COLUMNS`).
    """
    from ..scenario import draw_samples
    from .observer import BoundObserver

    samples = draw_samples(scenario)
    obs = BoundObserver.for_scenario(scenario, samples, definition=definition, every=every, solver=solver,
                                     params=params)
    result = explore(scenario, samples, observers=[obs])
    return result, obs.frame()


def bound_row(instance: int, kind: str, definition: str, scenario: Scenario, result, records) -> dict:
    """Summarise one instance's checks as a row of :data:`BOUND_COLUMNS`.

    Parameters
    ----------
    instance : int
        The instance's index in its batch.
    kind : str
        ``"random"``, ``"paper"`` or ``"sweep"``.
    definition : str
        The reading checked.
    scenario, result
        The scenario and its :class:`ExplorationResult`.
    records : pandas.DataFrame
        :meth:`BoundObserver.frame` of the run.

    Returns
    -------
    dict
        ``max_w_minus_ub`` is the largest ``w - W_UB`` (solver values), ``ratio_*`` the
        extremes and median of ``W_UB / w`` over finite ratios; ``violations`` are certified.
    """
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
        "undecided": int((~records["decided"].astype(bool)).sum()),
        "uncertified": int((records["status"] != "optimal").sum()),
        "solver": ",".join(sorted(set(records["solver"]))),
    }


def validate_bound_batch(
    n_random: int,
    *,
    definitions: Iterable[str] = ("share",),
    n_agents: tuple[int, int] = (1, 4),
    size: tuple[int, int] = (10, 120),
    paper_sizes: Iterable[tuple[int, int]] = ((160, 150),),
    every: int = 1,
    solver: str = DEFAULT_SOLVER,
    params: dict | None = None,
    first_seed: int = 0,
    keep_records: Iterable[int] = (0,),
    progress=False,
):
    """The bound-validation batch: random small scenarios plus the paper preset at reduced size.

    Parameters
    ----------
    n_random : int
        How many random scenarios (seeds ``first_seed ..``), ``>= 0``, see :func:`random_scenario`.
    definitions : iterable of str
        Readings of ``W^k(t)`` to check (see :mod:`otbench.bound.observer`).
    n_agents, size : (int, int)
        Ranges of the random scenarios (:func:`random_scenario`).
    paper_sizes : iterable of (N, M)
        The paper preset at these sizes (seed 0), checked too.
    every : int
        Check every ``every``-th step of each agent, ``>= 1``.
    solver : str
        The exact transport solver of each W (default ``"exact"``; ``otbench solvers``).
    params : dict, optional
        Its parameters.
    first_seed : int
        Seed of the first random scenario, ``>= 0``.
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

    Raises
    ------
    InputError
        A field outside its range, naming it, before any run.
    """
    import pandas as pd
    from tqdm.auto import tqdm

    from ..scenario import paper_scenario

    n_random = check_int("n_random", n_random, low=0)
    every = check_int("every", every)
    first_seed = check_int("first_seed", first_seed, low=0)
    definitions = tuple(check_choice("definitions", d, DEFINITIONS) for d in definitions)
    params = check_solver(solver, params)
    jobs = [("random", random_scenario(first_seed + i, n_agents=n_agents, size=size)) for i in range(n_random)]
    jobs += [("paper", paper_scenario().replace(N=N, M=M)) for N, M in paper_sizes]
    keep = set(keep_records)
    rows, kept = [], {}
    report = progress if callable(progress) else None
    total = len(jobs) * len(definitions)
    with tqdm(total=total, desc="instances", disable=report is not None or not progress) as bar:
        for i, (kind, sc) in enumerate(jobs):
            for d in definitions:
                result, rec = check_bound(sc, definition=d, every=every, solver=solver, params=params)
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

    Parameters
    ----------
    definition : str
        A reading of :data:`otbench.bound.observer.DEFINITIONS`.
    n_agents : iterable of int
        The agent counts of the instances.

    Returns
    -------
    str
    """
    check_choice("definition", definition, DEFINITIONS)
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

    Parameters
    ----------
    table : pandas.DataFrame
        Rows of :data:`BOUND_COLUMNS` (tables without ``undecided`` / ``uncertified``,
        written before they existed, are summarised without those counts).

    Returns
    -------
    pandas.DataFrame
        Indexed by ``definition``.
    """
    extra = {c: (c, "sum") for c in ("undecided", "uncertified") if c in table}
    g = table.groupby("definition").agg(
        instances=("instance", "count"), steps=("steps_checked", "sum"), violations=("violations", "sum"),
        instances_violated=("violations", lambda v: int((v > 0).sum())),
        max_w_minus_ub=("max_w_minus_ub", "max"), ratio_min=("ratio_min", "min"),
        median_of_instance_medians=("ratio_median", "median"), ratio_max=("ratio_max", "max"),
        solver_seconds=("solver_seconds", "sum"), **extra,
    )
    agents = table.groupby("definition")["n_agents"]
    g["what_a_zero_shows"] = [what_a_zero_shows(d, agents.get_group(d)) for d in g.index]
    return g
