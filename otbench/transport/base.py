"""The contract of a transport solver (``solvers/transport/*.py``): its base class and the helpers that finish an answer.

It imports nothing of the registry, so that :mod:`otbench.registry` can import it
(and :mod:`otbench.transport.solve`, which looks solvers up there, imports both).
"""

from __future__ import annotations

import math
import time
import tracemalloc
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..plugin import Plugin
from ..errors import InputError, InputTypeError
from .certificate import as_coo_parts, certify
from .problem import COSTS, TransportProblem
from .result import TransportResult, gap_tolerance

__all__ = ["TransportSolver", "Answer", "Support", "check_problem", "check_cost_taken", "Clock", "finish",
           "DEFAULT_MEMORY_BYTES", "within_memory"]

#: Memory the dense exact solver may use by default (cost matrix and plan) before "exact" picks the shortlist.
DEFAULT_MEMORY_BYTES = 2 * 2**30


@dataclass(frozen=True)
class Answer:
    """What a solver's :meth:`TransportSolver._solve` found, in the indices of the problem it was given.

    Attributes
    ----------
    plan : array or scipy.sparse or None
        A non-negative plan (approximate marginals allowed: it is rounded).
    potentials : (u, v) or None
        Approximate dual potentials; either may be ``None``.
    status : str or None
        ``None``: the certificate decides ("optimal" or ``open_status``);
        ``"failed"`` or ``"timeout"``: kept whatever the certificate says.
    open_status : str
        The status when the certificate does not close: ``"approximate"`` or
        ``"timeout"`` (a budget stopped the solver).
    message, iterations, info
        Passed on to the :class:`~otbench.transport.result.TransportResult`.
    """

    plan: Any = None
    potentials: tuple | None = None
    status: str | None = None
    open_status: str = "approximate"
    message: str = ""
    iterations: int | None = None
    info: dict | None = None


class Support:
    """A problem without its points of zero mass, and the way back.

    Every solver sees only the points that carry mass (``problem``); its plan
    and potentials are lifted back (zero rows and columns; potentials of the
    dropped points recomputed by the certificate's c-transforms).
    """

    def __init__(self, full: TransportProblem) -> None:
        self.full = full
        self.rows = np.flatnonzero(full.a > 0)
        self.cols = np.flatnonzero(full.b > 0)
        self.whole = len(self.rows) == full.n and len(self.cols) == full.m
        self.problem = full if self.whole else TransportProblem(
            full.x[self.rows], full.a[self.rows], full.y[self.cols], full.b[self.cols], cost=full.cost)

    def plan_in(self, plan: Any):
        """A plan of the full problem restricted to the support (a sparse plan, in the support's indices)."""
        import scipy.sparse as sp

        if plan is None or self.whole:
            return plan
        r, c, d = as_coo_parts(plan)
        ri, cj = np.full(self.full.n, -1), np.full(self.full.m, -1)
        ri[self.rows], cj[self.cols] = np.arange(len(self.rows)), np.arange(len(self.cols))
        keep = (r < self.full.n) & (c < self.full.m)
        r, c, d = ri[r[keep]], cj[c[keep]], d[keep]
        ok = (r >= 0) & (c >= 0)
        return sp.coo_array((d[ok], (r[ok], c[ok])), shape=(self.problem.n, self.problem.m))

    def potentials_in(self, pots):
        """Potentials ``(u, v)`` of the full problem restricted to the support (each may be ``None``)."""
        if pots is None:
            return pots
        u, v = pots  # (a pair: TransportSolver._check_potential_pairs)
        u = None if u is None else _potential("u", u, self.full.n)
        v = None if v is None else _potential("v", v, self.full.m)
        if self.whole:
            return u, v
        return (None if u is None else u[self.rows]), (None if v is None else v[self.cols])

    def plan_out(self, plan: Any):
        """A plan of the support as a plan of the full problem (zero rows and columns for the dropped points)."""
        import scipy.sparse as sp

        if plan is None or self.whole:
            return plan
        r, c, d = as_coo_parts(plan)
        return sp.coo_array((d, (self.rows[r], self.cols[c])), shape=(self.full.n, self.full.m))

    def potentials_out(self, pots):
        """Potentials of the support as potentials of the full problem (``-inf`` where dropped: the
        certificate recomputes those)."""
        if pots is None or self.whole:
            return pots
        u, v = pots
        uu = None if u is None else _spread(u, self.rows, self.full.n)
        vv = None if v is None else _spread(v, self.cols, self.full.m)
        return uu, vv


def _potential(name: str, p: Any, k: int) -> np.ndarray:
    try:
        arr = np.asarray(p, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InputTypeError(f"potentials_init: {name} must be an array of numbers: {exc}") from None
    if arr.shape != (k,):
        raise InputError(f"potentials_init: {name} must have shape ({k},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"potentials_init: {name} must be finite (no NaN or inf)")
    return arr


def _spread(p, idx, k) -> np.ndarray:
    out = np.full(k, -np.inf)
    out[idx] = np.asarray(p, dtype=np.float64).reshape(-1)
    return out


def within_memory(need: float, memory_bytes: float, what: str) -> tuple[bool, str]:
    """A solver's ``fits`` answer for a need of ``need`` bytes: ``(True, "")`` within ``memory_bytes``, else
    ``(False, "<what> <need> GiB > budget <budget> GiB")`` (``what`` names the arrays and the verb, e.g.
    ``"dense plan needs about"``)."""
    if need > memory_bytes:
        return False, f"{what} {need / 2**30:.2f} GiB > budget {memory_bytes / 2**30:.2f} GiB"
    return True, ""


class TransportSolver(Plugin):
    """Base class of the transport solvers in ``solvers/transport/`` (``problem = "transport"``).

    A solver file defines ``Solver`` (or a list ``SOLVERS``) deriving from this
    class, with literal class attributes ``name`` (unique across both kinds),
    ``requirements`` (module names, checked without importing them), ``exact``,
    ``costs`` (the problem costs it solves, of :data:`~otbench.transport.problem.COSTS`;
    ``("euclidean",)`` unless it says more), ``parameters`` (defaults), ``sampling`` (for approximate solvers: the
    schedule a bench sweeps, e.g. ``{"epsilon": (...), "max_iter": (...)}``) and
    ``description``, and the methods :meth:`fits`, :meth:`check` and
    :meth:`_solve`. Heavy imports go inside methods.

    :meth:`solve` is the same for every solver: it checks the problem and the
    parameters, drops the points of zero mass (:class:`Support`), calls
    :meth:`_solve` on what is left (for a solver with a ``shared`` parameter
    set and a metric cost, less the mass both measures hold at the same
    points: :meth:`_solve_shared`), and certifies the answer on the full
    problem (:func:`otbench.transport.certificate.certify`), so that every
    solver's interval is proven the same way.
    """

    name: ClassVar[str] = ""
    problem: ClassVar[str] = "transport"
    requirements: ClassVar[tuple[str, ...]] = ()
    exact: ClassVar[bool] = True
    #: The costs (``TransportProblem.cost``) this solver takes; :meth:`solve` refuses the others.
    costs: ClassVar[tuple[str, ...]] = ("euclidean",)
    parameters: ClassVar[dict[str, Any]] = {}
    sampling: ClassVar[dict[str, tuple]] = {}
    tolerance: ClassVar[float] = 0.0
    description: ClassVar[str] = ""
    #: Parameters given in the full problem's indices, restricted to the support before :meth:`_solve`.
    _plan_params: ClassVar[tuple[str, ...]] = ("plan_init",)
    _potential_params: ClassVar[tuple[str, ...]] = ("potentials_init",)
    #: Whether ``potentials_init`` must give both ``u`` and ``v`` (a network simplex starts from a pair).
    potentials_both: ClassVar[bool] = False

    def __init__(self, **params: Any) -> None:
        self.params = self._merge(params, dict(self.parameters))

    def fits(self, problem: TransportProblem, memory_bytes: float = DEFAULT_MEMORY_BYTES) -> tuple[bool, str]:
        """Whether this solver can take ``problem`` within ``memory_bytes``, and if not, why."""
        return True, ""

    def check(self, params: dict[str, Any]) -> None:
        """``ValueError`` naming a parameter outside its range, before any work (default: none checked)."""

    def _check_potential_pairs(self, params: dict[str, Any]) -> None:
        """``potentials_init`` (each of :attr:`_potential_params`) is a pair ``(u, v)``, both given where
        :attr:`potentials_both`; their shapes and values are checked against the problem later."""
        for key in self._potential_params:
            init = params.get(key)
            if init is None:
                continue
            try:
                pair = not isinstance(init, str) and len(init) == 2
            except TypeError:
                pair = False
            if not pair:
                raise InputError(f"{key} must be a pair (u, v) of arrays (either may be None), got {type(init).__name__}")
            if self.potentials_both and any(w is None for w in init):
                raise InputError(f"{key}: {self.name} starts from a pair (u, v), both given")

    def solve(self, problem: TransportProblem, **params: Any) -> TransportResult:
        """Solve ``problem``; ``params`` override the instance's parameters for this call."""
        check_cost_taken(self, check_problem(problem))
        p = self._merge(params)
        self.check_schema(p)
        self._check_potential_pairs(p)
        self.check(p)
        clock = Clock()
        support = Support(problem)
        p = {**p, **{k: support.plan_in(p[k]) for k in self._plan_params if p.get(k) is not None},
             **{k: support.potentials_in(p[k]) for k in self._potential_params if p.get(k) is not None}}
        answer = self._solve_shared(support.problem, p, clock)
        cert = certify(problem, support.plan_out(answer.plan), support.potentials_out(answer.potentials))
        return finish(problem, self.name, clock, cert, answer, keep_plan=bool(p.get("keep_plan", True)))

    def _solve_shared(self, problem: TransportProblem, p: dict[str, Any], clock: Clock) -> Answer:
        """:meth:`_solve` on ``problem``, or with ``p["shared"]`` (a solver that takes it) and a metric cost
        on ``problem`` less the mass ``a`` and ``b`` hold at the same points
        (:class:`~otbench.transport.shared.SharedMass`), the answer lifted back to ``problem``'s indices.

        A warm start (``plan_init``, ``potentials_init``) is in ``problem``'s indices: with one the problem is
        solved whole."""
        warm = any(p.get(k) is not None for k in (*self._plan_params, *self._potential_params))
        if not p.get("shared") or problem.cost != "euclidean" or warm:
            return self._solve(problem, p, clock)
        from .shared import SharedMass

        sh = SharedMass(problem)
        if not sh.applies:
            return self._solve(problem, p, clock)
        answer = Answer(message="a == b point by point: no mass to move") if sh.problem is None else \
            self._solve(sh.problem, p, clock)
        n, m = sh.sizes()
        info = {**(answer.info or {}), "shared": {"mass": sh.shared, "n": n, "m": m}}
        return Answer(plan=sh.plan_out(answer.plan), potentials=sh.potentials_out(answer.potentials),
                      status=answer.status, open_status=answer.open_status, message=answer.message,
                      iterations=answer.iterations, info=info)

    def _solve(self, problem: TransportProblem, params: dict[str, Any], clock: Clock) -> Answer:  # pragma: no cover
        """Solve ``problem`` (every mass ``> 0``) with the merged, checked ``params``."""
        raise NotImplementedError


def check_problem(problem: object) -> TransportProblem:
    """``problem`` itself if it is a :class:`TransportProblem`, else a ``TypeError``."""
    if not isinstance(problem, TransportProblem):
        raise InputTypeError(f"problem must be a TransportProblem, got {type(problem).__name__}")
    return problem


def check_cost_taken(solver: TransportSolver | type, problem: TransportProblem) -> None:
    """An ``InputError`` naming the solver and the problem's cost unless ``solver.costs`` holds it."""
    if problem.cost not in solver.costs:
        raise InputError(f"solver {solver.name!r} cannot take cost {problem.cost!r} (it takes: "
                         f"{', '.join(solver.costs)}; costs: {', '.join(COSTS)})")


class Clock:
    """Wall time and (when tracemalloc is on) the traced peak of one solve."""

    def __init__(self) -> None:
        self.tracing = tracemalloc.is_tracing()
        if self.tracing:
            tracemalloc.reset_peak()
        self.t0 = time.perf_counter()

    def seconds(self) -> float:
        return time.perf_counter() - self.t0

    def peak(self) -> int | None:
        return tracemalloc.get_traced_memory()[1] if self.tracing else None


def _status(cert, answer: Answer) -> tuple[str, str]:
    """The status and message of an answer from its certificate.

    ``lower > upper`` contradicts the proof of both bounds: "failed", named.
    Otherwise a given "failed"/"timeout" is kept; else "optimal" when the
    gap is within :func:`~otbench.transport.result.gap_tolerance`, and
    ``answer.open_status`` when it is not.
    """
    lower, upper, message = cert.lower, cert.upper, answer.message
    if lower > upper:
        return "failed", f"broken certificate: lower {lower!r} > upper {upper!r} ({message})"
    closed = math.isfinite(upper) and math.isfinite(lower) and upper - lower <= gap_tolerance(lower)
    if answer.status is not None:
        return answer.status, message
    if closed:
        return "optimal", message
    return answer.open_status, message


def finish(problem: TransportProblem, name: str, clock: Clock, cert, answer: Answer, *,
           keep_plan: bool = True) -> TransportResult:
    """The :class:`TransportResult` of a solve from its certificate (status by :func:`_status`).

    ``value`` is the certified plan's cost (to rounding), kept within ``[lower, upper]``.
    """
    status, message = _status(cert, answer)
    value = min(max(cert.cost, cert.lower), cert.upper) if math.isfinite(cert.cost) else cert.upper
    err = cert.marginal_error
    return TransportResult(
        value=float(value), lower=float(cert.lower), upper=float(cert.upper), status=status,
        solver=name, iterations=answer.iterations, seconds=clock.seconds(), certificate_seconds=cert.seconds,
        peak_memory=clock.peak(), marginal_error=float(0.0 if math.isnan(err) else err), message=message,
        plan=cert.plan if keep_plan else None, potentials=cert.potentials, info=answer.info or {},
        quantity=problem.quantity,
    )
