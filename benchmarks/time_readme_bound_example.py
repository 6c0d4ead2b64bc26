"""Time the README's bound example ("Checking Theorem 1's bound") exactly as written.

Extracts the README's Python block that uses ``BoundObserver`` and runs it in a
fresh interpreter ``--repeats`` times (imports and numba cache loads included,
as a user sees it), printing each wall time and the median. The first run of a
session may also compile kernels; the numba cache makes later runs faster.

Usage::

    taskset -c 1 python benchmarks/time_readme_bound_example.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def bound_block() -> str:
    """The README's Python block that uses ``BoundObserver``."""
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)
    found = [b for b in blocks if "BoundObserver" in b]
    if len(found) != 1:
        raise SystemExit(f"expected one README block with BoundObserver, found {len(found)}")
    return found[0]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    code = bound_block() + "\nprint('\\nchecks:', len(obs.frame()), 'violations:', int(obs.frame().violation.sum()))\n"
    times = []
    for i in range(args.repeats):
        t0 = time.perf_counter()
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
        times.append(time.perf_counter() - t0)
        print(f"run {i + 1}: {times[-1]:.2f} s; {out.stdout.strip().splitlines()[-1]}")
    print(f"median of {len(times)}: {statistics.median(times):.2f} s (wall, fresh interpreter each run)")
    print(f"cores allowed: {sorted(os.sched_getaffinity(0))} of {os.cpu_count()}; "
          f"load average (1 min) at the end: {os.getloadavg()[0]:.2f} (other processes share the machine)")


if __name__ == "__main__":
    main()
