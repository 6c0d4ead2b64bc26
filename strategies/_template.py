"""Template for a new exploration strategy: copy this file to ``strategies/<name>.py``.

Files whose name starts with ``_`` are skipped by the registry, so this one is
never listed. A strategy file holds one class named ``Strategy`` with literal
metadata and a ``start`` method returning the agent turn; see
``strategies/paper.py`` (the paper's rule) and :mod:`otbench.engine.strategy`.
"""

from __future__ import annotations

from otbench.engine.state import Turn
from otbench.engine.strategy import BaseStrategy


class Strategy(BaseStrategy):
    name = "my-strategy"  # what explore(strategy=...) takes
    description = "one line"
    source = "where the rule comes from (paper, code)"
    parameters = {}  # default keyword parameters (self.params holds the run's values)
    paths = ("reference",)  # the speed paths it runs on: "reference" works with any strategy
    bounded_moves = False  # True only if every turn moves the agent by at most u_max * dt (lets the compiled
    #                        path skip contact tests that cannot succeed; a longer move would then go unseen)

    def start(self, run, views, hand, planner):
        def turn(k: int, step: int) -> Turn:
            # run.positions[k]: where agent k stands; views.view_rows[k]: its view (integer units);
            # views.candidates(...): the nearest points of positive weight; views.hand_out(k, step, new,
            # prev, mass, hand): LP (7) from the new position, applied (the paper's hand-out); return
            # Turn(previous, position, goal, n_candidates, mass, objective, fallback, ...).
            raise NotImplementedError("write the turn here")

        return turn
