"""Where the paper preset's agent-step goes on the indexed path: the bound's sum, the kernel call, the rest.

Medians over repeats, one core, after a warm-up. The bound's remaining-mass sum is the
difference between the run with W_UB at every step and the run with it at the last steps
only (``w_ub_every`` past T: the rest of the run is the same, decision for decision);
the kernel call is the one-call agent turn's call for an agent that has finished (the
dispatch of its arguments and the return, no work), and ``play`` the same through the
loop's closure. The rest (contact test, candidates and goal, the move, the grid search,
the hand-out, the row) is what is left::

    taskset -c 0 python benchmarks/bench_engine_parts.py
"""

from __future__ import annotations

import statistics
import sys
import time

import otbench


def loop_seconds(sc, Y, repeats: int, **kw) -> float:
    """Median ``timings['wall_seconds']`` (the main loop) over ``repeats`` runs after one warm-up."""
    otbench.explore(sc, Y, **kw)
    return statistics.median(otbench.explore(sc, Y, **kw).timings["wall_seconds"] for _ in range(repeats))


def call_ns(f, n: int = 50_000) -> float:
    """Best of five: nanoseconds per call of ``f()``."""
    best = float("inf")
    for _ in range(5):
        t = time.perf_counter()
        for _ in range(n):
            f()
        best = min(best, (time.perf_counter() - t) / n)
    return best * 1e9


def main() -> int:
    from otbench.engine import whole

    sc = otbench.paper_scenario()
    Y = otbench.draw_samples(sc)
    made = []
    init = whole.WholeTurns.__init__
    whole.WholeTurns.__init__ = lambda self, *a: (made.append(self), init(self, *a))[1]
    run = otbench.explore(sc, Y)
    steps = sum(run.steps_per_agent)
    full = loop_seconds(sc, Y, 15)
    no_bound = loop_seconds(sc, Y, 15, w_ub_every=10 * sc.M)
    w = made[-1]
    log_j = w.views.log_j
    kernel = call_ns(lambda: w.kernel(log_j, 0, 5))  # (agent 0 finished at the end of the run)
    play = call_ns(lambda: w.play(0, 5))
    per = 1e6 / steps
    print(f"paper preset, {steps} agent-steps, path {run.path}")
    print(f"main loop, W_UB every step        {full * 1e3:7.2f} ms   {full * per:5.2f} us per agent-step")
    print(f"main loop, W_UB at the end only   {no_bound * 1e3:7.2f} ms   {no_bound * per:5.2f} us")
    print(f"  the bound's sum                              {(full - no_bound) * per:5.2f} us per agent-step")
    print(f"  kernel call, no work            {kernel:7.0f} ns;  through play {play:.0f} ns")
    print(f"  the rest of the turn's work                  {no_bound * per - play / 1e3:5.2f} us per agent-step")
    return 0


if __name__ == "__main__":
    sys.exit(main())
