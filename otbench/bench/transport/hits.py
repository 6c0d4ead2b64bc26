"""The measured rows of a transport bench table, reduced to one per solver run (what every report and plot reads)."""

from __future__ import annotations

import numpy as np

from .bench import TRANSPORT_OK

__all__ = ["EXACT_RTOL", "hits_frame", "costed", "cost_panels"]

#: Relative error that counts as "the exact value" (with a certified interval).
EXACT_RTOL = 1e-9


def costed(table):
    """``table`` with a ``cost`` column (``"euclidean"`` where missing: tables written before the cost axis)."""
    missing = table["cost"].isna() | (table["cost"].astype(str) == "") if "cost" in table.columns else None
    if missing is not None and not missing.any():
        return table
    t = table.copy()
    if missing is None:
        t["cost"] = "euclidean"
    else:
        t.loc[missing, "cost"] = "euclidean"
    return t


def cost_panels(table):
    """``table`` (:func:`costed`) with ``family`` relabelled ``"<family> · <cost>"`` on rows of a non-Euclidean cost.

    For the figures and views that facet by family only: a family's W1 and W2²
    rows become two panels.
    """
    t = costed(table).copy()
    other = (t["cost"] != "euclidean").to_numpy()
    t.loc[other, "family"] = t.loc[other, "family"] + " · " + t.loc[other, "cost"]
    return t


def hits_frame(table):
    """Measured solver rows, one per (instance, solver, schedule point): median time over repeats.

    Columns: ``family``, ``cost``, ``size``, ``size_class``, ``instance``, ``solver``,
    ``exact``, ``sample``, ``seconds`` (median), ``rel_error`` (the largest),
    ``certified`` (all repeats), ``rss_peak`` (the largest), ``n``, ``m``.
    A row's ``error`` is its ``rel_error``, except that an uncertified answer
    never counts as exact: its error is at least ``2 * EXACT_RTOL``.
    """
    table = costed(table)
    t = table[(table["role"] == "solver") & table["status"].isin(TRANSPORT_OK)].copy()
    t["certified"] = t["certified"].fillna(False).astype(bool)
    g = t.groupby(["family", "cost", "size", "size_class", "instance", "solver", "exact", "sample"], sort=False)
    out = g.agg(seconds=("seconds", "median"), rel_error=("rel_error", "max"), certified=("certified", "all"),
                rss_peak=("rss_peak", "max"), n=("n", "first"), m=("m", "first")).reset_index()
    err = out["rel_error"].astype(float).to_numpy()
    out["error"] = np.where(out["certified"], err, np.maximum(err, 2 * EXACT_RTOL))
    return out
