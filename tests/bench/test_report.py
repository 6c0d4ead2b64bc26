"""Tests of otbench.bench.report and .tables: tables on disk, the markdown report and its plots (never timings)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from otbench.bench import report as bench_report  # noqa: E402
from otbench.bench import tables as bench_tables  # noqa: E402
from otbench.bench import table_columns  # noqa: E402
from otbench.plotting import plot_bench_panels, plot_bench_times  # noqa: E402


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    """`run_all` with one or two quick solvers per bench, as `otbench bench all --quick` lays it out."""
    out = tmp_path_factory.mktemp("bench_all")
    tables, written = bench_report.run_all(
        out, quick=True, progress=False, command="test",
        options={"steplp": {"solvers": ["greedy", "highs"], "instances": ("mid", "random"), "repeats": 1,
                            "sizes": [60, 120]},
                 "explore": {"solvers": ["greedy"], "sizes": [(60, 40), (90, 40)]}},
    )
    return out, tables, written


def test_run_all_writes_tables_reports_and_plots(report_dir):
    """Each bench has its folder with parquet, CSV, summary, report and PNGs; the top report has both."""
    out, _, _ = report_dir
    assert not (out / "exact").exists()  # (the exact solvers: `otbench bench exact`, a transport preset)
    for b in ("steplp", "explore"):
        for name in (f"{b}.parquet", f"{b}.csv", f"{b}_summary.csv", "report.md", f"{b}_time.png"):
            assert (out / b / name).stat().st_size > 0, (b, name)
        assert not list((out / b).glob("*.partial.*"))
        assert (out / b / f"{b}_time.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "steplp" / "steplp_time_by_instance.png").is_file()
    text = (out / "report.md").read_text()
    for heading in ("# Solver timing report", "## Per-step LP", "## Whole explorations",
                    "Fitted slopes", "What the numbers say"):
        assert heading in text
    assert "](steplp/steplp_time.png)" in text and "](explore/explore_time.png)" in text
    assert "command `test`" in text


def test_csv_reads_back_as_the_parquet_table(report_dir):
    """read_table gives a CSV the table's dtypes back, equal to the parquet table."""
    out, tables, _ = report_dir
    for b, t in tables.items():
        back = bench_tables.read_table(out / b / f"{b}.csv")
        assert list(back.dtypes.astype(str)) == list(pd.read_parquet(out / b / f"{b}.parquet").dtypes.astype(str))
        pd.testing.assert_frame_equal(back, pd.read_parquet(out / b / f"{b}.parquet"), check_exact=False)
        assert list(t.columns) == list(table_columns(b))


def test_load_tables_and_rebuild_with_notes(report_dir):
    """load_tables finds the nested tables; write_report rebuilds report.md and pastes notes.md in."""
    out, _, _ = report_dir
    assert list(bench_tables.load_tables(out)) == ["steplp", "explore"]
    (out / "notes.md").write_text("Hand-written remark about this run.\n")
    written = bench_report.write_report(out)
    text = (out / "report.md").read_text()
    assert "written by hand" in text and "Hand-written remark" in text
    assert written["report"] == out / "report.md" and (out / "explore" / "report.md").is_file()
    with pytest.raises(ValueError, match="no bench table"):
        bench_tables.load_tables(out / "nowhere")


def test_summary_and_slopes_tables(report_dir):
    """summary_table counts rows and statuses per group; slopes_table has the all-size and tail slopes."""
    _, tables, _ = report_dir
    t = tables["steplp"]
    s = bench_tables.summary_table(t)
    assert s["rows"].sum() == len(t) and set(s["solver"]) == {"greedy", "highs"}
    assert (s["measured"] <= s["rows"]).all() and s["statuses"].str.contains("optimal").all()
    sl = bench_tables.slopes_table(t)
    assert {"slope", "slope_tail", "r2", "n_sizes"} <= set(sl.columns) and len(sl) == 2
    assert bench_tables.format_seconds(2.5e-6) == "2.5 µs" and bench_tables.format_seconds(0.0123) == "12.3 ms"


def test_plots_mark_timeouts_and_put_slopes_in_the_legend():
    """plot_bench_times draws a line per measured solver with its slope, and a triangle at the limit for a timeout."""
    rows = [{"solver": s, "size": n, "seconds": f * n, "status": "optimal", "time_limit": 10.0, "instance": "x"}
            for s, f in (("a", 1e-6), ("b", 1e-4)) for n in (100, 1000, 10_000)]
    rows.append({"solver": "b", "size": 100_000, "seconds": np.nan, "status": "timeout", "time_limit": 10.0,
                 "instance": "x"})
    t = pd.DataFrame(rows)
    fig = plot_bench_times(t)
    ax = fig.axes[0]
    labels = [text.get_text() for text in ax.get_legend().get_texts()]
    assert "a (slope 1.00)" in labels and "b (slope 1.00)" in labels
    assert any("timed out" in lab for lab in labels)
    tri = [ln for ln in ax.get_lines() if ln.get_marker() == "^" and len(ln.get_xdata())]
    assert tri and list(tri[0].get_ydata()) == [10.0]
    fig2 = plot_bench_panels(t.assign(instance=["p", "q"] * 3 + ["p"]), facet="instance")
    assert len([a for a in fig2.axes if a.get_visible()]) == 2


def test_machine_lines_say_unknown_for_a_table_without_provenance():
    """A table from before the provenance columns reads "git unknown (tree state unknown ...)", never "git -"."""
    from otbench.bench.tables import machine_md

    row = {"cpu": "c", "n_cores": 1, "cpu_affinity": "0", "platform": "p", "python": "3", "load_avg_1min": 0.0,
           "otbench": "0.1.0", "git_commit": "", "run_id": "r", "timestamp": "t", "command": "x"}
    text = machine_md({"steplp": pd.DataFrame([row])})
    assert "git unknown (tree state unknown, source unknown)" in text and "git -" not in text
