"""How long the team bound of ``otbench bound-trace --preset paper`` takes, and in which routing, outside any profiler.

Not a test: a script. Runs the paper preset's exploration once, then times
:func:`otbench.bound.trace.team_bound_table` (the bound of every step, no exact W) for each team reading, with
the wall time of the quadtrees, the grids and the exact nearest share summed by wrapping
:mod:`otbench.bound.team`'s functions (the wrappers add microseconds per call). Usage::

    OMP_NUM_THREADS=1 taskset -c 1 python benchmarks/time_team_bound.py
"""

from __future__ import annotations

import collections
import time

import numpy as np

import otbench.bound.team as team

_SPENT: collections.Counter = collections.Counter()


def _timed(name, fn):
    def wrapped(*args, **kw):
        t = time.perf_counter()
        try:
            return fn(*args, **kw)
        finally:
            _SPENT[name] += time.perf_counter() - t

    return wrapped


def main() -> None:
    from otbench.bound.trace import Recorder, team_bound_table
    from otbench.engine import explore
    from otbench.scenario import draw_samples, preset

    team._quadtrees = _timed("quadtrees", team._quadtrees)
    team.grid_w1 = _timed("grids", team.grid_w1)
    team._nearest_share = _timed("nearest share", team._nearest_share)
    sc = preset("paper")
    Y = np.asarray(draw_samples(sc), float)
    rec = Recorder.for_scenario(sc)
    explore(sc, Y, observers=[rec], w_ub_every=1)
    team_bound_table(rec, Y, sc.M, "assumption1", every=500)  # (numba's kernels and POT loaded outside the timing)
    _SPENT.clear()
    for reading in ("assumption1", "empirical"):
        t = time.perf_counter()
        frame = team_bound_table(rec, Y, sc.M, reading)
        parts = ", ".join(f"{k} {v:.2f} s" for k, v in sorted(_SPENT.items()))
        print(f"{reading:12s} {len(frame)} steps  {time.perf_counter() - t:6.2f} s  ({parts})", flush=True)
        _SPENT.clear()


if __name__ == "__main__":
    main()
