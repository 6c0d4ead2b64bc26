"""The package's layers (docs/architecture.md, "The layers"): no import runs from a lower layer to a higher one, and no
module imports another package's private name."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: the layers, lowest first; a module belongs to the layer of the longest prefix that names it. A module may import
#: its own layer and the layers below it, never a layer above. The plug-in folders sit in the layer of what they plug
#: into: ``solvers/`` beside the OT core and the per-step LP, ``strategies/`` beside the engine.
LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("foundation", ("otbench.errors", "otbench._checks", "otbench.plugin", "otbench._folders",
                    "otbench._jit", "otbench._build_info", "otbench.provenance", "otbench.outdir")),
    ("core", ("otbench.transport", "otbench.steplp", "otbench.steplp_kernels", "otbench.certify", "otbench.registry",
              "otbench.scenario", "otbench.contact_graph", "otbench.ergodic", "solvers")),
    ("engine", ("otbench.engine", "otbench.result", "otbench.io", "strategies")),
    ("analysis", ("otbench.bound", "otbench.compare", "otbench.experiments")),
    ("benches", ("otbench.bench", "otbench.sweep", "otbench.plotting")),
    ("interface", ("otbench.cli", "otbench.__main__", "otbench")),
)


def _sources() -> list[Path]:
    return sorted([*ROOT.glob("otbench/**/*.py"), *ROOT.glob("solvers/**/*.py"), *ROOT.glob("strategies/*.py")])


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_package(name: str) -> bool:
    return (ROOT / name.replace(".", "/") / "__init__.py").is_file()


def _is_module(name: str) -> bool:
    path = ROOT / name.replace(".", "/")
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def _layer(name: str) -> int | None:
    """The index in :data:`LAYERS` of the longest prefix naming ``name`` (None: not the project's module)."""
    best, best_len = None, -1
    for index, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            if (name == prefix or name.startswith(prefix + ".")) and len(prefix) > best_len:
                best, best_len = index, len(prefix)
    return best


def _imports(name: str, is_init: bool, text: str) -> list[tuple[int, str, str | None]]:
    """Every import of the module ``name`` with source ``text``, function-level ones included: (line, module
    imported from, name or None)."""
    package = name if is_init else name.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name, None) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, *([base] if base else [])])
            found += [(node.lineno, base, alias.name) for alias in node.names]
    return found


def _private_owner(target: str, name: str | None) -> str | None:
    """The package that owns the first private part of ``target`` (+ ``name``), or None if nothing private is named.

    A private module ``a.b._m`` is owned by ``a.b``; a private name ``_n`` of the module ``a.b.m`` by ``a.b`` (its
    package), and of the package ``a.b`` by ``a.b``. The owner's modules and its subpackages may use it."""
    parts = target.split(".")
    for i, part in enumerate(parts[1:], start=1):
        if part.startswith("_") and not part.startswith("__"):
            return ".".join(parts[:i])
    if name and name.startswith("_") and not name.startswith("__"):
        return target if _is_package(target) else target.rpartition(".")[0]
    return None


def _project_modules() -> list[tuple[str, str, bool, str]]:
    """(file, module name, is a package's __init__, source) of every module of the package and the plug-in folders."""
    return [(str(p.relative_to(ROOT)), _module_name(p), p.name == "__init__.py", p.read_text()) for p in _sources()]


def layer_violations(modules: list[tuple[str, str, bool, str]]) -> list[str]:
    """Each upward import and each import of another package's private name, as ``file:line  what``."""
    problems = []
    for file, importer, is_init, text in modules:
        own = _layer(importer)
        for line, target, name in _imports(importer, is_init, text):
            where = f"{file}:{line}"
            longer = f"{target}.{name}" if name else target
            full = longer if _is_module(longer) or any(longer in prefixes for _, prefixes in LAYERS) else target
            layer = _layer(full)
            if layer is None or own is None:
                continue
            if layer > own:
                problems.append(f"{where}  {importer} ({LAYERS[own][0]}) imports {full} ({LAYERS[layer][0]})")
            owner = _private_owner(target, name)
            if owner is not None and not (importer == owner or importer.startswith(owner + ".")):
                problems.append(f"{where}  {importer} imports {target}{'.' + name if name else ''}, private to {owner}")
    return list(dict.fromkeys(problems))  # (one line per edge: `from m import a, b` is one import of m)


def test_no_import_runs_up_a_layer_or_reaches_a_private_name():
    """Every module, solver and strategy imports only its own layer and those below, and no other package's private
    module or name (the list printed is what to fix)."""
    problems = layer_violations(_project_modules())
    assert not problems, f"{len(problems)} layer violations:\n" + "\n".join(problems)


def test_every_module_has_a_layer():
    """Each module of the package and of the plug-in folders is named by a layer, so a new subpackage cannot escape
    the check."""
    unplaced = [_module_name(p) for p in _sources() if _layer(_module_name(p)) is None]
    assert not unplaced, f"modules without a layer in LAYERS: {unplaced}"


@pytest.mark.parametrize("source, expected", [
    ("from otbench.cli.main import main\n", "imports otbench.cli.main (interface)"),
    ("from otbench.engine._kernels import load\n", "private to otbench.engine"),
    ("from otbench.bench.runner import _frame\n", "private to otbench.bench"),
])
def test_the_check_sees_an_upward_edge_and_a_private_name(source, expected):
    """A transport module that imports the CLI, an engine-private module or a bench-private name is reported."""
    problems = layer_violations([("otbench/transport/probe.py", "otbench.transport.probe", False, source)])
    assert any(expected in p for p in problems), problems


def test_the_check_allows_a_package_its_own_private_names():
    """An engine module importing the engine's private kernels and a bench module using otbench._checks are fine."""
    modules = [("otbench/engine/probe.py", "otbench.engine.probe", False, "from ._kernels import load\n"),
               ("otbench/bench/probe.py", "otbench.bench.probe", False, "from .._checks import check_int\n")]
    assert layer_violations(modules) == []


def test_the_check_sees_the_solver_kind_folders():
    """``solvers/step/*.py`` and ``solvers/transport/*.py`` are checked, named ``solvers.step.x`` and
    ``solvers.transport.x``, in the layer of the OT core."""
    names = {_module_name(p) for p in _sources()}
    assert {"solvers.step.greedy", "solvers.transport.emd", "solvers.transport._template"} <= names
    assert _layer("solvers.transport.emd") == _layer("solvers.step.greedy") == _layer("otbench.transport")
