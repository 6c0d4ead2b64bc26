"""An independent, exact W for small transport instances (test oracle; imports nothing of otbench).

The problem (eq. 1 with the Euclidean cost, ``power = 1``, or its square, ``power = 2``; points in the plane)::

    W = min  sum_ij pi_ij ||x_i - y_j||^power   s.t.  pi >= 0,  pi 1 = a,  pi^T 1 = b'

Which W
-------
The float masses are taken as the exact rationals they are (``Fraction(float)``).
When their exact totals ``A = sum a`` and ``B = sum b`` differ (rounding-level
differences are what the tests aim at), W is defined as ``A * OT(a / A, b / B)``,
i.e. the LP with marginals ``a`` and ``b' = b * A / B`` -- everything an exact
rational. Points of zero mass drop out of the LP (their rows/columns of the plan
are zero). This is the W of the masses *as given*, not of any rescaled copy a
solver or ``TransportProblem`` may make.

How it is exact
---------------
* Costs: ``S_ij = (x_i - y_j)^2`` summed over both axes is an exact dyadic
  rational (differences and squares of doubles in exact arithmetic). With one
  common binary exponent ``K``, ``C_ij = isqrt(S_ij * 4^K)`` (integer square
  root: ``C_ij <= 2^K ||x_i - y_j|| < C_ij + 1``), and ``K`` is chosen so that the
  smallest non-zero cost has ``C_ij >= 2^PRECISION_BITS`` (200 bits, about 60
  significant digits). A cost is exact (``C_ij^2 == S_ij 4^K``) whenever the
  distance is a dyadic rational, zero costs included. The squared cost
  (``power = 2``) is ``S_ij`` itself: with the largest exponent ``E`` of the
  ``S_ij = num / 2^e``, ``C_ij = num * 2^(E - e)`` is an exact integer, and W is
  exact (radius 0).
* Masses: scaled to integers by a common power of two; the LP is solved with
  supplies ``a_i * B`` and demands ``b_j * A`` (integers with equal totals ``A B``),
  so every flow of a basic solution is an integer (total unimodularity) and the
  LP is solved in pure integer arithmetic. W_lp = (sum f_ij C_ij) / (B 2^K) in
  mass units.
* Solver: the transportation (network) simplex: a north-west-corner spanning
  tree, potentials on the tree, entering arc by Dantzig's rule, switching for good
  to Bland's rule (smallest index enters, smallest index leaves among ties) after
  a run of degenerate pivots, so it terminates.
* Certificate, checked at the end in exact arithmetic, independently of the
  simplex: flows >= 0, every row and column sum equal to its marginal, every
  reduced cost ``C_ij - u_i - v_j >= 0``, and primal value == dual value. A
  failed check raises ``AssertionError``: the oracle never returns an unproven W.

Error radius (rigorous)
-----------------------
``W(c)`` is monotone and positively homogeneous in the cost matrix. With
``c_lo = C 2^-K <= c`` and, on every inexact non-zero pair,
``c <= c_lo (1 + 2^-PRECISION_BITS)`` (since ``C >= 2^PRECISION_BITS`` there; exact pairs
have ``c = c_lo``): ``W_lo := W(c_lo) <= W(c) <= (1 + 2^-PRECISION_BITS) W(c_lo)``.
So ``W in [w_lo, w_hi]`` with ``w_hi - w_lo = radius = 2^-200 W_lo`` (about 6e-61 W),
and ``W = 0`` exactly when ``W_lo = 0``. Floats compared against the interval are
compared exactly (``Fraction(float)``), so no rounding enters the comparison.

Speed: about a millisecond for 6 x 6 (used by ``tests/transport/test_adversarial.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

__all__ = ["OracleResult", "exact_w", "PRECISION_BITS", "as_fraction"]

#: Bits of every inexact cost (the smallest non-zero cost included): relative error <= 2^-200 (6.2e-61).
PRECISION_BITS = 200
#: Consecutive degenerate pivots after which the simplex switches to Bland's rule for good.
DEGENERATE_SWITCH = 30


def as_fraction(value) -> Fraction:
    """The exact rational value of a float (or int / Fraction)."""
    if isinstance(value, Fraction):
        return value
    if isinstance(value, (int, np.integer)):
        return Fraction(int(value))
    f = float(value)
    if not math.isfinite(f):
        raise ValueError(f"not a finite number: {value!r}")
    return Fraction(f)


@dataclass(frozen=True)
class OracleResult:
    """Exact W of an instance with its rigorous enclosure.

    ``w`` is the LP optimum with the costs rounded down (``w_lo``); the true W lies
    in ``[w_lo, w_hi]``, ``w_hi = w_lo + radius``. ``plan`` (n x m Fractions, zero
    rows/columns for zero-mass points) is optimal for the rounded-down costs and
    feasible for the marginals ``a`` and ``b * A / B``; ``u``, ``v`` (Fractions,
    length n and m) are an optimal dual of the rounded-down costs, feasible for
    the true costs too (``c >= c_lo``); zero-mass points get their c-transform.
    """

    w: Fraction
    radius: Fraction
    plan: list
    u: list
    v: list
    A: Fraction
    B: Fraction
    pivots: int

    @property
    def w_lo(self) -> Fraction:
        return self.w

    @property
    def w_hi(self) -> Fraction:
        return self.w + self.radius

    def __float__(self) -> float:
        return float(self.w)

    def below(self, value) -> bool:
        """``value <= W`` is possible: ``value <= w_hi`` (exact comparison; ``-inf`` is below, NaN is not)."""
        f = float(value)
        if math.isinf(f):
            return f < 0
        return not math.isnan(f) and as_fraction(value) <= self.w_hi

    def above(self, value) -> bool:
        """``value >= W`` is possible: ``value >= w_lo`` (exact comparison; ``inf`` is above, NaN is not)."""
        f = float(value)
        if math.isinf(f):
            return f > 0
        return not math.isnan(f) and as_fraction(value) >= self.w_lo

    def excess_below(self, lower) -> float:
        """How far ``lower`` exceeds ``w_hi``, relative to ``max(W, tiny)`` (0 if it does not)."""
        if not math.isfinite(float(lower)):
            return 0.0 if float(lower) == -math.inf else math.inf
        d = as_fraction(lower) - self.w_hi
        return 0.0 if d <= 0 else float(d / max(self.w, Fraction(2.0**-1074)))

    def excess_above(self, upper) -> float:
        """How far ``upper`` falls short of ``w_lo``, relative to ``max(W, tiny)`` (0 if it does not)."""
        if not math.isfinite(float(upper)):
            return 0.0 if float(upper) == math.inf else math.inf
        d = self.w_lo - as_fraction(upper)
        return 0.0 if d <= 0 else float(d / max(self.w, Fraction(2.0**-1074)))

    def relative_error(self, value) -> float:
        """``dist(value, [w_lo, w_hi]) / W`` (``inf`` for a non-zero value when W = 0, 0 for value = W = 0)."""
        if not math.isfinite(float(value)):
            return math.inf
        f = as_fraction(value)
        d = max(self.w_lo - f, f - self.w_hi, Fraction(0))
        if d == 0:
            return 0.0
        return math.inf if self.w == 0 else float(d / self.w)


def _dyadic(fr: Fraction) -> tuple[int, int]:
    """``(p, e)`` with ``fr = p / 2^e``, ``e >= 0`` (``fr`` must be dyadic)."""
    den = fr.denominator
    e = den.bit_length() - 1
    if den != 1 << e:
        raise ValueError(f"{fr} is not a dyadic rational")
    return fr.numerator, e


def _points(name, p) -> list[tuple[Fraction, Fraction]]:
    arr = np.asarray(p, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{name} must have shape (k, 2), got {arr.shape}")
    return [(as_fraction(r[0]), as_fraction(r[1])) for r in arr.tolist()]


def _mass(name, w, k) -> list[Fraction]:
    arr = np.asarray(w, dtype=np.float64).reshape(-1)
    if arr.shape != (k,):
        raise ValueError(f"{name} must have shape ({k},), got {arr.shape}")
    out = [as_fraction(t) for t in arr.tolist()]
    if any(t < 0 for t in out):
        raise ValueError(f"{name} must be >= 0")
    return out


def _squares(xs, ys):
    """``(num, e)`` of every ``S_ij = ||x_i - y_j||^2 = num / 2^e`` (exact)."""
    return [[_dyadic((x0 - y0) ** 2 + (x1 - y1) ** 2) for (y0, y1) in ys] for (x0, x1) in xs]


def _integer_costs(xs, ys, power=1):
    """``(C, exact, K)``: integer costs ``C[i][j] = floor(2^K ||x_i - y_j||)`` (``power = 1``) or exactly
    ``2^K ||x_i - y_j||^2`` (``power = 2``), and whether each is exact."""
    sq = _squares(xs, ys)
    if power == 2:
        E = max((e for row in sq for (_, e) in row), default=0)
        return ([[num << (E - e) for (num, e) in row] for row in sq], [[True] * len(row) for row in sq], E)
    # smallest non-zero cost: sqrt(num / 2^e) >= 2^((bitlen(num) - 1 - e) / 2)
    lows = [(num.bit_length() - 1 - e) for row in sq for (num, e) in row if num > 0]
    if not lows:
        K = 0
    else:
        K = max(0, PRECISION_BITS + 1 - (min(lows) // 2))
    C, exact = [], []
    for row in sq:
        crow, erow = [], []
        for num, e in row:
            # S * 4^K = num * 2^(2K - e); make the exponent even and non-negative
            t = 2 * K - e
            if t >= 0:
                val = num << t
                c = math.isqrt(val)
                ex = c * c == val
            else:  # (cannot happen with K chosen above unless num == 0)
                val = Fraction(num, 1 << -t)
                c = math.isqrt(val.numerator // val.denominator)
                ex = num == 0
            if num > 0 and c < (1 << PRECISION_BITS) and not ex:
                raise AssertionError("cost precision below PRECISION_BITS (oracle bug)")
            crow.append(c)
            erow.append(ex)
        C.append(crow)
        exact.append(erow)
    return C, exact, K


def _northwest(sup, dem):
    """A north-west-corner basic feasible solution: ``p + q - 1`` cells forming a spanning tree."""
    p, q = len(sup), len(dem)
    ra, rb = list(sup), list(dem)
    flow = {}
    i = j = 0
    while True:
        f = min(ra[i], rb[j])
        flow[(i, j)] = f
        ra[i] -= f
        rb[j] -= f
        if i == p - 1 and j == q - 1:
            break
        if (ra[i] == 0 and i < p - 1) or j == q - 1:
            i += 1
        else:
            j += 1
    assert len(flow) == p + q - 1
    return flow


def _potentials(p, q, basis, C):
    """``u, v`` with ``u_i + v_j = C_ij`` on the basis tree, ``u_0 = 0``."""
    adj = [[] for _ in range(p + q)]
    for (i, j) in basis:
        adj[i].append(p + j)
        adj[p + j].append(i)
    pot = [None] * (p + q)
    pot[0] = 0
    stack = [0]
    while stack:
        node = stack.pop()
        for nb in adj[node]:
            if pot[nb] is None:
                if node < p:
                    pot[nb] = C[node][nb - p] - pot[node]
                else:
                    pot[nb] = C[nb][node - p] - pot[node]
                stack.append(nb)
    assert all(t is not None for t in pot), "basis is not a spanning tree"
    return pot[:p], pot[p:], adj


def _tree_path(adj, start, goal):
    """Nodes of the tree path from ``start`` to ``goal``."""
    prev = {start: None}
    stack = [start]
    while stack:
        node = stack.pop()
        if node == goal:
            break
        for nb in adj[node]:
            if nb not in prev:
                prev[nb] = node
                stack.append(nb)
    path = [goal]
    while path[-1] != start:
        path.append(prev[path[-1]])
    return path[::-1]


def _simplex(sup, dem, C, max_pivots=1_000_000):
    p, q = len(sup), len(dem)
    flow = _northwest(sup, dem)
    pivots, degenerate, bland = 0, 0, False
    while True:
        u, v, adj = _potentials(p, q, flow, C)
        enter, best = None, 0
        for i in range(p):
            ui, Ci = u[i], C[i]
            for j in range(q):
                d = Ci[j] - ui - v[j]
                if d < best and (i, j) not in flow:
                    enter, best = (i, j), d
                    if bland:
                        break
            if bland and enter is not None:
                break
        if enter is None:
            return flow, u, v, pivots
        pivots += 1
        if pivots > max_pivots:
            raise AssertionError("transportation simplex did not terminate (oracle bug)")
        i, j = enter
        nodes = _tree_path(adj, p + j, i)  # col j ... row i
        cells = []
        for a_node, b_node in zip(nodes[:-1], nodes[1:]):
            cells.append((a_node, b_node - p) if a_node < p else (b_node, a_node - p))
        minus = cells[0::2]  # the first cell touches column j: it loses what (i, j) gains
        plus = cells[1::2]
        theta = min(flow[c] for c in minus)
        leave = min(c for c in minus if flow[c] == theta)  # Bland: smallest index (row-major) among ties
        for c in minus:
            flow[c] -= theta
        for c in plus:
            flow[c] += theta
        del flow[leave]
        flow[enter] = theta
        if theta == 0:
            degenerate += 1
            if degenerate >= DEGENERATE_SWITCH:
                bland = True
        else:
            degenerate = 0


def exact_w(x, a, y, b, power: int = 1) -> OracleResult:
    """Exact W of the instance (``x``: (n, 2), ``a``: (n,), ``y``: (m, 2), ``b``: (m,)) with its enclosure.

    ``power`` 1: the Euclidean cost (W1); 2: the squared Euclidean cost (W2², exact: radius 0).

    Masses are the given floats, exactly; see the module docstring for which W
    (``b`` scaled by ``A / B`` exactly) and the error radius. Raises ``ValueError``
    for a zero total or negative masses, ``AssertionError`` if the exact
    certificate fails (an oracle bug, never silently).
    """
    if power not in (1, 2):
        raise ValueError(f"power must be 1 or 2, got {power!r}")
    xs, ys = _points("x", x), _points("y", y)
    am, bm = _mass("a", a, len(xs)), _mass("b", b, len(ys))
    A, B = sum(am, Fraction(0)), sum(bm, Fraction(0))
    if A <= 0 or B <= 0:
        raise ValueError("the totals of a and b must be > 0")
    I = [i for i, t in enumerate(am) if t > 0]
    J = [j for j, t in enumerate(bm) if t > 0]
    # integer masses: a common power of two
    L = max(_dyadic(t)[1] for t in am + bm)
    ai = [int(am[i] * (1 << L)) for i in I]
    bi = [int(bm[j] * (1 << L)) for j in J]
    Ai, Bi = sum(ai), sum(bi)
    sup = [t * Bi for t in ai]
    dem = [t * Ai for t in bi]
    C, exact, K = _integer_costs([xs[i] for i in I], [ys[j] for j in J], power)
    flow, u, v, pivots = _simplex(sup, dem, C)

    # --- the exact certificate, independent of the simplex ---
    p, q = len(I), len(J)
    rows, cols = [0] * p, [0] * q
    primal = 0
    for (i, j), f in flow.items():
        assert f >= 0, "negative flow"
        rows[i] += f
        cols[j] += f
        primal += f * C[i][j]
    assert rows == sup and cols == dem, "marginals violated"
    for i in range(p):
        for j in range(q):
            assert C[i][j] - u[i] - v[j] >= 0, "dual infeasible"
    dual = sum(s * t for s, t in zip(sup, u)) + sum(d * t for d, t in zip(dem, v))
    assert primal == dual, "primal and dual values differ"

    mass_unit = Fraction(1, Bi << L)  # flow -> mass
    cost_unit = Fraction(1, 1 << K)  # integer cost -> distance
    w = primal * mass_unit * cost_unit
    inexact = any(not exact[i][j] for (i, j), f in flow.items() if f > 0)
    radius = w / (1 << PRECISION_BITS) if inexact else Fraction(0)

    n, m = len(xs), len(ys)
    plan = [[Fraction(0)] * m for _ in range(n)]
    for (i, j), f in flow.items():
        if f:
            plan[I[i]][J[j]] = f * mass_unit
    uu = [None] * n
    vv = [None] * m
    for k, i in enumerate(I):
        uu[i] = u[k] * cost_unit
    for k, j in enumerate(J):
        vv[j] = v[k] * cost_unit
    # zero-mass points: the c-transform against the other side's carrying points (lower costs: feasible for c)
    for i in range(n):
        if uu[i] is None:
            uu[i] = min(_cost_lo(xs[i], ys[J[k]], K, power) - vv[J[k]] for k in range(q))
    for j in range(m):
        if vv[j] is None:
            vv[j] = min(_cost_lo(xs[I[k]], ys[j], K, power) - uu[I[k]] for k in range(p))
    return OracleResult(w=w, radius=radius, plan=plan, u=uu, v=vv, A=A, B=B, pivots=pivots)


def _cost_lo(xp, yp, K, power=1) -> Fraction:
    """``floor(2^K ||xp - yp||) / 2^K`` (a lower bound on the distance), or the exact squared distance."""
    if power == 2:
        return (xp[0] - yp[0]) ** 2 + (xp[1] - yp[1]) ** 2
    num, e = _dyadic((xp[0] - yp[0]) ** 2 + (xp[1] - yp[1]) ** 2)
    t = 2 * K - e
    c = math.isqrt(num << t) if t >= 0 else math.isqrt(num >> -t)
    return Fraction(c, 1 << K)
