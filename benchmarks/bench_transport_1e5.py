"""Exact W of seeded 10^5 x 10^5 clouds (uniform, GMM) with emd-shortlist, certified, time and peak RSS.

One cloud pair per process (``cloud_instance(family, n, seed=0)``, the bench's generator), solved with
``emd-shortlist`` under a time budget; prints the status, the certified relative gap, W, the rounds,
arcs, seconds and the peak RSS of the process::

    /usr/bin/time -v taskset -c 0 python benchmarks/bench_transport_1e5.py uniform --budget 1500
"""

from __future__ import annotations

import argparse
import resource
import sys
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("family", choices=["uniform", "gmm"])
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--budget", type=float, default=1500.0, help="time_limit of emd-shortlist (s)")
    ap.add_argument("--init", default="knn", choices=["knn", "multiscale", "multilevel"])
    args = ap.parse_args(argv)
    from otbench.registry import get_solver
    from otbench.bench.transport.families import cloud_instance

    t0 = time.perf_counter()
    inst = cloud_instance(args.family, args.n, seed=0)
    t1 = time.perf_counter()
    r = get_solver("emd-shortlist").solve(inst.problem, time_limit=args.budget, init=args.init, keep_plan=False)
    t2 = time.perf_counter()
    gap = (r.upper - r.lower) / max(abs(r.upper), 1e-300)
    info = {k: r.info[k] for k in ("rounds", "arcs", "added", "round_seconds", "levels") if k in r.info}
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"{args.family} clouds {inst.problem.n} x {inst.problem.m}, emd-shortlist init={args.init}, "
          f"budget {args.budget:g} s: status {r.status}, W = {r.value:.10g}, certified gap {gap:.1e}, "
          f"solve {t2 - t1:.1f} s (instance {t1 - t0:.1f} s), peak RSS {rss:.0f} MB, {info}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
