"""Density-weighted Lloyd descent towards a centroidal Voronoi configuration, at speed u_max.

Source: S. P. Lloyd, "Least squares quantization in PCM", IEEE Trans. Inf.
Theory 28 (1982); J. Cortés, S. Martínez, T. Karataş and F. Bullo, "Coverage
control for mobile sensing networks", IEEE Trans. Robot. Autom. 20 (2004)
(the continuous-time "move to the centroid of your Voronoi cell" law).

Each turn agent ``k`` computes its Voronoi cell among the agents it knows the
position of, weighted by the map (the samples, uniform; ties of distance go to
the lower agent index), and moves towards the cell's centroid by at most
``u_max * dt`` (landing on it when closer). An empty cell moves nothing. After
the move the engine's LP (7) hands out one robot point's mass (bookkeeping
only, unless ``density="view"``).

Parameters
----------
neighbours : {"contact", "all"}, default "contact"
    Whose positions enter the cell: the agent's contact group under the
    scenario's communication model (the same information every strategy gets;
    alone, the cell is the whole domain), or every agent's (classic Lloyd,
    which assumes positions are known to all).
density : {"map", "view"}, default "map"
    Weight the cell by the map (classic, static coverage) or by the agent's
    view (the mass its hand-outs have not yet served: an adaptive variant).
"""

from __future__ import annotations

import numpy as np

from otbench.engine.turns import clamp_step, hand_out_turn, known_group
from otbench.engine.strategy import BaseStrategy
from otbench.errors import InputError


class Strategy(BaseStrategy):
    name = "lloyd"
    description = "density-weighted Lloyd / centroidal Voronoi coverage, moving to the cell centroid at u_max"
    source = "Lloyd 1982; Cortes, Martinez, Karatas & Bullo, IEEE T-RA 20 (2004)"
    parameters = {"neighbours": "contact", "density": "map"}
    paths = ("reference", "compiled")

    def start(self, run, views, hand, planner):
        nb, dens = self.params["neighbours"], self.params["density"]
        if nb not in ("contact", "all"):
            raise InputError(f"lloyd: neighbours must be 'contact' or 'all', got {nb!r}")
        if dens not in ("map", "view"):
            raise InputError(f"lloyd: density must be 'map' or 'view', got {dens!r}")
        sc, Y = run.scenario, run.samples
        reach, everyone = sc.u_max * sc.dt, list(range(run.n_agents))

        def turn(k: int, step: int):
            prev = run.positions[k]
            group = everyone if nb == "all" else known_group(run, k)
            target = cell_centroid(Y, np.array([run.positions[q] for q in group]), group.index(k),
                                   None if dens == "map" else run.views[k])
            new = prev if target is None else clamp_step(prev, target, reach, sc.domain)
            return hand_out_turn(run, views, hand, k, step, prev, new)

        return turn


def cell_centroid(Y: np.ndarray, P: np.ndarray, i: int, weights=None):
    """The weighted centroid of the samples whose nearest of the points ``P`` is ``P[i]`` (``None`` if empty)."""
    d2 = (Y[:, None, 0] - P[None, :, 0]) ** 2 + (Y[:, None, 1] - P[None, :, 1]) ** 2
    mine = np.argmin(d2, axis=1) == i  # (argmin: ties to the lower index)
    w = mine.astype(np.float64) if weights is None else np.where(mine, weights, 0).astype(np.float64)
    total = w.sum()
    if total <= 0:
        return None
    # (sums added left to right, the last entry of a cumulative sum: the same float on every machine, where a
    # BLAS dot, w @ Y, adds in an order OpenBLAS picks for the CPU; math.fsum would triple the baseline's time)
    return (float(np.cumsum(w * Y[:, 0])[-1] / total), float(np.cumsum(w * Y[:, 1])[-1] / total))
