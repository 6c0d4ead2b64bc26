"""Lawnmower (boustrophedon) sweeps of the domain split among the agents: the priority-blind baseline.

Source: H. Choset, "Coverage of known spaces: the boustrophedon cellular
decomposition", Autonomous Robots 9 (2000); the strip split among agents is the
simplest multi-robot variant (each agent sweeps one cell).

The domain ``[0, W] x [0, H]`` is cut into ``n_agents`` vertical strips of
equal width; the agent with the ``i``-th smallest start ``x`` (ties by index)
takes strip ``i``. A strip of width ``w`` is swept by ``ceil(w / spacing)``
vertical lanes, evenly spaced (so no wider apart than ``spacing``), the first
``w / (2 n)`` from the strip's edge, each run from ``y = 0`` to ``y = H`` or
back, starting at the lane and end nearest the agent's start. The agent first
travels straight to the first lane, then follows the polyline at ``u_max * dt``
per step (corners included: a step's displacement never exceeds it), and sweeps
back in reverse when the sweep is done. It never reads the map; after each move
the engine's LP (7) hands out one robot point's mass (bookkeeping).

Parameters
----------
spacing : float or "auto", default "auto"
    Largest distance between lanes. ``"auto"``: the strip's area divided by the
    distance one agent travels in ``M`` steps (``M * u_max * dt``), times 1.1
    (room for the lane changes and the way in), so one sweep about fits the
    budget.
"""

from __future__ import annotations

import math

import numpy as np

from otbench.engine.turns import hand_out_turn
from otbench.engine.strategy import BaseStrategy
from otbench.errors import InputError


class Strategy(BaseStrategy):
    name = "lawnmower"
    description = "boustrophedon sweeps of vertical strips, one per agent (priority-blind)"
    source = "Choset, Autonomous Robots 9 (2000); strips split among the agents"
    parameters = {"spacing": "auto"}
    paths = ("reference", "compiled")

    def start(self, run, views, hand, planner):
        sc = run.scenario
        W, H = sc.domain
        strip = W / run.n_agents
        spacing = self.params["spacing"]
        if spacing == "auto":
            spacing = 1.1 * strip * H / (sc.M * sc.u_max * sc.dt)
        elif isinstance(spacing, bool) or not isinstance(spacing, (int, float)) or not spacing > 0:
            raise InputError(f"lawnmower: spacing must be a number > 0 or 'auto', got {spacing!r}")
        order = sorted(range(run.n_agents), key=lambda q: (run.positions[q][0], q))
        paths = [None] * run.n_agents
        for i, q in enumerate(order):
            paths[q] = Polyline(sweep_waypoints(run.positions[q], i * strip, (i + 1) * strip, H, float(spacing)))
        reach = sc.u_max * sc.dt

        def turn(k: int, step: int):
            prev = run.positions[k]
            return hand_out_turn(run, views, hand, k, step, prev, paths[k].advance(reach))

        return turn


def sweep_waypoints(start, x0: float, x1: float, H: float, spacing: float) -> np.ndarray:
    """The start, then the boustrophedon lanes of the strip ``[x0, x1] x [0, H]`` from the corner nearest it."""
    n = max(1, math.ceil((x1 - x0) / spacing - 1e-12))
    lanes = x0 + (np.arange(n) + 0.5) * ((x1 - x0) / n)
    if abs(start[0] - lanes[-1]) < abs(start[0] - lanes[0]):
        lanes = lanes[::-1]
    up = abs(start[1]) <= abs(start[1] - H)  # start the first lane at the end nearer the start
    pts = [tuple(start)]
    for x in lanes:
        ends = (0.0, H) if up else (H, 0.0)
        pts += [(x, ends[0]), (x, ends[1])]
        up = not up
    return np.array(pts, dtype=np.float64)


class Polyline:
    """A point moving along waypoints at a given distance per call, back and forth (the start excluded)."""

    def __init__(self, waypoints: np.ndarray):
        self.pts = waypoints
        self.pos = tuple(waypoints[0])
        self.i = 1  # the next waypoint
        self.forward = True

    def advance(self, reach: float) -> tuple[float, float]:
        """Move ``reach`` along the path (less when a single-point path): return the new position."""
        left = reach
        while left > 0 and len(self.pts) > 1:
            nxt = self.pts[self.i]
            d = math.hypot(nxt[0] - self.pos[0], nxt[1] - self.pos[1])
            if d > left:
                f = left / d
                self.pos = (self.pos[0] + f * (nxt[0] - self.pos[0]), self.pos[1] + f * (nxt[1] - self.pos[1]))
                break
            self.pos, left = (float(nxt[0]), float(nxt[1])), left - d
            self._next()
        return self.pos

    def _next(self) -> None:
        lo = 1  # (the way back ends at the first lane, not at the start)
        if self.forward and self.i == len(self.pts) - 1:
            self.forward = False
        elif not self.forward and self.i == lo:
            self.forward = True
        if len(self.pts) - 1 > lo or self.forward:
            self.i += 1 if self.forward else -1
        self.i = min(max(self.i, lo), len(self.pts) - 1)
