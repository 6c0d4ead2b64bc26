"""Transport solvers: :func:`solve`, the choice of the exact solver, and the list of registered ones.

The solver contract (:class:`TransportSolver`, :func:`finish`) is in :mod:`otbench.transport.base`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InputError, InputTypeError
from .base import DEFAULT_MEMORY_BYTES, TransportSolver, check_cost_taken, check_problem, finish  # noqa: F401  (the contract lived here first)
from .problem import TransportProblem
from .result import TransportResult

__all__ = ["TransportSolver", "solve", "transport_solvers", "pick_exact", "exact_choice", "DENSE_PAIRS", "MULTISCALE_PAIRS", "SHARED_DENSE_PAIRS", "DEFAULT_MEMORY_BYTES", "finish"]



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


#: Pairs (``n * m``, after the shared mass is removed) up to which "exact" solves densely. Beyond it the
#: multilevel shortlist was the faster on DOTmark's images at 64² (benchmarks/bench_dotmark.py): W2², 2-16.7 M
#: pairs, 0.99-8.4 s against ot.emd2's 1.9-106 s (results/transport/dotmark_real.txt); W1 after the
#: reduction, about 4 M pairs, 1.8-9.9 s against dense emd's 2.6-26.4 s on the same reduced problems
#: (results/transport/dotmark_real_rule_emd64.txt). Below it (32², 1 M pairs) dense emd stays.
DENSE_PAIRS = 2_000_000
#: W2² goes to ``grid-flow`` (the three-layer graph of the squared cost, solvers/transport/grid.py) when its graph
#: has at most ``1 / GRID_RATIO`` of the pairs (image-like data: ``2 N**3`` arcs against ``N**4`` pairs) and the
#: problem has at least :data:`GRID_MIN_PAIRS` pairs. Measured on DOTmark's images (benchmarks/bench_dotmark.py,
#: results/transport/dotmark_grid_flow.txt): 32², 1/16 of the pairs, 0.05-0.11 s against dense emd's 0.8-2.8 s;
#: 64², 1/32, 0.35-2.3 s against ot.emd2's 2.5-29.7 s.
GRID_RATIO = 8
GRID_MIN_PAIRS = 65_536
#: W1 with shared mass removed (image-like data): from :data:`SHARED_DENSE_PAIRS` up to ``MULTISCALE_PAIRS``
#: pairs of the reduced problem the shortlist starts from a coarse plan (``init = "multiscale"``), beyond it from
#: multilevel potentials. Measured on DOTmark's images (one pair a class, medians of 3, the two resolutions side
#: by side on the two cores): at 64² (reduced 0.8-4.1 M pairs) 0.09-1.41 s against the multilevel start's or
#: dense emd's 0.24-1.97 s, faster on 9 of 10 classes (GRFsmooth 0.78 against 0.55 s; Shapes 0.24 against
#: 1.09 s, MicroscopyImages 0.094 against 0.235 s); at 32² (0.18-0.28 M) 0.024-0.052 s against dense emd's
#: 0.034-0.082 s, 9 of 10. 128² (about 64 M pairs) keeps the multilevel start.
MULTISCALE_PAIRS = 16_000_000
#: W1 with shared mass removed: up to these pairs of the reduced problem, dense emd (small problems).
SHARED_DENSE_PAIRS = 100_000
#: The parameters grid-flow shares with the other exact solvers: a caller's other parameters keep the rule off it.
GRID_PARAMS = frozenset({"keep_plan", "time_limit"})


def exact_choice(problem: TransportProblem, memory_bytes: float = DEFAULT_MEMORY_BYTES, *,
                 grid: bool = True) -> tuple[str, dict]:
    """The solver and the parameters of ``solve(problem, "exact")`` (the rule of :func:`pick_exact`).

    Returns
    -------
    (str, dict)
        The registered solver's name and the parameters the rule sets (``shared``, ``init``); a caller's own
        parameters override them. ``grid = False`` leaves out rule 0 (grid-flow).
    """
    from ..registry import get_solver

    if grid and _grid_flow_fits(problem, memory_bytes):
        return "grid-flow", {}
    shared = problem.cost == "euclidean"
    n, m = problem.n, problem.m
    reduced = problem
    if shared:
        from .base import Support
        from .shared import SharedMass

        sh = SharedMass(Support(problem).problem)
        shared = sh.applies
        n, m = sh.sizes()
        reduced = sh.problem if sh.applies else problem
    extra = {"shared": True} if shared else {}
    if shared and SHARED_DENSE_PAIRS < n * m <= MULTISCALE_PAIRS:
        return "emd-shortlist", {**extra, "init": "multiscale"}
    dense_ok = reduced is None or get_solver("emd").fits(reduced, memory_bytes)[0]
    if n * m <= DENSE_PAIRS:
        return ("emd", extra) if dense_ok else ("emd-shortlist", extra)
    return "emd-shortlist", {**extra, "init": "multilevel"}


def three_layer_arcs(problem: TransportProblem) -> int:
    """Arcs of the three-layer graph of the squared cost (:mod:`otbench.transport.lattice`): ``n K1 + m K2``
    with ``K1`` distinct ``y[:, 0]`` and ``K2`` distinct ``x[:, 1]``."""
    return problem.n * len(np.unique(problem.y[:, 0])) + problem.m * len(np.unique(problem.x[:, 1]))


def _grid_flow_fits(problem: TransportProblem, memory_bytes: float) -> bool:
    """Rule 0 of :func:`pick_exact`: W2² on image-like data, grid-flow installed and within ``memory_bytes``."""
    pairs = problem.n * problem.m
    if problem.cost != "sqeuclidean" or pairs < GRID_MIN_PAIRS or GRID_RATIO * three_layer_arcs(problem) > pairs:
        return False
    from ..registry import get_solver

    try:  # (not list_solvers: it reads every plugin's package version, ~17 ms a call)
        solver = get_solver("grid-flow")
    except InputError:  # unknown here, or a requirement missing
        return False
    return solver.fits(problem, memory_bytes)[0]


def pick_exact(problem: TransportProblem, memory_bytes: float = DEFAULT_MEMORY_BYTES) -> str:
    """The exact solver ``solve(problem, "exact")`` runs, by a rule on the problem's size and cost.

    0. W2² (``cost = "sqeuclidean"``) on image-like data: ``"grid-flow"`` (LEMON's network simplex on the
       three-layer graph of the separable cost, coarse to fine) when that graph has at most
       ``1 / GRID_RATIO`` of the ``n * m`` pairs (:func:`three_layer_arcs`; points whose coordinates take
       few distinct values), ``n * m >= GRID_MIN_PAIRS``, and it fits ``memory_bytes``. A call of
       :func:`solve` with parameters grid-flow does not take (others than ``keep_plan``, ``time_limit``)
       skips this rule.
    1. W1 (``cost = "euclidean"``, a metric) where some point carries mass in both ``a`` and ``b``: the
       solver gets ``shared = True`` (:class:`~otbench.transport.shared.SharedMass`: the common mass stays in
       place, ``W1(a, b) = W1((a-b)+, (b-a)+)``; on a pixel grid about a quarter of the pairs); the sizes
       below are the reduced problem's. W2² is never reduced (not a metric). Reduced to between
       :data:`SHARED_DENSE_PAIRS` and :data:`MULTISCALE_PAIRS` pairs, ``"emd-shortlist"`` with
       ``init = "multiscale"`` (a coarse plan's support as the first arcs: the faster on DOTmark's images at
       32² and 64²).
    2. ``"emd"`` (dense network simplex) when ``n * m <= DENSE_PAIRS`` and its dense matrices fit
       ``memory_bytes``;
    3. else ``"emd-shortlist"`` with ``init = "multilevel"`` (potentials from coarser grids pick the first
       arcs; the all-pairs dual check makes it exact), or with its default ``init`` where the problem is
       small but the dense matrices do not fit ``memory_bytes``.

    Every answer is certified on the problem given, whatever the rule picks
    (:meth:`~otbench.transport.base.TransportSolver.solve`). :func:`exact_choice` gives the parameters too.
    """
    return exact_choice(problem, memory_bytes)[0]


def solve(problem: TransportProblem, solver: str | TransportSolver = "exact", /, *,
          memory_bytes: float = DEFAULT_MEMORY_BYTES, **params: Any) -> TransportResult:
    """W (eq. 1) of ``problem``, for its cost (W1 or W2², ``problem.cost``), with a certified interval.

    Parameters
    ----------
    problem : TransportProblem
    solver : str or TransportSolver
        A registered transport solver's name, or ``"exact"`` (default): the
        rule of :func:`pick_exact` (``"grid-flow"`` for W2² on images, ``"emd"`` or ``"emd-shortlist"``, for W1
        without the mass both measures hold at the same points).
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
        solver, chosen = exact_choice(problem, memory_bytes)
        if solver == "grid-flow" and set(params) - GRID_PARAMS:
            solver, chosen = exact_choice(problem, memory_bytes, grid=False)
        params = {**chosen, **params}
    obj = _instance(solver, params)
    check_cost_taken(obj, problem)
    return obj.solve(problem, **params)
