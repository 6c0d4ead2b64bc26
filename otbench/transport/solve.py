"""Transport solvers: :func:`solve`, the choice of the exact solver, and the list of registered ones.

The solver contract (:class:`TransportSolver`, :func:`finish`) is in :mod:`otbench.transport.base`.
"""

from __future__ import annotations

from typing import Any

from ..errors import InputError, InputTypeError
from .base import DEFAULT_MEMORY_BYTES, TransportSolver, check_cost_taken, check_problem, finish  # noqa: F401  (the contract lived here first)
from .problem import TransportProblem
from .result import TransportResult

__all__ = ["TransportSolver", "solve", "transport_solvers", "pick_exact", "DEFAULT_MEMORY_BYTES", "finish"]



def transport_solvers():
    """:class:`~otbench.registry.SolverInfo` of every registered transport solver."""
    from ..registry import list_solvers

    return list_solvers(problem="transport")


def _instance(solver, params) -> TransportSolver:
    from ..registry import get_solver

    if isinstance(solver, TransportSolver):
        return solver
    if not isinstance(solver, str):
        raise InputTypeError(f"solver must be a transport solver name or a TransportSolver, got {type(solver).__name__}")
    obj = get_solver(solver)
    if not isinstance(obj, TransportSolver):
        raise InputError(f"solver {solver!r} solves the per-step LP, not a transport problem; "
                         f"transport solvers: {', '.join(i.name for i in transport_solvers() if i.available)}")
    return obj


def pick_exact(problem: TransportProblem, memory_bytes: float = DEFAULT_MEMORY_BYTES) -> str:
    """``"emd"`` when its dense matrices fit ``memory_bytes``, else ``"emd-shortlist"``."""
    from ..registry import get_solver

    ok, _ = get_solver("emd").fits(problem, memory_bytes)
    return "emd" if ok else "emd-shortlist"


def solve(problem: TransportProblem, solver: str | TransportSolver = "exact", /, *,
          memory_bytes: float = DEFAULT_MEMORY_BYTES, **params: Any) -> TransportResult:
    """W (eq. 1) of ``problem``, for its cost (W1 or W2², ``problem.cost``), with a certified interval.

    Parameters
    ----------
    problem : TransportProblem
    solver : str or TransportSolver
        A registered transport solver's name, or ``"exact"`` (default): ``"emd"``
        when its dense cost matrix and plan fit ``memory_bytes``, else
        ``"emd-shortlist"``.
    memory_bytes : float
        Memory budget for ``"exact"``'s choice.
    **params
        The solver's parameters (see ``otbench solvers``), e.g. ``potentials_init``. ``problem`` and
        ``solver`` are positional-only, so that a solver's own parameter may be named ``solver``
        (``highs-ot``'s HiGHS method).

    Returns
    -------
    TransportResult

    Raises
    ------
    ValueError
        One line naming the solver and the cost when the solver cannot take ``problem.cost``
        (its ``costs``), before any work.
    """
    check_problem(problem)
    if solver == "exact":
        solver = pick_exact(problem, memory_bytes)
    obj = _instance(solver, params)
    check_cost_taken(obj, problem)
    return obj.solve(problem, **params)
