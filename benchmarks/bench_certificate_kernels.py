"""The certificate's compiled all-pairs passes, this checkout's against another checkout's: same bits, seconds.

Loads ``otbench.transport._kernels`` from this checkout and from ``--against`` (another worktree, e.g. the
base commit's), and on one problem of the paper trace's largest size (``--n`` x ``--m`` uniform points,
W1 and W2²; potentials from :func:`otbench.transport.certificate.feasible_potentials`, then perturbed)
checks that the row and column c-transforms and the violation scan give the same bits from both, and prints
the median milliseconds of each over ``--repeats`` calls. Single-threaded (set ``OMP_NUM_THREADS=1``). Usage::

    OMP_NUM_THREADS=1 python benchmarks/bench_certificate_kernels.py --against ../wt-base
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _load(root: Path):
    for k in [k for k in sys.modules if k == "otbench" or k.startswith("otbench.")]:
        del sys.modules[k]
    sys.path.insert(0, str(root))
    try:
        mod = importlib.import_module("otbench.transport._kernels")
    finally:
        sys.path.pop(0)
    if Path(mod.__file__).resolve().parents[2] != root.resolve():
        raise SystemExit(f"loaded {mod.__file__}, not from {root}")
    return mod


def _violations(k, x, y, u, v, power, tol):
    rr, cc = np.empty(20 * len(x), np.int64), np.empty(20 * len(x), np.int64)
    cv, ci = np.full((len(y), 20), -tol), np.full((len(y), 20), -1, np.int64)
    cnt, worst = k.violations(x, y, u, v, tol, 20, rr, cc, cv, ci, 0, power)
    return [rr[:cnt], cc[:cnt], cv, ci, np.array([cnt, worst])]


def _passes(k, x, y, u, v, power, tol):
    a, c = np.empty(len(x)), np.empty(len(y))
    k.row_ctransform(x, y, v, a, power)
    k.col_ctransform(x, y, u, c, power)
    return [a, c] + _violations(k, x, y, u, v, power, tol)


def _ms(f, repeats: int) -> float:
    f()
    t = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(t))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", type=Path, required=True, help="another checkout's root")
    ap.add_argument("--n", type=int, default=3287)
    ap.add_argument("--m", type=int, default=1600)
    ap.add_argument("--repeats", type=int, default=20)
    args = ap.parse_args()
    print(f"# {time.strftime('%Y-%m-%dT%H:%MZ', time.gmtime())}, OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}, "
          f"load {os.getloadavg()[0]:.1f}; n = {args.n}, m = {args.m}, median of {args.repeats}")
    old, new = _load(args.against), _load(ROOT)
    from otbench.transport import TransportProblem
    from otbench.transport.certificate import feasible_potentials

    rng = np.random.default_rng(0)
    x, y = rng.random((args.n, 2)) * 100, rng.random((args.m, 2)) * 100
    for power, cost in ((1, "euclidean"), (2, "sqeuclidean")):
        p = TransportProblem.from_arrays(x, None, y, None, cost=cost)
        u, v = feasible_potentials(p, v=rng.normal(size=args.m) * p.cost_scale * 1e-2)
        v = v + rng.normal(size=args.m) * 1e-6 * p.cost_scale  # some pairs violated
        tol = 1e-12 * p.cost_scale
        same = all(a.tobytes() == b.tobytes() for a, b in zip(_passes(old, x, y, u, v, power, tol),
                                                               _passes(new, x, y, u, v, power, tol)))
        a, c = np.empty(args.n), np.empty(args.m)
        line = f"{cost:12s} same bits {same}"
        for name, call in (("row c-transform", lambda k: k.row_ctransform(x, y, v, a, power)),
                           ("col c-transform", lambda k: k.col_ctransform(x, y, u, c, power)),
                           ("violations", lambda k: _violations(k, x, y, u, v, power, tol))):
            t_old, t_new = _ms(lambda: call(old), args.repeats), _ms(lambda: call(new), args.repeats)
            line += f"; {name} {t_old:.2f} -> {t_new:.2f} ms"
        print(line)


if __name__ == "__main__":
    main()
