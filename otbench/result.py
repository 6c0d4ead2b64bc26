"""The result of one exploration run."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import InputError
from .scenario import Scenario

__all__ = ["ExplorationResult", "ContactEvent", "STEP_COLUMNS"]

#: Columns of the per-step table, one row per agent-step (step 0 holds the starts).
STEP_COLUMNS = (
    "step",  # 0 for the start, then 1..T
    "agent",
    "x",
    "y",  # position x^k_step after the move
    "goal",  # sample index of the goal (-1 at step 0)
    "n_candidates",
    "handed_units",  # mass handed out this step, in units of 1/(M*N)
    "w_tilde",  # the step's LP cost W~^k(step), in mass x distance
    "w_ub",  # Theorem 1's bound W_UB^k(step) after this step
    "view_mass",  # mass left in the agent's view after this step
    "fallback",  # whether greedy stood in for a failed solver
)


@dataclass(frozen=True)
class ContactEvent:
    """Agent ``agent`` exchanged views with ``members`` at the start of its turn in ``step``."""

    step: int
    agent: int
    members: tuple[int, ...]


@dataclass(frozen=True, eq=False)
class ExplorationResult:
    """Everything one run of Algorithm 1 produced.

    Attributes
    ----------
    scenario : Scenario
        The scenario run (its ``readings`` say which readings were used).
    solver : str
        Name of the per-step solver.
    samples : ndarray, shape (N, 2)
        The sample points ``y_j``.
    T : int
        The last step at which any agent handed out mass.
    steps_per_agent : tuple of int
        How many steps each agent took (handed out mass).
    status : str
        ``"completed"``, or ``"solver_failed"`` when the run stopped early.
    message : str
        Why it stopped, when it did not complete.
    steps : dict of str to ndarray
        The per-step table by column (see :data:`STEP_COLUMNS`), rows ordered
        by (step, agent) as they happened.
    contacts : tuple of ContactEvent
        Every exchange of views, in order.
    final_weights : ndarray, shape (n_agents, N), int64
        Each agent's view at the end, in units of ``1/(M*N)``.
    depleted_at : ndarray, shape (N,), int64
        The step at which some agent's view of each sample first reached zero
        (``-1`` if never).
    timings : dict of str to float
        ``wall_seconds`` and the seconds spent in each stage.
    path : str
        The speed path that ran (:mod:`otbench.engine.paths`): ``"indexed"``, ``"compiled"``,
        ``"reference"``, or ``"reference (numpy only)"`` where ``path="auto"`` ran the numpy
        reference with no compiled kernel at all; empty for a result not made by ``explore``.
    path_reason : str
        Why that path (e.g. ``"its kernels are in numba's cache"``, ``"asked for"``).
    """

    scenario: Scenario
    solver: str
    samples: np.ndarray
    T: int
    steps_per_agent: tuple[int, ...]
    status: str
    message: str
    steps: dict[str, np.ndarray]
    contacts: tuple[ContactEvent, ...]
    final_weights: np.ndarray
    depleted_at: np.ndarray
    timings: dict[str, float] = field(default_factory=dict)
    path: str = ""
    path_reason: str = ""

    # -- views of the table ---------------------------------------------
    def _agent_rows(self, agent: int) -> np.ndarray:
        if not 0 <= agent < self.scenario.n_agents:
            raise InputError(f"agent must be in [0, {self.scenario.n_agents - 1}], got {agent}")
        return np.flatnonzero(self.steps["agent"] == agent)

    def positions(self, agent: int) -> np.ndarray:
        """Positions ``x^k_0, x^k_1, ...`` of one agent, shape ``(steps + 1, 2)``."""
        rows = self._agent_rows(agent)
        return np.column_stack([self.steps["x"][rows], self.steps["y"][rows]])

    def w_ub(self, agent: int) -> tuple[np.ndarray, np.ndarray]:
        """``(steps, W_UB)`` of one agent, from step 0, at the steps where W_UB was computed.

        (``explore(..., w_ub_every=k)`` computes it every k-th step and at each
        agent's last; the table holds NaN at the other rows.)
        """
        rows = self._agent_rows(agent)
        rows = rows[~np.isnan(self.steps["w_ub"][rows])]
        return self.steps["step"][rows], self.steps["w_ub"][rows]

    def final_w_ub(self) -> list[float]:
        """Each agent's ``W_UB^k(T)`` (Theorem 1, eq. 7) at the end of the run, in mass x distance.

        ``W_UB^k(T) = sum_{q in N_k} [sum_{i<=T} W~^q(i) + sum_j n^q_T(y_j) ||x^q_T - y_j||]``
        with the views :attr:`final_weights`, each agent's last position and,
        under ``readings.bound = "component"``, ``k``'s contact group at those
        positions (who is present as in the run). This is not the last logged
        ``w_ub`` of the table where a merge emptied (or shrank) an agent's view
        after its last step: the table's value used the view before that merge.
        """
        sc = self.scenario
        cum = [sum(self.steps["w_tilde"][self._agent_rows(q)].tolist()) for q in range(sc.n_agents)]  # (in step order)
        ends = [tuple(self.positions(q)[-1]) for q in range(sc.n_agents)]
        rest = [float(np.dot(self.final_weights[q], np.hypot(self.samples[:, 0] - x, self.samples[:, 1] - y)))
                * sc.unit_scale for q, (x, y) in enumerate(ends)]
        return [sum(cum[q] + rest[q] for q in self._bound_group(k, ends)) for k in range(sc.n_agents)]

    def _bound_group(self, k: int, ends: list[tuple[float, float]]) -> list[int]:
        """``N_k`` at ``T``: ``k`` alone (``bound = "own"``) or its contact group at the final positions."""
        from .contact_graph import contact_group

        rd = self.scenario.readings
        if rd.bound == "own":
            return [k]
        present = [rd.finished_agents_communicate or bool(self.final_weights[q].any()) for q in range(len(ends))]
        present[k] = True
        return contact_group(k, ends, present, self.scenario.r_comm, rd.comm)

    def to_frame(self):
        """The per-step table as a pandas DataFrame."""
        import pandas as pd

        return pd.DataFrame({c: self.steps[c] for c in STEP_COLUMNS})

    def contacts_frame(self):
        """The contact events as a DataFrame (members as a space-separated string)."""
        import pandas as pd

        return pd.DataFrame(
            {
                "step": [e.step for e in self.contacts],
                "agent": [e.agent for e in self.contacts],
                "members": [" ".join(map(str, e.members)) for e in self.contacts],
            },
            columns=["step", "agent", "members"],
        )

    @property
    def first_contact_t(self) -> int | None:
        """The first step with any exchange of views (``None`` if none)."""
        return self.contacts[0].step if self.contacts else None

    def first_contact_pairs(self) -> dict[tuple[int, int], int]:
        """For each pair of agents, the first step they were in one exchange."""
        out: dict[tuple[int, int], int] = {}
        for e in self.contacts:
            for i, a in enumerate(e.members):
                for b in e.members[i + 1 :]:
                    out.setdefault((a, b), e.step)
        return out

    def summary(self) -> dict[str, Any]:
        """A JSON-ready summary of the run."""
        sc = self.scenario
        agent_steps = int(sum(self.steps_per_agent))
        wall = float(self.timings.get("wall_seconds", math.nan))
        return {
            "T": int(self.T),
            "steps_per_agent": [int(s) for s in self.steps_per_agent],
            "first_contact_t": self.first_contact_t,
            "first_contact_pairs": {f"{a}-{b}": s for (a, b), s in sorted(self.first_contact_pairs().items())},
            "final_w_ub": self.final_w_ub(),
            "wall_seconds": wall,
            "seconds_per_agent_step": wall / agent_steps if agent_steps else math.nan,
            "status": self.status,
            "message": self.message,
            "solver": self.solver,
            "n_agents": sc.n_agents,
            "M": sc.M,
            "N": sc.N,
            "bounds_on_T": {"all_in_contact": math.ceil(sc.M / sc.n_agents), "no_contact": sc.M},
            "readings": sc.readings.to_dict(),
            "timings": dict(self.timings),
            "path": self.path,
            "path_reason": self.path_reason,
            "scenario": sc.to_dict(),
        }
