"""``path="auto"`` does not depend on history: run 1 and run 20 of `otbench explore --preset paper` in a fresh
environment take the same path and the same engine time; after `otbench warmup`, the compiled path's time.

Each run is ``python -m otbench explore --preset paper --out DIR --no-progress`` (figure included) in a fresh
process, with ``NUMBA_CACHE_DIR`` set to one new empty folder for the whole benchmark (a fresh machine: no
compiled kernel on disk). The engine time is ``wall_seconds`` of the run's summary.json (the main loop, without
compiling or loading kernels); the path and its reason are summary.json's too. Prints, for runs 1..N (default
20), each run's path and engine time, then run 1 and run N side by side; then it runs ``otbench warmup`` (timed)
and ``--after`` more runs (default 3) and prints their path and engine time.

Usage (a few minutes; most of it is the warm-up's compile)::

    python benchmarks/bench_auto_path.py | tee results/bench_auto_path.txt
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _run(args: list[str], env: dict, out: Path | None = None) -> tuple[float, dict, str]:
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "otbench", *args], env=env, capture_output=True, text=True, timeout=900)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"otbench {' '.join(args)} failed ({p.returncode}):\n{p.stderr}")
    summary = json.loads((out / "summary.json").read_text()) if out is not None else {}
    return wall, summary, p.stdout


def _explore(env: dict, out: Path) -> tuple[float, dict]:
    wall, s, _ = _run(["explore", "--preset", "paper", "--out", str(out), "--no-progress"], env, out)
    return wall, s


def _line(i, wall: float, s: dict) -> str:
    return (f"run {i:>2}: path {s['path']!r:26} engine {s['wall_seconds'] * 1e3:7.1f} ms  "
            f"compile/load {s['compile_seconds']:5.2f} s  command {wall:5.2f} s  ({s['path_reason']})")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--after", type=int, default=3)
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="otbench-auto-"))
    env = {**os.environ, "MPLBACKEND": "Agg", "NUMBA_CACHE_DIR": str(tmp / "numba")}
    for k in ("OTBENCH_DISABLE_NUMBA", "OTBENCH_DEBUG"):
        env.pop(k, None)
    print(f"# bench_auto_path: python {sys.version.split()[0]}, {os.cpu_count()} cpu(s), "
          f"load {os.getloadavg()[0]:.2f}, NUMBA_CACHE_DIR fresh and empty ({tmp / 'numba'})")
    print(f"# {a.runs} runs of `otbench explore --preset paper` in fresh processes, figure included")
    runs = []
    for i in range(1, a.runs + 1):
        wall, s = _explore(env, tmp / "out")
        runs.append((wall, s))
        print(_line(i, wall, s), flush=True)
    first, last = runs[0][1], runs[-1][1]
    eng = [s["wall_seconds"] for _, s in runs]
    print(f"run 1 : path {first['path']!r}, engine {first['wall_seconds'] * 1e3:.1f} ms")
    print(f"run {a.runs}: path {last['path']!r}, engine {last['wall_seconds'] * 1e3:.1f} ms")
    print(f"same path in all {a.runs} runs: {len({s['path'] for _, s in runs}) == 1}; engine median "
          f"{statistics.median(eng) * 1e3:.1f} ms (min {min(eng) * 1e3:.1f}, max {max(eng) * 1e3:.1f})")
    wall, _, out = _run(["warmup"], env)
    print(f"# otbench warmup: {wall:.1f} s")
    print("".join(f"#   {line}\n" for line in out.splitlines()), end="")
    after = []
    for i in range(1, a.after + 1):
        wall, s = _explore(env, tmp / "out")
        after.append(s["wall_seconds"])
        print("after warmup " + _line(i, wall, s), flush=True)
    if after:
        print(f"after warmup: engine median {statistics.median(after) * 1e3:.1f} ms over {len(after)} runs")
    return 0 if len({s["path"] for _, s in runs}) == 1 else 1


if __name__ == "__main__":
    sys.exit(main())
