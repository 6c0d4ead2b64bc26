"""The committed bench tables (``results/bench/``, ``results/bench_transport/``) reproduced at HEAD, one sample each.

Each test re-runs the cheapest representative row(s) of one table with the settings the table records (its
``command`` column; defaults where the command gave none) and compares every deterministic field: statuses,
counts, hashes exactly; objective values and certified bounds to 1e-9 relative (each exact value is certified
to 1e-9). Times and memory are not compared. A difference fails naming the table, the row and both values.
"""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pandas as pd
import pytest
from results_reproduce_check import RESULTS, differences

BENCH = RESULTS / "bench"
TRANSPORT = RESULTS / "bench_transport"


def test_step_bench_rows_at_the_smallest_size_are_reproduced():
    """results/bench/steplp: at N = 100 (``otbench bench all``: seed 0), the captured instances' steps, positive
    counts and greedy objectives, and greedy's and highs-direct's certified objectives, are HEAD's."""
    from otbench.bench.instances import steplp_instances
    from otbench.registry import get_solver

    path = BENCH / "steplp" / "steplp.parquet"
    table = pd.read_parquet(path)
    assert set(table["command"]) == {"otbench bench all --out results/bench"}
    # (the seed column, where the table has it; a table written before it has the command's default, 0)
    seed = int(table["seed"].iloc[0]) if "seed" in table else 0
    insts = {i.kind: i for i in steplp_instances(100, seed=seed)}
    rows = table[(table["N"] == 100) & (table["repeat"] == 0) & table["solver"].isin(["greedy", "highs-direct"])]
    assert len(rows) == 8, len(rows)
    bad = []
    for _, r in rows.iterrows():
        inst = insts[r["instance"]]
        res = get_solver(r["solver"]).solve(inst.problem)
        got = {"step": inst.step, "n_positive": inst.n_positive, "greedy_objective": inst.greedy_objective,
               "status": str(res.status), "objective": float(res.objective)}
        bad += differences("results/bench/steplp/steplp.parquet", f"{r['solver']} {r['instance']} N=100",
                           {k: r[k] for k in got}, got)
    assert not bad, bad


def test_explore_bench_greedy_row_is_reproduced():
    """results/bench/explore: greedy's run of the paper scenario (N, M, seed as recorded) has the committed T,
    agent-steps and the SHA-1 of every position."""
    from otbench.engine import explore
    from otbench.scenario import draw_samples, paper_scenario

    table = pd.read_parquet(BENCH / "explore" / "explore.parquet")
    r = table[(table["solver"] == "greedy") & (table["instance"] == "paper")].iloc[0]
    sc = paper_scenario().replace(N=int(r["N"]), M=int(r["M"]), seed=int(r["seed"]))
    res = explore(sc, draw_samples(sc), solver="greedy")
    h = hashlib.sha1()
    for c in ("step", "agent", "x", "y"):  # (as otbench.bench.explore.ExploreWorker hashes them)
        h.update(np.ascontiguousarray(res.steps[c]).tobytes())
    got = {"status": res.status, "T": int(res.T), "agent_steps": int(sum(res.steps_per_agent)),
           "n_agents": sc.n_agents, "positions_sha1": h.hexdigest()}
    bad = differences("results/bench/explore/explore.parquet", "greedy paper", {k: r[k] for k in got}, got)
    assert not bad, bad


def _exact_bench_instance(m: int, n: int, seed: int = 0):
    """The instance of the former exact-W bench that wrote results/bench/exact (its generator, removed with that
    bench, restated: two uniform clouds in the paper's domain, uniform masses, seeded by (seed, m, n, 11))."""
    from otbench.transport.problem import TransportProblem

    rng = np.random.default_rng([int(seed), m, n, 11])
    x = rng.uniform((0.0, 0.0), (1500.0, 1800.0), size=(m, 2))
    y = rng.uniform((0.0, 0.0), (1500.0, 1800.0), size=(n, 2))
    return TransportProblem(x=x, a=np.full(m, 1.0 / m), y=y, b=np.full(n, 1.0 / n))


def test_exact_bench_values_at_the_smallest_size_are_heads_certified_w():
    """results/bench/exact (written by a bench HEAD no longer has): at 100 x 100 every exact backend's committed W
    is HEAD's certified W (to 1e-9 relative; clarabel, an interior-point solver, to its recorded difference)."""
    from otbench.transport import solve

    table = pd.read_parquet(BENCH / "exact" / "exact.parquet")
    rows = table[(table["size"] == 10_000) & (table["repeat"] == 0) & (table["status"] == "optimal")]
    assert set(rows["solver"]) >= {"pot", "highs"}, set(rows["solver"])
    res = solve(_exact_bench_instance(100, 100))
    assert res.status == "optimal"
    bad = []
    for _, r in rows.iterrows():
        rtol = 1e-9 if r["solver"] != "clarabel" else max(1e-9, 2 * float(r["rel_diff_to_pot"]))
        bad += differences("results/bench/exact/exact.parquet", f"{r['solver']} 100x100",
                           {"value": r["value"]}, {"value": res.value}, rtol=rtol)
    assert not bad, bad


#: Solvers whose answers depend on the machine's BLAS kernel (OpenBLAS picks it by CPU): POT's screenkhorn
#: (an L-BFGS-B solve) gives values differing from the 5th digit under the Haswell, Prescott and SkylakeX
#: kernels of one machine; its status is compared, its values are not.
MACHINE_DEPENDENT = {"screenkhorn"}
_TRANSPORT_FIELDS = ("status", "value", "lower", "upper", "certified", "iterations")


def _transport_rows_reproduced(table_name: str, rows: pd.DataFrame, instance) -> list[str]:
    from otbench.transport import solve

    bad = []
    for _, r in rows.iterrows():
        params = json.loads(r["params"])
        name = "exact" if r["solver"] == "reference:exact" else r["solver"]
        res = solve(instance.problem, name, **params)
        got = {"status": str(res.status), "value": res.value, "lower": res.lower, "upper": res.upper,
               "certified": bool(res.status == "optimal"), "iterations": getattr(res, "iterations", None)}
        fields = ("status",) if r["solver"] in MACHINE_DEPENDENT else _TRANSPORT_FIELDS
        want = {k: r[k] for k in fields if k in r and not (k == "iterations" and pd.isna(r[k]))}
        if r["solver"] == "reference:exact":
            want.pop("certified", None)
        bad += differences(table_name, f"{r['instance']} {r['solver']} {r['params']}", want, got)
    return bad


def test_transport_bench_rows_of_the_smallest_uniform_instance_are_reproduced():
    """results/bench_transport/transport.parquet: on uniform n = m = 100 (seed 0), each solver's first parameter
    setting gives the committed status, W, certified interval and iteration count."""
    from otbench.bench.transport.families import make_instances

    table = pd.read_parquet(TRANSPORT / "transport.parquet")
    assert set(table["command"]) == {"otbench bench transport --out results/bench_transport"}
    rows = table[(table["instance"] == "uniform/n100-m100/s0") & (table["repeat"] == 0) & (table["role"] == "solver")
                 & table["status"].isin(["optimal", "approximate"])]
    rows = rows.sort_values("sample").groupby("solver", sort=True).head(1)
    assert len(rows) >= 8, sorted(rows["solver"])
    (inst,) = make_instances("uniform", 100, seed=0)
    assert inst.id == "uniform/n100-m100/s0"
    bad = _transport_rows_reproduced("results/bench_transport/transport.parquet", rows, inst)
    assert not bad, bad


@pytest.mark.parametrize("run, instance, solver", [
    ("1-exact-1e4", "dotmark/Shapes/r128/s0p0", "emd"),
    ("2-shortlist-1e4", "dotmark/Shapes/r64/s0p0", "reference:exact"),
])
def test_transport_bench_supplement_runs_cheapest_row_is_reproduced(run, instance, solver):
    """results/bench_transport/runs/*: the cheapest certified row (the DOTmark Shapes pair, seed 0) gives the
    committed W at HEAD."""
    from otbench.bench.transport.families import dotmark_instance

    table = pd.read_parquet(TRANSPORT / "runs" / run / "transport.parquet")
    rows = table[(table["instance"] == instance) & (table["solver"] == solver)]
    assert len(rows) == 1 and rows["status"].iloc[0] == "optimal", rows[["solver", "status"]]
    resolution = int(rows["gen_size"].iloc[0])
    inst = dotmark_instance("Shapes", resolution, seed=0)
    assert inst.id == instance
    bad = _transport_rows_reproduced(f"results/bench_transport/runs/{run}/transport.parquet", rows, inst)
    assert not bad, bad


def test_transport_bench_combined_table_holds_its_runs_rows():
    """results/bench_transport/transport_all.parquet combines the three runs: every certified row of the smallest
    uniform instance there is that run's row (W, interval, status), so it is reproduced with them."""
    combined = pd.read_parquet(TRANSPORT / "transport_all.parquet")
    main = pd.read_parquet(TRANSPORT / "transport.parquet")
    key = ["instance", "solver", "params", "repeat"]
    sel = combined[(combined["instance"] == "uniform/n100-m100/s0") & (combined["role"] == "solver")]
    merged = sel.merge(main, on=key, suffixes=("", "_run"))
    assert len(merged) == len(sel) > 0
    bad = []
    for _, r in merged.iterrows():
        bad += differences("results/bench_transport/transport_all.parquet", f"{r['solver']} {r['params']}",
                           {k: r[k] for k in ("status", "value", "lower", "upper")},
                           {k: r[f"{k}_run"] for k in ("status", "value", "lower", "upper")}, rtol=0.0)
    assert not bad, bad


def test_strategy_step_cost_rows_of_the_paper_and_d2oc_are_reproduced():
    """results/compare/step_cost.csv (``benchmarks/bench_strategies.py --seeds 0-2``, docs/results-compare.md):
    the paper's rule (its cheapest row, the indexed path) and D2OC have the committed median T and agent-steps
    over seeds 0-2 (every path gives the same run)."""
    import statistics

    import otbench

    table = pd.read_csv(RESULTS / "compare" / "step_cost.csv")
    sc = otbench.paper_scenario()
    bad = []
    for name, path in (("paper", "indexed"), ("d2oc", "compiled")):
        r = table[(table["strategy"] == name) & (table["path"] == path)].iloc[0]
        assert r["seeds"] == 3
        runs = [otbench.explore(sc.replace(seed=s), strategy=name, path=path) for s in range(3)]
        got = {"T_median": statistics.median(x.T for x in runs),
               "agent_steps_median": statistics.median(int((x.steps["step"] >= 1).sum()) for x in runs)}
        bad += differences("results/compare/step_cost.csv", f"{name} {path}",
                           {k: r[k] for k in got}, got, rtol=0.0)
    assert not bad, bad


#: Relative tolerance of the ergodic run's committed W values. The run's path depends on the CPU in its last bits:
#: at 6fb9832, which reproduced after.csv to 1e-9 in CI, an AMD EPYC without AVX-512 gives the same number of points
#: and W values up to 6.7e-7 apart (w_agent2; w@3000 1.3e-7), each equal to dense ``ot.emd2`` on that machine's own
#: trajectory to 1e-14 (so the path differs, not the solvers); numpy dispatches float64 ``cos`` and ``einsum`` (the
#: strategy's Fourier basis) to other kernels with AVX-512, the likely cause. 1e-5 holds that, not a changed run.
ERGODIC_RTOL = 1e-5


def test_metric_cost_values_of_the_ergodic_strategy_are_reproduced():
    """results/compare/metric_cost/after.csv (``benchmarks/compare_metric_cost.py --seed 1 --every 250``): the
    ergodic strategy's certified W1 curve, agents' W1 and W2 at M (its cheapest row group) are HEAD's to
    :data:`ERGODIC_RTOL` (the run's last bits depend on the CPU)."""
    import otbench
    from otbench.scenario import draw_samples

    measure = _benchmark_module("compare_metric_cost").measure
    want = pd.read_csv(RESULTS / "compare" / "metric_cost" / "after.csv")
    want = want[want["strategy"] == "ergodic"].set_index("what")["value"]
    sc = otbench.paper_scenario().replace(seed=1)
    got = pd.DataFrame(measure("ergodic", sc, draw_samples(sc), 250)).set_index("what")["value"]
    assert sorted(got.index) == sorted(want.index)
    bad = differences("results/compare/metric_cost/after.csv", "ergodic seed 1", want.to_dict(), got.to_dict(),
                      rtol=ERGODIC_RTOL)
    assert not bad, bad


def _benchmark_module(name: str):
    """The module ``benchmarks/<name>.py`` (a script folder, not a package)."""
    import importlib.util

    from results_reproduce_check import ROOT

    spec = importlib.util.spec_from_file_location(f"_bench_{name}", ROOT / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
