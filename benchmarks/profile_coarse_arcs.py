"""Cold shortlist W1 of one full-size trajectory measure, with and without a first shortlist seeded by the exact
plan of the points binned on a 16x16 / 32x32 grid (the prototype of otbench.compare.metrics.coarse_arcs, since replaced by the
shortlist solver's init="multiscale": benchmarks/compare_metric_cost.py).

Not a test. Usage (output of 2026-12-16 in results/compare/w_solver_profile.txt, section 6)::

    nice -n 10 taskset -c 1 python benchmarks/profile_coarse_arcs.py random-walk,lawnmower
"""
import time, sys, numpy as np, otbench, scipy.sparse as sp
from otbench.compare import metrics as m
from otbench.transport.problem import TransportProblem
from otbench.transport.solve import solve
sc = otbench.paper_scenario().replace(seed=0); Y = otbench.draw_samples(sc); b = np.full(len(Y), 1/len(Y))
def coarse_init(prob, cells):
    x = prob.x; lo = x.min(0); span = np.ptp(x, 0).max() or 1.0
    g = np.floor((x - lo) / span * cells).clip(0, cells - 1).astype(np.int64)
    key = g[:, 0] * cells + g[:, 1]
    uk, inv = np.unique(key, return_inverse=True)
    a_c = np.bincount(inv, prob.a); xc = np.column_stack([np.bincount(inv, prob.a * x[:, 0]), np.bincount(inv, prob.a * x[:, 1])]) / a_c[:, None]
    r = solve(TransportProblem(xc, a_c, prob.y, prob.b), "emd")
    rr, cc, _ = __import__("otbench.transport.certificate", fromlist=["x"]).as_coo_parts(r.plan)
    # lift: every point of cluster c gets the arcs of c
    order = np.argsort(inv, kind="stable"); starts = np.searchsorted(inv[order], np.arange(len(uk)))
    counts = np.bincount(inv, minlength=len(uk))
    rows, cols = [], []
    by_c = np.argsort(rr, kind="stable"); rr, cc = rr[by_c], cc[by_c]
    cs = np.searchsorted(rr, np.arange(len(uk))); ce = np.searchsorted(rr, np.arange(len(uk)), side="right")
    for c in range(len(uk)):
        pts = order[starts[c]:starts[c] + counts[c]]; js = cc[cs[c]:ce[c]]
        rows.append(np.repeat(pts, len(js))); cols.append(np.tile(js, len(pts)))
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    return sp.coo_array((np.ones(len(rows)), (rows, cols)), shape=(prob.n, prob.m))
for name in sys.argv[1].split(","):
    r = otbench.explore(sc, Y, strategy=name); _, P = m.trajectory(r)
    prob = m._w1_problem(P, Y)
    t = time.perf_counter(); a = solve(prob, "emd-shortlist", keep_plan=False); ta = time.perf_counter() - t
    out = [f"{name} n={prob.n} cold {ta:.1f}s r={a.info['rounds']}"]
    for cells in (16, 32):
        t = time.perf_counter(); pi = coarse_init(prob, cells); ti = time.perf_counter() - t
        c = solve(prob, "emd-shortlist", keep_plan=False, plan_init=pi); tc = time.perf_counter() - t
        out.append(f"cells{cells}: {tc:.1f}s (init {ti:.1f}) r={c.info['rounds']} arcs={c.info['arcs']} same={abs(c.value-a.value)/a.value:.1e}")
    print(" | ".join(out), flush=True)
