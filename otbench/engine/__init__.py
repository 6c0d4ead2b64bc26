"""The engine: Algorithm 1 of Kabir & Lee (2020) and its stages.

==========================  =====================================================
:func:`explore`             the loop of Algorithm 1 (:mod:`.loop`)
:mod:`.state`               the run's explicit state, a turn's record, what observers see
:mod:`.paths`               the speed paths (reference, compiled, indexed): the views
:mod:`.strategy`            the strategy seam (``strategies/``: the paper's is the default)
:mod:`.turns`               what strategies share: the hand-out turn, the clamped step, the known group, the rng
:mod:`.contact`             contact and merge (eq. 9)
:mod:`.neighbours`          candidate selection
:mod:`.planner`             the cheapest of the ``h!`` paths (eq. 4-5)
:mod:`.motion`              the move (eq. 8)
:mod:`.spatial`             the grid index of the indexed path
:mod:`.kernel_cache`        whether a path's kernels are loaded, in numba's cache, or absent (``path="auto"``)
:mod:`.warmup`              :func:`otbench.warmup`: compile the default choices' kernels once
``_kernels``, ...           the numba kernels (private; the numpy stages are the reference; the step LP's
                            are :mod:`otbench.steplp_kernels`, the decorator :mod:`otbench._jit`)
==========================  =====================================================

The per-step LP (7) and its solver contract stay in :mod:`otbench.steplp`.
"""

from .loop import ENGINE_PATHS, ENGINE_PLANNERS, ON_FAILURE, explore
from .state import W_UB_EVERY_N, Observer, RunState, StepState, Turn, resolve_w_ub_every
from .strategy import BaseStrategy, get_strategy, list_strategies

__all__ = [
    "explore", "ON_FAILURE", "ENGINE_PLANNERS", "ENGINE_PATHS", "StepState", "Observer", "RunState", "Turn",
    "resolve_w_ub_every", "W_UB_EVERY_N", "BaseStrategy", "get_strategy", "list_strategies",
]
