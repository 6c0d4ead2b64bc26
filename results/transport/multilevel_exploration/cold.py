import sys, time, numpy as np
sys.path.insert(0, "solvers")
import transport_shortlist as ts
from otbench.transport import TransportProblem
from otbench.transport.base import Clock
d = np.load(sys.argv[1]); sub = TransportProblem(d["x"], d["a"], d["y"], d["b"]).normalized()
par = dict(ts.Solver.parameters); par.update(init="multilevel", k=int(sys.argv[2]))
clock = Clock()
keys, warm, levels = ts._multilevel_start(sub, par, clock, -1)
keys = ts._sorted_unique(np.concatenate([keys] + ts._base_arcs(sub)))
t = time.perf_counter()
for w in (None, warm, None, warm):
    t = time.perf_counter()
    G, u, v, log = ts._sparse_emd(sub, keys, 10**9, w)
    print("warm" if w is not None else "cold", len(keys), round(time.perf_counter() - t, 2), "s", log["cost"], flush=True)
