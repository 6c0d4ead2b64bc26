"""The explicit state of one run of Algorithm 1, what a turn produces, and what observers see.

:class:`RunState` holds everything the loop of :func:`otbench.engine.explore`
reads and writes that is not a speed path's private index: positions, the
mass each agent's view still holds, who has finished, the running sums of
``W~`` (Theorem 1), the contact events and the per-step table. The views
themselves (``views``, integer units) are created here too and shared with
the speed path, which is the only code that changes them.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .._checks import check_int
from ..errors import InputError
from ..result import STEP_COLUMNS, ContactEvent, ExplorationResult
from ..scenario import Scenario
from ..steplp import StepLPResult, StepProblem

__all__ = ["RunState", "Turn", "StepState", "Observer", "resolve_w_ub_every", "W_UB_EVERY_N"]

#: ``w_ub_every="auto"`` logs W_UB at every step up to this many samples, and at every
#: ``ceil(N / W_UB_EVERY_N)``-th step above (see :func:`resolve_w_ub_every`).
W_UB_EVERY_N = 5_000

#: dtype of each column of the per-step table.
_COLUMN_DTYPES = {
    "step": np.int64,
    "agent": np.int64,
    "x": np.float64,
    "y": np.float64,
    "goal": np.int64,
    "n_candidates": np.int64,
    "handed_units": np.int64,
    "w_tilde": np.float64,
    "w_ub": np.float64,
    "view_mass": np.float64,
    "fallback": np.bool_,
}


def resolve_w_ub_every(w_ub_every: int | str, N: int) -> int:
    """Every how many steps W_UB is computed: ``w_ub_every`` itself, or for ``"auto"`` by ``N``.

    ``"auto"`` is ``ceil(N / W_UB_EVERY_N)``: every step up to ``N = 5000``
    (the paper's ``N = 1600`` included), every 20th at ``N = 100,000``, so that
    the bound's O(N) sum costs about the same per step at every size (a few
    microseconds: about 2 ns per sample still holding weight).
    """
    if isinstance(w_ub_every, str):
        if w_ub_every != "auto":
            raise InputError(f"w_ub_every must be 'auto' or an integer >= 1, got {w_ub_every!r}")
        return max(1, -(-N // W_UB_EVERY_N))
    return check_int("w_ub_every", w_ub_every, low=1)


class Turn(NamedTuple):
    """What one agent's turn of a strategy decided and did (the hand-out already applied).

    ``objective`` is the hand-out's transport cost in units x distance (``W~``
    before scaling); ``candidates``, ``problem`` and ``plan`` are ``None`` on
    paths that do not build them (no observer reads them there). ``failure``
    is a message when the per-step solver failed and the run must stop.
    """

    previous: tuple[float, float]
    position: tuple[float, float]
    goal: int
    n_candidates: int
    mass: int
    objective: float
    fallback: bool = False
    candidates: np.ndarray | None = None
    problem: StepProblem | None = None
    plan: StepLPResult | None = None
    failure: str | None = None


class RunState:
    """Everything one run of Algorithm 1 keeps between agent turns.

    Attributes
    ----------
    scenario : Scenario
    samples : ndarray, shape (N, 2)
        The sample points ``y_j``.
    views : ndarray, shape (n_agents, N), int64
        Each agent's view ``n^k_t(y_j)`` in integer units (``M`` per sample at the start).
    totals : list of int
        The units each view still holds (``views[k].sum()``, kept incrementally).
    positions : list of (float, float)
        ``x^k_t``.
    done : list of bool
        Whether each agent has finished (its view is all zero).
    present : ndarray of bool
        Who takes part in the contact graph (not done, or finished agents communicate).
    cum_w_tilde : list of float
        ``sum_{i<=t} W~^k(i)`` (Theorem 1's first term), in mass x distance.
    """

    def __init__(self, scenario: Scenario, samples: np.ndarray):
        sc = scenario
        self.scenario, self.samples = sc, samples
        self.n_agents, self.N, self.M = sc.n_agents, sc.N, sc.M
        self.unit = sc.unit_scale
        self.cap = sc.N  # a full step hands out N units
        self.views = np.full((sc.n_agents, sc.N), sc.M, dtype=np.int64)
        self.totals = [sc.M * sc.N] * sc.n_agents
        self.positions = [(float(x), float(y)) for x, y in sc.starts]
        self.P = np.array(self.positions, dtype=np.float64).reshape(sc.n_agents, 2)  # (for the contact kernel)
        self.done = [False] * sc.n_agents
        self.present = np.ones(sc.n_agents, np.bool_)
        self.finished_communicate = sc.readings.finished_agents_communicate
        self.own_bound = sc.readings.bound == "own"  # whose terms W_UB^k sums: k's own, or its contact group's
        self.cum_w_tilde = [0.0] * sc.n_agents
        self.steps_per_agent = [0] * sc.n_agents
        self.depleted_at = np.full(sc.N, -1, dtype=np.int64)
        self.contacts: list[ContactEvent] = []
        self.rows: list[tuple] = []
        self.blocks: list[tuple[int, np.ndarray]] = []  # (rows before it, a block of rows: :meth:`add_rows`)
        self.status, self.message = "completed", ""

    def place_arrays(self, views: np.ndarray, depleted_at: np.ndarray, P: np.ndarray) -> None:
        """Keep the run's per-point arrays in the given buffers from now on (a speed path's arenas, which its
        kernels read and write in place): each buffer is filled with the current values and becomes the run's
        ``views``, ``depleted_at`` and ``P``; shapes and dtypes must match. The run stays their owner: every
        stage and observer reads them here, as on any path."""
        for name, buf in (("views", views), ("depleted_at", depleted_at), ("P", P)):
            cur = getattr(self, name)
            if buf.shape != cur.shape or buf.dtype != cur.dtype:
                raise RuntimeError(f"internal error: place_arrays: {name} must be {cur.dtype}{cur.shape}, "
                                   f"got {buf.dtype}{buf.shape}")
            buf[...] = cur
        self.views, self.depleted_at, self.P = views, depleted_at, P

    def finish(self, k: int) -> None:
        """Agent ``k``'s view is empty: it takes no more turns (and leaves the contact graph unless told not to)."""
        self.done[k] = True
        self.present[k] = self.finished_communicate

    def check_step(self, step: int) -> None:
        """A guard: every step hands out N units of at most M*N in each view, so no run passes M steps."""
        if step > self.M and not all(self.done):
            raise RuntimeError(f"internal error: exploration did not end within M = {self.M} steps")

    def fail(self, step: int, k: int, why: str) -> None:
        """The per-step solver failed in agent ``k``'s turn of ``step``: the run stops there."""
        self.status, self.message = "solver_failed", f"step {step}, agent {k}: {why}"

    def record_start(self, w_ub0: list[float]) -> None:
        """The rows of step 0: every agent at its start with its whole view."""
        for k, (x, y) in enumerate(self.positions):
            self.rows.append((0, k, x, y, -1, 0, 0, 0.0, w_ub0[k], 1.0, False))

    def advance(self, k: int, turn: Turn) -> float:
        """Agent ``k`` moved and handed out ``turn.mass`` units: update its state; return ``W~^k`` (mass x distance).

        An agent whose view this empties has finished (it takes no more turns).
        """
        left = self.totals[k] - turn.mass
        self.totals[k] = left
        if left == 0:
            self.finish(k)
        self.positions[k] = position = turn.position
        self.P[k, 0], self.P[k, 1] = position
        self.steps_per_agent[k] += 1
        w_tilde = turn.objective * self.unit
        self.cum_w_tilde[k] += w_tilde
        return w_tilde

    def record(self, step: int, k: int, turn: Turn, w_tilde: float, w_ub: float) -> None:
        """Append the row of this agent-step to the per-step table."""
        x, y = turn.position
        self.rows.append((step, k, x, y, turn.goal, turn.n_candidates, turn.mass, w_tilde, w_ub,
                          self.totals[k] * self.unit, turn.fallback))

    def add_rows(self, block: np.ndarray) -> None:
        """Append rows of the per-step table written elsewhere (a float64 array, one row per agent-step)."""
        self.blocks.append((len(self.rows), block))

    def _table(self) -> np.ndarray:
        """The per-step table as float64: the rows appended one by one and the blocks, in the order they came."""
        n_col, parts, start = len(STEP_COLUMNS), [], 0
        for at, block in [*self.blocks, (len(self.rows), None)]:
            if at > start:  # (one pass in C over the rows' values, exact for these integers (< 2**53))
                rows = itertools.chain.from_iterable(self.rows[start:at])
                parts.append(np.fromiter(rows, np.float64, (at - start) * n_col).reshape(at - start, n_col))
            if block is not None:
                parts.append(block)
            start = at
        return parts[0] if len(parts) == 1 else np.concatenate(parts)

    def result(self, solver: str, timings: dict[str, float]) -> ExplorationResult:
        """The frozen result of the run (the per-step table as read-only columns)."""
        # (one pass in C over the rows' values as float64, exact for these integers (< 2**53), then each column
        # in its own dtype)
        table = self._table()
        steps = {c: table[:, i].astype(_COLUMN_DTYPES[c]) for i, c in enumerate(STEP_COLUMNS)}
        for a in steps.values():
            a.setflags(write=False)
        self.views.setflags(write=False)
        self.depleted_at.setflags(write=False)
        T = int(steps["step"].max()) if len(table) > self.n_agents else 0
        return ExplorationResult(
            scenario=self.scenario,
            solver=solver,
            samples=self.samples,
            T=T,
            steps_per_agent=tuple(self.steps_per_agent),
            status=self.status,
            message=self.message,
            steps=steps,
            contacts=tuple(self.contacts),
            final_weights=self.views,
            depleted_at=self.depleted_at,
            timings=timings,
        )


@dataclass(frozen=True, eq=False)
class StepState:
    """What an observer sees after each agent-step.

    Arrays are read-only views into the engine's state: copy what you keep.

    Attributes
    ----------
    step, agent : int
        Which agent-step this is (steps count from 1).
    previous, position : (float, float)
        Position before and after the move.
    goal : int
        Sample index of the goal point.
    candidates : ndarray
        Candidate sample indices, ordered by (distance, index).
    group : tuple of int
        The agents whose views were exchanged at the start of this turn.
    problem : StepProblem
        The LP (7) that was solved; its ``weights`` are a copy taken before
        the update (``nearest`` is the engine's live buffer).
    plan : StepLPResult
        The plan applied.
    fallback : bool
        Whether greedy stood in for a failed solver.
    w_tilde, w_ub : float
        This step's ``W~^k`` and the bound ``W_UB^k`` after it.
    views : ndarray, shape (n_agents, N)
        Every agent's view after the update (integer units).
    distances : ndarray, shape (n_agents, N)
        Every agent's distances to the samples from its current position.
    positions : tuple of (float, float)
        Every agent's current position.
    cum_w_tilde : tuple of float
        Every agent's ``sum_i W~^q(i)`` so far.
    """

    step: int
    agent: int
    previous: tuple[float, float]
    position: tuple[float, float]
    goal: int
    candidates: np.ndarray
    group: tuple[int, ...]
    problem: StepProblem
    plan: StepLPResult
    fallback: bool
    w_tilde: float
    w_ub: float
    views: np.ndarray
    distances: np.ndarray
    positions: tuple[tuple[float, float], ...]
    cum_w_tilde: tuple[float, ...]


Observer = Callable[[StepState], None]
