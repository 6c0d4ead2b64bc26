"""What the floating-point-proof certificates (issue 22) cost and change, measured against an earlier tree.

Two parts, each run in fresh subprocesses per tree (``--before DIR``: a checkout of the commit before the
change, e.g. ``git worktree add /tmp/before c56cfb2``; the current tree is this file's):

1. **Time.** ``certify(problem, plan, (None, v))`` on uniform random clouds (n = m), plan and ``v`` from one
   ``ot.emd`` solve made outside the timing, and the whole ``solve(problem, "emd")``; medians of
   ``--repeats`` interleaved runs (before, after, before, after ...), so that both trees see the same machine.
2. **Outcomes.** The five examples of issue 22 on both trees against the exact rational W of
   ``tests/transport_oracle.py``: status, value, lower, upper, and whether ``lower <= W <= upper`` and
   ``optimal => |value - W| <= 1e-9 W`` hold; plus the count of lower bounds above W over ``--shifts``
   optimal duals shifted by +-1e12 passed to ``sinkhorn-log`` as ``potentials_init``.

Usage::

    python benchmarks/bench_certificate.py --before /tmp/before > results/transport/bench_certificate.txt
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]


def _problem(n, seed=0):
    import numpy as np

    from otbench.transport import TransportProblem

    rng = np.random.default_rng(seed)
    return TransportProblem(rng.random((n, 2)), np.full(n, 1 / n), rng.random((n, 2)), np.full(n, 1 / n))


def worker_time(n: int) -> dict:
    import time

    import numpy as np
    import ot

    from otbench.transport import solve
    from otbench.transport.certificate import certify

    p = _problem(n)
    G, log = ot.emd(p.a, p.b, p.cost_matrix(), log=True)
    v = np.asarray(log["v"], float)
    certify(p, G, (None, v))  # (compiles / loads the kernels)
    t0 = time.perf_counter()
    certify(p, G, (None, v))
    t_cert = time.perf_counter() - t0
    t0 = time.perf_counter()
    r = solve(p, "emd")
    t_solve = time.perf_counter() - t0
    return {"certify": t_cert, "solve": t_solve, "status": r.status, "gap": (r.upper - r.lower) / r.upper}


def _examples():
    """The five examples of issue 22: ``(label, problem arrays, solver, params)``."""
    import numpy as np

    out = []
    rng = np.random.default_rng(0)
    x, y, u = rng.random((20, 2)), rng.random((20, 2)), np.full(20, 1 / 20)
    far = (np.vstack([x, [[1e12, 1e12]]]), np.append(u, 0.0), y, u)
    for s in ("emd", "emd-shortlist", "highs-ot", "clarabel-ot"):
        out.append(("1 far zero-mass point", far, s, {}))
    rng = np.random.default_rng(4)
    x = rng.random((42, 2))
    y = x + 1e-8 * rng.standard_normal((42, 2))
    w = np.full(43, 7.3 / 43)
    out.append(("2 near duplicates", (np.vstack([x, [[1e4, 0.0]]]), w, np.vstack([y, [[1e4, 0.0]]]), w),
                "assignment", {}))
    rng = np.random.default_rng(3)
    x, y = rng.random((18, 2)), rng.random((34, 2))
    out.append(("3 sinkhorn eps 1e6, 1 iteration", (np.vstack([x, [[1e9, 1e9]]]), np.append(np.full(18, 1 / 18), 0.0),
                                                    y, np.full(34, 1 / 34)), "sinkhorn-log",
                {"epsilon": 1e6, "max_iter": 1}))
    rng = np.random.default_rng(7)
    x = rng.random((12, 2))
    y = x + 1e-8 * rng.standard_normal((12, 2))
    w = np.full(13, 1 / 13)
    out.append(("3 shortlist multilevel k=1 cells=2", (np.vstack([x, [[1e6, 1e6]]]), w, np.vstack([y, [[1e6, 1e6]]]), w),
                "emd-shortlist", {"init": "multilevel", "k": 1, "cells": 2}))
    rng = np.random.default_rng(11)
    out.append(("4 eps-scaling eps 1e12", (rng.random((16, 2)), np.full(16, 1 / 16), rng.random((6, 2)), np.full(6, 1 / 6)),
                "sinkhorn-eps-scaling", {"epsilon": 1e12}))
    rng = np.random.default_rng(2)
    out.append(("5 zero masses", (np.vstack([rng.random((2, 2)), [[5.0, 5.0], [0.5, 0.5]]]),
                                  np.array([0.5, 0.5, 0.0, 0.0]), rng.random((2, 2)), np.array([0.5, 0.5])),
                "sinkhorn-eps-scaling", {}))
    return out


def worker_outcomes(shifts: int) -> list:
    import numpy as np

    sys.path.insert(0, str(HERE / "tests"))
    from transport_oracle import exact_w

    from otbench.transport import TransportProblem, solve

    rows = []
    for label, arrays, solver, params in _examples():
        p = TransportProblem(*arrays)
        w = exact_w(p.x, p.a, p.y, p.b)
        try:
            r = solve(p, solver, **params)
        except Exception as exc:  # noqa: BLE001 - the earlier tree may raise; that is an outcome too
            rows.append({"example": label, "solver": solver, "error": f"{type(exc).__name__}: {exc}"})
            continue
        rows.append({"example": label, "solver": solver, "status": r.status, "value": r.value, "lower": r.lower,
                     "upper": r.upper, "W": float(w.w), "contains": bool(w.below(r.lower) and w.above(r.upper)),
                     "optimal_ok": r.status != "optimal" or w.relative_error(r.value) <= 1e-9,
                     "rel_error": w.relative_error(r.value) if np.isfinite(r.value) else None})
    above, worst = 0, 0.0
    rng = np.random.default_rng(1)
    for t in range(shifts):
        n, m = rng.integers(2, 13, 2)
        a, b = rng.random(n) + 0.01, rng.random(m) + 0.01
        a, b = a / a.sum(), b / b.sum()  # (float totals typically one ulp apart)
        p = TransportProblem(rng.random((n, 2)), a, rng.random((m, 2)), b)
        w = exact_w(p.x, p.a, p.y, p.b)
        u0, v0 = (np.array([float(q) for q in side]) for side in (w.u, w.v))
        s = 1e12 if t % 2 else -1e12
        r = solve(p, "sinkhorn-log", potentials_init=(u0 + s, v0 - s), max_iter=1 + t % 10)
        if not w.below(r.lower):
            above += 1
            worst = max(worst, w.excess_below(r.lower))
    rows.append({"example": f"4 shifted duals (+-1e12) into sinkhorn-log, {shifts} runs (random masses, "
                            "2-12 points a side)", "solver": "sinkhorn-log",
                 "lower_above_W": above, "largest_excess": worst})
    return rows


def _run(tree: Path, args: list[str]):
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run([sys.executable, __file__, *args], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", type=Path, required=False, help="a checkout of the tree before the change")
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 3000])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--shifts", type=int, default=100)
    ap.add_argument("--worker", choices=["time", "outcomes"])
    ap.add_argument("--n", type=int, default=1000)
    a = ap.parse_args()
    if a.worker == "time":
        print(json.dumps(worker_time(a.n)))
        return
    if a.worker == "outcomes":
        print(json.dumps(worker_outcomes(a.shifts)))
        return
    trees = {"after": HERE} if a.before is None else {"before": a.before.resolve(), "after": HERE}
    print(f"# bench_certificate: trees {json.dumps({k: str(v) for k, v in trees.items()})}")
    print(f"# {a.repeats} interleaved repeats per size; medians in seconds; a fresh process per run (2-core machine, not pinned)")
    for n in a.sizes:
        runs = {k: [] for k in trees}
        for _ in range(a.repeats):
            for k, tree in trees.items():
                runs[k].append(_run(tree, ["--worker", "time", "--n", str(n)]))
        for k, rs in runs.items():
            print(f"n = m = {n:5d}  {k:6s}  certify {statistics.median(r['certify'] for r in rs):8.4f} s   "
                  f"solve(emd) {statistics.median(r['solve'] for r in rs):8.4f} s   status {rs[0]['status']}  "
                  f"gap {statistics.median(r['gap'] for r in rs):.2e}")
        if "before" in runs:
            ratio = statistics.median(r["certify"] for r in runs["after"]) / statistics.median(
                r["certify"] for r in runs["before"])
            print(f"n = m = {n:5d}  certify after / before = {ratio:.2f}")
    for k, tree in trees.items():
        print(f"\n## outcomes on the issue-22 examples: {k}")
        for row in _run(tree, ["--worker", "outcomes", "--shifts", str(a.shifts)]):
            print(json.dumps(row))


if __name__ == "__main__":
    main()
