"""Wall time and peak memory of the CLI verbs as a newcomer runs them (the README's table of verbs).

Each command runs once in a fresh process with its outputs in a temporary folder; printed: the command,
its exit code, wall seconds and the child's peak RSS (``getrusage``). Usage::

    python benchmarks/time_cli_verbs.py > results/cli_verbs.txt
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

COMMANDS = [
    "explore --preset paper --out {t}/paper --no-progress",
    "solvers",
    "wasserstein {t}/s.csv {t}/t.csv",
    "validate-bound --out {t}/vb --no-progress",
    "bench steplp --quick --out {t}/bs --no-progress",
    "bench transport --quick --out {t}/bt --no-progress",
]


def _points(path: Path, n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    rows = np.column_stack([rng.random((n, 2)), np.full(n, 1.0 / n)])
    np.savetxt(path, rows, delimiter=",", header="x,y,mass", comments="")


def main() -> None:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    with tempfile.TemporaryDirectory() as t:
        _points(Path(t) / "s.csv", 2000, 0)
        _points(Path(t) / "t.csv", 2000, 1)
        print(f"# otbench CLI verbs, one fresh process each; python {sys.version.split()[0]}, {os.cpu_count()} cores")
        for cmd in COMMANDS:
            argv = [sys.executable, "-m", "otbench", *cmd.format(t=t).split()]
            before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
            t0 = time.perf_counter()
            p = subprocess.run(argv, env=env, capture_output=True, text=True)
            wall = time.perf_counter() - t0
            peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
            print(f"otbench {cmd.format(t='TMP')}: exit {p.returncode}, {wall:.1f} s wall, "
                  f"peak RSS {max(peak, before) / 1024:.0f} MB (max over the children so far)", flush=True)


if __name__ == "__main__":
    main()
