"""The default exact solver's rule (``solve(problem)``, :func:`otbench.transport.solve.pick_exact`) against
dense ``emd`` on point clouds, where the rule's size threshold was not measured (it was set on DOTmark images).

For each family, size and cost: the rule's choice, the median time of the rule and of dense ``emd`` over
``--repeats`` alternated solves, their ratio (> 1: the rule is faster), both statuses and the relative
difference of the values. Run single-threaded::

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/bench_exact_rule.py > results/transport/exact_rule_clouds.txt
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import time
from datetime import datetime, timezone


def _commit() -> str:
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty"], capture_output=True, text=True, check=True,
                             cwd=os.path.dirname(os.path.abspath(__file__)))
        return out.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "-"


def main(argv=None) -> None:
    from otbench.bench.transport.families import cloud_instance
    from otbench.transport import solve
    from otbench.transport.solve import exact_choice

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1000,2000,3000", help="n = m, comma-separated")
    ap.add_argument("--families", default="uniform,gmm")
    ap.add_argument("--costs", default="euclidean,sqeuclidean")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    load = os.getloadavg()[0]
    print(f"# python benchmarks/bench_exact_rule.py --sizes {args.sizes} --families {args.families} "
          f"--costs {args.costs} --repeats {args.repeats}")
    print(f"# {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC, commit {_commit()}, {platform.machine()}, "
          f"{os.cpu_count()} cores, load {load:.1f}, OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', '-')}")
    print(f"{'family':8} {'n':>5} {'cost':11} {'rule picks':32} {'rule s':>7} {'emd s':>7} {'ratio':>6} "
          f"{'rule status':12} {'emd status':11} {'|dW|/W':>8}")
    solve(cloud_instance("uniform", 50).problem)  # (imports and compiled kernels out of the timings)
    for family in args.families.split(","):
        for n in (int(s) for s in args.sizes.split(",")):
            for cost in args.costs.split(","):
                p = cloud_instance(family, n, seed=0).problem.with_cost(cost)
                name, params = exact_choice(p)
                times = {"rule": [], "emd": []}
                res = {}
                for _ in range(args.repeats):
                    for key, call in (("emd", lambda: solve(p, "emd")), ("rule", lambda: solve(p))):
                        t0 = time.perf_counter()
                        res[key] = call()
                        times[key].append(time.perf_counter() - t0)
                tr, te = statistics.median(times["rule"]), statistics.median(times["emd"])
                dw = abs(res["rule"].value - res["emd"].value) / max(res["emd"].value, 1e-300)
                picks = name + "".join(f" {k}={v}" for k, v in sorted(params.items()))
                print(f"{family:8} {n:5d} {cost:11} {picks:32} {tr:7.2f} {te:7.2f} {te / tr:6.2f} "
                      f"{res['rule'].status:12} {res['emd'].status:11} {dw:8.1e}", flush=True)


if __name__ == "__main__":
    main()
