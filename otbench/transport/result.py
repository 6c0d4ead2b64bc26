"""One result type for every transport answer: a value and a certified interval."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError

__all__ = ["TransportResult", "STATUSES", "OPTIMAL_RTOL", "gap_tolerance"]

#: What a solve can end as.
STATUSES = ("optimal", "approximate", "failed", "timeout")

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

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise InputError(f"status must be one of {', '.join(STATUSES)}, got {self.status!r}")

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
        keys = ("value", "lower", "upper", "status", "solver", "iterations", "seconds", "certificate_seconds",
                "peak_memory", "marginal_error", "message")
        out = {k: getattr(self, k) for k in keys}
        out.update(gap=self.gap, relative_gap=self.relative_gap, certified=self.certified)
        for k, val in list(out.items()):
            if isinstance(val, float) and not math.isfinite(val):
                out[k] = None
        return out
