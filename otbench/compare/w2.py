"""Exact W2 on a sparse shortlist of arcs, certified by feasible duals over all pairs.

The dense network simplex (``ot.emd2`` on the full ``n x m`` squared-distance
matrix) took 27-86 s for one W2 of a full-size trajectory measure (3600-8900
points against 1600 samples) on this machine. Here, as in the W1 shortlist
solver (``solvers/transport/shortlist.py``), ``ot.emd`` runs on a sparse set of
arcs (by default the arcs of an exact squared-cost plan between both measures
binned on coarse grids, :func:`otbench.transport.coarse.multiscale_arcs` with
``power = 2``, or else each point's ``k`` nearest partners from both sides; and
a north-west-corner plan, so that a feasible plan is always there), every reduced cost
``|x_i - y_j|^2 - u_i - v_j`` over all pairs is checked, the violated arcs join
the shortlist, and this repeats until none is left. The answer is then
certified: ``v`` made feasible by c-transforms gives a lower bound (weak
duality), the plan (rounded onto the marginals) an upper bound, and the value is
returned only when they agree to ``rtol`` relative.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..transport.problem import cost_between, pair_costs

__all__ = ["W2Result", "w2_shortlist"]

#: Rows per block of the all-pairs checks (block = rows x m float64).
BLOCK_ROWS = 1024


@dataclass(frozen=True)
class W2Result:
    """A certified W2: ``sqrt(lower) <= W2 <= sqrt(upper)`` (squared costs in domain units²).

    Attributes
    ----------
    value : float
        ``W2 = sqrt(upper)``, the transport cost of the (feasible) plan found.
    lower, upper : float
        The certified bounds on the optimal squared cost ``min_π Σ π_ij |x_i - y_j|²``.
    rounds : int
        Shortlist rounds (sparse network-simplex solves).
    arcs : int
        Arcs in the last shortlist.
    """

    value: float
    lower: float
    upper: float
    rounds: int
    arcs: int


def _knn_keys(src, dst, k, m, flip):
    from scipy.spatial import cKDTree

    k = min(k, len(dst))
    _, idx = cKDTree(dst).query(src, k=k)
    idx = np.asarray(idx, np.int64).reshape(len(src), k)
    i = np.repeat(np.arange(len(src), dtype=np.int64), k)
    return (idx.ravel() * m + i) if flip else (i * m + idx.ravel())


def _unique(keys):
    s = np.sort(keys)
    return s[np.concatenate([[True], s[1:] != s[:-1]])] if len(s) else s


#: Largest automatic coarse grid (``cells = None``), as in the W1 shortlist solver's ``init = "multiscale"``.
AUTO_CELLS = 2000
#: Most arcs the coarse plan may add to the first shortlist.
MAX_COARSE_ARCS = 20_000_000


def _initial_keys(x, a, y, b, k, extra=None, cells=0):
    """The first shortlist: the coarse plan's arcs (``cells > 0``) or the kNN arcs, a north-west-corner
    plan along ``x`` (feasibility) and ``extra``."""
    from ..transport.certificate import northwest_corner
    from ..transport.coarse import multiscale_arcs
    from ..transport.problem import TransportProblem

    m = len(y)
    oi, oj = np.argsort(x[:, 0], kind="stable"), np.argsort(y[:, 0], kind="stable")
    wi, wj, _ = northwest_corner(a[oi], b[oj])
    if cells > 0:
        parts = [multiscale_arcs(TransportProblem(x, a, y, b), cells, MAX_COARSE_ARCS, power=2)]
    else:
        parts = [_knn_keys(x, y, k, m, False), _knn_keys(y, x, k, m, True)]
    parts.append(oi[wi] * m + oj[wj])
    if extra is not None:
        parts.append(np.asarray(extra[0], np.int64) * m + np.asarray(extra[1], np.int64))
    return _unique(np.concatenate(parts))


def _violations(x, y, u, v, tol, per_row):
    """Keys of the ``per_row`` most violated arcs of each row (reduced cost below ``-tol``), all pairs."""
    m, out = len(y), []
    for s in range(0, len(x), BLOCK_ROWS):
        R = cost_between(x[s:s + BLOCK_ROWS], y, 2) - u[s:s + BLOCK_ROWS, None] - v[None, :]
        r, c = np.nonzero(R < -tol)
        if len(r) == 0:
            continue
        order = np.lexsort((R[r, c], r))  # by row, most violated first
        r, c = r[order], c[order]
        rank = np.arange(len(r)) - np.searchsorted(r, r, side="left")
        keep = rank < per_row
        out.append((r[keep] + s) * m + c[keep])
    return np.concatenate(out) if out else np.empty(0, np.int64)


def _certified(x, a, y, b, G, v, scale):
    """``(lower, upper)`` on the squared-cost optimum of the measures as given, proven in floating point
    (:func:`otbench.transport.certificate.certify` with ``power = 2``): ``G`` and ``v`` of the normalized
    problem (coordinates / ``scale``, total 1) scaled back."""
    from ..transport.certificate import certify
    from ..transport.problem import TransportProblem

    problem = TransportProblem(x, a, y, b)
    cert = certify(problem, G * problem.total, (None, np.asarray(v, float) * (scale * scale)), power=2)
    return cert.lower, cert.upper


def w2_shortlist(x: np.ndarray, a: np.ndarray, y: np.ndarray, b: np.ndarray, *, k: int = 20,
                 add_per_row: int = 20, max_rounds: int = 100, rtol: float = 1e-9, arcs_init=None,
                 cells: int | None = None) -> W2Result:
    """Exact, certified W2 between ``Σ a_i δ_{x_i}`` and ``Σ b_j δ_{y_j}`` (positive masses, equal totals).

    ``cells``: the first shortlist holds the arcs of the exact squared-cost plan between both measures
    binned on grids of about ``cells`` occupied cells (``None``: a third of the smaller side, at most
    :data:`AUTO_CELLS`); ``0``: each point's ``k`` nearest partners from both sides instead.
    ``arcs_init``: ``(rows, cols)`` of extra arcs for the first shortlist (e.g. the support of the W1
    plan of the same measures). Both change the work, never the certified value.

    Raises
    ------
    RuntimeError
        When the certificate does not close to ``rtol`` (relative) within ``max_rounds``.
    """
    import ot
    import scipy.sparse as sp

    x, y = np.asarray(x, np.float64), np.asarray(y, np.float64)
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    if x.ndim != 2 or y.ndim != 2 or x.shape[1] != 2 or y.shape[1] != 2 or len(a) != len(x) or len(b) != len(y):
        raise InputError("x, y must be (n, 2), (m, 2) with masses a (n,), b (m,)")
    if not (np.all(a > 0) and np.all(b > 0)):
        raise InputError("masses a and b must be > 0")
    if cells is not None and (isinstance(cells, bool) or not isinstance(cells, (int, np.integer))
                              or not 0 <= cells <= 10_000):
        raise InputError(f"cells must be None (automatic) or an integer in [0, 10000], got {cells!r}")
    cells = max(1, min(AUTO_CELLS, min(len(x), len(y)) // 3)) if cells is None else int(cells)
    scale = float(np.ptp(np.concatenate([x, y]), axis=0).max()) or 1.0
    xs, ys, an, bn = x / scale, y / scale, a / a.sum(), b / b.sum()  # the simplex's tolerances are absolute
    m, keys, rounds = len(ys), _initial_keys(xs, an, ys, bn, k, arcs_init, cells), 0
    while True:
        rounds += 1
        i, j = np.divmod(keys, m)
        cost = np.maximum(pair_costs(xs[i, 0] - ys[j, 0], xs[i, 1] - ys[j, 1], 2), np.finfo(float).tiny)
        G, log = ot.emd(an, bn, sp.coo_array((cost, (i, j)), shape=(len(xs), m)), numItermax=1_000_000_000,
                        log=True, check_marginals=False, center_dual=False)
        if log.get("warning") is not None:
            raise RuntimeError(f"W2 shortlist: network simplex stopped: {log['warning']}")
        u, v = np.asarray(log["u"], float), np.asarray(log["v"], float)
        new = np.setdiff1d(_unique(_violations(xs, ys, u, v, 1e-12, add_per_row)), keys, assume_unique=True)
        if len(new) == 0 or rounds >= max_rounds:
            break
        keys = _unique(np.concatenate([keys, new]))
    lower, upper = _certified(x, a, y, b, G, v, scale)
    if not upper - lower <= rtol * abs(upper):
        raise RuntimeError(f"W2 not certified after {rounds} round(s): gap {upper - lower:.3e} of {upper:.3e}")
    return W2Result(value=math.sqrt(max(upper, 0.0)), lower=lower, upper=upper, rounds=rounds, arcs=int(len(keys)))
