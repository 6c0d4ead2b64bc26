"""Ergodic coverage: Spectral Multiscale Coverage (SMC) of Mathew & Mezić (2011), first-order agents.

Source: G. Mathew and I. Mezić, "Metrics for ergodicity and design of ergodic
dynamics for multi-agent systems", Physica D 240 (2011) 432-442, the
feedback law for first-order dynamics (their Section 5). With the cosine basis
``f_k`` and Sobolev weights ``Lambda_k = (1 + ||k||^2)^(-3/2)`` of
:mod:`otbench.ergodic`, the map's coefficients ``phi_k`` (the samples'
mean of ``f_k``) and ``S_k(t) = sum_j int_0^t f_k(x_j(tau)) dtau - n t phi_k``
over the ``n`` agents whose trajectories are pooled, agent ``j`` moves by

    B_j = sum_k Lambda_k S_k(t) grad f_k(x_j(t)),   u_j = -u_max B_j / ||B_j||,

for one step of ``dt`` (a zero ``B_j`` moves nothing), clipped to the domain.

Communication: agent ``j`` pools the running sums of the agents it is in
contact with at its turn (its contact group under the scenario's ``comm`` and
``r_comm``: relay = component, pairwise = neighbours, off = alone), and uses its
own alone otherwise. After its move the engine's LP (7) hands out one robot
point's mass (bookkeeping only: the rule never reads the views).

Parameters
----------
K : int, default 20
    Modes per axis (``K x K`` coefficients).
"""

from __future__ import annotations

import numpy as np

from otbench.ergodic import FourierBasis
from otbench.engine.turns import hand_out_turn, known_group
from otbench.engine.strategy import BaseStrategy


class Strategy(BaseStrategy):
    name = "ergodic"
    description = "Mathew & Mezic 2011 spectral multiscale coverage: feedback on the ergodic metric at u_max"
    source = "Mathew & Mezic, Physica D 240 (2011) 432-442, first-order SMC feedback law"
    parameters = {"K": 20}
    paths = ("reference", "compiled")

    def start(self, run, views, hand, planner):
        sc = run.scenario
        basis = FourierBasis(sc.domain, self.params["K"])
        phi = basis.coefficients(run.samples)
        lam = basis.weights
        sums = np.zeros((run.n_agents, basis.K, basis.K))  # sum_tau f_k(x_j(tau)) dt, per agent
        times = np.zeros(run.n_agents)
        reach, dt, (W, H) = sc.u_max * sc.dt, sc.dt, sc.domain

        def turn(k: int, step: int):
            prev = run.positions[k]
            sums[k] += basis.values(prev)[0] * dt  # (the time average includes where it stands now)
            times[k] += dt
            group = known_group(run, k)
            S = sums[group].sum(axis=0) - times[group].sum() * phi
            B = np.einsum("ij,cij->c", lam * S, basis.gradient(prev))
            norm = float(np.hypot(B[0], B[1]))
            new = prev
            if norm > 0:
                x, y = prev[0] - reach * B[0] / norm, prev[1] - reach * B[1] / norm
                new = (min(max(x, 0.0), W), min(max(y, 0.0), H))
            return hand_out_turn(run, views, hand, k, step, prev, new)

        return turn
