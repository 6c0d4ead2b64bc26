"""What strategies share (the engine's public seam for ``strategies/``, beside :mod:`otbench.engine.strategy`):
one agent turn that moves to a strategy's new position and then
hands out one robot point's mass by the engine's LP (7), so every strategy's run is an ordinary
:class:`~otbench.result.ExplorationResult` (views, ``W~`` and ``W_UB`` kept as for the paper's rule)."""

from __future__ import annotations

import math

import numpy as np

from .contact import contact_group
from .state import Turn

__all__ = ["hand_out_turn", "clamp_step", "known_group", "rng_for", "NO_GOAL"]

#: The ``goal`` of a turn whose target is not a sample point.
NO_GOAL = -1


def hand_out_turn(run, views, hand, k: int, step: int, prev, new, goal: int = NO_GOAL,
                  n_candidates: int = 0) -> Turn:
    """Agent ``k`` moved from ``prev`` to ``new``: hand out ``min(N, view total)`` units there (LP 7)."""
    new = (float(new[0]), float(new[1]))
    mass = min(run.cap, run.totals[k])
    objective, fallback, problem, plan, failure = views.hand_out(k, step, new, prev, mass, hand)
    return Turn(prev, new, goal, n_candidates, mass, objective, fallback, None, problem, plan, failure)


def clamp_step(prev, target, reach: float, domain) -> tuple[float, float]:
    """Move from ``prev`` towards ``target`` by at most ``reach``, and stay in ``[0, W] x [0, H]``.

    Clipping a point of the convex domain onto it never lengthens the step.
    """
    dx, dy = target[0] - prev[0], target[1] - prev[1]
    d = math.hypot(dx, dy)
    if d > reach:
        dx, dy = dx * (reach / d), dy * (reach / d)
    return (min(max(prev[0] + dx, 0.0), domain[0]), min(max(prev[1] + dy, 0.0), domain[1]))


def known_group(run, k: int) -> list[int]:
    """The agents ``k`` is in contact with now under the scenario's communication model (itself included)."""
    sc = run.scenario
    return contact_group(k, run.positions, run.present.tolist(), sc.r_comm, sc.readings.comm)


def rng_for(run, k: int, seed) -> np.random.Generator:
    """A generator for agent ``k`` of this run: from ``seed``, or the scenario's seed when ``None``."""
    base = run.scenario.seed if seed is None else seed
    return np.random.default_rng([int(base) & 0xFFFFFFFF, k, 15])
