"""Tests of the package's shape: short functions, a light `import otbench`, no import cycle."""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted([*ROOT.glob("otbench/**/*.py"), *ROOT.glob("solvers/**/*.py"), *ROOT.glob("strategies/*.py")])

#: the longest function body allowed, in lines of code (docstrings, comments and blank lines not counted)
MAX_LINES = 80


def _code_lines(node: ast.AST, source: list[str]) -> int:
    """Lines of ``node`` holding code: not blank, not only a comment, not its docstring."""
    skip: set[int] = set()
    body = getattr(node, "body", [])
    if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant):
        skip.update(range(body[0].lineno, body[0].end_lineno + 1))
    count = 0
    for n in range(node.lineno, node.end_lineno + 1):
        text = source[n - 1].strip()
        if n not in skip and text and not text.startswith("#"):
            count += 1
    return count


#: the longest module allowed, in physical lines (issue 23: one job a module)
MAX_MODULE_LINES = 600


def test_no_module_is_longer_than_600_lines():
    """Every module of the package, the solvers and the strategies is at most 600 lines (split by job beyond)."""
    long = [f"{p.relative_to(ROOT)} ({n} lines)" for p in SOURCES
            if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES]
    assert not long, "modules over 600 lines:\n" + "\n".join(long)


def test_no_function_is_longer_than_80_lines_of_code():
    """Every function of the package, the solvers and the strategies fits on one screen (numba kernels included)."""
    long = []
    for path in SOURCES:
        text = path.read_text()
        lines = text.splitlines()
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = _code_lines(node, lines)
                if n > MAX_LINES:
                    long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({n} lines)")
    assert not long, "functions over 80 lines of code:\n" + "\n".join(long)


#: the longest function allowed, in physical lines from ``def`` to its last line (signature, docstring, comments and
#: blank lines included): issue 14's "no function longer than ~80 lines", read on the screen
MAX_PHYSICAL_LINES = 80

#: functions allowed more physical lines, with their own limit: engine.loop.explore (94 lines, most of them its
#: numpydoc docstring of the run's options) may grow to 100 and no further
PHYSICAL_ALLOWANCE = {("otbench/engine/loop.py", "explore"): 100}


def test_no_function_is_longer_than_80_physical_lines():
    """Every function of the package, the solvers and the strategies is at most 80 physical lines, docstring
    included, and none over 100 (explore alone may use 81-100). Before issue 14's splits it failed on bench_steplp
    (86), bench_exact (85), plot_bench_times (107), run_sweep (82), bench_transport (106) and inloop_instances (95);
    afterwards the longest but explore is 76. (One limit for all could not do both: explore is 94, run_sweep was 82.)"""
    long, allowed = [], set()
    for path in SOURCES:
        text = path.read_text()
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                key = (path.relative_to(ROOT).as_posix(), node.name)
                limit = PHYSICAL_ALLOWANCE.get(key, MAX_PHYSICAL_LINES)
                if key in PHYSICAL_ALLOWANCE:
                    allowed.add(key)
                n = node.end_lineno - node.lineno + 1
                if n > limit:
                    long.append(f"{key[0]}:{node.lineno} {node.name} ({n} lines, limit {limit})")
    assert not long, "functions over their limit of physical lines:\n" + "\n".join(long)
    gone = set(PHYSICAL_ALLOWANCE) - allowed
    assert not gone, f"allowance for a function that is gone: {gone}"


def test_import_otbench_loads_numpy_only():
    """`import otbench` imports none of the heavy libraries (numba, scipy, pandas, matplotlib, POT, cvxpy, dask)."""
    heavy = ["numba", "scipy", "pandas", "matplotlib", "ot", "cvxpy", "dask", "pyarrow", "plotly", "highspy"]
    code = f"import sys, otbench; print([m for m in {heavy!r} if m in sys.modules])"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "[]"


def _module_imports(path: Path) -> set[str]:
    """The otbench modules that ``path`` imports, at module level or inside a function (a lazy import is still a
    dependency)."""
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                mod = ".".join([*base, node.module] if node.module else base)
            else:
                mod = node.module or ""
            if mod.startswith("otbench"):
                found.add(mod)
                found.update(f"{mod}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("otbench"))
    return found


def test_no_import_cycle_between_modules():
    """The modules of otbench import each other without a cycle (lazy imports included)."""
    modules = {}
    for path in ROOT.glob("otbench/**/*.py"):
        name = ".".join(path.relative_to(ROOT).with_suffix("").parts)
        name = name.removesuffix(".__init__")
        modules[name] = path
    graph = {m: {d for d in _module_imports(p) if d in modules and d != m} for m, p in modules.items()}
    # a package's __init__ re-exporting its own submodules is not a cycle of the architecture
    graph = {m: {d for d in deps if not (d.startswith(m + ".") and m + ".__init__" not in d)} for m, deps in graph.items()}
    state: dict[str, int] = {}

    def visit(m: str, trail: list[str]) -> list[str] | None:
        state[m] = 1
        for d in sorted(graph[m]):
            if state.get(d) == 1:
                return [*trail, m, d]
            if d not in state:
                cycle = visit(d, [*trail, m])
                if cycle:
                    return cycle
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state:
            cycle = visit(m, [])
            assert cycle is None, "import cycle: " + " -> ".join(cycle)


#: the old top-level names of modules that moved, and their new homes (issue 23: the deprecated aliases at the old
#: names, never released, are deleted)
GONE = {
    "planner": "otbench.engine.planner",
    "contact": "otbench.engine.contact",
    "neighbours": "otbench.engine.neighbours",
    "motion": "otbench.engine.motion",
    "spatial": "otbench.engine.spatial",
    "_kernels": "otbench.engine._kernels",
    "_plan_kernels": "otbench.engine._plan_kernels",
    "wasserstein": "otbench.transport.solve",
    "bench_report": "otbench.bench.report",
    "cli_sweep": "otbench.cli.sweep",
    "cli_bench": "otbench.cli.bench",
}


#: modules that moved inside the package (issue 23: the bound checks above the engine), and their new homes
MOVED = {
    "otbench.transport.bound": "otbench.bound.observer",
    "otbench.transport.team": "otbench.bound.team",
    "otbench.transport.trace": "otbench.bound.trace",
    # (issue 23: one exact-W path; the backends of transport.exact and its WassersteinResult are gone)
    "otbench.transport.exact": "otbench.transport.solve",
}


@pytest.mark.parametrize("old", sorted(MOVED))
def test_moved_modules_live_only_at_their_new_home(old, monkeypatch):
    """The old path does not import (no alias module left behind); the new one does."""
    monkeypatch.delitem(sys.modules, old, raising=False)
    with pytest.raises(ModuleNotFoundError) as err:
        importlib.import_module(old)
    assert err.value.name == old
    assert importlib.import_module(MOVED[old]).__name__ == MOVED[old]


@pytest.mark.parametrize("name", sorted(GONE))
def test_old_module_names_are_gone(name, monkeypatch):
    """otbench.<old name> does not import (ModuleNotFoundError for that very name): the module lives only at its new
    home, and no alias module at the top level re-exports it."""
    monkeypatch.delitem(sys.modules, f"otbench.{name}", raising=False)
    with pytest.raises(ModuleNotFoundError) as err:
        importlib.import_module(f"otbench.{name}")
    assert err.value.name == f"otbench.{name}"
    assert not (ROOT / "otbench" / f"{name}.py").exists()
    assert importlib.import_module(GONE[name]).__name__ == GONE[name]


def test_results_folder_stays_under_10_mb():
    """results/ holds what the docs cite, compactly: at most 10 MB in all (a fresh clone holds tracked files
    only), no file over 2 MB."""
    files = [p for p in (ROOT / "results").rglob("*") if p.is_file()]
    tracked = subprocess.run(["git", "ls-files", "results"], cwd=ROOT, capture_output=True, text=True)
    if tracked.returncode == 0 and tracked.stdout.strip():
        names = set(tracked.stdout.split())
        files = [p for p in files if p.relative_to(ROOT).as_posix() in names]
    sizes = {p.relative_to(ROOT).as_posix(): p.stat().st_size for p in files}
    assert sum(sizes.values()) <= 10 * 2**20, sum(sizes.values())
    assert not {k: v for k, v in sizes.items() if v > 2 * 2**20}


def test_test_files_have_unique_basenames_and_no_old_flat_names():
    """tests/ mirrors the package in folders without ``__init__.py``: pytest's default import mode imports a test
    file by its basename, so two with one name would collide ("import file mismatch"); no shared helper is named
    like the strategies/ plug-in folder."""
    names = [p.name for p in (ROOT / "tests").rglob("*.py") if "data" not in p.relative_to(ROOT / "tests").parts]
    assert not sorted({n for n in names if names.count(n) > 1})
    assert not (ROOT / "tests" / "strategies.py").exists() and (ROOT / "tests" / "hypothesis_strategies.py").is_file()
    assert not list((ROOT / "tests").glob("test_transport_*.py")) and not list((ROOT / "solvers").glob("*.py"))


def test_every_subpackage_is_shipped():
    """pyproject.toml lists every package of otbench/ (its list is explicit): a subpackage missing there works in a
    checkout and is absent after `pip install .`."""
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    packages = {".".join(p.parent.relative_to(ROOT).parts) for p in ROOT.glob("otbench/**/__init__.py")}
    assert packages - listed == set(), f"packages missing from pyproject.toml: {sorted(packages - listed)}"
