import sys, json, time, numpy as np, ot
sys.path.insert(0, "solvers"); sys.path.insert(0, "/tmp/h13")
import transport_shortlist as ts
from exp import solve_sparse
from otbench.transport import TransportProblem
from otbench.transport.coarse import grid_cells
from otbench.transport.certificate import certify, reduced_cost_violations, c_transform_rows, c_transform_cols, dual_value, northwest_corner
import scipy.sparse as sp

T0 = time.perf_counter()
def log(*a):
    print(f"[{time.perf_counter()-T0:7.1f}s]", *a, flush=True)

XFULL = [False]
def coarsen(p, nx, ny):
    cx, ca, _ = (p.x, p.a, None) if XFULL[0] else grid_cells(p.x, p.a, min(nx, p.n)); cy, cb, _ = grid_cells(p.y, p.b, min(ny, p.m))
    return TransportProblem(cx, ca, cy, cb * (ca.sum() / cb.sum()))

def colgen(p, keys, uv, gap_stop, per_row, maxr=50, tag=""):
    for r in range(maxr):
        t1 = time.perf_counter()
        fs, ft, fv, u, v, code = solve_sparse(p, keys, uv)
        t2 = time.perf_counter()
        uv = (u, v)
        plan = sp.coo_array((fv, (fs, ft)), shape=(p.n, p.m))
        cert = certify(p, plan, (None, v))
        gap = (cert.upper - cert.lower) / abs(cert.upper)
        vr, vc_, worst = reduced_cost_violations(p, u, v, 1e-12, per_row=per_row)
        new = ts._absent(keys, vr * p.m + vc_)
        log(f"{tag} round {r+1} arcs {len(keys)} solve {t2-t1:.2f}s check {time.perf_counter()-t2:.2f}s code {code} up {cert.upper:.10f} gap {gap:.2e} worst {worst:.2e} new {len(new)}")
        if len(new) == 0 or gap <= gap_stop:
            break
        keys = np.insert(keys, np.searchsorted(keys, new), new)
    return cert.potentials, cert, keys

def shortlist(p, u, v, k, delta):
    vr, vc_, _ = reduced_cost_violations(p, u, v, -delta, per_row=k)
    oi = np.argsort(p.x[:, 0], kind="stable"); oj = np.argsort(p.y[:, 0], kind="stable")
    wi, wj, _ = northwest_corner(p.a[oi], p.b[oj])
    return ts._sorted_unique(np.concatenate([vr * p.m + vc_, oi[wi] * p.m + oj[wj]]))

def main(path, coarse=400, factor=4, k=20, delta=1.0, per_row=20, mid_gap=1e-7, fine_k=None, xcap=None, cold_first=False, xfull=False):
    XFULL[0] = xfull
    d = np.load(path); p = TransportProblem(d["x"], d["a"], d["y"], d["b"]).normalized()
    # level sizes (ny), coarse to fine
    sizes = []
    ny = p.m
    while ny > coarse * 1.5:
        ny = ny // factor; sizes.append(ny)
    sizes = sizes[::-1]
    nxs = [max(1, int(round(p.n * s / p.m))) if xcap is None else min(p.n, xcap) for s in sizes]
    log("levels (nx, ny):", list(zip(nxs, sizes)), "fine", p.n, p.m)
    q = coarsen(p, nxs[0], sizes[0])
    C = np.sqrt(np.maximum(ot.dist(q.x, q.y), 0.0))
    G, lg = ot.emd(q.a, q.b, C, numItermax=1_000_000_000, check_marginals=False, log=True)
    uc = lg["u"]; log(f"level0 {q.n}x{q.m} dense cost {lg['cost']:.10f}")
    prev = q
    for li, (nx, ny) in enumerate(list(zip(nxs, sizes))[1:] + [(p.n, p.m)]):
        q = p if (nx, ny) == (p.n, p.m) else coarsen(p, nx, ny)
        t = TransportProblem(prev.x, prev.a, q.y, q.b * (prev.a.sum() / q.b.sum()))
        v0 = c_transform_cols(t, uc)
        u = c_transform_rows(q, v0); v = c_transform_cols(q, u)
        kk = fine_k if (q is p and fine_k) else k
        keys = shortlist(q, u, v, kk, delta)
        log(f"level{li+1} {q.n}x{q.m} transferred lb {dual_value(q,u,v):.10f} arcs {len(keys)}")
        (uc, vcur), cert, keys = colgen(q, keys, None if (cold_first and q is p) else (u, v), 1e-10 if q is p else mid_gap, per_row, tag=f"L{li+1}")
        prev = q
    log("done", cert.lower, cert.upper)

if __name__ == "__main__":
    kw = json.loads(sys.argv[2]) if len(sys.argv) > 2 else {}
    main(sys.argv[1], **kw)
