"""The metrics of one exploration run, the same for every strategy (definitions: ``docs/compare.md``).

Pure numerics: a run's trajectory and the map's samples in, arrays and frozen
results out. The *trajectory measure* of a set of agents at step ``t`` is the
uniform measure on the positions ``x^k_i`` they reached at steps ``i = 1..t``
(one point per agent-step with a hand-out: the points where each robot point's
mass was placed), repeated points counted with their multiplicity. The map is
the uniform measure on the ``N`` samples.

* ``w``: exact W1 (Euclidean cost) between the team's trajectory measure and the
  map, by the project's certified exact transport solvers
  (:func:`otbench.transport.solve` with ``"exact"``: POT's network simplex,
  certified by feasible duals); ``w_agent``: the same for each agent's own
  trajectory measure;
* ``w2``: exact W2 (squared Euclidean cost, square root of the optimum) by
  ``ot.emd2`` (network simplex; not separately certified);
* ``ergodic``: the ergodic metric of Mathew & Mezić (:mod:`otbench.compare.ergodic`);
* ``coverage``: the map mass within ``radius`` of some visited point;
* ``time_to``: the first grid step with ``w <= eps``;
* ``path_length``, ``contacts``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["trajectory", "step_grid", "w1", "w2", "coverage", "path_lengths", "time_to", "RunMetrics",
           "run_metrics"]


def trajectory(result, agent: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(steps, points)`` of the agent-steps with a hand-out (steps >= 1), in table order; one agent or all."""
    st = result.steps
    keep = st["step"] >= 1
    if agent is not None:
        keep &= st["agent"] == agent
    return st["step"][keep], np.column_stack([st["x"][keep], st["y"][keep]])


def step_grid(M: int, every: int) -> np.ndarray:
    """The steps the curves are computed at: ``every, 2 every, ...`` and ``M`` (the budget's last step)."""
    if not isinstance(every, int) or isinstance(every, bool) or every < 1:
        raise ValueError(f"every must be an integer >= 1, got {every!r}")
    return np.unique(np.append(np.arange(every, M + 1, every), M)).astype(np.int64)


def _merged(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct points and their multiplicities (an exact reduction of a uniform measure)."""
    pts, counts = np.unique(np.asarray(points, dtype=np.float64), axis=0, return_counts=True)
    return pts, counts.astype(np.float64)


def w1(points: np.ndarray, samples: np.ndarray) -> float:
    """Exact, certified W1 between the uniform measure on ``points`` and on ``samples``."""
    from ..transport.problem import TransportProblem
    from ..transport.solve import solve

    pts, c = _merged(points)
    if len(pts) == 0:
        return math.nan
    res = solve(TransportProblem(pts, c / c.sum(), samples, np.full(len(samples), 1.0 / len(samples))), "exact",
                keep_plan=False)
    if res.status != "optimal":
        raise RuntimeError(f"exact W1 not certified: status {res.status} ({res.message})")
    return float(res.value)


def w2(points: np.ndarray, samples: np.ndarray) -> float:
    """Exact W2 (``sqrt`` of the optimal squared-Euclidean cost) by ``ot.emd2``."""
    import ot

    pts, c = _merged(points)
    if len(pts) == 0:
        return math.nan
    scale = float(np.ptp(np.concatenate([pts, samples]), axis=0).max()) or 1.0
    C = ot.dist(pts / scale, np.asarray(samples, float) / scale, metric="sqeuclidean")
    val = ot.emd2(c / c.sum(), np.full(len(samples), 1.0 / len(samples)), C, numItermax=100_000_000)
    return float(np.sqrt(max(float(val), 0.0)) * scale)


def coverage(points: np.ndarray, samples: np.ndarray, radius: float) -> float:
    """The fraction of the samples (the map's mass) within ``radius`` of some point."""
    from scipy.spatial import cKDTree

    if len(points) == 0:
        return 0.0
    d, _ = cKDTree(np.asarray(points, float)).query(samples, k=1)
    return float(np.mean(d <= radius))


def path_lengths(result) -> np.ndarray:
    """Each agent's path length: the sum of its steps' lengths, from its start."""
    st = result.steps
    out = np.zeros(result.scenario.n_agents)
    for k in range(len(out)):
        m = st["agent"] == k
        x, y = st["x"][m], st["y"][m]  # (step 0, then steps 1.., in order)
        out[k] = float(np.hypot(np.diff(x), np.diff(y)).sum())
    return out


def time_to(steps: np.ndarray, values: np.ndarray, eps: float) -> float:
    """The first of ``steps`` with ``values <= eps`` (NaN when never: right-censored)."""
    hit = np.flatnonzero(np.asarray(values) <= eps)
    return float(steps[hit[0]]) if hit.size else math.nan


@dataclass(frozen=True)
class RunMetrics:
    """The metrics of one run on a step grid, and its summary numbers (definitions: ``docs/compare.md``).

    Attributes
    ----------
    steps : ndarray of int
        The grid (:func:`step_grid`).
    w : ndarray
        The team's exact W1 at each grid step.
    w_agents : ndarray, shape (len(steps), n_agents)
        Each agent's exact W1 on the grid, or NaN where not computed (``agent_curves=False``: only the last step).
    ergodic, coverage : ndarray
        The ergodic metric and the covered map mass at each grid step.
    w2 : float
        The team's exact W2 at the last grid step.
    time_to_eps : float
        The first grid step with ``w <= eps`` (NaN: not reached).
    path_length : ndarray, shape (n_agents,)
    contacts : int
        Contact events (an agent's turn that merged views with at least one other).
    first_contact : float
        Step of the first contact event (NaN: none).
    T : int
        The run's last step with a hand-out.
    solves : int
        Exact transport solves made (repeated trajectories reuse the previous value).
    """

    steps: np.ndarray
    w: np.ndarray
    w_agents: np.ndarray
    ergodic: np.ndarray
    coverage: np.ndarray
    w2: float
    time_to_eps: float
    path_length: np.ndarray
    contacts: int
    first_contact: float
    T: int
    solves: int


def _curve(steps_of, P, grid, fn):
    """``fn`` of the points reached by each grid step (the previous value reused while no point is added)."""
    out, last_n, last, solves = np.full(len(grid), math.nan), -1, math.nan, 0
    for i, t in enumerate(grid):
        n = int(np.searchsorted(steps_of, t, side="right"))
        if n != last_n:
            last, last_n, solves = (fn(P[:n]) if n else math.nan), n, solves + (1 if n else 0)
        out[i] = last
    return out, solves


def run_metrics(result, grid: np.ndarray, *, radius: float, eps: float, K: int = 20,
                agent_curves: bool = False) -> RunMetrics:
    """The metrics of ``result`` on the step grid ``grid`` (exact W1 at every grid step; W2 at the last)."""
    from .ergodic import FourierBasis, ergodic_metric

    grid = np.asarray(grid, dtype=np.int64)
    if grid.ndim != 1 or grid.size == 0 or np.any(np.diff(grid) <= 0) or grid[0] < 1:
        raise ValueError("grid must be a non-empty increasing array of steps >= 1")
    if not radius > 0 or not eps > 0:
        raise ValueError(f"radius and eps must be > 0, got {radius!r} and {eps!r}")
    Y, n_a = result.samples, result.scenario.n_agents
    st, P = trajectory(result)
    order = np.argsort(st, kind="stable")
    st, P = st[order], P[order]
    w, solves = _curve(st, P, grid, lambda Q: w1(Q, Y))
    basis = FourierBasis(result.scenario.domain, K)
    erg, _ = _curve(st, P, grid, lambda Q: ergodic_metric(basis, Q, Y))
    cov, _ = _curve(st, P, grid, lambda Q: coverage(Q, Y, radius))
    w_agents = np.full((len(grid), n_a), math.nan)
    for k in range(n_a):
        sk, Pk = trajectory(result, k)
        g = grid if agent_curves else grid[-1:]
        vals, s = _curve(sk, Pk, g, lambda Q: w1(Q, Y))
        w_agents[len(grid) - len(g):, k], solves = vals, solves + s
    n_last = int(np.searchsorted(st, grid[-1], side="right"))
    ev = [c.step for c in result.contacts]
    return RunMetrics(
        steps=grid, w=w, w_agents=w_agents, ergodic=erg, coverage=cov,
        w2=w2(P[:n_last], Y) if n_last else math.nan, time_to_eps=time_to(grid, w, eps),
        path_length=path_lengths(result), contacts=len(ev), first_contact=float(min(ev)) if ev else math.nan,
        T=int(result.T), solves=solves + (1 if n_last else 0))
