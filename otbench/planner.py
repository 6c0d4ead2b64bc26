"""The h!-path tree and its cost (eq. 4), and the goal point (eq. 5).

These numpy functions are the reference. With numba installed the engine
calls a compiled equivalent (:func:`otbench._kernels.best_first`) with the
same arithmetic in the same order, so it picks the same goal bit for bit.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass

import numpy as np

__all__ = ["PathChoice", "path_costs", "best_path", "permutations"]


@dataclass(frozen=True)
class PathChoice:
    """The cheapest ordering of the candidates.

    Attributes
    ----------
    order : tuple of int
        Positions (into the candidate array) in visiting order; ``order[0]``
        is the goal of eq. (5).
    cost : float
        Its cost ``C^k(i*)`` of eq. (4), with weights in integer units.
    n_paths : int
        How many orderings were scored (``c!`` for ``c`` candidates).
    """

    order: tuple[int, ...]
    cost: float
    n_paths: int


@functools.lru_cache(maxsize=None)
def permutations(c: int) -> np.ndarray:
    """All orderings of ``range(c)`` in lexicographic order, shape ``(c!, c)``."""
    perms = np.array(list(itertools.permutations(range(c))), dtype=np.intp).reshape(-1, c)
    perms.setflags(write=False)
    return perms


def path_costs(origin: np.ndarray, points: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Cost ``C^k(i)`` of eq. (4) for every ordering of the candidates.

    .. math::

        C^k(i) = \\frac{\\lVert y_{\\sigma_1} - x_t^k \\rVert}{n^k_t(y_{\\sigma_1})}
                 + \\sum_{j=1}^{h-1} \\frac{\\lVert y_{\\sigma_{j+1}} - y_{\\sigma_j} \\rVert}
                                          {n^k_t(y_{\\sigma_{j+1}})}

    Parameters
    ----------
    origin : array, shape (2,)
        The agent's position ``x_t^k``.
    points : array, shape (c, 2)
        Candidate positions.
    weights : array, shape (c,)
        Their weights (all positive). Dividing by integer units instead of masses
        scales every cost by ``M*N`` and leaves the argmin unchanged.

    Returns
    -------
    ndarray, shape (c!,)
        Costs in the lexicographic order of :func:`permutations`. Legs are
        summed left to right, so the result is bit-reproducible.
    """
    c = len(points)
    w = np.asarray(weights, dtype=np.float64)
    first = np.hypot(points[:, 0] - origin[0], points[:, 1] - origin[1]) / w
    legs = np.hypot(points[:, None, 0] - points[None, :, 0], points[:, None, 1] - points[None, :, 1]) / w[None, :]
    perms = permutations(c)
    cost = first[perms[:, 0]]
    for j in range(c - 1):
        cost = cost + legs[perms[:, j], perms[:, j + 1]]
    return cost


def best_path(origin: np.ndarray, points: np.ndarray, weights: np.ndarray) -> PathChoice:
    """The cheapest ordering (eq. 5) by enumerating all ``c!`` of them.

    Ties (equal costs, bit for bit) go to the lexicographically first ordering
    of the candidates, which are themselves ordered by (distance, index).
    """
    c = len(points)
    if c == 0:
        raise ValueError("best_path needs at least one candidate point")
    costs = path_costs(origin, points, weights)
    i = int(np.argmin(costs))  # argmin returns the first minimum
    return PathChoice(order=tuple(int(v) for v in permutations(c)[i]), cost=float(costs[i]), n_paths=len(costs))
