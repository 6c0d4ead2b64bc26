"""Benchmark: peak resident memory of dense ``emd`` per pair of points (what ``emd.fits`` estimates).

Not a test: each size is solved in its own child process (after a warm-up
solve that pays the imports), which prints its peak RSS (``ru_maxrss``)
before and after the solve; the script prints the bytes per pair
``(peak - before) / (n * m)`` and ``emd.fits``'s estimate. Pin it to one core::

    taskset -c 1 python benchmarks/bench_emd_memory.py [--sizes 1500 3000]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys


def child(n: int) -> dict:
    """Solve an ``n x n`` uniform cloud with dense emd here and report the RSS."""
    import numpy as np

    from otbench.registry import get_solver
    from otbench.transport import TransportProblem, solve

    solve(TransportProblem.from_arrays([[0.0, 0.0], [1.0, 0.0]], None, [[0.0, 1.0]], None), "emd")
    rng = np.random.default_rng(0)
    p = TransportProblem.from_arrays(rng.random((n, 2)) * 1000, None, rng.random((n, 2)) * 1000, None)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    r = solve(p, "emd", keep_plan=False)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    _, why = get_solver("emd").fits(p, memory_bytes=0)
    return {"n": n, "status": r.status, "before": before, "peak": peak, "per_pair": (peak - before) / n / n,
            "fits_says": why}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1500, 3000])
    ap.add_argument("--child", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(child(args.child)))
        return 0
    for n in args.sizes:
        out = subprocess.run([sys.executable, __file__, "--child", str(n)], capture_output=True, text=True)
        if out.returncode != 0:
            print(f"{n}x{n}: ERROR {out.stderr.strip().splitlines()[-1:]}")
            continue
        r = json.loads(out.stdout.strip().splitlines()[-1])
        print(f"{n}x{n}: {r['status']}, RSS before {r['before'] / 2**20:.0f} MiB, peak {r['peak'] / 2**20:.0f} MiB, "
              f"(peak - before) / pairs = {r['per_pair']:.1f} B; fits: {r['fits_says']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
