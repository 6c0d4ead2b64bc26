"""The comparison the reproduction tests of ``results/`` share: a committed row against the row HEAD computes.

:func:`differences` compares the deterministic fields of one row (counts, statuses and texts exactly,
reals to a relative tolerance, both missing counts as equal) and returns one line per difference naming the
table, the row, the field and both values; the tests assert that the list is empty, so a failure message holds
every difference at once. Times and memory are never passed in.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"


def _missing(v) -> bool:
    try:
        import pandas as pd

        return v is None or bool(pd.isna(v))
    except (TypeError, ValueError):
        return False


def _real(v) -> bool:
    return isinstance(v, float) or type(v).__name__.startswith("float")


def differences(table: str, row: str, want: Mapping, got: Mapping, *, rtol: float | Mapping[str, float] = 1e-9,
                atol: float = 0.0) -> list[str]:
    """The fields of ``want`` that ``got`` does not reproduce, one line each.

    Parameters
    ----------
    table, row : str
        Named in every line (the committed table's path and the row's key).
    want, got : mapping
        Field -> committed value, field -> value computed at HEAD (every field of ``want`` is compared).
    rtol : float or mapping
        Relative tolerance of real fields (a mapping: per field, default 1e-9); integers, booleans and texts
        are compared exactly.
    atol : float
        Absolute tolerance of real fields (for values that are differences near zero).
    """
    out = []
    for key, a in want.items():
        b = got.get(key)
        if _missing(a) and _missing(b):
            continue
        tol = rtol.get(key, 1e-9) if isinstance(rtol, Mapping) else rtol
        if (_real(a) or _real(b)) and not _missing(a) and not _missing(b):
            a, b = float(a), float(b)
            if a == b or (math.isinf(a) and a == b):
                continue
            if abs(a - b) <= max(tol * max(abs(a), abs(b)), atol):
                continue
        elif not _missing(a) and not _missing(b) and a == b:
            continue
        out.append(f"{table}, {row}, {key}: committed {a!r}, HEAD {b!r}")
    return out
