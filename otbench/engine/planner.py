"""The h!-path tree and its cost (eq. 4), and the goal point (eq. 5).

These numpy functions are the reference. With numba installed the engine
calls a compiled equivalent (:func:`otbench.engine._kernels.best_first`, or
:func:`otbench.engine._plan_kernels.best_goal_dp` for ``method="dp"``) with the same
arithmetic in the same order, so it picks the same goal bit for bit.

Two planners give the same answer, bit for bit (:data:`PLANNERS`):

``"brute"``
    Score all ``c!`` orderings (:func:`path_costs`) and take ``np.argmin``:
    the first least cost, so ties go to the lexicographically first ordering.
``"dp"``
    The same ordering and cost without enumerating them, in ``O(2^c c^2)``:

    1. **Least cost, exactly.** Forward Held-Karp with the brute force's own
       additions: ``F[{j}, j] = first[j]`` and ``F[S, j] = min over v in
       S - {j} of fl(F[S - {j}, v] + legs[v, j])``. Floating-point addition
       is monotone (non-decreasing) in each operand, so ``min_a fl(a + l) =
       fl(min_a a + l)``; by induction on ``|S|``, ``F[S, j]`` is exactly the
       least left-to-right float sum over the orderings of ``S`` that end at
       ``j``, and ``V = min_j F[all, j]`` is the brute-force minimum, bit for
       bit (``inf`` included: ``inf + x = inf`` for ``x >= 0``).
    2. **First ordering of that cost.** A depth-first search over prefixes in
       lexicographic order (smallest next position first) computes each
       prefix cost ``P`` with the brute force's additions (so a complete
       ordering's cost is its brute-force cost) and returns the first
       complete ordering with cost ``<= V`` (hence ``== V``). It skips a
       prefix only when no completion can cost ``<= V``: when ``P > V``
       (legs are ``>= 0``, so ``fl(P + l) >= P``), or when the rigorous
       lower bound ``fl(fl(P + B[R, j]) * (1 - kappa)) > V`` holds, ``B[R,
       j]`` being the least float cost from ``j`` through the remaining set
       ``R`` (a backward table; see :data:`_KAPPA_UNITS` for the margin).
       The prefixes of the brute-force choice are never skipped, and leaves
       are reached in lexicographic order, so the first one found is the
       brute-force choice.

    A NaN among the legs (not possible from finite coordinates and positive
    weights: ``hypot`` is NaN only for a NaN or ``inf - inf`` operand, and
    ``x / w`` only for ``w = 0``) makes ``fl`` non-monotone; ``"dp"`` then
    falls back to ``"brute"`` (the numba kernel enumerates all orderings
    itself, with ``np.argmin``'s rule that the first NaN wins).

:func:`resolve_planner` turns ``"auto"`` into the faster of the two for a
given number of candidates (:data:`AUTO_DP_MIN_C`, measured). ``"dp"`` needs
no ``permutations(c)`` table (290 MB for ``c = 10``).
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = [
    "PathChoice",
    "PLANNERS",
    "AUTO_DP_MIN_C",
    "AUTO_DP_MIN_C_NUMPY",
    "resolve_planner",
    "leg_tables",
    "path_costs",
    "best_path",
    "permutations",
    "compiled_goal",
]

#: The planners :func:`best_path` implements (same answers; see the module docstring).
PLANNERS = ("brute", "dp")

#: ``"auto"`` uses ``"dp"`` from this many candidates on, ``"brute"`` below, for the
#: numba kernels (``_kernels.best_goal`` with precomputed ``permutations(c)`` versus
#: ``_plan_kernels.best_goal_dp``). Measured with ``benchmarks/bench_planner.py``
#: (paper preset samples, one core of an AMD EPYC, numba 0.68; results/bench_planner.txt),
#: median us per call, brute / dp:
#:
#: ====  ======  =====    ====  =======  =====
#: c     brute   dp       c     brute    dp
#: ====  ======  =====    ====  =======  =====
#: 2     0.8     1.0      7     37.1     5.6
#: 3     0.9     1.1      8     324      8.7
#: 4     1.0     1.3      9     2739     18.9
#: 5     1.7     2.2      10    30245    44.1
#: 6     5.2     3.0
#: ====  ======  =====    ====  =======  =====
#:
#: (below 6 both take 1-2 us, mostly the call itself, brute force 0.1-0.5 us less;
#: brute force at 10 also needs ``permutations(10)``: 290 MB, 2.2 s to build).
AUTO_DP_MIN_C = 6

#: The same crossover for the numpy reference (``best_path(method=...)``), used by
#: :func:`resolve_planner` with ``compiled=False``. Median us per call, brute / dp:
#: c = 5: 27 / 116; 6: 37 / 164; 7: 143 / 252; 8: 1227 / 414; 9: 22142 / 720; 10: (not run) / 1471.
AUTO_DP_MIN_C_NUMPY = 8

#: The margin ``kappa = _KAPPA_UNITS * (c + 2) * 2**-53`` of the "dp" search's bound.
#:
#: With ``u = 2**-53`` (round to nearest) and ``r <= c - 1`` legs left after a
#: prefix of float cost ``P`` ending at ``j``:
#:
#: * any completion's float cost ``f`` (``r`` more additions of terms ``>= 0``,
#:   each rounding by a factor ``>= 1 - u``; overflow rounds up to ``inf``)
#:   satisfies ``f >= (1 - u)^r (P + L)``, ``L`` the exact sum of its legs;
#: * ``B = B[R, j]`` is the float sum (some order) of some ordering's legs and
#:   at most that of the exactly cheapest one, so ``B <= (1 + u)^(r-1) L*``
#:   with ``L* <= L`` the least exact remaining sum (when ``B`` is finite);
#: * ``s = fl(P + B) <= (1 + u)^r (P + L*)`` and, ``s`` being normal (we use
#:   the bound only for ``2**-1000 < s < inf``), ``fl(s (1 - kappa)) <= s (1 -
#:   kappa)(1 + u)``; ``1 - kappa`` is exact in float64 (a multiple of ``u``
#:   in ``[1/2, 1)``).
#:
#: So ``f >= fl(s (1 - kappa)) * ((1 - u) / (1 + u))^r / ((1 - kappa)(1 + u))``.
#: As ``(1 - u) / (1 + u) >= 1 - 2 u`` and ``(1 - 2 u)^r >= 1 - 2 r u``, the
#: last factor is ``>= 1`` once ``kappa >= (2 r + 1) u``, which ``kappa = 4 (c
#: + 2) u`` exceeds with room to spare. Hence ``fl(s (1 - kappa)) > V``
#: implies ``f > V``: no completion of the prefix is the answer. (The bound is
#: skipped when ``s`` is ``inf``: that may be an overflow of finite legs.)
_KAPPA_UNITS = 4

#: Bounds ``P + B`` at or below this are not used (the margin's product would round absolutely).
_TINY = 2.0**-1000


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
        How many orderings the choice is taken over: all ``c!`` for ``c``
        candidates, scored one by one (``"brute"``) or implicitly (``"dp"``).
    method : str
        The planner that computed it (``"brute"`` when ``"dp"`` fell back on NaN legs).
    n_visited : int or None
        ``"dp"`` only: how many prefixes (nodes of the ``c!``-path tree) the
        exact search scored; ``None`` for ``"brute"``.
    """

    order: tuple[int, ...]
    cost: float
    n_paths: int
    method: str = "brute"
    n_visited: int | None = None


@functools.lru_cache(maxsize=None)
def permutations(c: int) -> np.ndarray:
    """All orderings of ``range(c)`` in lexicographic order, shape ``(c!, c)``."""
    perms = np.array(list(itertools.permutations(range(c))), dtype=np.intp).reshape(-1, c)
    perms.setflags(write=False)
    return perms


def resolve_planner(name: str, c: int, *, compiled: bool = True) -> str:
    """The planner to use for ``c`` candidates: ``name`` itself, or for ``"auto"`` the faster one.

    ``name`` is ``"auto"`` or one of :data:`PLANNERS`. ``"auto"`` is ``"dp"``
    for ``c >= AUTO_DP_MIN_C`` (``AUTO_DP_MIN_C_NUMPY`` when ``compiled`` is
    false: the numpy reference rather than the numba kernels) and ``"brute"``
    below. Both planners give the same answer; only the time differs.
    """
    if name == "auto":
        return "dp" if c >= (AUTO_DP_MIN_C if compiled else AUTO_DP_MIN_C_NUMPY) else "brute"
    if name not in PLANNERS:
        raise InputError(f"planner must be 'auto' or one of {PLANNERS}, got {name!r}")
    return name


def compiled_goal(method: str):
    """The compiled goal of eq. (4-5) for ``method`` ("brute": over the orderings given, or "dp": Held-Karp).

    ``goal(ox, oy, Yx, Yy, weights, cands, perms)`` for "brute", the same without ``perms`` for "dp": the
    first point of :func:`best_path`'s choice, bit for bit (imports numba: call it only where kernels run)."""
    if method == "dp":
        from ._plan_kernels import best_goal_dp

        return best_goal_dp
    from ._brute_kernels import best_goal

    return best_goal


def leg_tables(origin: np.ndarray, points: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The legs of eq. (4): ``first[a]`` from the origin to ``a``, ``legs[a, b]`` from ``a`` to ``b``.

    Each is the Euclidean length (``np.hypot``) divided by the weight, as
    float64, of the point it arrives at.
    """
    w = np.asarray(weights, dtype=np.float64)
    first = np.hypot(points[:, 0] - origin[0], points[:, 1] - origin[1]) / w
    legs = np.hypot(points[:, None, 0] - points[None, :, 0], points[:, None, 1] - points[None, :, 1]) / w[None, :]
    return first, legs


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
    first, legs = leg_tables(origin, points, weights)
    perms = permutations(c)
    cost = first[perms[:, 0]]
    for j in range(c - 1):
        cost = cost + legs[perms[:, j], perms[:, j + 1]]
    return cost


def best_path(origin: np.ndarray, points: np.ndarray, weights: np.ndarray, *, method: str = "brute") -> PathChoice:
    """The cheapest ordering (eq. 5), by enumerating all ``c!`` of them or by the exact ``"dp"`` search.

    Ties (equal costs, bit for bit) go to the lexicographically first ordering
    of the candidates, which are themselves ordered by (distance, index).
    ``method`` is one of :data:`PLANNERS`; both give the same ``order`` and
    ``cost`` bit for bit (see the module docstring).
    """
    if method not in PLANNERS:
        raise InputError(f"method must be one of {PLANNERS}, got {method!r}")
    c = len(points)
    if c == 0:
        raise InputError("best_path needs at least one candidate point")
    if method == "dp":
        first, legs = leg_tables(origin, points, weights)
        if not (np.isnan(first).any() or np.isnan(legs).any()):
            order, cost, visited = _search_dp(first, legs)
            return PathChoice(order=order, cost=cost, n_paths=math.factorial(c), method="dp", n_visited=visited)
    costs = path_costs(origin, points, weights)
    i = int(np.argmin(costs))  # argmin returns the first minimum
    return PathChoice(order=tuple(int(v) for v in permutations(c)[i]), cost=float(costs[i]), n_paths=len(costs))


# ---------------------------------------------------------------------------
# The "dp" planner (numpy reference of otbench.engine._plan_kernels.search).


@functools.lru_cache(maxsize=None)
def _layers(c: int) -> tuple[np.ndarray, ...]:
    """The subsets of ``range(c)`` as bit masks, grouped by size: ``_layers(c)[k]`` has the ``k``-subsets."""
    masks = np.arange(1 << c, dtype=np.int64)
    size = np.zeros(1 << c, dtype=np.int64)
    for j in range(c):
        size += (masks >> j) & 1
    out = tuple(masks[size == k] for k in range(c + 1))
    for a in out:
        a.setflags(write=False)
    return out


def _forward(first: np.ndarray, legs: np.ndarray) -> np.ndarray:
    """Held-Karp: ``F[S, j]`` = least left-to-right float cost of the orderings of ``S`` ending at ``j`` (``inf`` if ``j`` not in ``S``)."""
    c = len(first)
    at = np.arange(c)
    bit = 1 << at
    F = np.full((1 << c, c), np.inf)
    F[bit, at] = first
    legs_in = legs.T  # legs_in[j, v] = legs[v, j]
    for masks in _layers(c)[2:]:
        # prev[S, j, v] = F[S - {j}, v]; the v not in S - {j} are inf, and inf + leg = inf never wins
        # (for j not in S the row is S + {j}, of a later layer: masked out below)
        prev = F[masks[:, None] ^ bit]
        best = (prev + legs_in[None, :, :]).min(axis=2)
        F[masks] = np.where((masks[:, None] & bit) != 0, best, np.inf)
    return F


def _backward(legs: np.ndarray) -> np.ndarray:
    """``B[R, j]`` = least float cost from ``j`` through every point of ``R`` (used for ``j`` not in ``R``).

    ``B[0, j] = 0`` and ``B[R, j] = min over v in R of legs[j, v] + B[R - {v}, v]``.
    """
    c = len(legs)
    at = np.arange(c)
    bit = 1 << at
    B = np.full((1 << c, c), np.inf)
    B[0] = 0.0
    for masks in _layers(c)[1:c]:  # (the full set is never a remainder)
        # G[R, v] = B[R - {v}, v] for v in R, else inf (never wins)
        G = np.where((masks[:, None] & bit) != 0, B[masks[:, None] ^ bit, at], np.inf)
        B[masks] = (legs[None, :, :] + G[:, None, :]).min(axis=2)
    return B


def _search_dp(first: np.ndarray, legs: np.ndarray) -> tuple[tuple[int, ...], float, int]:
    """``(order, cost, n_visited)`` of the brute-force choice, from NaN-free leg tables (module docstring)."""
    c = len(first)
    V = float(_forward(first, legs)[(1 << c) - 1].min())
    B = _backward(legs)
    fl, lg = first.tolist(), legs.tolist()
    full = (1 << c) - 1
    omk = 1.0 - (_KAPPA_UNITS * (c + 2)) * 2.0**-53
    order = [0] * c
    nxt = [0] * c  # next position to try at each depth
    pref = [0.0] * c  # prefix costs
    used = 0
    d = 0
    visited = 0
    while d >= 0:
        v = nxt[d]
        while v < c and (used >> v) & 1:
            v += 1
        if v == c:  # every child tried: back up
            d -= 1
            if d >= 0:
                used ^= 1 << order[d]
            continue
        nxt[d] = v + 1
        p = fl[v] if d == 0 else pref[d - 1] + lg[order[d - 1]][v]
        visited += 1
        if p > V:  # legs are >= 0: every completion costs >= p
            continue
        order[d] = v
        if d == c - 1:  # p <= V and V is the least cost: p == V
            return tuple(order), p, visited
        s = p + float(B[full ^ used ^ (1 << v), v])
        if _TINY < s < math.inf and s * omk > V:  # provably every completion costs > V
            continue
        pref[d] = p
        used |= 1 << v
        d += 1
        nxt[d] = 0
    raise AssertionError("internal error: the dp search found no ordering of the least cost")  # pragma: no cover
