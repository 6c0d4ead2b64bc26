"""Start-up time of the main command, `otbench explore --preset paper`, end to end as a user runs it.

Every run is ``python -m otbench explore --out DIR --no-progress`` in a fresh process (figure included
unless said), timed from outside (wall time, and the child's CPU time: user + sys). Prints

* where numba's kernel cache of this tree lives by default (``kernel_cache.cache_folders()[0]``);
* warm: after one run with ``--path indexed`` (which compiles the indexed path's kernels, or loads them,
  into numba's default cache and marks them in ``otbench-kernels.json`` there), the median (min, max)
  of ``--repeats`` runs with the default ``--path auto``, with and without the figure, and of
  ``otbench --version`` (interpreter and CLI start-up); the path each run took (summary.json);
* cold: ``--cold`` first runs on a fresh machine, each with ``NUMBA_CACHE_DIR`` set to a new empty folder:
  no compiled kernel on disk and no ``otbench-kernels.json`` (so no rent either); the Python bytecode
  caches (``__pycache__/*.pyc``) are present, as after ``pip install``. Once with the default
  ``--path auto`` (which then takes the numpy reference path, compiling nothing), once with
  ``--path indexed`` (compiling the kernels: what every first run did before ``auto``'s cost model);
* with ``--cost-model``: the measurements behind ``otbench.engine.paths``' constants: seconds per
  agent-step of the numpy reference path (``OTBENCH_DISABLE_NUMBA=1``) at three sizes N, and the seconds
  that compiling each path's kernels takes (``compile_seconds`` of a run with an empty cache);
* where a warm run's time goes: each stage of the command timed in one process;
* the import floor: the interpreter, numpy, numba and matplotlib's Figure with the Agg canvas imported
  alone, each in a fresh process (what no warm run with the figure can go below), and the same with numba's
  first call of a cached function (its CPU target's initialisation, which imports scipy.linalg: what no warm
  run on a compiled path can go below).

With ``--baseline SRC`` the warm and cold runs are made, interleaved, with the otbench source tree SRC on
``PYTHONPATH`` too (e.g. the commit before a change), so that the ratio comes from one run::

    git archive 39017b8 otbench solvers strategies | tar -x -C /tmp/otb_base13

Usage (pinned to one core; say in the results whether the other core was busy)::

    taskset -c 1 python benchmarks/bench_startup.py --repeats 7 --cold 2 --cost-model --baseline /tmp/otb_base13 \
        | tee results/bench_startup.txt
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

STAGES = r"""
import time
t = [time.perf_counter()]
import otbench.cli                                         # package, numpy, the CLI
t.append(time.perf_counter())
import numba                                               # numba itself
t.append(time.perf_counter())
from otbench.engine import explore
from otbench.scenario import paper_scenario
sc = paper_scenario()
r = explore(sc)                                            # the engine loads the cached kernels, then explores
t.append(t[-1] + r.timings["compile_seconds"])             # (loading the kernels, as the engine timed it)
t.append(time.perf_counter())                              # the exploration itself (and its set-up)
import matplotlib.figure, matplotlib.backends.backend_agg  # matplotlib (no pyplot)
t.append(time.perf_counter())
from otbench.plotting import figure_paper, render_png
fig = figure_paper(r)                                      # building the figure's artists
t.append(time.perf_counter())
render_png(fig, OUT + "/figure.png")                       # drawing and PNG encoding
t.append(time.perf_counter())
from pathlib import Path
from otbench.io import result_writers
for name, w in result_writers(r).items():                  # summary, parquet, CSV, npy
    w(Path(OUT) / name)
t.append(time.perf_counter())
names = ["import otbench.cli", "import numba", "kernel load", "exploration", "import matplotlib",
         "build figure", "draw + PNG", "data files"]
print(" ".join(f"{n}={b - a:.3f}" for n, a, b in zip(names, t, t[1:])))
"""


CPU: list[float] = []  # CPU seconds (user + sys) of each command run, beside its wall time


def _run(args: list[str], env: dict) -> float:
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    # cwd: a neutral folder, since `python -m` puts the working directory first on sys.path (a checkout
    # there would shadow the tree under test)
    p = subprocess.run([sys.executable, "-m", "otbench", *args], capture_output=True, text=True, env=env,
                       cwd=tempfile.gettempdir())
    dt = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    CPU.append(r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime)
    if p.returncode != 0:
        raise SystemExit(f"otbench {' '.join(args)} failed ({p.returncode}): {p.stderr.strip()}")
    return dt


def _stats(xs: list[float]) -> str:
    return f"median {statistics.median(xs):.3f} s (min {min(xs):.3f}, max {max(xs):.3f}, n = {len(xs)})"


COST_MODEL = r"""
import json, sys, time
from otbench import explore, paper_scenario
out = {}
for N, M in ((400, 300), (1600, 300), (6400, 75)):
    sc = paper_scenario().replace(N=N, M=M)
    cpu = []
    for _ in range(3):
        c0 = time.process_time()
        r = explore(sc, path="reference")
        cpu.append(time.process_time() - c0)
    out[N] = (sorted(cpu)[1], sum(r.steps_per_agent))
print(json.dumps(out))
"""

COMPILE = r"""
import json, sys
from otbench import explore, paper_scenario
r = explore(paper_scenario(), path=sys.argv[1], **({"observers": [lambda s: None]} if sys.argv[1] == "compiled" else {}))
print(json.dumps(r.timings["compile_seconds"]))
"""


def _py(code: str, env: dict, *args: str) -> str:
    p = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, env=env,
                       cwd=tempfile.gettempdir())
    if p.returncode != 0:
        raise SystemExit(f"failed: {p.stderr.strip()[-500:]}")
    return p.stdout.strip().splitlines()[-1]


def _cost_model(env: dict, d: Path) -> None:
    from otbench.engine.paths import COMPILE_SECONDS, REFERENCE_COST

    print("\ncost model of path='auto' (otbench.engine.paths: REFERENCE_COST a + b N seconds per agent-step, "
          f"now {REFERENCE_COST[0] * 1e6:g} + {REFERENCE_COST[1] * 1e6:g} N us; COMPILE_SECONDS {COMPILE_SECONDS}):")
    res = json.loads(_py(COST_MODEL, {**env, "OTBENCH_DISABLE_NUMBA": "1"}))
    for N, (cpu, steps) in res.items():
        print(f"  numpy reference, N = {N}: {1e6 * cpu / steps:.0f} us per agent-step CPU "
              f"(median of 3, {steps} agent-steps; the model says {1e6 * (REFERENCE_COST[0] + REFERENCE_COST[1] * int(N)):.0f})")
    for path in ("indexed", "compiled"):
        secs = float(_py(COMPILE, {**env, "NUMBA_CACHE_DIR": str(d / f"numba-cost-{path}")}, path))
        print(f"  compiling the {path} path's kernels for the paper preset (empty cache): {secs:.2f} s")


#: What a warm run with the figure cannot do without: the interpreter, and importing the libraries it draws with.
FLOOR = {
    "python -c pass": "pass",
    "import numpy": "import numpy",
    "import numpy, numba": "import numpy, numba",
    "import numpy + matplotlib (Figure, Agg; no pyplot)": ("import numpy\nfrom matplotlib.figure import Figure\n"
                                                          "from matplotlib.backends.backend_agg import FigureCanvasAgg"),
    "all three": ("import numpy, numba\nfrom matplotlib.figure import Figure\n"
                  "from matplotlib.backends.backend_agg import FigureCanvasAgg"),
}


#: A module with one cached numba function: its first call from the cache initialises numba's CPU target (which
#: imports numba's numpy implementations and, through numba.np.arraymath's BLAS check, scipy.linalg).
_FIRST_CALL = "import numba\n\n@numba.njit(cache=True)\ndef f(x):\n    return x + 1.0\n"


def _floor(env: dict, repeats: int) -> None:
    """The import floor of a warm run with the figure: each import alone in a fresh process, timed from outside;
    and the floor of any run that calls a compiled kernel: numba's first call of a cached function."""
    print("\nimport floor (each line a fresh `python -c`, timed from outside; no otbench code runs):")
    d = Path(tempfile.mkdtemp(prefix="otb-floor-"))
    (d / "nbfloor.py").write_text(_FIRST_CALL)
    env = {**env, "NUMBA_CACHE_DIR": str(d / "cache"), "PYTHONPATH": str(d)}
    floor = {**FLOOR, "all three + numba's first call of a cached kernel": (
        FLOOR["all three"] + "\nimport nbfloor\nnbfloor.f(1.0)")}
    _py("import nbfloor\nnbfloor.f(1.0)\nprint(1)", env)  # (fills the cache)
    times: dict[str, list[float]] = {k: [] for k in floor}
    for _ in range(repeats):  # (interleaved)
        for k, code in floor.items():
            t = time.perf_counter()
            _py(code + "\nprint(1)", env)
            times[k].append(time.perf_counter() - t)
    for k, xs in times.items():
        print(f"  {k:<52} wall {_stats(xs)}")
    print(f"  a warm run with the figure imports all three: {statistics.median(times['all three']):.3f} s of the "
          "1.5 s target before the CLI, the kernels, the exploration or the drawing start")
    last = statistics.median(times["all three + numba's first call of a cached kernel"])
    print(f"  one that calls a compiled kernel also initialises numba's CPU target: {last:.3f} s before any of them")


def _path_of(out: str) -> str:
    s = json.loads((Path(out) / "summary.json").read_text())
    return f"path {s.get('path', '?')!r}, compile_seconds {s['compile_seconds']:.3f}, wall_seconds {s['wall_seconds']:.3f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0], allow_abbrev=False)
    ap.add_argument("--repeats", type=int, default=7, help="timed warm runs per variant (default 7)")
    ap.add_argument("--cold", type=int, default=2, help="cold runs, each with a fresh numba cache (default 2)")
    ap.add_argument("--baseline", type=Path, help="an otbench source tree to time beside this one (PYTHONPATH)")
    ap.add_argument("--cost-model", action="store_true", help="also measure the constants of auto's cost model")
    a = ap.parse_args()
    env = {**os.environ, "MPLBACKEND": "Agg"}
    for k in ("OTBENCH_DEBUG", "NUMBA_CACHE_DIR", "OTBENCH_DISABLE_NUMBA"):
        env.pop(k, None)
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} cores, affinity {sorted(os.sched_getaffinity(0))}")
    print(f"this tree: {_py('import otbench; print(otbench.__file__)', env)}")
    print("numba's default kernel cache of this tree: "
          f"{_py('from otbench.engine import kernel_cache; print(kernel_cache.cache_folders()[0])', env)}")
    base_env = None if a.baseline is None else {**env, "PYTHONPATH": str(a.baseline.resolve())}
    if base_env is not None:
        print(f"baseline:  {_py('import otbench; print(otbench.__file__)', base_env)}")
    with tempfile.TemporaryDirectory() as d:
        out = str(Path(d) / "out")
        _run(["explore", "--out", out, "--no-progress", "--path", "indexed"], env)  # fills (or loads) the cache
        variants = {
            "otbench --version": (["--version"], env),
            "otbench explore (paper, with figure)": (["explore", "--out", out, "--no-progress"], env),
            "otbench explore --no-figure": (["explore", "--out", out, "--no-progress", "--no-figure"], env),
        }
        if base_env is not None:
            bout = str(Path(d) / "base")
            _run(["explore", "--out", bout, "--no-progress"], base_env)
            variants["baseline: explore (paper, with figure)"] = (["explore", "--out", bout, "--no-progress"], base_env)
            variants["baseline: explore --no-figure"] = (["explore", "--out", bout, "--no-progress", "--no-figure"],
                                                          base_env)
        times: dict[str, list[float]] = {k: [] for k in variants}
        cpu: dict[str, list[float]] = {k: [] for k in variants}
        for _ in range(a.repeats):  # interleaved, so that a busy moment hits every variant alike
            for k, (v, e) in variants.items():
                times[k].append(_run(v, e))
                cpu[k].append(CPU[-1])
        print("\nwarm (numba's cache holds the kernels): wall time, and CPU time (user + sys)")
        for k, xs in times.items():
            print(f"  {k:<40} wall {_stats(xs)}")
            print(f"  {'':<40} CPU  {_stats(cpu[k])}")
        if base_env is not None:
            for k in ("explore (paper, with figure)", "explore --no-figure"):
                new, old = statistics.median(times[f"otbench {k}"]), statistics.median(times[f"baseline: {k}"])
                nc, oc = statistics.median(cpu[f"otbench {k}"]), statistics.median(cpu[f"baseline: {k}"])
                print(f"  {k}: this tree / baseline = {new / old:.2f} wall ({old:.3f} s -> {new:.3f} s), "
                      f"{nc / oc:.2f} CPU ({oc:.3f} s -> {nc:.3f} s)")
        print(f"  last warm run: {_path_of(out)}")
        print("\ncold (NUMBA_CACHE_DIR = a new empty folder: no compiled kernel, no otbench-kernels.json; .pyc present):")
        for i in range(a.cold):
            for label, extra in (("auto", []), ("--path indexed", ["--path", "indexed"])):
                cache = Path(d) / f"numba-cache-{i}-{extra[-1] if extra else 'auto'}"
                dt = _run(["explore", "--out", out, "--no-progress", *extra], {**env, "NUMBA_CACHE_DIR": str(cache)})
                print(f"  run {i}, {label:<15} {dt:.3f} s end to end ({CPU[-1]:.3f} s CPU); {_path_of(out)}")
            if base_env is not None:
                bcache = Path(d) / f"numba-cache-base-{i}"
                dt = _run(["explore", "--out", bout, "--no-progress"], {**base_env, "NUMBA_CACHE_DIR": str(bcache)})
                s = json.loads((Path(bout) / "summary.json").read_text())
                print(f"  run {i}, baseline        {dt:.3f} s end to end ({CPU[-1]:.3f} s CPU); "
                      f"compile_seconds {s['compile_seconds']:.3f}")
        if a.cost_model:
            _cost_model(env, Path(d))
        _floor(env, a.repeats)
        print("\nstages of one warm run, timed in one process (wall seconds):")
        for _ in range(3):
            p = subprocess.run([sys.executable, "-c", f"OUT = {out!r}\n" + STAGES], capture_output=True,
                               text=True, env=env, cwd=tempfile.gettempdir())
            print("  " + (p.stdout.strip() or p.stderr.strip()[-300:]))


if __name__ == "__main__":
    main()
