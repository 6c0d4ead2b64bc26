"""Candidate selection: which sample points the planner considers (Algorithm 1, lines 7-10).

These numpy functions are the reference. With numba installed the engine
calls compiled equivalents (:mod:`otbench.engine._kernels`) that return the same
candidates, in the same order, bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError

__all__ = ["select_candidates", "search_radius", "count_in_circle"]


def _sorted_by_distance(idx: np.ndarray, masked: np.ndarray) -> np.ndarray:
    """Order ``idx`` by (distance, index): the deterministic tie break used everywhere."""
    return idx[np.lexsort((idx, masked[idx]))]


def _nearest(masked: np.ndarray, k: int, n_positive: int) -> np.ndarray:
    """The ``k`` entries of ``masked`` with the smallest (value, index), in that order."""
    if k >= n_positive:
        idx = np.flatnonzero(np.isfinite(masked))
        return _sorted_by_distance(idx, masked)[:k]
    part = np.argpartition(masked, k - 1)[:k]
    threshold = masked[part].max()
    # every point at the threshold distance takes part, so that ties break by index
    idx = np.flatnonzero(masked <= threshold)
    return _sorted_by_distance(idx, masked)[:k]


def search_radius(kth_distance: float, r0: float, delta: float) -> float:
    """Radius of the first circle ``r0 + i*delta`` (``i = 0, 1, ...``) reaching ``kth_distance``.

    This is the closed form of the paper's loop ``r <- r + delta`` (Algorithm 1,
    lines 7-9), so a far-away point costs no thousands of iterations. The
    quotient ``(kth - r0) / delta`` is only a first guess: ``i`` is then moved
    down while circle ``i - 1`` still reaches the point and up while circle ``i``
    does not, so rounding in the division never picks a neighbouring circle.
    (When ``delta`` is too small to change ``r0 + i*delta`` at all, the
    adjustment stops after a few steps and the first guess stands.)
    """
    if kth_distance <= r0:
        return r0
    i = max(1, math.ceil((kth_distance - r0) / delta))
    for _ in range(64):
        if i > 1 and r0 + (i - 1) * delta >= kth_distance:
            i -= 1
        else:
            break
    for _ in range(64):
        if r0 + i * delta < kth_distance:
            i += 1
        else:
            break
    return r0 + i * delta


def count_in_circle(nearest_d: list[float], h: int, r0: float, delta: float) -> int:
    """How many of the nearest positive points lie in the paper's circle (the ``radius`` reading).

    ``nearest_d`` are the distances of the nearest points of positive weight, in
    increasing order, at least ``min(h, n_positive)`` of them. The circle is
    the first ``r0 + i*delta`` reaching the ``h``-th of them
    (:func:`search_radius`); the points inside it come first in the list, so
    the count is a prefix length. :func:`select_candidates` applies the same rule
    to all points; the engine uses this on the lists it keeps.
    """
    r = search_radius(nearest_d[min(h, len(nearest_d)) - 1], r0, delta)
    inside = 0
    for v in nearest_d:
        if v <= r:
            inside += 1
        else:
            break
    return inside


def select_candidates(
    distances: np.ndarray,
    weights: np.ndarray,
    h: int,
    *,
    mode: str = "knn",
    r0: float = 0.0,
    delta: float = 1.0,
    max_candidates: int = 8,
    masked: np.ndarray | None = None,
) -> np.ndarray:
    """Indices of the candidate points, ordered by (distance, index).

    Parameters
    ----------
    distances : ndarray, shape (N,)
        Distances from the agent's position to every sample point.
    weights : ndarray, shape (N,)
        The agent's view ``n^k_t`` (integer units); only points with positive
        weight are eligible.
    h : int
        Horizon: how many candidates are wanted.
    mode : {"knn", "radius"}
        ``"knn"``: the ``h`` nearest eligible points. ``"radius"``: every
        eligible point inside the first circle ``r0 + i*delta`` holding at least
        ``h`` of them, at most ``max(h, max_candidates)`` (nearest first).
    masked : ndarray, optional
        ``distances`` with ``inf`` where the weight is zero, if the caller has it.

    Returns
    -------
    ndarray of int64
        Candidate indices; fewer than ``h`` only when fewer points are eligible,
        empty when none is.
    """
    if masked is None:
        masked = np.where(weights > 0, distances, np.inf)
    n_positive = int(np.count_nonzero(weights > 0))
    if n_positive == 0:
        return np.empty(0, dtype=np.int64)
    k = min(h, n_positive)
    nearest = _nearest(masked, k, n_positive)
    if mode == "knn":
        return nearest
    if mode != "radius":
        raise InputError(f"mode must be 'knn' or 'radius', got {mode!r}")
    r = search_radius(float(masked[nearest[-1]]), r0, delta)
    inside = np.flatnonzero(masked <= r)
    return _sorted_by_distance(inside, masked)[: max(h, max_candidates)]
