"""``otbench.warmup()`` / ``otbench warmup``: compile the engine's kernels once, into numba's on-disk cache.

``path="auto"`` (:func:`otbench.engine.paths.auto_path`) runs a small run, such as the paper
preset, on the numpy reference while its kernels are *absent* (compiling them would cost more
than the whole run), and on the fastest path once they are *cached* or *loaded*
(:func:`otbench.engine.kernel_cache.state`). This compiles (or loads, where numba's cache holds
them already) the kernel sets of the default choices, the paper preset's on the two compiled
paths (``indexed``: the built-in greedy, no observer; ``compiled``: another step solver or an
observer), and names them in numba's cache folder (:func:`otbench.engine.kernel_cache.record`),
so that later processes take them. Other kernel sets (e.g. ``h >= 6``, whose planner is
Held-Karp, or ``--neighbours radius``) compile on first use.
"""

from __future__ import annotations

import time
from collections.abc import Callable

__all__ = ["warmup", "warm_up_batch", "WARMUP_PATHS"]

#: The paths whose kernels :func:`warmup` compiles, for the paper preset's choices.
WARMUP_PATHS = ("indexed", "compiled")


def warmup(*, progress: Callable[[str], None] | None = print) -> dict[str, float]:
    """Compile (or load) the engine's kernels for the default choices; returns the seconds per path.

    ``progress`` is called with one line before and one after each path (``None``: quiet). Where
    numba cannot run here (not installed, or ``OTBENCH_DISABLE_NUMBA`` set) nothing is compiled and
    the result is ``{}``. Running it again costs only the load (about a second): the result then says so.
    """
    from ..scenario import paper_scenario
    from . import kernel_cache
    from .loop import explore
    from .strategy import get_strategy

    say = progress or (lambda line: None)
    if not kernel_cache.numba_available():
        say("warmup: numba is not available here (not installed, or OTBENCH_DISABLE_NUMBA is set): nothing to compile")
        return {}
    sc, paper, seconds = paper_scenario(), get_strategy("paper"), {}
    t_all = time.perf_counter()
    for path in WARMUP_PATHS:
        key = kernel_cache.kernel_key(sc, path, paper, "auto")
        before = kernel_cache.state(key)
        say(f"warmup: {path} kernels ({before}): {'compiling' if before == 'absent' else 'loading'} ...")
        t0 = time.perf_counter()
        explore(sc, path=path, observers=[lambda s: None] if path == "compiled" else ())
        seconds[path] = time.perf_counter() - t0
        say(f"warmup: {path} kernels {kernel_cache.state(key)} in {seconds[path]:.1f} s")
    say(f"warmup: done in {time.perf_counter() - t_all:.1f} s; the cache is at {kernel_cache.manifest_folder()}")
    return seconds


def warm_up_batch(scenarios, *, solver: str = "greedy", strategy: str = "paper", planner: str = "auto") -> bool:
    """Before a batch of ``path="auto"`` runs in one process: compile their kernels first where the batch repays it.

    The rule of :func:`~otbench.engine.paths.auto_path` applied to the whole batch: where the fastest path's
    kernels are absent and the batch's estimated numpy seconds (the sum of
    :func:`~otbench.engine.paths.reference_seconds`) reach its compile time, one run of the first scenario on that
    path compiles them (and names them in numba's cache), so that every run of the batch then finds them loaded.
    Returns whether it compiled. A pure function of the batch, the choices and the kernels' state, as auto is.
    """
    from ..registry import get_solver, solver_class
    from . import kernel_cache
    from .loop import explore
    from .paths import COMPILE_SECONDS, choose_path, reference_seconds
    from .strategy import get_strategy

    scenarios = list(scenarios)
    if not scenarios or not kernel_cache.numba_available():
        return False
    strat = get_strategy(strategy)
    greedy = type(get_solver(solver)) is solver_class("greedy")
    fast = choose_path("auto" if "indexed" in strat.paths else strat.paths[0], kernels=True, greedy=greedy,
                       observers=False)
    key = kernel_cache.kernel_key(scenarios[0], fast.name, strat, planner)
    if fast.name not in COMPILE_SECONDS or kernel_cache.state(key) != "absent":
        return False
    if sum(reference_seconds(sc) for sc in scenarios) < COMPILE_SECONDS[fast.name]:
        return False
    explore(scenarios[0], solver=solver, strategy=strategy, planner=planner, path=fast.name)
    return True
