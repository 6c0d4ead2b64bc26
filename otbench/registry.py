"""The solver registry: the ``solvers/`` folder *is* the registry.

Solvers live by kind: ``solvers/step/<file>.py`` holds per-step solvers (the
per-step LP (7), subclasses of :class:`otbench.steplp.BaseSolver`) and
``solvers/transport/<file>.py`` transport solvers (W between two weighted point
sets, subclasses of :class:`otbench.transport.TransportSolver`). Every such file
not starting with ``_`` is loaded and its class ``Solver`` (or each class in its
list ``SOLVERS``, for one file serving several backends) is registered under its
``name``. No second list exists anywhere. A file in ``step/`` holding a
transport solver (or the reverse) is reported broken. Names are unique across
both kinds, and a solver's kind is read from its class (the attribute
``problem``: ``"step"`` or ``"transport"``), so a file directly in a searched
folder (a drop-in folder of ``OTBENCH_SOLVERS_PATH``) may hold either kind.

Where the folders are found (each searched with its ``step/`` and
``transport/`` subfolders):

1. the installed package ``otbench.solvers`` (``pip install .`` maps the
   top-level ``solvers/`` folder there, with ``otbench.solvers.step`` and
   ``otbench.solvers.transport``; an editable install maps it back to the
   checkout);
2. a checkout's ``solvers/`` beside ``otbench/`` when running from source;
3. every folder in the environment variable ``OTBENCH_SOLVERS_PATH``
   (``os.pathsep``-separated): drop a file there (or in its ``step/`` or
   ``transport/`` subfolder) to add a solver without touching the installation.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ._folders import folders, scan
from .errors import InputError
from .steplp import BaseSolver
from .transport.base import TransportSolver

__all__ = ["SolverInfo", "PROBLEMS", "solver_dirs", "list_solvers", "get_solver", "solver_class"]

#: The problem kinds a solver file can declare.
PROBLEMS = ("step", "transport")

#: The kind subfolders of a solver folder and the base class their solvers subclass.
KINDS: dict[str, type] = {"step": BaseSolver, "transport": TransportSolver}


@dataclass(frozen=True)
class SolverInfo:
    """What ``otbench solvers`` shows for one solver."""

    name: str
    available: bool
    version: str
    exact: bool
    tolerance: float
    description: str
    reason: str
    path: str
    parameters: dict[str, Any]
    problem: str = "step"
    #: ``{name: {"kind", "allowed", "doc"}}`` from the solver's :class:`~otbench.plugin.Param` schema.
    schema: dict[str, dict[str, str]] = field(default_factory=dict)
    #: The transport costs it takes (``TransportProblem.cost``); empty for a per-step solver.
    costs: tuple[str, ...] = ()


#: the checkout's solver folder (searched where the package ``otbench.solvers`` is not installed)
_SOURCE = Path(__file__).resolve().parents[1] / "solvers"


def solver_dirs() -> list[Path]:
    """The folders searched for solver files, in order."""
    return folders("otbench.solvers", _SOURCE, "OTBENCH_SOLVERS_PATH")


def _kind(cls: type) -> str:
    return "transport" if issubclass(cls, TransportSolver) else "step"


@functools.lru_cache(maxsize=None)
def _registry(dirs: tuple[Path, ...]) -> tuple[dict[str, tuple[type, Path]], dict[str, str]]:
    return scan(dirs, "_solver_files", (BaseSolver, TransportSolver), "Solver", "SOLVERS", kinds=KINDS)


def _current() -> tuple[dict[str, tuple[type, Path]], dict[str, str]]:
    return _registry(tuple(solver_dirs()))


def list_solvers(problem: str | None = "step") -> list[SolverInfo]:
    """Registered solvers with their availability (and files that failed to load).

    Parameters
    ----------
    problem : {"step", "transport", None}
        Which kind to list; ``None`` lists both. The default ``"step"`` keeps
        the callers that predate transport solvers unchanged. Files that failed
        to load are listed with every kind.
    """
    if problem is not None and problem not in PROBLEMS:
        raise InputError(f"problem must be one of {', '.join(PROBLEMS)} or None, got {problem!r}")
    found, broken = _current()
    infos = []
    for name, (cls, path) in sorted(found.items()):
        if problem is not None and _kind(cls) != problem:
            continue
        missing = cls.missing()
        infos.append(
            SolverInfo(
                name=name,
                available=not missing,
                version=cls.version() if not missing else "",
                exact=cls.exact,
                tolerance=cls.tolerance,
                description=cls.description,
                reason=f"missing module(s): {', '.join(missing)}" if missing else "",
                path=str(path),
                parameters=dict(cls.parameters),
                problem=_kind(cls),
                schema={k: {"kind": p.kind, "allowed": p.allowed(), "doc": p.doc} for k, p in cls.schema.items()},
                costs=tuple(getattr(cls, "costs", ())) if _kind(cls) == "transport" else (),
            )
        )
    for name, reason in sorted(broken.items()):
        infos.append(SolverInfo(name, False, "", False, float("nan"), "", reason, "", {}))
    return infos


def solver_class(name: str) -> type:
    """The class registered as ``name`` (either kind); ``ValueError`` if there is none or it is unavailable."""
    found, broken = _current()
    if name not in found:
        if name in broken:
            raise InputError(f"solver {name!r} is unavailable: {broken[name]}")
        raise InputError(f"unknown solver {name!r}; known solvers: {', '.join(sorted(found)) or 'none'}")
    cls = found[name][0]
    missing = cls.missing()
    if missing:
        raise InputError(f"solver {name!r} is unavailable: missing module(s) {', '.join(missing)}")
    return cls


def get_solver(name: str, **params: Any) -> BaseSolver | TransportSolver:
    """An instance of solver ``name`` (either kind) with ``params`` overriding its defaults."""
    return solver_class(name)(**params)
