"""Benchmark: exact W at scale with emd-shortlist, certified, with time and peak RSS.

Not a test: a script that prints its figures (wall and CPU seconds of the solve, medians over
repeats: on a shared core the CPU time is the steadier figure; each cell solved in its own child
process, peak RSS from ``resource.getrusage`` there, after a warm-up solve of
a 2-point problem that pays the imports and the numba kernels), with the machine. Pin it
to one core (the machine's other core is shared with other work)::

    taskset -c 1 python benchmarks/bench_transport_scale.py            # everything (a few minutes)
    taskset -c 1 python benchmarks/bench_transport_scale.py --quick    # paper size only

Cells:

1. ``uniform-1e4``: 10^4 x 10^4 uniform points on the paper's domain (1500 x
   1800), uniform masses; emd-shortlist (a dense cost matrix and plan would
   need 1.6 GB each). Target: < 2 GB peak RSS.
2. ``large-uniform`` / ``large-assumption1``: the ``large`` preset's map
   (``otbench.draw_samples(otbench.preset("large"))``, 10^5 samples of mass
   1/N) against agent 0's trajectory in a real ``large`` run: the points
   x_0 ... x_T it visited with uniform masses 1/(T+1) ("uniform"), or the
   Assumption-1 reading (mass 1/M at each of x_1 ... x_T and the unspent
   1 - T/M at x_T: one heavy point). Target: certified in < 10 min and < 4 GB.
   The uniform reading runs under a ``time_limit`` (``--uniform-budget``,
   default 300 s) and reports the certified interval it reached.
3. ``paper-*``: shortlist vs dense POT at the paper's size (the paper preset,
   N = 1600, agent 0's Assumption-1 measure at t = 250 and 1000, and 3000 x
   3000 uniform clouds): medians of ``--repeats`` solves each, and the
   relative difference of the two certified values.
4. ``gmm-1600``, ``gmm-1e4`` (``--multiscale``): the transport bench's GMM
   clouds (``cloud_instance("gmm", n, seed=0)``), shortlist with both inits
   (and dense emd at 1600).
5. ``large-uniform-sub4`` (``--multiscale``): the uniform reading of cell 2
   thinned (every 4th trajectory point, the first 25 000 samples, masses
   renormalised: 2518 x 25000), solved by emd-shortlist with ``init="knn"``
   and ``init="multiscale"``, each under the same ``time_limit``; with
   ``--multiscale`` the paper-size and 10^4 shortlist cells are also solved with
   ``init="multiscale"`` (row solver ``emd-shortlist:ms``), and cell 2's uniform
   reading with ``init="multiscale"`` is ``large-ms-uniform``.

6. ``large-ml-uniform`` (``--multilevel``): cell 2's uniform reading solved by
   emd-shortlist with ``init="multilevel"`` (``--ml-k`` smallest reduced costs
   per row and column, default 12) under the same ``time_limit``; also cell
   5's ``large-uniform-sub4`` with it (row solver ``emd-shortlist:ml``).

``--only A B ...`` runs only the cells whose names start with one of these.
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

import numpy as np


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def child(cell: str, data: str, solver: str, repeats: int, params: dict | None = None) -> dict:
    """Solve one cell here (a fresh process) and return its figures."""
    from otbench.transport import TransportProblem, solve

    t = time.perf_counter()  # warm-up: imports (POT, scipy) and the numba kernels, not charged to the solve
    solve(TransportProblem.from_arrays([[0.0, 0.0], [1.0, 0.0]], None, [[0.0, 1.0]], None), solver)
    warm = time.perf_counter() - t
    d = np.load(data)
    p = TransportProblem(d["x"], d["a"], d["y"], d["b"])
    base = _rss_mb()
    walls, cpus, r = [], [], None
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        r = solve(p, solver, keep_plan=False, **(params or {}))
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    return {"cell": cell, "solver": r.solver, "n": p.n, "m": p.m, "value": r.value, "lower": r.lower,
            "upper": r.upper, "relative_gap": r.relative_gap, "status": r.status,
            "seconds_median": statistics.median(walls), "seconds_all": walls,
            "cpu_seconds_median": statistics.median(cpus),
            "certificate_seconds": r.certificate_seconds, "info": r.info,
            "warmup_seconds": warm, "rss_before_solve_mb": base, "peak_rss_mb": _rss_mb()}


def run_cell(cell: str, data: Path, solver: str, repeats: int = 1, params: dict | None = None) -> dict:
    """Run :func:`child` in a new process (inheriting the CPU affinity); skipped unless selected by ``--only``."""
    if ONLY and not any(cell.startswith(o) for o in ONLY):
        return {"cell": cell, "solver": solver, "skip": True}
    out = subprocess.run([sys.executable, __file__, "--child", cell, "--data", str(data), "--solver", solver,
                          "--repeats", str(repeats), "--params", json.dumps(params or {})],
                         capture_output=True, text=True, check=False)
    if out.returncode != 0:
        return {"cell": cell, "solver": solver, "error": out.stderr.strip().splitlines()[-1:]}
    return json.loads(out.stdout.strip().splitlines()[-1])


#: Cell-name prefixes to run (``--only``; empty: all).
ONLY: list[str] = []
MS = {"init": "multiscale"}


def _shortlists(cell: str, f: Path, repeats: int, multiscale: bool) -> list[dict]:
    """emd-shortlist on one cell, and with ``init="multiscale"`` too when asked (solver shown as ``...:ms``)."""
    rows = [run_cell(cell, f, "emd-shortlist", repeats)]
    if multiscale:
        r = run_cell(cell, f, "emd-shortlist", repeats, params=MS)
        rows.append({**r, "solver": r["solver"] + ":ms"})
    return rows


def _save(path: Path, x, a, y, b) -> Path:
    np.savez(path, x=x, a=a, y=y, b=b)
    return path


def trajectory_measures(positions: np.ndarray, M: int, t: int):
    """Agent measures at step ``t``: uniform over x_0..x_t, and Assumption 1 (1/M at x_1..x_t, rest at x_t)."""
    pts = positions[: t + 1]
    uni = np.full(len(pts), 1.0 / len(pts))
    a1 = np.full(t, 1.0 / M)
    a1[-1] += 1.0 - t / M
    return (pts, uni), (pts[1:], a1)


def explore_positions(name: str):
    """Samples and agent 0's positions of one run of preset ``name``."""
    import otbench

    sc = otbench.preset(name)
    Y = otbench.draw_samples(sc)
    res = otbench.explore(sc, Y)
    return sc, Y, res.positions(0)


def cells(tmp: Path, quick: bool, repeats: int, uniform_budget: float, multiscale: bool = False,
          multilevel: bool = False, ml_k: int = 12) -> list[dict]:
    rows = []
    sc, Y, pos = explore_positions("paper")
    bN = np.full(len(Y), 1.0 / len(Y))
    for t in (250, 1000):
        _, (x, a) = trajectory_measures(pos, sc.M, min(t, len(pos) - 1))
        f = _save(tmp / f"paper{t}.npz", x, a, Y, bN)
        rows.append(run_cell(f"paper-assumption1-t{t}", f, "emd", repeats))
        rows += _shortlists(f"paper-assumption1-t{t}", f, repeats, multiscale)
    rng = np.random.default_rng(0)
    dom = np.array([1500.0, 1800.0])
    f = _save(tmp / "u3000.npz", rng.random((3000, 2)) * dom, np.full(3000, 1 / 3000),
              rng.random((3000, 2)) * dom, np.full(3000, 1 / 3000))
    rows.append(run_cell("paper-uniform-3000", f, "emd", repeats))
    rows += _shortlists("paper-uniform-3000", f, repeats, multiscale)
    if quick:
        return rows
    f = _save(tmp / "u1e4.npz", rng.random((10_000, 2)) * dom, np.full(10_000, 1e-4),
              rng.random((10_000, 2)) * dom, np.full(10_000, 1e-4))
    rows += _shortlists("uniform-1e4", f, 1, multiscale)
    if multiscale:  # two different Gaussian mixtures (the transport bench's gmm family): the plan crosses clusters
        from otbench.bench.transport.families import cloud_instance

        for n in (1600, 10_000):
            q = cloud_instance("gmm", n, seed=0).problem
            f = _save(tmp / f"gmm{n}.npz", q.x, q.a, q.y, q.b)
            if n == 1600:
                rows.append(run_cell(f"gmm-{n}", f, "emd", repeats))
            rows += _shortlists(f"gmm-{n}", f, repeats if n == 1600 else 1, multiscale)
    if ONLY and not any(o.startswith("large") for o in ONLY):
        return rows
    sc, Y, pos = explore_positions("large")
    T = len(pos) - 1
    (xu, au), (x1, a1) = trajectory_measures(pos, sc.M, T)
    bN = np.full(len(Y), 1.0 / len(Y))
    rows.append(run_cell("large-assumption1", _save(tmp / "la.npz", x1, a1, Y, bN), "emd-shortlist"))
    rows.append(run_cell("large-uniform", _save(tmp / "lu.npz", xu, au, Y, bN), "emd-shortlist",
                         params={"time_limit": uniform_budget}))
    if multilevel:
        r = run_cell("large-ml-uniform", tmp / "lu.npz", "emd-shortlist",
                     params={"time_limit": uniform_budget, "init": "multilevel", "k": ml_k})
        rows.append({**r, "solver": r["solver"] + ":ml"})
    if multiscale:
        r = run_cell("large-ms-uniform", tmp / "lu.npz", "emd-shortlist",
                     params={"time_limit": uniform_budget, "init": "multiscale"})
        rows.append({**r, "solver": r["solver"] + ":ms"})
        xs, ys = xu[::4], Y[: len(Y) // 4]
        f = _save(tmp / "lu4.npz", xs, np.full(len(xs), 1 / len(xs)), ys, np.full(len(ys), 1 / len(ys)))
        for init in ("knn", "multiscale"):
            r = run_cell("large-uniform-sub4", f, "emd-shortlist", params={"time_limit": uniform_budget, "init": init})
            rows.append({**r, "solver": r["solver"] + (":ms" if init == "multiscale" else "")})
    if multilevel:
        xs, ys = xu[::4], Y[: len(Y) // 4]
        f = _save(tmp / "lu4.npz", xs, np.full(len(xs), 1 / len(xs)), ys, np.full(len(ys), 1 / len(ys)))
        r = run_cell("large-uniform-sub4", f, "emd-shortlist",
                     params={"time_limit": uniform_budget, "init": "multilevel", "k": ml_k})
        rows.append({**r, "solver": r["solver"] + ":ml"})
    return rows


def report(rows: list[dict]) -> None:
    print(f"{'cell':<24} {'solver':<16} {'n x m':>14} {'status':<9} {'W':>14} {'rel gap':>9} "
          f"{'time s':>9} {'cpu s':>9} {'cert s':>7} {'peak MB':>8}  info")
    rows = [r for r in rows if not r.get("skip")]
    for r in rows:
        if "error" in r:
            print(f"{r['cell']:<24} {r['solver']:<16} ERROR {r['error']}")
            continue
        info = {k: r["info"][k] for k in ("rounds", "arcs", "added", "levels") if k in r["info"]}
        print(f"{r['cell']:<24} {r['solver']:<16} {str(r['n']) + 'x' + str(r['m']):>14} {r['status']:<9} "
              f"{r['value']:>14.10g} {r['relative_gap']:>9.1e} {r['seconds_median']:>9.3f} "
              f"{r.get('cpu_seconds_median', float('nan')):>9.3f} "
              f"{r['certificate_seconds']:>7.2f} {r['peak_rss_mb']:>8.0f}  {info}")
    by = {}
    for r in rows:
        if "error" not in r and not r.get("skip"):
            by.setdefault(r["cell"], {})[r["solver"]] = r
    for cell, d in by.items():
        for name in ("emd-shortlist", "emd-shortlist:ms"):
            if "emd" in d and name in d:
                e, s = d["emd"], d[name]
                print(f"{cell}: {name} / dense time {s['seconds_median'] / e['seconds_median']:.3f}, "
                      f"|W_shortlist - W_dense| / W_dense = {abs(s['value'] - e['value']) / e['value']:.2e}")
        if "emd-shortlist" in d and "emd-shortlist:ms" in d:
            k, s = d["emd-shortlist"], d["emd-shortlist:ms"]
            print(f"{cell}: multiscale / knn time {s['seconds_median'] / k['seconds_median']:.3f}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="paper-size cells only")
    ap.add_argument("--repeats", type=int, default=3, help="solves per paper-size cell (median)")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--data", help=argparse.SUPPRESS)
    ap.add_argument("--solver", default="exact", help=argparse.SUPPRESS)
    ap.add_argument("--params", default="{}", help=argparse.SUPPRESS)
    ap.add_argument("--uniform-budget", type=float, default=300.0,
                    help="time_limit (s) of the large-uniform cells (default 300)")
    ap.add_argument("--multiscale", action="store_true", help="also emd-shortlist init='multiscale' (cell 4)")
    ap.add_argument("--multilevel", action="store_true", help="also emd-shortlist init='multilevel' (cell 6)")
    ap.add_argument("--ml-k", type=int, default=12, help="k of the multilevel cell (default 12)")
    ap.add_argument("--only", nargs="+", default=[], help="run only cells whose names start with these")
    args = ap.parse_args(argv)
    ONLY[:] = args.only
    if args.child:
        print(json.dumps(child(args.child, args.data, args.solver, args.repeats, json.loads(args.params))))
        return 0
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from otbench.bench import machine_info

    info = machine_info()
    print(f"machine: {info['cpu']}, affinity {info['cpu_affinity']} of {info['n_cores']} cores "
          f"(the other core busy with other work), load {info['load_avg_1min']:.2f}, commit {info['git_commit']}")
    print(f"versions: POT {info.get('pot', '?')}, numpy {info.get('numpy', '?')}, scipy {info.get('scipy', '?')}")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        rows = cells(Path(tmp), args.quick, args.repeats, args.uniform_budget, args.multiscale, args.multilevel,
                     args.ml_k)
    report(rows)
    print(f"total wall {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
