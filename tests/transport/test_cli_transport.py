"""Tests of ``otbench wasserstein`` and ``otbench solvers --json`` (otbench/cli/wasserstein.py, otbench/cli/solvers.py)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from otbench.cli import main


def run(*args: str) -> subprocess.CompletedProcess:
    """Run the otbench CLI in a subprocess."""
    return subprocess.run([sys.executable, "-m", "otbench", *args], capture_output=True, text=True, timeout=120)


def write(path, rows, header="x,y,mass"):
    """A point CSV."""
    path.write_text(header + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    return str(path)


@pytest.fixture
def files(tmp_path):
    """A 2-point source and a 1-point target of total 1: W = 0.5 + 0.5 * sqrt(2)."""
    return write(tmp_path / "s.csv", [(0, 0, 0.5), (1, 0, 0.5)]), write(tmp_path / "t.csv", [(0, 1, 1.0)])


def test_json_output_has_value_interval_status(files, tmp_path, capsys):
    """--json prints one object with the certified value, its interval, status, seconds and solver; --plan writes it."""
    plan = tmp_path / "plan.csv"
    rc = main(["wasserstein", *files, "--json", "--plan", str(plan), "--potentials", str(tmp_path / "p.npz")])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    w = 0.5 + 0.5 * np.sqrt(2)
    assert d["status"] == "optimal" and abs(d["value"] - w) < 1e-12 and d["lower"] <= w + 1e-12 <= d["upper"] + 2e-12
    assert {"seconds", "solver"} <= set(d)
    rows = np.loadtxt(plan, delimiter=",", skiprows=1, ndmin=2)
    assert rows[:, 2].sum() == pytest.approx(1.0)
    assert set(np.load(tmp_path / "p.npz")) == {"u", "v"}


def test_npy_input_and_highs_json_stays_parseable(tmp_path, files):
    """A 3-column .npy works, and HiGHS's banner does not break --json."""
    npy = tmp_path / "t.npy"
    np.save(npy, np.array([[0.0, 1.0, 1.0]]))
    out = run("wasserstein", files[0], str(npy), "--solver", "highs-ot", "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["solver"] == "highs-ot"


@pytest.mark.parametrize("target, extra, needle", [
    ([(0, 1, 2.0)], (), "equal totals"),
    ([(0, 1, float("nan"))], (), "NaN"),
    ([(0, 1, -1.0), (0, 2, 2.0)], (), "masses must be >= 0"),
    ([(0, 1, 1.0)], ("--solver", "nope"), "unknown transport solver"),
    ([(0, 1, 1.0)], ("--solver", "greedy"), "unknown transport solver"),
    ([(0, 1, 1.0)], ("--solver", "sinkhorn-log", "--param", "bogus=1"), "unknown parameter"),
    ([(0, 1, 1.0, 7)], (), "3 columns"),
])
def test_bad_input_is_one_line_exit_2(tmp_path, files, target, extra, needle, capsys):
    """Each bad input gives exit code 2 and one stderr line naming the problem, nothing on stdout."""
    t = tmp_path / "bad.csv"
    t.write_text("x,y,mass\n" + "\n".join(",".join(map(str, r)) for r in target) + "\n")
    rc = main(["wasserstein", files[0], str(t), *extra])
    out = capsys.readouterr()
    lines = out.err.strip().splitlines()
    assert rc == 2 and out.out == ""
    assert len(lines) == 1 and needle in lines[0]


def test_bad_totals_in_a_real_process_exit_2_without_traceback(tmp_path, files):
    """In a real process, mismatched totals exit with code 2 and one line on stderr, no traceback."""
    bad = write(tmp_path / "t2.csv", [(0, 1, 1.5)])
    out = run("wasserstein", files[0], bad)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "equal totals" in lines[0]


def test_wrong_header_missing_file_and_missing_package(tmp_path, files, capsys):
    """A wrong header, a missing file and an unavailable optional solver are one-line errors with exit 2."""
    bad = write(tmp_path / "h.csv", [(0, 1, 1.0)], header="x,y,m")
    assert main(["wasserstein", files[0], bad]) == 2
    assert "header 'x,y,mass'" in capsys.readouterr().err
    assert main(["wasserstein", files[0], str(tmp_path / "none.csv")]) == 2
    assert "does not exist" in capsys.readouterr().err
    import importlib.util

    if importlib.util.find_spec("torch") is None:
        assert main(["wasserstein", *files, "--solver", "geomloss"]) == 2
        assert "unavailable" in capsys.readouterr().err


def test_solvers_json_lists_both_kinds(capsys):
    """`otbench solvers --json` is a list of objects with name, problem, exact, available and version."""
    assert main(["solvers", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    kinds = {r["name"]: r["problem"] for r in rows}
    assert kinds["greedy"] == "step" and kinds["emd"] == "transport" and kinds["emd-shortlist"] == "transport"
    assert all({"name", "problem", "exact", "available", "version"} <= set(r) for r in rows)
    geo = next(r for r in rows if r["name"] == "geomloss")
    assert isinstance(geo["available"], bool) and (geo["available"] or geo["reason"])
    emd = next(r for r in rows if r["name"] == "emd")
    assert emd["schema"]["max_iter"]["allowed"].startswith("an integer in [1, ") and emd["schema"]["max_iter"]["doc"]


def test_solvers_text_groups_by_kind(capsys):
    """`otbench solvers` prints the step table, then the transport table."""
    assert main(["solvers"]) == 0
    out = capsys.readouterr().out
    assert out.index("per-step") < out.index("greedy") < out.index("transport solvers") < out.index("emd-shortlist")


def _bad_values(spec) -> list[str]:
    """Command-line values outside a numeric parameter's declared range, whatever that range is."""
    bad = ["nan", '"abc"', "true"]
    if spec.low is not None:
        bad.append(repr(spec.low - 1))
    if spec.high is not None:
        bad.append(repr(spec.high * 2 + 1))
    if spec.kind == "int":
        bad.append("1.5")
    return bad


def _schema_cases():
    from otbench.registry import solver_class
    from otbench.transport.solve import transport_solvers

    out = []
    for info in transport_solvers():
        if not info.available:
            continue
        for key, spec in solver_class(info.name).schema.items():
            if spec.kind in ("int", "float"):
                out += [(info.name, key, value) for value in _bad_values(spec)]
            elif spec.kind in ("choice", "bool"):
                out.append((info.name, key, '"no-such-choice"' if spec.kind == "choice" else "3"))
    return out


@pytest.mark.parametrize("solver, key, value", _schema_cases())
def test_every_parameter_outside_its_schema_is_one_line_exit_2(tmp_path, files, solver, key, value, capsys):
    """Negative, NaN, wrong-type and out-of-range values of every transport solver's parameters: exit 2 and one
    line naming the solver, the parameter and its allowed range (from the solver's schema), before any work."""
    from otbench.registry import solver_class

    cost = solver_class(solver).costs[0]  # one the solver takes (grid-flow: the squared cost only)
    rc = main(["wasserstein", *files, "--solver", solver, "--cost", cost, "--param", f"{key}={value}"])
    out = capsys.readouterr()
    lines = out.err.strip().splitlines()
    assert rc == 2 and out.out == "", (rc, out.err)
    assert len(lines) == 1 and f"solver {solver!r}: {key} must be" in lines[0], lines


def test_cost_sqeuclidean_prints_w2_squared_and_w2(files, capsys):
    """--cost sqeuclidean prints W2^2 = 1 (both points at squared distance 1 and 2: 0.5 + 1) and W2 = its root;
    the default prints W1; --json says which quantity the value is."""
    import math

    assert main(["wasserstein", *files, "--cost", "sqeuclidean"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("W2^2 = 1.5  (optimal;") and "cost sqeuclidean" in out[0]
    assert out[1].startswith(f"W2 = {math.sqrt(1.5):.12g}")
    assert main(["wasserstein", *files]) == 0
    assert capsys.readouterr().out.startswith("W1 = 1.20710678119")
    assert main(["wasserstein", *files, "--cost", "sqeuclidean", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["quantity"] == "W2^2" and d["cost"] == "sqeuclidean" and d["distance"] == pytest.approx(math.sqrt(1.5))


@pytest.mark.parametrize("extra, needle", [
    (("--cost", "manhattan"), "--cost must be one of euclidean, sqeuclidean, got 'manhattan'"),
    (("--cost", "sqeuclidean", "--solver", "cannot-square"), "'cannot-square' cannot take --cost sqeuclidean"),
])
def test_bad_cost_or_a_solver_without_it_is_one_line_exit_2_and_writes_nothing(tmp_path, files, extra, needle,
                                                                              capsys, monkeypatch):
    """An unknown cost, or a solver that does not take the cost: exit 2, one stderr line naming it, no plan written."""
    import otbench.registry as registry
    from otbench.registry import SolverInfo

    real = registry.list_solvers

    def with_euclid_only(problem="step"):
        extra_info = SolverInfo("cannot-square", True, "1", True, 0.0, "", "", "", {}, problem="transport",
                                costs=("euclidean",))
        return real(problem) + ([extra_info] if problem in (None, "transport") else [])

    monkeypatch.setattr(registry, "list_solvers", with_euclid_only)
    plan = tmp_path / "plan.csv"
    rc = main(["wasserstein", *files, *extra, "--plan", str(plan)])
    out = capsys.readouterr()
    lines = out.err.strip().splitlines()
    assert rc == 2 and out.out == "" and not plan.exists()
    assert len(lines) == 1 and needle in lines[0], lines


def test_solvers_lists_the_costs_each_transport_solver_takes(capsys):
    """`otbench solvers --json` gives every transport solver's costs; the text table has a costs column."""
    assert main(["solvers", "--json"]) == 0
    rows = {r["name"]: r for r in json.loads(capsys.readouterr().out)}
    assert rows["emd"]["costs"] == ["euclidean", "sqeuclidean"] and rows["greedy"]["costs"] == []
    assert main(["solvers"]) == 0
    text = capsys.readouterr().out
    assert "costs" in text and "euclidean,sqeuclidean" in text
