"""Tests of otbench.bench.transport.bench and .report: a --quick transport bench end to end on tiny sizes."""

import json

import numpy as np
import pandas as pd
import pytest

import otbench
from otbench.bench.transport.bench import REFERENCE_ORDER, TRANSPORT_COLUMNS, bench_transport, schedule
from otbench.bench.transport.report import fastest_table, hits_frame, read_transport_table, run_and_write
from otbench.transport.solve import transport_solvers

APPROX = [i.name for i in transport_solvers() if not i.exact and i.available][:1]
SOLVERS = ["emd", "emd-shortlist", *APPROX]


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    out = tmp_path_factory.mktemp("transport")
    table, written = run_and_write(
        out, quick=True, progress=False, families=("uniform", "inloop-trajectory"), solvers=SOLVERS,
        sizes={"uniform": (20, 40), "inloop": (12,)}, scenario=otbench.paper_scenario().replace(N=40, M=30),
        command="pytest")
    return out, table, written


def test_table_is_tidy_with_the_machine_on_every_row(bench):
    """Every column of TRANSPORT_COLUMNS is there, with the machine, versions and command on every row."""
    out, table, written = bench
    assert list(table.columns) == list(TRANSPORT_COLUMNS)
    assert set(table["solver"]) == set(SOLVERS)
    for col in ("cpu", "python", "pot", "numpy", "git_commit", "run_id"):
        assert (table[col].astype(str) != "").all(), col
    assert (table["command"] == "pytest").all() and (table["bench"] == "transport").all()
    back = read_transport_table(out)
    pd.testing.assert_frame_equal(back, table)
    assert not (out / "transport.partial.parquet").exists()
    for key in ("parquet", "csv", "report", "html", "fastest", "transport_error_time", "transport_profiles"):
        assert written[key].is_file(), key


def test_exact_solvers_are_certified_and_agree(bench):
    """emd and emd-shortlist certify every instance and agree with W* (taken from emd) to 1e-9 relative."""
    _, table, _ = bench
    ex = table[table["exact"]]
    assert (ex["status"] == "optimal").all(), ex[["solver", "instance", "status", "message"]]
    assert ex["certified"].all() and (ex["rel_error"] <= 1e-9).all()
    assert set(ex["w_star_solver"]) == {REFERENCE_ORDER[0]}
    assert ex["rss_peak"].gt(0).all() and ex["seconds"].gt(0).all()
    assert table["interval_ok"].dropna().all()


@pytest.mark.skipif(not APPROX, reason="no approximate transport solver registered yet")
def test_approximate_solver_runs_its_schedule(bench):
    """The approximate solver has one row per schedule point (run or skipped), each with its params and an error."""
    _, table, _ = bench
    a = table[table["solver"] == APPROX[0]]
    from otbench.registry import solver_class

    pts = schedule(solver_class(APPROX[0]).sampling)
    assert a.groupby("instance").size().eq(len(pts)).all()
    assert sorted(set(a["sample"])) == list(range(len(pts)))
    run = a[a["status"].isin(["optimal", "approximate"])]
    assert len(run) and np.isfinite(run["rel_error"]).all()
    assert all(json.loads(p) == pts[s] for p, s in zip(a["params"], a["sample"]))
    skipped = a[a["status"] == "skipped"]
    assert skipped["message"].str.startswith("not run").all()


def test_fastest_table_and_report(bench):
    """The one-table answer names, per family, a solver that reached each target everywhere; report.md holds it."""
    out, table, _ = bench
    fast = fastest_table(table, classes={"tiny": (0, 100)})
    assert set(fast["family"]) == {"uniform", "inloop-trajectory"}
    exact_rows = fast[fast["target"] == "exact"]
    assert exact_rows["solver"].isin(["emd", "emd-shortlist"]).all()
    hits = hits_frame(table)
    for _, r in exact_rows.iterrows():  # the winner's time is its median over the cell's instances
        h = hits[(hits["family"] == r["family"]) & (hits["solver"] == r["solver"])]
        assert r["seconds"] == pytest.approx(float(h.groupby("instance")["seconds"].min().median()))
    text = (out / "report.md").read_text()
    assert "fastest solver per family" in text and "Performance profiles" in text


def test_bad_arguments_fail_before_any_work():
    """Unknown families, solvers or size groups raise ValueError naming the field."""
    with pytest.raises(ValueError, match="families"):
        bench_transport(["nope"], quick=True)
    with pytest.raises(ValueError, match="solvers"):
        bench_transport(["uniform"], solvers=["nope"], quick=True)
    with pytest.raises(ValueError, match="sizes"):
        bench_transport(["uniform"], sizes={"nope": (10,)}, quick=True)


def test_schedule_puts_the_budget_innermost():
    """The budget axis (max_iter) varies fastest, whatever the order of the sampling dict."""
    pts = schedule({"max_iter": (1, 10), "epsilon": (0.1, 0.01)})
    assert pts == [{"epsilon": 0.1, "max_iter": 1}, {"epsilon": 0.1, "max_iter": 10},
                   {"epsilon": 0.01, "max_iter": 1}, {"epsilon": 0.01, "max_iter": 10}]
    assert schedule({}) == [{}]


def test_cli_runs_the_quick_bench_and_refuses_bad_input(tmp_path, capsys):
    """`otbench bench transport --quick` writes the report and prints the answer; bad input exits 2 in one line."""
    from otbench.cli import main

    out = tmp_path / "b"
    assert main(["bench", "transport", "--quick", "--families", "uniform", "--solvers", "emd", "--sizes", "12",
                 "--out", str(out), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "fastest to 1e-2" in printed and "`emd`" in printed
    table = read_transport_table(out)
    assert set(table["solver"]) == {"emd"} and table["command"].iloc[0].startswith("otbench bench transport")
    for bad in (["--families", "nope"], ["--sizes", "foo=3"], ["--solvers", "greedy"], ["--run-cap", "-1"]):
        assert main(["bench", "transport", "--out", str(tmp_path / "x"), *bad]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("otbench: error:"), err


def test_size_classes_follow_the_generator_sizes():
    """paper: in-loop of the paper's run, n = 1600, 32²; 1e4: n = 10^4, 128²; anything else has no class."""
    from otbench.bench.transport.bench import size_class

    assert size_class("inloop-team", 1000, {"N": 1600, "M": 3000}) == "paper"
    assert size_class("inloop-team", 1000, {"N": 120, "M": 60}) == ""
    assert [size_class("uniform", n) for n in (1000, 1600, 10_000)] == ["", "paper", "1e4"]
    assert [size_class("dotmark", r) for r in (32, 64, 128)] == ["paper", "", "1e4"]


def test_combine_runs_lets_a_later_run_replace_pairs(bench):
    """A supplementary run's rows replace the main run's rows of the same (solver, instance), nothing else."""
    from otbench.bench.transport.report import combine_runs

    _, table, _ = bench
    inst = table["instance"].iloc[0]
    extra = table[(table["solver"] == "emd") & (table["instance"] == inst)].assign(run_id="second", seconds=123.0)
    both = combine_runs([table, extra])
    assert len(both) == len(table)
    pair = both[(both["solver"] == "emd") & (both["instance"] == inst)]
    assert (pair["run_id"] == "second").all() and (pair["seconds"] == 123.0).all()
    assert (both[both["run_id"] != "second"]["run_id"] == table["run_id"].iloc[0]).all()


def test_a_solver_that_cannot_take_a_cost_gets_skipped_rows(tmp_path):
    """grid-flow (W2² only) is skipped on W1 instances with the reason, and certifies the W2² ones."""
    table = bench_transport(quick=True, progress=False, families=("uniform",), solvers=["emd", "grid-flow"],
                            sizes={"uniform": (20,)}, costs=("euclidean", "sqeuclidean"), command="pytest")
    g = table[table["solver"] == "grid-flow"]
    w1, w2 = g[g["cost"] == "euclidean"], g[g["cost"] == "sqeuclidean"]
    assert len(w1) and (w1["status"] == "skipped").all()
    assert w1["message"].str.contains("cannot take cost 'euclidean'").all()
    assert len(w2) and (w2["status"] == "optimal").all() and (w2["rel_error"] <= 1e-9).all()
