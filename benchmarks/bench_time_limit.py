"""How far past its ``time_limit`` a shortlist solve returns: wall seconds against the limit, status, interval.

Not a test: a script. Uniform clouds of ``--n`` points a side (W1 and W2², seed 0), ``emd-shortlist`` with
``init = "multilevel"`` (the exact rule's choice at this size) and ``time_limit = --limit`` seconds; prints per
cost the solve's wall time (certificate included), how far past the limit that is, the status and the certified
relative gap. Run it from two checkouts to compare them (``PYTHONPATH=<checkout>``)::

    OMP_NUM_THREADS=1 PYTHONPATH=. python benchmarks/bench_time_limit.py --n 20000 --limit 5
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import otbench
from otbench.transport import TransportProblem, solve


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20_000)
    ap.add_argument("--limit", type=float, default=5.0)
    args = ap.parse_args()
    print(f"# {time.strftime('%Y-%m-%dT%H:%MZ', time.gmtime())}, otbench from {os.path.dirname(otbench.__file__)}, "
          f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}, load {os.getloadavg()[0]:.1f}; n = m = {args.n}, "
          f"time_limit {args.limit} s")
    rng = np.random.default_rng(0)
    x, y = rng.random((args.n, 2)), rng.random((args.n, 2))
    for cost in ("euclidean", "sqeuclidean"):
        p = TransportProblem.from_arrays(x, None, y, None, cost=cost)
        t0 = time.perf_counter()
        r = solve(p, "emd-shortlist", init="multilevel", time_limit=args.limit)
        wall = time.perf_counter() - t0
        print(f"{cost:12s} wall {wall:7.1f} s  past the limit {wall - args.limit:7.1f} s  status {r.status:12s} "
              f"rounds {r.iterations:3d}  gap {r.relative_gap:.1e}", flush=True)


if __name__ == "__main__":
    main()
