"""The ``otbench sweep`` sub-command: run, inspect and summarise sweeps (see :mod:`otbench.sweep`).

Forms::

    otbench sweep [run] FILE.toml --out DIR [--scheduler ADDR] [--workers N] [--task-timeout S]
                  [--max-tasks N] [--retry-failed] [--progress | --no-progress]
    otbench sweep status DIR
    otbench sweep summarize DIR

Exit codes: 0 every task done; 2 a user error (bad file or option, a grid over
the task limit, an output folder that cannot be written, a folder in use by
another sweep); 3 some tasks recorded failed or timed out (the counts are
printed; ``--retry-failed`` redoes them).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import InputError

__all__ = ["register", "cmd_sweep", "normalise_argv", "ACTIONS"]

#: The actions of ``otbench sweep``; a first argument that is none of them means ``run``.
ACTIONS = ("run", "status", "summarize")

_EXIT_CODES = ("exit codes: 0 every task done; 2 bad input, a grid over the task limit, an output folder that "
               "cannot be written, or a folder in use by another sweep; 3 some tasks failed or timed out")


def normalise_argv(argv: list[str]) -> list[str]:
    """``otbench sweep FILE.toml ...`` is ``otbench sweep run FILE.toml ...``: insert ``run`` where it is implied.

    Raises ``ValueError`` for the retired ``otbench sweep --status DIR`` (use ``sweep status DIR``).
    """
    if argv[:1] == ["sweep"] and any(a == "--status" or a.startswith("--status=") for a in argv[1:]):
        raise InputError("`otbench sweep --status DIR` is gone; use `otbench sweep status DIR`")
    if argv and argv[0] == "sweep" and (len(argv) == 1 or argv[1] not in (*ACTIONS, "-h", "--help")):
        return ["sweep", "run", *argv[1:]]
    return argv


def register(subparsers) -> None:
    """Add the ``sweep`` sub-command (actions run, status, summarize) to ``subparsers``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``otbench`` sub-command group.
    """
    from ..sweep import DEFAULT_MAX_TASKS

    s = subparsers.add_parser(
        "sweep", help="run a grid of tasks from a TOML file on Dask (resumable); `sweep status|summarize DIR`",
        description="Run the sweep FILE.toml into DIR (`otbench sweep FILE.toml --out DIR`; re-running resumes), "
                    "or report on one (`sweep status DIR`, `sweep summarize DIR`). " + _EXIT_CODES + ".",
    )
    acts = s.add_subparsers(dest="action", required=True, metavar="ACTION")
    r = acts.add_parser("run", help="run or resume FILE.toml into --out DIR (the default action)",
                        description="Run or resume the sweep FILE.toml into --out DIR on Dask. " + _EXIT_CODES + ".")
    r.add_argument("target", metavar="FILE.toml", type=Path, help="the sweep file (format: otbench/sweep/__init__.py)")
    r.add_argument("--out", type=Path, required=True, help="output folder of the sweep (locked while it runs)")
    r.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. tcp://HOST:8786")
    r.add_argument("--workers", type=int, help="worker processes of the local cluster (default: the cores)")
    r.add_argument("--task-timeout", type=float, metavar="S", help="seconds per task before it is recorded timeout")
    r.add_argument("--max-tasks", type=int, metavar="N",
                   help="refuse a grid of more than N tasks "
                        f"(default: the file's max_tasks, else {DEFAULT_MAX_TASKS:,})")
    r.add_argument("--retry-failed", action="store_true", help="also redo tasks recorded failed or timeout")
    prog = r.add_mutually_exclusive_group()
    prog.add_argument("--progress", dest="progress", action="store_true", default=None,
                      help="force a progress bar on stderr (default: on a terminal)")
    prog.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    st = acts.add_parser("status", help="count the tasks of DIR: done / failed / timeout / pending",
                         description="Count the tasks of the sweep in DIR by status (done, failed, timeout, "
                                     "pending). Exit code 0, or 2 when DIR holds no sweep.")
    st.add_argument("dir", type=Path, metavar="DIR", help="sweep folder")
    su = acts.add_parser("summarize", help="write DIR/results.parquet, results.csv and summary.md",
                         description="Gather the records of the sweep in DIR (records.parquet) into results.parquet, results.csv "
                                     "and summary.md (one row per configuration), and print the summary.")
    su.add_argument("dir", type=Path, metavar="DIR", help="sweep folder")


def _counts_line(out: Path, c: dict) -> str:
    return (f"{out}: {c['total']} tasks: {c['done']} done, {c['failed']} failed, {c['timeout']} timeout, "
            f"{c['pending']} pending")


def cmd_sweep(args: argparse.Namespace) -> int:
    """Handle ``otbench sweep``; returns the exit code (user errors raise ``ValueError``)."""
    from ..sweep import EXIT_DONE, EXIT_TASKS_FAILED, run_sweep, summarize_sweep, sweep_status

    if args.action == "status":
        print(_counts_line(args.dir, sweep_status(args.dir)))
        return EXIT_DONE
    if args.action == "summarize":
        written = summarize_sweep(args.dir)
        print(Path(written["summary"]).read_text(encoding="utf-8"), end="")
        print(f"wrote {', '.join(str(p) for p in written.values())}")
        return EXIT_DONE
    counts = run_sweep(
        args.target, args.out, scheduler=args.scheduler, workers=args.workers, task_timeout=args.task_timeout,
        retry=args.retry_failed, progress=args.progress, log=lambda m: print(m, flush=True),
        max_tasks=args.max_tasks,
    )
    print(_counts_line(args.out, counts), flush=True)
    if counts["failed"] or counts["timeout"] or counts["pending"]:
        print(f"otbench: {counts['failed']} task(s) failed, {counts['timeout']} timed out, {counts['pending']} "
              f"pending (exit code {EXIT_TASKS_FAILED}); their errors are in {args.out / 'tasks'}, "
              "`--retry-failed` redoes them", file=sys.stderr)
        return EXIT_TASKS_FAILED
    return EXIT_DONE

