"""Compiled (numba) closed form of the quadtree W1 of :func:`otbench.bound.team.tree_w1`, imported lazily.

:func:`level_sums` computes what ``tree_w1``'s numpy loop computes level by level
(``sum_cells |net mass in the cell|`` for each level, over the Morton-sorted
points), in one pass per level without temporaries. The float sums are
sequential where numpy's ``reduceat`` and ``sum`` are pairwise, so the two
paths agree to rounding (a relative 1e-12 is tested), not bit for bit; the
team bound is a feasible routing's cost either way (``docs/bound.md``, "The
team"). Disabled like every kernel by ``OTBENCH_DISABLE_NUMBA``; :func:`load`
returns ``None`` then, or when numba is missing.
"""

from __future__ import annotations

import numpy as np

from .._jit import AVAILABLE, jit as _jit


def load():
    """This module if its kernels can be used here, else ``None``."""
    import sys

    return sys.modules[__name__] if AVAILABLE else None


@_jit
def _spread(v):
    """Bits of ``v`` (< 2**24) moved to the even positions (Morton interleave)."""
    v &= 0xFFFFFF
    v = (v | (v << 16)) & 0x0000FFFF0000FFFF
    v = (v | (v << 8)) & 0x00FF00FF00FF00FF
    v = (v | (v << 4)) & 0x0F0F0F0F0F0F0F0F
    v = (v | (v << 2)) & 0x3333333333333333
    v = (v | (v << 1)) & 0x5555555555555555
    return v


@_jit
def morton(cell):
    """The Morton (Z-order) code of each finest cell ``cell[i] = (cx, cy)`` (each ``< 2**24``)."""
    k = cell.shape[0]
    code = np.empty(k, np.int64)
    for i in range(k):
        code[i] = (_spread(cell[i, 0]) << 1) | _spread(cell[i, 1])
    return code


@_jit
def level_sums(sc, sn, levels):
    """``out[level - 1] = sum over the cells of that level of |net mass below|``, ``level = 1 .. levels``.

    Parameters
    ----------
    sc : int64 array, shape (k,)
        The points' Morton codes (:func:`morton`), sorted: every cell of every level is a run.
    sn : float array, shape (k,)
        Their net masses, in the same order.
    levels : int
    """
    k = sc.shape[0]
    out = np.zeros(levels)
    for level in range(levels, 0, -1):
        shift = 2 * (levels - level)
        total, run = 0.0, 0.0
        key = -1
        for i in range(k):
            kk = sc[i] >> shift
            if kk != key:
                total += abs(run)
                run, key = 0.0, kk
            run += sn[i]
        out[level - 1] = total + abs(run)
    return out
