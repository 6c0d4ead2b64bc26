"""The certificate's exact sums and duplicate sums against what they replace: same bits, milliseconds.

:func:`otbench.transport.certificate._fsum` (the compiled ``exact_sum`` kernel) against
``math.fsum(x.tolist())``, and :func:`otbench.transport.certificate._summed_coo` (one stable sort of
``row * m + col``) against ``scipy.sparse.coo_array(...).sum_duplicates()``, on the sizes of the paper
trace's carried plans (``--entries`` products of uniforms; a sorted plan of that many entries on
``3287 x 1600`` with 30 unsorted completion entries appended). Prints whether the bits agree and the median
milliseconds over ``--repeats`` calls. Usage::

    OMP_NUM_THREADS=1 python benchmarks/bench_exact_sums.py
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np
import scipy.sparse as sp

from bench_certificate_kernels import _ms  # (this folder: the script's own directory is on sys.path)
from otbench.transport import certificate


def _scipy_sum(rows, cols, vals, shape):
    coo = sp.coo_array((vals, (rows, cols)), shape=shape)
    coo.sum_duplicates()
    return coo


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--entries", type=int, default=22_000, help="the paper trace's median carried plan size")
    ap.add_argument("--repeats", type=int, default=200)
    args = ap.parse_args()
    print(f"# {time.strftime('%Y-%m-%dT%H:%MZ', time.gmtime())}, OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}, "
          f"load {os.getloadavg()[0]:.1f}; {args.entries} entries, median of {args.repeats}; "
          f"kernels {'on' if certificate._kern() is not None else 'off'}")
    rng = np.random.default_rng(0)
    x = rng.random(args.entries) * rng.random(args.entries)
    same = np.float64(certificate._fsum(x)).tobytes() == np.float64(math.fsum(x.tolist())).tobytes()
    print(f"exact sum      same bits {same}; math.fsum(x.tolist()) {_ms(lambda: math.fsum(x.tolist()), args.repeats):.3f}"
          f" ms -> _fsum {_ms(lambda: certificate._fsum(x), args.repeats):.3f} ms")
    n, m = 3287, 1600
    r, c = rng.integers(0, n, args.entries), rng.integers(0, m, args.entries)
    order = np.lexsort((c, r))
    r, c = np.concatenate([r[order], rng.integers(0, n, 30)]), np.concatenate([c[order], rng.integers(0, m, 30)])
    d = rng.random(len(r))
    a, b = _scipy_sum(r, c, d, (n, m)), certificate._summed_coo(r, c, d, (n, m))
    same = np.array_equal(a.row, b.row) and np.array_equal(a.col, b.col) and a.data.tobytes() == b.data.tobytes()
    print(f"duplicate sum  same bits {same}; sum_duplicates {_ms(lambda: _scipy_sum(r, c, d, (n, m)), args.repeats):.3f}"
          f" ms -> one key sort {_ms(lambda: certificate._summed_coo(r, c, d, (n, m)), args.repeats):.3f} ms")


if __name__ == "__main__":
    main()
