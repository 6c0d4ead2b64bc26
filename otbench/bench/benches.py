"""The table benches by name (``steplp``, ``explore``): their columns and default settings (run: :mod:`.run`)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..errors import InputError
from .harness import COMMON_COLUMNS
from .machine import MACHINE_COLUMNS

__all__ = ["BENCHES", "BENCH_COLUMNS", "default_settings", "table_columns", "solver_choice", "pick_solvers", "check_bench"]

#: The table benches, in the order ``otbench bench all`` runs them.
BENCHES = ("steplp", "explore")

_S, _F, _I, _NI, _B, _NB = "str", "float64", "int64", "Int64", "bool", "boolean"

#: Columns of each bench after the common ones.
BENCH_COLUMNS = {
    "steplp": {
        "seed": _I,  # the seed of the captured explorations and the random instance (bench_steplp's ``seed``)
        "repeats": _I,  # timed calls asked of each cell (fewer rows where the cell budget ran out)
        "N": _I,
        "step": _I,  # exploration step the instance was captured at (-1: random)
        "n_positive": _I,  # points with positive weight (the LP's real size)
        "exact": _B,  # the solver's own claim (SolverInfo.exact)
        "tolerance": _F,  # the relative gap it promises
        "solve_time": _F,  # the result's own solve_time
        "compile_time": _F,  # the result's own compile_time (model building; cvxpy: 0 after the first call)
        "warmup_seconds": _F,  # wall time of the first warm-up call of the cell
        "warmup_compile_time": _F,  # compile_time reported by that call (cvxpy's compilation)
        "objective": _F,  # units x distance (NaN unless optimal)
        "greedy_objective": _F,  # Proposition 1's optimum of the same instance
        "gap": _F,  # (objective - greedy_objective) / greedy_objective
        "float_violation": _F,  # the float answer's constraint residual (certify.finish), NaN if none
        "dual_gap": _F,  # the dual certificate's gap (certify.finish), NaN if none
        "plan_error": _S,  # what check_plan found wrong with the plan ("" if nothing)
        "nit": _NI,
        "capture_seconds": _F,  # time to build this size's instances (the exploration run, for captured ones)
    },
    "explore": {
        "N": _I,
        "M": _I,
        "n_agents": _I,
        "seed": _I,
        "T": _NI,
        "agent_steps": _NI,  # sum(steps_per_agent)
        "loop_seconds": _F,  # result.timings["wall_seconds"] (the main loop)
        "solve_seconds": _F,  # result.timings["solve_seconds"]
        "seconds_per_agent_step": _F,  # seconds / agent_steps
        "positions_sha1": _S,  # hash of every (step, agent, x, y) row
        "identical_to_greedy": _NB,  # positions equal to greedy's run of the same scenario
        "warmup_seconds": _F,
    },
}

_DEFAULTS = {
    "steplp": {
        "full": dict(sizes=(100, 316, 1000, 1600, 3162, 10000, 31623, 100000), repeats=5, time_limit=60.0, cell_budget=30.0),
        "quick": dict(sizes=(100, 300, 1000), repeats=2, time_limit=20.0, cell_budget=5.0),
    },
    "explore": {
        "full": dict(sizes=((1600, 3000), (6400, 3000)), repeats=3, time_limit=100.0, cell_budget=60.0),
        "quick": dict(sizes=((200, 150), (400, 150)), repeats=1, time_limit=30.0, cell_budget=10.0),
    },
}


def default_settings(bench: str, quick: bool = False) -> dict[str, Any]:
    """The default ``sizes``, ``repeats``, ``time_limit`` and ``cell_budget`` of a bench.

    Parameters
    ----------
    bench : {"steplp", "explore"}
    quick : bool
        The small version (``--quick``, for CI) instead of the full one.

    Returns
    -------
    dict
        ``sizes`` is a tuple of ``N`` (steplp) or of ``(N, M)`` (explore).
    """
    check_bench(bench)
    return dict(_DEFAULTS[bench]["quick" if quick else "full"])


def table_columns(bench: str) -> dict[str, str]:
    """Every column of a bench's table, in order, with its pandas dtype."""
    check_bench(bench)
    return {**COMMON_COLUMNS, **BENCH_COLUMNS[bench], **MACHINE_COLUMNS}


def check_bench(bench: str) -> None:
    """``InputError`` unless ``bench`` is one of :data:`BENCHES`."""
    if bench not in BENCHES:
        raise InputError(f"bench must be one of {', '.join(BENCHES)}; got {bench!r}")


def solver_choice(solvers: Sequence[str] | None, *, exact_only: bool) -> list:
    """The registered per-step solvers asked for, checked.

    Parameters
    ----------
    solvers : sequence of str, str or None
        Registry names; ``None`` is every registered solver (available or not).
    exact_only : bool
        With ``solvers=None``, only the solvers that claim ``exact``.

    Returns
    -------
    list of SolverInfo
        In the order asked for (``None``: the registry's order).

    Raises
    ------
    InputError
        On an unknown name, an empty list or a repeated name.
    """
    from ..registry import list_solvers

    infos = list_solvers()
    if solvers is None:
        return [i for i in infos if i.exact or not exact_only]
    return pick_solvers(infos, solvers, "per-step solver")


def pick_solvers(infos: Sequence, solvers: Sequence[str] | str, what: str) -> list:
    """The entries of ``infos`` (``SolverInfo``) named by ``solvers``, in that order, checked.

    Parameters
    ----------
    infos : sequence of SolverInfo
        The solvers to choose from.
    solvers : sequence of str or str
        The names asked for.
    what : str
        What the solvers are, for the message (e.g. ``"transport solver"``).

    Raises
    ------
    InputError
        On an unknown name (naming the known ones), an empty list or a repeated name.
    """
    by_name = {i.name: i for i in infos}
    solvers = [solvers] if isinstance(solvers, str) else list(solvers)
    unknown = [s for s in solvers if s not in by_name]
    if unknown:
        raise InputError(f"solvers: unknown {what}(s) {', '.join(map(repr, unknown))}; "
                         f"known: {', '.join(sorted(by_name))}")
    if not solvers or len(set(solvers)) != len(solvers):
        raise InputError(f"solvers must be a non-empty list of distinct names, got {solvers!r}")
    return [by_name[s] for s in solvers]
