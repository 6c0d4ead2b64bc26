"""``otbench warmup``: compile the engine's kernels once (:func:`otbench.warmup`), with a progress line."""

from __future__ import annotations

import argparse

__all__ = ["register", "cmd_warmup"]


def register(sub) -> None:
    """Add the ``warmup`` sub-command."""
    sub.add_parser("warmup", help="compile the engine's kernels once, so that path=auto uses them (tens of seconds)",
                   description="Compile (or load) the numba kernels of the default choices into numba's on-disk "
                               "cache. Until then `otbench explore --path auto` runs small runs on numpy; after, "
                               "on the compiled paths. Prints one line per path and the seconds it took.")


def cmd_warmup(args: argparse.Namespace) -> int:
    """Compile the kernels; exit 0 (also where numba is not available: nothing to do, said so)."""
    from ..engine.warmup import warmup

    warmup()
    return 0
