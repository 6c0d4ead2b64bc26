"""The strategy seam: the rule that picks each agent's next goal and makes its hand-out.

A strategy is one class in a file of the ``strategies/`` folder (the folder *is*
the registry, as ``solvers/`` is for the per-step LP): literal metadata and a
:meth:`BaseStrategy.start` that, given the run's state and speed path, returns
the agent turn the loop of :func:`otbench.engine.explore` calls. The paper's
method (``strategies/paper.py``: candidates, the ``h``-horizon tree of eq. 4-5,
the move of eq. 8 and LP 7) is the default; the communication model (eq. 9) is a
separate choice (``Readings.comm``), made by the speed path's ``exchange``.

Where the folder is found: the installed package ``otbench.strategies``, a
checkout's ``strategies/`` beside ``otbench/``, then every folder listed in the
environment variable ``OTBENCH_STRATEGIES_PATH``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from .._folders import folders, scan
from ..errors import InputError, InputTypeError
from .state import RunState, Turn

if TYPE_CHECKING:
    from .speedpath import SpeedPath

__all__ = ["BaseStrategy", "get_strategy", "list_strategies", "strategy_dirs", "TurnFunction"]

#: What :meth:`BaseStrategy.start` returns: ``turn(k, step) -> Turn`` for agent ``k`` at time step ``step``.
TurnFunction = Callable[[int, int], Turn]


class BaseStrategy:
    """The contract of an exploration strategy.

    Class attributes (literal metadata, as a solver's): ``name`` (what
    ``explore(strategy=...)`` takes), ``description``, ``source`` (where the
    rule comes from), ``parameters`` (defaults of its keyword parameters),
    ``paths`` (the speed paths it can run on) and ``bounded_moves``: whether
    every turn moves its agent by at most ``u_max * dt`` (then the compiled
    paths skip contact tests while no agent can have come within ``r_comm``;
    leave it False unless the rule guarantees it, since a longer move would go
    unnoticed there).
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    source: ClassVar[str] = ""
    parameters: ClassVar[dict[str, Any]] = {}
    paths: ClassVar[tuple[str, ...]] = ("reference",)
    bounded_moves: ClassVar[bool] = False

    def __init__(self, **params: Any):
        unknown = set(params) - set(self.parameters)
        if unknown:
            raise InputError(f"strategy {self.name!r} takes no parameter(s) {', '.join(sorted(unknown))}; "
                             f"its parameters: {', '.join(self.parameters) or 'none'}")
        self.params = {**self.parameters, **params}

    def start(self, run: RunState, views: SpeedPath, hand, planner: str) -> TurnFunction:
        """Prepare one run; return its agent turn (candidates, goal, move and hand-out, applied to ``views``)."""
        raise NotImplementedError


#: the checkout's strategy folder (searched where the package ``otbench.strategies`` is not installed)
_SOURCE = Path(__file__).resolve().parents[2] / "strategies"


def strategy_dirs() -> list[Path]:
    """The folders searched for strategy files, in order."""
    return folders("otbench.strategies", _SOURCE, "OTBENCH_STRATEGIES_PATH")


@functools.lru_cache(maxsize=None)
def _registry(dirs: tuple[Path, ...]):
    return scan(dirs, "_strategy_files", BaseStrategy, "Strategy", "STRATEGIES")


def list_strategies() -> dict[str, str]:
    """Every registered strategy: ``name -> description`` (files that failed to load: ``name -> why``)."""
    found, broken = _registry(tuple(strategy_dirs()))
    return {**{n: c.description for n, (c, _) in sorted(found.items())}, **broken}


def get_strategy(name: str | BaseStrategy, **params: Any) -> BaseStrategy:
    """An instance of strategy ``name`` (an instance is returned as it is)."""
    if isinstance(name, BaseStrategy):
        return name
    if not isinstance(name, str):
        raise InputTypeError(f"strategy must be a strategy name or a BaseStrategy, got {type(name).__name__}")
    found, broken = _registry(tuple(strategy_dirs()))
    if name not in found:
        if name in broken:
            raise InputError(f"strategy {name!r} is unavailable: {broken[name]}")
        raise InputError(f"unknown strategy {name!r}; known strategies: {', '.join(sorted(found)) or 'none'}")
    return found[name][0](**params)
