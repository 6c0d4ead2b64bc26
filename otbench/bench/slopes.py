"""Empirical complexity: the slope of log time against log size per solver (:func:`fit_slopes`)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .._checks import check_int
from ..errors import InputError
from .harness import OK_STATUSES

__all__ = ["fit_slopes"]


def fit_slopes(
    table,
    *,
    by: str | Sequence[str] = "solver",
    x: str = "size",
    y: str = "seconds",
    tail: int | None = None,
    min_size: float | None = None,
):
    """Fit ``log10(time) = slope * log10(size) + intercept`` per group (the empirical complexity).

    At each size the group's median ``y`` over its measured rows
    (:data:`OK_STATUSES`) is taken; sizes where any of the group's rows timed
    out are left out (their time is only known to exceed the limit), as are
    sizes with no measured row. Then an ordinary least-squares line through
    the points ``(log10 size, log10 median)``.

    Parameters
    ----------
    table : pandas.DataFrame
        A bench table (or any frame with the columns ``by``, ``x``, ``y`` and ``status``).
    by : str or sequence of str
        The grouping columns (default one fit per solver).
    x, y : str
        The size and time columns.
    tail : int, optional
        Fit only the ``tail`` largest sizes that qualify (the asymptotic regime).
    min_size : float, optional
        Fit only sizes ``>= min_size``.

    Returns
    -------
    pandas.DataFrame
        One row per group: the ``by`` columns, ``slope``, ``intercept``,
        ``r2``, ``n_sizes``, ``size_min``, ``size_max`` (NaN slope when fewer
        than two sizes qualify).
    """
    import pandas as pd

    by = [by] if isinstance(by, str) else list(by)
    if tail is not None:
        tail = check_int("tail", tail, low=2)
    missing = [c for c in [*by, x, y, "status"] if c not in table.columns]
    if missing:
        raise InputError(f"table lacks the column(s) {', '.join(missing)}")
    out = []
    for key, g in table.groupby(by, sort=True, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        censored = set(g.loc[g["status"] == "timeout", x])
        ok = g[g["status"].isin(OK_STATUSES) & np.isfinite(g[y].astype(float)) & (g[y].astype(float) > 0)]
        med = ok.groupby(x)[y].median()
        med = med[[s for s in med.index if s not in censored and (min_size is None or s >= min_size) and s > 0]]
        med = med.sort_index()
        if tail is not None:
            med = med.iloc[-tail:]
        row = dict(zip(by, key))
        if len(med) >= 2:
            lx, ly = np.log10(med.index.to_numpy(dtype=float)), np.log10(med.to_numpy(dtype=float))
            slope, intercept = np.polyfit(lx, ly, 1)
            resid = ly - (slope * lx + intercept)
            ss = float(np.sum((ly - ly.mean()) ** 2))
            r2 = 1.0 - float(np.sum(resid**2)) / ss if ss > 0 else float("nan")
        else:
            slope = intercept = r2 = float("nan")
        row.update(slope=float(slope), intercept=float(intercept), r2=r2, n_sizes=len(med),
                   size_min=float(med.index.min()) if len(med) else float("nan"),
                   size_max=float(med.index.max()) if len(med) else float("nan"))
        out.append(row)
    return pd.DataFrame(out, columns=[*by, "slope", "intercept", "r2", "n_sizes", "size_min", "size_max"])
