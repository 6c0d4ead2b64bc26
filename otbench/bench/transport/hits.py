"""The measured rows of a transport bench table, reduced to one per solver run (what every report and plot reads)."""

from __future__ import annotations

import numpy as np

from .bench import TRANSPORT_OK

__all__ = ["EXACT_RTOL", "hits_frame"]

#: Relative error that counts as "the exact value" (with a certified interval).
EXACT_RTOL = 1e-9


def hits_frame(table):
    """Measured solver rows, one per (instance, solver, schedule point): median time over repeats.

    Columns: ``family``, ``size``, ``size_class``, ``instance``, ``solver``,
    ``exact``, ``sample``, ``seconds`` (median), ``rel_error`` (the largest),
    ``certified`` (all repeats), ``rss_peak`` (the largest), ``n``, ``m``.
    A row's ``error`` is its ``rel_error``, except that an uncertified answer
    never counts as exact: its error is at least ``2 * EXACT_RTOL``.
    """
    t = table[(table["role"] == "solver") & table["status"].isin(TRANSPORT_OK)].copy()
    t["certified"] = t["certified"].fillna(False).astype(bool)
    g = t.groupby(["family", "size", "size_class", "instance", "solver", "exact", "sample"], sort=False)
    out = g.agg(seconds=("seconds", "median"), rel_error=("rel_error", "max"), certified=("certified", "all"),
                rss_peak=("rss_peak", "max"), n=("n", "first"), m=("m", "first")).reset_index()
    err = out["rel_error"].astype(float).to_numpy()
    out["error"] = np.where(out["certified"], err, np.maximum(err, 2 * EXACT_RTOL))
    return out
