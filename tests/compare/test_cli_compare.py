"""Tests of ``otbench compare`` (otbench/cli/compare.py) and the runner and report behind it, at small size."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

import otbench
from otbench.cli import main
from otbench.cli.compare import parse_seeds
from otbench.compare.metrics import trajectory, w1
from otbench.compare.report import mean_ci
from otbench.compare.runner import CompareSettings, compare

SMALL = ["--M", "40", "--N", "60", "--every", "10"]


def test_compare_writes_tidy_tables_a_figure_and_a_report(tmp_path, capsys):
    """Two strategies over two seeds: curves.parquet has one row per strategy, seed and grid step with w and the
    other metrics, runs.parquet one row per run, the trajectories every agent-step, and the report names both."""
    out = tmp_path / "cmp"
    assert main(["compare", "--strategies", "paper,lawnmower", "--seeds", "3-4", *SMALL, "--out", str(out)]) == 0
    curves = pd.read_parquet(out / "curves.parquet")
    assert {"strategy", "seed", "step", "w", "ergodic", "coverage", "w_agent0"} <= set(curves.columns)
    assert len(curves) == 2 * 2 * 4 and sorted(curves["step"].unique()) == [10, 20, 30, 40]
    runs = pd.read_parquet(out / "runs.parquet")
    assert len(runs) == 4 and {"w", "w2", "time_to_eps", "path_length", "contacts", "us_per_agent_step"} <= set(runs)
    tr = pd.read_parquet(out / "trajectories.parquet")
    assert set(tr["strategy"]) == {"paper", "lawnmower"} and set(tr["seed"]) == {3, 4}
    text = (out / "report.md").read_text()
    assert "| paper |" in text and "| lawnmower |" in text and (out / "w_curves.png").stat().st_size > 1000
    assert "wrote" in capsys.readouterr().out


def test_the_table_w_is_the_exact_w1_of_the_saved_trajectory(tmp_path):
    """The last grid value of w equals an independent exact W1 of the run's visited points re-run through explore
    (same seed, same map), so the table is the run's."""
    sc = otbench.paper_scenario().replace(M=40, N=60)
    cmp = compare(sc, ["d2oc"], [5], CompareSettings(every=20))
    res = otbench.explore(sc.replace(seed=5), strategy="d2oc")
    _, P = trajectory(res)
    last = cmp.curves[cmp.curves["step"] == 40]["w"].iloc[0]
    assert math.isclose(last, w1(P, res.samples), rel_tol=1e-12)
    assert cmp.runs["w"].iloc[0] == last


def test_every_registered_strategy_runs_by_default(tmp_path):
    """Without --strategies all registered strategies appear in the runs table."""
    out = tmp_path / "all"
    assert main(["compare", "--seeds", "0", "--M", "20", "--N", "30", "--every", "10", "--out", str(out)]) == 0
    runs = pd.read_parquet(out / "runs.parquet")
    assert set(runs["strategy"]) == set(otbench.engine.list_strategies())


@pytest.mark.parametrize("args, needle", [
    (["--strategies", "paper,nope"], "unknown strategy 'nope'"),
    (["--strategies", "paper,paper"], "more than once"),
    (["--strategies", ","], "at least one strategy"),
    (["--seeds", "5-2"], "--seeds"),
    (["--seeds", "a-b"], "--seeds"),
    (["--M", "0"], "--M"),
    (["--every", "0"], "every"),
    (["--radius", "-1"], "radius"),
    (["--eps", "nan"], "eps"),
    (["--path", "indexed"], "indexed"),
])
def test_bad_input_is_one_line_and_exit_2_before_any_work(tmp_path, capsys, args, needle):
    """Each bad option gives exit code 2 and one error line naming it; the output folder is not created."""
    out = tmp_path / "never"
    rc = main(["compare", *SMALL, *args, "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and needle in err[0] and not out.exists()


def test_an_output_path_under_a_file_is_refused(tmp_path, capsys):
    """--out below a regular file is refused (exit 2) before the runs."""
    f = tmp_path / "f"
    f.write_text("x")
    assert main(["compare", *SMALL, "--out", str(f / "sub")]) == 2
    assert "otbench: error" in capsys.readouterr().err


def test_parse_seeds_and_mean_ci():
    """Seeds 'LO-HI' are inclusive; the CI of [1, 2, 3] is 2 +- t(0.975, 2) * 1 / sqrt(3)."""
    assert parse_seeds("2-4") == [2, 3, 4] and parse_seeds("7") == [7]
    m, lo, hi, n = mean_ci([1.0, 2.0, 3.0, float("nan")])
    assert n == 3 and m == 2.0 and math.isclose(hi - m, 4.302652729911275 / math.sqrt(3), rel_tol=1e-9)
    assert np.isnan(mean_ci([])[0])


def test_the_report_has_the_paired_table_and_can_be_rewritten_from_the_tables(tmp_path):
    """report.md holds the paired differences to the paper; rewrite_report re-renders it (and the figure)
    from the saved tables alone, identically."""
    from otbench.compare.io import rewrite_report

    out = tmp_path / "cmp"
    assert main(["compare", "--strategies", "paper,random-walk", "--seeds", "0-2", *SMALL, "--out", str(out)]) == 0
    text = (out / "report.md").read_text()
    assert "Paired over seeds" in text and "| random-walk |" in text.split("Paired over seeds")[1]
    paired = pd.read_csv(out / "paired.csv")
    runs = pd.read_parquet(out / "runs.parquet").set_index(["strategy", "seed"])
    d = [runs.loc[("paper", s), "w"] - runs.loc[("random-walk", s), "w"] for s in range(3)]
    assert math.isclose(paired["w"].iloc[0], float(np.mean(d)), rel_tol=1e-12)
    (out / "report.md").unlink()
    (out / "w_curves.png").unlink()
    assert "report.md" in rewrite_report(out)
    assert (out / "report.md").read_text() == text and (out / "w_curves.png").stat().st_size > 1000


def test_resume_keeps_each_seed_and_a_rerun_skips_them(tmp_path, capsys):
    """--resume writes each seed's tables under OUT/seeds/seed<k>/; a re-run with more seeds reuses the kept
    ones (same tables) and runs only the new seed; other settings on the same folder are one line, exit 2."""
    out = tmp_path / "cmp"
    args = ["compare", "--strategies", "paper,random-walk", *SMALL, "--resume", "--out", str(out)]
    assert main([*args, "--seeds", "0-1"]) == 0
    first = pd.read_parquet(out / "runs.parquet")
    assert (out / "seeds" / "seed1" / "runs.parquet").is_file()
    capsys.readouterr()
    assert main([*args, "--seeds", "0-2"]) == 0
    err = capsys.readouterr().err
    assert "seed 0: kept" in err and "seed 1: kept" in err and "seed 2 paper" in err
    again = pd.read_parquet(out / "runs.parquet")
    assert sorted(set(again["seed"])) == [0, 1, 2]
    pd.testing.assert_frame_equal(again[again["seed"] < 2][["strategy", "seed", "w", "w2"]].reset_index(drop=True),
                                  first[["strategy", "seed", "w", "w2"]])
    other = ["compare", "--strategies", "paper,random-walk", "--M", "40", "--N", "60", "--every", "20"]
    assert main([*other, "--resume", "--out", str(out), "--seeds", "0"]) == 2
    msg = capsys.readouterr().err.strip()
    assert len(msg.splitlines()) == 1 and "--resume" in msg and "every" in msg


def test_no_w2_and_no_agent_w_leave_those_nan_and_say_so(tmp_path):
    """--no-w2 --no-agent-w: the runs' w2 and per-agent W1 are NaN (only the team's grid solves are made), the
    team's W1 is measured, and the report says what was not computed."""
    out = tmp_path / "cmp"
    assert main(["compare", "--strategies", "paper", "--seeds", "0", *SMALL, "--no-w2", "--no-agent-w",
                 "--out", str(out)]) == 0
    runs = pd.read_parquet(out / "runs.parquet")
    curves = pd.read_parquet(out / "curves.parquet")
    assert runs["w2"].isna().all() and runs["w_agent_mean"].isna().all() and curves["w_agent0"].isna().all()
    assert runs["w"].notna().all() and runs["exact_solves"].iloc[0] == curves["w"].nunique()  # (team solves only)
    text = (out / "report.md").read_text()
    assert "W2 not computed" in text and "per-agent W1 not computed" in text


def test_compare_records_the_commit_per_run_and_mixed_when_parts_differ(tmp_path):
    """runs.parquet and compare.json carry the commit and tree state, the report says it; parts from
    different commits read "mixed", runs saved before the fields existed read "unknown"."""
    from otbench.compare.io import runs_provenance

    out = tmp_path / "cmp"
    assert main(["compare", "--strategies", "paper,random-walk", "--seeds", "0", *SMALL, "--out", str(out)]) == 0
    runs = pd.read_parquet(out / "runs.parquet")
    meta = json.loads((out / "compare.json").read_text())
    assert meta["git_commit"] == runs["git_commit"].iloc[0] and meta["git_dirty"] in ("true", "false", "unknown")
    assert f"Code: git {meta['git_commit']} (" in (out / "report.md").read_text()
    mixed = pd.concat([runs, runs.assign(git_commit="c" * 40)], ignore_index=True)
    assert runs_provenance(mixed)["git_commit"] == "mixed"
    assert runs_provenance(runs.drop(columns=["git_commit", "git_dirty", "git_source"])) == {
        "git_commit": "unknown", "git_dirty": "unknown", "git_source": "unknown"}


def test_compare_help_describes_the_command_and_names_the_strategies(capsys):
    """`otbench compare --help` says what is run and measured and names every registered strategy."""
    from otbench.cli import main
    from otbench.engine.strategy import list_strategies

    assert main(["compare", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "same maps" in text and "certified W1" in text
    assert all(name in text for name in list_strategies())
