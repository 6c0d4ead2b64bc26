"""Sweeps of transport-bench cells (``task = "transport"``): parsing, a real Dask cluster, resumption, summary."""

from __future__ import annotations

from pathlib import Path

import pytest

from otbench.sweep import expand, load_sweep, parse_sweep, read_records, run_sweep, summarize_sweep

TEXT = """
task = "transport"
[base]
preset = "paper"
N = 120
M = 60
[grid]
family = "uniform"
size = 25
solver = ["emd-shortlist", "emd"]
seed = [3]
time_limit = 60
"""


def _quiet(msg: str) -> None:
    pass


def test_transport_grid_keys_parse_and_belong_to_transport_only():
    """family, size, repeats and time_limit parse for task = "transport" and are refused for other kinds."""
    spec = parse_sweep({"task": "transport", "grid": {"family": ["gmm", "uniform"], "size": [100, 1000],
                                                      "solver": "emd", "time_limit": 30, "repeats": 2}})
    assert spec.n_tasks == 4 and spec.grid["size"] == (100, 1000) and spec.grid["time_limit"] == (30.0,)
    for key, val in (("family", "gmm"), ("size", 10), ("time_limit", 5.0), ("repeats", 1)):
        with pytest.raises(ValueError, match=f"grid.{key} applies only to task = 'transport'"):
            parse_sweep({"task": "explore", "grid": {key: val}})
    with pytest.raises(TypeError, match=r"grid.size\[0\] must be an integer"):
        parse_sweep({"task": "transport", "grid": {"size": "big"}})


def test_transport_cost_key_parses_and_unknown_costs_are_refused():
    """cost takes the transport layer's cost names (one task per cost) and refuses any other before any work."""
    spec = parse_sweep({"task": "transport", "grid": {"cost": ["euclidean", "sqeuclidean"], "solver": "emd"}})
    assert spec.n_tasks == 2 and spec.grid["cost"] == ("euclidean", "sqeuclidean")
    with pytest.raises(ValueError, match=r"grid.cost\[0\] must be one of euclidean, sqeuclidean, got 'manhattan'"):
        parse_sweep({"task": "transport", "grid": {"cost": "manhattan"}})
    with pytest.raises(ValueError, match="grid.cost applies only to task = 'transport'"):
        parse_sweep({"task": "explore", "grid": {"cost": "euclidean"}})


def test_transport_sweep_on_cluster_matches_a_direct_solve_and_resumes(tmp_path: Path):
    """A transport sweep (two solvers on one seeded cloud) on a real cluster records both cells certified with the
    W that a direct dense emd solve of the same seeded instance gives (1e-9 relative); a re-run finds nothing
    pending and starts no task; the summary has one row per solver."""
    from dask.distributed import LocalCluster

    from otbench.transport import solve
    from otbench.bench.transport.families import cloud_instance

    path = tmp_path / "sweep.toml"
    path.write_text(TEXT, encoding="utf-8")
    out = tmp_path / "out"
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as c:
        assert run_sweep(path, out, scheduler=c.scheduler_address, progress=False, log=_quiet)["done"] == 2
        stored = (out / "records.parquet").read_bytes()
        again = run_sweep(path, out, scheduler=c.scheduler_address, progress=False, log=_quiet)
    assert again["done"] == 2 and again["pending"] == 0 and not (out / "tasks").exists()
    assert (out / "records.parquet").read_bytes() == stored  # nothing re-run (its seconds would differ)
    w = solve(cloud_instance("uniform", 25, seed=3).problem, "emd").value
    recs = read_records(out, expand(load_sweep(path)))
    assert sorted(r["row"]["solver"] for r in recs) == ["emd", "emd-shortlist"]
    for r in recs:
        assert r["status"] == "done" and r["row"]["statuses"] == "optimal" and r["row"]["certified_rows"] == 1
        assert (r["row"]["n"], r["row"]["m"]) == (25, 25)
        assert abs(r["row"]["w_star"] - w) <= 1e-9 * w and r["row"]["best_rel_error"] <= 1e-9
    md = summarize_sweep(out)["summary"].read_text()
    assert "certified rows / rows" in md and sum(line.startswith("| solver=") for line in md.splitlines()) == 2


def test_committed_transport_sweep_file_parses():
    """sweeps/transport_clouds.toml is a valid transport sweep: 2 families x 3 sizes x 2 solvers up to 10^5 points."""
    spec = load_sweep(Path(__file__).resolve().parents[2] / "sweeps" / "transport_clouds.toml")
    assert spec.kind == "transport" and spec.n_tasks == 12 and max(spec.grid["size"]) == 100_000
