"""Tests of the otbench command line: outputs on disk and exit code 2 on bad input."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from otbench.cli import main
from otbench.errors import InputError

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


def test_validate_bound_records_settings_whose_command_rebuilds_the_same_batch(tmp_path):
    """`settings.json` holds every batch setting, and running its command line again writes the same table."""
    import json
    import shlex

    import pandas as pd

    out = tmp_path / "vb"
    rc = main(["validate-bound", "--instances", "2", "--agents", "2-3", "--size", "5-12", "--paper-size", "0x0",
               "--definition", "trajectory", "--every", "2", "--first-seed", "7", "--no-progress", "--out", str(out)])
    assert rc == 0
    settings = json.loads((out / "settings.json").read_text())
    assert settings["agents"] == [2, 3] and settings["size"] == [5, 12] and settings["paper_sizes"] == []
    assert settings["every"] == 2 and settings["first_seed"] == 7 and settings["definitions"] == ["trajectory"]
    words = shlex.split(settings["command"])
    assert words[:2] == ["otbench", "validate-bound"] and words[-2:] == ["--out", "DIR"]
    again = tmp_path / "again"
    assert main([*words[1:-1], str(again), "--no-progress"]) == 0
    cols = [c for c in pd.read_csv(out / "bound.csv").columns if c != "solver_seconds"]
    assert pd.read_csv(out / "bound.csv")[cols].equals(pd.read_csv(again / "bound.csv")[cols])
    assert json.loads((again / "settings.json").read_text()) == settings


def test_validate_bound_output_labels_consistency_checks_and_the_median(tmp_path, capsys):
    """The printed summary says which zeros hold by construction and that its median is of per-instance medians."""
    rc = main(["validate-bound", "--instances", "2", "--agents", "2-3", "--size", "5-12", "--paper-size", "0x0",
               "--definition", "share", "--definition", "team", "--no-progress", "--out", str(tmp_path / "vb")])
    out = capsys.readouterr().out
    assert rc == 0 and "median_of_instance_medians" in out
    assert "share: 0 violations (consistency check (holds by construction))" in out
    assert "team: 0 violations (consistency check (holds by construction))" in out


@pytest.mark.parametrize("args", [["--instances", "-1"], ["--agents", "0"], ["--paper-size", "3"], ["--every", "0"],
                                  ["--solver", "sinkhorn-log"], ["--solver", "nope"], ["--param", "nope=1"],
                                  ["--solver", "emd", "--param", "max_iter=0"]])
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


# -- issue 13: output folders, limits, traps, speed ------------------------------------------------------------


def _snapshot(folder):
    """Every file under ``folder`` with its bytes (what a failed command must leave untouched)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_bad_out_paths_exit_2_before_the_run(tmp_path, unwritable_dir):
    """--out at a file, under a file (/dev/null/x) or in an unwritable folder: exit 2 at once, one line naming it."""
    f = tmp_path / "a_file"
    f.write_text("keep")
    cases = [(f, "is an existing file"), (Path("/dev/null/x"), "'/dev/null' is not a folder"),
             (unwritable_dir / "sub", "cannot be written")]
    for out, problem in cases:
        for cmd in (["explore", *SMALL], ["validate-bound", "--instances", "1", "--paper-size", "0x0"]):
            p = run_cli(*cmd, "--out", str(out))
            assert p.returncode == 2, p.stderr
            assert p.stderr.count("\n") == 1 and str(out) in p.stderr and problem in p.stderr
            assert "Traceback" not in p.stderr and p.stdout == ""          # nothing was run
    assert f.read_text() == "keep"


RESCUE = """
import sys
from pathlib import Path
import otbench.plotting as plotting

def full_disk(fig, path, dpi=110):
    raise OSError(28, "No space left on device", str(path))

plotting.render_png = full_disk
from otbench.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_failed_final_write_keeps_the_results_and_says_where(tmp_path):
    """A write failing after the run leaves the earlier run in --out and puts this run's data in a rescue folder."""
    out = tmp_path / "out"
    assert main(["explore", *SMALL, "--seed", "1", "--no-figure", "--out", str(out)]) == 0
    before = _snapshot(out)
    env = {**os.environ, "MPLBACKEND": "Agg"}
    p = subprocess.run([sys.executable, "-c", RESCUE, "explore", *SMALL, "--seed", "2", "--out", str(out)],
                       capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 2 and "Traceback" not in p.stderr and p.stderr.count("\n") == 1
    assert "No space left on device" in p.stderr
    rescue = Path(p.stderr.split("saved in ")[1].split(" instead")[0])
    try:
        assert _snapshot(out) == before
        assert json.loads((rescue / "summary.json").read_text())["scenario"]["seed"] == 2
        assert (rescue / "steps.parquet").is_file() and not (rescue / "figure.png").exists()
        assert "except figure.png" in p.stderr
    finally:
        for q in rescue.iterdir():
            q.unlink()
        rescue.rmdir()


def test_out_folder_holds_one_run_and_bad_options_write_nothing(tmp_path):
    """--no-figure into a used folder removes the old figure; --agent out of range exits 2 and changes nothing."""
    out = tmp_path / "out"
    p = run_cli("explore", *SMALL, "--out", str(out))
    assert p.returncode == 0 and (out / "figure.png").is_file()
    (out / "my_notes.txt").write_text("mine")
    p = run_cli("explore", *SMALL, "--no-figure", "--out", str(out))
    assert p.returncode == 0, p.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    assert not (out / "figure.png").exists() and "figure.png" not in manifest["files"]
    assert sorted(p.name for p in out.iterdir()) == sorted([*manifest["files"], "manifest.json", "my_notes.txt"])
    before = _snapshot(out)
    for bad in (["--agent", "3"], ["--snapshots", "0,61"], ["--n-agents", "4"]):
        p = run_cli("explore", *SMALL, *bad, "--out", str(out))
        assert p.returncode == 2 and p.stdout == "" and p.stderr.count("\n") == 1, p.stderr
        assert bad[0] in p.stderr
    assert _snapshot(out) == before


def test_output_files_follow_the_umask(tmp_path):
    """Every file of a run is 0644 under umask 022 and 0640 under umask 027 (not mkstemp's 0600)."""
    for umask, mode in ((0o022, 0o644), (0o027, 0o640)):
        out = tmp_path / f"u{umask:o}"
        env = {**os.environ, "MPLBACKEND": "Agg"}
        p = subprocess.run([sys.executable, "-m", "otbench", "explore", *SMALL, "--out", str(out)],
                           capture_output=True, text=True, env=env, umask=umask, timeout=120)
        assert p.returncode == 0, p.stderr
        modes = {q.name: q.stat().st_mode & 0o777 for q in out.iterdir()}
        assert len(modes) == 9 and set(modes.values()) == {mode}, modes


def test_sizes_out_of_range_are_refused_and_long_runs_report_progress(tmp_path):
    """--M 10**12 exits 2 at once naming --M and the range; off a terminal explore and validate-bound print
    progress lines."""
    p = run_cli("explore", "--M", "1000000000000", "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and "--M must be an integer in [1, 1000000]" in p.stderr and p.stdout == ""
    p = run_cli("validate-bound", "--size", "10-100000", "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and "--size" in p.stderr and "5000" in p.stderr
    env = {**os.environ, "OTBENCH_PROGRESS_SECONDS": "0"}
    p = subprocess.run([sys.executable, "-m", "otbench", "explore", "--M", "60", "--N", "80", "--no-figure",
                        "--out", str(tmp_path / "p")], capture_output=True, text=True, env=env, timeout=120)
    lines = [ln for ln in p.stderr.splitlines() if ln.startswith("otbench: step ")]
    assert p.returncode == 0 and len(lines) >= 10 and lines[0].startswith("otbench: step 1 of at most 60")
    p = subprocess.run([sys.executable, "-m", "otbench", "validate-bound", "--instances", "2", "--size", "5-10",
                        "--paper-size", "0x0", "--out", str(tmp_path / "v")], capture_output=True, text=True,
                       env=env, timeout=120)
    assert p.returncode == 0 and "otbench: 1 of 2 checks done" in p.stderr and "otbench: 2 of 2" in p.stderr


def test_cli_traps_of_issue_13(tmp_path):
    """No abbreviations anywhere, --r-comm none refused, --version, preset choices listed, specific sweep helps."""
    for argv in (["explore", "--m", "300"], ["explore", "--no-fig"], ["validate-bound", "--inst", "2"],
                 ["sweep", "run", "x.toml", "--out", "o", "--work", "2"], ["bench", "steplp", "--rep", "2"]):
        p = run_cli(*argv)
        assert p.returncode == 2 and "unrecognized arguments" in p.stderr and p.stderr.count("\n") == 1, argv
    p = run_cli("explore", "--r-comm", "none", "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and "'inf'" in p.stderr
    p = run_cli("--version")
    assert p.returncode == 0 and p.stdout.strip() == f"otbench {__import__('otbench').__version__}"
    p = run_cli("explore", "--help")
    assert "{large,paper}" in p.stdout and "'inf' means contact everywhere" in " ".join(p.stdout.split())
    assert "--n-agents" in p.stdout and "--starts" in p.stdout
    p = run_cli("validate-bound", "--help")
    assert "--no-progress         no progress output" in p.stdout
    for action, text in (("status", "Count the tasks"), ("summarize", "results.parquet")):
        p = run_cli("sweep", action, "--help")
        assert p.returncode == 0 and p.stdout.startswith(f"usage: otbench sweep {action}") and text in p.stdout


def test_agents_starts_snapshots_and_compile_time(tmp_path):
    """--n-agents and --starts set the agents; a snapshot beyond T gets a note; summary.json has compile_seconds."""
    out = tmp_path / "o"
    p = run_cli("explore", "--M", "60", "--N", "80", "--n-agents", "2", "--r-comm", "inf", "--snapshots", "0,55",
                "--progress", "--out", str(out))
    assert p.returncode == 0, p.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["n_agents"] == 2 and s["scenario"]["starts"] == [[1000.0, 200.0], [400.0, 900.0]]
    assert s["T"] < 55 and f"--snapshots 55 beyond the run's T = {s['T']}; drawn at T" in p.stderr
    assert s["compile_seconds"] >= 0 and s["wall_seconds"] >= 0
    assert f"{s['T']}/{s['T']}" in p.stderr and "100%" in p.stderr      # the bar ends full
    p = run_cli("explore", *SMALL, "--starts", "10,10;1400,1700;700,900;20,1790", "--no-figure", "--out", str(out))
    s = json.loads((out / "summary.json").read_text())
    assert p.returncode == 0 and s["n_agents"] == 4 and s["scenario"]["starts"][3] == [20.0, 1790.0]


def test_samples_file_errors_are_one_line_with_the_right_line(tmp_path):
    """A folder, an empty CSV, a complex .npy and a bad CSV line get one error line each, numpy warnings none."""
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    cplx = tmp_path / "c.npy"
    np.save(cplx, np.ones((4, 2), dtype=complex))
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y\n100,200\n300,oops\n")
    outside = tmp_path / "outside.csv"
    outside.write_text("x,y\n100,200\n\n-5,7\n")
    for path, text in ((tmp_path, "is a folder, not a file"), (empty, "holds no sample points"),
                       (cplx, "holds complex numbers"), (bad, "line 3: expected two numbers"),
                       (outside, "line 4: point [-5.0, 7.0] is outside the domain")):
        p = run_cli("explore", "--samples", str(path), "--out", str(tmp_path / "o"))
        assert p.returncode == 2 and p.stderr.count("\n") == 1 and text in p.stderr, p.stderr


def test_explore_imports_neither_pandas_nor_pyplot(tmp_path):
    """The main command writes its tables and figure without importing pandas or matplotlib.pyplot (start-up time)."""
    code = ("import sys; from otbench.cli import main; rc = main(sys.argv[1:]); "
            "print(rc, 'pandas' in sys.modules, 'matplotlib.pyplot' in sys.modules)")
    p = subprocess.run([sys.executable, "-c", code, "explore", *SMALL, "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, timeout=120)
    assert p.stdout.splitlines()[-1] == "0 False False", p.stderr
    import pandas as pd

    steps = pd.read_parquet(tmp_path / "o" / "steps.parquet")
    assert steps.equals(pd.read_csv(tmp_path / "o" / "steps.csv").astype(steps.dtypes.to_dict()))


def test_explore_says_which_path_ran_and_why(tmp_path):
    """`--path` picks the speed path; the output line and summary.json name the path that ran and why."""
    out = tmp_path / "o"
    p = run_cli("explore", *SMALL, "--path", "reference", "--no-figure", "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert "path reference: asked for" in p.stdout.splitlines()
    s = json.loads((out / "summary.json").read_text())
    assert s["path"] == "reference" and s["path_reason"] == "asked for"
    p = run_cli("explore", *SMALL, "--no-figure", "--out", str(out))
    s = json.loads((out / "summary.json").read_text())
    assert p.returncode == 0 and s["path"] in ("indexed", "reference (numpy only)") and s["path_reason"]
    assert f"path {s['path']}: {s['path_reason']}" in p.stdout
    p = run_cli("explore", *SMALL, "--path", "fast", "--out", str(out))
    assert p.returncode == 2 and "--path" in p.stderr and p.stderr.count("\n") == 1


def test_a_first_run_with_an_empty_kernel_cache_compiles_nothing(tmp_path):
    """With an empty numba cache, `otbench explore` runs a small run on numpy only: no compile time, said so."""
    pytest.importorskip("numba")
    out = tmp_path / "o"
    env = {**os.environ, "MPLBACKEND": "Agg", "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    for k in ("OTBENCH_DEBUG", "OTBENCH_DISABLE_NUMBA"):
        env.pop(k, None)
    p = subprocess.run([sys.executable, "-m", "otbench", "explore", *SMALL, "--no-figure", "--out", str(out)],
                       capture_output=True, text=True, env=env, timeout=300)
    assert p.returncode == 0, p.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["path"] == "reference (numpy only)" and s["compile_seconds"] == 0.0
    assert "path reference (numpy only): kernels not compiled (otbench warmup)" in p.stdout.splitlines()
    assert not list((tmp_path / "numba").rglob("*.nbc"))  # (nothing compiled into the fresh cache)


@pytest.mark.parametrize("exc, code", [(ValueError("zero-size array to reduction operation maximum"), 1),
                                       (KeyError("x"), 1),
                                       (InputError("k must be >= 1, got 0"), 2)])
def test_a_user_error_is_one_line_exit_2_and_anything_else_is_a_reported_bug(exc, code, monkeypatch, capsys):
    """Only otbench's InputError reads as bad input (one line, exit 2); any other exception inside a command,
    numpy's ValueError included, is a bug: its traceback, a line asking to report it, exit 1."""
    import importlib

    cli_main = importlib.import_module("otbench.cli.main")

    def boom(args):
        raise exc

    monkeypatch.setitem(cli_main.COMMANDS, "solvers", boom)
    monkeypatch.delenv("OTBENCH_DEBUG", raising=False)
    assert main(["solvers"]) == code
    err = capsys.readouterr().err
    if code == 2:
        assert err.strip() == "otbench: error: k must be >= 1, got 0"
    else:
        assert "Traceback" in err and "internal error" in err and "please report it" in err


def test_warmup_says_so_where_numba_cannot_run(tmp_path):
    """`otbench warmup` without numba (OTBENCH_DISABLE_NUMBA): one line saying there is nothing to compile, exit 0."""
    env = {**os.environ, "OTBENCH_DISABLE_NUMBA": "1", "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    p = subprocess.run([sys.executable, "-m", "otbench", "warmup"], capture_output=True, text=True, env=env,
                       timeout=300)
    assert p.returncode == 0 and p.stdout.count("\n") == 1 and "nothing to compile" in p.stdout
