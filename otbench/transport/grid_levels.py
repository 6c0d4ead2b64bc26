"""The coarse-to-fine loop of ``grid-flow`` (solvers/transport/grid.py): LEMON's network simplex on shortlists of
the three-layer graph (:mod:`otbench.transport.lattice`), each checked exactly against the full graph."""

from __future__ import annotations


import numpy as np

from otbench.transport.lattice import (Layers, close_paths, coarsen, col_max, layer_arcs, max_cost, plan_from_flows,
                                       row_min, smallest_arcs, tight_x, tight_y, violated_arcs)
from otbench.transport.quantize import integer_masses

__all__ = ["solve_levels", "pyramid", "cost_scale", "supplies"]



def supplies(a: np.ndarray, b: np.ndarray, middle: int, bits: int) -> np.ndarray:
    """LEMON's node supplies of the three-layer graph: ``a``, zeros, ``-b``, as integers summing to ``2**bits``."""
    return np.concatenate([integer_masses(a, bits), np.zeros(middle, np.int64), -integer_masses(b, bits)])


def cost_scale(x: np.ndarray, y: np.ndarray, bits: int) -> float:
    """LEMON's cost units per unit of squared distance: 1 on an integer grid whose costs fit ``2**bits`` (the
    integer costs are then exact), else ``2**bits`` over the largest arc cost."""
    cmax = max_cost(x, y)
    if cmax <= 2.0**bits and np.all(x == np.rint(x)) and np.all(y == np.rint(y)):
        return 1.0
    return 2.0**bits / cmax if cmax > 0 else 1.0


def pyramid(x, a, y, b, coarsest_arcs: int) -> list[tuple]:
    """Levels ``(x, a, y, b, parent_x, parent_y)``, finest first: each 2 x 2 coarser than the one before (the
    parents index the next coarser level's points), down to the first whose graph has at most ``coarsest_arcs``
    arcs (or that cannot shrink)."""
    grid1 = np.union1d(x[:, 0], y[:, 0])
    grid2 = np.union1d(x[:, 1], y[:, 1])
    levels = [[x, a, y, b, None, None]]
    while _arcs(x, y) > coarsest_arcs and (len(grid1) > 1 or len(grid2) > 1):
        x, a, px = coarsen(x, a, grid1, grid2)
        y, b, py = coarsen(y, b, grid1, grid2)
        levels[-1][4:] = [px, py]
        grid1, grid2 = np.union1d(x[:, 0], y[:, 0]), np.union1d(x[:, 1], y[:, 1])
        levels.append([x, a, y, b, None, None])
    return [tuple(lev) for lev in levels]


def _arcs(x, y) -> int:
    return len(x) * len(np.unique(y[:, 0])) + len(y) * len(np.unique(x[:, 1]))


def solve_levels(problem, par, clock) -> dict:
    """W2² of ``problem`` coarse to fine (solvers/transport/grid.py). Returns a dict: ``plan`` (rows, cols,
    integer units of ``2**-mass_bits`` of the total), ``potentials`` (u, v) in the problem's units, ``info``;
    or ``failed`` (a message) when LEMON fails."""
    levels = pyramid(problem.x, problem.a, problem.y, problem.b, int(par["coarsest_arcs"]))
    info = {"levels": [], "timed_out": False}
    warm = None
    for depth, (x, a, y, b, _, py) in reversed(list(enumerate(levels))):
        K = cost_scale(x, y, int(par["cost_bits"]))
        L = Layers.build(x, y, scale=K)
        piy0 = None if warm is None else np.rint(warm[levels[depth][5]] * K).astype(np.int64)
        try:
            out = _level(L, a, b, piy0, par, clock)
        except RuntimeError as exc:
            return {"failed": f"LEMON network simplex on the three-layer graph: {exc}", "info": info}
        info["levels"].append({"n": L.n, "m": L.m, "graph_arcs": L.arcs, "arcs": out["arcs"],
                               "open_arcs": out["open_arcs"], "rounds": out["rounds"],
                               "rebuilds": out["rebuilds"], "violated": out["violated"],
                               "seconds": round(clock.seconds(), 3)})
        info["timed_out"] = info["timed_out"] or out["timed_out"]
        warm = out["piy"] / K
        if depth == 0:
            plan = plan_from_flows(L, out["ka"], out["kb"], out["fa"], out["fb"])
            return {"plan": plan, "potentials": (-out["pix"] / K, out["piy"] / K), "info": info}
    raise AssertionError("unreachable: the finest level returns")  # pragma: no cover


def _start(L: Layers, units_a, units_b, piy0, ks: tuple[int, ...]):
    """Arc sets of a level, one per ``k`` of ``ks``: the full graph (``piy0`` None: the coarsest level), else the
    ``k`` arcs of smallest reduced cost per node under ``piy0`` made feasible by the separable c-transforms, with
    the paths of a north-west-corner plan of the integer masses (:func:`corner_paths`: every set carries a
    feasible flow of LEMON's supplies)."""
    if piy0 is None:
        full = np.arange(L.n * L.K1, dtype=np.int64), np.arange(L.m * L.K2, dtype=np.int64)
        return [full for _ in ks]
    lo, _ = col_max(L, piy0)
    pix = tight_x(L, lo)
    hi, _ = row_min(L, pix)
    piy = tight_y(L, hi)
    fa, fb = corner_paths(L, units_a, units_b)
    out = []
    for k in ks:
        ka, kb = smallest_arcs(L, pix, piy, k)
        out.append((np.union1d(ka, fa), np.union1d(kb, fb)))
    return out


def corner_paths(L: Layers, units_a, units_b):
    """Arcs ``(keys_a, keys_b)`` of the paths of a north-west-corner plan of the integer masses ``units_a``,
    ``units_b`` (equal totals; computed exactly in integers): a shortlist holding them carries a feasible flow."""
    from otbench.transport.certificate import northwest_corner

    i, j, _ = northwest_corner(units_a, units_b)
    return i * L.K1 + L.y1i[j], j * L.K2 + L.x2i[i]


def _level(L: Layers, a, b, piy0, par, clock) -> dict:
    """Rounds of one level on a pool graph: solve on the open arcs, check the full graph (exact, in integers),
    open the violated paths found in the pool (a warm re-solve), or rebuild the pool with them (cold)."""
    k, pool_k, per = int(par["k"]), int(par["k"]) * int(par["pool"]), int(par["add_per_node"])
    supply = supplies(a, b, L.K1 * L.K2, int(par["mass_bits"]))
    units_a, units_b = supply[:L.n], -supply[L.n + L.K1 * L.K2:]
    (oa, ob), (pa, pb) = _start(L, units_a, units_b, piy0, (k, pool_k))
    graph = _Pool(L, supply, pa, pb, par)
    graph.open(oa, ob)
    rounds, violated, rebuilds, timed = 0, [], 0, False
    limit = par["time_limit"]
    while True:
        rounds += 1
        fa, fb, pix, piy = graph.solve()
        hi, arg_in = row_min(L, pix)
        new_b, count = violated_arcs(L, hi, piy, per)
        violated.append(count)
        if count == 0 or rounds >= int(par["max_rounds"]):
            break
        if limit is not None and clock.seconds() > float(limit):
            timed = True
            break
        add_a, add_b = close_paths(L, np.empty(0, np.int64), new_b, hi, arg_in, piy)
        out_a, out_b, opened = graph.open(add_a, add_b)
        if opened == 0:  # every violated path needs an arc outside the pool: rebuild the pool around them
            rebuilds += 1
            more_a, more_b = smallest_arcs(L, pix, piy, pool_k)
            keep_a, keep_b = graph.open_keys()
            graph = _Pool(L, supply, np.union1d(graph.pa, np.union1d(more_a, out_a)),
                          np.union1d(graph.pb, np.union1d(more_b, out_b)), par)
            graph.open(np.union1d(keep_a, out_a), np.union1d(keep_b, out_b))
    ka, kb = graph.pa, graph.pb
    return {"ka": ka, "kb": kb, "fa": fa, "fb": fb, "pix": pix, "piy": piy, "rounds": rounds, "rebuilds": rebuilds,
            "violated": violated, "arcs": int(len(ka) + len(kb)), "open_arcs": graph.open_count(),
            "timed_out": timed}


class _Pool:
    """A ``pylmcf.Graph`` on the arcs ``pa``, ``pb`` (sorted keys) of which only the opened ones have their real
    cost; the others cost more than any path of real arcs (so carry no flow at an optimum: the graph of open arcs
    holds a feasible flow, :func:`corner_paths`). Opening arcs and solving again continues from the previous
    basis (pylmcf's warm restart on a fixed graph)."""

    def __init__(self, L: Layers, supply, pa, pb, par) -> None:
        import pylmcf

        self.L, self.pa, self.pb = L, pa, pb
        starts, ends, self.real, self.ob = layer_arcs(L, pa, pb)
        self.pos_b = np.empty(len(pb), np.int64)
        self.pos_b[self.ob] = np.arange(len(pa), len(pa) + len(pb))
        closed = (int(max(L.TA.max(initial=0), L.TB.max(initial=0))) + 1) * L.nodes
        self.costs = np.full(len(starts), closed, np.int64)
        self.graph = pylmcf.Graph(L.nodes, starts, ends)
        self.graph.set_pivot_rule(str(par["pivot_rule"]))
        self.graph.set_node_supply(supply)
        self.graph.set_edge_capacities(np.full(len(starts), 1 << int(par["mass_bits"]), np.int64))

    def open(self, ka, kb):
        """Give the arcs ``ka``, ``kb`` found in the pool their real cost; returns those not in it and how many
        arcs were closed before."""
        ia, hit_a = _find(self.pa, ka)
        ib, hit_b = _find(self.pb, kb)
        at = np.concatenate([ia[hit_a], self.pos_b[ib[hit_b]]])
        opened = int((self.costs[at] != self.real[at]).sum())
        self.costs[at] = self.real[at]
        return ka[~hit_a], kb[~hit_b], opened

    def open_keys(self):
        """The keys of the open arcs, ``(ka, kb)``."""
        na = len(self.pa)
        return self.pa[self.costs[:na] == self.real[:na]], self.pb[self.costs[self.pos_b] == self.real[self.pos_b]]

    def open_count(self) -> int:
        return int((self.costs == self.real).sum())

    def solve(self):
        """LEMON's network simplex: ``(flow_a, flow_b, pi_x, pi_y)`` (int64; flows in the pool's key order)."""
        self.graph.set_edge_costs(self.costs)
        self.graph.solve()
        flow = self.graph.result()
        pi = self.graph.potentials()
        L = self.L
        return flow[:len(self.pa)], flow[self.pos_b], pi[:L.n], pi[L.n + L.K1 * L.K2:]


def _find(sorted_keys: np.ndarray, keys: np.ndarray):
    """Positions of ``keys`` in ``sorted_keys`` and whether each is there."""
    at = np.minimum(np.searchsorted(sorted_keys, keys), max(len(sorted_keys) - 1, 0))
    hit = sorted_keys[at] == keys if len(sorted_keys) else np.zeros(len(keys), bool)
    return at, hit
