"""A carried certificate updated one step at a time: only the rows that changed are c-transformed.

:class:`otbench.transport.carry.CarriedCertificate` bounds every step from the
last solve by c-transforms over all pairs (``u = v^c`` then ``v = u^c``, for
two candidate ``v``): four ``n x m`` passes per step. Along a run, though, a
step changes few rows (a robot point is added, one unspent mass per agent
moves); the others keep their point, so their ``u_i`` stays exactly feasible
against the same ``v``. :class:`IncrementalCertificate` keeps an exactly
feasible pair ``(u, v)`` (``u_i + v_j <= C_ij`` for every pair, the
certificate's rounding-down c-transforms) and per step

* gives the new and moved rows ``u_i = v^c_i`` (one pass over those rows);
* where a row with mass moved, also tries two shifted ``v``, each made feasible
  over all pairs by c-transforms
  (:func:`~otbench.transport.certificate.feasible_potentials`: two passes each):
  every column shifted by the change of its distance to the moved row it is
  most tightly attached to (as the transport layer's carry does), and a ``v``
  that follows the row: the columns tight with it (its plan's) take
  ``v_j = C'_rj - u_r`` under its new cost ``C'``, so that it keeps its ``u_r``,
  and the other columns keep ``v_j`` where its new costs allow it and are
  lowered where they do not (the first is the better where one heavy row
  dominates the map, the second where several heavy rows share it: the
  paper's three agents' unspent masses; it is tried only where two or more
  rows with mass moved);
* keeps the better pair (weak duality: :func:`~otbench.transport.certificate.dual_value`)
  as the start of the next step.

The plan side is the transport layer's: the last solve's plan, rows matched by
index, rounded onto the new marginals (a feasible plan, an upper bound). Both
bounds are the certificate module's theorems; only the work is smaller.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..transport.certificate import (awr_completion, as_coo_parts, c_transform_rows, dual_value, feasible_potentials,
                                     round_to_marginals, upper_bound)
from ..transport.carry import attached_shift
from ..transport.problem import TransportProblem, cost_between

__all__ = ["IncrementalCertificate", "TIGHT", "nearest_completion"]

#: Reduced cost, relative to the cost scale, up to which a column counts as tight with a moved row
#: (:meth:`IncrementalCertificate._following`): the certificate's exactly feasible potentials leave the plan's
#: arcs about 1e-13 of the scale from tight.
TIGHT = 1e-9


#: Leftover rows, relative to the largest, that :func:`nearest_completion` carries to their nearest columns.
BIG_LEFTOVER = 1e-9
#: Largest ``(big rows) x (deficit columns)`` that :func:`nearest_completion` sorts.
NEAREST_COMPLETION_PAIRS = 200_000


def nearest_completion(problem: TransportProblem, er: np.ndarray, ec: np.ndarray, orders: dict | None = None):
    """The leftovers ``er`` carried to the deficits ``ec``, each row to the columns nearest it, where several rows
    hold them.

    After the carried plan is scaled down onto a step's marginals, what is left (``er``: the rows added
    since the solve; ``ec``: the columns the scaling emptied, all of them where every mass was renormalised)
    must still be carried. AWR's rank-one plan spreads each row over every column in proportion. With two
    or more such rows, here each row in turn (the largest leftover first) fills the deficits left of the
    columns nearest it, in order of cost, until its leftover is placed: a feasible plan that keeps each
    row's mass near it. Rows of leftovers below :data:`BIG_LEFTOVER` of the largest (the scaling's
    rounding), and whatever rounding leaves, go by AWR's completion; one row, or more than
    :data:`NEAREST_COMPLETION_PAIRS` pairs, is AWR's completion alone. Any non-negative completion keeps the
    rounded plan's :func:`~otbench.transport.certificate.upper_bound` a theorem.

    ``orders``: a dict the caller keeps from step to step, row index -> ``(point, columns by cost from it)``;
    a row whose point is unchanged is not sorted again.

    Returns
    -------
    (rows, cols, mass)
    """
    big = np.flatnonzero(er > BIG_LEFTOVER * er.max()) if len(er) and er.max() > 0 else np.empty(0, np.int64)
    cols = np.flatnonzero(ec > 0)
    if len(big) < 2 or len(big) * len(cols) > NEAREST_COMPLETION_PAIRS:
        return awr_completion(problem, er, ec)
    left, out_r, out_c, out_m = ec.copy(), [], [], []
    rest = er.copy()
    for i in big[np.argsort(-er[big], kind="stable")]:
        order = _by_cost(problem, int(i), orders)
        order = order[left[order] > 0]
        have = left[order]
        before = np.cumsum(have) - have  # what the nearer columns take first
        take = np.clip(er[i] - before, 0.0, have)
        j = order[take > 0]
        out_r.append(np.full(len(j), i))
        out_c.append(j)
        out_m.append(take[take > 0])
        left[j] -= take[take > 0]
        rest[i] = max(er[i] - float(take.sum()), 0.0)
    ec_rest = np.maximum(left, 0.0)
    ri, rj, rm = awr_completion(problem, rest, ec_rest)
    return (np.concatenate(out_r + [ri]), np.concatenate(out_c + [rj]), np.concatenate(out_m + [rm]))


def _by_cost(problem: TransportProblem, i: int, orders: dict | None) -> np.ndarray:
    """Every column, nearest to row ``i``'s point first (ties by index); from ``orders`` where its point is the same."""
    point = problem.x[i]
    if orders is not None and i in orders and np.array_equal(orders[i][0], point):
        return orders[i][1]
    order = np.argsort(cost_between(point[None, :], problem.y, problem.power)[0], kind="stable")
    if orders is not None:
        orders[i] = (point.copy(), order)
    return order


def _rows_against(x: np.ndarray, y: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``u_i = min_j (C_ij - v_j)`` rounded down, for the points ``x`` against ``y`` (masses play no part)."""
    if len(x) == 0:
        return np.empty(0)
    q = TransportProblem(x, np.full(len(x), 1.0 / len(x)), y, np.full(len(y), 1.0 / len(y)))
    return c_transform_rows(q, v)


class IncrementalCertificate:
    """The last solve's plan and an exactly feasible ``(u, v)``, updated step by step.

    Rows are identified by index, as in :class:`otbench.transport.carry.CarriedCertificate`:
    row ``i`` of the next problem is row ``i`` of the last one (its point may
    have moved, its mass changed), rows past it are new; the samples (``y``,
    ``b``) never change. Same interface: :attr:`ready`, :meth:`keep`,
    :meth:`interval`, :meth:`plan_init`.
    """

    def __init__(self) -> None:
        self.x: np.ndarray | None = None  # the points (u, v) are feasible for
        self.u: np.ndarray | None = None
        self.v: np.ndarray | None = None
        self.rows = self.cols = self.mass = None  # the last solve's plan
        self._orders: dict = {}

    @property
    def ready(self) -> bool:
        """Whether a solve has been carried."""
        return self.v is not None

    def keep(self, problem: TransportProblem, plan, potentials) -> None:
        """Carry ``plan`` and the solve's exactly feasible ``potentials = (u, v)`` of ``problem``
        (a :class:`~otbench.transport.result.TransportResult`'s, made feasible by its certificate)."""
        u, v = potentials
        if u is None or v is None:
            raise InputError("potentials must be an exactly feasible pair (u, v), as a certified result holds")
        self.x = np.array(problem.x)
        self.u, self.v = np.array(u, dtype=np.float64), np.array(v, dtype=np.float64)
        self.rows, self.cols, self.mass = as_coo_parts(plan)
        self._orders = {}  # rows added after this solve: their columns by cost (nearest_completion)

    def _plan_for(self, problem: TransportProblem):
        import scipy.sparse as sp

        keep = self.rows < problem.n
        return sp.coo_array((self.mass[keep], (self.rows[keep], self.cols[keep])), shape=(problem.n, problem.m))

    def _moved_rows(self, problem: TransportProblem) -> tuple[np.ndarray, np.ndarray]:
        """``(changed, moved)``: rows that are new or whose point moved, and the moved ones that carry mass."""
        n_old = min(len(self.x), problem.n)
        moved = np.flatnonzero(np.any(self.x[:n_old] != problem.x[:n_old], axis=1))
        changed = np.concatenate([moved, np.arange(n_old, problem.n)])
        return changed, moved[problem.a[moved] > 0]

    def _attached(self, problem: TransportProblem, moved: np.ndarray, old: np.ndarray, new: np.ndarray):
        """The candidate ``(u, v)`` with ``v`` shifted on every column by the change of its distance to the moved
        row it is most tightly attached to (:func:`otbench.transport.carry.attached_shift`, as the transport
        layer's carry does); made exactly feasible over all pairs by c-transforms. ``old``, ``new``: the moved
        rows' costs to every column before and after the move."""
        return feasible_potentials(problem, v=attached_shift(self.v, old, new))

    def _following(self, problem: TransportProblem, moved: np.ndarray, old: np.ndarray, new: np.ndarray):
        """The candidate ``(u, v)`` that follows the rows ``moved`` (see the module docstring; ``old``, ``new`` as
        for :meth:`_attached`).

        ``cap_j = min_r (C'_rj - u_r)`` over the moved rows ``r`` (their new costs ``C'``) is the largest
        ``v_j`` under which every moved row keeps its ``u_r``. A column tight with a moved row (reduced
        cost at most :data:`TIGHT` of the cost scale under the carried pair: where its plan sends) takes
        ``cap_j`` (raised where the row moved away, lowered where it came closer); every other column
        keeps ``v_j`` unless the cap forces it lower. Made exactly feasible over all pairs by
        c-transforms: a candidate, its bound the certificate's whatever the choice.
        """
        v = self.v
        u_moved = self.u[moved][:, None]
        cap = (new - u_moved).min(axis=0)
        tight = ((old - v[None, :] - u_moved) <= TIGHT * problem.cost_scale).any(axis=0)
        return feasible_potentials(problem, v=np.where(tight, cap, np.minimum(v, cap)))

    def interval(self, problem: TransportProblem) -> tuple[float, float]:
        """``(lower, upper)`` on ``W(problem)`` (``(-inf, inf)`` before any solve); the better dual pair is
        kept for the next step."""
        if not self.ready:
            return -np.inf, np.inf
        complete = lambda p, er, ec: nearest_completion(p, er, ec, self._orders)  # noqa: E731
        upper = upper_bound(problem, round_to_marginals(problem, self._plan_for(problem), complete)[0])
        changed, moved = self._moved_rows(problem)
        u = np.empty(problem.n)
        n_old = min(len(self.x), problem.n)
        u[:n_old] = self.u[:n_old]
        u[changed] = _rows_against(problem.x[changed], problem.y, self.v)
        best, lower = (u, self.v), dual_value(problem, u, self.v)
        if len(moved):  # (the moved rows' costs before and after, for both candidates)
            old = cost_between(self.x[moved], problem.y, problem.power)
            new = cost_between(problem.x[moved], problem.y, problem.power)
        # (one moved row: the attached shift follows it already; the second candidate is for rows sharing the map)
        for make in (self._attached, self._following)[:min(len(moved), 2)]:
            cand = make(problem, moved, old, new)
            low2 = dual_value(problem, *cand)
            if low2 > lower:
                best, lower = cand, low2
        self.u, self.v = best
        self.x = np.array(problem.x)
        return max(lower, 0.0), upper

    def plan_init(self, problem: TransportProblem):
        """The carried plan's support as a plan on ``problem`` (a warm start for a shortlist solver)."""
        return self._plan_for(problem) if self.ready else None
