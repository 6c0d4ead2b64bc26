"""Certificates for transport answers: ``lower <= W <= upper``, proven in floating point.

W is the real number of :class:`~otbench.transport.problem.TransportProblem`:
``W = A * OT(a / A, b / B)`` with ``A``, ``B`` the exact sums of the stored
masses and ``C_ij`` the exact Euclidean distance (``problem.cost ==
"euclidean"``, ``power = 1``: W1) or its square (``"sqeuclidean"``, ``power =
2``: W2²) of the stored coordinates. Every function here reads the power from
the problem (``problem.power``): there is no second argument that could
disagree with it. Both bounds below are theorems about that number, whatever
the floating-point rounding of the computation.

Error analysis (``u = 2**-53``, round to nearest):

0. **No overflow.** Coordinates within ``1e150`` (Euclidean) or ``1e74``
   (squared, :data:`~otbench.transport.problem.COORD_LIMITS`) make every
   cost ``< 3e150`` resp. ``< 8e148`` (and ``dx * dx < 4e300``); masses
   within ``1e150`` make every product of a mass and a cost ``< 3e300``
   resp. ``< 8e298``. The centred potentials from c-transforms stay within
   a few largest costs of each other, so the products of masses and
   potentials in point 3, and the sums of up to ``1e7`` of them, stay finite.
1. **Costs.** With ``dx = fl(x_0 - y_0)`` (relative error ``<= u``; exact
   when subnormal), the computed square ``s = fl(fl(dx^2) + fl(dy^2))`` is
   within ``4.01 u`` relative of the exact ``(x_0 - y_0)^2 + (x_1 - y_1)^2``
   and the distance ``c = fl(sqrt(s))`` within ``3.01 u``
   (:func:`~otbench.transport.problem.pair_costs`), except where a square
   underflows: it then errs by at most ``2**-1075`` absolute, so ``s`` by
   ``2**-1074`` and ``c`` by less than ``2**-536``. With the absolute margin
   ``t = 2**-500`` (power 1) or ``2**-1060`` (power 2,
   :data:`~otbench.transport.problem.TINY_COSTS`),
   ``c_lo = fl(fl(c - fl(c * 2**-49)) - t)`` (``0`` when ``c == 0``: then
   ``C >= 0``) is ``<= C``, and ``c_hi = c + c * 2**-49`` (plus ``t`` when
   ``c < 2**-400`` and the points differ) is ``>= C``: ``2**-49 = 16 u``
   covers the ``4.01 u`` and the margin's own rounding.
2. **c-transforms** (:func:`c_transform_rows`, :func:`c_transform_cols`). Each
   difference ``r = fl(c_lo - v_j)`` is within ``u |r|`` of the exact one, so
   ``fl(r - fl(|r| * 2**-51)) <= c_lo - v_j <= C_ij - v_j`` (a subnormal
   result is exact). ``u_i`` is the minimum of these over ``j``, so
   ``u_i + v_j <= C_ij`` holds *exactly* for every pair.
3. **Dual value** (:func:`dual_value`). For exactly feasible ``(u, v)``, weak
   duality gives ``W >= sum_i a_i u_i + (A / B) sum_j b_j v_j`` over the
   points with mass. Each product is split exactly (Dekker's two-product),
   the parts summed by ``math.fsum`` (correctly rounded), the ``(A - B) / B``
   term bounded with ``A - B`` from ``fsum`` as well, and the result rounded
   down in exact rational arithmetic. Products that underflow add
   ``2**-1070`` each to the margin. The potentials are centred first (their
   ``b``-weighted mean moved to 0): the value is shift-invariant in exact
   arithmetic, and the rounding is relative to the potentials' size.
   Every cost is ``>= 0``, so ``W >= 0`` too: the lower bound is the larger
   of the two (a plan of cost exactly 0 then certifies ``W = 0``).
4. **Plan cost** (:func:`upper_bound`). For any plan ``pi >= 0`` with row and
   column sums ``r``, ``s`` (exact sums of its entries), a feasible plan for
   ``(a, b A / B)`` costs at most ``sum pi_ij C_ij + D (2 |r - a|_1 + 2 |s -
   b|_1 + 2 |A - B|)``, ``D`` the largest cost between points with mass
   (scale rows down to ``a``, columns down to ``b A / B``, route the
   deficits at cost ``<= D`` each). The sums are bounded from their
   computed values: ``fsum`` (correctly rounded) of products of ``c_hi``
   rounded up by ``(1 + 4u)``; ``bincount``'s row sums within ``(k_i - 1) u``
   (relative, times 1.02) of exact, ``k_i`` the row's entries (a single entry
   is exact; additions are exact where the result is subnormal, so no
   underflow term). A plan exactly on the marginals adds nothing.
5. **Zero masses.** The c-transforms between points with mass run first;
   the potentials of points of zero mass are then their c-transforms against
   those (columns against the rows with mass, rows against every column), so
   every pair is feasible and far points of zero mass cannot pollute the
   others by cancellation.

Nothing above depends on where the potentials come from: the exact solvers
re-solve POT's on the plan's support first
(:mod:`otbench.transport.tree`: POT's drift with its pivots, and a W2² far
below the cost scale shows it), but the bound is proven here for any.

A plan whose marginals are off (entropic solvers) is first rounded onto them
(Altschuler, Weed & Rigollet 2017, Algorithm 2): rows scaled down to ``a``,
columns down to ``b``, the leftover mass routed by a rank-one plan (or, when
its support would be large, by a north-west-corner plan of the leftovers: also
feasible, and sparse). The bound of 4 holds for the rounded plan as for any.

The tests (``tests/transport/test_adversarial.py``) check both bounds against
an exact rational LP on adversarial instances: far zero masses, near
duplicates, huge potential offsets, totals apart by one ulp, mixed scales.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from ..errors import InputError
from .problem import COST_MARGIN, DIFF_MARGIN, TINY_COSTS, TransportProblem, pair_costs

__all__ = [
    "Certificate",
    "awr_completion",
    "certify",
    "c_transform_rows",
    "c_transform_cols",
    "feasible_potentials",
    "dual_value",
    "upper_bound",
    "plan_cost",
    "as_coo_parts",
    "round_to_marginals",
    "northwest_corner",
    "reduced_cost_violations",
]

#: Bytes of one temporary block of costs (rows x m float64).
CHUNK_BYTES = 32 * 2**20
#: Largest support of the rank-one AWR correction that is materialised.
RANK_ONE_LIMIT = 100_000
#: Unit roundoff of float64.
UNIT = 2.0**-53
#: Products below this in magnitude may have lost their exact split to underflow.
_UNDERFLOW = 2.0**-960


def _row_chunks(problem: TransportProblem, chunk_bytes: int = CHUNK_BYTES):
    step = max(1, int(chunk_bytes // (8 * problem.m)))
    for start in range(0, problem.n, step):
        yield slice(start, min(problem.n, start + step))


def _kern():
    from . import _kernels

    return _kernels.load()


def _fsum(values: np.ndarray) -> float:
    """``math.fsum(values)``, the correctly rounded sum: the compiled kernel's where it can decide (the
    same algorithm, the same float), ``math.fsum`` itself otherwise (a summand not finite, an overflow)."""
    values = np.ascontiguousarray(values, dtype=np.float64)
    kern = _kern()
    if kern is not None:
        total, ok = kern.exact_sum(values)
        if ok:
            return total
    return math.fsum(values.tolist())


def _costs_down(xs: np.ndarray, y: np.ndarray, power: int) -> np.ndarray:
    """Lower bounds ``c_lo <= C_ij`` of the block ``xs x y`` (error analysis, point 1)."""
    c = pair_costs(xs[:, None, 0] - y[None, :, 0], xs[:, None, 1] - y[None, :, 1], power)
    pos = c > 0
    c -= c * COST_MARGIN
    np.subtract(c, TINY_COSTS[power], out=c, where=pos)
    return c


def _minus_down(c: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``c - w`` rounded so that it is ``<=`` the exact difference (point 2), in place on ``c``."""
    c -= w
    c -= np.abs(c) * DIFF_MARGIN
    return c


def _transform_rows(x, y, v, power):
    """``u_i = min_j down(c_lo_ij - v_j)`` over ``x x y`` (numba kernel, else numpy in row chunks)."""
    u = np.empty(len(x))
    if len(x) == 0:
        return u
    if len(y) == 0:
        u[:] = np.inf
        return u
    k = _kern()
    v = np.ascontiguousarray(v, dtype=np.float64)
    if k is not None:
        k.row_ctransform(np.ascontiguousarray(x), np.ascontiguousarray(y), v, u, power)
        return u
    step = max(1, int(CHUNK_BYTES // (8 * len(y))))
    for s in range(0, len(x), step):
        u[s:s + step] = _minus_down(_costs_down(x[s:s + step], y, power), v[None, :]).min(axis=1)
    return u


def _transform_cols(x, y, u, power):
    """``v_j = min_i down(c_lo_ij - u_i)`` over ``x x y``."""
    v = np.full(len(y), np.inf)
    if len(x) == 0 or len(y) == 0:
        return v
    k = _kern()
    u = np.ascontiguousarray(u, dtype=np.float64)
    if k is not None:
        k.col_ctransform(np.ascontiguousarray(x), np.ascontiguousarray(y), u, v, power)
        return v
    step = max(1, int(CHUNK_BYTES // (8 * len(y))))
    for s in range(0, len(x), step):
        np.minimum(v, _minus_down(_costs_down(x[s:s + step], y, power), u[s:s + step, None]).min(axis=0), out=v)
    return v


def c_transform_rows(problem: TransportProblem, v: np.ndarray) -> np.ndarray:
    """``u_i = min_j (C_ij - v_j)`` rounded down (``C`` the problem's cost): ``u_i + v_j <= C_ij`` exactly."""
    return _transform_rows(problem.x, problem.y, _check_potential("v", v, problem.m), problem.power)


def c_transform_cols(problem: TransportProblem, u: np.ndarray) -> np.ndarray:
    """``v_j = min_i (C_ij - u_i)`` rounded down (``C`` the problem's cost): ``u_i + v_j <= C_ij`` exactly."""
    return _transform_cols(problem.x, problem.y, _check_potential("u", u, problem.n), problem.power)


def _check_potential(name: str, p: Any, k: int) -> np.ndarray:
    arr = np.asarray(p, dtype=np.float64).reshape(-1)
    if arr.shape != (k,):
        raise InputError(f"potential {name} must have shape ({k},), got {arr.shape}")
    return arr


def _inert(p: np.ndarray, cost_scale: float) -> np.ndarray:
    """Non-finite entries set to ``min(finite) - 2 cost_scale``: low enough to constrain nothing."""
    bad = ~np.isfinite(p)
    if bad.any():
        p = p.copy()
        p[bad] = (p[~bad].min() if (~bad).any() else 0.0) - 2 * cost_scale
    return p


def _centred(p: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``p`` with its ``w``-weighted mean moved to 0 (the dual value is shift-invariant)."""
    return p - _fsum(w * p) / _fsum(w)


def feasible_potentials(problem: TransportProblem, u=None, v=None) -> tuple[np.ndarray, np.ndarray]:
    """Exactly feasible duals (``u_i + v_j <= C_ij`` for every pair) from approximate ones.

    Between the points with mass: from ``v`` (preferred when both are given),
    centred, ``u = v^c`` then ``v = u^c``; from ``u`` alone: ``v = u^c`` then
    ``u = v^c``; from neither: ``v = 0``. Non-finite entries (e.g. ``-inf``
    for points a solver left out) constrain nothing. Then the points of zero
    mass get their c-transforms against those (error analysis, point 5); what
    the caller gave for them is not used.
    """
    I, J = np.flatnonzero(problem.a > 0), np.flatnonzero(problem.b > 0)
    x, y, power = problem.x[I], problem.y[J], problem.power
    if v is None and u is not None:
        uI = _centred(_inert(_check_potential("u", u, problem.n)[I], problem.cost_scale), problem.a[I])
        vJ = _transform_cols(x, y, uI, power)
        uI = _transform_rows(x, y, vJ, power)
    else:
        vJ = np.zeros(len(J)) if v is None else _check_potential("v", v, problem.m)[J]
        vJ = _centred(_inert(vJ, problem.cost_scale), problem.b[J])
        uI = _transform_rows(x, y, vJ, power)
        vJ = _transform_cols(x, y, uI, power)
    uu, vv = np.empty(problem.n), np.empty(problem.m)
    uu[I], vv[J] = uI, vJ
    Zc = np.flatnonzero(problem.b <= 0)
    if len(Zc):
        vv[Zc] = _transform_cols(x, problem.y[Zc], uI, power)
    Zr = np.flatnonzero(problem.a <= 0)
    if len(Zr):
        uu[Zr] = _transform_rows(problem.x[Zr], problem.y, vv, power)
    return uu, vv


def _two_products(w: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """``w * p`` as exact ``hi + lo`` parts (Dekker), and how many products may have underflowed."""
    hi = w * p
    split = 134217729.0  # 2**27 + 1
    cw, cp = split * w, split * p
    wh, ph = cw - (cw - w), cp - (cp - p)
    wl, pl = w - wh, p - ph
    lo = ((wh * ph - hi) + wh * pl + wl * ph) + wl * pl
    risky = int(np.count_nonzero((np.abs(hi) < _UNDERFLOW) & (w != 0) & (p != 0)))
    return hi, lo, risky


def _down(q: Fraction) -> float:
    """The largest float ``<= q``."""
    f = float(q)
    return math.nextafter(f, -math.inf) if Fraction(f) > q else f


def _up(q: Fraction) -> float:
    """The smallest float ``>= q``."""
    f = float(q)
    return math.nextafter(f, math.inf) if Fraction(f) < q else f


def dual_value(problem: TransportProblem, u: np.ndarray, v: np.ndarray) -> float:
    """A float ``<= sum_i a_i u_i + (A / B) sum_j b_j v_j`` (points with mass; error analysis, point 3).

    For exactly feasible ``(u, v)`` (:func:`feasible_potentials`) this is a
    lower bound on W. ``-inf`` when a potential of a point with mass is not finite.
    """
    I, J = problem.a > 0, problem.b > 0
    a, b, uI, vJ = problem.a[I], problem.b[J], np.asarray(u, float)[I], np.asarray(v, float)[J]
    if not (np.all(np.isfinite(uI)) and np.all(np.isfinite(vJ))):
        return -math.inf
    ah, al, ra = _two_products(a, uI)
    bh, bl, rb = _two_products(b, vJ)
    total = Fraction(_fsum(np.concatenate([ah, al, bh, bl])))
    s2 = Fraction(_fsum(np.concatenate([bh, bl])))
    d = Fraction(_fsum(np.concatenate([a, -b])))
    big_b = Fraction(_fsum(b))
    corr = d / big_b * s2
    margin = abs(total) * Fraction(UNIT) + abs(corr) * 8 * Fraction(UNIT) + (abs(d) / big_b * abs(s2) * 2
                                                                             * Fraction(UNIT))
    margin += (ra + rb) * Fraction(2.0**-1070) * (1 + abs(d) / big_b)
    return _down(total + corr - margin)


def as_coo_parts(plan: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(rows, cols, values)`` of a dense array or any scipy.sparse plan, zeros dropped."""
    if hasattr(plan, "tocoo"):
        coo = plan.tocoo()
        r, c, d = np.asarray(coo.row), np.asarray(coo.col), np.asarray(coo.data, dtype=np.float64)
    else:
        dense = np.asarray(plan, dtype=np.float64)
        r, c = np.nonzero(dense)
        d = dense[r, c]
    keep = d != 0
    return r[keep].astype(np.int64), c[keep].astype(np.int64), d[keep]


def _residual_bound(idx: np.ndarray, d: np.ndarray, target: np.ndarray) -> Fraction:
    """An upper bound on ``|sums - target|_1``, ``sums`` the exact sums of ``d`` grouped by ``idx``."""
    k = len(target)
    sums = np.bincount(idx, d, minlength=k)
    counts = np.bincount(idx, minlength=k)
    diff = Fraction(_fsum(np.abs(sums - target))) * (1 + 4 * Fraction(UNIT))
    # bincount adds in order: a sum of c entries >= 0 is within (c - 1) u (1 + 0.01) of their exact total
    # (one entry: exact; a float addition never errs by underflow, its result is exact when subnormal)
    summing = Fraction(_fsum(np.maximum(counts - 1, 0) * sums)) * Fraction(UNIT) * Fraction(102, 100)
    return diff + summing


def _largest_cost(problem: TransportProblem) -> Fraction:
    """An upper bound on every cost between points with mass (the bounding box's diagonal)."""
    both = np.concatenate([problem.x[problem.a > 0], problem.y[problem.b > 0]])
    ext = both.max(axis=0) - both.min(axis=0)
    if not ext.any():  # every point with mass at one place: every such cost is exactly 0
        return Fraction(0)
    c = float(pair_costs(ext[0], ext[1], problem.power))
    return Fraction(c) * (1 + Fraction(COST_MARGIN)) + Fraction(TINY_COSTS[problem.power])


def plan_cost(problem: TransportProblem, plan: Any) -> float:
    """The plan's cost ``sum pi_ij C_ij`` to rounding (a correctly rounded sum of the rounded products: an
    estimate, not a bound; :func:`upper_bound` bounds it)."""
    r, c, d = as_coo_parts(plan)
    return _fsum(d * problem.pair_cost(r, c))


def upper_bound(problem: TransportProblem, plan: Any) -> float:
    """``upper >= W`` for any plan ``>= 0`` (error analysis, point 4); its cost to rounding is :func:`plan_cost`."""
    r, c, d = as_coo_parts(plan)
    dx, dy = problem.x[r, 0] - problem.y[c, 0], problem.x[r, 1] - problem.y[c, 1]
    cost = pair_costs(dx, dy, problem.power)
    hi = cost + cost * COST_MARGIN
    hi[(cost < 2.0**-400) & ((dx != 0) | (dy != 0))] += TINY_COSTS[problem.power]
    prod = d * hi
    risky = int(np.count_nonzero((prod < _UNDERFLOW) & (d > 0) & (hi > 0)))
    bound = Fraction(_fsum(prod)) * (1 + 4 * Fraction(UNIT)) + risky * Fraction(2.0**-1070)
    totals = abs(Fraction(_fsum(np.concatenate([problem.a, -problem.b])))) * (1 + Fraction(UNIT))
    residual = _residual_bound(r, d, problem.a) + _residual_bound(c, d, problem.b) + totals
    if residual != 0:
        bound += 2 * _largest_cost(problem) * residual
    return _up(bound)


def _marginal_sums(problem, r, c, d):
    return np.bincount(r, d, minlength=problem.n), np.bincount(c, d, minlength=problem.m)


def northwest_corner(p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A feasible plan between masses ``p`` and ``q`` (equal totals) by the north-west-corner rule.

    Returns ``(i, j, mass)`` with at most ``len(p) + len(q) - 1`` entries, in index order. Integer masses
    with equal totals stay integers (exact: e.g. a solver's quantised masses).
    """
    P, Q = np.cumsum(p), np.cumsum(q)
    if Q[-1] > 0 and Q[-1] != P[-1]:
        # (the rescaled total must be P's exactly: a last breakpoint one ulp apart would add a piece)
        Q = np.minimum(Q * (P[-1] / Q[-1]), P[-1])
        Q[-1] = P[-1]
    t = np.unique(np.concatenate([P, Q]))
    t0 = np.concatenate([np.zeros(1, t.dtype), t[:-1]])
    mass = t - t0
    # the piece (t0, t] belongs to the first source (target) whose cumulative mass reaches t
    i = np.minimum(np.searchsorted(P, t, side="left"), len(p) - 1)
    j = np.minimum(np.searchsorted(Q, t, side="left"), len(q) - 1)
    keep = mass > 0
    return i[keep].astype(np.int64), j[keep].astype(np.int64), mass[keep]


def awr_completion(problem: TransportProblem, er: np.ndarray, ec: np.ndarray):
    """``(rows, cols, mass)``: a plan carrying the leftovers ``er`` (rows) to ``ec`` (columns), AWR's rank-one, or
    the north-west corner (points sorted by their first coordinate) beyond :data:`RANK_ONE_LIMIT` pairs."""
    I, J = np.flatnonzero(er > 0), np.flatnonzero(ec > 0)
    s = float(ec.sum())
    if len(I) == 0 or len(J) == 0 or s <= 0:
        return np.empty(0, np.int64), np.empty(0, np.int64), np.empty(0)
    if len(I) * len(J) <= RANK_ONE_LIMIT:
        ii, jj = np.repeat(I, len(J)), np.tile(J, len(I))
        return ii, jj, er[ii] * ec[jj] / s
    oi = I[np.argsort(problem.x[I, 0], kind="stable")]
    oj = J[np.argsort(problem.y[J, 0], kind="stable")]
    i, j, mass = northwest_corner(er[oi], ec[oj])
    return oi[i], oj[j], mass


def round_to_marginals(problem: TransportProblem, plan: Any, completion=None):
    """Round a non-negative plan onto the marginals ``(a, b)`` (Altschuler-Weed-Rigollet).

    ``completion(problem, er, ec) -> (rows, cols, mass)``: how the leftovers ``er`` (rows) are carried to the
    deficits ``ec`` (columns) once the plan is scaled down onto the marginals; default AWR's rank-one plan
    (the north-west corner on large ones). Any non-negative completion keeps :func:`upper_bound` a theorem.

    Returns
    -------
    coo : scipy.sparse.coo_array
        The rounded plan: its marginals are ``a`` and ``b`` up to rounding.
    marginal_error : float
        ``||plan 1 - a||_1 + ||plan^T 1 - b||_1`` of the plan as given.
    """
    r, c, d = as_coo_parts(plan)
    if np.any(d < 0) or not np.all(np.isfinite(d)):
        raise InputError("plan must be finite and >= 0")
    rs, cs = _marginal_sums(problem, r, c, d)
    err = float(np.abs(rs - problem.a).sum() + np.abs(cs - problem.b).sum())
    with np.errstate(divide="ignore", invalid="ignore"):
        fx = np.where(rs > problem.a, problem.a / rs, 1.0)
    d = d * fx[r]
    cs = np.bincount(c, d, minlength=problem.m)
    with np.errstate(divide="ignore", invalid="ignore"):
        fy = np.where(cs > problem.b, problem.b / cs, 1.0)
    d = d * fy[c]
    rs, cs = _marginal_sums(problem, r, c, d)
    er, ec = np.maximum(problem.a - rs, 0.0), np.maximum(problem.b - cs, 0.0)
    ci, cj, cm = (completion or awr_completion)(problem, er, ec)
    rows, cols, vals = np.concatenate([r, ci]), np.concatenate([c, cj]), np.concatenate([d, cm])
    return _summed_coo(rows, cols, vals, (problem.n, problem.m)), err


def _summed_coo(rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, shape: tuple[int, int]):
    """The coo array of the entries, duplicates added in the order given, in row-major order: what
    ``coo_array(...).sum_duplicates()`` makes (the same bits), by one stable sort of ``row * m + col``."""
    import scipy.sparse as sp

    if len(vals):
        keys = rows * shape[1] + cols
        order = np.argsort(keys, kind="stable")
        keys = keys[order]
        first = np.empty(len(keys), dtype=bool)
        first[0] = True
        np.not_equal(keys[1:], keys[:-1], out=first[1:])
        starts = np.flatnonzero(first)
        rows, cols, vals = rows[order][starts], cols[order][starts], np.add.reduceat(vals[order], starts)
    coo = sp.coo_array((vals, (rows, cols)), shape=shape)
    coo.has_canonical_format = True
    return coo


@dataclass(frozen=True)
class Certificate:
    """``lower <= W <= upper`` with what proves each side, and the plan's cost to rounding (``cost``)."""

    lower: float
    upper: float
    plan: Any
    potentials: tuple[np.ndarray, np.ndarray] | None
    marginal_error: float
    seconds: float
    cost: float = math.inf


def certify(problem: TransportProblem, plan: Any = None, potentials=None, *, round_plan: bool = True) -> Certificate:
    """Certified bounds from an (approximate) plan and (approximate) potentials.

    Parameters
    ----------
    problem : TransportProblem
    plan : array or scipy.sparse, optional
        Any non-negative plan; rounded onto the marginals first (``round_plan``).
        Without one, ``upper = inf``.
    potentials : (u, v), optional
        Either may be ``None``; made exactly feasible by c-transforms
        (:func:`feasible_potentials`). Without any, ``lower = -inf``.
    round_plan : bool
        Round the plan onto the marginals (the bound holds either way; rounding makes it tight).

    The cost is the problem's (``problem.cost``: W1 or W2²).

    Returns
    -------
    Certificate
        ``lower <= W <= upper`` as theorems in floating point (the module's error analysis).
    """
    import scipy.sparse as sp

    t0 = time.perf_counter()
    lower, upper, cost, pots, coo, err = -math.inf, math.inf, math.inf, None, None, math.nan
    if potentials is not None and (potentials[0] is not None or potentials[1] is not None):
        pots = feasible_potentials(problem, *potentials)
        lower = max(dual_value(problem, *pots), 0.0)  # (every cost is >= 0, so W >= 0)
    if plan is not None:
        if round_plan:
            coo, err = round_to_marginals(problem, plan)
        else:
            r, c, d = as_coo_parts(plan)
            coo, err = sp.coo_array((d, (r, c)), shape=(problem.n, problem.m)), 0.0
        upper, cost = upper_bound(problem, coo), plan_cost(problem, coo)
    return Certificate(lower, upper, coo, pots, err, time.perf_counter() - t0, cost)


def reduced_cost_violations(problem: TransportProblem, u: np.ndarray, v: np.ndarray, tol: float,
                            per_row: int = 0) -> tuple[np.ndarray, np.ndarray, float]:
    """Pairs with ``C_ij - u_i - v_j < -tol``, over all pairs in row chunks.

    Returns ``(rows, cols, most_negative)`` (``most_negative`` is 0 when
    nothing is violated). With ``per_row > 0`` only the ``per_row`` most
    violated pairs of each row and of each column are returned (a pair may
    appear twice); with 0, every violated pair.
    """
    k = _kern()
    if k is not None and per_row > 0:
        return _violations_compiled(k, problem, u, v, tol, per_row)
    out_r, out_c, worst = [], [], 0.0
    col_val = np.full((per_row, problem.m), -float(tol))
    col_idx = np.full((per_row, problem.m), -1, np.int64)
    for rows in _row_chunks(problem):
        block = problem.cost_rows(rows)
        block -= u[rows, None]
        block -= v[None, :]
        worst = min(worst, float(block.min()))
        bad = block < -tol
        if not bad.any():
            continue
        if per_row:
            _top_rows(block, bad, rows.start, per_row, tol, out_r, out_c)
            _top_cols(block, rows.start, col_val, col_idx, tol)
        else:
            rr, cc = np.nonzero(bad)
            out_r.append(rr + rows.start)
            out_c.append(cc)
    kk, cj = np.nonzero(col_idx >= 0)
    out_r.append(col_idx[kk, cj])
    out_c.append(cj)
    return np.concatenate(out_r).astype(np.int64), np.concatenate(out_c).astype(np.int64), min(worst, 0.0)


def _top_rows(block, bad, start, per_row, tol, out_r, out_c):
    hit = np.flatnonzero(bad.any(axis=1))
    sub = block[hit]
    kth = min(per_row, sub.shape[1]) - 1
    idx = np.argpartition(sub, kth, axis=1)[:, : kth + 1]
    rr, kk = np.nonzero(np.take_along_axis(sub, idx, axis=1) < -tol)
    out_r.append(hit[rr] + start)
    out_c.append(idx[rr, kk])


def _top_cols(block, start, col_val, col_idx, tol):
    """Merge this block's most negative entries of each column into the running ``(per_row, m)`` buffers.

    Empty slots hold ``(-tol, -1)``; a kept entry is a violation iff its value is ``< -tol``.
    """
    k = col_val.shape[0]
    kth = min(k, block.shape[0]) - 1
    idx = np.argpartition(block, kth, axis=0)[: kth + 1]
    vals = np.concatenate([col_val, np.take_along_axis(block, idx, axis=0)])
    rows = np.concatenate([col_idx, idx + start])
    keep = np.argsort(vals, axis=0, kind="stable")[:k]
    new_vals = np.take_along_axis(vals, keep, axis=0)
    new_rows = np.take_along_axis(rows, keep, axis=0)
    col_val[:] = new_vals
    col_idx[:] = np.where(new_vals < -tol, new_rows, -1)


def _violations_compiled(k, problem, u, v, tol, per_row):
    u = np.ascontiguousarray(u, dtype=np.float64)
    v = np.ascontiguousarray(v, dtype=np.float64)
    out_r, out_c, worst = [], [], 0.0
    step = max(1, min(problem.n, 4_000_000 // per_row))
    rr = np.empty(step * per_row, np.int64)
    cc = np.empty(step * per_row, np.int64)
    col_val = np.full((problem.m, per_row), -float(tol))
    col_idx = np.full((problem.m, per_row), -1, np.int64)
    for start in range(0, problem.n, step):
        stop = min(problem.n, start + step)
        cnt, w = k.violations(problem.x[start:stop], problem.y, u[start:stop], v, float(tol), int(per_row),
                              rr, cc, col_val, col_idx, start, problem.power)
        worst = min(worst, w)
        if cnt:
            out_r.append(rr[:cnt] + start)
            out_c.append(cc[:cnt].copy())
    ci, ct = np.nonzero(col_idx >= 0)
    if len(ci):
        out_r.append(col_idx[ci, ct])
        out_c.append(ci.astype(np.int64))
    if not out_r:
        return np.empty(0, np.int64), np.empty(0, np.int64), worst
    return np.concatenate(out_r), np.concatenate(out_c), worst
