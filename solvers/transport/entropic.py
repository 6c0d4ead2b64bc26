"""The entropic family (POT): Sinkhorn in the log domain, epsilon-scaling, Greenkhorn, Screenkhorn.

Each solves the entropic problem of the problem's cost (``|x - y|`` or
``|x - y|^2``) at ``epsilon`` *relative to the cost scale* (``diameter`` or
``diameter**2``: the problem is solved in units where ``cost_scale = 1`` and ``total = 1``)
within an iteration budget, then certifies what it found: the plan, rounded
onto the marginals (Altschuler-Weed-Rigollet), gives ``upper``; the dual
potentials ``epsilon * log(scaling)``, made feasible by c-transforms, give
``lower``. ``value`` is the rounded plan's cost (a feasible plan's cost).
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from otbench.plugin import Param, defaults
from otbench.transport.base import DEFAULT_MEMORY_BYTES, Answer, TransportSolver, within_memory
from otbench.transport.problem import COSTS

SAMPLING = {"epsilon": (1e-1, 3e-2, 1e-2, 3e-3, 1e-3), "max_iter": (10, 100, 1000, 10000)}


def _log(s):
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log(np.asarray(s, float))


class _Entropic(TransportSolver):
    """Shared budget handling, units and certificate of the entropic solvers."""

    exact = False
    requirements = ("ot",)
    costs = COSTS  # the Gibbs kernel of the problem's cost matrix (W1 or W2²)
    sampling = SAMPLING
    schema = {
        "epsilon": Param(1e-2, "float", "entropic regularisation, relative to the cost scale", low=0, open_low=True),
        "max_iter": Param(1000, "int", "iterations at most", low=1, high=2**31 - 1),
        "stop_threshold": Param(1e-9, "float", "POT's stopThr on the marginal error", low=0),
        "keep_plan": Param(True, "bool", "return the plan (False: only the value, bounds and potentials)"),
    }
    parameters = defaults(schema)

    def fits(self, problem, memory_bytes=DEFAULT_MEMORY_BYTES):
        return within_memory(40 * problem.n * problem.m, memory_bytes, "dense kernel and plan need about")

    def _solve(self, problem, p, clock):
        unit = problem.normalized()
        s = problem.cost_scale
        if p.get("potentials_init") is not None:  # given in the problem's units
            p = {**p, "potentials_init": tuple(None if q is None else np.asarray(q, float) / s
                                               for q in p["potentials_init"])}
        C = unit.cost_matrix()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                with np.errstate(all="ignore"):
                    P, f, g, iters, note = self._run(unit, C, p)
        except Exception as exc:  # noqa: BLE001 - raised inside POT / scipy (parameters were checked above)
            return Answer(status="failed", message=f"{type(exc).__name__} inside the solver: {exc}")
        del C
        pots = tuple(None if q is None or not np.all(np.isfinite(q)) else np.asarray(q, float) * s for q in (f, g))
        pots = None if pots[0] is None and pots[1] is None else pots
        P = np.asarray(P, float)
        info = {"epsilon": p["epsilon"]}
        if not np.all(np.isfinite(P)) or P.sum() <= 0 or np.any(P < 0):
            return Answer(potentials=pots, status="failed", iterations=iters, info=info,
                          message=f"{note}: the plan has NaN/inf entries or no mass (epsilon {p['epsilon']:g} "
                                  "too small for this solver's arithmetic?)")
        return Answer(plan=P * problem.total, potentials=pots, iterations=iters, message=note, info=info)

    def _run(self, unit, C, p):  # pragma: no cover - abstract
        raise NotImplementedError


class SinkhornLog(_Entropic):
    """``ot.bregman.sinkhorn_log``, optionally under a wall-time budget (chunks of iterations, warm-started)."""

    name = "sinkhorn-log"
    schema = {**_Entropic.schema,
              "time_limit": Param(None, "float", "seconds (checked between chunks)", low=0, open_low=True, none=True),
              "chunk": Param(100, "int", "iterations per chunk under a time budget", low=1, high=2**31 - 1),
              "potentials_init": Param(None, "value", "(u, v) to warm-start from, in the problem's units")}
    parameters = defaults(schema)
    description = "POT sinkhorn_log (log-domain Sinkhorn), epsilon relative to the cost scale"

    def _run(self, unit, C, p):
        import ot

        eps, left = float(p["epsilon"]), int(p["max_iter"])
        budget = p["time_limit"]
        warm = None
        if p["potentials_init"] is not None:  # potentials in units of the cost scale -> log scalings
            warm = tuple(np.zeros(k) if q is None else np.asarray(q, float) / eps
                         for q, k in zip(p["potentials_init"], (unit.n, unit.m)))
        t0, done = time.perf_counter(), 0
        while True:
            step = left if budget is None else min(left, int(p["chunk"]))
            P, log = ot.bregman.sinkhorn_log(unit.a, unit.b, C, eps, numItermax=step, stopThr=p["stop_threshold"],
                                             log=True, warn=False, warmstart=warm)
            done += int(log["niter"]) + 1
            left -= step
            warm = (log["log_u"], log["log_v"])
            converged = log["err"] and log["err"][-1] < p["stop_threshold"]
            if left <= 0 or converged or (budget is not None and time.perf_counter() - t0 > float(budget)):
                break
        note = "converged" if converged else ("time budget reached" if left > 0 else "iteration budget reached")
        return P, eps * np.asarray(log["log_u"]), eps * np.asarray(log["log_v"]), done, note


class SinkhornEpsScaling(_Entropic):
    """``ot.bregman.sinkhorn_epsilon_scaling``: epsilon decreased from ``epsilon0`` (relative) to ``epsilon``."""

    name = "sinkhorn-eps-scaling"
    schema = {**_Entropic.schema,
              "epsilon0": Param(1.0, "float", "first epsilon of the schedule, relative", low=0, open_low=True),
              "inner_iter": Param(100, "int", "Sinkhorn iterations per epsilon", low=1, high=2**31 - 1),
              "max_iter": Param(100, "int", "epsilon stages at most", low=1, high=2**31 - 1)}
    parameters = defaults(schema)
    sampling = {"epsilon": SAMPLING["epsilon"], "max_iter": (2, 10, 30, 100)}
    description = "POT sinkhorn_epsilon_scaling (stabilized, epsilon annealed), epsilon relative to the cost scale"

    def _run(self, unit, C, p):
        import ot

        eps = float(p["epsilon"])
        P, log = ot.bregman.sinkhorn_epsilon_scaling(
            unit.a, unit.b, C, eps, numItermax=int(p["max_iter"]), epsilon0=float(p["epsilon0"]),
            numInnerItermax=int(p["inner_iter"]), stopThr=p["stop_threshold"], log=True, warn=False)
        alpha, beta = np.asarray(log["alpha"], float), np.asarray(log["beta"], float)
        if "warmstart" in log and log["warmstart"] is not None:  # potentials of the last (stabilised) stage
            alpha, beta = (np.asarray(q, float) for q in log["warmstart"])
        return P, alpha, beta, int(log.get("niter", 0)), "finished"


class Greenkhorn(_Entropic):
    """``ot.bregman.greenkhorn`` (greedy coordinate Sinkhorn; not log-domain: small epsilon underflows)."""

    name = "greenkhorn"
    schema = {**_Entropic.schema, "max_iter": Param(10000, "int", "greedy updates at most", low=1, high=2**31 - 1)}
    parameters = defaults(schema)
    description = "POT greenkhorn (greedy row/column updates), epsilon relative to the cost scale"

    def _run(self, unit, C, p):
        import ot

        eps = float(p["epsilon"])
        P, log = ot.bregman.greenkhorn(unit.a, unit.b, C, eps, numItermax=int(p["max_iter"]),
                                       stopThr=p["stop_threshold"], log=True, warn=False)
        return P, eps * _log(log["u"]), eps * _log(log["v"]), int(log.get("n_iter", 0)), "finished"


class Screenkhorn(_Entropic):
    """``ot.bregman.screenkhorn``: Sinkhorn restricted to a screened fraction of the points (L-BFGS-B)."""

    name = "screenkhorn"
    schema = {**_Entropic.schema,
              "keep_fraction": Param(0.5, "float", "fraction of the points kept by the screening", low=0, high=1,
                                     open_low=True),
              "max_iter": Param(1000, "int", "L-BFGS-B iterations at most", low=1, high=2**31 - 1)}
    parameters = defaults(schema)
    sampling = {"epsilon": SAMPLING["epsilon"], "max_iter": (10, 100, 1000)}
    description = "POT screenkhorn (screened Sinkhorn on a fraction of the points), epsilon relative to the cost scale"

    def _run(self, unit, C, p):
        import ot

        eps, frac = float(p["epsilon"]), float(p["keep_fraction"])
        ns, nt = max(1, int(round(frac * unit.n))), max(1, int(round(frac * unit.m)))
        P, log = ot.bregman.screenkhorn(unit.a, unit.b, C, eps, ns_budget=ns, nt_budget=nt,
                                        maxiter=int(p["max_iter"]), maxfun=int(p["max_iter"]), log=True)
        return P, eps * _log(log["u"]), eps * _log(log["v"]), None, f"screened to {ns} x {nt} points"


SOLVERS = [SinkhornLog, SinkhornEpsScaling, Greenkhorn, Screenkhorn]
