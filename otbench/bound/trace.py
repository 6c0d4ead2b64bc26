"""Theorem 1 checked literally at every step of a run: the true W beside ``W_UB``, per agent and for the team.

:func:`bound_trace` runs one exploration with a :class:`Recorder` observer and
then, step after step, certifies the true W of each series (``docs/bound.md``):

``"literal"`` (agent ``k`` at its step ``t``)
    Assumption 1 as written: ``x_1 .. x_t`` with ``1/M`` each plus the unspent
    ``1 - t/M`` at ``x_t``, against the whole reference; the bound is the
    engine's ``W_UB^k(t)`` (eq. 7). It holds until a merge removes from the view
    what others covered; the trace counts where it fails.
``"assumption1"`` and ``"empirical"`` (the team, ``agent = -1``, after every agent's turn of step ``t``)
    The team's measures of :data:`otbench.bound.team.TEAM_READINGS` against
    the reference; the bound is :func:`otbench.bound.team.team_bound`.

Each step's W is first bounded by the interval the last exact solve carries
(:class:`otbench.bound.incremental.IncrementalCertificate`, which c-transforms
only the rows that changed); a solve happens only where that interval leaves the verdict
(``W <= bound`` or not) open or is wider than ``rtol`` of W (``team_rtol`` for
the team's series, whose bound is far enough from W that 1 % tells it): by
default re-solved from the carried plan support and potentials
(:class:`otbench.bound.resolve.WarmSolve`, certified by the certificate module), with
any registered exact transport solver where that leaves the gap open.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checks import check_choice, check_int
from ..errors import InputError
from ..transport.carry import CarriedCertificate
from .incremental import IncrementalCertificate
from ..transport.problem import TransportProblem
from .observer import check_exact_solver, verdict
from .resolve import check_warm, settled, warm_row
from .team import TEAM_READINGS, team_bound, team_masses

__all__ = ["Recorder", "BoundTrace", "bound_trace", "agent_series", "team_series", "team_bound_table",
           "check_rtol", "certify_series", "SERIES", "COLUMNS", "CARRIES"]

#: Every series a trace can hold: the per-agent literal reading and the team's two.
SERIES = ("literal",) + TEAM_READINGS
#: Columns of :attr:`BoundTrace.frame`.
COLUMNS = ("step", "agent", "reading", "w", "w_lower", "w_upper", "bound", "ratio", "violation", "decided",
           "solved", "refined", "contact", "routing", "seconds")


class Recorder:
    """Observer that keeps what a trace needs from each agent-step (positions, hand-outs, merges, ``W_UB``).

    ``contact[i]`` is whether the acting agent's view lost mass to an exchange
    (its own, or one another agent started) since its previous turn: what can
    make ``W_UB`` fall below the literal W. ``merged_after_last`` says the same
    for each agent between its last turn and the end of the run.

    Parameters
    ----------
    starts : array, shape (n_agents, 2)
        The agents' start positions.
    M : int
        Robot points per agent (``>= 1``; ``InputError`` naming ``M`` otherwise).
    """

    def __init__(self, starts, M: int) -> None:
        self.starts = np.array(starts, dtype=np.float64)
        self.M = check_int("M", M)
        self.step: list[int] = []
        self.agent: list[int] = []
        self.position: list[tuple[float, float]] = []
        self.indices: list[np.ndarray] = []
        self.units: list[np.ndarray] = []
        self.contact: list[bool] = []
        self.w_ub: list[float] = []
        self._after_turn: np.ndarray | None = None  # each agent's view total right after its last turn
        self._now: np.ndarray | None = None  # every agent's view total after the latest agent-step

    def __call__(self, state) -> None:
        k = state.agent
        totals = np.asarray(state.views).sum(axis=1)
        if self._after_turn is None:  # views start full: M units on each of the N samples
            self._after_turn = np.full(len(totals), self.M * np.asarray(state.views).shape[1], dtype=np.int64)
        units = np.array(state.plan.units, dtype=np.int64)
        self.contact.append(bool(totals[k] < self._after_turn[k] - int(units.sum())))
        self._after_turn[k] = totals[k]
        self._now = totals
        self.step.append(state.step)
        self.agent.append(k)
        self.position.append(tuple(state.position))
        self.indices.append(np.array(state.plan.indices, dtype=np.int64))
        self.units.append(units)
        self.w_ub.append(float(state.w_ub))

    @classmethod
    def for_scenario(cls, scenario) -> Recorder:
        """A recorder for ``scenario``'s agents and budget."""
        return cls(scenario.starts, scenario.M)

    @property
    def merged_after_last(self) -> np.ndarray:
        """Per agent: whether its view lost mass to an exchange after its last turn."""
        if self._now is None:
            return np.zeros(len(self.starts), bool)
        return self._now < self._after_turn


@dataclass(frozen=True)
class _Item:
    """One step of one series: its problem and its bound."""

    step: int
    agent: int
    reading: str
    problem: TransportProblem
    bound: float
    contact: bool
    routing: float = math.nan


def agent_series(rec: Recorder, k: int, samples: np.ndarray, M: int, every: int = 1, final=None):
    """Agent ``k``'s literal problems (Assumption 1), every ``every``-th of its steps, and ``W_UB^k``.

    Row 0 is the unspent mass ``1 - t/M`` at ``x_t``; rows ``1 .. t`` are ``x_1 .. x_t`` with ``1/M``.
    ``final = (T, W_UB^k(T))`` (:meth:`ExplorationResult.final_w_ub`) adds the run's end: after its last
    step the agent's W no longer changes, but a merge may still lower its bound, so its last row, at
    ``T``, carries ``W_UB^k(T)`` (a row at ``T`` is added if the agent stopped earlier).

    Parameters
    ----------
    rec : Recorder
        The run's record.
    k : int
        The agent.
    samples : array, shape (N, 2)
        The reference (``1/N`` each).
    M : int
        Robot points per agent.
    every : int
        Keep every ``every``-th step of the agent (and its last).
    final : (int, float), optional
        ``(T, W_UB^k(T))`` of the run's end.

    Yields
    ------
    _Item
        One step's :class:`~otbench.transport.TransportProblem` and its bound ``W_UB^k(t)`` (eq. 7).
    """
    rows = [i for i, a in enumerate(rec.agent) if a == k]
    N = len(samples)
    b = np.full(N, 1.0 / N)
    pts = np.array([rec.position[i] for i in rows]).reshape(-1, 2)
    for t in range(1, len(rows) + 1):
        if t % every and t != len(rows):
            continue
        i = rows[t - 1]
        x = np.vstack([pts[t - 1: t], pts[:t]])
        a = np.concatenate([[max(0.0, 1.0 - t / M)], np.full(t, 1.0 / M)])
        a *= 1.0 / a.sum()  # (t > M cannot happen for one budget; this keeps the total at 1 to rounding)
        item = _Item(rec.step[i], k, "literal", TransportProblem(x, a, samples, b), rec.w_ub[i], rec.contact[i])
        if t == len(rows) and final is not None:
            T, bound = final
            merged = bool(rec.merged_after_last[k])
            if rec.step[i] == T:
                item = _Item(T, k, "literal", item.problem, float(bound), item.contact or merged)
            else:
                yield item
                item = _Item(T, k, "literal", item.problem, float(bound), merged)
        yield item


def _handout_tables(rec: Recorder, samples: np.ndarray, M: int, N: int):
    unit = 1.0 / (M * N)
    entry_row = np.concatenate([np.full(len(ix), r, np.int64) for r, ix in enumerate(rec.indices)])
    entry_col = np.concatenate(rec.indices) if rec.indices else np.empty(0, np.int64)
    entry_mass = np.concatenate(rec.units).astype(np.float64) * unit if rec.units else np.empty(0)
    pos = np.asarray(rec.position, dtype=np.float64).reshape(-1, 2)
    d = np.hypot(pos[entry_row, 0] - samples[entry_col, 0], pos[entry_row, 1] - samples[entry_col, 1])
    n = len(rec.step)
    return (entry_row, entry_col, entry_mass, np.bincount(entry_row, entry_mass, minlength=n),
            np.bincount(entry_row, entry_mass * d, minlength=n), pos)


def _scalings(w: float, m: np.ndarray) -> tuple[np.ndarray, ...]:
    """How much of its hand-out each robot point sends: at most all of it (``min(1, w/m)``, the rest left at
    the point), or all of its mass along the hand-out's pattern (``w/m``); a point that handed out nothing
    sends nothing. One scaling when the two coincide (no point handed out less than ``w``)."""
    ratio = np.divide(w, m, out=np.zeros(len(m)), where=m > 0)
    capped = np.minimum(1.0, ratio)
    return (ratio,) if np.array_equal(capped, ratio) else (capped, ratio)


def _team_steps(rec: Recorder, reading: str, samples: np.ndarray, M: int, every: int, routing: str):
    """``(t, robot points, robot masses, bound, routing part, contact)`` after every agent's turn of step ``t``."""
    check_choice("reading", reading, TEAM_READINGS)
    N, n_agents = len(samples), len(rec.starts)
    e_row, e_col, e_mass, m_row, cost_row, pos = _handout_tables(rec, samples, M, N)
    steps, agents = np.asarray(rec.step), np.asarray(rec.agent)
    rows_of = [np.flatnonzero(agents == k) for k in range(n_agents)]
    contact_at = np.zeros(int(steps.max()) + 1 if len(steps) else 1, bool)
    contact_at[steps[np.asarray(rec.contact, bool)]] = True
    last = int(steps.max()) if len(steps) else 0
    for t in range(1, last + 1):
        if t % every and t != last:
            continue
        P = int(np.searchsorted(steps, t, side="right"))  # rows are in step order
        here, taken = rec.starts.copy(), np.zeros(n_agents, np.int64)
        for k, rows in enumerate(rows_of):
            taken[k] = int(np.searchsorted(rows, P))
            if taken[k]:
                here[k] = pos[rows[taken[k] - 1]]
        w, u = team_masses(reading, taken, M)
        sel = e_row < P
        src = np.vstack([here, pos[:P]])
        bound, part = math.inf, math.nan
        for f in _scalings(w, m_row[:P]):  # each a feasible plan: keep the cheaper
            supplied = np.bincount(e_col[sel], e_mass[sel] * f[e_row[sel]], minlength=N)
            src_mass = np.concatenate([u, np.maximum(w - f * m_row[:P], 0.0)])
            b_f, r_f = team_bound(samples, supplied, src, src_mass, float(np.dot(f, cost_row[:P])), n_agents,
                                  routing=routing)
            if b_f < bound:
                bound, part = b_f, r_f
        yield t, src, np.concatenate([u, np.full(P, w)]), bound, part, bool(contact_at[t])


def team_series(rec: Recorder, reading: str, samples: np.ndarray, M: int, every: int = 1):
    """The team's problems under ``reading`` after every agent's turn of each ``every``-th step, and the team bound.

    Rows ``0 .. n_agents-1`` are the agents' unspent masses at their positions
    (zero under ``"empirical"``), then the placed robot points in the order placed.

    Parameters
    ----------
    rec : Recorder
        The run's record.
    reading : str
        One of :data:`otbench.bound.team.TEAM_READINGS`.
    samples : array, shape (N, 2)
        The reference (``1/N`` each).
    M : int
        Robot points per agent.
    every : int
        Keep every ``every``-th step (and the last).

    Yields
    ------
    _Item
        One step's team problem and the team bound (:func:`otbench.bound.team.team_bound`).
    """
    b = np.full(len(samples), 1.0 / len(samples))
    for t, src, a, bound, part, contact in _team_steps(rec, reading, samples, M, every, "best"):
        yield _Item(t, -1, reading, TransportProblem(src, a, samples, b), bound, contact, part)


def team_bound_table(rec: Recorder, samples, M: int, reading: str = "empirical", *, every: int = 1,
                     routing: str = "best"):
    """The team bound of ``docs/bound.md`` (T) at every (``every``-th) step of a recorded run, without exact W.

    Parameters
    ----------
    rec : Recorder
        The observer that was passed to :func:`otbench.explore`.
    samples : array, shape (N, 2)
    M : int
        The scenario's robot-point budget.
    reading : {"assumption1", "empirical"}
        Which team measure the bound is for.
    every : int
    routing : {"best", "tree"}
        :func:`otbench.bound.team.routing_cost`'s choice: ``"tree"`` is the
        quadtree alone (O(N log N) per step), ``"best"`` also tries the grids and
        the exact routing of the unspent masses.

    Returns
    -------
    pandas.DataFrame
        ``step``, ``bound``, ``routing`` (its routing part), ``contact``.
    """
    import pandas as pd

    check_int("every", every)
    Y = np.asarray(samples, dtype=np.float64)
    rows = [(t, bound, part, contact) for t, _, _, bound, part, contact in _team_steps(rec, reading, Y, M, every,
                                                                                           routing)]
    return pd.DataFrame(rows, columns=["step", "bound", "routing", "contact"])


#: Parameters of the quick re-solve tried before a full exact solve (``max_rounds``, ``k``: solvers with
#: ``max_rounds``, the cold path; ``k``, ``warm_rounds``: the warm path).
#: Measured on the paper preset (CPU, the first 300-500 steps of a series, one core shared): ``k = 10``
#: settles 149 of 150 undecided ``assumption1`` steps at half the cost of full solves (8-10 s against
#: 15.6 s), and the ``empirical`` series in 29 s against 46 s with ``k = 5``; on the literal series the
#: two are level (17-18 s). ``k = 5`` is pathological on ``assumption1``'s three heavy unspent rows
#: (149 s against 8 s), ``k = 20`` slower (12.7 s). ``warm_rounds``: the rounds of the warm re-solve's quick
#: try (:func:`otbench.bound.resolve.warm_row`). Measured on the whole paper preset (one core, the other busy
#: with the other series): two rounds certify the ``empirical`` series in 31.0 s against 38.8 s with one (424
#: quick re-solves and 1 exact against 533 and 25), ``assumption1`` in 16.9 against 17.7 s; three, 43.8 and 20.1 s.
QUICK = {"max_rounds": 1, "k": 10, "warm_rounds": 2}


def _solve(problem, solver, carried, quick: bool = False, potentials: bool = False):
    """Solve ``problem`` (warm-started where the solver can be) and carry its plan and potentials.

    ``quick``: one round of a shortlist solver (:data:`QUICK`) on the carried plan's support plus
    few new arcs: a certified interval, not necessarily closed. ``potentials``: also start it from the
    carried ``(u, v)`` (``potentials_init``, where the solver takes it).
    """
    from ..registry import get_solver

    accepts = get_solver(solver).parameters
    params = {k: v for k, v in QUICK.items() if k in accepts and k != "warm_rounds"} if quick else {}
    if "plan_init" in accepts and carried.ready:
        params["plan_init"] = carried.plan_init(problem)
    if potentials and "potentials_init" in accepts and carried.ready:
        params["potentials_init"] = (carried.u, carried.v)
    from ..transport import solve

    res = solve(problem, solver, **params)
    if res.plan is None or res.potentials is None:
        raise RuntimeError(f"solver {solver!r} returned no plan or potentials to carry: {res.message}")
    if isinstance(carried, IncrementalCertificate):
        carried.keep(problem, res.plan, res.potentials)
    else:
        carried.keep(problem, res.plan, res.potentials[1])
    return res


def _row(it, w, lower, upper, decided, violation, solved, refined, seconds) -> dict[str, Any]:
    return {"step": it.step, "agent": it.agent, "reading": it.reading, "w": w, "w_lower": lower,
            "w_upper": upper, "bound": it.bound,
            "ratio": it.bound / w if w > 0 else (1.0 if it.bound == 0 else math.inf),
            "violation": violation, "decided": decided, "solved": solved, "refined": refined,
            "contact": it.contact, "routing": it.routing, "seconds": seconds}


#: How the interval is carried from one step to the next: ``"incremental"`` (:class:`IncrementalCertificate`:
#: only new and moved rows c-transformed) or ``"full"`` (:class:`~otbench.transport.carry.CarriedCertificate`:
#: c-transforms over all pairs at every step, the method before; kept for the benchmark's comparison).
CARRIES = ("incremental", "full")


def certify_series(items, *, solver: str = "emd-shortlist", rtol: float = 2e-3, tol: float = 1e-9,
                   quick: bool = True, on_row=None, carry: str = "incremental",
                   warm: bool | None = None) -> list[dict[str, Any]]:
    """Certify each item's W: the carried interval, a quick re-solve, or an exact solve, the first that decides.

    1. The interval carried from the last solve (:class:`IncrementalCertificate`, or
       :class:`CarriedCertificate` with ``carry = "full"``).
    2. ``quick``: a quick re-solve warm-started from the carried plan (``refined``), whose certified interval
       is kept if it decides: with ``warm``, the first ``QUICK["warm_rounds"]`` rounds of
       :class:`otbench.bound.resolve.WarmSolve` (the carried support and potentials); else, for a solver with
       ``max_rounds`` (``emd-shortlist``), its one-round solve (:data:`QUICK`).
    3. An exact solve (``solved``): with ``warm``, the same rounds continued until the all-pairs check
       finds no arc to add, taken where its certificate closes the gap to 1e-9; else (and where that gap
       stays open) ``solver`` (with ``warm``, started from the carried potentials).

    A row's ``w`` is the solve's value where ``solved``, else the midpoint of
    the certified interval (within ``rtol`` of W, relative to ``w_upper``).

    Parameters
    ----------
    items : iterable of _Item
        A series (:func:`agent_series`, :func:`team_series`).
    solver : str
        A registered exact transport solver (:func:`otbench.transport.solve`).
    rtol : float
        Largest relative width of an interval accepted without a solve.
    tol : float
        Slack of the verdict (:func:`otbench.bound.observer.verdict`).
    quick : bool
        Try the quick re-solve (:data:`QUICK`) first.
    on_row : callable, optional
        Called with each row once it is certified.
    carry : {"incremental", "full"}
        How the interval is carried between solves (:data:`CARRIES`).
    warm : bool, optional
        Re-solve from the carried plan support and potentials (:func:`~otbench.bound.resolve.warm_row`: the shortlist's rounds,
        POT's simplex started from the carried ``(u, v)``, every interval from
        :func:`otbench.transport.certificate.certify`), falling back to ``solver`` where its gap stays
        open; ``False``: every re-solve by ``solver`` (``plan_init`` the carried plan). ``True`` needs
        ``carry = "incremental"`` (the carry that holds both potentials); ``None`` (default): warm with it,
        not with ``"full"``.

    Returns
    -------
    list of dict
        One row per item, the columns of :data:`COLUMNS`.
    """
    from ..registry import get_solver

    check_choice("carry", carry, CARRIES)
    warm = check_warm(warm, carry)

    can_quick = quick and "max_rounds" in get_solver(solver).parameters
    carried, out = (IncrementalCertificate() if carry == "incremental" else CarriedCertificate()), []
    for it in items:
        t0 = time.perf_counter()
        lower, upper = carried.interval(it.problem)
        done, decided, violation = settled(lower, upper, it.bound, tol, rtol)
        w, solved, refined = 0.5 * (lower + upper), False, False
        if not done and warm and carried.ready:
            w, lower, upper, decided, violation, solved, refined, done = warm_row(
                it, carried, lower, upper, tol, rtol, quick, QUICK['k'], QUICK['warm_rounds'])
        if not done and can_quick and carried.ready and not warm:
            res = _solve(it.problem, solver, carried, quick=True)
            refined, lower, upper = True, max(lower, res.lower), min(upper, res.upper)
            done, decided, violation = settled(lower, upper, it.bound, tol, rtol)
            w = 0.5 * (lower + upper)
        if not done:
            res = _solve(it.problem, solver, carried, potentials=warm and carried.ready)
            if not res.certified:
                raise RuntimeError(f"exact solver {solver!r} did not certify step {it.step}: {res.message}")
            w, lower, upper, solved = res.value, max(lower, res.lower), min(upper, res.upper), True
            decided, violation = verdict(lower, upper, it.bound, tol)
        out.append(_row(it, w, lower, upper, decided, violation, solved, refined, time.perf_counter() - t0))
        if on_row is not None:
            on_row(out[-1])
    return out


def check_rtol(field: str, value) -> float:
    """``value`` as a float, or an ``InputError`` naming ``field`` unless it is a number in ``[0, 1)``.

    Parameters
    ----------
    field : str
        The name the error gives it (``"--rtol"`` on the command line).
    value : object
        The relative tolerance given.

    Returns
    -------
    float
    """
    if isinstance(value, bool) or not (isinstance(value, (int, float)) and 0 <= value < 1):
        raise InputError(f"{field} must be a number in [0, 1), got {value!r}")
    return float(value)


def _selected(n: int, every: int) -> int:
    """How many of the steps ``1 .. n`` a series keeps: every ``every``-th and the last."""
    return n // every + (1 if n % every else 0) if n else 0


def _row_count(rec: Recorder, series, every: int, T: int) -> int:
    agents = np.asarray(rec.agent)
    steps = np.asarray(rec.step)
    total = 0
    for s in series:
        if s != "literal":
            total += _selected(T, every)
            continue
        for k in range(len(rec.starts)):
            mine = steps[agents == k]
            total += _selected(len(mine), every) + (1 if len(mine) and mine[-1] < T else 0)
    return total


@dataclass(frozen=True)
class BoundTrace:
    """A run's trace: one row per (series, step), and how long each part took.

    Attributes
    ----------
    frame : pandas.DataFrame
        :data:`COLUMNS`; ``agent = -1`` for the team.
    seconds : dict
        ``explore``, ``certify`` (all series) and per series.
    params : dict
        What produced it (solver, rtol, every, readings).
    """

    frame: Any
    seconds: dict = field(default_factory=dict)
    params: dict = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """Per series: steps, exact solves, literal violations and the largest excess, tightness (median/max ratio)."""
        out = {}
        for (agent, reading), g in self.frame.groupby(["agent", "reading"], sort=True):
            key = f"team/{reading}" if agent < 0 else f"agent {agent}/{reading}"
            excess = (g["w_lower"] - g["bound"]).clip(lower=0)
            out[key] = {"steps": int(len(g)), "solved": int(g["solved"].sum()), "refined": int(g["refined"].sum()),
                        "violations": int(g["violation"].sum()), "undecided": int((~g["decided"]).sum()),
                        "max_excess": float(excess.max()),
                        "first_violation_step": int(g.loc[g["violation"], "step"].min()) if g["violation"].any()
                        else None,
                        "ratio_median": float(g["ratio"].median()), "ratio_max": float(g["ratio"].max()),
                        "ratio_min": float(g["ratio"].min())}
        return out


def bound_trace(scenario, samples=None, *, series=SERIES, solver: str = "emd-shortlist", rtol: float = 2e-3,
                team_rtol: float = 1e-2, every: int = 1, progress=None, carry: str = "incremental",
                warm: bool | None = None, **explore_kw) -> BoundTrace:
    """Run ``scenario`` once and certify the true W beside each bound at every (``every``-th) step.

    Parameters
    ----------
    scenario : Scenario
    samples : array, shape (N, 2), optional
        Default: :func:`otbench.scenario.draw_samples`.
    series : sequence of str
        Among :data:`SERIES`: ``"literal"`` (every agent) and the team readings.
    solver : str
        A registered exact transport solver for the steps the carried interval does not decide.
    rtol : float
        Largest relative width ``(w_upper - w_lower) / w_upper`` accepted without a
        solve in the per-agent literal series, in ``[0, 1)``.
    team_rtol : float
        The same for the team's series.
    every : int
        Trace every ``every``-th step of each series (and always its last).
    progress : callable, optional
        ``progress(done, total)`` after each row is certified (``total`` is
        known once the exploration has run).
    carry : {"incremental", "full"}
        How intervals are carried between solves (:func:`certify_series`).
    warm : bool, optional
        Re-solve from the carried plan and potentials (:func:`certify_series`; default: with
        ``carry = "incremental"``).
    **explore_kw
        Passed to :func:`otbench.explore`.

    Returns
    -------
    BoundTrace
    """
    import pandas as pd

    from ..engine import explore
    from ..scenario import draw_samples

    series = tuple(check_choice("series", s, SERIES) for s in series)
    check_int("every", every)
    check_rtol("rtol", rtol)
    check_rtol("team_rtol", team_rtol)
    check_exact_solver(solver)
    check_choice("carry", carry, CARRIES)
    warm = check_warm(warm, carry)
    if explore_kw.get("w_ub_every", 1) != 1:
        raise InputError(f"w_ub_every must be 1 for a trace (W_UB at every step), got {explore_kw['w_ub_every']!r}")
    explore_kw["w_ub_every"] = 1
    Y = np.asarray(draw_samples(scenario) if samples is None else samples, dtype=np.float64)
    rec = Recorder.for_scenario(scenario)
    t0 = time.perf_counter()
    result = explore(scenario, Y, observers=[rec], **explore_kw)
    seconds = {"explore": time.perf_counter() - t0}
    final = result.final_w_ub()
    groups = {s: ([agent_series(rec, k, Y, scenario.M, every, (result.T, final[k])) for k in range(len(final))]
                  if s == "literal" else [team_series(rec, s, Y, scenario.M, every)]) for s in series}
    total = _row_count(rec, series, every, result.T)
    done = [0]

    def on_row(row):
        done[0] += 1
        if progress is not None:
            progress(done[0], total)

    rows = []
    for s in series:
        t1 = time.perf_counter()
        for g in groups[s]:
            rows += certify_series(g, solver=solver, rtol=rtol if s == "literal" else team_rtol, on_row=on_row,
                                   carry=carry, warm=warm)
        seconds[s] = time.perf_counter() - t1
    seconds["certify"] = sum(seconds[s] for s in series)
    frame = pd.DataFrame(rows, columns=list(COLUMNS))
    return BoundTrace(frame, seconds, {"solver": solver, "rtol": rtol, "team_rtol": team_rtol, "every": every,
                                       "series": list(series), "warm": warm})
