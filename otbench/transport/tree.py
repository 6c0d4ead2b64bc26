"""Potentials recomputed from a plan's support: ``u_i + v_j = C_ij`` on a spanning forest of it.

A network simplex keeps its potentials by adding a shift to a subtree at
every pivot, so after many pivots they carry the rounding of all of them:
POT's ``ot.emd`` on the 32² DOTmark WhiteNoise pair with the squared cost
returns potentials whose reduced costs on its own basis arcs are far from 0,
while ``W2² / cost_scale`` is ``3.7e-4``; made feasible by c-transforms they
lost ``1.8e-9`` of W (relative), and the certified interval did not close to
1e-9 although the basis is optimal (``results/transport/dotmark_real.txt``;
after: ``results/transport/dotmark_real_w2fix.txt``). Solving ``u_i + v_j = C_ij``
again along a spanning forest of the plan's support (one subtraction per
node, from a root whose potential is kept) gives potentials that are as
exact as the costs: with integer costs (squared integer pixel distances)
and an integer root they are exact integers.

Nothing here is part of a proof: the certificate
(:func:`otbench.transport.certificate.certify`) makes whatever potentials it
is given exactly feasible and bounds the rounding itself. This only gives it
better ones.
"""

from __future__ import annotations

import math

import numpy as np

from .problem import TransportProblem

__all__ = ["plan_potentials", "certified_bound", "support_potentials", "balance_components", "components"]

#: Rounds of "find the violated pairs, shift the components" in :func:`balance_components`.
BALANCE_ROUNDS = 8
#: Pairs of least reduced cost per row and per column that each round adds to the constraints.
NEAR_PAIRS = 20
#: Relaxation sweeps per round (the longest chain of components a shift travels along).
BALANCE_SWEEPS = 1000


def _forest(label: np.ndarray, a: np.ndarray, b: np.ndarray):
    """BFS order and predecessors of a spanning forest of the graph with edges ``a_k -- b_k`` on the
    ``len(label)`` nodes whose components are ``label`` (:func:`components`).

    A virtual node ``len(label)`` is joined to every component's root (its first node in index order), so one
    search from it covers every component.
    """
    import scipy.sparse as sp
    from scipy.sparse.csgraph import breadth_first_order

    n_nodes = len(label)
    roots = np.unique(label, return_index=True)[1]
    top = np.full(len(roots), n_nodes)
    g = sp.coo_array((np.ones(len(a) + len(roots)), (np.concatenate([a, top]), np.concatenate([b, roots]))),
                     shape=(n_nodes + 1, n_nodes + 1)).tocsr()
    order, pred = breadth_first_order(g, n_nodes, directed=False)
    return order[1:], pred


def support_potentials(problem: TransportProblem, rows, cols, u0, v0, label=None) -> tuple[np.ndarray, np.ndarray]:
    """``(u, v)`` with ``u_i + v_j = C_ij`` (to one rounding per step) on a spanning forest of the arcs.

    Parameters
    ----------
    problem : TransportProblem
        Its cost (``problem.power``) gives ``C_ij`` by :func:`~otbench.transport.problem.pair_costs`.
    rows, cols : arrays of int
        The arcs (e.g. a basic plan's support); a cycle among them is cut.
    u0, v0 : arrays, or None
        Approximate potentials: the root of each component keeps its value
        (0 where it is not finite or not given), and a point on no arc keeps
        its own. A component's offset is thus the solver's.
    label : array of int, optional
        :func:`components` of the arcs, if already known.

    Returns
    -------
    u, v : arrays of shape (n,) and (m,)
    """
    n, m = problem.n, problem.m
    rows, cols = np.asarray(rows, np.int64), np.asarray(cols, np.int64)
    pot = np.concatenate([np.zeros(n) if u0 is None else np.asarray(u0, float),
                          np.zeros(m) if v0 is None else np.asarray(v0, float)])
    pot[~np.isfinite(pot)] = 0.0
    label = components(n, m, rows, cols) if label is None else label
    order, pred = _forest(label, rows, cols + n)
    parent = pred[order]
    inner = parent != n + m  # the roots keep their potential
    node, par = order[inner], parent[inner]
    i, j = np.where(node < n, node, par), np.where(node < n, par, node) - n
    cost = problem.pair_cost(i, j)
    vals = pot.tolist()
    for k, q, c in zip(node.tolist(), par.tolist(), cost.tolist()):  # BFS order: the parent is set first
        vals[k] = c - vals[q]
    out = np.array(vals)
    if not np.all(np.isfinite(out)):  # (cannot happen within the problem's limits; keep the solver's then)
        return pot[:n].copy(), pot[n:].copy()
    return out[:n], out[n:]



def components(n: int, m: int, rows, cols) -> np.ndarray:
    """The component of each of the ``n + m`` nodes (rows, then columns) in the graph of the arcs."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    rows, cols = np.asarray(rows, np.int64), np.asarray(cols, np.int64)
    g = sp.coo_array((np.ones(len(rows)), (rows, cols + n)), shape=(n + m, n + m)).tocsr()
    return connected_components(g, directed=False)[1]


def balance_components(problem: TransportProblem, rows, cols, u, v, label=None,
                       arcs=None) -> tuple[np.ndarray, np.ndarray]:
    """Shift each component of the arcs' graph (``u += d_k`` on its rows, ``v -= d_k`` on its columns) so that
    the pairs between components are feasible, when no negative cycle forbids it.

    A degenerate basis (an assignment: the support is a perfect matching) leaves
    the components' offsets to the solver's drifted potentials. The shifts keep
    ``u_i + v_j`` on every arc, and, when each component carries as much mass
    out as in (the support of a plan on the marginals), the dual value. The
    constraints ``d_k - d_l <= C_ij - u_i - v_j`` (``i`` in ``k``, ``j`` in
    ``l``) are difference constraints: ``d`` is a shortest-path distance from
    a virtual source, found by Bellman-Ford sweeps over the pairs of least reduced cost of each row and column
    (:func:`~otbench.transport.certificate.reduced_cost_violations`,
    :data:`NEAR_PAIRS` of each, accumulated over the rounds). Stops when every pair is feasible, when a round no longer halves the worst
    violation (what is left is rounding), or after :data:`BALANCE_ROUNDS` rounds; whatever comes out,
    the certificate makes it feasible. ``label``: :func:`components` of the arcs, if already known.

    ``arcs = (i, j)``: pairs that hold the near ones (e.g. a shortlist solver's arcs). The first round's
    constraints are then these pairs, found without an all-pairs pass, and each round's pass adds only the
    violated pairs (:data:`NEAR_PAIRS` of each row and column): a pass that selects the nearest pairs of every
    row and column costs several times one that keeps only the violated ones (at 10^5 x 10^5 points, most of
    the solve).
    """
    from . import certificate
    from .arcs import sorted_unique

    n = problem.n
    label = components(n, problem.m, rows, cols) if label is None else label
    u, v = np.array(u, float), np.array(v, float)
    if label.max() == 0:
        return u, v
    arc_i, arc_j, last = np.empty(0, np.int64), np.empty(0, np.int64), None
    if arcs is not None:
        keys = sorted_unique(np.asarray(arcs[0], np.int64) * problem.m + np.asarray(arcs[1], np.int64))
        arc_i, arc_j = np.divmod(keys, problem.m)
        u, v = _shift(problem, label, arc_i, arc_j, u, v)
    # the 20 pairs of least reduced cost of every row and column: the violated ones and those a shift may
    # violate next (with arcs: the violated ones only)
    tol = -math.inf if arcs is None else 0.0
    for _ in range(BALANCE_ROUNDS):
        vr, vc, worst = certificate.reduced_cost_violations(problem, u, v, tol, per_row=NEAR_PAIRS)
        if worst >= 0 or len(vr) == 0 or (last is not None and worst >= last / 2):  # feasible, or rounding left
            break
        last = worst
        keys = sorted_unique(np.concatenate([arc_i * problem.m + arc_j, vr * problem.m + vc]))
        arc_i, arc_j = np.divmod(keys, problem.m)
        u, v = _shift(problem, label, arc_i, arc_j, u, v)
    return u, v


def _shift(problem: TransportProblem, label, arc_i, arc_j, u, v) -> tuple[np.ndarray, np.ndarray]:
    """One round of :func:`balance_components`: the components' shifts that make the pairs ``(arc_i, arc_j)``
    between components feasible (difference constraints, :func:`_relax`), applied to ``u`` and ``v``."""
    n = problem.n
    red = problem.pair_cost(arc_i, arc_j) - u[arc_i] - v[arc_j]
    k, ell = label[arc_i], label[n + arc_j]
    between = k != ell
    k, ell, red = k[between], ell[between], red[between]
    d = _relax(np.zeros(label.max() + 1), k, ell, red, BALANCE_SWEEPS)
    return u + d[label[:n]], v - d[label[n:]]


def _relax(d: np.ndarray, k: np.ndarray, ell: np.ndarray, red: np.ndarray, sweeps: int) -> np.ndarray:
    """At most ``sweeps`` Jacobi Bellman-Ford sweeps ``d_k = min(d_k, d_l + red)`` over the constraints from
    ``d`` until a sweep changes nothing; the numba kernel
    (:func:`otbench.transport._kernels.relax_components`, the same bits) where it can be used."""
    from . import _kernels

    kern = _kernels.load()
    if kern is not None:
        d = np.ascontiguousarray(d, dtype=np.float64)
        kern.relax_components(d, np.ascontiguousarray(k, dtype=np.int64), np.ascontiguousarray(ell, dtype=np.int64),
                              np.ascontiguousarray(red, dtype=np.float64), int(sweeps))
        return d
    for _ in range(sweeps):
        new = d.copy()
        np.minimum.at(new, k, d[ell] + red)
        if np.array_equal(new, d):
            break
        d = new
    return d


def plan_potentials(problem: TransportProblem, rows, cols, u0, v0, mass=None,
                    arcs=None) -> tuple[np.ndarray, np.ndarray]:
    """A network simplex's potentials ``(u0, v0)`` made as exact as the costs on its plan's support ``(rows,
    cols)``: :func:`support_potentials`, then :func:`balance_components` (the support's components found once).

    ``mass``: the plan's masses on ``(rows, cols)``. Given, the solver's own potentials are returned at once
    when their certified dual value is already within a quarter of the 1e-9 tolerance of the plan's cost
    (usual for W1, where their drift is a small fraction of W); the rebuild is for the rest.

    Of these and ``(u0, v0)``, the pair whose ``v``, made feasible by c-transforms, has the larger certified dual
    value (:func:`certified_bound`): where the balancing cannot reconcile many components (an assignment
    between clustered clouds, W1: a relative gap of 3.4e-5 against 2.6e-12 from the solver's own), the solver's
    potentials are kept. ``arcs``: near pairs for :func:`balance_components` (its ``arcs``).
    """
    from .certificate import _fsum
    from .result import OPTIMAL_RTOL

    rows, cols = np.asarray(rows, np.int64), np.asarray(cols, np.int64)
    own = certified_bound(problem, v0)
    if mass is not None:
        cost = _fsum(np.asarray(mass, float) * problem.pair_cost(rows, cols))
        if own >= cost - 0.25 * OPTIMAL_RTOL * abs(cost):
            return np.asarray(u0, float), np.asarray(v0, float)
    label = components(problem.n, problem.m, rows, cols)
    u, v = support_potentials(problem, rows, cols, u0, v0, label)
    u, v = balance_components(problem, rows, cols, u, v, label, arcs)
    return (u, v) if certified_bound(problem, v) >= own else (u0, v0)


def certified_bound(problem: TransportProblem, v) -> float:
    """The certified dual value of ``v`` made exactly feasible by c-transforms (``-inf`` where ``v`` is missing
    or not finite on a point with mass)."""
    from .certificate import dual_value, feasible_potentials

    if v is None or not np.all(np.isfinite(np.asarray(v, float)[problem.b > 0])):
        return -math.inf
    return dual_value(problem, *feasible_potentials(problem, v=np.asarray(v, float)))
