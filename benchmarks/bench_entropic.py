"""Benchmark: the entropic transport solvers against the certified exact solver, W1 and W2².

Not a test: a script that prints its raw figures. For each family x size x cost it solves the
problem exactly (``otbench.transport.solve(problem)``, the default ``"exact"`` choice, certified),
then every registered entropic solver (``exact = False`` in ``solvers/transport/``) over a small
grid of ``epsilon`` (relative to ``cost_scale``) and iteration budgets (:data:`GRIDS`), and records
per setting the solve time (without the certificate), the certificate's time, the relative error of
the value (the rounded plan's cost, a feasible plan's cost: ``value >= W``) and of the certified lower
bound against the exact value, and the certified interval's relative width. It ends with, per
family x size x cost, the fastest entropic setting whose value is within 1e-2 (and 1e-4) of W,
against the exact solver's time, measured in the same run.

Each solver's grid runs in its own child process (single-threaded: ``OMP_NUM_THREADS=1``,
``torch.set_num_threads(1)``, and for jax :data:`XLA_ONE_THREAD` in ``XLA_FLAGS``), so that a 10^4 x 10^4 dense kernel's memory is returned and a
solver without a ``time_limit`` parameter can be stopped (its settings so far are kept): solvers
that take ``time_limit`` get the
per-solve cap, the others are killed at the cap plus a grace (row status ``killed``). Times are
medians of ``--repeats`` solves where the first is under 10 s, else one solve. ott-sinkhorn compiles
its loop once per problem shape (the 6-point warm-up does not pay the full problem's): a first solve
includes the compilation, repeats do not, so a median of 3 is a compiled solve's time and a single
solve includes it::

    OMP_NUM_THREADS=1 python benchmarks/bench_entropic.py --sizes 1600 > results/transport/bench_entropic.txt
    OMP_NUM_THREADS=1 python benchmarks/bench_entropic.py --sizes 10000 --grace 120 >> ...
    python benchmarks/bench_entropic.py --solvers ott-sinkhorn --grace 120 >> ...   # only ott's rows
    python benchmarks/bench_entropic.py --sizes 400 --quick      # a smoke run (a minute)
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time

#: The settings swept per entropic solver: (size class, parameters); size class "small" runs at
#: n <= 2000 only, "large" above, "all" at every size (a 10^4 dense kernel costs ~10 s per POT
#: sinkhorn-log iteration and ~7 s per GeomLoss iteration on this shared machine).
GRIDS = {
    "sinkhorn-log": [("small", {"epsilon": 1e-2, "max_iter": 100}),
                     ("large", {"epsilon": 1e-2, "max_iter": 100, "chunk": 5}),
                     ("small", {"epsilon": 1e-3, "max_iter": 1000}), ("small", {"epsilon": 1e-4, "max_iter": 1000})],
    "sinkhorn-eps-scaling": [("small", {"epsilon": 1e-3, "max_iter": 5, "inner_iter": 10}),
                             ("small", {"epsilon": 1e-4, "max_iter": 10, "inner_iter": 10})],
    "greenkhorn": [("small", {"epsilon": 1e-2, "max_iter": 10_000}),
                   ("small", {"epsilon": 3e-3, "max_iter": 100_000})],
    "screenkhorn": [("small", {"epsilon": 1e-2, "max_iter": 1000}), ("small", {"epsilon": 1e-3, "max_iter": 1000})],
    "geomloss": [("small", {"epsilon": 1e-3, "scaling": 0.9}), ("small", {"epsilon": 1e-3, "scaling": 0.97}),
                 ("small", {"epsilon": 1e-4, "scaling": 0.9}), ("small", {"epsilon": 1e-4, "scaling": 0.97}),
                 ("small", {"epsilon": 1e-5, "scaling": 0.9}), ("small", {"epsilon": 1e-5, "scaling": 0.97}),
                 ("large", {"epsilon": 1e-3, "scaling": 0.5})],
    "ott-sinkhorn": [("small", {"epsilon": 1e-2, "max_iter": 1000}), ("small", {"epsilon": 1e-3, "max_iter": 10_000}),
                     ("small", {"epsilon": 1e-4, "max_iter": 10_000, "epsilon_init": 100, "epsilon_decay": 0.995}),
                     ("small", {"epsilon": 1e-4, "max_iter": 10_000, "epsilon_init": 1000, "epsilon_decay": 0.99}),
                     ("large", {"epsilon": 1e-3, "max_iter": 10_000, "epsilon_init": 100, "epsilon_decay": 0.9,
                                "chunk": 10})],
}
QUICK = {k: v[:1] for k, v in GRIDS.items()}
TOLERANCES = (1e-2, 1e-4)
#: Largest relative width of the exact solver's certified interval accepted as the reference W.
REFERENCE_WIDTH = 1e-6
SMALL = 2000
#: XLA's CPU flags that keep jax (ott-sinkhorn) on one thread; read when jax is first imported in the child.
XLA_ONE_THREAD = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"


def _problem(family: str, n: int, cost: str):
    from otbench.bench.transport.families import cloud_instance

    return cloud_instance(family, n, seed=0).problem.with_cost(cost)


def _one(solver: str, problem, params: dict) -> dict:
    from otbench.transport import solve

    r = solve(problem, solver, keep_plan=False, **params)
    return {"solver": r.solver, "status": r.status, "value": r.value, "lower": r.lower, "upper": r.upper,
            "solve_s": r.seconds - r.certificate_seconds, "cert_s": r.certificate_seconds,
            "iterations": r.iterations, "message": r.message}


def child(cell: dict) -> None:
    """The cells of one solver's grid (run in a child process): one JSON line per setting, printed as it ends."""
    if cell["solver"] == "geomloss":
        import torch

        torch.set_num_threads(1)
    from otbench.registry import get_solver
    from otbench.transport.solve import pick_exact

    problem = _problem(cell["family"], cell["n"], cell["cost"])
    name = pick_exact(problem) if cell["solver"] == "exact" else cell["solver"]
    for params in cell["grid"]:
        params = dict(params)
        if "time_limit" in get_solver(name).schema:
            params["time_limit"] = cell["cap"]
        # warm-up (untimed): the same solver on a 6-point problem pays the imports and the numba kernels' compile
        _one(name, _problem(cell["family"], 6, cell["cost"]), params)
        runs = [_one(name, problem, params)]
        if runs[0]["solve_s"] + runs[0]["cert_s"] < 10:
            runs += [_one(name, problem, params) for _ in range(cell["repeats"] - 1)]
        out = dict(runs[0])
        out["solve_s"] = statistics.median(r["solve_s"] for r in runs)
        out["cert_s"] = statistics.median(r["cert_s"] for r in runs)
        out["runs"] = len(runs)
        print(json.dumps(out), flush=True)


def _failed(status: str, message: str) -> dict:
    return {"status": status, "message": message, "solve_s": float("nan"), "cert_s": float("nan"), "runs": 0}


def run_cell(cell: dict) -> list[dict]:
    """The settings ``cell["grid"]`` of one solver in one child process, one result per setting.

    The child is killed when the whole grid has not ended ``grace`` s past ``cap`` (times the
    repeats) per setting; the settings it finished are kept, the one it was in is ``killed`` and
    the rest ``not run``.
    """
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
           "NUMBA_NUM_THREADS": "1", "XLA_FLAGS": XLA_ONE_THREAD}
    k = len(cell["grid"])
    wall = k * (cell["cap"] * cell["repeats"]) + cell["grace"]
    status, note = None, ""
    try:
        cp = subprocess.run([sys.executable, __file__, "--cell", json.dumps(cell)], capture_output=True, text=True,
                            timeout=wall, env=env)
        out, rc, err = cp.stdout, cp.returncode, cp.stderr
    except subprocess.TimeoutExpired as exc:  # subprocess.run kills the child it started
        out, rc, err = exc.stdout or "", None, ""
        out = out.decode() if isinstance(out, bytes) else out
        status, note = "killed", f"no answer within the grid's {wall:g} s wall"
    rows = [json.loads(ln) for ln in out.splitlines() if ln.startswith("{")]
    if len(rows) < k:
        if status is None:
            status, note = "crashed", f"rc {rc}: {(err.strip().splitlines() or ['(no output)'])[-1]}"[:160]
        rows.append(_failed(status, note))
        rows += [_failed("not run", "child ended before this setting")] * (k - len(rows))
    return rows


def _fmt_params(p: dict) -> str:
    return " ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in p.items()) or "-"


def _errors(row: dict, exact: float) -> tuple[float, float, float]:
    if "value" not in row:
        return float("nan"), float("nan"), float("nan")
    return (abs(row["value"] - exact) / exact, abs(exact - row["lower"]) / exact,
            (row["upper"] - row["lower"]) / exact)


def header(args, argv) -> list[str]:
    import numpy
    import ot

    try:
        import geomloss
        import torch

        extra = f", torch {torch.__version__} (CPU, 1 thread), geomloss {geomloss.__version__}"
    except ImportError:
        extra = ", geomloss/torch not installed"
    try:
        import jax
        import ott

        extra += f", jax {jax.__version__} (CPU, XLA_FLAGS={XLA_ONE_THREAD!r}), ott-jax {ott.__version__}"
    except ImportError:
        extra += ", ott-jax/jax not installed"
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name"))
    except (OSError, StopIteration):
        pass
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    return [f"command: python benchmarks/bench_entropic.py {' '.join(argv)}".rstrip(),
            f"date: {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, commit {commit}",
            f"machine: {cpu}, {os.cpu_count()} cores SHARED with other work (load average at start "
            f"{os.getloadavg()[0]:.1f}): absolute times are inflated, ratios within this run are the figure",
            f"versions: python {platform.python_version()}, numpy {numpy.__version__}, POT {ot.__version__}{extra}",
            "every solver's grid single-threaded in its own process, each setting after an untimed warm-up solve "
            "of 6 points; time = solve without the certificate (median of "
            f"{args.repeats} where under 10 s); entropic cap {args.cap:g} s at n <= {SMALL}, "
            f"{args.cap_large:g} s above (exact: {args.cap_exact:g} s)",
            "err = |value - W| / W (value: the rounded plan's cost, >= W); lo-err = (W - lower) / W; "
            "width = (upper - lower) / W; W = the exact solver's certified value"]


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cell", help=argparse.SUPPRESS)
    ap.add_argument("--families", nargs="+", default=["uniform"], choices=["uniform", "gmm"])
    ap.add_argument("--sizes", nargs="+", type=int, default=[1600, 10_000])
    ap.add_argument("--costs", nargs="+", default=["euclidean", "sqeuclidean"], choices=["euclidean", "sqeuclidean"])
    ap.add_argument("--solvers", nargs="+", default=None, help="entropic solvers (default: every one registered)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cap", type=float, default=15.0, help="per-solve time cap (s) at n <= 2000")
    ap.add_argument("--cap-large", type=float, default=60.0, help="per-solve time cap (s) above n = 2000")
    ap.add_argument("--cap-exact", type=float, default=300.0, help="time_limit (s) of the exact solver")
    ap.add_argument("--grace", type=float, default=60.0, help="seconds past the cap before a child is killed")
    ap.add_argument("--quick", action="store_true", help="the first setting of each solver only")
    args = ap.parse_args(argv)
    if args.cell:
        child(json.loads(args.cell))
        return 0
    from otbench.transport.solve import transport_solvers

    available = [i.name for i in transport_solvers() if not i.exact and i.available]
    names = [s for s in (args.solvers or available) if s in available and s in GRIDS]
    grids = QUICK if args.quick else GRIDS
    for line in header(args, argv):
        print(line, flush=True)
    print(f"entropic solvers: {', '.join(names)}; not run (unavailable or no grid): "
          f"{', '.join(i.name for i in transport_solvers() if not i.exact and i.name not in names) or 'none'}")
    fmt = "{:<8} {:>6} {:<11} {:<21} {:<34} {:<11} {:>9} {:>7} {:>9} {:>9} {:>9} {:>5}"
    print(fmt.format("family", "n", "cost", "solver", "setting", "status", "solve s", "cert s", "err",
                     "lo-err", "width", "runs"), flush=True)
    summary, t_start = [], time.perf_counter()
    for family in args.families:
        for n in args.sizes:
            for cost in args.costs:
                summary.append(_block(args, grids, names, family, n, cost, fmt))
                print("  -> " + summary[-1], flush=True)
    print("\nsummary: fastest entropic setting with err <= tol (solve time, same run), against the exact solver")
    for line in summary:
        print(line)
    print(f"total wall {time.perf_counter() - t_start:.0f} s")
    return 0


def _block(args, grids, names, family, n, cost, fmt) -> str:
    cap = args.cap if n <= SMALL else args.cap_large
    base = {"family": family, "n": n, "cost": cost, "repeats": args.repeats, "cap": cap, "grace": args.grace}
    ex = run_cell({**base, "cap": args.cap_exact, "solver": "exact", "grid": [{}]})[0]
    print(fmt.format(family, n, cost, "exact:" + ex.get("solver", "?"), "-", ex["status"], f"{ex['solve_s']:.3f}",
                     f"{ex['cert_s']:.2f}", "-", "-", f"{(ex['upper'] - ex['lower']) / ex['value']:.1e}"
                     if "value" in ex else "-", ex["runs"]), flush=True)
    # the reference: the exact solver's certified value, "optimal" (width <= 1e-9) or, when its interval is not
    # closed to 1e-9, certified to REFERENCE_WIDTH relative (far below the 1e-2 / 1e-4 targets; said in the line)
    if "value" not in ex or (ex["upper"] - ex["lower"]) > REFERENCE_WIDTH * ex["lower"]:
        return f"{family} n={n} {cost}: no certified exact value ({ex['status']}: {ex.get('message', '')})"
    W, rows = ex["value"], []
    for name in names:
        grid = [params for size_class, params in grids[name]
                if size_class == "all" or (size_class == "small") == (n <= SMALL)]
        if not grid:
            continue
        for params, r in zip(grid, run_cell({**base, "solver": name, "grid": grid})):
            err, lo, width = _errors(r, W)
            rows.append((name, params, r, err))
            print(fmt.format(family, n, cost, name, _fmt_params(params), r["status"], f"{r['solve_s']:.3f}",
                             f"{r['cert_s']:.2f}", f"{err:.1e}", f"{lo:.1e}", f"{width:.1e}", r["runs"]), flush=True)
            if r["status"] in ("killed", "crashed"):
                print(f"    ({r['message']})", flush=True)
    parts = [f"{family} n={n} {cost} (W = {W:.10g}, certified width {(ex['upper'] - ex['lower']) / W:.1e}): "
             f"exact {ex['solver']} {ex['status']} {ex['solve_s']:.3f} s"]
    for tol in TOLERANCES:
        hits = [(r["solve_s"], name, params) for name, params, r, err in rows if err <= tol]
        if hits:
            t, name, params = min(hits, key=lambda h: h[0])
            parts.append(f"to {tol:g}: {name} {_fmt_params(params)} {t:.3f} s ({t / ex['solve_s']:.2f}x exact)")
        else:
            parts.append(f"to {tol:g}: none of {len(rows)} settings")
    ok = [(err, name, params, r) for name, params, r, err in rows if err == err]
    if ok:
        err, name, params, r = min(ok, key=lambda h: h[0])
        parts.append(f"best err {err:.1e} ({name} {_fmt_params(params)}, {r['solve_s']:.3f} s)")
    return "; ".join(parts)


if __name__ == "__main__":
    sys.exit(main())
