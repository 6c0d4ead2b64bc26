"""Contact between agents and the exchange of weight views (eq. 9).

Who is in contact is :mod:`otbench.contact_graph` (below the engine: the result uses it too); re-exported here."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..contact_graph import component_of, contact_group, neighbours_of
from ..errors import InputError

__all__ = ["neighbours_of", "component_of", "merge_views", "contact_group"]


def merge_views(views: np.ndarray, k: int, group: Sequence[int], comm: str) -> None:
    """Apply eq. (9) in place to the rows of ``views`` (integer weights, one row per agent).

    ``"relay"`` sets every row in ``group`` to their element-wise minimum.
    ``"pairwise"`` applies ``n^k = n^q = min(n^k, n^q)`` for each ``q`` in
    ``group`` (other than ``k``) in increasing order, as eq. (9) reads.
    """
    others = [q for q in group if q != k]
    if not others:
        return
    if comm == "relay":
        merged = np.minimum.reduce(views[list(group)], axis=0)
        views[list(group)] = merged
    elif comm == "pairwise":
        for q in others:
            np.minimum(views[k], views[q], out=views[k])
            views[q] = views[k]
    else:
        raise InputError(f"merge_views: comm must be 'relay' or 'pairwise', got {comm!r}")
