"""Compiled (numba) kernels for the engine's hot loop, in one namespace.

The kernels live in modules of one job each and are gathered here, so a caller holds one module
(:func:`load`): the candidates (:mod:`~otbench.engine._near_kernels`), the brute-force planner
(:mod:`~otbench.engine._brute_kernels`), the step LP (:mod:`otbench.steplp_kernels`, below the engine),
the views' updates and contact (:mod:`~otbench.engine._view_kernels`) and the grid
(:mod:`~otbench.engine._grid_kernels`).

This module is imported lazily, the first time a run or the greedy solver
needs it; ``import otbench`` never imports numba. When numba is not installed
(or the environment variable ``OTBENCH_DISABLE_NUMBA`` is set to anything but
``""`` or ``"0"``), :func:`load` returns ``None`` and every caller uses the
pure numpy reference functions instead, which stay the documented behaviour:

==============================  ==================================================
kernel                          reference
==============================  ==================================================
:func:`nearest_positive`        :func:`otbench.engine.neighbours.select_candidates`
:func:`candidates_into`         the same, from an earlier list of nearest points
:func:`best_first`              :func:`otbench.engine.planner.best_path`
:func:`hypot_into`              ``np.hypot(Y[:, 0] - x, Y[:, 1] - y, out=...)``
:func:`hypot_nearest`           the same, then :func:`nearest_positive`
:func:`greedy_fill`             ``Solver.solve_numpy`` in ``solvers/step/greedy.py``
:func:`greedy_from_nearest`     the same, given the nearest points in order
:func:`plan_is_feasible`        :func:`otbench.steplp.check_plan`
:func:`apply_plan_logged`       the engine's update of a view
:func:`merge_views_min`         :func:`otbench.engine.contact.merge_views`
:func:`merge_views_logged`      the same, from the log of changed entries
:func:`contact_group`           :func:`otbench.engine.contact.contact_group`
:func:`grid_nearest`            :func:`nearest_positive` through a grid (:mod:`otbench.engine.spatial`)
:func:`greedy_from_list`        the greedy fill from such a list
==============================  ==================================================

Every kernel gives the reference's answer bit for bit: the same tie breaks
(distances by sample index, path costs to the lexicographically first
ordering), the same floating-point operations in the same order (``hypot`` is
the C library's, as numpy's is; path costs are summed left to right; no
``fastmath``). Sums that the reference leaves to BLAS (``np.dot``) stay with
``np.dot`` in the callers: BLAS adds in an order of its own.

The kernels called once per agent-step write into arrays the caller passes and
return scalars: numba's boxing of a new array costs more than the work.
Apart from those output arrays (and the in-place updates of
:func:`apply_plan_logged` and the merges, as in the numpy code they
replace), kernels do not modify their inputs.
"""

from __future__ import annotations

from .._jit import AVAILABLE, JITTED, numba  # noqa: F401  (JITTED, numba: for kernel_cache and version reports)
from .._jit import jit as _jit  # noqa: F401  (the decorator, for the engine's other kernel modules)
from ..steplp_kernels import (  # noqa: F401
    greedy_fill, greedy_from_list, greedy_from_nearest, insert_lex, nearest_positive, plan_is_feasible,
    sorted_by_distance)
from ._brute_kernels import best_first, best_goal, leg_tables  # noqa: F401
from ._grid_kernels import grid_nearest, grid_nearest_many  # noqa: F401
from ._near_kernels import candidates_into, candidates_with_d, hypot_into, hypot_nearest  # noqa: F401
from ._view_kernels import (  # noqa: F401
    apply_plan_logged, contact_group, mass_distance_sum, merge_views_logged, merge_views_min)

__all__ = [
    "AVAILABLE", "load", "apply_plan_logged", "best_first", "best_goal", "candidates_into", "candidates_with_d",
    "contact_group", "greedy_fill", "greedy_from_list", "greedy_from_nearest", "grid_nearest", "grid_nearest_many",
    "hypot_into", "hypot_nearest", "leg_tables", "mass_distance_sum", "merge_views_logged", "merge_views_min",
    "nearest_positive", "plan_is_feasible",
]


def load():
    """This module if its kernels can be used here, else ``None`` (use the numpy reference)."""
    import sys

    return sys.modules[__name__] if AVAILABLE else None
