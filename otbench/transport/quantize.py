"""Masses as integers that sum exactly to a power of two: the supplies of LEMON's integer min-cost flow
(``lemon-*`` and ``grid-flow``)."""

from __future__ import annotations

import numpy as np

__all__ = ["integer_masses"]


def integer_masses(w: np.ndarray, bits: int) -> np.ndarray:
    """``w / sum(w)`` as non-negative ``int64`` summing to exactly ``2**bits`` (largest remainder).

    Parameters
    ----------
    w : array of float, shape (k,)
        Non-negative masses with a positive total.
    bits : int
        The integer total is ``2**bits`` (``bits <= 61``).

    Returns
    -------
    array of int64
        Each entry within ``1 + 2**(bits - 52)`` units of ``w_i / sum(w) * 2**bits`` (one unit of rounding,
        and the float rounding of the scaled value, ``4 u`` relative).
    """
    target = 1 << bits
    scaled = np.asarray(w, float) / float(np.sum(w)) * float(target)
    base = np.floor(scaled).astype(np.int64)
    short = target - int(base.sum())  # a few units either way (float rounding of the scaled values)
    order = np.argsort(-(scaled - base), kind="stable") if short > 0 else np.argsort(-base, kind="stable")
    step = 1 if short > 0 else -1
    while short != 0:
        take = order[:min(abs(short), len(order))]
        if step < 0:
            take = take[base[take] > 0]
        base[take] += step
        short -= step * len(take)
    return base
