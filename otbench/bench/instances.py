"""Instances of the per-step LP bench: LPs captured from a real exploration, and random ones.

:func:`capture_problems` solves the LP at the first agent-steps after which the
acting agent's view holds at most 90 %, 50 %, 10 % of the mass;
:func:`random_problem` draws uniform points with about half the weights
depleted; :func:`steplp_instances` gives the bench's :class:`StepInstance` list at one ``N``.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .._checks import check_float, check_int
from ..errors import InputError
from ..steplp import StepProblem

__all__ = ["STEPLP_INSTANCES", "CAPTURE_FRACTIONS", "StepInstance", "capture_problems", "random_problem",
           "greedy_objective", "steplp_instances", "check_kinds"]

#: Instance kinds of the per-step LP bench.
STEPLP_INSTANCES = ("early", "mid", "late", "random")

#: Fraction of the mass left in the acting agent's view at which each realistic instance is captured.
CAPTURE_FRACTIONS = {"early": 0.9, "mid": 0.5, "late": 0.1}


@dataclass(frozen=True, eq=False)
class StepInstance:
    """One per-step LP instance of the bench.

    Attributes
    ----------
    kind : str
        ``"early"``, ``"mid"``, ``"late"`` (captured) or ``"random"``.
    problem : StepProblem
        The LP, with its own copies of distances and weights (``nearest`` is
        ``None``: every solver sees the LP as stated).
    step : int
        Exploration step it was captured at (-1 for a random one).
    greedy_objective : float
        Its optimum by Proposition 1 (:func:`greedy_objective`).
    capture_seconds : float
        Seconds it took to build (for captured instances, the exploration run
        that captured all of them).
    """

    kind: str
    problem: StepProblem
    step: int
    greedy_objective: float
    capture_seconds: float = 0.0

    @property
    def n_positive(self) -> int:
        """Points of positive weight."""
        return int(np.count_nonzero(self.problem.weights))


class _CaptureDone(Exception):
    """Raised by the capturing observer to end the exploration early."""


def capture_problems(scenario, fractions: Mapping[str, float] | None = None, samples=None) -> dict[str, tuple[int, StepProblem]]:
    """Capture LP (7) instances from a real exploration of ``scenario``.

    The run (greedy solver) is watched by an observer; for each ``(name, f)``
    of ``fractions`` it keeps the problem of the first agent-step after which
    the acting agent's view holds at most ``f`` of the total mass, with its
    own copies of the distances and weights, and ends the run (by raising
    from the observer) once all are taken.

    Parameters
    ----------
    scenario : Scenario
    fractions : mapping of str to float, optional
        Default :data:`CAPTURE_FRACTIONS` (``early`` 0.9, ``mid`` 0.5, ``late`` 0.1).
    samples : array, optional
        The sample points (drawn from the scenario when omitted).

    Returns
    -------
    dict of str to (int, StepProblem)
        The step and the problem, by name (``nearest`` is ``None``).
    """
    from ..engine import explore

    fractions = dict(CAPTURE_FRACTIONS if fractions is None else fractions)
    for name, f in fractions.items():
        check_float(f"fractions[{name!r}]", f, low=0.0, high=1.0)
    pending = sorted(fractions.items(), key=lambda kv: -kv[1])
    total = scenario.M * scenario.N
    out: dict[str, tuple[int, StepProblem]] = {}

    def observe(state) -> None:
        left = int(state.views[state.agent].sum()) / total
        while pending and left <= pending[0][1]:
            name, _ = pending.pop(0)
            p = state.problem
            out[name] = (state.step, StepProblem(
                distances=np.array(p.distances, dtype=np.float64), weights=np.array(p.weights, dtype=np.int64),
                cap=int(p.cap), mass=int(p.mass)))
        if not pending:
            raise _CaptureDone

    try:
        explore(scenario, samples, observers=[observe])
    except _CaptureDone:
        pass
    missing = [name for name, _ in pending]
    if missing:  # (cannot happen: every view ends empty) -- kept as a clear error, not an assert
        raise RuntimeError(f"exploration ended before capturing {', '.join(missing)}")
    return out


def random_problem(N: int, *, seed: int = 0, M: int = 3000, depleted: float = 0.5,
                   domain: tuple[float, float] = (1500.0, 1800.0)) -> StepProblem:
    """A random LP (7) instance: uniform points, partly depleted integer weights.

    The agent and the ``N`` points are uniform in ``domain``; each weight is 0
    with probability ``depleted`` and uniform in ``1..M`` otherwise (integer
    units, a sample starting with ``M``); ``cap`` and ``mass`` are ``N`` (a
    full step). At least enough points keep weight to take the mass.

    Returns
    -------
    StepProblem
    """
    N = check_int("N", N, low=1)
    M = check_int("M", M, low=1)
    check_float("depleted", depleted, low=0.0, high=1.0)
    rng = np.random.default_rng([int(seed), N, 7])
    pts = rng.uniform((0.0, 0.0), domain, size=(N, 2))
    agent = rng.uniform((0.0, 0.0), domain)
    d = np.hypot(pts[:, 0] - agent[0], pts[:, 1] - agent[1])
    w = np.where(rng.random(N) < depleted, 0, rng.integers(1, M + 1, size=N)).astype(np.int64)
    order = rng.permutation(N)
    j = 0
    while int(np.minimum(w, N).sum()) < N:  # refill until the mass fits
        w[order[j]] = M
        j += 1
    return StepProblem(distances=d, weights=w, cap=N, mass=N)


def greedy_objective(problem: StepProblem) -> float:
    """The optimum of LP (7) by Proposition 1, computed here from a full sort.

    Points of positive weight are filled in increasing (distance, index) order,
    each up to ``min(n_j, cap)``; the objective is ``units . d`` over the plan's
    points in increasing index (the greedy solver's own expression). NaN when
    the capacity cannot take the mass.
    """
    d = np.asarray(problem.distances, dtype=np.float64)
    caps = np.minimum(np.asarray(problem.weights, dtype=np.int64), problem.cap)
    pos = np.flatnonzero(caps > 0)
    order = pos[np.lexsort((pos, d[pos]))]
    cum = np.cumsum(caps[order])
    if not len(cum) or cum[-1] < problem.mass:
        return float("nan")
    k = int(np.searchsorted(cum, problem.mass)) + 1
    idx = order[:k]
    units = caps[idx].copy()
    units[-1] -= int(cum[k - 1]) - problem.mass
    srt = np.argsort(idx)
    return float(np.dot(units[srt], d[idx[srt]]))


def steplp_instances(N: int, *, kinds: Sequence[str] = STEPLP_INSTANCES, seed: int = 0, scenario=None) -> list[StepInstance]:
    """The per-step LP instances of size ``N``, in the order of ``kinds``.

    Parameters
    ----------
    N : int
    kinds : sequence of str
        Any of :data:`STEPLP_INSTANCES`.
    seed : int
        Seed of the random instance.
    scenario : Scenario, optional
        The scenario the captured instances come from (default: the paper
        preset with ``N`` samples, seed 36); its ``N`` is set to ``N``.

    Returns
    -------
    list of StepInstance
    """
    from ..scenario import paper_scenario

    N = check_int("N", N, low=1)
    kinds = check_kinds(kinds)
    sc = (paper_scenario() if scenario is None else scenario).replace(N=N)
    out: dict[str, StepInstance] = {}
    captured = [k for k in kinds if k in CAPTURE_FRACTIONS]
    if captured:
        t0 = time.perf_counter()
        got = capture_problems(sc, {k: CAPTURE_FRACTIONS[k] for k in captured})
        secs = time.perf_counter() - t0
        for k, (step, prob) in got.items():
            out[k] = StepInstance(k, prob, step, greedy_objective(prob), secs)
    if "random" in kinds:
        t0 = time.perf_counter()
        prob = random_problem(N, seed=seed, M=sc.M)
        out["random"] = StepInstance("random", prob, -1, greedy_objective(prob), time.perf_counter() - t0)
    return [out[k] for k in kinds]


def check_kinds(kinds: Sequence[str]) -> tuple[str, ...]:
    kinds = tuple(kinds)
    bad = [k for k in kinds if k not in STEPLP_INSTANCES]
    if bad or not kinds or len(set(kinds)) != len(kinds):
        raise InputError(f"instances must be distinct names among {', '.join(STEPLP_INSTANCES)}; got {list(kinds)}")
    return kinds
