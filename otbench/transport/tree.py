"""Potentials recomputed from a plan's support: ``u_i + v_j = C_ij`` on a spanning forest of it.

A network simplex keeps its potentials by adding a shift to a subtree at
every pivot, so after many pivots they carry the rounding of all of them:
POT's ``ot.emd`` on the 32² DOTmark WhiteNoise pair with the squared cost
returns potentials whose reduced costs on its own basis arcs are off by up
to ``9e-12`` (cost scale 1), while ``W2² / cost_scale`` is ``3.7e-4``; made
feasible by c-transforms they lose ``1.8e-9`` of W (relative), and the
certified interval does not close to 1e-9 although the basis is optimal
(``results/transport/dotmark_real_w2fix.txt``). Solving ``u_i + v_j = C_ij``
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

import numpy as np

from .problem import TransportProblem, pair_costs

__all__ = ["support_potentials"]


def _forest(n_nodes: int, a: np.ndarray, b: np.ndarray):
    """BFS order and predecessors of a spanning forest of the graph with edges ``a_k -- b_k``.

    A virtual node ``n_nodes`` is joined to every node, so one search from it
    covers every component; its children are the components' roots (the
    first node of each in index order).
    """
    import scipy.sparse as sp
    from scipy.sparse.csgraph import breadth_first_order, connected_components

    g = sp.coo_array((np.ones(len(a)), (a, b)), shape=(n_nodes, n_nodes)).tocsr()
    _, label = connected_components(g, directed=False)
    roots = np.unique(label, return_index=True)[1]
    top = np.full(len(roots), n_nodes)
    g = sp.coo_array((np.ones(len(a) + len(roots)), (np.concatenate([a, top]), np.concatenate([b, roots]))),
                     shape=(n_nodes + 1, n_nodes + 1)).tocsr()
    order, pred = breadth_first_order(g, n_nodes, directed=False)
    return order[1:], pred


def support_potentials(problem: TransportProblem, rows, cols, u0, v0) -> tuple[np.ndarray, np.ndarray]:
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

    Returns
    -------
    u, v : arrays of shape (n,) and (m,)
    """
    n, m = problem.n, problem.m
    rows, cols = np.asarray(rows, np.int64), np.asarray(cols, np.int64)
    pot = np.concatenate([np.zeros(n) if u0 is None else np.asarray(u0, float),
                          np.zeros(m) if v0 is None else np.asarray(v0, float)])
    pot[~np.isfinite(pot)] = 0.0
    order, pred = _forest(n + m, rows, cols + n)
    parent = pred[order]
    inner = parent != n + m  # the roots keep their potential
    node, par = order[inner], parent[inner]
    i, j = np.where(node < n, node, par), np.where(node < n, par, node) - n
    cost = pair_costs(problem.x[i, 0] - problem.y[j, 0], problem.x[i, 1] - problem.y[j, 1], problem.power)
    vals = pot.tolist()
    for k, q, c in zip(node.tolist(), par.tolist(), cost.tolist()):  # BFS order: the parent is set first
        vals[k] = c - vals[q]
    out = np.array(vals)
    if not np.all(np.isfinite(out)):  # (cannot happen within the problem's limits; keep the solver's then)
        return pot[:n].copy(), pot[n:].copy()
    return out[:n], out[n:]

