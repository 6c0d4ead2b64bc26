"""A step's exact W re-solved from the previous step's plan and potentials, certified independently.

Along a trace the problem of step ``t + 1`` is step ``t``'s with one point
added and a few moved (:mod:`otbench.bound.trace`), so the last solve's plan
support and its exactly feasible ``(u, v)``
(:class:`otbench.bound.incremental.IncrementalCertificate`, already carried
onto the new problem) are close to optimal. :class:`WarmSolve` runs the
shortlist method of ``solvers/transport/shortlist.py`` from them:

1. arcs: each point's ``k`` nearest partners from both sides, the full rows
   of heavy points, a north-west-corner plan and the carried plan's support
   (:func:`otbench.transport.arcs.initial_arcs`);
2. POT's sparse network simplex started from the carried ``(u, v)`` (its
   ``alpha_init``/``beta_init``: a spanning tree of the arcs of smallest
   reduced cost under them), on the points with mass, at cost scale 1;
3. the all-pairs reduced-cost check; violated arcs join the shortlist and 2-3
   repeat, each solve started from the previous one's potentials.

Each :meth:`WarmSolve.certificate` is :func:`otbench.transport.certificate.certify`
of the current plan and potentials on the full problem: the potentials made
exactly feasible by c-transforms, the plan rounded onto the marginals. The
interval is that theorem's, whatever the warm start was; a warm start changes
the work, never what is proven. Unlike the registered solver, the simplex's
potentials are not re-solved on the plan's support
(:func:`otbench.transport.tree.plan_potentials`, most of a re-solve's time on
the paper preset): the certificate bounds their rounding either way, and a
gap left open falls back to the registered solver (:func:`otbench.bound.trace.certify_series`).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from .observer import verdict
from ..transport.arcs import absent, initial_arcs, simplex_on_arcs
from ..transport.certificate import certify, reduced_cost_violations
from ..transport.problem import TransportProblem

__all__ = ["WarmSolve", "check_warm", "settled", "warm_row"]

#: Largest number of arcs in the heavy points' full rows of the first shortlist (the shortlist solver's default).
MAX_FULL_ARCS = 20_000_000
#: Network simplex iterations per sparse solve (the shortlist solver's default).
MAX_ITER = 1_000_000_000


class WarmSolve:
    """Shortlist rounds on ``problem`` started from a carried plan support and potentials.

    Parameters
    ----------
    problem : TransportProblem
        The step's problem (the samples' masses all positive, as in a trace).
    plan_rows, plan_cols : arrays of int, or None
        The carried plan's support, in ``problem``'s indices (rows past ``problem.n`` are dropped).
    potentials : (u, v), or None
        Potentials of ``problem`` to start the first solve from (``None``: cold), in its units.
    k : int
        Nearest partners per point in the first shortlist.
    add_per_row : int
        Violated arcs added per row and column per round.
    tol : float
        Reduced-cost tolerance of the all-pairs check, relative to the cost scale.
    """

    def __init__(self, problem: TransportProblem, plan_rows=None, plan_cols=None, potentials=None, *,
                 k: int = 20, add_per_row: int = 20, tol: float = 1e-12) -> None:
        self.problem = problem
        self.rows_in = np.flatnonzero(problem.a > 0)
        full = problem
        if len(self.rows_in) < problem.n:
            full = TransportProblem(problem.x[self.rows_in], problem.a[self.rows_in], problem.y, problem.b,
                                    cost=problem.cost)
        self.sub = full.normalized()  # POT's simplex has absolute tolerances: cost scale 1, total 1
        self.scale = full.cost_scale  # (the points with mass set it: the same as problem's)
        init = None
        if plan_rows is not None:
            where = np.full(problem.n, -1, np.int64)
            where[self.rows_in] = np.arange(len(self.rows_in))
            r = np.asarray(plan_rows, np.int64)
            c = np.asarray(plan_cols, np.int64)
            keep = r < problem.n
            r, c = where[r[keep]], c[keep]
            init = (r[r >= 0], c[r >= 0])
        self.keys = initial_arcs(self.sub, int(k), MAX_FULL_ARCS, init)
        self.warm = None
        if potentials is not None:
            u, v = potentials
            self.warm = (np.asarray(u, float)[self.rows_in] / self.scale, np.asarray(v, float) / self.scale)
        self.add_per_row, self.tol = int(add_per_row), float(tol)
        self.rounds, self.closed, self.ok = 0, False, True
        self._flow = self._pots = None

    def round(self) -> bool:
        """One sparse solve and the all-pairs check; ``True`` once no pair is violated beyond ``tol`` that the
        shortlist lacks (the plan is then optimal to the simplex's tolerance) or the simplex failed (:attr:`ok`)."""
        if self.closed:
            return True
        self.rounds += 1
        r, c, f, _, u, v, code = simplex_on_arcs(self.sub, self.keys, MAX_ITER, self.warm)
        if code != 1:
            self.ok, self.closed = False, True
            return True
        self._flow, self._pots, self.warm = (r, c, f), (u, v), (u, v)
        vr, vc, _ = reduced_cost_violations(self.sub, u, v, self.tol * self.sub.cost_scale, per_row=self.add_per_row)
        new = absent(self.keys, vr * self.sub.m + vc)
        if len(new) == 0:
            self.closed = True
        else:
            self.keys = np.insert(self.keys, np.searchsorted(self.keys, new), new)
        return self.closed

    def certificate(self):
        """:func:`otbench.transport.certificate.certify` of the last round's plan and potentials on the full
        problem (``None`` before a round succeeded)."""
        import scipy.sparse as sp

        if self._flow is None:
            return None
        p = self.problem
        r, c, f = self._flow
        plan = sp.coo_array((f * p.total, (self.rows_in[r], c)), shape=(p.n, p.m))
        u = np.full(p.n, -np.inf)  # (rows without mass: recomputed by the certificate's c-transform)
        u[self.rows_in] = self._pots[0] * self.scale
        return certify(p, plan, (u, self._pots[1] * self.scale))


def check_warm(warm, carry: str) -> bool:
    """``warm`` resolved against ``carry`` (``None``: warm with the incremental carry), or an ``InputError``
    for ``warm = True`` with the full carry (it carries no ``u``) or a ``warm`` that is not a bool."""
    if warm is None:
        return carry == "incremental"
    if not isinstance(warm, bool):
        raise InputError(f"warm must be True, False or None, got {warm!r}")
    if warm and carry != "incremental":
        raise InputError(f"warm needs carry = 'incremental' (both potentials carried), got carry = {carry!r}")
    return warm


def settled(lower, upper, bound, tol, rtol) -> tuple[bool, bool, bool]:
    """``(done, decided, violation)``: done when the verdict is decided and the interval is narrow enough."""
    decided, violation = verdict(lower, upper, bound, tol)
    return decided and upper - lower <= rtol * abs(upper), decided, violation


def warm_row(it, carried, lower, upper, tol, rtol, quick, quick_k: int, quick_rounds: int = 1):
    """A step the carried interval left open, re-solved from the carried plan and potentials
    (:class:`otbench.bound.resolve.WarmSolve`); ``(w, lower, upper, decided, violation, solved, refined, done)``.

    ``quick``: ``quick_rounds`` rounds (``quick_k`` nearest arcs a point) first, fewer where the all-pairs check
    finds no arc to add; their certificate is taken if it settles the step (``refined``, the quick re-solve);
    then rounds until the shortlist holds every violated pair, and ``solved`` where that certificate closes the gap (:func:`~otbench.transport.result.gap_tolerance`), ``w`` the certified
    plan's cost. ``done`` is false where it stays open: the caller solves it with the registered solver.
    Every certificate's plan and potentials are carried.
    """
    from ..transport.result import gap_tolerance

    prob = it.problem
    keep = carried.rows < prob.n
    ws = WarmSolve(prob, carried.rows[keep], carried.cols[keep], (carried.u, carried.v),
                   k=quick_k if quick else 20)
    decided, violation = verdict(lower, upper, it.bound, tol)
    w, refined = 0.5 * (lower + upper), False
    if quick:
        for _ in range(quick_rounds):
            if ws.round():
                break
        cert = ws.certificate()
        if cert is None:
            return w, lower, upper, decided, violation, False, False, False
        carried.keep(prob, cert.plan, cert.potentials)
        refined, lower, upper = True, max(lower, cert.lower), min(upper, cert.upper)
        done, decided, violation = settled(lower, upper, it.bound, tol, rtol)
        w = 0.5 * (lower + upper)
        if done:
            return w, lower, upper, decided, violation, False, True, True
    while not ws.round():
        pass
    cert = ws.certificate()
    if not ws.ok or cert is None:
        return w, lower, upper, decided, violation, False, refined, False
    carried.keep(prob, cert.plan, cert.potentials)
    if not (cert.lower <= cert.upper and cert.upper - cert.lower <= gap_tolerance(cert.lower)):
        return w, lower, upper, decided, violation, False, refined, False
    value = min(max(cert.cost, cert.lower), cert.upper)
    lower, upper = max(lower, cert.lower), min(upper, cert.upper)
    decided, violation = verdict(lower, upper, it.bound, tol)
    return value, lower, upper, decided, violation, True, refined, True
