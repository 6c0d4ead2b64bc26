"""A D2OC-style local rule: go to the centroid of the points that are near *and* heavy.

Source: ``kooktaelee/D2OC`` (MIT licence), ``Python/D2OC_main.py``: the
function ``hamilton_optimal_control`` ranks the sample points of positive
weight by ``d^2 / w^2`` (squared distance over squared remaining weight),
takes them in that order until one robot point's mass (``alpha_k``) is
covered and tracks their weighted centroid; ``update_weight_local`` then
takes the mass from the nearest points greedily. Here: the same ranking over
agent ``k``'s view, the first points covering ``min(N, view total)`` units (the
last one partly), their weighted centroid as the goal, a move towards it of at
most ``u_max * dt`` (first-order robot, in place of D2OC's linear MPC on a
double integrator), and the engine's hand-out (LP 7, Proposition 1's greedy,
which is D2OC's update) and view merging (eq. 9, in place of D2OC's
timestamped log exchange). Ties of the ranking go to the lower sample index. The centroid is
summed exactly (``math.fsum``), so the run is the same on every machine.

Parameters
----------
none
"""

from __future__ import annotations

import math

import numpy as np

from otbench.engine.turns import NO_GOAL, clamp_step, hand_out_turn
from otbench.engine.strategy import BaseStrategy


class Strategy(BaseStrategy):
    name = "d2oc"
    description = "D2OC-style: centroid of the points first by distance^2 / weight^2, greedy hand-out"
    source = "kooktaelee/D2OC (MIT), Python/D2OC_main.py: hamilton_optimal_control, update_weight_local"
    parameters = {}
    paths = ("reference", "compiled")

    def start(self, run, views, hand, planner):
        sc, Y = run.scenario, run.samples
        reach = sc.u_max * sc.dt

        def turn(k: int, step: int):
            prev = run.positions[k]
            mass = min(run.cap, run.totals[k])
            target, n = d2oc_goal(Y, views.view_rows[k], prev, mass)
            new = prev if target is None else clamp_step(prev, target, reach, sc.domain)
            return hand_out_turn(run, views, hand, k, step, prev, new, NO_GOAL, n)

        return turn


def d2oc_goal(Y: np.ndarray, view: np.ndarray, x, mass: int):
    """The weighted centroid of the first points by ``d^2 / w^2`` covering ``mass`` units, and their count."""
    pos = np.flatnonzero(view > 0)
    if pos.size == 0 or mass <= 0:
        return None, 0
    w = view[pos].astype(np.float64)
    d2 = (Y[pos, 0] - x[0]) ** 2 + (Y[pos, 1] - x[1]) ** 2
    order = np.lexsort((pos, d2 / (w * w)))
    take = view[pos[order]]
    cum = np.cumsum(take)
    n = int(np.searchsorted(cum, mass)) + 1  # (the first n cover the mass)
    n = min(n, len(order))
    part = take[:n].astype(np.float64)
    part[-1] -= max(0, int(cum[n - 1]) - mass)
    idx = pos[order[:n]]
    # (exactly rounded sums, math.fsum: the goal is the same float on every machine; a BLAS dot, ``part @ Y``,
    # adds in an order that OpenBLAS picks for the CPU, and one last bit sends the run elsewhere)
    total = math.fsum(part)
    return (math.fsum(part * Y[idx, 0]) / total, math.fsum(part * Y[idx, 1]) / total), n
