"""The transport problem between two weighted point sets in the plane (eq. 1).

.. math::

    W(\\mu, \\nu) = \\min_{\\pi \\ge 0} \\sum_{i,j} \\pi_{ij} \\lVert x_i - y_j \\rVert^p
    \\quad \\text{s.t.} \\quad \\sum_j \\pi_{ij} = a_i,\\ \\sum_i \\pi_{ij} = b_j

The cost (:data:`COSTS`) is the Euclidean distance (``cost="euclidean"``, ``p = 1``: the value is
W1) or its square (``cost="sqeuclidean"``, ``p = 2``: the value is the OT cost W2², and W2 its
square root), computed everywhere (numpy, the numba kernels, the certificates) by one formula,
:func:`pair_costs`: ``sqrt(dx * dx + dy * dy)`` or ``dx * dx + dy * dy`` with ``dx = x_0 - y_0``,
``dy = x_1 - y_1``. Coordinates are limited to ``|x| <= 1e150`` for the Euclidean cost and
``|x| <= 1e74`` for the squared one (:data:`COORD_LIMITS`), masses to ``1e150``
(:data:`MASS_LIMIT`): every cost is then below ``3e150`` resp. ``8e148``, every product of a
mass and a cost (or a potential, which the c-transforms keep within a few costs) below about
``1e301`` resp. ``1e299``, and sums of up to ``1e7`` of them stay finite. The certificates
(:mod:`otbench.transport.certificate`) bound the formula's rounding.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, InputTypeError

__all__ = ["TransportProblem", "COSTS", "POWERS", "QUANTITIES", "TOTAL_RTOL", "COORD_LIMIT", "COORD_LIMITS",
           "MASS_LIMIT", "COST_MARGIN", "DIFF_MARGIN", "TINY_COST", "TINY_COSTS", "pair_costs", "cost_between",
           "check_cost"]

#: The costs a problem may have, in order: the Euclidean distance (W1) and its square (W2²).
COSTS = ("euclidean", "sqeuclidean")
#: The power of the distance of each cost.
POWERS = {"euclidean": 1, "sqeuclidean": 2}
#: What the optimal value of each cost is (``TransportResult.quantity``).
QUANTITIES = {"euclidean": "W1", "sqeuclidean": "W2^2"}

#: Totals of ``a`` and ``b`` may differ by this much (relative) and no more.
TOTAL_RTOL = 1e-9
#: Largest accepted ``|coordinate|`` for the Euclidean cost: squares of differences stay below the float range.
COORD_LIMIT = 1e150
#: Largest accepted ``|coordinate|`` per cost: the squared cost of two points within ``1e74`` is below
#: ``8e148``, so that a mass (``<= 1e150``) times a cost or a potential stays below ``1e299`` (module notes).
COORD_LIMITS = {"euclidean": COORD_LIMIT, "sqeuclidean": 1e74}
#: Largest accepted mass: the certificates' exact products of masses and potentials stay in range.
MASS_LIMIT = 1e150
#: The certificates' margins on :func:`pair_costs` (error analysis of :mod:`otbench.transport.certificate`,
#: points 1-2), shared by its numpy code and its numba kernels: the relative margin of a cost bound (16 u:
#: covers the 3.01 u of the formula and the margin's own rounding), that of a difference rounded down (4 u),
#: and the absolute margin of a cost whose squares may have underflowed.
COST_MARGIN = 2.0**-49
DIFF_MARGIN = 2.0**-51
TINY_COST = 2.0**-500
#: The absolute margin per power: an underflowed square errs by at most ``2**-1075`` (a half subnormal ulp),
#: so the squared cost errs by at most ``2**-1074`` absolute, the distance by its square root ``< 2**-536``.
TINY_COSTS = {1: TINY_COST, 2: 2.0**-1060}


def check_cost(cost: object) -> str:
    """``cost`` itself if it is one of :data:`COSTS`, else an ``InputError`` naming the field and the allowed values."""
    if not isinstance(cost, str) or cost not in COSTS:
        raise InputError(f"cost must be one of {', '.join(COSTS)}, got {cost!r}")
    return cost


def pair_costs(dx, dy, power: int = 1):
    """The cost of a pair from its coordinate differences: ``sqrt(dx*dx + dy*dy)`` (``power = 1``) or
    ``dx*dx + dy*dy`` (``power = 2``), elementwise.

    The one formula of the project's transport costs: the numba kernels
    (:mod:`otbench.transport._kernels`) evaluate the same operations in the same
    order, so both give the same bits. Within ``4 u`` relative of the true
    cost (``u = 2**-53``) when no square underflows; an absolute ``2**-500``
    covers the underflow (the certificates' margins).
    """
    s = dx * dx + dy * dy
    return np.sqrt(s) if power == 1 else s


def cost_between(x: np.ndarray, y: np.ndarray, power: int = 1) -> np.ndarray:
    """The dense cost matrix ``pair_costs(x_i - y_j)`` between point sets ``x`` (k, 2) and ``y`` (l, 2)."""
    return pair_costs(x[:, None, 0] - y[None, :, 0], x[:, None, 1] - y[None, :, 1], power)


def _points(name: str, value: object, cost: str = "euclidean") -> np.ndarray:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputTypeError(f"{name} must be an array of numbers of shape (k, 2): {exc}") from None
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 1:
        raise InputError(f"{name} must have shape (k, 2) with k >= 1, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite (no NaN or inf)")
    limit = COORD_LIMITS[cost]
    if np.any(np.abs(arr) > limit):
        raise InputError(f"{name} must have coordinates within [-{limit:g}, {limit:g}] (cost {cost}), "
                         f"got {float(np.abs(arr).max())!r}")
    return np.ascontiguousarray(arr)


def _masses(name: str, value: object, k: int, points: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputTypeError(f"{name} must be an array of numbers: {exc}") from None
    if arr.shape != (k,):
        raise InputError(f"{name} must have shape ({k},) (one mass per point of {points}), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite (no NaN or inf)")
    if np.any(arr < 0):
        raise InputError(f"{name} must be >= 0, got a minimum of {arr.min()!r}")
    if np.any(arr > MASS_LIMIT):
        raise InputError(f"{name} must be in [0, {MASS_LIMIT:g}], got a maximum of {arr.max()!r}")
    return arr


def _massive_box(x, a, y, b) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper corners of the bounding box of the points with positive mass."""
    both = np.concatenate([x[a > 0], y[b > 0]])
    return both.min(axis=0), both.max(axis=0)


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class TransportProblem:
    """Transport between ``sum_i a_i delta_{x_i}`` and ``sum_j b_j delta_{y_j}`` (eq. 1).

    Parameters
    ----------
    x : array, shape (n, 2)
        Source points.
    a : array, shape (n,)
        Source masses, ``>= 0``.
    y : array, shape (m, 2)
        Target points.
    b : array, shape (m,)
        Target masses, ``>= 0``, with the same total as ``a`` to a relative
        ``1e-9`` (:data:`TOTAL_RTOL`); a larger difference is an error, never
        rescaled. Within it, ``b`` is multiplied by ``a.sum() / b.sum()`` (a
        rounding-level change) so that the LP is exactly balanced.
    cost : {"euclidean", "sqeuclidean"}
        The cost of a pair (keyword): ``||x_i - y_j||`` (the value is W1) or
        ``||x_i - y_j||**2`` (the value is W2², the OT cost; W2 is its square
        root). :attr:`power` is 1 or 2.

    Raises
    ------
    ValueError, TypeError
        Naming the field and the allowed range: wrong shapes, NaN or inf,
        negative masses, a zero total, totals that differ, an unknown cost,
        coordinates outside the cost's limit.

    Notes
    -----
    Arrays are copied and made read-only. ``diameter`` is the diagonal of the
    bounding box of the points that carry mass (1.0 when they all coincide) and
    ``cost_scale = diameter ** power``: an upper bound on every cost between
    points with mass (to rounding); points of zero mass do not count (a far
    point of zero mass changes neither W nor the scale). Entropic solvers take
    ``epsilon`` relative to it, and potentials of :meth:`normalized` scale by
    it. Coordinates must lie within ``[-1e150, 1e150]`` (Euclidean) or
    ``[-1e74, 1e74]`` (squared Euclidean, :data:`COORD_LIMITS`), masses within
    ``[0, 1e150]`` (:data:`MASS_LIMIT`): the certificates' products of masses
    and costs or potentials then stay in the float range.

    W is defined exactly, as a real number: with ``A = sum(a)`` and ``B =
    sum(b)`` summed exactly, ``W = A * OT(a / A, b / B)``; when the stored
    totals agree to the last bit this is the LP above, and otherwise it is that
    LP with the columns' marginals ``b * A / B`` (a rounding-level change that
    the certificates account for).
    """

    x: np.ndarray
    a: np.ndarray
    y: np.ndarray
    b: np.ndarray
    cost: str = field(default="euclidean", kw_only=True)
    cost_scale: float = field(init=False)
    diameter: float = field(init=False)

    def __post_init__(self) -> None:
        cost = check_cost(self.cost)
        x = _points("x", self.x, cost)
        y = _points("y", self.y, cost)
        a = _masses("a", self.a, len(x), "x")
        b = _masses("b", self.b, len(y), "y")
        sa, sb = float(a.sum()), float(b.sum())
        if not sa > 0 or not sb > 0:
            raise InputError(f"the totals of a and b must be > 0, got {sa!r} and {sb!r}")
        if abs(sa - sb) > TOTAL_RTOL * max(sa, sb):
            raise InputError(
                f"a and b must have equal totals (to a relative {TOTAL_RTOL:g}), got {sa!r} and {sb!r} "
                f"(relative difference {abs(sa - sb) / max(sa, sb):.3g}); rescale them yourself if intended"
            )
        if sa != sb:
            b = b * (sa / sb)
        lo, hi = _massive_box(x, a, y, b)
        diam = float(pair_costs(hi[0] - lo[0], hi[1] - lo[1]))
        diam = diam if diam > 0 else 1.0
        for name, arr in (("x", x), ("a", a), ("y", y), ("b", b)):
            object.__setattr__(self, name, _readonly(arr))
        object.__setattr__(self, "diameter", diam)
        object.__setattr__(self, "cost_scale", diam ** POWERS[cost])

    @classmethod
    def from_arrays(cls, x, a, y, b, *, cost: str = "euclidean") -> TransportProblem:
        """A problem from array-likes; ``a`` or ``b`` ``None`` means uniform masses of total 1."""
        cost = check_cost(cost)
        x = _points("x", x, cost)
        y = _points("y", y, cost)
        a = np.full(len(x), 1.0 / len(x)) if a is None else a
        b = np.full(len(y), 1.0 / len(y)) if b is None else b
        return cls(x, a, y, b, cost=cost)

    @property
    def power(self) -> int:
        """The power of the distance in the cost: 1 (``"euclidean"``) or 2 (``"sqeuclidean"``)."""
        return POWERS[self.cost]

    @property
    def quantity(self) -> str:
        """What the optimal value is: ``"W1"`` or ``"W2^2"`` (:data:`QUANTITIES`)."""
        return QUANTITIES[self.cost]

    @property
    def n(self) -> int:
        """Number of source points."""
        return len(self.x)

    @property
    def m(self) -> int:
        """Number of target points."""
        return len(self.y)

    @property
    def total(self) -> float:
        """Total mass ``sum(a)`` (= ``sum(b)``)."""
        return float(self.a.sum())

    def pair_cost(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Costs of the pairs ``(x[rows[k]], y[cols[k]])`` (:func:`pair_costs` with :attr:`power`), elementwise."""
        return pair_costs(self.x[rows, 0] - self.y[cols, 0], self.x[rows, 1] - self.y[cols, 1], self.power)

    def cost_rows(self, rows: slice | np.ndarray = slice(None)) -> np.ndarray:
        """Costs from ``x[rows]`` to every ``y`` (:func:`pair_costs` with :attr:`power`): shape ``(len(rows), m)``."""
        return cost_between(self.x[rows], self.y, self.power)

    def cost_matrix(self) -> np.ndarray:
        """The dense cost matrix ``C_ij = ||x_i - y_j||**power`` (``8 n m`` bytes)."""
        return self.cost_rows()

    def with_cost(self, cost: str) -> TransportProblem:
        """The same measures with another cost (``"euclidean"`` or ``"sqeuclidean"``)."""
        return TransportProblem(self.x, self.a, self.y, self.b, cost=cost)

    def normalized(self) -> TransportProblem:
        """The same problem (same cost) in units where ``cost_scale = 1`` and ``total = 1``.

        Points are shifted to the corner of the bounding box of the points with
        mass and divided by ``diameter``, masses divided by ``total``: solvers
        with absolute tolerances (POT's network simplex among them) then behave
        the same at every scale. A plan of the normalized problem times
        ``total``, and its potentials (and value per unit mass) times
        ``cost_scale`` (``diameter ** power``), answer this one.
        """
        lo, _ = _massive_box(self.x, self.a, self.y, self.b)
        s, t = self.diameter, self.total
        return TransportProblem((self.x - lo) / s, self.a / t, (self.y - lo) / s, self.b / t, cost=self.cost)

    def swapped(self) -> TransportProblem:
        """The same problem (same cost) with sources and targets exchanged (same W)."""
        return TransportProblem(self.y, self.b, self.x, self.a, cost=self.cost)
