"""A random walk at speed u_max: the uninformed baseline.

Each turn agent ``k`` draws a heading uniformly in ``[0, 2 pi)`` and moves
``u_max * dt`` along it, reflected at the domain's walls (a reflection never
lengthens the displacement). Headings come from a generator seeded by
``(seed, k)``, so a run is reproducible. It never reads the map; after each move
the engine's LP (7) hands out one robot point's mass (bookkeeping).

Source: the standard uninformed-search baseline (e.g. Pearson's random walk).

Parameters
----------
seed : int or None, default None
    The headings' seed; ``None`` takes the scenario's seed.
"""

from __future__ import annotations

import math

from otbench.engine.turns import hand_out_turn, rng_for
from otbench.engine.strategy import BaseStrategy
from otbench.errors import InputError


class Strategy(BaseStrategy):
    name = "random-walk"
    description = "uniform random heading every step at u_max, reflected at the walls"
    source = "uninformed baseline (Pearson's random walk)"
    parameters = {"seed": None}
    paths = ("reference", "compiled")

    def start(self, run, views, hand, planner):
        sc = run.scenario
        seed = self.params["seed"]
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
            raise InputError(f"random-walk: seed must be an integer >= 0 or None, got {seed!r}")
        rngs = [rng_for(run, k, seed) for k in range(run.n_agents)]
        reach, (W, H) = sc.u_max * sc.dt, sc.domain

        def turn(k: int, step: int):
            prev = run.positions[k]
            a = float(rngs[k].uniform(0.0, 2.0 * math.pi))
            new = (reflect(prev[0] + reach * math.cos(a), W), reflect(prev[1] + reach * math.sin(a), H))
            return hand_out_turn(run, views, hand, k, step, prev, new)

        return turn


def reflect(v: float, L: float) -> float:
    """``v`` folded back into ``[0, L]`` (mirror at both walls)."""
    period = 2.0 * L
    v = v % period
    return period - v if v > L else v
