"""Tests of otbench.bench.transport.axes: the bench's cost axis and its real-DOTmark family (on tiny fixtures)."""

import math

import pandas as pd
import pytest

from otbench.bench.transport.axes import check_costs, check_families, with_cost
from otbench.bench.transport.families import FAMILIES, cloud_instance
from otbench.bench.transport.hits import costed
from otbench.bench.transport.report import answer_table, run_and_write
from otbench.errors import InputError

from otbench.bench.transport.dotmark_files import image_path
from test_transport_dotmark_files import write_folder  # (the tiny fixture folder: tests/bench is on sys.path)


@pytest.fixture(scope="module")
def files_bench(tmp_path_factory):
    root = write_folder(tmp_path_factory.mktemp("dotmark") / "Data")
    out = tmp_path_factory.mktemp("bench") / "out"
    table, _ = run_and_write(out, quick=True, progress=False, families=("dotmark-files",), solvers=["emd"],
                             costs=("euclidean", "sqeuclidean"), dotmark_dir=root, command="pytest", report=False)
    return table


def test_every_row_records_its_cost_and_its_own_w_star(files_bench):
    """Each file instance is solved once per cost; the two dots sqrt(5) apart give W1 = sqrt(5) and W2² = 5."""
    t = files_bench
    assert t.groupby("cost")["instance"].nunique().to_dict() == {"euclidean": 10, "sqeuclidean": 10}
    assert (t["status"] == "optimal").all() and t["interval_ok"].astype(bool).all()
    dots = t[t["instance"].str.startswith("dotmark-files/ClassicImages/r32/1001-1002")].set_index("cost")
    assert dots.loc["euclidean", "w_star"] == pytest.approx(math.sqrt(5.0), rel=1e-12)
    assert dots.loc["sqeuclidean", "w_star"] == pytest.approx(5.0, rel=1e-12)
    assert dots.loc["sqeuclidean", "instance"].endswith("@sqeuclidean")


def test_the_answer_has_one_cell_per_family_cost_and_size(files_bench):
    """The one-table answer names the fastest solver per family x cost x size class at every target."""
    fast = answer_table(files_bench)
    assert sorted(set(zip(fast["family"], fast["cost"], fast["size_class"]))) == [
        ("dotmark-files", "euclidean", "paper"), ("dotmark-files", "sqeuclidean", "paper")]
    assert (fast["solver"] == "emd").all() and fast["rss_peak"].gt(0).all()


def test_costs_and_families_are_checked():
    """Unknown or repeated costs, and dotmark-files without a folder, are refused by name."""
    assert check_costs("sqeuclidean") == ("sqeuclidean",)
    for bad in (["l1"], [], ["euclidean", "euclidean"]):
        with pytest.raises(InputError, match="costs"):
            check_costs(bad)
    assert check_families(None) == FAMILIES and check_families(None, "d")[-1] == "dotmark-files"
    with pytest.raises(InputError, match="--dotmark-dir"):
        check_families(["dotmark-files"])


def test_with_cost_keeps_the_points_and_renames_the_instance():
    """The squared-cost copy has the same arrays, its cost, and an id of its own; the Euclidean one is unchanged."""
    inst = cloud_instance("uniform", 5, seed=1)
    sq = with_cost(inst, "sqeuclidean")
    assert with_cost(inst, "euclidean") is inst and sq.id == inst.id + "@sqeuclidean"
    assert sq.problem.cost == "sqeuclidean" and sq.digest() == inst.digest()


def test_tables_without_a_cost_column_read_as_euclidean():
    """Rows written before the cost axis count as Euclidean (W1)."""
    assert costed(pd.DataFrame({"family": ["uniform"]}))["cost"].tolist() == ["euclidean"]


def test_empty_or_missing_costs_of_older_rows_read_as_euclidean():
    """Rows of a combined table whose cost is empty (an older table's column read back) or missing count as W1;
    recorded costs are kept."""
    t = pd.DataFrame({"family": ["a", "b", "c"], "cost": ["", None, "sqeuclidean"]})
    assert costed(t)["cost"].tolist() == ["euclidean", "euclidean", "sqeuclidean"]


def _break(root, how: str):
    p = image_path(root, "GRFsmooth", 32, 1002)
    if how == "missing":
        p.unlink()
    else:
        p.write_text({"ragged": "1,2\n3\n", "text": "a,b\nc,d\n", "zeros": "0,0\n0,0\n"}[how])
    return p.name


@pytest.mark.parametrize("case", ["no folder", "missing", "ragged", "text", "zeros", "resolution", "no dir",
                                  "cost"])
def test_cli_refuses_a_bad_dotmark_folder_before_writing(tmp_path, capsys, case):
    """A bad folder, file, resolution, cost or a family without its folder: one line, exit 2, nothing written."""
    from otbench.cli import main

    root = write_folder(tmp_path / "Data", ids=(1001, 1002))
    args = ["--dotmark-dir", str(root)]
    name = "dotmark"
    if case == "no folder":
        args, name = ["--dotmark-dir", str(tmp_path / "nope")], "does not exist"
    elif case in ("missing", "ragged", "text", "zeros"):
        name = _break(root, case)
    elif case == "resolution":
        args, name = args + ["--sizes", "dotmark-files=64"], "data64_1001.csv is missing"
    elif case == "no dir":
        args, name = ["--families", "dotmark-files"], "--dotmark-dir"
    else:
        args, name = args + ["--costs", "euclidean,l1"], "costs"
    out = tmp_path / "out"
    assert main(["bench", "transport", "--quick", "--solvers", "emd", "--out", str(out), "--no-progress",
                 *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("otbench: error:") and name in err[0], err
    assert not out.exists()
