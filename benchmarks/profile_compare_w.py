"""Where the exact W of one full-size compare run goes: each grid step's W1 by the dense simplex and by the
shortlist solver (cold), on seed 0 of the paper's map, for the strategies given.

Not a test. Usage (the output of 2026-12-15/16 is in results/compare/w_solver_profile.txt)::

    nice -n 10 taskset -c 0 python benchmarks/profile_compare_w.py paper,lloyd,random-walk 0 500 emd,emd-shortlist
"""
import sys, time, numpy as np
import otbench
from otbench.engine.loop import explore
from otbench.scenario import draw_samples
from otbench.compare.metrics import trajectory, _merged, step_grid
from otbench.transport.problem import TransportProblem
from otbench.transport.solve import solve
strats = sys.argv[1].split(",")
seed = int(sys.argv[2]); every = int(sys.argv[3])
sc = otbench.paper_scenario().replace(seed=seed)
Y = draw_samples(sc)
b = np.full(len(Y), 1/len(Y))
for name in strats:
    t0 = time.perf_counter(); res = explore(sc, Y, strategy=name); te = time.perf_counter()-t0
    st, P = trajectory(res); o = np.argsort(st, kind="stable"); st, P = st[o], P[o]
    grid = step_grid(sc.M, every)
    print(f"{name}: T={res.T} agent-steps={len(st)} explore {te:.2f}s", flush=True)
    last=-1
    for t in grid:
        n = int(np.searchsorted(st, t, side="right"))
        if n == last: continue
        last = n
        pts, c = _merged(P[:n])
        pr = TransportProblem(pts, c/c.sum(), Y, b)
        for solver in sys.argv[4].split(","):
            t1=time.perf_counter(); r = solve(pr, solver, keep_plan=False); dt=time.perf_counter()-t1
            print(f"  t={t} n={n} distinct={len(pts)} {solver}: {dt:.2f}s W={r.value:.6f} {r.status} {r.info.get('rounds','')}", flush=True)
