"""Certified intervals for a sequence of transport problems, carried from one solve to the next.

Along an exploration the true W changes a little per step: a robot point is
added, the unspent mass moves with its agent, masses are renormalised. The
last exact solve's plan and potentials, adapted to the new problem, still
certify an interval ``lower <= W <= upper`` (weak duality and a feasible plan,
:func:`otbench.transport.certificate.certify`):

* the plan: rows keep their index (new rows are appended, a row's point may
  move), and it is rounded onto the new marginals (Altschuler-Weed-Rigollet);
* the potentials: ``v`` of the samples as carried, and ``v`` with each
  ``v_j`` shifted by how much the cost (W1 or W2², the problem's) from ``y_j`` to the moved row it is
  most tightly attached to changed (which keeps that row's reduced costs
  where they were), each made feasible by a c-transform (``u = v^c``); the
  better of the two lower bounds is kept.

Only the steps whose interval does not decide what is asked need a solve.
"""

from __future__ import annotations

import numpy as np

from .certificate import as_coo_parts
from .problem import TransportProblem, cost_between

__all__ = ["CarriedCertificate"]


def attached_shift(v: np.ndarray, old: np.ndarray, new: np.ndarray) -> np.ndarray:
    """``v`` with each column shifted by the cost change of the moved row it is most tightly attached to.

    ``old``, ``new``: the moved rows' costs to every column before and after the move, shape ``(k, m)``.
    A column's row is the one of smallest reduced cost ``C_ij - u_i - v_j`` at the old positions, ``u_i``
    the c-transform ``min_j (C_ij - v_j)``.
    """
    reduced = old - v[None, :]
    reduced -= reduced.min(axis=1, keepdims=True)
    attached = np.argmin(reduced, axis=0)
    return v + (new - old)[attached, np.arange(len(v))]


class CarriedCertificate:
    """The plan and sample potentials of the last exact solve, ready to bound the next problem.

    Rows are identified by index: row ``i`` of the next problem is row ``i``
    of the solved one (its point may have moved, its mass changed), rows past
    the solved problem's are new. The samples (``y``, ``b``) never change.
    """

    def __init__(self) -> None:
        self.x: np.ndarray | None = None
        self.rows = self.cols = self.mass = None
        self.v: np.ndarray | None = None

    @property
    def ready(self) -> bool:
        """Whether a solve has been carried."""
        return self.v is not None

    def keep(self, problem: TransportProblem, plan, v: np.ndarray) -> None:
        """Carry ``plan`` (any scipy.sparse or dense plan) and the sample potentials ``v`` of ``problem``."""
        self.x = np.array(problem.x)
        self.rows, self.cols, self.mass = as_coo_parts(plan)
        self.v = np.array(v, dtype=np.float64)

    def _plan_for(self, problem: TransportProblem):
        import scipy.sparse as sp

        keep = self.rows < problem.n
        return sp.coo_array((self.mass[keep], (self.rows[keep], self.cols[keep])), shape=(problem.n, problem.m))

    def _candidate_vs(self, problem: TransportProblem) -> list[np.ndarray]:
        """Sample potentials to try: the carried ``v``, and ``v`` with each sample's entry shifted by the
        distance change of the moved row it is most tightly attached to (the smallest reduced cost
        ``C_ij - u_i - v_j`` at the carried positions, ``u_i`` the carried c-transform)."""
        n = min(len(self.x), problem.n)
        carries = np.zeros(n, bool)
        carries[self.rows[self.rows < n]] = True  # a row that sent nothing constrains nothing
        moved = np.flatnonzero(np.any(self.x[:n] != problem.x[:n], axis=1) & carries)
        if len(moved) == 0:
            return [self.v]
        old = cost_between(self.x[moved], problem.y, problem.power)
        new = cost_between(problem.x[moved], problem.y, problem.power)
        return [self.v, attached_shift(self.v, old, new)]

    def interval(self, problem: TransportProblem) -> tuple[float, float]:
        """``(lower, upper)`` on ``W(problem)`` from what was carried (``(-inf, inf)`` before any solve)."""
        if not self.ready:
            return -np.inf, np.inf
        from .certificate import dual_value, feasible_potentials, round_to_marginals, upper_bound

        upper = upper_bound(problem, round_to_marginals(problem, self._plan_for(problem))[0])
        lower = max(dual_value(problem, *feasible_potentials(problem, v=v)) for v in self._candidate_vs(problem))
        return lower, upper

    def plan_init(self, problem: TransportProblem):
        """The carried plan's support as a plan on ``problem`` (a warm start for a shortlist solver)."""
        return self._plan_for(problem) if self.ready else None
