"""Tests of `otbench bench`: a --quick run writes its files; bad input exits 2 with one line."""

from __future__ import annotations

import os
import subprocess
import sys

import pandas as pd
import pytest

from otbench.bench import table_columns
from otbench.cli import main
from otbench.cli.bench import parse_sizes


def run_cli(*args, cwd=None):
    """Run `python -m otbench` in a subprocess, as a user would."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    env.pop("OTBENCH_DEBUG", None)
    return subprocess.run([sys.executable, "-m", "otbench", *args], capture_output=True, text=True, cwd=cwd,
                          env=env, timeout=600, check=False)


def test_quick_steplp_writes_table_report_and_plots(tmp_path):
    """`otbench bench steplp --quick` writes parquet, CSV, summary, report.md and the PNGs; `bench report` rebuilds."""
    out = tmp_path / "b"
    p = run_cli("bench", "steplp", "--quick", "--solvers", "greedy,highs", "--no-progress", "--out", str(out))
    assert p.returncode == 0, p.stderr
    for name in ("steplp.parquet", "steplp.csv", "steplp_summary.csv", "report.md", "steplp_time.png",
                 "steplp_time_by_instance.png"):
        assert (out / name).stat().st_size > 0, name
    assert not list(out.glob("*.partial.*"))
    t = pd.read_parquet(out / "steplp.parquet")
    assert list(t.columns) == list(table_columns("steplp"))
    assert sorted(t["solver"].unique()) == ["greedy", "highs"] and sorted(t["N"].unique()) == [100, 300, 1000]
    assert len(t) == 2 * 3 * 4 * 2  # solvers x sizes x instances x repeats
    assert t["command"].iloc[0].startswith("otbench bench steplp --out")
    assert "median time per call" in p.stdout and "Traceback" not in p.stderr
    (out / "report.md").unlink()
    p = run_cli("bench", "report", str(out))
    assert p.returncode == 0, p.stderr
    assert "## Per-step LP" in (out / "report.md").read_text()


@pytest.mark.parametrize(
    "args, text",
    [
        (["steplp", "--repeats", "0"], "--repeats"),
        (["steplp", "--sizes", "100,0"], "--sizes"),
        (["steplp", "--sizes", "10x10"], "--sizes"),
        (["exact", "--sizes", "abc"], "--sizes"),
        (["steplp", "--time-limit", "-1"], "--time-limit"),
        (["explore", "--cell-budget", "0"], "--cell-budget"),
        (["steplp", "--solvers", "no-such-solver"], "no-such-solver"),
        (["exact", "--solvers", "greedy"], "exact transport solver"),
        (["exact", "--sizes", "30x20"], "--sizes"),
        (["all", "--sizes", "100"], "--sizes"),
        (["nope"], "steplp"),
        (["report"], "report"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, args, text):
    """Bad bench options exit 2 with one `otbench: error:` line naming the option, before anything runs."""
    assert main(["bench", *args, "--no-progress", "--out", str(tmp_path / "o")] if args != ["report"]
                else ["bench", "report"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("otbench: error:") and text in err and err.strip().count("\n") == 0
    assert not (tmp_path / "o").exists()


def test_parse_sizes_forms():
    """--sizes takes N values for steplp and exact (n = m points a side), and N or NxM for explore."""
    assert parse_sizes("steplp", "100, 1e3,10_000") == [100, 1000, 10000]
    assert parse_sizes("exact", "1000,3300") == [1000, 3300]
    assert parse_sizes("explore", "1600,6400x500") == [(1600, 3000), (6400, 500)]


def test_each_bench_sub_command_has_its_own_help_page(capsys):
    """`otbench bench SUB --help` prints a page of SUB's own (no two alike), and --sizes says what it takes there."""
    pages = {}
    for sub in ("steplp", "exact", "explore", "all", "transport", "report"):
        assert main(["bench", sub, "--help"]) == 0
        pages[sub] = " ".join(capsys.readouterr().out.split())
    assert len(set(pages.values())) == len(pages)
    assert "1000,3300" in pages["exact"] and "6400x3000" in pages["explore"] and "inloop=1000" in pages["transport"]
    assert "--sizes" not in pages["report"]


def test_bench_exact_is_a_transport_preset_with_its_report(tmp_path):
    """`otbench bench exact` runs the transport bench on uniform clouds with the exact solvers and writes its report."""
    out = tmp_path / "e"
    p = run_cli("bench", "exact", "--sizes", "20,30", "--solvers", "emd,highs-ot", "--repeats", "1", "--no-progress",
                "--out", str(out))
    assert p.returncode == 0, p.stderr
    t = pd.read_parquet(out / "transport.parquet")
    assert set(t["family"]) == {"uniform"} and sorted(t["solver"].unique()) == ["emd", "highs-ot"]
    assert sorted(t["n"].unique()) == [20, 30] and (t["status"] == "optimal").all()
    assert t["command"].iloc[0].startswith("otbench bench exact --out")
    assert (out / "report.md").is_file() and (out / "report.html").is_file()
