"""GeomLoss's Sinkhorn (optional extra: needs ``geomloss`` and ``torch``, imported only when solving)."""

from __future__ import annotations

import numpy as np

from otbench.plugin import Param, defaults
from otbench.transport.base import DEFAULT_MEMORY_BYTES, Answer, TransportSolver, within_memory
from otbench.transport.problem import COSTS

#: GeomLoss's ``p`` and the factor between its cost and ours, per cost: with ``p = 2`` its cost is
#: ``|x - y|^2 / 2`` and its temperature ``blur**2``.
_GEOMLOSS = {"euclidean": (1, 1.0), "sqeuclidean": (2, 2.0)}


class Solver(TransportSolver):
    """``geomloss.SamplesLoss("sinkhorn", p=p, debias=False, potentials=True)`` on the normalized problem.

    Euclidean cost: ``p = 1``, GeomLoss's cost is ``||x - y||`` and its
    temperature ``blur``, so ``blur = epsilon`` (relative to the cost scale, as
    the problem is solved at ``cost_scale = 1``). Squared cost: ``p = 2``,
    GeomLoss's cost is ``||x - y||**2 / 2`` (half ours) and its temperature
    ``blur**2``, so ``blur = sqrt(epsilon / 2)`` and its potentials are doubled
    (as POT's wrapper does). The potentials ``(f, g)`` of our cost give the plan
    ``a_i b_j exp((f_i + g_j - C_ij) / epsilon)`` (rounded onto the marginals:
    ``upper``) and, c-transformed, ``lower``. ``scaling`` is GeomLoss's
    epsilon-scaling ratio (its iteration budget).
    """

    name = "geomloss"
    requirements = ("geomloss", "torch")
    exact = False
    costs = COSTS
    schema = {
        "epsilon": Param(1e-2, "float", "blur (temperature), relative to the cost scale", low=0, open_low=True),
        "scaling": Param(0.9, "float", "GeomLoss's epsilon-scaling ratio", low=0, high=1, open_low=True,
                         open_high=True),
        "backend": Param("tensorized", "choice", "GeomLoss's backend",
                         choices=("tensorized", "online", "multiscale", "auto")),
        "keep_plan": Param(True, "bool", "return the plan (False: only the value, bounds and potentials)"),
    }
    parameters = defaults(schema)
    sampling = {"epsilon": (1e-1, 3e-2, 1e-2, 3e-3, 1e-3), "scaling": (0.5, 0.7, 0.9, 0.95, 0.99)}
    description = "GeomLoss SamplesLoss sinkhorn (p=1 or 2, debias=False) potentials; optional extra (torch)"

    def fits(self, problem, memory_bytes=DEFAULT_MEMORY_BYTES):
        return within_memory(40 * problem.n * problem.m, memory_bytes, "dense plan needs about")

    def _solve(self, problem, p, clock):
        import torch
        from geomloss import SamplesLoss

        eps = float(p["epsilon"])
        unit = problem.normalized()
        t = {k: torch.as_tensor(np.array(v), dtype=torch.float64) for k, v in
             (("a", unit.a), ("x", unit.x), ("b", unit.b), ("y", unit.y))}
        gp, half = _GEOMLOSS[problem.cost]
        blur = eps if gp == 1 else (eps / half) ** 0.5
        # diameter 1: every point (with mass) of the normalized problem lies in a box of diagonal 1 (GeomLoss's
        # own estimate is 0 when they coincide, and its epsilon schedule then fails)
        loss = SamplesLoss("sinkhorn", p=gp, blur=blur, scaling=float(p["scaling"]), debias=False, potentials=True,
                           backend=str(p["backend"]), diameter=1.0)
        try:
            F, G = loss(t["a"], t["x"], t["b"], t["y"])
        except Exception as exc:  # noqa: BLE001 - raised inside GeomLoss / torch (parameters were checked above)
            return Answer(status="failed", message=f"{type(exc).__name__} inside geomloss: {exc}")
        f = F.detach().cpu().numpy().astype(float).reshape(-1) * half
        g = G.detach().cpu().numpy().astype(float).reshape(-1) * half
        logP = (f[:, None] + g[None, :] - unit.cost_matrix()) / eps
        logP += np.log(unit.a)[:, None] + np.log(unit.b)[None, :]
        with np.errstate(over="ignore", invalid="ignore"):  # (a non-finite plan is reported as failed below)
            P = np.exp(logP) * problem.total
        s = problem.cost_scale
        info = {"epsilon": eps}
        if not np.all(np.isfinite(P)):
            return Answer(potentials=(f * s, g * s), status="failed", info=info,
                          message=f"geomloss sinkhorn, blur {eps:g}: the plan has NaN/inf entries")
        return Answer(plan=P, potentials=(f * s, g * s), message=f"geomloss sinkhorn, blur {eps:g}", info=info)
