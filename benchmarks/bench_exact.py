"""Benchmark: exact W (eq. 1) backends against size, as medians over repeats.

Uniform random clouds in the paper's domain, uniform masses. Prints one line per
(backend, size): median and min/max seconds, and the relative difference of
each backend's value to POT's. A backend is skipped above its size cap (its
time grows too fast to be worth waiting for; the caps are printed).

Run:  python benchmarks/bench_exact.py [--quick]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import numpy as np

from otbench.wasserstein import wasserstein

SIZES = [(100, 100), (300, 300), (1000, 1000), (3300, 1600)]
CAPS = {"pot": 10**9, "highs": 1000 * 1000, "clarabel": 300 * 300}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--quick", action="store_true", help="small sizes only")
    p.add_argument("--repeats", type=int, default=3)
    args = p.parse_args()
    sizes = SIZES[:2] if args.quick else SIZES
    import ot
    import scipy

    print(f"machine: {platform.platform()}, {platform.processor() or platform.machine()}; "
          f"python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, POT {ot.__version__}")
    print(f"caps (m*n): {CAPS}")
    print(f"{'backend':<9} {'m x n':>11} {'median s':>10} {'min s':>9} {'max s':>9} {'rel. diff to pot':>17}")
    rng = np.random.default_rng(0)
    wasserstein([[0, 0]], [1], [[1, 1]], [1])  # import POT outside the timings
    for m, n in sizes:
        x = rng.uniform((0, 0), (1500, 1800), (m, 2))
        y = rng.uniform((0, 0), (1500, 1800), (n, 2))
        a, b = np.full(m, 1 / m), np.full(n, 1 / n)
        ref = None
        for be in ("pot", "highs", "clarabel"):
            if m * n > CAPS[be]:
                print(f"{be:<9} {f'{m}x{n}':>11} {'skipped (cap)':>10}")
                continue
            times, value = [], None
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                r = wasserstein(x, a, y, b, backend=be, time_limit=600)
                times.append(time.perf_counter() - t0)
                value = r.value
            ref = value if be == "pot" else ref
            diff = abs(value - ref) / ref if ref else float("nan")
            print(f"{be:<9} {f'{m}x{n}':>11} {statistics.median(times):>10.4f} {min(times):>9.4f} {max(times):>9.4f} "
                  f"{diff:>17.2e}", flush=True)


if __name__ == "__main__":
    main()
