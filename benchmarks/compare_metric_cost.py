"""Where the metrics of one full-size compare run spend their time, and the values they give.

Not a test: a script. For each strategy on one seed of the paper's map (N = 1600, M = 3000) it runs the
exploration, then times, with the package's own functions, (1) the team's exact W1 curve on the grid of
``--every`` (:func:`otbench.compare.metrics.w1_series`, warm-started along the grid), (2) each agent's exact
W1 at M and (3) the team's exact W2 at M (:func:`otbench.compare.metrics.w2`, seeded with the W1 plan's
support). Every value is certified to 1e-9 relative by the solvers themselves. The values are written to
``--csv``; with ``--check OTHER.csv`` (the same script's output from another version of the code) every value
must agree with OTHER's to 1e-9 relative, and the script exits 1 naming each one that does not::

    taskset -c 1 python benchmarks/compare_metric_cost.py --seed 1 --every 250 --csv results/compare/metric_cost/before.csv
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np
import pandas as pd

import otbench
from otbench.compare.metrics import step_grid, trajectory, w1_series, w2
from otbench.engine.loop import explore
from otbench.engine.strategy import list_strategies
from otbench.scenario import draw_samples
from otbench.transport.certificate import as_coo_parts


def _timed(fn, *args, **kw):
    t = time.perf_counter()
    out = fn(*args, **kw)
    return out, time.perf_counter() - t


def measure(name: str, sc, Y, every: int) -> list[dict]:
    res = explore(sc, Y, strategy=name)
    st, P = trajectory(res)
    o = np.argsort(st, kind="stable")
    st, P = st[o], P[o]
    ns = sorted({int(n) for n in np.searchsorted(st, step_grid(sc.M, every), side="right") if n > 0})
    (vals, plan), t_team = _timed(w1_series, [P[:n] for n in ns], Y)
    rows = [{"strategy": name, "what": f"w@{n}", "value": float(v)} for n, v in zip(ns, vals)]
    t_agents = 0.0
    for k in range(sc.n_agents):
        (v, _), t = _timed(w1_series, [trajectory(res, k)[1]], Y)
        t_agents += t
        rows.append({"strategy": name, "what": f"w_agent{k}", "value": float(v[0])})
    v2, t_w2 = _timed(w2, P, Y, as_coo_parts(plan)[:2])
    rows.append({"strategy": name, "what": "w2", "value": float(v2)})
    print(f"{name:12s} points {len(P):5d}  W1 curve ({len(ns):2d} solves) {t_team:7.2f} s  "
          f"agents' W1 at M {t_agents:6.2f} s  W2 at M {t_w2:6.2f} s  total {t_team + t_agents + t_w2:7.2f} s",
          flush=True)
    for r in rows:
        r.update(seconds_team=t_team, seconds_agents=t_agents, seconds_w2=t_w2)
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--every", type=int, default=250)
    p.add_argument("--strategies", default=",".join(list_strategies()))
    p.add_argument("--csv", required=True)
    p.add_argument("--check", help="a CSV of this script from other code: every value must agree to 1e-9")
    args = p.parse_args(argv)
    sc = otbench.paper_scenario().replace(seed=args.seed)
    Y = draw_samples(sc)
    print(f"seed {args.seed}, grid every {args.every} and M = {sc.M}, N = {len(Y)}", flush=True)
    rows = []
    for name in args.strategies.split(","):
        rows += measure(name, sc, Y, args.every)
    df = pd.DataFrame(rows)
    df.to_csv(args.csv, index=False, float_format="%.17g")
    tot = df.drop_duplicates("strategy")[["seconds_team", "seconds_agents", "seconds_w2"]].sum()
    print(f"all: W1 curves {tot.iloc[0]:.1f} s, agents' W1 {tot.iloc[1]:.1f} s, W2 {tot.iloc[2]:.1f} s")
    if args.check:
        ref = pd.read_csv(args.check).merge(df, on=["strategy", "what"], suffixes=("_ref", ""))
        rel = (ref["value"] - ref["value_ref"]).abs() / ref["value_ref"].abs()
        bad = ref[~(rel <= 1e-9)]
        print(f"check against {args.check}: {len(ref)} values, largest relative difference {rel.max():.2e}, "
              f"{len(bad)} beyond 1e-9")
        for _, r in bad.iterrows():
            print(f"  {r['strategy']} {r['what']}: {r['value']!r} against {r['value_ref']!r}")
        if len(bad) or len(ref) != len(df):
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
