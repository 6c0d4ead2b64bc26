"""The metrics of one exploration run, the same for every strategy (definitions: ``docs/compare.md``).

Pure numerics: a run's trajectory and the map's samples in, arrays and frozen
results out. The *trajectory measure* of a set of agents at step ``t`` is the
uniform measure on the positions ``x^k_i`` they reached at steps ``i = 1..t``
(one point per agent-step with a hand-out: the points where each robot point's
mass was placed), repeated points counted with their multiplicity. The map is
the uniform measure on the ``N`` samples.

* ``w``: exact W1 (Euclidean cost) between the team's trajectory measure and the
  map, by the project's certified exact transport solvers (:func:`w1_series`:
  POT's network simplex, dense (``"emd"``) for small problems, on a shortlist of
  arcs (``"emd-shortlist"``) warm-started along the step grid for large ones;
  every value certified by feasible duals to 1e-9 relative); ``w_agent``: the
  same for each agent's own trajectory measure;
* ``w2``: exact W2 (squared Euclidean cost, square root of the optimum) by the
  certified shortlist of :mod:`otbench.compare.w2`;
* ``ergodic``: the ergodic metric of Mathew & Mezić (:mod:`otbench.ergodic`);
* ``coverage``: the map mass within ``radius`` of some visited point;
* ``time_to``: the first grid step with ``w <= eps``;
* ``path_length``, ``contacts``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["trajectory", "step_grid", "w1", "w1_series", "w2", "coverage", "path_lengths", "time_to", "RunMetrics",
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
        raise InputError(f"every must be an integer >= 1, got {every!r}")
    return np.unique(np.append(np.arange(every, M + 1, every), M)).astype(np.int64)


#: Largest ``n x m`` solved by the dense network simplex (``"emd"``); larger ones go to the shortlist solver
#: (``"emd-shortlist"``), warm-started from the previous grid step's plan. On the paper's map (seed 0, every
#: 500th step, one shared core) one dense solve of 1100-8900 merged points against 1600 samples took 0.9-148 s
#: (Lloyd's 3046 points: 148 s; the random walk's 8899: 131 s), the shortlist 1.6-16 s on the same problems.
DENSE_MAX = 1_000_000


def _merged(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct points, in order of first appearance, and their multiplicities (an exact reduction of a
    uniform measure; the distinct points of a prefix are a prefix of the distinct points)."""
    P = np.asarray(points, dtype=np.float64)
    if len(P) == 0:
        return P.reshape(0, 2), np.empty(0)
    pts, first, counts = np.unique(P, axis=0, return_index=True, return_counts=True)
    order = np.argsort(first, kind="stable")
    return pts[order], counts[order].astype(np.float64)


def _w1_problem(points, samples):
    from ..transport.problem import TransportProblem

    pts, c = _merged(points)
    return TransportProblem(pts, c / c.sum(), samples, np.full(len(samples), 1.0 / len(samples)))


def w1_series(prefixes, samples: np.ndarray, *, dense_max: int = DENSE_MAX):
    """Exact, certified W1 of a growing trajectory measure at each of ``prefixes`` (arrays of points, each
    extending the previous one); returns ``(values, plan)``, ``plan`` the last solve's optimal plan.

    Problems with ``n * m <= dense_max`` go to ``"emd"``; larger ones to ``"emd-shortlist"`` with
    ``init = "multiscale"`` (the first shortlist from an exact plan between both measures on coarse grids)
    and the previous solve's plan as ``plan_init`` (:class:`otbench.transport.carry.CarriedCertificate`):
    they change the work, never the value, which is certified by the solver's all-pairs dual check to
    1e-9 relative. Measured against the previous seeds (the kNN shortlist with the carried plan, the first
    solve seeded by binned points): ``benchmarks/compare_metric_cost.py``, ``results/compare/metric_cost/``.
    """
    from ..transport.carry import CarriedCertificate
    from ..transport.solve import solve

    carried, vals, plan = CarriedCertificate(), [], None
    for P in prefixes:
        if len(P) == 0:
            vals.append(math.nan)
            continue
        prob = _w1_problem(P, samples)
        if prob.n * prob.m <= dense_max:
            res = solve(prob, "emd")
        else:
            res = solve(prob, "emd-shortlist", init="multiscale", plan_init=carried.plan_init(prob))
        if res.status != "optimal":
            raise RuntimeError(f"exact W1 not certified: status {res.status} ({res.message})")
        carried.keep(prob, res.plan, res.potentials[1])
        vals.append(float(res.value))
        plan = res.plan
    return np.array(vals, dtype=np.float64), plan


def w1(points: np.ndarray, samples: np.ndarray) -> float:
    """Exact, certified W1 between the uniform measure on ``points`` and on ``samples``."""
    return float(w1_series([points], samples)[0][0])


def w2(points: np.ndarray, samples: np.ndarray, arcs_init=None) -> float:
    """Exact, certified W2 (``sqrt`` of the optimal squared-Euclidean cost) between the uniform measures
    on ``points`` and ``samples``, by :func:`otbench.compare.w2.w2_shortlist` (the transport layer with
    ``cost="sqeuclidean"``; ``arcs_init``: extra arcs ``(rows, cols)`` over the merged points, e.g. the W1
    plan's support)."""
    from .w2 import w2_shortlist

    pts, c = _merged(points)
    if len(pts) == 0:
        return math.nan
    Y = np.asarray(samples, float)
    return w2_shortlist(pts, c / c.sum(), Y, np.full(len(Y), 1.0 / len(Y)), arcs_init=arcs_init).distance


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


def _w_curve(steps_of, P, grid, Y):
    """The exact W1 curve on ``grid`` (one solve per distinct prefix, warm-started along the grid); also the
    number of solves and the last solve's plan (over the merged points of all of ``P`` up to ``grid[-1]``)."""
    ns = np.searchsorted(steps_of, grid, side="right")
    distinct = [int(n) for n in np.unique(ns) if n > 0]
    vals, plan = w1_series([P[:n] for n in distinct], Y)
    by_n = dict(zip(distinct, vals))
    return np.array([by_n.get(int(n), math.nan) for n in ns]), len(distinct), plan


def run_metrics(result, grid: np.ndarray, *, radius: float, eps: float, K: int = 20,
                agent_curves: bool = False, with_w2: bool = True, with_agents: bool = True) -> RunMetrics:
    """The metrics of ``result`` on the step grid ``grid`` (exact W1 at every grid step; W2 at the last,
    NaN unless ``with_w2``; each agent's W1 at the last (or every, ``agent_curves``) step, NaN unless
    ``with_agents``)."""
    from ..ergodic import FourierBasis, ergodic_metric

    grid = np.asarray(grid, dtype=np.int64)
    if grid.ndim != 1 or grid.size == 0 or np.any(np.diff(grid) <= 0) or grid[0] < 1:
        raise InputError("grid must be a non-empty increasing array of steps >= 1")
    if not radius > 0 or not eps > 0:
        raise InputError(f"radius and eps must be > 0, got {radius!r} and {eps!r}")
    Y, n_a = result.samples, result.scenario.n_agents
    st, P = trajectory(result)
    order = np.argsort(st, kind="stable")
    st, P = st[order], P[order]
    w, solves, plan = _w_curve(st, P, grid, Y)
    basis = FourierBasis(result.scenario.domain, K)
    erg, _ = _curve(st, P, grid, lambda Q: ergodic_metric(basis, Q, Y))
    cov, _ = _curve(st, P, grid, lambda Q: coverage(Q, Y, radius))
    w_agents = np.full((len(grid), n_a), math.nan)
    for k in range(n_a if with_agents else 0):
        sk, Pk = trajectory(result, k)
        g = grid if agent_curves else grid[-1:]
        vals, s, _ = _w_curve(sk, Pk, g, Y)
        w_agents[len(grid) - len(g):, k], solves = vals, solves + s
    n_last = int(np.searchsorted(st, grid[-1], side="right"))
    arcs = None
    if plan is not None and n_last:
        from ..transport.certificate import as_coo_parts

        arcs = as_coo_parts(plan)[:2]  # (the W1 plan at the last grid step: rows are the same merged points)
    ev = [c.step for c in result.contacts]
    return RunMetrics(
        steps=grid, w=w, w_agents=w_agents, ergodic=erg, coverage=cov,
        w2=w2(P[:n_last], Y, arcs) if n_last and with_w2 else math.nan, time_to_eps=time_to(grid, w, eps),
        path_length=path_lengths(result), contacts=len(ev), first_contact=float(min(ev)) if ev else math.nan,
        T=int(result.T), solves=solves + (1 if n_last and with_w2 else 0))
