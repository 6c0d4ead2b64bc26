"""Tests of `otbench sweep` through the real entry point: exit codes, timeout lines, task limit, folder lock."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time

from otbench.sweep import DEFAULT_MAX_TASKS, EXIT_TASKS_FAILED, check_task_limit, iter_tasks, load_sweep


def run_cli(*args, timeout=180, **extra_env):
    """Run `python -m otbench` in a subprocess, as a user would."""
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONUNBUFFERED": "1", **extra_env}
    env.pop("OTBENCH_DEBUG", None)
    return subprocess.run([sys.executable, "-m", "otbench", *args], capture_output=True, text=True, env=env,
                          timeout=timeout)


# One task fails at once (11 agents, the large preset has 10 starts), one runs far beyond its limit.
SLOW_AND_FAILING = """
task = "explore"
[base]
preset = "large"
[grid]
n_agents = [1, 11]
"""


def test_failed_and_timed_out_tasks_exit_3_with_one_line_each_and_a_stale_lock_is_taken(tmp_path):
    """Exit 3 with the counts; one line per timed-out task, progress lines, no Dask warnings; a dead pid's lock goes."""
    path = tmp_path / "s.toml"
    path.write_text(SLOW_AND_FAILING)
    out = tmp_path / "out"
    out.mkdir()
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (out / "sweep.lock").write_text(json.dumps({"pid": dead.pid, "host": socket.gethostname(), "started": "x"}))
    t0 = time.monotonic()
    p = run_cli("sweep", str(path), "--out", str(out), "--workers", "2", "--task-timeout", "1.5",
                OTBENCH_PROGRESS_SECONDS="0")
    assert p.returncode == EXIT_TASKS_FAILED, p.stderr
    assert time.monotonic() - t0 < 60
    assert "2 tasks: 0 done, 1 failed, 1 timeout, 0 pending" in p.stdout
    assert f"removed a stale lock of pid {dead.pid}" in p.stdout
    lines = p.stderr.strip().splitlines()
    assert len([ln for ln in lines if "timed out after 1.5 s" in ln]) == 1
    assert "otbench: 2 of 2 tasks recorded" in p.stderr                 # off a terminal: progress lines
    assert "WARNING" not in p.stderr and "CancelledError" not in p.stderr and "Traceback" not in p.stderr
    assert lines[-1].startswith("otbench: 1 task(s) failed, 1 timed out") and "(exit code 3)" in lines[-1]
    assert not (out / "sweep.lock").exists()
    p = run_cli("sweep", "status", str(out))
    assert p.returncode == 0 and "1 failed, 1 timeout" in p.stdout


def test_a_grid_over_the_task_limit_is_refused_before_it_is_expanded(tmp_path):
    """seed = 0..10**8 exits 2 at once naming the count; nothing is written; --max-tasks and max_tasks set the limit."""
    path = tmp_path / "huge.toml"
    path.write_text('task = "explore"\n[grid]\nseed = { start = 0, stop = 100000000 }\nr_comm = [50.0, inf]\n')
    t0 = time.monotonic()
    p = run_cli("sweep", str(path), "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and time.monotonic() - t0 < 10
    assert "200,000,000 tasks (seed 100,000,000 x r_comm 2)" in p.stderr
    assert f"task limit of {DEFAULT_MAX_TASKS:,}" in p.stderr and p.stderr.count("\n") == 1
    assert not (tmp_path / "o").exists()
    small = tmp_path / "small.toml"
    small.write_text('task = "explore"\nmax_tasks = 3\n[base]\nN = 20\nM = 10\n[grid]\nseed = [0, 1, 2, 3]\n')
    p = run_cli("sweep", str(small), "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and "4 tasks" in p.stderr and "limit of 3" in p.stderr
    spec = load_sweep(small)
    assert check_task_limit(spec, max_tasks=4) == 4 and [t.index for t in iter_tasks(spec)] == [0, 1, 2, 3]


def test_lazy_grid_counts_without_listing():
    """A range axis stays a range: the 10**8-seed grid is counted and its first task built without listing it."""
    from otbench.sweep import parse_sweep

    spec = parse_sweep({"task": "explore", "grid": {"seed": {"start": 0, "stop": 10**8}}})
    assert isinstance(spec.grid["seed"], range) and spec.n_tasks == 10**8
    first = next(iter_tasks(spec))
    assert first.params == {"seed": 0} and first.index == 0


def test_second_sweep_on_a_folder_in_use_is_refused(tmp_path):
    """While a live process holds the folder's lock, a sweep there exits 2 naming that pid and host; nothing is run."""
    path = tmp_path / "s.toml"
    path.write_text('task = "explore"\n[base]\nN = 20\nM = 10\n[grid]\nseed = [0, 1]\n')
    out = tmp_path / "out"
    out.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        host = socket.gethostname()
        (out / "sweep.lock").write_text(json.dumps({"pid": holder.pid, "host": host, "started": "now"}))
        p = run_cli("sweep", str(path), "--out", str(out))
        assert p.returncode == 2 and p.stderr.count("\n") == 1
        assert f"in use by pid {holder.pid} on host {host}" in p.stderr
        assert sorted(q.name for q in out.iterdir()) == ["sweep.lock"]
    finally:
        holder.kill()
        holder.wait()


def test_retired_status_flag_and_task_size_limit(tmp_path):
    """`sweep --status DIR` exits 2 pointing to `sweep status DIR`; a task beyond RUN_LIMITS fails with that error."""
    from otbench.cli import main
    from otbench.sweep import parse_sweep, run_task

    assert main(["sweep", "--status", str(tmp_path)]) == 2
    spec = parse_sweep({"task": "explore", "base": {"M": 2_000_000, "N": 10}, "grid": {"seed": [0]}})
    rec = run_task(next(iter_tasks(spec)).payload())
    assert rec["status"] == "failed" and "M must be an integer in [1, 1000000]" in rec["error"]
