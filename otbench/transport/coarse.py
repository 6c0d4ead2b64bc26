"""Coarse grids for the shortlist solvers: a first shortlist of arcs from an exact solve on binned points.

Used by the shortlist solver (``solvers/transport/shortlist.py``, ``init = "multiscale"``), with the
problem's cost (W1 or W2²). They only choose arcs to start from: the values
are certified by each solver's all-pairs dual check.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from .problem import TransportProblem, cost_between

__all__ = ["grid_cells", "cell_members", "multiscale_arcs"]


def grid_cells(x: np.ndarray, w: np.ndarray, target: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coarsen weighted points onto a square grid of about ``target`` occupied cells.

    Returns ``(centres, masses, label)``: each occupied cell's mass-weighted
    centroid (its plain centroid where the mass is 0), its summed mass, and the
    cell of every point. The grid spans ``x``'s bounding box; its resolution is
    refined (a few tries) until at least ``0.7 * target`` cells are occupied.
    """
    lo = x.min(axis=0)
    span = np.maximum(x.max(axis=0) - lo, np.finfo(float).tiny)
    g, cells, lab = max(1, int(math.sqrt(target))), None, None
    for _ in range(8):
        c = np.minimum(((x - lo) / span * g).astype(np.int64), g - 1)
        cells, lab = np.unique(c[:, 0] * g + c[:, 1], return_inverse=True)
        if len(cells) >= 0.7 * target or g >= 1 << 15:
            break
        g = min(1 << 15, int(g * math.sqrt(target / len(cells))) + 1)
    lab = lab.reshape(-1)
    mass = np.bincount(lab, w, minlength=len(cells))
    wt = np.where(mass[lab] > 0, w, 1.0)  # a massless cell: the plain centroid
    norm = np.bincount(lab, wt, minlength=len(cells))
    centres = np.stack([np.bincount(lab, wt * x[:, 0], minlength=len(cells)),
                        np.bincount(lab, wt * x[:, 1], minlength=len(cells))], axis=1) / norm[:, None]
    return centres, mass, lab


def cell_members(label: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Points of each cell: ``order[start[c]:start[c + 1]]`` are the points with ``label == c``."""
    order = np.argsort(label, kind="stable")
    return order, np.searchsorted(label[order], np.arange(k + 1))


def multiscale_arcs(p: TransportProblem, cells: int, max_arcs: int, power: int | None = None) -> np.ndarray:
    """Arc keys from a coarse exact solve: every pair of points whose cells the coarse plan connects.

    Both measures are coarsened onto grids of about ``cells`` occupied cells
    (:func:`grid_cells`, masses summed), the coarse problem is solved exactly
    by dense ``ot.emd``, and every fine pair ``(i, j)`` with ``i`` in a cell
    that ships to ``j``'s cell joins the shortlist (at most ``max_arcs``: the
    coarse arcs carrying the most mass first). The coarse cost is the
    distance to the power ``power`` (1: W1's cost; 2: W2's squared
    distance; ``None``: the problem's own, ``p.power``). A heuristic, like the kNN arcs: exactness comes from the
    all-pairs dual check afterwards.
    """
    import ot

    power = p.power if power is None else power
    if power not in (1, 2):
        raise InputError(f"power must be 1 or 2, got {power!r}")
    cx, ca, lx = grid_cells(p.x, p.a, min(cells, p.n))
    cy, cb, ly = grid_cells(p.y, p.b, min(cells, p.m))
    C = cost_between(cx, cy, power)
    G = ot.emd(ca, cb * (ca.sum() / cb.sum()), C, numItermax=1_000_000_000, check_marginals=False)
    cs, ct = np.nonzero(G > 0)
    order = np.argsort(-G[cs, ct], kind="stable")
    ox, sx = cell_members(lx, len(ca))
    oy, sy = cell_members(ly, len(cb))
    out, total = [], 0
    for s, t in zip(cs[order], ct[order]):
        I, J = ox[sx[s]:sx[s + 1]], oy[sy[t]:sy[t + 1]]
        if total + len(I) * len(J) > max_arcs:
            continue
        out.append((I[:, None] * p.m + J[None, :]).ravel())
        total += len(I) * len(J)
    return np.concatenate(out) if out else np.empty(0, np.int64)
