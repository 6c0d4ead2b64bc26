import sys, json, time, numpy as np, ot
sys.path.insert(0, "solvers"); sys.path.insert(0, "/tmp/h13")
import transport_shortlist as ts
from exp import solve_sparse
from otbench.transport import TransportProblem
from otbench.transport.coarse import grid_cells
from otbench.transport.certificate import certify, reduced_cost_violations, c_transform_rows, c_transform_cols, dual_value, northwest_corner
import scipy.sparse as sp

def coarse_duals(p, cells):
    cx, ca, lx = grid_cells(p.x, p.a, min(cells, p.n))
    cy, cb, ly = grid_cells(p.y, p.b, min(cells, p.m))
    C = np.sqrt(np.maximum(ot.dist(cx, cy), 0.0))
    G, log = ot.emd(ca, cb * (ca.sum() / cb.sum()), C, numItermax=1_000_000_000, check_marginals=False, log=True)
    return cx, cy, log["u"], log["v"], log["cost"]

def main(path, cells=2000, k=20, delta=1.0, warm=True, maxr=30, budget=900, per_row=20, tight_k=0):
    d = np.load(path); p = TransportProblem(d["x"], d["a"], d["y"], d["b"]).normalized()
    t0 = time.perf_counter()
    cx, cy, uc, vc, cc = coarse_duals(p, cells)
    # v on fine targets: c-transform of coarse u (coarse sources -> fine targets)
    q = TransportProblem(cx, np.full(len(cx), 1/len(cx)), p.y, p.b)
    v0 = c_transform_cols(q, uc)
    u = c_transform_rows(p, v0); v = c_transform_cols(p, u)
    lb = dual_value(p, u, v)
    t1 = time.perf_counter()
    vr, vc_, _ = reduced_cost_violations(p, u, v, -delta, per_row=k)
    oi = np.argsort(p.x[:, 0], kind="stable"); oj = np.argsort(p.y[:, 0], kind="stable")
    wi, wj, _ = northwest_corner(p.a[oi], p.b[oj])
    keys = ts._sorted_unique(np.concatenate([vr * p.m + vc_, oi[wi] * p.m + oj[wj]]))
    print(f"coarse {len(cx)}x{len(cy)} cost {cc:.6f} fine lb {lb:.6f} arcs {len(keys)} t {t1-t0:.2f}+{time.perf_counter()-t1:.2f}s", flush=True)
    uv = (u, v)
    for r in range(maxr):
        t1 = time.perf_counter()
        fs, ft, fv, u, v, code = solve_sparse(p, keys, uv if warm else None)
        t2 = time.perf_counter()
        uv = (u, v)
        plan = sp.coo_array((fv, (fs, ft)), shape=(p.n, p.m))
        cert = certify(p, plan, (None, v))
        gap = (cert.upper - cert.lower) / abs(cert.upper)
        vr, vc_, worst = reduced_cost_violations(p, u, v, 1e-12, per_row=per_row)
        new = ts._absent(keys, vr * p.m + vc_)
        t3 = time.perf_counter()
        print(f"round {r+1} arcs {len(keys)} solve {t2-t1:.2f}s check+cert {t3-t2:.2f}s code {code} up {cert.upper:.8f} gap {gap:.2e} worst {worst:.2e} new {len(new)} total {t3-t0:.1f}s", flush=True)
        if len(new) == 0 or gap <= 1e-10 or t3 - t0 > budget:
            break
        keys = np.insert(keys, np.searchsorted(keys, new), new)

if __name__ == "__main__":
    kw = json.loads(sys.argv[2]) if len(sys.argv) > 2 else {}
    main(sys.argv[1], **kw)
