"""The team's trajectory measures and an upper bound on the team's W that survives merges.

Definitions and the proof are in ``docs/bound.md`` ("The team"). In short, for
the team's placed robot points ``x_i`` (every agent-step so far, each with the
hand-out ``pi_i`` its LP (7) made, of mass ``m_i``) and robot masses ``w_i`` of
one of the :data:`TEAM_READINGS`, a feasible plan for ``W(mu, nu)`` is

1. each ``x_i`` sends the fraction ``f_i`` of its hand-out (cost ``f_i * W~_i``):
   ``min(1, w_i / m_i)`` (what it handed out, at most its mass) or ``w_i / m_i``
   (all its mass in the hand-out's pattern), the cheaper of the two kept;
2. what is left over (a robot's unsent mass ``w_i - f_i m_i``, the unspent mass
   at the agents' positions, and each sample's double coverage
   ``(S_j - 1/N)^+``) is routed to what is still uncovered (``(1/N - S_j)^+``).

Routing through the samples is allowed by the triangle inequality, and the
routing's Euclidean cost is at most its cost in any tree metric that dominates
the Euclidean one; on a tree, W1 has the closed form ``sum_e w_e |net mass
below e|``. :func:`tree_w1` is that closed form on a shifted quadtree,
O((N + P) log(N + P)) per evaluation; :func:`routing_cost` also prices a grid
routing and an exact routing of the agents' unspent masses, and keeps the
cheapest.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError

__all__ = ["TEAM_READINGS", "team_masses", "tree_w1", "grid_w1", "routing_cost", "ROUTINGS", "team_bound",
           "QUADTREE_LEVELS", "QUADTREE_SHIFTS"]

#: The team's trajectory measures (``docs/bound.md``).
#:
#: ``"assumption1"``: the paper gives every agent ``M`` robot points of ``1/M`` (Assumption 1);
#: the team's measure is the mean of the agents' Assumption-1 measures: each placed point weighs
#: ``1/(n_a M)`` and agent ``k``'s unspent ``(1 - t_k/M) / n_a`` sits at its current position.
#: ``"empirical"``: the robot points actually placed, ``1/P`` each.
TEAM_READINGS = ("assumption1", "empirical")

#: Depth of the quadtree of :func:`tree_w1` (cells of ``side / 2**levels``).
QUADTREE_LEVELS = 14
#: Shifts of the quadtree tried by :func:`team_bound` (the smallest routing cost is kept).
QUADTREE_SHIFTS = ((0.0, 0.0), (0.5, 0.5), (0.25, 0.75), (0.75, 0.25))
#: Grids of :func:`grid_w1` tried beside the quadtrees (cells per side).
GRID_CELLS = (8, 16, 24)


def team_masses(reading: str, steps: np.ndarray, M: int) -> tuple[float, np.ndarray]:
    """``(w, u)``: the mass of each placed robot point and each agent's unspent mass.

    Parameters
    ----------
    reading : {"assumption1", "empirical"}
    steps : int array, shape (n_agents,)
        ``t_k``, the steps each agent has taken so far (``0 <= t_k <= M``, at least one ``> 0``).
    M : int
        The robot points each agent is given (the paper's energy budget).
    """
    if reading not in TEAM_READINGS:
        raise InputError(f"reading must be one of {', '.join(TEAM_READINGS)}, got {reading!r}")
    steps = np.asarray(steps, dtype=np.int64)
    placed = int(steps.sum())
    if placed < 1 or np.any(steps < 0) or np.any(steps > M):
        raise InputError(f"steps must be in [0, M = {M}] with at least one > 0, got {steps.tolist()}")
    n_agents = len(steps)
    if reading == "empirical":
        return 1.0 / placed, np.zeros(n_agents)
    return 1.0 / (n_agents * M), (1.0 - steps / M) / n_agents


def tree_w1(points: np.ndarray, net: np.ndarray, *, origin, side: float, levels: int = QUADTREE_LEVELS) -> float:
    """W1 in a quadtree metric that dominates the Euclidean distance, in closed form.

    Parameters
    ----------
    points : array, shape (k, 2)
        Every point that sends or receives (each its own leaf).
    net : array, shape (k,)
        Mass sent (``> 0``) or received (``< 0``); the total must be 0.
    origin : (float, float)
        Lower-left corner of the root cell; every point must lie in
        ``[origin, origin + side)``.
    side : float
        Side of the root cell.
    levels : int
        Depth: leaves hang below cells of side ``side / 2**levels``.

    Returns
    -------
    float
        ``sum_e w_e |net mass below e|`` over the tree whose leaf edge is the
        distance from a point to its smallest cell's centre and whose edge from
        a cell of side ``s/2`` to its parent of side ``s`` is ``sqrt(2) s / 4``:
        the path from a point up to any ancestor is at least its distance to
        that ancestor's centre, so tree distances are ``>=`` Euclidean ones.
    """
    p = (np.asarray(points, dtype=np.float64) - np.asarray(origin, dtype=np.float64)) / side
    if np.any(p < 0) or np.any(p >= 1):
        raise InputError("every point must lie inside the root cell [origin, origin + side)")
    if not 1 <= levels <= 24:
        raise InputError(f"levels must be in [1, 24], got {levels!r}")
    net = np.asarray(net, dtype=np.float64)
    scale = 2**levels
    cell = np.floor(p * scale).astype(np.int64)
    centre = (cell + 0.5) / scale
    total = float(np.dot(np.hypot(*(p - centre).T), np.abs(net))) * side
    from . import _kernels

    kernels = _kernels.load()
    if kernels is not None:  # the same sums, compiled (to rounding: otbench.bound._kernels)
        code = kernels.morton(np.ascontiguousarray(cell))
        order = np.argsort(code, kind="stable")
        sums = kernels.level_sums(code[order], net[order], levels)
        edge = math.sqrt(2.0) / 4.0 * side / 2.0 ** np.arange(levels)
        return total + float(np.dot(edge, sums))
    # cells in Morton (Z) order: every coarser cell is a contiguous run of the sorted codes
    code = _spread_bits(cell[:, 0]) << 1 | _spread_bits(cell[:, 1])
    order = np.argsort(code, kind="stable")
    code, net = code[order], net[order]
    for level in range(levels, 0, -1):
        key = code >> (2 * (levels - level))
        starts = np.flatnonzero(np.concatenate([[True], key[1:] != key[:-1]]))
        sums = np.add.reduceat(net, starts)
        total += math.sqrt(2.0) / 4.0 * side / 2 ** (level - 1) * float(np.abs(sums).sum())
    return total


def _spread_bits(v: np.ndarray) -> np.ndarray:
    """Bits of ``v`` (< 2**24) spread to the even positions (Morton interleave, by the usual magic masks)."""
    v = v.astype(np.uint64) & np.uint64(0xFFFFFF)
    for shift, mask in _SPREAD:
        v = (v | (v << np.uint64(shift))) & np.uint64(mask)
    return v.astype(np.int64)


#: Shift-and-mask steps that move bit ``b`` of a 24-bit integer to bit ``2 b``.
_SPREAD = ((16, 0x0000FFFF0000FFFF), (8, 0x00FF00FF00FF00FF), (4, 0x0F0F0F0F0F0F0F0F),
           (2, 0x3333333333333333), (1, 0x5555555555555555))


def _nearest_share(points: np.ndarray, mass: np.ndarray, samples: np.ndarray, deficit: np.ndarray):
    """Send the points' masses onto part of ``deficit`` at the least cost (exact, by ``ot.emd``).

    A zero-cost extra source takes the rest of the deficit, so this is the
    cheapest way for these points to cover some of the uncovered mass.
    Returns ``(cost, the deficit left for the other leftovers)``.
    """
    import ot

    total = float(deficit.sum())
    cols = np.flatnonzero(deficit > 0)
    d = np.hypot(points[:, None, 0] - samples[None, cols, 0], points[:, None, 1] - samples[None, cols, 1])
    scale = max(float(d.max()), 1e-300)
    C = np.vstack([d / scale, np.zeros((1, len(cols)))])
    a = np.append(mass, max(total - float(mass.sum()), 0.0)) / total
    G = ot.emd(a, deficit[cols] / total, C, numItermax=10**8)
    left = np.zeros_like(deficit)
    left[cols] = G[-1] * total
    return float(np.sum(G[:-1] * C[:-1])) * scale * total, left


def grid_w1(points: np.ndarray, net: np.ndarray, cells: int) -> float:
    """An upper bound on W1 of ``net`` (sources ``> 0``, sinks ``< 0``, total 0) through a ``cells x cells`` grid.

    Every point's mass goes to its cell's centre (``|net| x`` distance), cancels
    there with what the cell receives, and the cells' net masses are moved by
    an exact transport between the centres (``ot.emd``, at most ``cells**2``
    points a side): a feasible routing, so its cost bounds W1 from above.

    Parameters
    ----------
    points : array, shape (n, 2)
        Where the masses sit.
    net : array, shape (n,)
        Signed masses, total 0.
    cells : int
        Grid cells a side.

    Returns
    -------
    float
        The routing's cost (mass x distance), ``>= W1``.
    """
    import ot

    lo, hi = points.min(axis=0), points.max(axis=0)
    width = np.maximum(hi - lo, 1e-12) * (1 + 1e-9)
    idx = np.minimum(np.floor((points - lo) / width * cells).astype(np.int64), cells - 1)
    centre = lo + (idx + 0.5) * width / cells
    cost = float(np.dot(np.hypot(*(points - centre).T), np.abs(net)))
    key = idx[:, 0] * cells + idx[:, 1]
    cell_net = np.bincount(key, net, minlength=cells * cells)
    src, snk = np.flatnonzero(cell_net > 0), np.flatnonzero(cell_net < 0)
    total = float(cell_net[src].sum())
    if total <= 0 or len(snk) == 0:
        return cost
    at = lambda k: lo + (np.stack([k // cells, k % cells], axis=1) + 0.5) * width / cells  # noqa: E731
    ps, pt = at(src), at(snk)
    C = np.hypot(ps[:, None, 0] - pt[None, :, 0], ps[:, None, 1] - pt[None, :, 1])
    b = -cell_net[snk]
    G = ot.emd(cell_net[src] / total, b / b.sum(), C, numItermax=10**8)
    return cost + float(np.sum(G * C)) * total


def _quadtrees(points: np.ndarray, net: np.ndarray) -> float:
    """The cheapest of the shifted quadtrees of :data:`QUADTREE_SHIFTS`."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    side = 2.0 * max(float((hi - lo).max()), 1e-12)
    return min(tree_w1(points, net, origin=lo - np.asarray(shift) * side / 2, side=side) for shift in QUADTREE_SHIFTS)


def _tree(points: np.ndarray, net: np.ndarray) -> float:
    """The cheapest of the shifted quadtrees and the grids of :data:`GRID_CELLS`."""
    return min([_quadtrees(points, net)] + [grid_w1(points, net, c) for c in GRID_CELLS])


ROUTINGS = ("best", "tree")


def routing_cost(samples: np.ndarray, supplied: np.ndarray, sources: np.ndarray, source_mass: np.ndarray,
                 n_star: int = 0, routing: str = "best") -> float:
    """An upper bound on W1 of routing the leftovers onto what is still uncovered.

    The leftovers are each sample's double coverage ``(S_j - 1/N)^+`` and the
    ``sources``' masses; the uncovered mass is ``(1/N - S_j)^+``. Two feasible
    routings are priced and the cheaper kept: all of it through the quadtree
    (:func:`tree_w1`, smallest over :data:`QUADTREE_SHIFTS`) or a grid
    (:func:`grid_w1`, :data:`GRID_CELLS`), or the first
    ``n_star`` sources (the agents' unspent masses) sent exactly onto the
    cheapest part of the uncovered mass (an ``(n_star + 1) x N`` transport
    problem) and the rest the same way onto what that leaves. ``routing =
    "tree"`` prices the quadtrees alone (O(N log N)).

    Parameters
    ----------
    samples : array, shape (N, 2)
        The reference points (``1/N`` each).
    supplied : array, shape (N,)
        ``S_j``: what the team's plans have sent to each sample.
    sources, source_mass : array, shape (s, 2) and (s,)
        Further leftover masses (the agents' unspent ones first).
    n_star : int
        How many of the first sources may be routed exactly.
    routing : {"best", "tree"}
        Which routings to price (``InputError`` naming ``routing`` otherwise).

    Returns
    -------
    float
        A feasible routing's cost, ``>=`` W1 of the leftovers onto the uncovered mass.
    """
    if routing not in ROUTINGS:
        raise InputError(f"routing must be one of {', '.join(ROUTINGS)}, got {routing!r}")
    N = len(samples)
    excess = supplied - 1.0 / N
    deficit = np.maximum(-excess, 0.0)
    pts = np.vstack([samples, sources]) if len(sources) else samples
    if routing == "tree":
        return _quadtrees(pts, np.concatenate([excess, source_mass]))
    best = _tree(pts, np.concatenate([excess, source_mass]))
    if n_star and float(source_mass[:n_star].sum()) > 0 and float(deficit.sum()) > 0:
        cost, left = _nearest_share(sources[:n_star], source_mass[:n_star], samples, deficit)
        tree_pts = np.vstack([samples, sources[n_star:]]) if len(sources) > n_star else samples
        cost += _tree(tree_pts, np.concatenate([np.maximum(excess, 0.0) - left, source_mass[n_star:]]))
        best = min(best, cost)
    return best


def team_bound(samples: np.ndarray, supplied: np.ndarray, sources: np.ndarray, source_mass: np.ndarray,
               sent_cost: float, n_star: int = 0, routing: str = "best") -> tuple[float, float]:
    """The team bound: ``sent_cost`` plus :func:`routing_cost` of the leftovers.

    Parameters
    ----------
    samples : array, shape (N, 2)
    supplied : array, shape (N,)
        ``S_j``: mass the (scaled) hand-outs deliver to each sample.
    sources : array, shape (r, 2)
        Robot positions with leftover mass (the agents' unspent budget first, then unsent hand-outs).
    source_mass : array, shape (r,)
        Their leftover masses (``>= 0``).
    sent_cost : float
        ``sum_i f_i W~_i``: the cost of the hand-outs as sent.
    n_star : int
        How many of the first sources :func:`routing_cost` may route exactly.
    routing : {"best", "tree"}
        Which routings :func:`routing_cost` prices.

    Returns
    -------
    (bound, routing)
        The bound and its routing part (``bound - sent_cost``).
    """
    cost = routing_cost(samples, supplied, sources, source_mass, n_star, routing)
    return sent_cost + cost, cost
