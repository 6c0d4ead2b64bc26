"""The engine benchmark of ``bench_engine.py``, this tree against a baseline tree, interleaved in one run.

On a machine whose speed drifts (a shared host), two benchmark runs minutes apart can differ by half;
here both trees run alternately: ``--rounds`` rounds, each a fresh process per tree (warm-up run, then
``--repeats`` timed runs of the paper preset, seed 36, default path), so that a slow moment hits both
alike. Prints each tree's median and minimum over all its timed runs, the ratio of the medians, and
each round's medians (the spread). Pin it to one core::

    git worktree add --detach /tmp/otb_base 857b8b2
    taskset -c 0 python benchmarks/bench_engine_ab.py --baseline /tmp/otb_base --rounds 8 --repeats 7
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

RUNS = r"""
import json, sys, time
import otbench
sc = otbench.paper_scenario()
Y = otbench.draw_samples(sc)
otbench.explore(sc, Y)
out = []
for _ in range(int(sys.argv[1])):
    t = time.perf_counter()
    r = otbench.explore(sc, Y)
    out.append(time.perf_counter() - t)
print(json.dumps({"walls": out, "T": r.T, "agent_steps": int(sum(r.steps_per_agent)), "file": otbench.__file__}))
"""


def _runs(tree: Path, repeats: int) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    p = subprocess.run([sys.executable, "-c", RUNS, str(repeats)], capture_output=True, text=True, env=env,
                       cwd=str(tree))
    if p.returncode != 0:
        raise SystemExit(f"{tree}: {p.stderr.strip()[-400:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", type=Path, required=True, help="the otbench source tree to compare with")
    ap.add_argument("--rounds", type=int, default=8, help="alternations of the two trees (default 8)")
    ap.add_argument("--repeats", type=int, default=7, help="timed runs per tree and round (default 7)")
    a = ap.parse_args(argv)
    trees = {"this tree": Path(__file__).resolve().parents[1], "baseline": a.baseline.resolve()}
    walls: dict[str, list[float]] = {k: [] for k in trees}
    rounds: dict[str, list[float]] = {k: [] for k in trees}
    info = {}
    for _ in range(a.rounds):
        for name, tree in trees.items():
            r = _runs(tree, a.repeats)
            walls[name] += r["walls"]
            rounds[name].append(statistics.median(r["walls"]))
            info[name] = r
    print(f"paper preset (seed 36), default path; {a.rounds} rounds x {a.repeats} timed runs per tree, interleaved; "
          f"affinity {sorted(os.sched_getaffinity(0))}, load average at the end {os.getloadavg()[0]:.2f}")
    for name in trees:
        w = walls[name]
        print(f"  {name:<10} {info[name]['file']}: T = {info[name]['T']}, agent-steps {info[name]['agent_steps']}")
        print(f"  {'':<10} median {statistics.median(w) * 1e3:.1f} ms (min {min(w) * 1e3:.1f}, max {max(w) * 1e3:.1f}, "
              f"n = {len(w)}); round medians {', '.join(f'{x * 1e3:.1f}' for x in rounds[name])}")
    ratio = statistics.median(walls["this tree"]) / statistics.median(walls["baseline"])
    per_round = [x / y for x, y in zip(rounds["this tree"], rounds["baseline"])]
    print(f"  this tree / baseline: {ratio:.3f} (median of all runs); per round {', '.join(f'{x:.2f}' for x in per_round)}")
    med = statistics.median(walls["this tree"])
    print(f"target            median {med * 1e3:.1f} ms vs 30 ms: {'meets' if med <= 0.03 else 'MISSES'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
