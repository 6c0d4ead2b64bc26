"""``otbench bound-trace --preset paper``'s certification, before and after the incremental carry, in one run.

One exploration of the paper preset (seed 36, as ``otbench bound-trace --preset paper``), then every series
(each agent's literal one, the team's ``assumption1`` and ``empirical``) certified at every step twice, in
alternating order per series: ``carry="full"`` (:class:`otbench.transport.carry.CarriedCertificate`,
c-transforms over all pairs at every step: the method before) and ``carry="incremental"``
(:class:`otbench.bound.incremental.IncrementalCertificate`: only new and moved rows, and one shifted
candidate). Prints per series and in total: seconds, exact solves, one-round re-solves; then whether every
row's verdict (``decided``, ``violation``) is the same in both, whether every pair of certified intervals
overlaps, the largest ``|w_full - w_incremental| / w``, and the same checks against the committed trace
(``results/bound_trace_paper/trace.parquet``, when present).

Single-threaded (set ``OMP_NUM_THREADS=1``); one repeat of each (a full pass takes minutes). Usage::

    OMP_NUM_THREADS=1 python benchmarks/bench_bound_trace.py | tee results/bound_trace_speed.txt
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


def _compare(a, b) -> tuple[bool, bool, float]:
    """Same verdicts, overlapping intervals, largest relative difference of ``w``."""
    same = bool(np.all(a["decided"].values == b["decided"].values) and np.all(a["violation"].values ==
                                                                            b["violation"].values))
    overlap = bool(np.all(a["w_lower"].values <= b["w_upper"].values) and np.all(b["w_lower"].values <=
                                                                               a["w_upper"].values))
    rel = float(np.max(np.abs(a["w"].values - b["w"].values) / np.abs(b["w"].values)))
    return same, overlap, rel


def main() -> None:
    import pandas as pd

    from otbench.bound.trace import Recorder, certify_series
    from otbench.engine import explore
    from otbench.scenario import draw_samples, preset

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--series", nargs="*", default=["literal", "assumption1", "empirical"])
    args = ap.parse_args()
    print(f"# {time.strftime('%Y-%m-%dT%H:%MZ', time.gmtime())}, {platform.processor() or platform.machine()}, "
          f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}, load {os.getloadavg()[0]:.1f} "
          f"(machine shared with other jobs)")
    sc = preset("paper")
    Y = np.asarray(draw_samples(sc), float)
    rec = Recorder.for_scenario(sc)
    result = explore(sc, Y, observers=[rec], w_ub_every=1)
    groups = _groups(rec, Y, sc, result, args.series)
    certify_series(list(groups[0][2]())[:5], rtol=groups[0][1])  # load the kernels once, outside the timings
    frames, totals = {"full": [], "incremental": []}, {"full": 0.0, "incremental": 0.0}
    print(f"{'series':22s} {'carry':12s} {'seconds':>8s} {'solved':>7s} {'refined':>8s}")
    for i, (name, rtol, make) in enumerate(groups):
        for carry in (("full", "incremental") if i % 2 == 0 else ("incremental", "full")):
            t0 = time.perf_counter()
            rows = certify_series(make(), rtol=rtol, carry=carry)
            dt = time.perf_counter() - t0
            f = pd.DataFrame(rows).assign(series=name)
            frames[carry].append(f)
            totals[carry] += dt
            print(f"{name:22s} {carry:12s} {dt:8.2f} {int(f['solved'].sum()):7d} {int(f['refined'].sum()):8d}",
                  flush=True)
    print(f"{'all series':22s} {'full':12s} {totals['full']:8.2f}")
    print(f"{'all series':22s} {'incremental':12s} {totals['incremental']:8.2f}")
    print(f"speed-up (full / incremental): {totals['full'] / totals['incremental']:.2f}x")
    full, inc = (pd.concat(frames[c], ignore_index=True) for c in ("full", "incremental"))
    same, overlap, rel = _compare(inc, full)
    print(f"incremental vs full: same verdicts {same}, intervals overlap {overlap}, largest |dw|/w {rel:.2e}")
    if COMMITTED.exists() and set(args.series) == {"literal", "assumption1", "empirical"}:
        com = pd.read_parquet(COMMITTED)
        key = ["agent", "reading", "step"]
        inc_s = inc.sort_values(key, kind="stable").reset_index(drop=True)
        com_s = com.sort_values(key, kind="stable").reset_index(drop=True)
        if len(inc_s) == len(com_s) and (inc_s[key].values == com_s[key].values).all():
            same, overlap, rel = _compare(inc_s, com_s)
            print(f"incremental vs committed trace: same verdicts {same}, intervals overlap {overlap}, "
                  f"largest |dw|/w {rel:.2e}")
        else:
            print("incremental vs committed trace: rows differ (not the same run)")


if __name__ == "__main__":
    main()
