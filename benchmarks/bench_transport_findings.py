"""Print the figures quoted in results/bench_transport/notes.md and the README, read off the transport bench's table.

Usage::

    python benchmarks/bench_transport_findings.py [results/bench_transport] > results/bench_transport/findings.txt

Every number printed here is computed from the committed table (the main run combined with the
supplementary runs under runs/, :func:`otbench.bench.transport.report.read_combined`); nothing is measured anew.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from otbench.bench.transport.report import hits_frame, read_combined


def _fmt(x: float) -> str:
    return "-" if not np.isfinite(x) else f"{x:.3g}"


def main(folder: str = "results/bench_transport") -> None:
    t = read_combined(Path(folder))
    runs = t.groupby("run_id", sort=False)["command"].first()
    print("runs:")
    for rid, cmd in runs.items():
        print(f"  {rid}: {cmd}")
    h = hits_frame(t)
    ok = t[t["status"].isin(["optimal", "approximate"]) & (t["role"] == "solver")]

    print("\n1. exact solvers, median seconds and largest peak RSS (MiB) per instance (paper and 1e4 classes):")
    ex = ok[ok["exact"] & (ok["status"] == "optimal") & (ok["size_class"] != "")]
    g = ex.groupby(["size_class", "family", "instance", "solver"], sort=False).agg(
        s=("seconds", "median"), rss=("rss_peak", "max"))
    for (cls, fam, inst, solver), r in g.iterrows():
        print(f"  {cls:5s} {inst:48s} {solver:14s} {r['s']:8.3f} s  {r['rss'] / 2**20:7.0f} MiB")

    print("\n2. approximate solvers: the smallest relative error each reached per family at the paper size,")
    print("   with the time of that run (and the cheapest run within 1e-2 of W*, if any):")
    ap = h[~h["exact"].astype(bool) & (h["size_class"] == "paper")]
    for (fam, solver), g2 in ap.groupby(["family", "solver"], sort=False):
        best = g2.loc[g2["rel_error"].astype(float).idxmin()]
        within = g2[g2["rel_error"] <= 1e-2]
        cheapest = _fmt(float(within["seconds"].min())) + " s" if len(within) else "never"
        print(f"  {fam:18s} {solver:22s} best {float(best['rel_error']):.2e} in {float(best['seconds']):.3g} s"
              f" ({best['instance']}); within 1e-2: {cheapest} on {within['instance'].nunique()} of "
              f"{g2['instance'].nunique()} instance(s)")

    print("\n3. statuses other than optimal/approximate/skipped/unavailable, by solver and message start:")
    bad = t[t["status"].isin(["failed", "timeout"])]
    for (solver, status, msg), g3 in bad.groupby(["solver", "status", bad["message"].str[:70]], sort=False):
        print(f"  {solver:22s} {status:8s} x{len(g3):3d}  sizes {sorted(set(g3['size']))}  {msg}")

    print("\n4. emd-shortlist on the DOTmark-style pairs: seconds and rounds (iterations) per instance:")
    sl = ok[(ok["solver"] == "emd-shortlist") & (ok["family"] == "dotmark")]
    for (r, inst), g5 in sl.groupby(["gen_size", "instance"], sort=True):
        print(f"  {int(r):4d}² {inst:40s} {float(g5['seconds'].median()):8.3f} s  rounds {g5['iterations'].iloc[0]}")

    print("\n5. certificates against W*:")
    iv = ok["interval_ok"].dropna().astype(bool)
    print(f"  intervals containing W*: {int(iv.sum())} of {len(iv)}")
    exo = ok[ok["exact"] & (ok["status"] == "optimal")]
    print(f"  certified exact answers: {len(exo)}, largest |value - W*| / W*: {float(exo['rel_error'].max()):.2e}")
    unc = ok[ok["exact"] & (ok["status"] == "approximate")]
    for solver, g4 in unc.groupby("solver"):
        print(f"  {solver}: {len(g4)} answer(s) not certified (relative gap up to {float(g4['rel_gap'].max()):.2e}, "
              f"error to W* up to {float(g4['rel_error'].max()):.2e})")
    noref = t[(t["role"] == "solver") & t["w_star"].isna()]["instance"].unique()
    print(f"  instances without a certified W*: {len(noref)} {sorted(noref)[:10]}")


if __name__ == "__main__":
    main(*sys.argv[1:])
