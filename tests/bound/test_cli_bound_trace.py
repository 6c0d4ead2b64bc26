"""``otbench bound-trace``: files written at small size, bad input refused in one line."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from otbench.cli import main
from otbench.bound.trace import COLUMNS


def test_bound_trace_writes_table_summary_and_figure(tmp_path, capsys):
    """A small run writes trace.parquet with the documented columns, summary.json per series and figure.png."""
    out = tmp_path / "bt"
    rc = main(["bound-trace", "--M", "40", "--N", "30", "--seed", "3", "--out", str(out), "--no-progress"])
    assert rc == 0
    f = pd.read_parquet(out / "trace.parquet")
    assert list(f.columns) == list(COLUMNS)
    assert set(f["agent"]) == {-1, 0, 1, 2} and set(f["reading"]) == {"literal", "assumption1", "empirical"}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"]["M"] == 40 and "team/empirical" in summary["series"]
    assert (out / "figure.png").stat().st_size > 10_000
    assert "agent 0/literal" in capsys.readouterr().out


def test_bound_trace_series_option_keeps_only_what_was_asked(tmp_path):
    """--series empirical traces the team's empirical reading alone."""
    out = tmp_path / "bt"
    assert main(["bound-trace", "--M", "30", "--N", "20", "--series", "empirical", "--out", str(out),
                 "--no-progress"]) == 0
    assert set(pd.read_parquet(out / "trace.parquet")["reading"]) == {"empirical"}


@pytest.mark.parametrize("argv, match", [
    (["--every", "0"], "--every"),
    (["--rtol", "2"], "--rtol"),
    (["--team-rtol", "1"], "--team-rtol must be a number in [0, 1)"),
    (["--solver", "sinkhorn"], "--solver"),
    (["--M", "0"], "--M"),
])
def test_bound_trace_refuses_bad_input_in_one_line(tmp_path, capsys, argv, match):
    """A bad option exits 2 with one 'otbench: error:' line naming it, and writes nothing."""
    out = tmp_path / "bt"
    assert main(["bound-trace", *argv, "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("otbench: error:") and match in err[0]
    assert not out.exists()
