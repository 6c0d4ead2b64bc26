"""Where ``otbench bound-trace --preset paper``'s time goes: cProfile of one series' certification.

Runs the paper preset's exploration once (as ``bound_trace`` does), then certifies the items ``LO:HI`` of one
series (``literal`` is agent 0's) under cProfile and prints the time, the exact solves and one-round re-solves,
and the 30 functions of largest cumulative time. Usage::

    OMP_NUM_THREADS=1 python benchmarks/profile_bound_trace.py empirical 0 1200 --carry full
"""

from __future__ import annotations

import argparse
import cProfile
import itertools
import pstats
import time

import numpy as np


def main() -> None:
    from otbench.bound.trace import CARRIES, Recorder, agent_series, certify_series, team_series
    from otbench.engine import explore
    from otbench.scenario import draw_samples, preset

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("series", choices=["literal", "assumption1", "empirical"])
    ap.add_argument("lo", type=int)
    ap.add_argument("hi", type=int)
    ap.add_argument("--carry", choices=CARRIES, default="incremental")
    ap.add_argument("--cold", action="store_true", help="re-solve with the registered solver (warm=False)")
    args = ap.parse_args()
    sc = preset("paper")
    Y = np.asarray(draw_samples(sc), float)
    rec = Recorder.for_scenario(sc)
    res = explore(sc, Y, observers=[rec], w_ub_every=1)
    final = res.final_w_ub()
    if args.series == "literal":
        items, rtol = agent_series(rec, 0, Y, sc.M, 1, (res.T, final[0])), 2e-3
    else:
        items, rtol = team_series(rec, args.series, Y, sc.M, 1), 1e-2
    items = list(itertools.islice(items, args.lo, args.hi))
    warm = False if args.cold else None
    certify_series(items[:3], rtol=rtol, carry=args.carry, warm=warm)  # (the kernels loaded outside the profile)
    pr = cProfile.Profile()
    t0 = time.perf_counter()
    pr.enable()
    rows = certify_series(items, rtol=rtol, carry=args.carry, warm=warm)
    pr.disable()
    print(args.series, args.lo, args.hi, args.carry, "cold" if args.cold else "warm", "seconds",
          round(time.perf_counter() - t0, 2), "solved", sum(r["solved"] for r in rows),
          "refined", sum(r["refined"] for r in rows))
    pstats.Stats(pr).sort_stats("cumulative").print_stats(30)


if __name__ == "__main__":
    main()
