"""``otbench solvers [--json]``: every registered solver, grouped by the problem it solves."""

from __future__ import annotations

import argparse
import json

__all__ = ["register", "cmd_solvers"]

TITLES = {"step": "per-step LP solvers (otbench explore --solver)",
          "transport": "transport solvers (otbench wasserstein --solver)"}


def register(sub) -> None:
    """Add the ``solvers`` sub-command."""
    s = sub.add_parser("solvers", help="list the per-step and transport solvers and whether they are available")
    s.add_argument("--json", action="store_true", help="print a JSON list of objects instead of tables")


def cmd_solvers(args: argparse.Namespace) -> int:
    """Print the registry: a table per kind, or (``--json``) a list of objects."""
    from ..registry import list_solvers

    infos = list_solvers(problem=None)
    if getattr(args, "json", False):
        print(json.dumps([{"name": i.name, "problem": i.problem, "exact": i.exact, "available": i.available,
                           "version": i.version, "reason": i.reason, "description": i.description,
                           "parameters": {k: v if isinstance(v, (int, float, str, bool, type(None))) else repr(v)
                                          for k, v in i.parameters.items()},
                           "schema": i.schema, "costs": list(i.costs)} for i in infos]))
        return 0
    w = max([len(i.name) for i in infos] + [4])
    for kind, title in TITLES.items():
        rows = [i for i in infos if i.problem == kind]
        print(f"# {title}")
        costs = kind == "transport"
        print(f"{'name':<{w}}  {'available':<9}  {'version':<12}  {'exact':<5}  " + ("costs" + " " * 19 if costs else "")
              + "notes")
        for i in rows:
            note = i.description if i.available else i.reason
            print(f"{i.name:<{w}}  {'yes' if i.available else 'no':<9}  {i.version or '-':<12}  "
                  f"{'yes' if i.exact else 'no':<5}  " + (f"{','.join(i.costs) or '-':<24}" if costs else "")
                  + note)
        print()
    return 0
