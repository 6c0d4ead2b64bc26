"""Scaling, rounding and certifying floating-point answers to the per-step LP.

Solvers in ``solvers/`` that work in floating point share this path:

1. :func:`scale_problem` — keep only the points that can take mass and write the
   LP in well-scaled unknowns ``x_j = pi_j / m`` (so ``0 <= x_j <= c_j/m`` and
   ``sum x = 1``) with costs ``d_j / d_scale``. Raw masses of ~1e-7 make
   interior-point and first-order solvers stop early or report wrong optima
   (see NOTES); in these units every number is of order one.
2. the solver solves it;
3. :func:`finish` — check the float answer's feasibility, map it back to exact
   integer units with a mass-preserving rounding (:func:`round_to_units`), and
   certify optimality with the LP's dual (:func:`dual_bound`), so that no
   second solver is needed to know an answer is right.

LP (7) has the dual ``max_tau  m*tau - sum_j c_j * max(0, tau - d_j)``: one
threshold distance ``tau``. For any ``tau`` this is a lower bound on the
optimum (weak duality); at the distance of the farthest point that receives
mass in an optimal plan it equals the optimum (complementary slackness: every
nearer point is full, every farther one empty). So ``primal - dual_bound(tau)``
with ``tau`` read off the plan is a certificate: zero (up to rounding) exactly
when the plan is optimal.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .steplp import StepLPResult, StepProblem, check_plan

__all__ = ["ScaledLP", "scale_problem", "round_to_units", "dual_bound", "certify", "Certificate", "finish"]


@dataclass(frozen=True, eq=False)
class ScaledLP:
    """LP (7) restricted to the points that can take mass, in scaled units.

    Attributes
    ----------
    index : ndarray of int64
        The eligible sample indices (capacity > 0), increasing.
    cost : ndarray of float64
        ``d_j / d_scale`` for those points.
    upper : ndarray of float64
        ``c_j / m``, the upper bounds of ``x_j``.
    d_scale : float
        The distance scale (largest eligible distance, or 1 if all are 0).
    """

    index: np.ndarray
    cost: np.ndarray
    upper: np.ndarray
    d_scale: float

    @property
    def n(self) -> int:
        """Number of unknowns."""
        return len(self.index)


def scale_problem(problem: StepProblem) -> ScaledLP:
    """Scale LP (7) for a floating-point solver (see the module docstring)."""
    caps = problem.capacities
    index = np.flatnonzero(caps > 0).astype(np.int64)
    d = np.asarray(problem.distances[index], dtype=np.float64)
    d_scale = float(d.max()) if d.size and d.max() > 0 else 1.0
    return ScaledLP(index=index, cost=d / d_scale, upper=caps[index] / problem.mass, d_scale=d_scale)


def round_to_units(problem: StepProblem, lp: ScaledLP, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Map a float answer ``x`` of the scaled LP to integer units, preserving the mass exactly.

    Each ``x_j * m`` is clipped to ``[0, c_j]`` and floored; the units still
    missing go one each to the points with the largest fractional parts (ties:
    nearer, then lower index) that have room, and any remainder nearest-first.
    Excess (from a solver overshooting the total) is taken back farthest-first.

    Returns
    -------
    (indices, units)
        Strictly increasing sample indices and their positive units.
    """
    caps = problem.capacities[lp.index]
    d = np.asarray(problem.distances)[lp.index]
    want = np.clip(np.nan_to_num(np.asarray(x, dtype=np.float64), nan=0.0) * problem.mass, 0.0, caps)
    base = np.floor(want + 1e-9).astype(np.int64)
    base = np.minimum(base, caps)
    short = problem.mass - int(base.sum())
    if short > 0:
        frac = want - base
        room = base < caps
        order = np.lexsort((lp.index, d, -frac))
        order = order[room[order]]
        take = order[:short]
        base[take] += 1
        short -= len(take)
        if short > 0:  # the answer was far off: fill nearest-first
            for j in np.lexsort((lp.index, d)):
                add = min(short, int(caps[j] - base[j]))
                base[j] += add
                short -= add
                if short == 0:
                    break
    elif short < 0:
        for j in np.lexsort((lp.index, -d)):
            sub = min(-short, int(base[j]))
            base[j] -= sub
            short += sub
            if short == 0:
                break
    keep = base > 0
    return lp.index[keep], base[keep]


def dual_bound(problem: StepProblem, tau: float) -> float:
    """The dual objective ``m*tau - sum_j c_j * max(0, tau - d_j)`` (units x distance).

    A lower bound on the optimum of LP (7) for every ``tau`` (weak duality).
    """
    caps = problem.capacities
    d = np.asarray(problem.distances)
    return float(problem.mass * tau - np.dot(caps, np.maximum(0.0, tau - d)))


@dataclass(frozen=True)
class Certificate:
    """How good an integer plan is, judged without a second solver.

    Attributes
    ----------
    feasible : bool
        The plan satisfies every constraint exactly (integer units).
    message : str
        What is wrong when it is not feasible.
    objective : float
        ``sum units_j * d_j`` (units x distance).
    threshold : float
        ``tau``: the largest distance that receives mass.
    dual : float
        :func:`dual_bound` at ``tau``.
    gap : float
        ``(objective - dual) / (m * d_scale)``: 0 at the optimum, and never
        negative beyond rounding; scale-free.
    """

    feasible: bool
    message: str
    objective: float
    threshold: float
    dual: float
    gap: float


def certify(problem: StepProblem, indices: np.ndarray, units: np.ndarray) -> Certificate:
    """Check feasibility exactly and bound the optimality gap by the dual."""
    plan = StepLPResult(indices=indices, units=units, objective=0.0)
    msg = check_plan(problem, plan)
    if msg is not None:
        return Certificate(False, msg, float("nan"), float("nan"), float("nan"), float("inf"))
    d = np.asarray(problem.distances)
    objective = float(np.dot(units, d[indices])) if len(indices) else 0.0
    tau = float(d[indices].max()) if len(indices) else 0.0
    dual = dual_bound(problem, tau)
    caps = problem.capacities
    d_scale = float(d[caps > 0].max()) if np.any(caps > 0) else 1.0
    scale = problem.mass * (d_scale if d_scale > 0 else 1.0)
    return Certificate(True, "", objective, tau, dual, max(0.0, objective - dual) / scale)


def finish(
    problem: StepProblem,
    lp: ScaledLP,
    x: np.ndarray | None,
    *,
    status: str,
    message: str,
    tolerance: float,
    feas_tol: float = 1e-6,
    nit: int = 0,
    solve_time: float = 0.0,
    compile_time: float = 0.0,
    extra: dict | None = None,
) -> StepLPResult:
    """Turn a float answer of the scaled LP into a checked :class:`StepLPResult`.

    The float answer must satisfy the scaled constraints within ``feas_tol``
    (bounds and total); the rounded integer plan must be exactly feasible and
    its dual gap at most ``tolerance`` (plus 1e-12 for rounding). Otherwise the
    status becomes ``"failed"`` and the message says why: no wrong plan is
    ever passed on as optimal.
    """
    t0 = time.perf_counter()
    info = dict(extra or {})
    empty = np.empty(0, np.int64)
    if status != "optimal" or x is None:
        return StepLPResult(empty, empty, float("nan"), status, message, nit, solve_time, compile_time, info)
    x = np.asarray(x, dtype=np.float64)
    if x.shape != (lp.n,) or not np.all(np.isfinite(x)):
        return StepLPResult(empty, empty, float("nan"), "failed", f"{message}; answer has wrong shape or NaN",
                            nit, solve_time, compile_time, info)
    viol = max(
        float(np.max(-x, initial=0.0)),
        float(np.max(x - lp.upper, initial=0.0)),
        abs(float(x.sum()) - 1.0),
    )
    info["float_violation"] = viol
    info["float_objective"] = float(np.dot(lp.cost, x)) * lp.d_scale * problem.mass
    if viol > feas_tol:
        return StepLPResult(empty, empty, float("nan"), "failed",
                            f"{message}; answer violates the constraints by {viol:.3g} > {feas_tol:g}",
                            nit, solve_time, compile_time, info)
    idx, units = round_to_units(problem, lp, x)
    cert = certify(problem, idx, units)
    info["dual_gap"] = cert.gap
    info["threshold"] = cert.threshold
    info["round_seconds"] = time.perf_counter() - t0
    if not cert.feasible:
        return StepLPResult(empty, empty, float("nan"), "failed", f"{message}; rounded plan: {cert.message}",
                            nit, solve_time, compile_time, info)
    if cert.gap > tolerance + 1e-12:
        return StepLPResult(idx, units, cert.objective, "failed",
                            f"{message}; dual gap {cert.gap:.3g} exceeds the tolerance {tolerance:g}",
                            nit, solve_time, compile_time, info)
    return StepLPResult(idx, units, cert.objective, "optimal", message, nit, solve_time, compile_time, info)
