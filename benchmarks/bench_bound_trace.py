"""``otbench bound-trace --preset paper``'s certification by each method, in one run: seconds and verdicts.

One exploration of the paper preset (seed 36, as ``otbench bound-trace --preset paper``), then every series
(each agent's literal one, the team's ``assumption1`` and ``empirical``; with ``--limit L`` its first ``L``
steps) certified by each of ``--methods``, in rotating order per series and repeat:

``full``
    ``carry="full"``, ``warm=False``: :class:`otbench.transport.carry.CarriedCertificate` (c-transforms over
    all pairs at every step), every re-solve by the registered ``emd-shortlist``.
``incremental``
    ``carry="incremental"``, ``warm=False``: :class:`otbench.bound.incremental.IncrementalCertificate` (only new
    and moved rows), the re-solves as in ``full``.
``warm``
    ``carry="incremental"``, ``warm=True``: the re-solves from the carried plan support and potentials
    (:class:`otbench.bound.resolve.WarmSolve`), the default of ``bound_trace``.

Prints per series and method the median seconds over ``--repeats`` and the exact solves and one-round
re-solves; the totals and each method's speed-up over the first; then per method whether every row's verdict
(``decided``, ``violation``) is the first method's, whether every pair of certified intervals overlaps, the
largest ``|dw| / w``, and the largest ``|dw| / w`` over the rows both solved exactly; and without ``--limit``
the same against the committed trace (``results/bound_trace_paper/trace.parquet``, when present).

Single-threaded (set ``OMP_NUM_THREADS=1``). Usage::

    OMP_NUM_THREADS=1 python benchmarks/bench_bound_trace.py --limit 150 --repeats 3 | tee results/bound_trace_speed.txt
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np

COMMITTED = Path(__file__).resolve().parents[1] / "results" / "bound_trace_paper" / "trace.parquet"


def _groups(rec, Y, sc, result, series):
    from otbench.bound.trace import agent_series, team_series

    final = result.final_w_ub()
    out = []
    for s in series:
        if s == "literal":
            out += [(f"agent {k}/literal", 2e-3, lambda k=k: agent_series(rec, k, Y, sc.M, 1, (result.T, final[k])))
                    for k in range(len(final))]
        else:
            out.append((f"team/{s}", 1e-2, lambda s=s: team_series(rec, s, Y, sc.M, 1)))
    return out


METHODS = {"full": {"carry": "full", "warm": False}, "incremental": {"carry": "incremental", "warm": False},
           "warm": {"carry": "incremental", "warm": True}}


def _compare(a, b) -> tuple[bool, bool, float, float]:
    """Same verdicts, overlapping intervals, largest relative difference of ``w``, and of ``w`` where both solved."""
    same = bool(np.all(a["decided"].values == b["decided"].values) and np.all(a["violation"].values ==
                                                                            b["violation"].values))
    overlap = bool(np.all(a["w_lower"].values <= b["w_upper"].values) and np.all(b["w_lower"].values <=
                                                                               a["w_upper"].values))
    rel = np.abs(a["w"].values - b["w"].values) / np.abs(b["w"].values)
    both = a["solved"].values & b["solved"].values
    return same, overlap, float(np.max(rel)), float(np.max(rel[both])) if both.any() else float("nan")


def main() -> None:
    import itertools

    import pandas as pd

    from otbench.bound.trace import Recorder, certify_series
    from otbench.engine import explore
    from otbench.scenario import draw_samples, preset

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--series", nargs="*", default=["literal", "assumption1", "empirical"])
    ap.add_argument("--methods", nargs="*", default=list(METHODS), choices=list(METHODS))
    ap.add_argument("--limit", type=int, default=None, help="the first LIMIT steps of each series (default: all)")
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args()
    print(f"# {time.strftime('%Y-%m-%dT%H:%MZ', time.gmtime())}, {platform.processor() or platform.machine()}, "
          f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}, load {os.getloadavg()[0]:.1f} "
          f"(machine shared with other jobs); limit {args.limit}, repeats {args.repeats}")
    sc = preset("paper")
    Y = np.asarray(draw_samples(sc), float)
    rec = Recorder.for_scenario(sc)
    result = explore(sc, Y, observers=[rec], w_ub_every=1)
    groups = _groups(rec, Y, sc, result, args.series)
    for m in args.methods:  # load the kernels once, outside the timings
        certify_series(list(groups[0][2]())[:5], rtol=groups[0][1], **METHODS[m])
    frames = {m: [] for m in args.methods}
    totals = {m: 0.0 for m in args.methods}
    print(f"{'series':22s} {'method':12s} {'median s':>9s} {'repeats s':>24s} {'solved':>7s} {'refined':>8s}")
    for i, (name, rtol, make) in enumerate(groups):
        items = list(itertools.islice(make(), args.limit))
        times = {m: [] for m in args.methods}
        last = {}
        for r in range(args.repeats):
            k = (i + r) % len(args.methods)
            for m in args.methods[k:] + args.methods[:k]:
                t0 = time.perf_counter()
                last[m] = certify_series(items, rtol=rtol, **METHODS[m])
                times[m].append(time.perf_counter() - t0)
        for m in args.methods:
            f = pd.DataFrame(last[m]).assign(series=name)
            frames[m].append(f)
            med = float(np.median(times[m]))
            totals[m] += med
            reps = " ".join(f"{t:.2f}" for t in times[m])
            print(f"{name:22s} {m:12s} {med:9.2f} {reps:>24s} {int(f['solved'].sum()):7d} "
                  f"{int(f['refined'].sum()):8d}", flush=True)
    base = args.methods[0]
    for m in args.methods:
        print(f"{'all series':22s} {m:12s} {totals[m]:9.2f}  speed-up over {base}: {totals[base] / totals[m]:.2f}x")
    out = {m: pd.concat(frames[m], ignore_index=True) for m in args.methods}
    for m in args.methods[1:]:
        same, overlap, rel, rel_solved = _compare(out[m], out[base])
        print(f"{m} vs {base}: same verdicts {same}, intervals overlap {overlap}, largest |dw|/w {rel:.2e}, "
              f"where both solved {rel_solved:.2e}")
    if COMMITTED.exists() and args.limit is None and set(args.series) == {"literal", "assumption1", "empirical"}:
        com = pd.read_parquet(COMMITTED)
        key = ["agent", "reading", "step"]
        com_s = com.sort_values(key, kind="stable").reset_index(drop=True)
        for m in args.methods:
            mine = out[m].sort_values(key, kind="stable").reset_index(drop=True)
            if len(mine) == len(com_s) and (mine[key].values == com_s[key].values).all():
                same, overlap, rel, rel_solved = _compare(mine, com_s)
                print(f"{m} vs committed trace: same verdicts {same}, intervals overlap {overlap}, "
                      f"largest |dw|/w {rel:.2e}, where both solved {rel_solved:.2e}")
            else:
                print(f"{m} vs committed trace: rows differ (not the same run)")


if __name__ == "__main__":
    main()
