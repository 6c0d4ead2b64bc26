"""Eq. (8) in compiled code, to the last bit of :func:`otbench.engine.motion.move`.

The reference move measures the distance to the goal with CPython's ``math.hypot``,
which is not the C library's ``hypot`` (numba's ``math.hypot``): since Python 3.8 it is
CPython's own ``vector_norm`` (``Modules/mathmodule.c``: a power-of-two scaling, an exact
square of each scaled coordinate, a compensated sum and one differential correction of
the square root), faithfully and almost always correctly rounded, and so different from
libm's in the last bit now and then. :func:`py_hypot` is that algorithm for two
coordinates, written again here so that the indexed path can take the whole turn in one
kernel call: CPython 3.11's (Veltkamp's split, three compensated terms) or 3.12's, also
3.13's (Dekker's exact product, where CPython takes ``fma``: the same exact error of
``x * x``), the one of the running interpreter; they differ only where both coordinates
are subnormal. ``tests/engine/test_motion.py`` compares both
functions with CPython's on random, huge, tiny, subnormal, zero, infinite and NaN
coordinates, and :func:`agrees_with_cpython` checks a battery once per process before
the engine relies on it.
"""

from __future__ import annotations

import math
import sys

from .._jit import jit as _jit

__all__ = ["py_hypot", "move_xy", "agrees_with_cpython"]

#: Veltkamp's splitting constant for float64: 2**27 + 1.
_SPLIT = 134217729.0
#: The smallest positive normal float64 (C's DBL_MIN).
_DBL_MIN = 2.2250738585072014e-308


@_jit
def _split(x):
    """Veltkamp's split: ``hi + lo == x`` with ``hi`` of 26 significant bits."""
    t = x * _SPLIT
    hi = t - (t - x)
    return hi, x - hi


@_jit
def _mul(x, y):
    """``(hi, lo)`` with ``hi = fl(x * y)`` and ``hi + lo == x * y`` exactly (Dekker's product: the exact error
    that CPython 3.12 gets from ``fma``)."""
    z = x * y
    hx, lx = _split(x)
    hy, ly = _split(y)
    return z, ((hx * hy - z) + hx * ly + lx * hy) + lx * ly


@_jit
def _norm2_311(x0, x1, mx):
    """CPython 3.11's ``vector_norm`` (also 3.10's) for two finite coordinates ``x0, x1 >= 0`` of maximum ``mx > 0``."""
    csum, frac1, frac2, frac3 = 1.0, 0.0, 0.0, 0.0
    _, max_e = math.frexp(mx)
    if max_e < -1023:  # (ldexp(1.0, -max_e) would overflow: divide by the maximum instead)
        for x in (x0 / mx, x1 / mx):
            x = x * x
            old = csum
            csum += x
            frac1 += (old - csum) + x
        return mx * math.sqrt(csum - 1.0 + frac1)
    scale = math.ldexp(1.0, -max_e)
    for x in (x0 * scale, x1 * scale):
        hi, lo = _split(x)
        x = hi * hi
        old = csum
        csum += x
        frac1 += (old - csum) + x
        x = 2.0 * hi * lo
        old = csum
        csum += x
        frac2 += (old - csum) + x
        frac3 += lo * lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2 + frac3))
    hi, lo = _split(h)
    x = -hi * hi
    old = csum
    csum += x
    frac1 += (old - csum) + x
    x = -2.0 * hi * lo
    old = csum
    csum += x
    frac2 += (old - csum) + x
    x = -lo * lo
    old = csum
    csum += x
    frac3 += (old - csum) + x
    x = csum - 1.0 + (frac1 + frac2 + frac3)
    return (h + x / (2.0 * h)) / scale


@_jit
def _norm2_312(x0, x1, mx):
    """CPython 3.12's ``vector_norm`` for two finite coordinates ``x0, x1 >= 0`` of maximum ``mx > 0``."""
    _, max_e = math.frexp(mx)
    unscale = 1.0
    if max_e < -1023:  # (ldexp(1.0, -max_e) would overflow: CPython makes the subnormals normal and recurses once)
        x0, x1, mx, unscale = x0 / _DBL_MIN, x1 / _DBL_MIN, mx / _DBL_MIN, _DBL_MIN
        _, max_e = math.frexp(mx)
    scale = math.ldexp(1.0, -max_e)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for x in (x0 * scale, x1 * scale):
        hi, lo = _mul(x, x)
        s = csum + hi  # (the fast two-sum: csum >= 1 > hi)
        frac2 += hi - (s - csum)
        csum = s
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _mul(-h, h)
    s = csum + hi
    frac2 += hi - (s - csum)
    csum = s
    frac1 += lo
    x = csum - 1.0 + (frac1 + frac2)
    h += x / (2.0 * h)  # (the differential correction)
    return unscale * (h / scale)


#: the ``vector_norm`` of the running interpreter (3.12 replaced 3.11's three-term sum)
_norm2 = _norm2_311 if sys.version_info < (3, 12) else _norm2_312


@_jit
def py_hypot(a, b):
    """``math.hypot(a, b)`` of CPython (not the C library's ``hypot``), bit for bit."""
    x0, x1 = abs(a), abs(b)
    nan = math.isnan(x0) or math.isnan(x1)
    mx = 0.0
    if x0 > mx:
        mx = x0
    if x1 > mx:
        mx = x1
    if math.isinf(mx):
        return mx
    if nan:
        return math.nan
    if mx == 0.0:
        return mx
    return _norm2(x0, x1, mx)


@_jit
def move_xy(x, y, gx, gy, u_max, dt, literal):
    """:func:`otbench.engine.motion.move` from ``(x, y)`` towards ``(gx, gy)`` (eq. 8), the same floats."""
    dx = gx - x
    dy = gy - y
    dist = py_hypot(dx, dy)
    if dist == 0.0:
        return x, y
    reach = u_max * dt
    if not literal and dist <= reach:
        return gx, gy
    f = reach / dist
    if f == math.inf:  # a subnormal distance: go by the unit direction instead
        return x + reach * (dx / dist), y + reach * (dy / dist)
    return x + f * dx, y + f * dy


#: Pairs (float.hex) where CPython 3.11 and 3.12's hypot differ (both coordinates subnormal, where 3.11 divides by
#: the maximum and 3.12 rescales by DBL_MIN), so that the battery tells the two variants apart.
_VARIANT_PAIRS = (
    ("-0x0.09e8b62898297p-1022", "-0x0.09e8be8a8fb9dp-1022"),
    ("-0x0.363b3c95bd9cdp-1022", "-0x0.363b3c95bd9cdp-1022"),
    ("-0x0.0f67819ea90afp-1022", "-0x0.0f67819ea9175p-1022"),
    ("-0x0.00a786009604ep-1022", "-0x0.01360e91c97b3p-1022"),
    ("0x0.00d666b0e184cp-1022", "-0x0.060662d8fda40p-1022"),
    ("0x0.01a98966d57c3p-1022", "0x0.0e1b222919f3ep-1022"),
    ("-0x0.0201514c0d114p-1022", "-0x0.362a87bb7c254p-1022"),
    ("-0x0.0092ec058633bp-1022", "0x0.1b40024584dc2p-1022"),
    ("0x0.0130dcba50a37p-1022", "0x0.348afff3ca524p-1022"),
    ("-0x0.015b6e4888052p-1022", "-0x0.039d2525256d7p-1022"),
    ("0x0.00e9b5ab5ea84p-1022", "0x0.2278c04fffc88p-1022"),
    ("-0x0.00b51af410bd0p-1022", "0x0.246c57cb28529p-1022"),
)


def agrees_with_cpython() -> bool:
    """Whether :func:`py_hypot` gives this interpreter's ``math.hypot`` on a fixed battery of coordinates
    (random at every scale, near-ties, subnormals, zeros, infinities, NaN); checked once per process.

    The indexed path moves in compiled code only where it does (else the move stays in Python), so that a
    ``vector_norm`` changed by a later CPython cannot change a run.
    """
    global _AGREES
    if _AGREES is None:
        import numpy as np

        rng = np.random.default_rng(20090143)
        a = rng.normal(size=400) * 10.0 ** rng.integers(-320, 300, 400)
        b = np.concatenate([rng.normal(size=200) * 10.0 ** rng.integers(-320, 300, 200),
                            a[200:] * (1.0 + rng.normal(size=200) * 1e-9)])
        edge = [0.0, -0.0, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, math.inf, -math.inf, math.nan, 1.0]
        pairs = list(zip(a.tolist(), b.tolist())) + [(x, y) for x in edge for y in edge]
        pairs += [(float.fromhex(x), float.fromhex(y)) for x, y in _VARIANT_PAIRS]
        _AGREES = all(_same(math.hypot(x, y), float(py_hypot(x, y))) for x, y in pairs)
    return _AGREES


def _same(u: float, v: float) -> bool:
    return u == v or (math.isnan(u) and math.isnan(v))


_AGREES: bool | None = None
