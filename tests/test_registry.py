"""Tests of otbench.registry: the solvers folder is the registry."""

from __future__ import annotations

import inspect
import os
import textwrap
from pathlib import Path

import numpy as np
import pytest

import otbench
from otbench import registry
from otbench.registry import get_solver, list_solvers, solver_class, solver_dirs

DROP_IN = '''
import numpy as np
from otbench.steplp import BaseSolver, StepLPResult


class Solver(BaseSolver):
    """Fills points in index order (feasible, not optimal)."""

    name = "{name}"
    requirements = {requirements!r}
    exact = False
    parameters = {{"flag": 1}}
    tolerance = 1.0
    description = "test drop-in"

    def solve(self, problem):
        caps = problem.capacities
        left = problem.mass
        idx, units = [], []
        for j, c in enumerate(caps.tolist()):
            if left == 0:
                break
            u = min(c, left)
            if u > 0:
                idx.append(j)
                units.append(u)
                left -= u
        idx = np.array(idx, np.int64)
        units = np.array(units, np.int64)
        return StepLPResult(idx, units, float(np.dot(units, problem.distances[idx])))
'''


def write_solver(folder: Path, filename: str, name: str, requirements: tuple[str, ...] = ()) -> Path:
    """Write a drop-in solver file and return its path."""
    path = folder / filename
    path.write_text(DROP_IN.format(name=name, requirements=requirements))
    return path


@pytest.fixture
def extra_dir(tmp_path, monkeypatch):
    """An empty folder on OTBENCH_SOLVERS_PATH, with the registry cache cleared before and after."""
    folder = tmp_path / "extra_solvers"
    folder.mkdir()
    monkeypatch.setenv("OTBENCH_SOLVERS_PATH", str(folder))
    registry._registry.cache_clear()
    yield folder
    monkeypatch.delenv("OTBENCH_SOLVERS_PATH")
    registry._registry.cache_clear()


def by_name() -> dict[str, registry.SolverInfo]:
    """list_solvers() keyed by name (the last entry wins for a duplicate name)."""
    return {i.name: i for i in list_solvers()}


def test_greedy_is_listed_and_available():
    """greedy is registered from solvers/step/greedy.py, available, exact, with its parameters."""
    info = by_name()["greedy"]
    assert info.available and info.reason == ""
    assert info.exact and info.tolerance == 0.0
    assert Path(info.path).name == "greedy.py"
    assert "window" in info.parameters
    assert solver_class("greedy").name == "greedy"
    assert isinstance(get_solver("greedy"), otbench.BaseSolver)


def test_get_solver_overrides_parameters():
    """get_solver passes keyword parameters over the defaults."""
    assert get_solver("greedy", window=17).params["window"] == 17
    assert get_solver("greedy").params["window"] == solver_class("greedy").parameters["window"]


def test_unknown_solver_lists_known_ones():
    """An unknown name raises ValueError naming it and listing the known solvers."""
    with pytest.raises(ValueError) as info:
        get_solver("no-such-solver")
    msg = str(info.value)
    assert "no-such-solver" in msg and "greedy" in msg and "known solvers" in msg


def test_unknown_solver_in_explore():
    """explore(solver=<unknown name>) raises the same ValueError before running."""
    sc = otbench.paper_scenario().replace(N=4, M=2, starts=((0.0, 0.0),))
    with pytest.raises(ValueError, match="greedy"):
        otbench.explore(sc, solver="no-such-solver")


def test_explore_refuses_a_non_solver():
    """A solver that is neither a name nor a BaseSolver raises TypeError naming solver."""
    sc = otbench.paper_scenario().replace(N=4, M=2, starts=((0.0, 0.0),))
    with pytest.raises(TypeError, match="solver"):
        otbench.explore(sc, solver=42)


def test_template_and_underscore_files_are_skipped():
    """Files starting with "_" (the template) are never registered."""
    names = set(by_name())
    assert "my-solver" not in names
    assert not any(Path(i.path).name.startswith("_") for i in list_solvers() if i.path)


def test_drop_in_file_is_discovered(extra_dir):
    """A solver file in a folder on OTBENCH_SOLVERS_PATH is listed, available and runs."""
    path = write_solver(extra_dir, "dropin.py", "dropin")
    assert extra_dir in solver_dirs()
    info = by_name()["dropin"]
    assert info.available and Path(info.path) == path
    assert (info.exact, info.tolerance, info.description) == (False, 1.0, "test drop-in")
    solver = get_solver("dropin", flag=2)
    assert solver.params == {"flag": 2}
    sc = otbench.paper_scenario().replace(N=6, M=4, starts=((10.0, 10.0),), comm="off")
    res = otbench.explore(sc, solver=solver)
    assert res.status == "completed" and res.solver == "dropin"
    assert res.steps_per_agent == (4,) and not np.any(res.final_weights)


def test_drop_in_needs_cache_clear_to_appear(extra_dir):
    """The registry is cached per folder list: a file added later appears after cache_clear()."""
    assert "late" not in by_name()
    write_solver(extra_dir, "late.py", "late")
    registry._registry.cache_clear()
    assert "late" in by_name()


def test_missing_requirement_is_unavailable_not_a_crash(extra_dir):
    """A solver whose requirements are missing is listed unavailable with a reason naming the module."""
    write_solver(extra_dir, "needy.py", "needy", ("otbench_no_such_module_xyz",))
    info = by_name()["needy"]
    assert not info.available
    assert "otbench_no_such_module_xyz" in info.reason
    assert by_name()["greedy"].available
    with pytest.raises(ValueError, match="unavailable"):
        get_solver("needy")


def test_file_failing_at_import_is_unavailable_not_a_crash(extra_dir):
    """A file whose top-level import fails is listed unavailable (under its file name) with the error."""
    (extra_dir / "broken.py").write_text("import otbench_no_such_module_xyz\n")
    info = by_name()["broken"]
    assert not info.available
    assert "otbench_no_such_module_xyz" in info.reason and "broken.py" in info.reason
    with pytest.raises(ValueError, match="unavailable"):
        get_solver("broken")


def test_file_without_a_base_solver_is_reported(extra_dir):
    """A Solver that does not subclass BaseSolver is reported with a reason, not registered."""
    (extra_dir / "odd.py").write_text("class Solver:\n    name = 'odd'\n")
    info = by_name()["odd"]
    assert not info.available and "BaseSolver" in info.reason


def test_underscore_file_in_extra_dir_is_skipped(extra_dir):
    """A file starting with "_" in an extra folder is not loaded at all (not even a broken entry)."""
    write_solver(extra_dir, "_private.py", "private")
    (extra_dir / "_broken.py").write_text("raise RuntimeError('must not be imported')\n")
    names = set(by_name())
    assert "private" not in names and "_broken" not in names and "_private" not in names


def test_several_classes_in_one_file(extra_dir):
    """A file with a SOLVERS list registers every class in it."""
    src = DROP_IN.format(name="multi-a", requirements=()) + textwrap.dedent(
        """
        class Other(Solver):
            name = "multi-b"

        SOLVERS = [Solver, Other]
        """
    )
    (extra_dir / "multi.py").write_text(src)
    names = by_name()
    assert names["multi-a"].available and names["multi-b"].available
    assert names["multi-a"].path == names["multi-b"].path


def test_duplicate_name_keeps_the_first(extra_dir):
    """A second file defining an existing name is reported; the installed solver keeps the name."""
    write_solver(extra_dir, "greedy2.py", "greedy")
    greedy = solver_class("greedy")
    assert Path(inspect.getfile(greedy)).name == "greedy.py"
    assert get_solver("greedy").exact  # the drop-in has exact = False
    infos = list_solvers()
    assert [i.name for i in infos].count("greedy") == 1  # the duplicate is listed under its file
    reasons = [i.reason for i in infos if i.name.startswith("greedy (") and not i.available]
    assert any("already defined" in r for r in reasons)


def test_solvers_path_accepts_several_folders(tmp_path, monkeypatch):
    """OTBENCH_SOLVERS_PATH holds os.pathsep-separated folders, each searched once, in order."""
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    monkeypatch.setenv("OTBENCH_SOLVERS_PATH", os.pathsep.join([str(a), "", str(b), str(a)]))
    registry._registry.cache_clear()
    try:
        write_solver(a, "sa.py", "from-a")
        write_solver(b, "sb.py", "from-b")
        dirs = solver_dirs()
        assert dirs.count(a) == 1 and dirs.index(a) < dirs.index(b)
        names = by_name()
        assert names["from-a"].available and names["from-b"].available
    finally:
        monkeypatch.delenv("OTBENCH_SOLVERS_PATH")
        registry._registry.cache_clear()


def test_installed_folder_comes_first():
    """The installed solvers folder is searched, and it holds step/greedy.py and transport/emd.py."""
    dirs = solver_dirs()
    assert dirs and (dirs[0] / "step" / "greedy.py").is_file() and (dirs[0] / "transport" / "emd.py").is_file()


def test_every_solver_declares_its_parameters_in_one_schema():
    """Every registered solver, per-step and transport, declares each parameter once (kind, range, doc) and its
    defaults are allowed by it; a value outside the range is refused at construction (step) with its name."""
    from otbench.plugin import KINDS, defaults
    from otbench.registry import list_solvers, solver_class

    for info in list_solvers(problem=None):
        if not info.available:
            continue
        cls = solver_class(info.name)
        assert cls.parameters == defaults(cls.schema), info.name
        for key, spec in cls.schema.items():
            assert spec.kind in KINDS and spec.doc, (info.name, key)
            spec.check(info.name, key, spec.default)
    with pytest.raises(ValueError, match="solver 'greedy': window must be an integer in \\[1, 1000000\\], got -3"):
        get_solver("greedy", window=-3)


def test_transport_template_copied_into_a_solver_folder_registers_and_keeps_the_contract(extra_dir):
    """solvers/transport/_template.py, copied as a drop-in file, is listed as a transport solver with its schema,
    refuses a parameter outside it, and its answer (a north-west-corner plan, no potentials) is certified: upper >=
    emd's W on a problem with zero masses, whose rows stay empty."""
    import shutil

    from otbench.transport import TransportProblem, solve

    shutil.copy(Path(registry._SOURCE) / "transport" / "_template.py", extra_dir / "corner.py")
    registry._registry.cache_clear()
    info = {i.name: i for i in list_solvers(problem="transport")}["my-transport-solver"]
    assert info.available and info.schema["order"]["allowed"] == "one of 'x', 'y'"
    rng = np.random.default_rng(3)
    p = TransportProblem(rng.random((7, 2)), np.array([1, 0, 2, 1, 0, 3, 1.0]), rng.random((5, 2)), np.full(5, 1.6))
    r, exact = solve(p, "my-transport-solver", order="y"), solve(p, "emd")
    assert r.status == "approximate" and r.lower == -np.inf and r.upper >= exact.upper and exact.lower <= r.upper
    assert r.plan.shape == (7, 5) and not r.plan.toarray()[[1, 4]].any()
    with pytest.raises(ValueError, match="solver 'my-transport-solver': order must be one of 'x', 'y', got 'z'"):
        solve(p, "my-transport-solver", order="z")


def test_the_shipped_solvers_live_in_the_folder_of_their_kind():
    """Every shipped per-step solver is a file of solvers/step/, every transport solver one of solvers/transport/,
    and nothing of the shipped folder is broken."""
    source = solver_dirs()[0].resolve()  # (the installed package's folder, else the checkout's)
    infos = [i for i in list_solvers(problem=None) if i.path and Path(i.path).resolve().is_relative_to(source)]
    assert {i.problem for i in infos} == {"step", "transport"}
    for info in infos:
        assert Path(info.path).resolve().parent == source / info.problem, (info.name, info.path)
    assert not [i for i in list_solvers(problem=None) if not i.path], "broken solver files in the shipped folder"
    assert {"greedy", "highs", "emd", "emd-shortlist"} <= {i.name for i in infos}


def test_a_solver_in_the_kind_subfolder_of_a_drop_in_folder_registers(extra_dir):
    """A drop-in folder is searched with its step/ and transport/ subfolders: a per-step solver in step/ registers
    (the template of transport/, copied into transport/, too)."""
    import shutil

    (extra_dir / "step").mkdir()
    (extra_dir / "transport").mkdir()
    path = write_solver(extra_dir / "step", "kinded.py", "kinded")
    shutil.copy(Path(registry._SOURCE) / "transport" / "_template.py", extra_dir / "transport" / "corner.py")
    registry._registry.cache_clear()
    info = by_name()["kinded"]
    assert info.available and Path(info.path) == path and info.problem == "step"
    corner = {i.name: i for i in list_solvers(problem="transport")}["my-transport-solver"]
    assert corner.available and Path(corner.path).parent == extra_dir / "transport"


def test_a_solver_in_the_folder_of_the_other_kind_is_reported_broken(extra_dir):
    """A per-step solver in transport/ (or a transport one in step/) is listed as broken with the reason, never
    registered nor a crash; the other solvers stay."""
    import shutil

    (extra_dir / "step").mkdir()
    (extra_dir / "transport").mkdir()
    write_solver(extra_dir / "transport", "misplaced.py", "misplaced")
    shutil.copy(Path(registry._SOURCE) / "transport" / "_template.py", extra_dir / "step" / "astray.py")
    registry._registry.cache_clear()
    infos = {i.name: i for i in list_solvers(problem=None)}
    assert "my-transport-solver" not in infos
    misplaced, astray = infos["misplaced"], infos["astray"]
    assert not misplaced.available and not astray.available
    assert "TransportSolver" in misplaced.reason
    assert "transport/ folder holds transport plug-ins only" in misplaced.reason
    assert "BaseSolver" in astray.reason and "step/ folder holds step plug-ins only" in astray.reason
    with pytest.raises(ValueError, match="unavailable"):
        get_solver("misplaced")
    assert by_name()["greedy"].available and "emd" in {i.name for i in list_solvers(problem="transport")}
