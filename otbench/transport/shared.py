"""The mass that ``a`` and ``b`` hold at the same point, removed for a metric cost (W1), and the way back.

For a metric cost ``d`` (``cost = "euclidean"``) the mass both measures hold at
one point stays there at cost 0 in some optimal plan, so
``W1(a, b) = W1((a - b)+, (b - a)+)`` with the measures read on the union of
the points (Kantorovich-Rubinstein: both sides are ``max sum (a - b) f`` over
1-Lipschitz ``f``). The sources and the sinks of the reduced problem are
disjoint; on a pixel grid (DOTmark: both images on the same pixels) it has
about half the points on each side, a quarter of the pairs.

:class:`SharedMass` builds the reduced problem and lifts its answer back: the
plan by adding the shared mass on the coinciding pairs (cost 0) and splitting
every point's flow among the points of ``x`` (or ``y``) at the same
coordinates by a north-west corner rule; the potentials as ``v`` on the
points of ``y`` where the reduced problem has sinks (``-inf`` elsewhere), which
the certificate's c-transforms extend over all pairs (for a metric cost
``u = v^c`` is 1-Lipschitz and ``u^c = -u`` on the shared points). The lifted
answer is certified on the problem the solver was given, like any other
(:meth:`otbench.transport.base.TransportSolver.solve`); nothing here is a bound.

Points coincide when their coordinates are equal as floats (``np.unique`` of
the rows of ``x`` and ``y`` together); duplicates within ``x`` or ``y`` are
merged the same way.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InputError
from .problem import TransportProblem

__all__ = ["SharedMass"]


class SharedMass:
    """``problem`` with the mass ``a`` and ``b`` hold at the same point removed (a metric cost only).

    Parameters
    ----------
    problem : TransportProblem
        Its cost must be ``"euclidean"`` (W1); ``ValueError`` otherwise.

    Attributes
    ----------
    full : TransportProblem
        The problem given.
    applies : bool
        Whether some point carries mass in both ``a`` and ``b`` (else nothing is removed).
    problem : TransportProblem or None
        The reduced problem: sources at the points where ``a`` exceeds ``b`` (mass ``a - b``), sinks where
        ``b`` exceeds ``a`` (mass ``b - a``, scaled to the sources' total); ``None`` when no mass is left to move
        (``a == b`` point by point).
    shared : float
        The mass removed (the sum over the points of ``min(a, b)``).
    """

    def __init__(self, problem: TransportProblem) -> None:
        if problem.cost != "euclidean":
            raise InputError(f"SharedMass: cost must be 'euclidean' (a metric), got {problem.cost!r}")
        self.full = problem
        pts, inv = np.unique(np.vstack([problem.x, problem.y]), axis=0, return_inverse=True)
        inv = inv.reshape(-1)
        self.kx, self.ky = inv[:problem.n], inv[problem.n:]
        K = len(pts)
        A = np.bincount(self.kx, weights=problem.a, minlength=K)
        B = np.bincount(self.ky, weights=problem.b, minlength=K)
        self.A, self.B = A, B
        both = (A > 0) & (B > 0)
        self.applies = bool(both.any())
        self.common = np.minimum(A, B)
        self.shared = float(self.common.sum())
        d = A - B
        self.src, self.snk = np.flatnonzero(d > 0), np.flatnonzero(d < 0)
        self.problem = None
        if self.applies and len(self.src) and len(self.snk):
            a, b = d[self.src], -d[self.snk]
            b = b * (a.sum() / b.sum())  # (the totals agree to rounding; the certificate rounds the lifted plan)
            self.problem = TransportProblem(pts[self.src], a, pts[self.snk], b, cost="euclidean")

    def sizes(self) -> tuple[int, int]:
        """``(n, m)`` of the problem a solver gets: the reduced one, or the full one where nothing is removed."""
        if not self.applies:
            return self.full.n, self.full.m
        return (0, 0) if self.problem is None else (self.problem.n, self.problem.m)

    def plan_out(self, plan: Any):
        """A plan of the reduced problem (or ``None``: no mass to move) as a plan of the full problem
        (``scipy.sparse``): the shared mass at the coinciding points, the reduced plan's flows split among
        the points at each coordinate."""
        import scipy.sparse as sp

        from .certificate import as_coo_parts

        k = np.flatnonzero(self.common > 0)
        rows, cols, vals = [k], [k], [self.common[k]]
        if plan is not None and self.problem is not None:
            r, c, v = as_coo_parts(plan)
            rows.append(self.src[r])
            cols.append(self.snk[c])
            vals.append(v)
        r, c, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
        e, i, w = _split(r, v, self.kx, self.full.a)  # coordinate rows onto the points of x
        e2, j, w = _split(c[e], w, self.ky, self.full.b)  # coordinate columns onto the points of y
        return sp.coo_array((w, (i[e2], j)), shape=(self.full.n, self.full.m))

    def potentials_out(self, pots):
        """Potentials of the full problem from the reduced problem's ``(u, v)`` (either may be ``None``):
        ``(None, v)`` with ``v`` at the points of ``y`` on a sink (and ``-u`` on a source), ``-inf`` elsewhere;
        the certificate's c-transforms give the rest. No mass to move: ``v = 0``."""
        if self.problem is None:
            return None, np.zeros(self.full.m)
        u, v = (None, None) if pots is None else pots
        node = np.full(len(self.A), -np.inf)
        if u is not None:
            node[self.src] = -np.asarray(u, dtype=np.float64)
        if v is not None:
            node[self.snk] = np.asarray(v, dtype=np.float64)
        if u is None and v is None:
            return None
        return None, node[self.ky]


def _split(groups: np.ndarray, values: np.ndarray, member_group: np.ndarray, member_mass: np.ndarray):
    """Pieces ``(entry, member, amount)``: in every group a north-west corner rule between the entries
    (``values`` of the entries with that ``groups`` label, in order) and the members (``member_mass`` of the
    members with that ``member_group`` label), the entries' total clipped to the members' (rounding). A
    group of one member takes its entries unchanged; a member wholly in one piece gets its own mass."""
    eo = np.argsort(groups, kind="stable")
    mo = np.argsort(member_group, kind="stable")
    ge, gm = groups[eo], member_group[mo]
    ce, cm = _group_cumsum(ge, values[eo]), _group_cumsum(gm, member_mass[mo])
    # each group's members' total, and the entries' breakpoints clipped to it, the last one set to it
    total = np.zeros(int(max(ge.max(initial=-1), gm.max(initial=-1))) + 1)
    last_m = np.r_[gm[1:] != gm[:-1], True] if len(gm) else np.zeros(0, bool)
    total[gm[last_m]] = cm[last_m]
    ce = np.minimum(ce, total[ge])
    last_e = np.r_[ge[1:] != ge[:-1], True] if len(ge) else np.zeros(0, bool)
    ce[last_e] = total[ge[last_e]]
    g = np.concatenate([ge, gm])
    at = np.concatenate([ce, cm])
    kind = np.concatenate([np.zeros(len(ce), np.int8), np.ones(len(cm), np.int8)])
    order = np.lexsort((kind, at, g))
    g, at, kind = g[order], at[order], kind[order]
    start = np.r_[True, g[1:] != g[:-1]] if len(g) else np.zeros(0, bool)
    prev = np.where(start, 0.0, np.r_[0.0, at[:-1]])
    amount = at - prev
    # the entry (member) a piece belongs to: the first whose breakpoint is at or after the piece's end
    ei = np.cumsum(kind == 0) - (kind == 0)
    mi = np.cumsum(kind == 1) - (kind == 1)
    keep = (amount > 0) & (ei < len(ge)) & (mi < len(gm))
    ei, mi, amount, g = ei[keep], mi[keep], amount[keep], g[keep]
    ok = (ge[ei] == g) & (gm[mi] == g)
    ei, mi, amount = ei[ok], mi[ok], amount[ok]
    # a member wholly in one piece gets its own mass (the running sums' rounding left out)
    whole = np.bincount(mi, minlength=len(gm))[mi] == 1
    amount[whole] = member_mass[mo][mi[whole]]
    # groups of one member: the entries themselves, unchanged
    one = np.bincount(gm, minlength=len(total))
    lone_e = one[ge] == 1
    keep = one[ge[ei]] != 1
    first = np.searchsorted(gm, ge[lone_e])
    ei = np.concatenate([ei[keep], np.flatnonzero(lone_e)])
    mi = np.concatenate([mi[keep], first])
    amount = np.concatenate([amount[keep], values[eo][lone_e]])
    pos = amount > 0
    return eo[ei[pos]], mo[mi[pos]], amount[pos]


def _group_cumsum(g: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Running sums of ``w`` restarted at every new label of the sorted labels ``g``."""
    if len(w) == 0:
        return np.zeros(0)
    cs = np.cumsum(w)
    start = np.flatnonzero(np.r_[True, g[1:] != g[:-1]])
    base = np.r_[0.0, cs[start[1:] - 1]] if len(start) > 1 else np.zeros(1)
    return cs - np.repeat(base, np.diff(np.r_[start, len(w)]))
