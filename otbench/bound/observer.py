"""Checking Theorem 1's bound ``W_UB`` against the true Wasserstein distance, inside the loop.

:class:`BoundObserver` plugs into :func:`otbench.explore` and, every ``every``
steps, builds the true ``W^k(t)`` of the acting agent as a
:class:`~otbench.transport.TransportProblem`, solves it with a registered exact
transport solver through :func:`otbench.transport.solve` and records its
certified interval ``w_lower <= W^k(t) <= w_upper`` (and the value ``w``)
beside ``W_UB^k(t)``.

Which LP is ``W^k(t)``? For one agent the paper is precise (Assumption 1):
the past robot points ``x_1..x_t`` with ``1/M`` each plus the unspent mass
``(M - t)/M`` at ``x_t``, against the ``N`` samples with ``1/N`` each. For
several agents it is not; ``definition`` names the reading (derivations in
``docs/bound.md``):

``"share"`` (default)
    Agent ``k``'s own robot points (``1/M`` each) plus its view's remaining
    mass ``V`` at ``x_t``, against its *share* of the reference: what it handed
    out itself plus what its view still holds, ``nu^k = h^k + n^k_t``. The
    masses agree (``t/M + V``) and the bound's plan is feasible for this LP, so
    ``W <= W_UB`` holds at every step *by construction*: with several agents
    its zero violations are a consistency check of the bookkeeping, not
    evidence for Theorem 1. With one agent this is exactly Assumption 1, and
    ``W <= W_UB`` is Theorem 1.
``"trajectory"``
    Agent ``k``'s own robot points plus ``(M - t)/M`` at ``x_t`` against the
    whole reference (``1/N`` each): how well its trajectory alone matches the
    map. Merges lower ``W_UB`` (the paper's sudden drops) without changing this
    LP, so the bound can fail here; violations are recorded, never clipped.
``"team"``
    The sum of the ``"share"`` measures over ``k``'s contact group, against the
    group's bound (each member's own ``W_UB`` summed: eq. 7 with ``N_k`` the
    group, which ``Readings(bound="component")`` reports); by subadditivity of
    ``W`` the bound holds, again by construction (a consistency check). The
    team's literal W and a bound on it that holds after merges are
    :mod:`otbench.bound.team` and :mod:`otbench.bound.trace`.

Masses are taken in exact integer units (``1/(M*N)`` of the total) and
converted to floats only for the solver.

A violation is *certified*: ``w_lower > W_UB + tol * max(1, |W_UB|)``; a step
whose interval straddles that threshold is recorded as ``decided = False``
(rare: an exact solver's closed interval is at most ``1e-9 W`` wide).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import check_choice, check_int, check_points
from ..engine import StepState
from ..errors import InputError, InputTypeError

__all__ = ["BoundObserver", "BoundRecord", "RECORD_COLUMNS", "DEFINITIONS", "DEFAULT_SOLVER", "share_measures", "check_solver",
           "check_exact_solver", "verdict"]

DEFINITIONS = ("share", "trajectory", "team")

#: The transport solver of the bound checks by default: :func:`otbench.transport.solve`'s ``"exact"``
#: (``"emd"`` when its dense matrices fit the memory budget, else ``"emd-shortlist"``), as ``otbench wasserstein``.
DEFAULT_SOLVER = "exact"


def check_solver(solver, params=None, field: str = "solver") -> dict:
    """Check a bound check's transport solver and its parameters before any run; return the parameters.

    Parameters
    ----------
    solver : str
        ``"exact"`` or a registered, available, exact transport solver (``otbench solvers``).
    params : mapping, optional
        The solver's parameters (for ``"exact"``: valid for both ``"emd"`` and ``"emd-shortlist"``).
    field : str
        The name the error messages give the solver (``"--solver"`` on the command line).

    Returns
    -------
    dict
        ``params`` as a new dict.

    Raises
    ------
    InputError
        ``solver`` not an available exact transport solver (naming ``field`` and the choices), or a
        parameter unknown to it or outside its declared range (naming the parameter and the range).
    """
    from ..registry import get_solver

    if not isinstance(solver, str):
        raise InputTypeError(f"{field} must be a transport solver name, got {type(solver).__name__}")
    if params is None:
        params = {}
    elif not isinstance(params, dict) or not all(isinstance(k, str) for k in params):
        raise InputTypeError(f"{field} parameters must be a dict of name -> value, got {params!r}")
    names = ("emd", "emd-shortlist") if solver == "exact" else (solver,)
    for name in names:
        check_exact_solver(name, field)
        try:
            obj = get_solver(name, **params)  # unknown parameters: InputError naming them and the allowed ones
            obj.check_schema(obj.params)  # a value outside its declared range: naming the parameter and the range
            obj.check(obj.params)
        except InputError as exc:
            raise InputError(f"{field} parameters: {exc}") from None
    return dict(params)


def check_exact_solver(name: str, field: str = "solver") -> None:
    """``InputError`` naming ``field`` unless ``name`` is a registered, available, exact transport solver.

    Cheap when it holds (one look-up in the registry, no version queries): the bound checks call it once per
    observer.

    Parameters
    ----------
    name : str
        A solver name of the registry (``otbench solvers``); ``"exact"`` is not one (see :func:`check_solver`).
    field : str
        What the error calls it (``"--solver"`` on the command line).

    Raises
    ------
    InputError
        Unknown, not a transport solver, not exact (the message lists the exact ones), or unavailable here.
    """
    from ..registry import list_solvers, solver_class
    from ..transport.base import TransportSolver

    try:
        cls = solver_class(name) if isinstance(name, str) else None
    except InputError:
        cls = None
    if cls is not None and issubclass(cls, TransportSolver) and cls.exact:
        return
    infos = {i.name: i for i in list_solvers(problem=None) if i.problem == "transport" and i.exact}
    if name in infos and not infos[name].available:
        raise InputError(f"{field}: {name!r} is unavailable here ({infos[name].reason})")
    raise InputError(f"{field} must be an exact transport solver, one of {', '.join(sorted(infos))}; got {name!r}")


def verdict(lower: float, upper: float, bound: float, tol: float) -> tuple[bool, bool]:
    """``(decided, violation)`` of ``W <= bound`` from a certified interval ``lower <= W <= upper``.

    Decided when the interval lies on one side of ``bound + tol * max(1, |bound|)``;
    a violation is certified (``lower`` above it), never read from a rounded value.

    Parameters
    ----------
    lower, upper : float
        The certified interval of W (:class:`~otbench.transport.TransportResult`).
    bound : float
        The bound checked, e.g. ``W_UB^k(t)`` (eq. 7).
    tol : float
        Relative slack (mass x distance, at least absolute ``tol``).

    Returns
    -------
    (bool, bool)
        ``decided`` and ``violation`` (``violation`` implies ``decided``).
    """
    slack = tol * max(1.0, abs(bound))
    if upper <= bound + slack:
        return True, False
    if lower > bound + slack:
        return True, True
    return False, False


@dataclass(frozen=True)
class BoundRecord:
    """One check: ``W^k(t)``, certified, next to ``W_UB^k(t)``.

    Attributes
    ----------
    step, agent : int
        The step and the agent that acted.
    w : float
        The solver's value of ``W^k(t)`` (within ``[w_lower, w_upper]``).
    w_lower, w_upper : float
        The certified interval ``w_lower <= W^k(t) <= w_upper``
        (:class:`~otbench.transport.TransportResult`).
    status : str
        The solve's status (``"optimal"``: the interval is ``1e-9 W`` wide).
    w_ub : float
        ``W_UB^k(t)`` (eq. 7), or the group's bound for ``"team"``.
    gap : float
        ``W_UB - w``.
    ratio : float
        ``W_UB / w`` (``inf`` when ``w = 0 < W_UB``, 1 when both are 0).
    violation : bool
        Certified: ``w_lower > W_UB + tol * max(1, |W_UB|)``.
    decided : bool
        Whether the interval decides ``W <= W_UB`` (:func:`verdict`).
    solver : str
        The transport solver that solved it (``"exact"`` resolved).
    seconds : float
        Time spent in the solve (certificate included).
    """

    step: int
    agent: int
    w: float
    w_lower: float
    w_upper: float
    status: str
    w_ub: float
    gap: float
    ratio: float
    violation: bool
    decided: bool
    solver: str
    seconds: float


#: Columns of :meth:`BoundObserver.frame`, the fields of :class:`BoundRecord`.
RECORD_COLUMNS = ("step", "agent", "w", "w_lower", "w_upper", "status", "w_ub", "gap", "ratio", "violation",
                  "decided", "solver", "seconds")


def share_measures(
    points: np.ndarray, view: np.ndarray, handed: np.ndarray, N: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The robot and sample masses of the ``"share"`` LP, in units.

    Parameters
    ----------
    points : array, shape (t + 1, 2)
        ``x_0 .. x_t`` of the agent (``x_0`` is the start, not a robot point).
    view : int array, shape (N,)
        The agent's view ``n^k_t``.
    handed : int array, shape (N,)
        What the agent itself has handed to each sample so far.
    N : int
        Units per full step (``1/M`` of mass).

    Returns
    -------
    (x, a, b)
        Robot support ``x_1 .. x_t, x_t``, robot masses in units (``N`` each,
        then the view's total at ``x_t``), sample masses in units
        (``handed + view``).
    """
    t = len(points) - 1
    a = np.full(t + 1, N, dtype=np.int64)
    a[t] = int(view.sum())
    # the last step may have handed out less than N: its robot point holds what it gave
    given = int(handed.sum())
    if t:
        a[t - 1] = given - N * (t - 1)
    x = np.vstack([points[1:], points[-1:]]) if t else points[-1:]
    b = handed + view
    return x, a, b


class BoundObserver:
    """Observer that checks ``W^k(t) <= W_UB^k(t)`` during an exploration.

    Parameters
    ----------
    M, N : int
        The scenario's point counts (units: ``1/(M*N)``).
    samples : array, shape (N, 2)
        The sample points.
    starts : array, shape (n_agents, 2)
        Start positions.
    definition : {"share", "trajectory", "team"}
        Which LP ``W^k(t)`` is (module docstring).
    every : int
        Check every ``every``-th step of each agent (1: all).
    solver : str
        The exact transport solver of :func:`otbench.transport.solve` (default
        :data:`DEFAULT_SOLVER`, ``"exact"``; see :func:`check_solver`).
    params : dict, optional
        That solver's parameters (``otbench solvers``).
    tol : float
        A violation is ``w_lower > W_UB + tol * max(1, |W_UB|)`` (mass x distance), in ``[0, 1)``.

    Raises
    ------
    InputError
        A field outside its range, naming it: ``M``, ``N``, ``every`` (integers ``>= 1``),
        ``samples`` (``N`` finite points), ``starts``, ``definition``, ``solver`` or its parameters, ``tol``.

    Attributes
    ----------
    records : list of BoundRecord
    """

    def __init__(self, *, M, N, samples, starts, definition="share", every=1, solver=DEFAULT_SOLVER, params=None,
                 tol=1e-9):
        self.M = check_int("M", M)
        self.N = check_int("N", N)
        self.definition = check_choice("definition", definition, DEFINITIONS)
        self.every = check_int("every", every)
        self.params = check_solver(solver, params)
        self.solver = solver
        if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not 0 <= tol < 1:
            raise InputError(f"tol must be a number in [0, 1), got {tol!r}")
        self.tol = float(tol)
        self.samples = check_points("samples", samples, n=self.N)
        starts = check_points("starts", starts)
        self.paths = [[tuple(s)] for s in starts]
        self.handed = np.zeros((len(starts), self.N), dtype=np.int64)
        self.records: list[BoundRecord] = []

    @classmethod
    def for_scenario(cls, scenario, samples, **kw) -> BoundObserver:
        """An observer set up for ``scenario`` and its ``samples``.

        Parameters
        ----------
        scenario : Scenario
            Gives ``M``, ``N`` and the starts.
        samples : array, shape (N, 2)
            The run's sample points.
        **kw
            The other parameters of :class:`BoundObserver` (``definition``, ``every``, ``solver``, ``params``, ``tol``).

        Returns
        -------
        BoundObserver
        """
        return cls(M=scenario.M, N=scenario.N, samples=samples, starts=scenario.starts, **kw)

    def _measures(self, q: int, state: StepState):
        pts = np.asarray(self.paths[q])
        return share_measures(pts, np.asarray(state.views[q]), self.handed[q], self.N)

    def __call__(self, state: StepState) -> None:
        k = state.agent
        self.paths[k].append(state.position)
        self.handed[k, state.plan.indices] += state.plan.units
        t = len(self.paths[k]) - 1
        if t % self.every:
            return
        unit = 1.0 / (self.M * self.N)
        if self.definition == "share":
            x, a, b = self._measures(k, state)
        elif self.definition == "team":
            parts = [self._measures(q, state) for q in state.group]
            x = np.vstack([p[0] for p in parts])
            a = np.concatenate([p[1] for p in parts])
            b = sum(p[2] for p in parts)
        else:  # trajectory: Assumption 1 against the whole reference
            pts = np.asarray(self.paths[k])
            x, a, _ = share_measures(pts, np.asarray(state.views[k]), self.handed[k], self.N)
            a[-1] = self.M * self.N - int(a[:-1].sum())
            b = np.full(self.N, self.M, dtype=np.int64)
        res = self._solve(x, a, b, unit, state.step)
        w, ub = res.value, state.w_ub
        if self.definition == "team":  # the group's bound: each member's own W_UB, summed (eq. 7 over N_k)
            ub = sum(
                state.cum_w_tilde[q] + float(np.dot(state.views[q], state.distances[q])) * unit for q in state.group
            )
        decided, violation = verdict(res.lower, res.upper, ub, self.tol)
        self.records.append(
            BoundRecord(
                step=state.step, agent=k, w=w, w_lower=res.lower, w_upper=res.upper, status=res.status, w_ub=ub,
                gap=ub - w, ratio=ub / w if w > 0 else (1.0 if ub == 0 else float("inf")),
                violation=violation, decided=decided, solver=res.solver, seconds=res.seconds,
            )
        )

    def _solve(self, x, a, b, unit: float, step: int):
        """The certified W of robot masses ``a`` (units) at ``x`` against sample masses ``b`` (units)."""
        from ..transport import TransportProblem, solve

        keep = a > 0
        problem = TransportProblem(x[keep], a[keep] * unit, self.samples, b * unit)
        res = solve(problem, self.solver, **self.params)
        if res.status in ("failed", "timeout"):
            raise RuntimeError(f"transport solver {res.solver!r} gave no certified W at step {step} "
                               f"({res.status}): {res.message}")
        return res

    def frame(self):
        """The records as a pandas DataFrame with the columns :data:`RECORD_COLUMNS`."""
        import pandas as pd

        return pd.DataFrame([r.__dict__ for r in self.records], columns=list(RECORD_COLUMNS))
