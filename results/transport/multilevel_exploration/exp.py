import sys, json, time, numpy as np
sys.path.insert(0, "solvers")
import transport_shortlist as ts
from otbench.transport import TransportProblem
from otbench.transport.certificate import certify, reduced_cost_violations
from ot.lp.emd_wrap import emd_c_sparse
import scipy.sparse as sp

def solve_sparse(p, keys, warm=None):
    i, j = np.divmod(keys, p.m)
    cost = np.hypot(p.x[i, 0] - p.y[j, 0], p.x[i, 1] - p.y[j, 1])
    cost = np.maximum(cost, np.finfo(float).tiny)
    a, b = p.a, p.b * (p.a.sum() / p.b.sum())
    args = (a, b, i.astype(np.uint64), j.astype(np.uint64), cost, 1_000_000_000)
    if warm is not None:
        fs, ft, fv, c, u, v, code = emd_c_sparse(*args, np.ascontiguousarray(warm[0]), np.ascontiguousarray(warm[1]))
    else:
        fs, ft, fv, c, u, v, code = emd_c_sparse(*args)
    return fs.astype(np.int64), ft.astype(np.int64), fv, u, v, code

def main(path, init="multiscale", per_row=20, warm=False, cells=-1, maxr=30, budget=600):
    d = np.load(path); p = TransportProblem(d["x"], d["a"], d["y"], d["b"]).normalized()
    t0 = time.perf_counter()
    keys = ts.initial_arcs(p, 20, 20_000_000, None, ts._auto_cells(cells if init == "multiscale" else 0, p))
    print(f"init {init} arcs {len(keys)} {time.perf_counter()-t0:.2f}s", flush=True)
    uv = None
    for r in range(maxr):
        t1 = time.perf_counter()
        fs, ft, fv, u, v, code = solve_sparse(p, keys, uv if warm else None)
        t2 = time.perf_counter()
        uv = (u, v)
        plan = sp.coo_array((fv, (fs, ft)), shape=(p.n, p.m))
        cert = certify(p, plan, (None, v))
        gap = (cert.upper - cert.lower) / abs(cert.upper)
        vr, vc, worst = reduced_cost_violations(p, u, v, 1e-12, per_row=per_row)
        new = ts._absent(keys, vr * p.m + vc)
        t3 = time.perf_counter()
        print(f"round {r+1} arcs {len(keys)} solve {t2-t1:.2f}s check+cert {t3-t2:.2f}s code {code} gap {gap:.2e} worst {worst:.2e} new {len(new)} total {t3-t0:.1f}s", flush=True)
        if len(new) == 0 or gap <= 1e-10 or t3 - t0 > budget:
            break
        keys = np.insert(keys, np.searchsorted(keys, new), new)

if __name__ == "__main__":
    kw = json.loads(sys.argv[2]) if len(sys.argv) > 2 else {}
    main(sys.argv[1], **kw)
