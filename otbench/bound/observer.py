"""Checking Theorem 1's bound ``W_UB`` against the true Wasserstein distance, inside the loop.

:class:`BoundObserver` plugs into :func:`otbench.explore` and, every ``every``
steps, builds the true ``W^k(t)`` of the acting agent with an exact backend
(:mod:`otbench.transport.exact`) and records it beside ``W_UB^k(t)``.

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
    :mod:`otbench.transport.team` and :mod:`otbench.transport.trace`.

Masses are taken in exact integer units (``1/(M*N)`` of the total) and
converted to floats only for the backend.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .._checks import check_choice, check_int
from ..engine import StepState
from .exact import BACKENDS, wasserstein

__all__ = ["BoundObserver", "BoundRecord", "DEFINITIONS", "share_measures"]

DEFINITIONS = ("share", "trajectory", "team")


@dataclass(frozen=True)
class BoundRecord:
    """One check: ``W^k(t)`` next to ``W_UB^k(t)``."""

    step: int
    agent: int
    w: float
    w_ub: float
    gap: float  # W_UB - W
    ratio: float  # W_UB / W (inf when W = 0 < W_UB)
    violation: bool  # W > W_UB + tol
    seconds: float  # time spent in the exact solver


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
    backend : str
        Exact backend of :func:`otbench.transport.exact.wasserstein`.
    tol : float
        A violation is ``W > W_UB + tol * max(1, W_UB)`` (mass x distance).

    Attributes
    ----------
    records : list of BoundRecord
    """

    def __init__(self, *, M, N, samples, starts, definition="share", every=1, backend="pot", tol=1e-9):
        self.M = check_int("M", M)
        self.N = check_int("N", N)
        self.definition = check_choice("definition", definition, DEFINITIONS)
        self.every = check_int("every", every)
        self.backend = check_choice("backend", backend, BACKENDS)
        self.tol = float(tol)
        self.samples = np.asarray(samples, dtype=np.float64)
        starts = np.asarray(starts, dtype=np.float64)
        self.paths = [[tuple(s)] for s in starts]
        self.handed = np.zeros((len(starts), self.N), dtype=np.int64)
        self.records: list[BoundRecord] = []

    @classmethod
    def for_scenario(cls, scenario, samples, **kw) -> BoundObserver:
        """An observer set up for ``scenario`` and its ``samples``."""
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
        keep = a > 0
        t0 = time.perf_counter()
        res = wasserstein(x[keep], a[keep] * unit, self.samples, b * unit, backend=self.backend)
        seconds = time.perf_counter() - t0
        if res.status != "optimal":
            raise RuntimeError(f"exact backend {self.backend!r} failed at step {state.step}: {res.message}")
        w, ub = res.value, state.w_ub
        if self.definition == "team":  # the group's bound: each member's own W_UB, summed (eq. 7 over N_k)
            ub = sum(
                state.cum_w_tilde[q] + float(np.dot(state.views[q], state.distances[q])) * unit for q in state.group
            )
        self.records.append(
            BoundRecord(
                step=state.step,
                agent=k,
                w=w,
                w_ub=ub,
                gap=ub - w,
                ratio=ub / w if w > 0 else (1.0 if ub == 0 else float("inf")),
                violation=w > ub + self.tol * max(1.0, abs(ub)),
                seconds=seconds,
            )
        )

    def frame(self):
        """The records as a pandas DataFrame."""
        import pandas as pd

        cols = ["step", "agent", "w", "w_ub", "gap", "ratio", "violation", "seconds"]
        return pd.DataFrame([r.__dict__ for r in self.records], columns=cols)
