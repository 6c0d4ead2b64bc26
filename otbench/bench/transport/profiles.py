"""Dolan--Moré performance profiles over instances (pure numpy/pandas).

Dolan & Moré (2002), *Benchmarking optimization software with performance
profiles*: for a set of problems ``P`` and solvers ``S``, with ``t[p, s]`` the
time solver ``s`` needs on problem ``p`` to meet the criterion (here: reach a
target relative error), the performance ratio is

    r[p, s] = t[p, s] / min_{s'} t[p, s']          (inf when s failed on p),

and the profile of ``s`` is the fraction of problems it solves within a factor
``tau`` of the best,

    rho_s(tau) = |{p : r[p, s] <= tau}| / |P|,     tau >= 1.

``rho_s(1)`` is the share of problems on which ``s`` is fastest; ``rho_s(inf)``
the share it solves at all. Problems no solver meets are dropped from ``P``
(they carry no ratio) and counted in the result's ``attrs["unsolved"]``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ...errors import InputError

__all__ = ["time_to_target", "performance_ratios", "performance_profile"]


def time_to_target(
    table,
    target: float,
    *,
    error: str = "rel_error",
    time: str = "seconds",
    instance: str = "instance",
    solver: str = "solver",
    ok=None,
):
    """The least ``time`` at which each solver met ``error <= target`` on each instance.

    Parameters
    ----------
    table : pandas.DataFrame
        One row per run (a solver at one budget on one instance).
    target : float
        The accuracy to reach (``>= 0``; ``0`` means the exact value).
    error, time, instance, solver : str
        Column names.
    ok : array of bool, optional
        Which rows count (e.g. measured, not timed out); default all.

    Returns
    -------
    pandas.DataFrame
        Index: instances, columns: solvers (every solver and instance of
        ``table``), values: seconds, ``inf`` where the solver never met the target.
    """
    import pandas as pd

    if not np.isfinite(target) or target < 0:
        raise InputError(f"target must be a finite number >= 0, got {target!r}")
    missing = [c for c in (error, time, instance, solver) if c not in table.columns]
    if missing:
        raise InputError(f"table lacks the column(s) {', '.join(missing)}")
    err = pd.to_numeric(table[error], errors="coerce").to_numpy(dtype=float)
    sec = pd.to_numeric(table[time], errors="coerce").to_numpy(dtype=float)
    good = np.isfinite(err) & np.isfinite(sec) & (err <= target)
    if ok is not None:
        good &= np.asarray(ok, dtype=bool)
    hit = table.loc[good, [instance, solver]].assign(_t=sec[good])
    best = hit.groupby([instance, solver], sort=False)["_t"].min().unstack(solver)
    instances = list(dict.fromkeys(table[instance]))
    solvers = list(dict.fromkeys(table[solver]))
    return best.reindex(index=instances, columns=solvers).astype(float).fillna(np.inf)


def performance_ratios(times):
    """``r[p, s] = t[p, s] / min_s t[p, s]`` from a problems x solvers frame of times.

    Rows where no solver has a finite time are dropped; a time of 0 is
    treated as the smallest positive float (so the ratio stays defined).

    Returns
    -------
    pandas.DataFrame
        Same columns, the solved rows, ratios ``>= 1`` or ``inf``.
    """
    t = times.astype(float).clip(lower=np.finfo(float).tiny)
    t = t.where(~np.isnan(t), np.inf)
    best = t.min(axis=1)
    solved = np.isfinite(best)
    return t[solved].div(best[solved], axis=0)


def performance_profile(times, taus: Sequence[float] | None = None):
    """Dolan--Moré profiles ``rho_s(tau)`` of every solver (module docstring).

    Parameters
    ----------
    times : pandas.DataFrame
        Problems x solvers, seconds (``inf`` or NaN: not solved), e.g. from
        :func:`time_to_target`.
    taus : sequence of float, optional
        Where to evaluate (each ``>= 1``). Default: 1 and every distinct finite
        ratio, so the step function is exact.

    Returns
    -------
    pandas.DataFrame
        Long form with columns ``solver``, ``tau``, ``rho`` (sorted by solver
        then tau); ``attrs["problems"]`` the number of problems used,
        ``attrs["unsolved"]`` the number dropped because no solver met the criterion.
    """
    import pandas as pd

    ratios = performance_ratios(times)
    r = ratios.to_numpy(dtype=float)
    if taus is None:
        finite = r[np.isfinite(r)]
        taus = np.unique(np.concatenate([[1.0], finite]))
    taus = np.asarray(sorted(float(x) for x in taus), dtype=float)
    if len(taus) and (not np.all(np.isfinite(taus)) or taus[0] < 1.0):
        raise InputError(f"taus must be finite and >= 1, got {taus.tolist()}")
    n = len(ratios)
    rows = []
    for j, s in enumerate(ratios.columns):
        col = np.sort(r[:, j])
        counts = np.searchsorted(col, taus, side="right")
        rows += [(s, float(tau), (c / n) if n else float("nan")) for tau, c in zip(taus, counts)]
    out = pd.DataFrame(rows, columns=["solver", "tau", "rho"])
    out.attrs["problems"] = n
    out.attrs["unsolved"] = int(len(times) - n)
    return out
