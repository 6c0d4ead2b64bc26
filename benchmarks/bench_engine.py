"""Benchmark the engine on the paper scenario with the greedy solver.

Not a test: a script that prints the wall time per run and per agent-step
(medians over repeats, after warm-up runs that also pay any one-time JIT
compile), the per-stage breakdown from ``result.timings``, and the machine.
Pin it to one core for stable numbers::

    taskset -c 0 python benchmarks/bench_engine.py            # 7 repeats after 1 warm-up
    taskset -c 0 python benchmarks/bench_engine.py --repeats 15 --seed 3
    OTBENCH_DISABLE_NUMBA=1 taskset -c 0 python benchmarks/bench_engine.py   # the pure-numpy path

Acceptance target: the paper scenario (seed 36) in at most 30 ms (median, warm, one core).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time


import otbench

#: timings that are not stages of the loop (the loop itself, the kernels' compile before it, and
#: ``solve``, a part of ``turn``)
NOT_STAGES = ("wall", "compile", "solve")


def stages(result) -> list[str]:
    """The loop's stage names in ``result.timings`` (whatever this version of the engine reports)."""
    names = [k[: -len("_seconds")] for k in result.timings if k.endswith("_seconds")]
    return [n for n in names if n not in NOT_STAGES]


def machine() -> dict[str, str]:
    """The machine and versions (:func:`otbench.bench.machine_info`), and whether the numba kernels run."""
    try:
        from otbench.engine import _kernels as kernels
    except ImportError:  # (the engine before its rebuild, for before/after figures)
        from otbench import _kernels as kernels
    from otbench.bench import machine_info

    info = {k: str(v) for k, v in machine_info().items() if v != ""}
    if kernels.load() is None:
        disabled = os.environ.get("OTBENCH_DISABLE_NUMBA", "") not in ("", "0")
        info["numba"] = "disabled (OTBENCH_DISABLE_NUMBA)" if disabled else "not installed (pure numpy path)"
    return info


def contact_tests(sc, samples) -> tuple[int | None, int | None]:
    """``(tests, merges)``: how many contact tests and merges one more run makes (None on a tree without the skip)."""
    try:
        from otbench.engine import _turn_kernels as tk
    except ImportError:
        return None, None
    if not hasattr(tk, "nearest_other"):
        return None, None
    counts = {"tests": 0, "merges": 0}
    test, merge = tk.nearest_other, tk.merge

    def counted_test(*a):
        counts["tests"] += 1
        return test(*a)

    def counted_merge(*a):
        counts["merges"] += 1
        return merge(*a)

    made = []  # (the one-call agent turn tests contact inside its kernel: it counts them itself)
    try:
        from otbench.engine import whole
    except ImportError:
        whole = None
    if whole is not None:
        init = whole.WholeTurns.__init__
        whole.WholeTurns.__init__ = lambda self, *a: (made.append(self), init(self, *a))[1]
    tk.nearest_other, tk.merge = counted_test, counted_merge
    try:
        res = otbench.explore(sc, samples)
    finally:
        tk.nearest_other, tk.merge = test, merge
        if whole is not None:
            whole.WholeTurns.__init__ = init
    if made:
        from otbench.engine import _agent_kernels as ak

        return counts["tests"] + int(made[0].S[ak.TESTS]), len(res.contacts)
    return counts["tests"], counts["merges"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=7, help="timed runs (default 7)")
    ap.add_argument("--warmup", type=int, default=1, help="untimed runs first (default 1)")
    ap.add_argument("--seed", type=int, default=None, help="scenario seed (default: the paper preset's, 36)")
    args = ap.parse_args(argv)

    sc = otbench.paper_scenario()
    if args.seed is not None:
        sc = sc.replace(seed=args.seed)
    args.seed = sc.seed
    samples = otbench.draw_samples(sc)

    t = time.perf_counter()
    for _ in range(max(1, args.warmup)):
        otbench.explore(sc, samples)
    first = time.perf_counter() - t

    walls, cpus, results = [], [], []
    for _ in range(args.repeats):
        t, c = time.perf_counter(), time.process_time()
        res = otbench.explore(sc, samples)
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
        results.append(res)
    res = results[0]
    n_steps = int(sum(res.steps_per_agent))
    med = statistics.median(walls)
    inner = statistics.median(r.timings["wall_seconds"] for r in results)

    print("machine")
    for k, v in machine().items():
        print(f"  {k:16s} {v}")
    print(f"scenario          paper preset, seed {args.seed}, solver greedy")
    print(f"  T = {res.T}, agent-steps = {n_steps}, status = {res.status}")
    print(f"warm-up           {args.warmup} run(s), {first:.2f} s (includes any JIT compile / cache load)")
    print(f"timed             {args.repeats} runs")
    print(f"  wall per run    median {med * 1e3:8.1f} ms   (min {min(walls) * 1e3:.1f}, max {max(walls) * 1e3:.1f})")
    print(f"  cpu per run     median {statistics.median(cpus) * 1e3:8.1f} ms   (min {min(cpus) * 1e3:.1f}; this "
          "process's CPU time, less sensitive to the other core's load)")
    print(f"  main loop       median {inner * 1e3:8.1f} ms   (result.timings['wall_seconds'])")
    print(f"  per agent-step  median {med / n_steps * 1e6:8.2f} us")
    print("stages            median over runs, per agent-step (us) and share of the main loop")
    for s in stages(res):
        v = statistics.median(r.timings[f"{s}_seconds"] for r in results)
        print(f"  {s:10s} {v / n_steps * 1e6:8.2f} us  {100 * v / inner:5.1f} %")
    if res.timings.get("contact_seconds") == 0.0 and res.timings.get("bound_seconds") == 0.0:
        print("  (the one-call agent turn: contact, turn and bound are one kernel call, all timed as turn)")
    rest = inner - sum(statistics.median(r.timings[f"{s}_seconds"] for r in results) for s in stages(res))
    print(f"  {'(loop)':10s} {rest / n_steps * 1e6:8.2f} us  {100 * rest / inner:5.1f} %   bookkeeping between stages")
    if "compile_seconds" in res.timings:
        print(f"  compile/load    {results[0].timings['compile_seconds']:.3f} s in the first timed run "
              "(0: done by the warm-up in this process)")
    tests, merges = contact_tests(sc, samples)
    if tests is not None:
        print(f"contact tests     {tests} of {n_steps} agent turns ran the test (the rest skipped it: no agent could "
              f"have come within r_comm since); {merges} merges")
    verdict = "meets" if med <= 0.03 else "MISSES"
    print(f"target            median {med * 1e3:.1f} ms vs 30 ms: {verdict}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
