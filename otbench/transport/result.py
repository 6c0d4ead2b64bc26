"""One result type for every transport answer, for either cost: a value, what it is, and a certified interval."""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from ..errors import InputError

__all__ = ["TransportResult", "STATUSES", "QUANTITIES", "OPTIMAL_RTOL", "gap_tolerance"]

#: What a solve can end as.
STATUSES = ("optimal", "approximate", "failed", "timeout")
#: What ``value`` can be, and the distance it gives: W1 itself, or W2² (the squared-cost OT value) and W2 its root.
QUANTITIES = {"W1": ("W1", 1), "W2^2": ("W2", 2)}

#: An interval with ``upper - lower <= OPTIMAL_RTOL * max(lower, TINY)`` certifies the optimum.
OPTIMAL_RTOL = 1e-9
#: The floor of :func:`gap_tolerance`: the smallest positive normal float (W = 0 needs a gap of 0).
TINY = float(np.finfo(float).tiny)


def gap_tolerance(lower: float) -> float:
    """The largest gap ``upper - lower`` that still certifies an optimum: ``1e-9 * max(lower, TINY)``.

    Relative to the certified lower bound, so that ``status == "optimal"``
    implies ``|value - W| <= 1e-9 W`` for every ``value`` in the interval;
    no absolute floor tied to the cost scale (W = 0, identical measures, is
    "optimal" only with a gap of 0).
    """
    return OPTIMAL_RTOL * max(lower, TINY)


@dataclass(frozen=True, eq=False)
class TransportResult:
    """One transport solve: ``lower <= W <= upper``, both certified.

    ``W`` is the optimal value of the problem's cost: ``quantity`` says which
    (``"W1"`` for the Euclidean cost, ``"W2^2"`` for the squared one). The
    distance (W1, or W2 = the square root of W2²) and its certified interval are
    :attr:`distance` and :attr:`distance_interval`.

    Attributes
    ----------
    value : float
        Best estimate of W, within ``[lower, upper]``: the cost of the
        certified plan (to rounding); ``inf`` without a plan.
    lower : float
        A float ``<= W``: weak duality with dual potentials made exactly
        feasible by c-transforms, the dual value rounded down
        (:mod:`otbench.transport.certificate`); ``-inf`` if none.
    upper : float
        A float ``>= W``: the cost of the plan (an approximate plan is first
        rounded onto the marginals, Altschuler-Weed-Rigollet), rounded up, plus
        what its remaining marginal error can cost; ``inf`` if none.
    status : str
        ``"optimal"`` (the certificate proves ``upper - lower`` within
        :func:`gap_tolerance`: ``value`` is within ``1e-9 W`` of W),
        ``"approximate"`` (a valid interval, not tight), ``"failed"`` (no
        answer, or a certificate that contradicts itself) or ``"timeout"``.
        The interval ``[lower, upper]`` contains W whatever the status.
    solver : str
        Registry name of the solver.
    iterations : int or None
        Iterations (simplex pivots are not reported by POT: ``None``; rounds for emd-shortlist).
    seconds : float
        Wall time of the whole solve, certificate included.
    certificate_seconds : float
        Part of ``seconds`` spent on the certificate (c-transforms, rounding, plan cost).
    peak_memory : int or None
        Peak bytes traced by ``tracemalloc`` during the solve (numpy allocations;
        not the C++ solvers' own), ``None`` unless the caller had started tracemalloc.
    marginal_error : float
        L1 violation of the raw plan's marginals before rounding (0 for an exact plan up to rounding).
    message : str
        What the solver said.
    plan : scipy.sparse.coo_array or None
        A plan on the marginals (the rounded one for approximate solvers), when kept.
    potentials : tuple of ndarray or None
        Feasible duals ``(u, v)`` behind ``lower``.
    info : dict
        Solver-specific numbers (e.g. arcs and rounds of emd-shortlist).
    quantity : str
        What ``value``, ``lower`` and ``upper`` are: ``"W1"`` or ``"W2^2"`` (:data:`QUANTITIES`).
    """

    value: float
    lower: float
    upper: float
    status: str
    solver: str
    iterations: int | None = None
    seconds: float = 0.0
    certificate_seconds: float = 0.0
    peak_memory: int | None = None
    marginal_error: float = 0.0
    message: str = ""
    plan: Any = None
    potentials: tuple[np.ndarray, np.ndarray] | None = None
    info: dict | None = None
    quantity: str = "W1"

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise InputError(f"status must be one of {', '.join(STATUSES)}, got {self.status!r}")
        if self.quantity not in QUANTITIES:
            raise InputError(f"quantity must be one of {', '.join(QUANTITIES)}, got {self.quantity!r}")

    @property
    def distance_name(self) -> str:
        """The distance the value gives: ``"W1"`` or ``"W2"``."""
        return QUANTITIES[self.quantity][0]

    def _root(self, w: float, direction: float = 0.0) -> float:
        """``w`` for W1; for W2², ``sqrt(w)`` (0 for ``w <= 0``: W2 >= 0), rounded towards ``direction``
        (``-inf``: a float ``<=`` the exact root, ``inf``: ``>=``, 0: to nearest)."""
        if QUANTITIES[self.quantity][1] == 1 or math.isnan(w):
            return float(w)
        if not w > 0:
            return 0.0
        r = math.sqrt(w)
        if direction and math.isfinite(r) and (Fraction(r) ** 2 > Fraction(w)) == (direction < 0) \
                and Fraction(r) ** 2 != Fraction(w):
            r = math.nextafter(r, direction)
        return r

    @property
    def distance(self) -> float:
        """The distance: ``value`` for W1, ``sqrt(value)`` (W2) for W2²."""
        return self._root(self.value)

    @property
    def distance_interval(self) -> tuple[float, float]:
        """The certified interval on :attr:`distance`: ``(lower, upper)`` for W1, their square roots for W2²
        (rounded outwards, so that they are bounds on W2 too; a lower bound ``<= 0`` or ``-inf`` gives 0,
        as W2 >= 0)."""
        return self._root(self.lower, -math.inf), self._root(self.upper, math.inf)

    @property
    def gap(self) -> float:
        """``upper - lower`` (``inf`` without both bounds)."""
        return float(self.upper - self.lower) if math.isfinite(self.upper - self.lower) else math.inf

    @property
    def relative_gap(self) -> float:
        """``gap / |upper|`` (``inf`` without both bounds, 0 when both are 0)."""
        g = self.gap
        if g == 0.0:
            return 0.0
        return g / abs(self.upper) if self.upper != 0 and math.isfinite(g) else math.inf

    @property
    def certified(self) -> bool:
        """Whether the certificate proves the optimum (``status == "optimal"``)."""
        return self.status == "optimal"

    def to_dict(self) -> dict[str, Any]:
        """The scalar fields (no plan, no potentials) as plain Python values, for JSON (NaN and inf as None)."""
        keys = ("quantity", "value", "lower", "upper", "status", "solver", "iterations", "seconds",
                "certificate_seconds", "peak_memory", "marginal_error", "message")
        out = {k: getattr(self, k) for k in keys}
        d_lo, d_hi = self.distance_interval
        out.update(gap=self.gap, relative_gap=self.relative_gap, certified=self.certified,
                   distance_name=self.distance_name, distance=self.distance, distance_lower=d_lo, distance_upper=d_hi)
        for k, val in list(out.items()):
            if isinstance(val, float) and not math.isfinite(val):
                out[k] = None
        return out
