"""Cold shortlist W1 at M against the same solve seeded with otbench.compare.metrics.coarse_arcs, seed 0 of the
paper's map, in one process (so both see the same load). Not a test. Output in results/compare/w_solver_profile.txt::

    nice -n 10 taskset -c 1 python benchmarks/profile_coarse_arcs_pkg.py lloyd
"""
import time, sys, numpy as np, otbench
from otbench.compare import metrics as m
from otbench.transport.solve import solve
sc = otbench.paper_scenario().replace(seed=0); Y = otbench.draw_samples(sc)
for name in sys.argv[1].split(","):
    r = otbench.explore(sc, Y, strategy=name); _, P = m.trajectory(r); prob = m._w1_problem(P, Y)
    t = time.perf_counter(); a = solve(prob, "emd-shortlist", keep_plan=False); ta = time.perf_counter() - t
    t = time.perf_counter(); pi = m.coarse_arcs(prob); c = solve(prob, "emd-shortlist", keep_plan=False, plan_init=pi); tc = time.perf_counter() - t
    print(name, prob.n, f"cold {ta:.1f}s r={a.info['rounds']} | coarse {tc:.1f}s r={c.info['rounds']} arcs={c.info['arcs']} init_arcs={pi.nnz} same={abs(c.value-a.value)/a.value:.1e}", flush=True)
