"""Sweeps: grid expansion, stable ids, a real Dask cluster, crash-safety and resumption."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from otbench.sweep import (
    TIMING_FIELDS,
    expand,
    load_sweep,
    parse_sweep,
    read_records,
    records_frame,
    run_sweep,
    run_task,
    summarize_sweep,
    summary_markdown,
    sweep_status,
    task_id,
)

SMALL = """
task = "explore"
[base]
preset = "paper"
N = 30
M = 20
[grid]
seeds = {{ start = 0, stop = {n_seeds} }}
r_comm = [50.0, inf]
{extra}
"""


def _write(tmp_path: Path, text: str, name: str = "sweep.toml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _strip(rec: dict) -> dict:
    """A record without its timing fields."""
    rec = {k: v for k, v in rec.items() if k not in TIMING_FIELDS}
    if rec.get("row"):
        rec["row"] = {k: v for k, v in rec["row"].items() if k not in TIMING_FIELDS}
    return rec


def _direct(spec) -> dict:
    """Run every task of ``spec`` in this process: id -> record without timing."""
    return {t.id: _strip(run_task(t.payload())) for t in expand(spec)}


def _cluster_records_match_direct(cluster, tmp_path: Path, text: str, done: int) -> list[dict]:
    """Run the sweep ``text`` on ``cluster``: all ``done`` tasks finish, and their records' rows are those of the
    same tasks run in-process. Returns the records."""
    path = _write(tmp_path, text)
    out = tmp_path / "out"
    assert run_sweep(path, out, scheduler=cluster.scheduler_address, progress=False, log=_quiet)["done"] == done
    spec = load_sweep(path)
    recs = read_records(out, expand(spec))
    assert {r["id"]: _strip(r) for r in recs} == _direct(spec)
    return recs



@pytest.fixture(scope="module")
def cluster():
    """A real two-process Dask cluster on loopback, closed after the module."""
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as c:
        yield c


def _quiet(msg: str) -> None:
    pass


def test_grid_expansion_and_stable_ids():
    """The grid expands to its Cartesian product, and ids depend on the parameters only."""
    data = {"task": "explore", "base": {"preset": "paper", "N": 30, "M": 20},
            "grid": {"seed": {"start": 0, "stop": 3}, "r_comm": [50, 100.0, "inf"], "h": 2}}
    tasks = expand(parse_sweep(data))
    assert len(tasks) == 9
    assert [t.params["seed"] for t in tasks[:3]] == [0, 0, 0]
    assert [t.params["r_comm"] for t in tasks[:3]] == [50.0, 100.0, "inf"]
    assert len({t.id for t in tasks}) == 9
    again = expand(parse_sweep({**data, "grid": {"seeds": [0, 1, 2], "r_comm": [50.0, 100, float("inf")], "h": [2]}}))
    assert [t.id for t in again] == [t.id for t in tasks]          # same params -> same id
    assert tasks[0].id == task_id("explore", tasks[0].base, {"seed": 0, "r_comm": 50.0, "h": 2})
    other = expand(parse_sweep({**data, "base": {"preset": "paper", "N": 31, "M": 20}}))
    assert not {t.id for t in other} & {t.id for t in tasks}       # a different base -> different ids
    assert tasks[0].config == "r_comm=50.0" and tasks[2].config == "r_comm=inf"
    with pytest.raises(ValueError, match="unknown grid key"):
        parse_sweep({"task": "explore", "grid": {"colour": [1]}})
    with pytest.raises(TypeError, match=r"grid\.h\[0\]"):
        parse_sweep({"task": "explore", "grid": {"h": ["three"]}})
    with pytest.raises(ValueError, match="definition applies only"):
        parse_sweep({"task": "explore", "grid": {"definition": ["share"]}})


def test_local_cluster_sweep_matches_direct_runs(cluster, tmp_path):
    """A sweep run through a real cluster's scheduler gives the rows of the same tasks run in-process."""
    path = _write(tmp_path, SMALL.format(n_seeds=3, extra="comm = ['relay', 'pairwise']"))
    out = tmp_path / "out"
    counts = run_sweep(path, out, scheduler=cluster.scheduler_address, progress=False, log=_quiet)
    assert counts == {"total": 12, "done": 12, "failed": 0, "timeout": 0, "pending": 0}
    spec = load_sweep(path)
    got = {r["id"]: _strip(r) for r in read_records(out, expand(spec))}
    assert got == _direct(spec)
    assert (out / "sweep.toml").read_text() == path.read_text()


def test_validate_bound_task_on_cluster(cluster, tmp_path):
    """A validate-bound sweep records bound_row fields equal to a direct check."""
    text = ('task = "validate-bound"\n[base]\npreset = "paper"\nN = 20\nM = 15\n'
            '[grid]\nseed = [0, 1]\ndefinition = ["share", "team"]\n')
    recs = _cluster_records_match_direct(cluster, tmp_path, text, 4)
    assert {"violations", "steps_checked", "ratio_max"} <= set(recs[0]["row"])
    summary = summary_markdown("validate-bound", expand(load_sweep(tmp_path / "sweep.toml")), recs).splitlines()
    assert summary[2].endswith("| what a zero shows |")  # (three agents: share and team hold by construction)
    assert all(line.endswith("| consistency check (holds by construction) |") for line in summary[4:])


def test_validate_bound_task_takes_a_transport_solver(tmp_path):
    """validate-bound's ``solver`` is the exact transport solver of each W: named in the row, W unchanged; a
    non-exact one fails that task with the error naming the solver."""
    text = ('task = "validate-bound"\n[base]\npreset = "paper"\nN = 12\nM = 10\n'
            '[grid]\nsolver = ["exact", "emd-shortlist", "sinkhorn-log"]\n')
    recs = [run_task(t.payload()) for t in expand(load_sweep(_write(tmp_path, text)))]
    assert [r["status"] for r in recs] == ["done", "done", "failed"]
    assert [r["row"]["solver"] for r in recs[:2]] == ["emd", "emd-shortlist"]
    a, b = recs[0]["row"], recs[1]["row"]
    assert a["steps_checked"] == b["steps_checked"] and a["violations"] == b["violations"] == 0
    assert b["max_w_minus_ub"] == pytest.approx(a["max_w_minus_ub"], rel=1e-9, abs=1e-12)
    assert "solver" in recs[2]["error"] and "exact transport solver" in recs[2]["error"]


def test_bound_trace_task_on_cluster(cluster, tmp_path):
    """A bound-trace sweep records the literal failures and the team tightness of a direct trace, and summarizes them."""
    text = ('task = "bound-trace"\n[base]\npreset = "paper"\nN = 30\nM = 45\nr_comm = 400.0\n'
            '[grid]\nseed = [0, 1]\nevery = [3]\n')
    recs = _cluster_records_match_direct(cluster, tmp_path, text, 2)
    row = recs[0]["row"]
    assert row["literal_steps"] > 0 and row["team_empirical_ratio_median"] >= 1.0
    summarize_sweep(tmp_path / "out")
    assert "runs with a literal violation" in (tmp_path / "out" / "summary.md").read_text()
    with pytest.raises(ValueError, match="rtol applies only"):
        parse_sweep({"task": "explore", "grid": {"rtol": [0.01]}})


def test_bound_trace_series_key_traces_only_the_named_series():
    """series = "literal" traces the agents alone (team columns NaN, summary '-'); an unknown name is refused."""
    spec = parse_sweep({"task": "bound-trace", "base": {"preset": "paper", "N": 30, "M": 45, "r_comm": 400.0},
                        "grid": {"seed": [0], "every": [3], "series": ["literal"]}})
    (task,) = expand(spec)
    rec = run_task(task.payload())
    row = rec["row"]
    assert rec["status"] == "done" and row["literal_steps"] > row["literal_grid_steps"] > 0
    assert row["literal_grid_violations"] <= min(row["literal_violations"], row["literal_grid_steps"])
    assert math.isnan(row["team_empirical_ratio_median"]) and row["team_assumption1_violations"] is None
    assert summary_markdown("bound-trace", [task], [rec]).splitlines()[-1].endswith("| -, - |")
    with pytest.raises(ValueError, match="grid.series\\[0\\] must be distinct comma-separated names"):
        parse_sweep({"task": "bound-trace", "grid": {"series": ["literal,team"]}})
    with pytest.raises(ValueError, match="series applies only"):
        parse_sweep({"task": "explore", "grid": {"series": ["literal"]}})


@pytest.fixture(scope="module")
def failing_sweep(cluster, tmp_path_factory):
    """A sweep whose n_agents = 5 tasks fail (the base has three starts), run on the cluster."""
    tmp = tmp_path_factory.mktemp("failing")
    path = _write(tmp, SMALL.format(n_seeds=3, extra="n_agents = [2, 5]"))
    out = tmp / "out"
    run_sweep(path, out, scheduler=cluster.scheduler_address, progress=False, log=_quiet)
    return path, out


def test_failing_task_is_recorded_and_the_rest_complete(failing_sweep):
    """Tasks that raise are recorded failed with their error, the others done, and status counts them."""
    path, out = failing_sweep
    assert sweep_status(out) == {"total": 12, "done": 6, "failed": 6, "timeout": 0, "pending": 0}
    recs = read_records(out, expand(load_sweep(path)))
    failed = [r for r in recs if r["status"] == "failed"]
    assert {r["params"]["n_agents"] for r in failed} == {5}
    assert all("n_agents must be in [1, 3]" in r["error"] and r["row"] is None for r in failed)
    assert all(r["row"]["n_agents"] == 2 for r in recs if r["status"] == "done")
    from otbench.cli import main

    assert main(["sweep", "status", str(out)]) == 0


def test_summarize_writes_table_and_one_row_per_configuration(failing_sweep):
    """summarize writes results.parquet/csv with every task and summary.md with one row per configuration."""
    _, out = failing_sweep
    written = summarize_sweep(out)
    table = pd.read_parquet(written["parquet"])
    assert len(table) == 12 and set(table["status"]) == {"done", "failed"}
    assert len(pd.read_csv(written["csv"])) == 12
    md = written["summary"].read_text()
    rows = [line for line in md.splitlines() if line.startswith("| r_comm=")]
    assert len(rows) == 4
    ok = next(line for line in rows if line.startswith("| r_comm=inf, n_agents=2 |"))
    T = table[(table["config"] == "r_comm=inf, n_agents=2")]["T"]
    assert ok.split("|")[2:5] == [" 3 ", " 3 ", " 0 "]                   # tasks, done, failed
    assert ok.split("|")[7].strip() == str(int(T.min()))
    bad = next(line for line in rows if "n_agents=5" in line)
    assert bad.split("|")[4].strip() == "3"                             # three failed


def test_timeout_is_recorded(cluster, tmp_path):
    """A task still running at its time limit is recorded timeout, not done."""
    text = 'task = "explore"\n[base]\npreset = "paper"\n[grid]\nseed = [0]\n'   # the full paper run, ~0.1-3 s
    path = _write(tmp_path, text)
    out = tmp_path / "out"
    counts = run_sweep(path, out, scheduler=cluster.scheduler_address, task_timeout=0.001, progress=False, log=_quiet)
    assert counts["timeout"] == 1 and counts["done"] == 0
    (rec,) = read_records(out, expand(load_sweep(path)))
    assert rec["status"] == "timeout" and rec["row"] is None


def test_cli_errors_are_one_line(tmp_path, capsys):
    """Bad sweep input exits 2 with one `otbench: error:` line."""
    from otbench.cli import main

    bad = _write(tmp_path, 'task = "explore"\n[grid]\ncolour = [1]\n', "bad.toml")
    broken = _write(tmp_path, "task = = 1\n", "broken.toml")
    for argv in (["sweep", str(bad), "--out", str(tmp_path / "o")],
                 ["sweep", str(broken), "--out", str(tmp_path / "o")],
                 ["sweep", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o")],
                 ["sweep", "status", str(tmp_path / "nothing")]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("otbench: error: ")


def _stored(out, spec) -> dict:
    """The records in ``out`` by task id (none while the store does not exist yet)."""
    try:
        return {r["id"]: r for r in read_records(out, expand(spec))}
    except (OSError, ValueError):  # (pyarrow's errors derive from these)
        return {}


def test_sigkill_then_resume(tmp_path):
    """A sweep killed with SIGKILL mid-way resumes to the uninterrupted result without redoing finished tasks."""
    text = ('task = "explore"\n[base]\npreset = "paper"\nN = 1600\nM = 1000\n'
            '[grid]\nseed = { start = 0, stop = 30 }\nr_comm = [100.0, inf]\n')
    path = _write(tmp_path, text)
    out = tmp_path / "out"
    spec = load_sweep(path)
    ids = {t.id for t in expand(spec)}
    cmd = [sys.executable, "-m", "otbench", "sweep", str(path), "--out", str(out), "--workers", "2", "--no-progress"]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            if len(_stored(out, spec)) >= 4:
                break
            time.sleep(0.02)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)   # the driver, its scheduler and its worker processes
        except ProcessLookupError:
            pass
        proc.wait(timeout=30)
    before = _stored(out, spec)
    assert 4 <= len(before) < len(ids), f"kill came too late or too early: {len(before)} of {len(ids)} records"

    rerun = subprocess.run(cmd, check=False, capture_output=True, text=True, env=env, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    assert f"{len(ids) - len(before)} of {len(ids)} tasks to run ({len(before)} already recorded)" in rerun.stdout
    after = _stored(out, spec)
    assert set(after) == ids                                               # every task exactly once
    assert all(after[tid]["seconds"] == rec["seconds"] for tid, rec in before.items())  # not redone
    assert {tid: _strip(rec) for tid, rec in after.items()} == _direct(spec)


def test_compare_task_on_cluster_matches_otbench_compare(cluster, tmp_path):
    """A compare sweep (strategy x seed) on the cluster records, per task, the same exact W1 and coverage as
    otbench.compare.runner.compare on that strategy and seed; its summary has one row per strategy."""
    from otbench import paper_scenario
    from otbench.compare.runner import CompareSettings, compare

    text = ('task = "compare"\n[base]\npreset = "paper"\nN = 30\nM = 20\n'
            '[grid]\nseed = [0, 1]\nstrategy = ["paper", "lawnmower"]\nevery = 10\n')
    path = _write(tmp_path, text)
    out = tmp_path / "out"
    assert run_sweep(path, out, scheduler=cluster.scheduler_address, progress=False, log=_quiet)["done"] == 4
    recs = read_records(out, expand(load_sweep(path)))
    ref = compare(paper_scenario().replace(N=30, M=20), ["paper", "lawnmower"], [0, 1], CompareSettings(every=10))
    for r in recs:
        want = ref.runs[(ref.runs["strategy"] == r["params"]["strategy"]) & (ref.runs["seed"] == r["params"]["seed"])]
        assert r["row"]["w"] == want["w"].iloc[0] and r["row"]["coverage"] == want["coverage"].iloc[0]
        assert len(r["row"]["w_curve"]) == 2
    md = summarize_sweep(out)["summary"].read_text()
    assert "W1 median" in md and sum(line.startswith("| strategy=") for line in md.splitlines()) == 2
    with pytest.raises(ValueError, match="grid.strategy applies only to task = 'compare'"):
        parse_sweep({"task": "explore", "grid": {"strategy": ["paper"]}})


def test_task_records_carry_the_commit_and_old_ones_read_unknown():
    """A sweep record names the code's commit and tree state; a record saved without them reads "unknown"."""
    spec = parse_sweep({"task": "explore", "base": {"preset": "paper", "N": 30, "M": 45}, "grid": {"seed": [0]}})
    (task,) = expand(spec)
    rec = run_task(task.payload())
    assert rec["git_dirty"] in ("true", "false", "unknown") and rec["git_commit"]
    old = {k: v for k, v in rec.items() if not k.startswith("git_")}
    frame = records_frame([old])
    assert list(frame[["git_commit", "git_dirty", "git_source"]].iloc[0]) == ["unknown"] * 3
