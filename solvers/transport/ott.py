"""ott-jax's Sinkhorn (optional extra ``ott``: needs ``ott-jax`` and ``jax``, imported only when solving).

``ott.solvers.linear.sinkhorn.Sinkhorn`` (log-sum-exp mode) on an
``ott.geometry.pointcloud.PointCloud`` of the normalized problem (``cost_scale = 1``,
``total = 1``) with ott's ``costs.Euclidean`` (W1) or ``costs.SqEuclidean`` (W2²), so
``epsilon`` is relative to the cost scale as in the rest of the entropic family. ott's
potentials ``(f, g)`` give the plan ``exp((f_i + g_j - C_ij) / epsilon)`` (its marginals
are ``a`` and, to ott's marginal error, ``b``); the base class rounds it onto the
marginals (``upper``) and c-transforms the potentials (``lower``).

Arithmetic: float64, inside ``jax.enable_x64(True)`` (a context manager, so the process's
own ``jax_enable_x64`` setting, whatever another module set it to, is left as it was and
does not change this solver's precision). Threads: XLA reads ``XLA_FLAGS`` once, when jax
is first imported; ``XLA_FLAGS="--xla_cpu_multi_thread_eigen=false
intra_op_parallelism_threads=1"`` in the environment before that makes it single-threaded
(as ``benchmarks/bench_entropic.py`` does). The Sinkhorn loop is compiled (``jax.jit``)
once per cost, problem shape, loop shape (iterations per call, ``inner_iter``) and
``epsilon_decay``, and kept for the process: the first solve of a shape
pays the compilation (about a second on CPU), repeats do not.

Budget: ``max_iter`` iterations at most, run by ott in blocks of ``inner_iter`` (the marginal
error, compared with ``threshold``, is computed at the end of each block; the block is the
greatest common divisor of ``inner_iter`` and the iterations asked, so that no more than
``max_iter`` run). A compiled ott call cannot be stopped midway: under ``time_limit`` the
iterations run in calls of ``chunk`` iterations each, warm-started from the previous
potentials (and the epsilon schedule continued where it was), and the clock is checked
between calls; a solve stopped by it ends as "timeout" with whatever was certified.

Memory: the geometry is dense (ott stores the n x m cost matrix). ott's online mode
(``PointCloud(batch_size=...)``) is not offered: with ott-jax 0.6.0 under jax 0.10.2 it raises
``AttributeError: module 'jax.interpreters.batching' has no attribute 'is_vmappable'``.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from otbench.plugin import Param, defaults
from otbench.transport.base import DEFAULT_MEMORY_BYTES, Answer, TransportSolver, within_memory
from otbench.transport.problem import COSTS


@functools.lru_cache(maxsize=64)
def _runner(cost: str, iterations: int, inner: int, decay: float):
    """A compiled ott Sinkhorn call of at most ``iterations`` iterations (error checked every ``inner``):
    ``(x, y, a, b, f0, g0, epsilon, multiple, threshold) -> (f, g, iterations run, last error)``.

    The cost, the loop's shape and ``decay`` (ott asserts ``decay <= 1`` in Python) are static (a new
    compilation each); the other numbers are traced. The
    epsilon of the call's iteration ``k`` is ott's ``Epsilon(epsilon, init=multiple, decay)``:
    ``max(multiple * decay**k, 1) * epsilon``.
    """
    import jax
    import jax.numpy as jnp
    from ott.geometry import costs, epsilon_scheduler, pointcloud
    from ott.problems.linear import linear_problem
    from ott.solvers.linear import sinkhorn

    cost_fn = costs.Euclidean() if cost == "euclidean" else costs.SqEuclidean()

    def run(x, y, a, b, f0, g0, epsilon, multiple, threshold):
        eps = epsilon_scheduler.Epsilon(target=epsilon, init=multiple, decay=decay)
        geom = pointcloud.PointCloud(x, y, cost_fn=cost_fn, epsilon=eps)
        solver = sinkhorn.Sinkhorn(lse_mode=True, threshold=threshold, inner_iterations=inner, min_iterations=0,
                                   max_iterations=iterations)
        out = solver(linear_problem.LinearProblem(geom, a=a, b=b), init=(f0, g0))
        errors = out.errors.reshape(-1)
        ran = jnp.sum(errors != -1)  # blocks run (ott marks the others -1)
        last = jnp.where(ran > 0, errors[jnp.maximum(ran - 1, 0)], jnp.inf)
        return out.f, out.g, ran * inner, last

    return jax.jit(run)


class Solver(TransportSolver):
    """ott-jax ``Sinkhorn`` (log-sum-exp mode) on a ``PointCloud`` of the problem's cost (module docstring)."""

    name = "ott-sinkhorn"
    requirements = ("ott", "jax")
    exact = False
    costs = COSTS  # ott's costs.Euclidean (W1) and costs.SqEuclidean (W2²)
    schema = {
        "epsilon": Param(1e-2, "float", "entropic regularisation, relative to the cost scale", low=0, open_low=True),
        "max_iter": Param(1000, "int", "Sinkhorn iterations at most (ott's max_iterations)", low=1,
                          high=2**31 - 1),
        "threshold": Param(1e-9, "float", "ott's threshold on the L1 error of the second marginal", low=0),
        "inner_iter": Param(10, "int", "iterations between two error checks (ott's inner_iterations)", low=1,
                            high=2**31 - 1),
        "epsilon_init": Param(1.0, "float", "first epsilon as a multiple of epsilon (ott's Epsilon init; "
                              "1: no schedule)", low=1),
        "epsilon_decay": Param(1.0, "float", "factor of that multiple per iteration (ott's Epsilon decay)",
                               low=0, high=1, open_low=True),
        "time_limit": Param(None, "float", "seconds (checked between calls of chunk iterations)", low=0,
                            open_low=True, none=True),
        "chunk": Param(100, "int", "iterations per ott call under a time budget", low=1, high=2**31 - 1),
        "keep_plan": Param(True, "bool", "return the plan (False: only the value, bounds and potentials)"),
    }
    parameters = defaults(schema)
    sampling = {"epsilon": (1e-1, 3e-2, 1e-2, 3e-3, 1e-3), "max_iter": (10, 100, 1000, 10000)}
    description = "ott-jax Sinkhorn (lse mode, float64, jit) on a PointCloud; optional extra (jax)"

    def fits(self, problem, memory_bytes=DEFAULT_MEMORY_BYTES):
        return within_memory(40 * problem.n * problem.m, memory_bytes, "dense cost matrix and plan need about")

    def _solve(self, problem, p, clock):
        import jax

        eps = float(p["epsilon"])
        unit = problem.normalized()
        budget = p["time_limit"]
        left = int(p["max_iter"])
        multiple, decay = float(p["epsilon_init"]), float(p["epsilon_decay"])
        info = {"epsilon": eps}
        done, err = 0, math.inf
        with jax.enable_x64(True):
            import jax.numpy as jnp

            x, y = jnp.asarray(unit.x, jnp.float64), jnp.asarray(unit.y, jnp.float64)
            a, b = jnp.asarray(unit.a, jnp.float64), jnp.asarray(unit.b, jnp.float64)
            f, g = jnp.zeros(unit.n, jnp.float64), jnp.zeros(unit.m, jnp.float64)
            while True:
                step = left if budget is None else min(left, int(p["chunk"]))
                run = _runner(problem.cost, step, math.gcd(step, int(p["inner_iter"])), decay)
                try:
                    f, g, ran, err = run(x, y, a, b, f, g, *(jnp.float64(v) for v in (
                        eps, max(multiple * decay**done, 1.0), p["threshold"])))
                    ran, err = int(ran), float(err)
                except Exception as exc:  # noqa: BLE001 - raised inside ott / jax (parameters were checked above)
                    return Answer(status="failed", iterations=done or None, info=info,
                                  message=f"{type(exc).__name__} inside ott: {exc}")
                done += ran
                left -= step
                converged = err < float(p["threshold"])
                if left <= 0 or converged or not math.isfinite(err) or (
                        budget is not None and clock.seconds() > float(budget)):
                    break
            f, g = np.asarray(f), np.asarray(g)
        if f.dtype != np.float64:
            return Answer(status="failed", iterations=done, info=info,
                          message=f"ott returned {f.dtype} potentials, not float64")
        stopped = not converged and left > 0 and math.isfinite(err)
        note = (f"ott sinkhorn, epsilon {eps:g}: " + ("converged" if converged else "time budget reached" if stopped
                                                       else "iteration budget reached" if math.isfinite(err)
                                                       else "diverged (non-finite marginal error)"))
        info["marginal_error_ott"] = err
        s = problem.cost_scale
        finite = np.all(np.isfinite(f)) and np.all(np.isfinite(g))
        pots = (f * s, g * s) if finite else None
        if not finite:
            return Answer(status="failed", iterations=done, info=info, message=note + "; NaN/inf potentials")
        logP = np.add.outer(f, g)
        logP -= unit.cost_matrix()
        logP /= eps
        P = np.exp(logP, out=logP)
        P *= problem.total
        if not np.all(np.isfinite(P)) or P.sum() <= 0:
            return Answer(potentials=pots, status="failed", iterations=done, info=info,
                          message=note + "; the plan has NaN/inf entries or no mass")
        return Answer(plan=P, potentials=pots, iterations=done, message=note, info=info,
                      open_status="timeout" if stopped else "approximate")
