"""The per-step transport LP (eq. 6-7): problem, result and solver contract.

Agent ``k`` at its new position hands out the mass ``m`` of one robot point to
the sample points at least transport cost:

.. math::

    \\min_{\\pi} \\sum_j \\pi_j d_j \\quad \\text{s.t.} \\quad
    \\pi_j \\ge 0,\\quad \\sum_j \\pi_j = m,\\quad \\pi_j \\le \\min(n^k_t(y_j), 1/M).

Masses are exact integers here: one unit is ``1/(M*N)`` of the total mass, a
sample starts with ``M`` units and a full step hands out ``N`` units. Solvers
receive the problem in these units and return a plan in these units; a solver
working in floating point must scale the problem itself and round its answer
back with a mass-preserving rounding.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .plugin import Plugin

__all__ = ["StepProblem", "StepLPResult", "BaseSolver", "check_plan", "STATUSES", "step_kernels"]

#: Status values a solver may report. Only ``"optimal"`` plans are used as they are.
STATUSES = ("optimal", "infeasible", "failed", "timeout", "unavailable")


@dataclass(frozen=True, eq=False)
class StepProblem:
    """One instance of LP (7).

    Attributes
    ----------
    distances : ndarray of float64, shape (N,)
        ``d_j = ||x^k_{t+1} - y_j||``.
    weights : ndarray of int64, shape (N,)
        The agent's view ``n^k_t(y_j)`` in units (read-only).
    cap : int
        The per-point limit ``1/M`` in units (``N``).
    mass : int
        The mass to hand out in units: ``N``, or what the view still holds if
        that is less (the last step).
    nearest : ndarray of int64, optional
        A hint solvers may use and need not: the first few points of positive
        weight in increasing (distance, index) order, i.e. a prefix of the
        order in which Proposition 1 fills them (``None`` when not known). It
        may be too short to take the whole mass. The engine passes a view of
        its own buffer, valid while the solver runs: copy what you keep.
    kernels : bool
        Whether a solver and :func:`check_plan` may call the engine's compiled
        (numba) kernels for this problem (keyword only, default True). The
        engine passes False on a run without compiled kernels (``path="auto"``
        on the numpy reference, or numba unavailable), where calling them would
        compile them; the built-in greedy then runs its numpy code, with the
        same answer bit for bit.
    """

    distances: np.ndarray
    weights: np.ndarray
    cap: int
    mass: int
    nearest: np.ndarray | None = None
    kernels: bool = field(default=True, kw_only=True)

    @property
    def capacities(self) -> np.ndarray:
        """``min(n_j, cap)`` for every point, int64."""
        return np.minimum(self.weights, self.cap)

    @property
    def size(self) -> int:
        """Number of sample points ``N``."""
        return len(self.distances)


@dataclass(frozen=True, eq=False)
class StepLPResult:
    """What every per-step solver returns (like scipy's ``OptimizeResult``).

    Attributes
    ----------
    indices : ndarray of int64
        Sample points that receive mass, increasing.
    units : ndarray of int64
        Mass they receive, in units (same length as ``indices``, all > 0).
    objective : float
        ``sum(units * distances[indices])`` (units x distance).
    status : str
        One of :data:`STATUSES`.
    message : str
        The solver's own status text.
    nit : int
        Iterations reported by the solver (0 if it reports none).
    solve_time : float
        Seconds spent solving.
    compile_time : float
        Seconds spent building/compiling the model (modelling layers), else 0.
    extra : dict
        Solver-specific information (raw objective, residuals, ...).
    """

    indices: np.ndarray
    units: np.ndarray
    objective: float
    status: str = "optimal"
    message: str = ""
    nit: int = 0
    solve_time: float = 0.0
    compile_time: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """Whether the status is ``"optimal"``."""
        return self.status == "optimal"


_INT64 = np.dtype(np.int64)
_NDARRAY = np.ndarray
_KERNELS: list = []


def _kernels():
    """The compiled kernels, or ``None`` without numba (imported on first use)."""
    if not _KERNELS:
        from .steplp_kernels import load

        _KERNELS.append(load())
    return _KERNELS[0]


def step_kernels(problem: StepProblem | None = None):
    """The compiled kernels for the step LP: ``None`` without numba, or for a ``problem`` whose
    :attr:`StepProblem.kernels` is False (a run without compiled kernels)."""
    if problem is not None and not problem.kernels:
        return None
    return _KERNELS[0] if _KERNELS else _kernels()


def check_plan(problem: StepProblem, result: StepLPResult) -> str | None:
    """Check that a plan is feasible for the problem, exactly (integer units).

    Returns ``None`` when it is, else a sentence saying what is wrong.

    With numba installed, int64 plans are first checked by a compiled kernel
    (:func:`otbench.steplp_kernels.plan_is_feasible`, the same checks in integers);
    a plan it does not pass is checked again here to say what is wrong.
    Where ``problem.kernels`` is False, only the numpy checks run.
    """
    idx, units = result.indices, result.units
    kern = step_kernels(problem)
    w = problem.weights
    if (
        kern is not None
        and type(idx) is _NDARRAY
        and type(units) is _NDARRAY
        and idx.dtype == _INT64
        and units.dtype == _INT64
        and type(w) is _NDARRAY
        and w.dtype == _INT64
        and idx.ndim == 1
        and w.ndim == 1
        and idx.shape == units.shape
        and w.shape == problem.distances.shape
    ):
        try:
            if kern.plan_is_feasible(idx, units, w, problem.cap, problem.mass):
                return None
        except (OverflowError, TypeError):  # cap or mass beyond int64: check below
            pass
    if not isinstance(idx, np.ndarray) or not isinstance(units, np.ndarray):
        return f"indices and units must be numpy arrays, got {type(idx).__name__} and {type(units).__name__}"
    if idx.dtype.kind not in "iu" or units.dtype.kind not in "iu":
        return f"indices and units must be integer arrays (units of 1/(M*N)), got {idx.dtype} and {units.dtype}"
    if idx.shape != units.shape or idx.ndim != 1:
        return f"indices and units must be 1-d of one length, got {idx.shape} and {units.shape}"
    if idx.size == 0:
        return "empty plan" if problem.mass > 0 else None
    if idx.min() < 0 or idx.max() >= problem.size:
        return "plan index out of range"
    if idx.size > 1 and np.any(np.diff(idx) <= 0):
        return "plan indices must be strictly increasing"
    if units.min() <= 0:
        return "plan units must be positive"
    total = int(units.sum())
    if total != problem.mass:
        return f"plan hands out {total} units, not {problem.mass}"
    over = units > np.minimum(problem.weights[idx], problem.cap)
    if over.any():
        j = int(idx[np.argmax(over)])
        return f"plan exceeds the capacity of point {j}"
    return None


class BaseSolver(Plugin):
    """Base class of the per-step solvers in ``solvers/step/``.

    A solver file defines one class named ``Solver`` deriving from this one,
    with literal class attributes:

    ``name``
        Registry name (``otbench explore --solver NAME``).
    ``requirements``
        Importable module names it needs (checked without importing them).
    ``exact``
        Whether it returns the LP optimum (up to rounding), not an approximation.
    ``schema``
        Each parameter's :class:`~otbench.plugin.Param` (default, kind, range, one
        line of doc), checked at construction; ``parameters = defaults(schema)``.
    ``parameters``
        Default keyword parameters, overridable at construction.
    ``tolerance``
        Relative objective gap to the optimum the solver promises.

    and a method ``solve(problem: StepProblem) -> StepLPResult``. Heavy imports
    go inside methods, so that listing solvers never imports them.
    """

    name: ClassVar[str] = ""
    requirements: ClassVar[tuple[str, ...]] = ()
    exact: ClassVar[bool] = True
    parameters: ClassVar[dict[str, Any]] = {}
    tolerance: ClassVar[float] = 0.0
    description: ClassVar[str] = ""

    def __init__(self, **params: Any) -> None:
        self.params = self._merge(params, dict(self.parameters))
        self.check_schema(self.params)

    def solve(self, problem: StepProblem) -> StepLPResult:  # pragma: no cover - abstract
        raise NotImplementedError
