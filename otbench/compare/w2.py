"""Exact, certified W2 for the comparison: a call of the transport layer with the squared Euclidean cost.

The dense network simplex (``ot.emd2`` on the full ``n x m`` squared-distance
matrix) took 27-86 s for one W2 of a full-size trajectory measure (3600-8900
points against 1600 samples) on this machine. :func:`w2_shortlist` instead
solves ``TransportProblem(..., cost="sqeuclidean")`` with the transport layer's
shortlist solver (``emd-shortlist``, ``solvers/transport/shortlist.py``): its
first shortlist holds the arcs of an exact squared-cost plan between both
measures binned on coarse grids (``init = "multiscale"``,
:func:`otbench.transport.coarse.multiscale_arcs` with the problem's power 2) or
else each point's ``k`` nearest partners from both sides (``cells = 0``), its
all-pairs dual check adds the violated arcs until none is left, and the
certificate of :mod:`otbench.transport.certificate` (c-transforms of the squared
cost, the plan's cost) proves the interval on W2². The answer is that solve's
:class:`~otbench.transport.result.TransportResult` (``quantity == "W2^2"``;
``distance`` is W2).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError

__all__ = ["w2_shortlist"]


def _check(x, a, y, b, cells):
    if x.ndim != 2 or y.ndim != 2 or x.shape[1] != 2 or y.shape[1] != 2 or len(a) != len(x) or len(b) != len(y):
        raise InputError("x, y must be (n, 2), (m, 2) with masses a (n,), b (m,)")
    if not (np.all(a > 0) and np.all(b > 0)):
        raise InputError("masses a and b must be > 0")
    if cells is not None and (isinstance(cells, bool) or not isinstance(cells, (int, np.integer))
                              or not 0 <= cells <= 10_000):
        raise InputError(f"cells must be None (automatic) or an integer in [0, 10000], got {cells!r}")


def w2_shortlist(x: np.ndarray, a: np.ndarray, y: np.ndarray, b: np.ndarray, *, k: int = 20,
                 add_per_row: int = 20, max_rounds: int = 100, rtol: float = 1e-9, arcs_init=None,
                 cells: int | None = None):
    """Exact, certified W2 between ``Σ a_i δ_{x_i}`` and ``Σ b_j δ_{y_j}`` (positive masses, equal totals).

    ``cells``: the first shortlist holds the arcs of the exact squared-cost plan between both measures
    binned on grids of about ``cells`` occupied cells (``None``: a third of the smaller side, at most
    2000); ``0``: each point's ``k`` nearest partners from both sides instead.
    ``arcs_init``: ``(rows, cols)`` of extra arcs for the first shortlist (e.g. the support of the W1
    plan of the same measures). Both change the work, never the certified value.

    Returns
    -------
    TransportResult
        ``quantity == "W2^2"``: ``lower <= W2² <= upper``; ``distance`` is W2 (``sqrt(value)``) and
        ``distance_interval`` its certified interval; ``info["rounds"]`` and ``info["arcs"]`` the
        shortlist's sparse solves and last size.

    Raises
    ------
    RuntimeError
        When the certificate does not close to ``rtol`` (relative) within ``max_rounds``.
    """
    import scipy.sparse as sp

    from ..transport import TransportProblem, solve

    x, y = np.asarray(x, np.float64), np.asarray(y, np.float64)
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    _check(x, a, y, b, cells)
    problem = TransportProblem(x, a, y, b, cost="sqeuclidean")
    plan_init = None
    if arcs_init is not None:
        r, c = np.asarray(arcs_init[0], np.int64), np.asarray(arcs_init[1], np.int64)
        plan_init = sp.coo_array((np.ones(len(r)), (r, c)), shape=(problem.n, problem.m))
    coarse = cells is None or cells > 0
    result = solve(problem, "emd-shortlist", k=k, add_per_row=add_per_row, max_rounds=max_rounds,
                   init="multiscale" if coarse else "knn", cells=cells if coarse else None, plan_init=plan_init,
                   keep_plan=False)
    if not result.upper - result.lower <= rtol * abs(result.upper):
        raise RuntimeError(f"W2 not certified after {result.info.get('rounds')} round(s): gap "
                           f"{result.upper - result.lower:.3e} of {result.upper:.3e} ({result.message})")
    return result
