"""Add early grid steps to the W1(t) curve of a saved ``otbench compare`` folder, from its trajectories.

Not a test: a script. At the paper's full size the team's exact W1 is cheap early (1500 points at t = 500)
and expensive late (up to 9000 at t = M), so a full-size comparison can be run with W1 at M only
(``--every 3000``) and its curve filled in afterwards at a few early steps. For every (strategy, seed) of
``runs.parquet`` the script rebuilds the team's trajectory measure at each of ``--steps`` from
``trajectories.parquet`` (the saved run), draws the same map (``draw_samples`` of the scenario in
``compare.json`` with that seed), and computes the exact, certified W1 with
:func:`otbench.compare.metrics.w1_series` (warm-started along the steps). A step at or past the run's end
gives the run's final measure: its value is checked against the table's ``w`` (it must agree to 1e-9
relative; the script stops if not). Rows are written after every seed to ``DIR/curves_early.parquet``
(``strategy, seed, step, w``), so an interrupted run keeps its seeds; a re-run skips the seeds already there::

    nice -n 10 taskset -c 0 python benchmarks/compare_extend_curve.py results/compare/paper_full_20_all --steps 500,1000,1500
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from otbench.compare.metrics import w1_series
from otbench.scenario import Scenario, draw_samples


def _run_rows(tr, name, seed, steps, Y, final_w, T):
    g = tr[(tr["strategy"] == name) & (tr["seed"] == seed) & (tr["step"] >= 1)].sort_values("step", kind="stable")
    st, P = g["step"].to_numpy(), g[["x", "y"]].to_numpy(float)
    ns = [int(np.searchsorted(st, s, side="right")) for s in steps]
    vals, _ = w1_series([P[:n] for n in ns], Y)
    for s, v in zip(steps, vals):
        if s >= T and not math.isclose(v, final_w, rel_tol=1e-9):
            raise SystemExit(f"{name} seed {seed}: W1 at step {s} >= T = {T} is {v!r}, the table's w is {final_w!r}")
    return [{"strategy": name, "seed": seed, "step": s, "w": float(v)} for s, v in zip(steps, vals)]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folder", type=Path)
    p.add_argument("--steps", default="500,1000,1500", help="comma-separated steps (each >= 1)")
    args = p.parse_args(argv)
    steps = sorted({int(s) for s in args.steps.split(",")})
    meta = json.loads((args.folder / "compare.json").read_text())
    sc = Scenario.from_dict(meta["scenario"])
    runs = pd.read_parquet(args.folder / "runs.parquet")
    tr = pd.read_parquet(args.folder / "trajectories.parquet")
    out = args.folder / "curves_early.parquet"
    have = pd.read_parquet(out) if out.exists() else pd.DataFrame(columns=["strategy", "seed", "step", "w"])
    done = set(have["seed"])
    for seed in sorted(set(runs["seed"]) - done):
        t0 = time.perf_counter()
        Y = draw_samples(sc.replace(seed=int(seed)))
        rows = []
        for _, r in runs[runs["seed"] == seed].iterrows():
            rows += _run_rows(tr, r["strategy"], int(seed), steps, Y, float(r["w"]), int(r["T"]))
        have = pd.concat([have, pd.DataFrame(rows)], ignore_index=True)
        have.to_parquet(out, index=False)
        print(f"seed {seed}: {len(rows)} values in {time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)
    print(f"{out}: {have['seed'].nunique()} seeds, steps {steps}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
