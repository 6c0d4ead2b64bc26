"""Shortlists of arcs for the sparse exact solvers: the first arcs of a shortlist, and set operations on arc keys.

An arc ``(i, j)`` is the key ``i * m + j``; shortlists are sorted arrays of distinct keys. The sparse exact
solvers (``emd-shortlist``, ``lemon-shortlist``) start from :func:`initial_arcs` and grow by the arcs that
the all-pairs dual check (:func:`otbench.transport.certificate.reduced_cost_violations`) finds violated. These
only choose arcs to start from: the values come from the certificate.
"""

from __future__ import annotations

import numpy as np

from .certificate import northwest_corner
from .coarse import multiscale_arcs
from .problem import TransportProblem

__all__ = ["sorted_unique", "knn_arcs", "initial_arcs", "base_arcs", "absent", "sparse_emd", "simplex_on_arcs", "warm_sparse_entry"]


def sorted_unique(keys: np.ndarray) -> np.ndarray:
    """``np.unique`` of integer keys by one sort (numpy 2.4's hash-based ``unique`` measured 70x slower here)."""
    s = np.sort(keys)
    return s[np.concatenate([[True], s[1:] != s[:-1]])] if len(s) else s


def knn_arcs(src: np.ndarray, dst: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """For every point of ``src``, its ``k`` nearest points of ``dst``: ``(src index, dst index)``."""
    from scipy.spatial import cKDTree

    k = min(k, len(dst))
    _, idx = cKDTree(dst).query(src, k=k)
    idx = np.asarray(idx, dtype=np.int64).reshape(len(src), k)
    return np.repeat(np.arange(len(src), dtype=np.int64), k), idx.ravel()


def _heavy(mass: np.ndarray, nn_mass: np.ndarray, limit: int) -> np.ndarray:
    """Points whose mass exceeds what their k nearest partners hold, heaviest first, at most ``limit``."""
    idx = np.flatnonzero(mass > nn_mass)
    return idx[np.argsort(-mass[idx], kind="stable")][:limit]


def initial_arcs(p: TransportProblem, k: int, max_full: int, plan_init=None, cells: int = 0) -> np.ndarray:
    """Arc keys ``i * m + j`` of the first shortlist.

    kNN from both sides, the full rows (columns) of the heavy points, a
    north-west-corner plan along ``x`` (so that the shortlist always holds a
    feasible plan) and the support of ``plan_init`` if given. With
    ``cells > 0`` the kNN arcs are replaced by :func:`multiscale_arcs` (at most
    ``max_full`` of them); the heavy points are still found from their kNN.
    """
    n, m = p.n, p.m
    ri, rj = knn_arcs(p.x, p.y, k)
    cj, ci = knn_arcs(p.y, p.x, k)
    keys = [multiscale_arcs(p, cells, max_full)] if cells > 0 else [ri * m + rj, ci * m + cj]
    nn_row = np.bincount(ri, p.b[rj], minlength=n)
    nn_col = np.bincount(cj, p.a[ci], minlength=m)
    for i in _heavy(p.a, nn_row, max(0, max_full // max(m, 1))):
        keys.append(i * m + np.arange(m, dtype=np.int64))
    for j in _heavy(p.b, nn_col, max(0, max_full // max(n, 1))):
        keys.append(np.arange(n, dtype=np.int64) * m + j)
    return sorted_unique(np.concatenate(keys + base_arcs(p, plan_init)))


def base_arcs(p: TransportProblem, plan_init=None, masses=None) -> list[np.ndarray]:
    """Arcs every first shortlist holds: a north-west-corner plan along ``x`` (feasibility) and ``plan_init``'s
    support. ``masses = (a, b)``: the plan of these masses instead of the problem's (a solver that rounds the
    masses, e.g. to integers, needs a plan that is feasible for what it solves)."""
    m = p.m
    a, b = (p.a, p.b) if masses is None else masses
    oi = np.argsort(p.x[:, 0], kind="stable")
    oj = np.argsort(p.y[:, 0], kind="stable")
    wi, wj, _ = northwest_corner(a[oi], b[oj])
    keys = [oi[wi] * m + oj[wj]]
    if plan_init is not None:
        keys.append(np.asarray(plan_init[0], np.int64) * m + np.asarray(plan_init[1], np.int64))
    return keys


def absent(keys: np.ndarray, candidates: np.ndarray) -> np.ndarray:
    """The sorted distinct ``candidates`` not in ``keys`` (sorted and distinct): a binary search, no re-sort
    of ``keys`` (``np.setdiff1d`` sorts both sides every round)."""
    if len(keys) == 0:
        return sorted_unique(candidates)
    at = np.minimum(np.searchsorted(keys, candidates), len(keys) - 1)
    return sorted_unique(candidates[keys[at] != candidates])


def sparse_emd(p: TransportProblem, keys: np.ndarray, max_iter: int, warm=None):
    """``ot.emd`` on the arcs ``keys`` (a ``scipy.sparse`` cost); with ``warm = (u, v)`` POT's sparse network
    simplex starts from a spanning tree of the arcs of smallest reduced cost under ``(u, v)`` (POT's
    ``alpha_init``/``beta_init``, which ``ot.emd`` does not pass on for a sparse cost in POT 0.9.7)."""
    import scipy.sparse as sp

    emd_c_sparse, check_result = warm_sparse_entry() if warm is not None else (None, None)
    if emd_c_sparse is None:
        import ot

        i, j = np.divmod(keys, p.m)
        C = sp.coo_array((_arc_costs(p, i, j), (i, j)), shape=(p.n, p.m))
        G, log = ot.emd(p.a, p.b, C, numItermax=max_iter, log=True, check_marginals=False, center_dual=False)
        return G, np.asarray(log["u"], float), np.asarray(log["v"], float), log
    fs, ft, fv, c, u, v, code = simplex_on_arcs(p, keys, max_iter, warm)
    G = sp.coo_array((fv, (fs, ft)), shape=(p.n, p.m))
    log = {"cost": c, "u": u, "v": v, "warning": check_result(code), "result_code": code}
    return G, u, v, log


def _arc_costs(p: TransportProblem, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """The arcs' costs, an explicit zero raised to the smallest normal float (a zero would drop the arc)."""
    return np.maximum(p.pair_cost(i, j), np.finfo(float).tiny)


def simplex_on_arcs(p: TransportProblem, keys: np.ndarray, max_iter: int, warm=None):
    """POT's sparse network simplex (``emd_c_sparse``) on the arcs ``keys`` of ``p``, started from
    ``warm = (u, v)`` where this POT takes a dual warm start (cold otherwise, or with ``warm=None``).

    Returns ``(rows, cols, flows, cost, u, v, code)``: the plan's entries in ``p``'s indices, POT's cost,
    potentials and result code (1: optimal). ``b`` is rescaled to ``a``'s total, as ``ot.emd`` does.
    """
    from ot.lp.emd_wrap import emd_c_sparse

    i, j = np.divmod(keys, p.m)
    b = p.b * (p.a.sum() / p.b.sum())  # as ot.emd rescales
    args = (p.a, b, i.astype(np.uint64), j.astype(np.uint64), _arc_costs(p, i, j), max_iter)
    if warm is not None and warm_sparse_entry()[0] is not None:
        args += tuple(np.ascontiguousarray(w, dtype=np.float64) for w in warm)
    fs, ft, fv, c, u, v, code = emd_c_sparse(*args)
    return (np.asarray(fs, np.int64), np.asarray(ft, np.int64), np.asarray(fv, np.float64), c,
            np.asarray(u, np.float64), np.asarray(v, np.float64), int(code))


def warm_sparse_entry():
    """POT's sparse network simplex with a dual warm start, ``(emd_c_sparse, check_result)``, or
    ``(None, None)`` where this POT's ``emd_c_sparse`` takes no ``alpha_init``/``beta_init``."""
    try:
        from ot.lp.emd_wrap import check_result, emd_c_sparse
    except ImportError:
        return None, None
    return (emd_c_sparse, check_result) if "alpha_init" in (emd_c_sparse.__doc__ or "") else (None, None)
