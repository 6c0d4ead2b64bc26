"""Compiled (numba) passes of the team bound (:mod:`otbench.bound.team`), imported lazily.

:func:`level_abs_sums` computes what the level loop of :func:`otbench.bound.team.tree_w1` computes with
``np.add.reduceat`` and ``np.abs(...).sum()``, in numpy's order of additions (the first entry of a group plus
numpy's pairwise sum of the rest; a sum over an array is numpy's pairwise sum from ``0.0``), so the same
bits in one call instead of a handful of numpy calls per level. Disabled like every kernel of the package by
``OTBENCH_DISABLE_NUMBA`` (:mod:`otbench._jit`); :func:`load` returns ``None`` then, or when numba is missing.
"""

from __future__ import annotations

import numpy as np

from .._jit import AVAILABLE, jit as _jit

#: numpy's block below which a pairwise sum adds eight running sums (``PW_BLOCKSIZE`` of its sources).
PAIRWISE_BLOCK = 128


def load():
    """This module if its kernels can be used here, else ``None``."""
    import sys

    return sys.modules[__name__] if AVAILABLE else None


@_jit
def _eight(a, lo, n):
    """numpy's pairwise sum of ``a[lo:lo + n]`` for ``8 <= n <= PAIRWISE_BLOCK``: eight running sums of the
    entries ``i mod 8``, added as ``((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))``, then the rest in order."""
    r = a[lo:lo + 8].copy()
    end = n - n % 8
    i = 8
    while i < end:
        for t in range(8):
            r[t] += a[lo + i + t]
        i += 8
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@_jit
def pairwise_sum(a, lo, n):
    """numpy's pairwise sum of ``a[lo:lo + n]`` (``0.0`` plus each entry in order below 8 entries; halves cut
    at a multiple of 8 above :data:`PAIRWISE_BLOCK`)."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[lo + i]
        return res
    if n <= PAIRWISE_BLOCK:
        return _eight(a, lo, n)
    n2 = n // 2
    n2 -= n2 % 8
    return pairwise_sum(a, lo, n2) + pairwise_sum(a, lo + n2, n - n2)


@_jit
def level_abs_sums(code, net, levels):
    """``out[level] = sum |net mass of each cell of that level|`` for ``level = levels .. 1``, the cells the
    runs of equal ``code >> 2 (levels - level)`` in the sorted Morton ``code``; ``out[0] = 0``.

    Each group's sum is ``np.add.reduceat``'s (its first entry plus the pairwise sum of the rest), the total
    ``np.abs(sums).sum()``'s (the pairwise sum of the groups' absolute sums).
    """
    k = code.shape[0]
    out = np.zeros(levels + 1)
    sums = np.empty(k)
    for level in range(levels, 0, -1):
        shift = 2 * (levels - level)
        g = 0
        s = 0
        while s < k:
            key = code[s] >> shift
            e = s + 1
            while e < k and (code[e] >> shift) == key:
                e += 1
            sums[g] = abs(net[s] + pairwise_sum(net, s + 1, e - s - 1)) if e - s > 1 else abs(net[s])
            g += 1
            s = e
        out[level] = 0.0 + pairwise_sum(sums, 0, g)
    return out
