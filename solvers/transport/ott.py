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
(as ``benchmarks/bench_entropic.py`` does).

Calls: the iterations run in compiled ott calls (``jax.jit``) of ``chunk`` iterations each, the
rest of ``max_iter`` in calls of powers of two, each call warm-started from the previous
potentials with the epsilon schedule continued where it was (the same iterates as one long
call). Inside a call ott checks its marginal error against ``threshold`` every ``inner_iter``
iterations (the greatest common divisor of ``inner_iter`` and the call's iterations, so that no
more than ``max_iter`` run). A call is compiled once per cost, problem shape, call length and
``epsilon_decay`` and kept for the process: the first solve of a shape pays the compilation
(about a second on CPU), repeats do not; problems of up to 64 points a side are padded with
zero-mass points to the next power of two (ott keeps their potentials at ``-inf``) so that small
problems share compilations. A compiled call cannot be stopped midway: ``time_limit`` is checked
between calls, and a solve stopped by it ends as "timeout" with whatever was certified.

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
    compilation each); the other numbers are traced. The epsilon of the call's iteration ``k`` is ott's
    ``Epsilon(epsilon, init=multiple, decay)``: ``max(multiple * decay**k, 1) * epsilon``.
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
        "time_limit": Param(None, "float", "seconds (checked between compiled calls: ott cannot stop midway)",
                            low=0, open_low=True, none=True),
        "chunk": Param(100, "int", "iterations per compiled ott call", low=1, high=2**31 - 1),
        "keep_plan": Param(True, "bool", "return the plan (False: only the value, bounds and potentials)"),
    }
    parameters = defaults(schema)
    sampling = {"epsilon": (1e-1, 3e-2, 1e-2, 3e-3, 1e-3), "max_iter": (10, 100, 1000, 10000)}
    description = "ott-jax Sinkhorn (lse mode, float64, jit) on a PointCloud; optional extra (jax)"

    def fits(self, problem, memory_bytes=DEFAULT_MEMORY_BYTES):
        return within_memory(40 * problem.n * problem.m, memory_bytes, "dense cost matrix and plan need about")

    def _solve(self, problem, p, clock):
        eps = float(p["epsilon"])
        unit = problem.normalized()
        try:
            f, g, done, err, stopped = self._iterate(unit, p, clock)
        except Exception as exc:  # noqa: BLE001 - raised inside ott / jax (parameters were checked above)
            return Answer(status="failed", message=f"{type(exc).__name__} inside ott: {exc}")
        converged = err < float(p["threshold"])
        note = f"ott sinkhorn, epsilon {eps:g}: " + (
            "converged" if converged else "diverged (non-finite marginal error)" if not math.isfinite(err)
            else "time budget reached" if stopped else "iteration budget reached")
        info = {"epsilon": eps, "marginal_error_ott": err}
        if f.dtype != np.float64 or not (np.all(np.isfinite(f)) and np.all(np.isfinite(g))):
            return Answer(status="failed", iterations=done, info=info,
                          message=f"{note}; {f.dtype} potentials, NaN/inf entries or not float64")
        s = problem.cost_scale
        logP = np.add.outer(f, g)
        logP -= unit.cost_matrix()
        logP /= eps
        P = np.exp(logP, out=logP)
        P *= problem.total
        if not np.all(np.isfinite(P)) or P.sum() <= 0:
            return Answer(potentials=(f * s, g * s), status="failed", iterations=done, info=info,
                          message=note + "; the plan has NaN/inf entries or no mass")
        return Answer(plan=P, potentials=(f * s, g * s), iterations=done, message=note, info=info,
                      open_status="timeout" if stopped else "approximate")

    @staticmethod
    def _iterate(unit, p, clock):
        """ott's iterations on ``unit`` in calls of :func:`_calls`: ``(f, g, iterations, last error, stopped by
        time_limit)``, the potentials as float64 NumPy arrays of the unpadded points."""
        import jax

        eps, threshold = float(p["epsilon"]), float(p["threshold"])
        multiple, decay, budget = float(p["epsilon_init"]), float(p["epsilon_decay"]), p["time_limit"]
        calls = _calls(int(p["max_iter"]), int(p["chunk"]))
        n, m = unit.n, unit.m
        with jax.enable_x64(True):
            import jax.numpy as jnp

            x, a = (jnp.asarray(v, jnp.float64) for v in _pad(unit.x, unit.a))
            y, b = (jnp.asarray(v, jnp.float64) for v in _pad(unit.y, unit.b))
            f, g = (jnp.where(w > 0, 0.0, -jnp.inf) for w in (a, b))  # ott's own start: -inf where no mass
            done, err = 0, math.inf
            for k, step in enumerate(calls):
                run = _runner(unit.cost, step, math.gcd(step, int(p["inner_iter"])), decay)
                f, g, ran, err = run(x, y, a, b, f, g, *(jnp.float64(v) for v in (
                    eps, max(multiple * decay**done, 1.0), threshold)))
                done, err = done + int(ran), float(err)
                if err < threshold or not math.isfinite(err):
                    break
                if budget is not None and k + 1 < len(calls) and clock.seconds() > float(budget):
                    return np.asarray(f)[:n], np.asarray(g)[:m], done, err, True
            return np.asarray(f)[:n], np.asarray(g)[:m], done, err, False


def _calls(max_iter: int, chunk: int) -> list[int]:
    """The iterations of each compiled call: ``chunk`` as often as it fits in ``max_iter``, then the rest in
    powers of two (so that few loop shapes, each compiled once, serve every budget)."""
    q, r = divmod(max_iter, chunk)
    return [chunk] * q + [1 << k for k in reversed(range(r.bit_length())) if r >> k & 1]


def _pad(pts: np.ndarray, mass: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Up to 64 points padded to the next power of two (at least 8) with copies of the first point of zero mass
    (ott keeps their potentials at -inf: they take no part), so that small problems share compilations."""
    k = len(pts)
    size = k if k > 64 else max(8, 1 << (k - 1).bit_length())
    if size == k:
        return pts, mass
    return np.vstack([pts, np.repeat(pts[:1], size - k, axis=0)]), np.concatenate([mass, np.zeros(size - k)])
