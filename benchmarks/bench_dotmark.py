"""Certified exact W on the real DOTmark images, with POT's dense ``ot.emd2`` beside it, time and peak memory.

For every class of ``--classes`` at every resolution of ``--resolutions``, the
first ``--pairs`` standard pairs (``otbench.bench.transport.dotmark_files``:
images 1001-1002, 1001-1003, ...) are solved, for each cost of ``--costs``, by

* ``otbench``: the default exact solver, ``otbench.transport.solve(problem)`` (or
  ``solve(problem, SOLVER, **PARAMS)`` with ``--solver``, ``--params``)
  (certified: the status must be ``optimal``; the line names the solver, its
  ``init`` and, for W1, the size left once the mass both images hold at the
  same pixels is removed, ``otbench.transport.shared``), timed after untimed solves
  of a 12 x 10 problem and of a regenerated 32 x 32 image pair of the same cost (numba's compilation and
  the loading of the solver the rule picks for images are not counted);
* ``pot`` (at the resolutions of ``--pot-at``): POT's dense network simplex
  called directly on the same arrays, ``ot.emd2(a, b, M, numItermax=10**8)``
  with ``M = ot.dist(x, y, metric)`` (``"euclidean"`` for W1,
  ``"sqeuclidean"`` for W2²), the time including ``ot.dist``.

Each solve runs in a fresh child process (this script with ``--child``), single
threaded (``OMP_NUM_THREADS=1`` ...), so that its peak resident memory
(``ru_maxrss``: the whole child, the Python interpreter and the loaded images
included) is its own; the line also gives it less the child's resident memory
just before the timed call. One line per solve; a summary of the otbench / POT
time ratios at the end::

    OMP_NUM_THREADS=1 python benchmarks/bench_dotmark.py /path/to/DOTmark/Data --resolutions 32,64

The folder is DOTmark's ``Data`` folder (``<Class>/data<RES>_<ID>.csv``);
the files are not part of otbench (``docs/transport-families.md``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shlex
import statistics
import subprocess
import sys
import time

_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}


def _problem(folder: str, cls: str, res: int, pair: int, cost: str):
    from otbench.bench.transport.dotmark_files import file_instances

    inst = file_instances(folder, res, classes=(cls,), pairs=pair + 1)[pair]
    if cost == "euclidean":
        return inst, inst.problem
    from otbench.transport.problem import TransportProblem

    p = inst.problem
    return inst, TransportProblem(p.x, p.a, p.y, p.b, cost=cost)


def _rss_mb() -> float:
    """The resident memory now (``VmRSS``), MB."""
    with open("/proc/self/status", encoding="ascii") as fh:
        return next(int(line.split()[1]) for line in fh if line.startswith("VmRSS:")) / 1024


def _warm(p, solve) -> None:
    """Untimed solves of the same cost first: a 12 x 10 problem, then a regenerated 32 x 32 DOTmark pair
    (``WhiteNoise``, :func:`otbench.bench.transport.families.dotmark_instance`), on which the exact rule takes
    its image paths (grid-flow for W2², the shortlist from a coarse plan for W1): numba's compilation and the
    loading of the solver the timed call uses are not counted."""
    import numpy as np

    from otbench.bench.transport.families import dotmark_instance
    from otbench.transport.problem import TransportProblem

    rng = np.random.default_rng(0)
    kw = {} if getattr(p, "cost", "euclidean") == "euclidean" else {"cost": p.cost}
    solve(TransportProblem(rng.random((12, 2)), np.full(12, 1 / 12), rng.random((10, 2)), np.full(10, 0.1), **kw))
    q = dotmark_instance("WhiteNoise", 32).problem
    solve(TransportProblem(q.x, q.a, q.y, q.b, **kw))


def _commit() -> str:
    """The code's commit as otbench records it in every run (:func:`otbench.provenance.provenance`), short,
    "-dirty" for a tree with uncommitted or untracked files."""
    from otbench.provenance import provenance

    p = provenance()
    return p.git_commit[:7] + ("-dirty" if p.git_dirty == "true" else "")


def _child(args) -> int:
    folder, cls, res, pair, cost, who, solver, params = (*args.child, "exact", "{}")[:8]
    params = json.loads(params)
    res, pair = int(res), int(pair)
    inst, p = _problem(folder, cls, res, pair, cost)
    out = {"class": cls, "res": res, "pair": "-".join(map(str, inst.params["pair"])), "cost": cost, "who": who,
           "n": p.n, "m": p.m}
    if who == "otbench":
        from otbench.transport import solve

        _warm(p, lambda q: solve(q, solver, **params))
        out["rss_before_mb"] = _rss_mb()
        t0 = time.perf_counter()
        r = solve(p, solver, **params)
        out.update(seconds=time.perf_counter() - t0, solver=r.solver, status=r.status, value=r.value,
                   lower=r.lower, upper=r.upper, gap=(r.upper - r.lower) / abs(r.upper))
        if r.info.get("init"):
            out["init"] = r.info["init"]
        if r.info.get("shared"):
            out["reduced"] = f"{r.info['shared']['n']}x{r.info['shared']['m']}"

    else:
        import numpy as np
        import ot

        x, y = np.asarray(p.x), np.asarray(p.y)
        out["rss_before_mb"] = _rss_mb()
        t0 = time.perf_counter()
        M = ot.dist(x, y, metric=cost)
        t1 = time.perf_counter()
        val, log = ot.emd2(np.asarray(p.a), np.asarray(p.b), M, numItermax=10**8, log=True)
        t2 = time.perf_counter()
        out.update(seconds=t2 - t0, dist_seconds=t1 - t0, solver="ot.emd2", status=str(log.get("warning") or "ok"),
                   value=float(val))
    out["rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(json.dumps(out))
    return 0


def _run_one(folder, cls, res, pair, cost, who, timeout, solver="exact", params="{}") -> dict:
    cmd = [sys.executable, __file__, "--child", folder, cls, str(res), str(pair), cost, who, solver, params]
    try:
        cp = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env={**os.environ, **_ENV})
    except subprocess.TimeoutExpired:
        return {"class": cls, "res": res, "cost": cost, "who": who, "status": f"killed after {timeout:g} s"}
    if cp.returncode != 0:
        last = (cp.stderr.strip().splitlines() or ["?"])[-1]
        return {"class": cls, "res": res, "cost": cost, "who": who, "status": f"failed: {last}"}
    return json.loads(cp.stdout.strip().splitlines()[-1])


def _line(r: dict) -> str:
    if "seconds" not in r:
        return f"{r['class']:<17} {r['res']:>4} {r['cost']:<12} {r['who']:<8} {r['status']}"
    how = "".join([f" init={r['init']}" if r.get("init") else "",
                   f" shared mass removed: {r['reduced']}" if r.get("reduced") else ""])
    extra = f"gap {r['gap']:.1e} [{r['solver']}]{how}" if r["who"] == "otbench" else f"(ot.dist {r['dist_seconds']:.2f} s)"
    return (f"{r['class']:<17} {r['res']:>4} {r['cost']:<12} {r['who']:<8} {r['pair']:<10} {r['n']:>6}x{r['m']:<6} "
            f"{r['status']:<8} W={r['value']:.12g} {r['seconds']:8.2f} s {r['rss_mb']:7.0f} MB "
            f"(+{r['rss_mb'] - r['rss_before_mb']:.0f}) {extra}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", nargs="?", help="DOTmark's Data folder (<Class>/data<RES>_<ID>.csv)")
    ap.add_argument("--resolutions", default="32,64")
    ap.add_argument("--classes", default="", help="comma-separated (default all ten)")
    ap.add_argument("--pairs", type=int, default=1, help="standard pairs per class (1..45)")
    ap.add_argument("--costs", default="euclidean", help="comma-separated: euclidean, sqeuclidean")
    ap.add_argument("--pot-at", default="64", help="resolutions where ot.emd2 runs too ('' for none)")
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds per solve before the child is killed")
    ap.add_argument("--solver", default="exact", help="the otbench solver (default: the default exact choice)")
    ap.add_argument("--params", default="{}", help="its parameters, JSON (e.g. '{\"shared\": true}')")
    ap.add_argument("--child", nargs="+", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        return _child(args)
    if not args.folder:
        ap.error("the DOTmark folder is required")
    from otbench.bench.transport.dotmark_files import FILE_CLASSES, check_folder

    classes = [c for c in args.classes.split(",") if c] or list(FILE_CLASSES)
    resolutions = [int(r) for r in args.resolutions.split(",") if r]
    pot_at = {int(r) for r in args.pot_at.split(",") if r}
    costs = [c for c in args.costs.split(",") if c]
    check_folder(args.folder, classes, resolutions)  # (a missing file: one line, before any solve)
    import numpy as np
    import ot

    print("# " + shlex.join(["python", "benchmarks/bench_dotmark.py", *(argv if argv is not None else sys.argv[1:])]))
    print(f"# {time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime())}, commit {_commit()}, {platform.platform()}, "
          f"{platform.processor() or platform.machine()}, python {platform.python_version()}, numpy "
          f"{np.__version__}, POT {ot.__version__}; one solve per child process, single-threaded "
          f"({', '.join(f'{k}=1' for k in _ENV)}); the machine was shared with other jobs (2 cores): times are rough")
    print("# class res cost who pair n x m status W seconds peak-RSS(child, MB) (+ over its resident memory just "
          "before the solve: the interpreter, numpy, scipy, numba, POT and the torch that POT's geomloss wrapper "
          "imports when installed)")
    rows = []
    for res in resolutions:
        for cost in costs:
            for cls in classes:
                for pair in range(args.pairs):
                    for who in ("otbench", "pot") if res in pot_at else ("otbench",):
                        r = _run_one(args.folder, cls, res, pair, cost, who, args.timeout, args.solver, args.params)
                        rows.append(r)
                        print(_line(r), flush=True)
    _summary(rows)
    return 0


def _summary(rows) -> None:
    ok = [r for r in rows if r["who"] == "otbench" and "seconds" in r]
    bad = [r for r in rows if r["who"] == "otbench" and r.get("status") != "optimal"]
    print(f"# otbench: {len(ok)} solves, {len(ok) - len([r for r in ok if r['status'] != 'optimal'])} certified "
          f"optimal; {len(bad)} not certified or not finished")
    pot = {(r["class"], r["res"], r["cost"], r["pair"]): r for r in rows if r["who"] == "pot" and "seconds" in r}
    for (res, cost) in sorted({(r["res"], r["cost"]) for r in ok}):
        pairs = [(r, pot.get((r["class"], r["res"], r["cost"], r["pair"]))) for r in ok
                 if (r["res"], r["cost"]) == (res, cost)]
        secs = sorted(r["seconds"] for r, _ in pairs)
        line = (f"# {res}² {cost}: otbench median {statistics.median(secs):.2f} s, max {secs[-1]:.2f} s, "
                f"max peak RSS {max(r['rss_mb'] for r, _ in pairs):.0f} MB "
                f"(+{max(r['rss_mb'] - r['rss_before_mb'] for r, _ in pairs):.0f} MB over the child before the solve)")
        ratios = sorted(q["seconds"] / r["seconds"] for r, q in pairs if q is not None)
        if ratios:
            agree = max(abs(r["value"] - q["value"]) / abs(r["value"]) for r, q in pairs if q is not None)
            line += (f"; ot.emd2 time / otbench time: min {ratios[0]:.2f}, median {statistics.median(ratios):.2f}, "
                     f"max {ratios[-1]:.2f} over {len(ratios)} pairs; values agree to {agree:.1e} relative")
        print(line)


if __name__ == "__main__":
    sys.exit(main())
