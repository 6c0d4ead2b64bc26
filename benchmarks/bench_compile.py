"""Seconds to compile each speed path's kernels for the paper preset, numba's cache empty (``COMPILE_SECONDS``).

Each path runs in a fresh process with ``NUMBA_CACHE_DIR`` set to a new empty folder, so
nothing is loaded from a cache; the figure is the run's ``timings["compile_seconds"]`` (the
warm-up before the loop) and the process's whole wall time. Kernels that only the turns left
to Python call compile later, inside the loop, and are in the wall time only::

    taskset -c 0 python benchmarks/bench_compile.py --repeats 3
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

RUN = r"""
import json, sys, time
t = time.perf_counter()
import otbench
r = otbench.explore(otbench.paper_scenario(), path=sys.argv[1])
print(json.dumps({"path": r.path, "compile": r.timings["compile_seconds"], "wall": time.perf_counter() - t}))
"""


def cold_run(path: str) -> dict:
    """One run of the paper preset on ``path`` in a fresh process with an empty numba cache."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        env.pop("OTBENCH_DISABLE_NUMBA", None)
        p = subprocess.run([sys.executable, "-c", RUN, path], capture_output=True, text=True, env=env, check=True)
    return json.loads(p.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3, help="cold runs per path, interleaved (default 3)")
    args = ap.parse_args(argv)
    runs: dict[str, list[dict]] = {"indexed": [], "compiled": []}
    for _ in range(args.repeats):
        for path in runs:
            runs[path].append(cold_run(path))
    for path, rs in runs.items():
        c, w = [r["compile"] for r in rs], [r["wall"] for r in rs]
        print(f"{path:9s} compile median {statistics.median(c):6.2f} s (min {min(c):.2f}, max {max(c):.2f}); "
              f"process wall median {statistics.median(w):6.2f} s; n = {len(rs)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
