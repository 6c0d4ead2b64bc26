"""The ``otbench sweep`` sub-command: run, inspect and summarise sweeps (see :mod:`otbench.sweep`).

Forms::

    otbench sweep FILE.toml --out DIR [--scheduler ADDR] [--workers N] [--task-timeout S] [--retry-failed]
    otbench sweep status DIR        (or: otbench sweep --status DIR)
    otbench sweep summarize DIR
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["register", "cmd_sweep"]


def register(subparsers) -> None:
    """Add the ``sweep`` sub-command to ``subparsers`` (of :func:`otbench.cli.build_parser`).

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``otbench`` sub-command group.
    """
    s = subparsers.add_parser(
        "sweep", help="run a grid of tasks from a TOML file on Dask (resumable); `sweep status|summarize DIR`",
        description="Run the sweep FILE.toml into DIR (re-running resumes), or `status DIR` / `summarize DIR`.",
    )
    s.add_argument("target", nargs="?", metavar="FILE.toml|status|summarize", help="sweep file, or an action")
    s.add_argument("dir", nargs="?", type=Path, metavar="DIR", help="sweep folder (for status / summarize)")
    s.add_argument("--out", type=Path, help="output folder of the sweep (required to run one)")
    s.add_argument("--status", type=Path, metavar="DIR", help="report done/failed/timeout/pending counts of DIR")
    s.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. tcp://HOST:8786")
    s.add_argument("--workers", type=int, help="worker processes of the local cluster (default: the cores)")
    s.add_argument("--task-timeout", type=float, metavar="S", help="seconds per task before it is recorded timeout")
    s.add_argument("--retry-failed", action="store_true", help="also redo tasks recorded failed or timeout")
    prog = s.add_mutually_exclusive_group()
    prog.add_argument("--progress", dest="progress", action="store_true", default=None, help="force a progress bar")
    prog.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")


def _print_status(out: Path) -> int:
    from .sweep import sweep_status

    c = sweep_status(out)
    print(f"{out}: {c['total']} tasks: {c['done']} done, {c['failed']} failed, {c['timeout']} timeout, "
          f"{c['pending']} pending")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    """Handle ``otbench sweep``; returns the exit code (user errors raise ``ValueError``)."""
    from .sweep import run_sweep, summarize_sweep

    if args.status is not None:
        if args.target is not None:
            raise ValueError("--status DIR takes no other argument")
        return _print_status(args.status)
    if args.target in ("status", "summarize"):
        if args.dir is None:
            raise ValueError(f"sweep {args.target} needs the sweep folder: otbench sweep {args.target} DIR")
        if args.target == "status":
            return _print_status(args.dir)
        written = summarize_sweep(args.dir)
        print(Path(written["summary"]).read_text(encoding="utf-8"), end="")
        print(f"wrote {', '.join(str(p) for p in written.values())}")
        return 0
    if args.target is None:
        raise ValueError("sweep needs FILE.toml --out DIR, or status DIR, or summarize DIR")
    if args.dir is not None:
        raise ValueError(f"unexpected argument {str(args.dir)!r}; the output folder is given with --out")
    if args.out is None:
        raise ValueError("sweep FILE.toml needs --out DIR")
    counts = run_sweep(
        args.target, args.out, scheduler=args.scheduler, workers=args.workers, task_timeout=args.task_timeout,
        retry=args.retry_failed, progress=args.progress, log=lambda m: print(m, flush=True),
    )
    print(f"{args.out}: {counts['total']} tasks: {counts['done']} done, {counts['failed']} failed, "
          f"{counts['timeout']} timeout, {counts['pending']} pending", flush=True)
    return 0


if __name__ == "__main__":  # pragma: no cover
    from .cli import main

    sys.exit(main(["sweep", *sys.argv[1:]]))
