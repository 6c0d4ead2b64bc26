"""Tests of the otbench command line: outputs on disk and exit code 2 on bad input."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from otbench.cli import main

SMALL = ["--M", "60", "--N", "80", "--no-progress"]


def run_cli(*args, cwd=None):
    """Run `python -m otbench` in a subprocess, as a user would."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    env.pop("OTBENCH_DEBUG", None)
    return subprocess.run(
        [sys.executable, "-m", "otbench", *args], capture_output=True, text=True, cwd=cwd, env=env, timeout=300
    )


def test_explore_writes_summary_table_and_figure(tmp_path):
    """`otbench explore` writes summary.json with the documented keys, the step table and figure.png."""
    out = tmp_path / "out"
    p = run_cli("explore", *SMALL, "--seed", "2", "--out", str(out))
    assert p.returncode == 0, p.stderr
    s = json.loads((out / "summary.json").read_text())
    for key in ("T", "steps_per_agent", "first_contact_t", "final_w_ub", "wall_seconds"):
        assert key in s
    assert s["M"] == 60 and s["N"] == 80 and s["scenario"]["seed"] == 2
    assert 20 <= s["T"] <= 60
    assert (out / "steps.parquet").stat().st_size > 0 and (out / "steps.csv").stat().st_size > 0
    assert (out / "figure.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "Traceback" not in p.stderr


def test_explore_options_reach_the_scenario(tmp_path):
    """--h, --r-comm inf, --comm and the readings flags end up in the saved scenario."""
    out = tmp_path / "o"
    rc = main(["explore", *SMALL, "--h", "2", "--r-comm", "inf", "--comm", "pairwise", "--motion", "literal",
               "--neighbours", "radius", "--bound", "component", "--no-figure", "--out", str(out)])
    assert rc == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["scenario"]["h"] == 2 and s["scenario"]["r_comm"] == "inf"
    assert s["readings"] == {**s["readings"], "comm": "pairwise", "motion": "literal", "neighbours": "radius",
                             "bound": "component"}
    assert s["T"] == 20  # contact everywhere: ceil(60 / 3)


def test_explore_reads_samples_file(tmp_path):
    """--samples FILE sets N from the file and uses its points."""
    pts = np.random.default_rng(1).uniform(100, 1400, size=(50, 2))
    np.save(tmp_path / "pts.npy", pts)
    out = tmp_path / "o"
    assert main(["explore", "--M", "30", "--samples", str(tmp_path / "pts.npy"), "--no-figure",
                 "--no-progress", "--out", str(out)]) == 0
    assert np.array_equal(np.load(out / "samples.npy"), pts)
    assert json.loads((out / "summary.json").read_text())["N"] == 50


@pytest.mark.parametrize(
    "args, field",
    [
        (["--M", "0"], "M"),
        (["--M", "-5"], "M"),
        (["--N", "0"], "N"),
        (["--h", "0"], "h"),
        (["--h", "11"], "h"),
        (["--r-comm", "-1"], "r_comm"),
        (["--r-comm", "nan"], "r_comm"),
        (["--solver", "no-such-solver"], "solver"),
        (["--seed", "-1"], "seed"),
        (["--w-ub-every", "0"], "w-ub-every"),
        (["--planner", "astar"], "planner"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, args, field):
    """Bad input gets exit code 2 and one error line naming the field, no traceback."""
    p = run_cli("explore", *args, "--no-progress", "--out", str(tmp_path / "o"))
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    assert field in p.stderr
    assert p.stderr.strip().count("\n") == 0 or p.stderr.startswith("usage:")


def test_bad_config_and_samples_files_exit_2(tmp_path):
    """A non-positive-definite covariance in a config, and a samples file of the wrong shape, exit 2."""
    cfg = tmp_path / "c.toml"
    cfg.write_text("covariances = [[[1.0, 0.0], [0.0, -1.0]], [[1.0, 0.0], [0.0, 1.0]], "
                   "[[1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 1.0]]]\n")
    p = run_cli("explore", "--config", str(cfg), "--no-progress", "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and "covariances[0]" in p.stderr and "positive definite" in p.stderr
    bad = tmp_path / "bad.csv"
    bad.write_text("1,2,3\n")
    p = run_cli("explore", "--samples", str(bad), "--no-progress", "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and "bad.csv" in p.stderr and "Traceback" not in p.stderr
    cfg.write_text("starts = [[-1.0, 5.0]]\n")
    p = run_cli("explore", "--config", str(cfg), "--no-progress", "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and "starts[0]" in p.stderr


def test_solvers_lists_greedy(capsys):
    """`otbench solvers` lists greedy as available and exact."""
    assert main(["solvers"]) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("greedy"))
    assert line.split()[1] == "yes"


def test_validate_bound_writes_table_and_plot(tmp_path):
    """`otbench validate-bound` writes the per-instance table (parquet + CSV) and the chosen plot."""
    import pandas as pd

    out = tmp_path / "vb"
    rc = main(["validate-bound", "--instances", "3", "--size", "5-15", "--paper-size", "30x20",
               "--definition", "share", "--definition", "trajectory", "--no-progress", "--out", str(out)])
    assert rc == 0
    table = pd.read_parquet(out / "bound.parquet")
    assert len(table) == 8 and set(table["definition"]) == {"share", "trajectory"}
    assert table.equals(pd.read_csv(out / "bound.csv").astype(table.dtypes.to_dict()))
    assert (table.loc[table.definition == "share", "violations"] == 0).all()
    assert (out / "bound_0_share.png").stat().st_size > 1000


@pytest.mark.parametrize("args", [["--instances", "-1"], ["--agents", "0"], ["--paper-size", "3"], ["--every", "0"]])
def test_validate_bound_bad_input_exits_2(tmp_path, args):
    """Bad validate-bound options exit 2 with a message, no traceback."""
    p = run_cli("validate-bound", *args, "--no-progress", "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and "Traceback" not in p.stderr and "error" in p.stderr


FAILING_SOLVER = '''
import numpy as np
from otbench.steplp import BaseSolver, StepLPResult


class Solver(BaseSolver):
    name = "always-fails"
    description = "test double: fails at every step"

    def solve(self, problem):
        e = np.empty(0, np.int64)
        return StepLPResult(e, e, float("nan"), status="failed", message="numerical trouble")
'''

MISSING_SOLVER = '''
from otbench.steplp import BaseSolver


class Solver(BaseSolver):
    name = "needs-missing"
    requirements = ("no_such_module_otbench_test",)
'''


def test_unavailable_and_failing_solvers_exit_2_and_keep_results(tmp_path, monkeypatch):
    """An unavailable solver exits 2 naming the missing module; a failing one exits 2 and keeps the partial run."""
    solvers = tmp_path / "solvers"
    solvers.mkdir()
    (solvers / "fails.py").write_text(FAILING_SOLVER)
    (solvers / "missing.py").write_text(MISSING_SOLVER)
    monkeypatch.setenv("OTBENCH_SOLVERS_PATH", str(solvers))
    p = run_cli("solvers")
    line = next(ln for ln in p.stdout.splitlines() if ln.startswith("needs-missing"))
    assert line.split()[1] == "no" and "no_such_module_otbench_test" in line
    p = run_cli("explore", *SMALL, "--solver", "needs-missing", "--out", str(tmp_path / "a"))
    assert p.returncode == 2 and "unavailable" in p.stderr and "no_such_module_otbench_test" in p.stderr
    out = tmp_path / "b"
    p = run_cli("explore", *SMALL, "--solver", "always-fails", "--out", str(out))
    assert p.returncode == 2 and "solver_failed" in p.stderr and "numerical trouble" in p.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "solver_failed" and s["T"] == 0
    p = run_cli("explore", *SMALL, "--solver", "always-fails", "--on-failure", "greedy", "--no-figure",
                "--out", str(tmp_path / "c"))
    assert p.returncode == 0
    steps = __import__("pandas").read_csv(tmp_path / "c" / "steps.csv")
    assert steps.loc[steps.step > 0, "fallback"].all()


def test_explore_planner_and_w_ub_every_reach_the_run(tmp_path):
    """--w-ub-every 3 leaves W_UB at every third step (NaN between), and --planner dp gives the same run as brute."""
    import pandas as pd

    for planner in ("dp", "brute"):
        assert main(["explore", *SMALL, "--no-figure", "--planner", planner, "--w-ub-every", "3",
                     "--out", str(tmp_path / planner)]) == 0
    a, b = (pd.read_parquet(tmp_path / p / "steps.parquet") for p in ("dp", "brute"))
    assert a.equals(b)
    logged = a[a["w_ub"].notna()]
    assert ((logged["step"] % 3 == 0) | (logged["view_mass"] == 0)).all()
    assert a["w_ub"].isna().any()
