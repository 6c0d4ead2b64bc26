"""The ``otbench bench`` sub-command: solver timing reports (see :mod:`otbench.bench`).

Forms::

    otbench bench steplp|exact|explore|all --out DIR [--quick] [--repeats R] [--sizes LIST] [--solvers LIST]
                  [--time-limit S] [--cell-budget S] [--warmup W] [--seed S] [--progress | --no-progress]
    otbench bench report DIR        (rebuild DIR/report.md and the plots from the table(s) in DIR)
    otbench bench transport --out DIR [--quick] [--families LIST] [--solvers LIST] [--sizes LIST] ...
                                    (transport solvers: accuracy against time; see otbench.cli.bench_transport)

``--sizes`` is a comma-separated list: ``N`` values for ``steplp`` (``100,1000,10000``),
``N`` (points a side, ``n = m``) for ``exact`` (``1000,3300``), ``N`` or
``NxM`` for ``explore`` (``1600,6400x3000``). ``--solvers`` names registered
solvers (``otbench solvers``), for ``exact`` exact transport solvers. ``exact``
is a preset of the transport bench (:mod:`otbench.bench.transport.presets`):
the exact transport solvers on uniform clouds, written as a transport report.
``all`` runs ``steplp`` and ``explore``; with ``all``, ``--sizes`` and
``--solvers`` are refused (each bench has its own).
"""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from ..errors import InputError

__all__ = ["register", "cmd_bench", "parse_sizes"]

_TARGETS = ("steplp", "exact", "explore", "all", "report", "transport")


#: Each bench sub-command: (one-line help, description, what --sizes takes).
_VERBS = {
    "steplp": ("time the per-step LP solvers (eq. 7) on random step problems",
               "Time every available per-step LP solver (or --solvers) on random instances of the step LP (eq. 7) "
               "of growing size N, check every answer against the exact greedy optimum (Proposition 1), and write "
               "a tidy table (parquet + CSV), report.md and log-log plots of time against N with fitted slopes. "
               "--quick (the CI size) took 66 s here (results/cli_verbs.txt).",
               "comma-separated N values (sample points of one step problem), e.g. 100,1000,10000"),
    "exact": ("time the exact transport solvers on uniform clouds (a preset of bench transport)",
              "Time every exact transport solver (emd, emd-shortlist, highs-ot, clarabel-ot, assignment, or "
              "--solvers) on two uniform clouds of N points each in the paper's 1500 x 1800 domain, at growing N, "
              "and write the transport bench's table, report.md, report.html and plots: `otbench bench transport` "
              "with the uniform family and the exact solvers only.",
              "comma-separated N values (points a side, n = m), e.g. 1000,3300"),
    "explore": ("time whole explorations (Algorithm 1) against N and M",
                "Time whole runs of Algorithm 1 on the paper's map at growing N (samples) and M (robot points per "
                "agent) and write the table, report.md and plots of the seconds per agent-step.",
                "comma-separated N or NxM values (samples, or samples x robot points per agent), e.g. 1600,6400x3000"),
    "all": ("steplp and explore in one report",
            "Run the steplp and explore benches with their default sizes and solvers into one --out folder "
            "(--sizes and --solvers belong to one bench and are refused here; the exact solvers have "
            "`otbench bench exact`).", None),
    "transport": ("accuracy against time of every transport solver on instance families",
                  "Run every available transport solver (or --solvers) on the instance families (--families: "
                  "uniform and GMM clouds, DOTmark-style images, in-loop measures of a run; DOTmark's own files with "
                  "--dotmark-dir), for each cost of --costs, each answer certified, "
                  "and write transport.parquet, report.md, report.html and plots (error against time, performance "
                  "profiles, time against size). --quick took 179 s on a busy machine (results/cli_verbs.txt).",
                  "comma-separated SIZE or GROUP=SIZE values, GROUP one of uniform, gmm (points a side), dotmark "
                  "(image side), dotmark-files (DOTmark resolution, with --dotmark-dir), inloop (robot points of "
                  "the run); a bare SIZE sets uniform and gmm; e.g. "
                  "1000,dotmark=32,inloop=1000"),
    "report": ("rebuild DIR/report.md and the plots from the table(s) in DIR",
               "Rebuild report.md and the plots of a bench folder (steplp, exact, explore or transport) from the "
               "table(s) it holds, without running anything.", None),
}


def register(subparsers) -> None:
    """Add the ``bench`` sub-command and its sub-commands to ``subparsers`` (of :func:`otbench.cli.build_parser`).

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``otbench`` sub-command group.
    """
    b = subparsers.add_parser(
        "bench", help="solver timing and accuracy reports: steplp | exact | explore | all | transport | report",
        description="Solver timing and accuracy reports, one sub-command each (`otbench bench SUB --help`).",
    )
    verbs = b.add_subparsers(dest="target", metavar="steplp|exact|explore|all|transport|report", required=True,
                             parser_class=type(b))
    for name, (short, long, sizes) in _VERBS.items():
        v = verbs.add_parser(name, help=short, description=long)
        if name == "report":
            v.add_argument("dir", nargs="?", type=Path, metavar="DIR", help="the folder of a bench's table(s)")
            v.set_defaults(out=None)
            continue
        v.set_defaults(dir=None)
        _add_common(v, sizes)
        if name == "transport":
            from .bench_transport import add_arguments as _transport_arguments

            _transport_arguments(v)


def _add_common(v, sizes: str | None) -> None:
    """The options every bench sub-command but ``report`` takes."""
    v.add_argument("--out", type=Path, help="output folder (default out/bench, transport: out/bench_transport, "
                                            "exact: out/bench_exact)")
    v.add_argument("--quick", action="store_true", help="the small version (for CI): few sizes, repeats, short limits")
    v.add_argument("--repeats", type=int, help="timed calls per instance (default: 5 steplp, 3 exact, 3 explore)")
    v.add_argument("--sizes", help=sizes or "refused here: each bench has its own sizes")
    v.add_argument("--solvers", help="comma-separated solver names (`otbench solvers`; exact: exact transport "
                                     "solvers)")
    v.add_argument("--time-limit", type=float, metavar="S", help="seconds one call (or run) may take")
    v.add_argument("--cell-budget", type=float, metavar="S", help="seconds one solver at one size may take")
    v.add_argument("--warmup", type=int, default=1, help="untimed calls per solver and size first (default 1)")
    v.add_argument("--seed", type=int, help="seed of the random instances (explore: of the sample draw)")
    prog = v.add_mutually_exclusive_group()
    prog.add_argument("--progress", dest="progress", action="store_true", default=None, help="force progress bars")
    prog.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bars")


def parse_sizes(bench: str, text: str) -> list:
    """``--sizes`` text as the sizes of ``bench``: ints (steplp, exact: ``n = m``) or pairs (explore: ``(N, M)``).

    Raises ``ValueError`` naming ``--sizes`` and the expected form.
    """
    form = {"steplp": "N values, e.g. 100,1000,10000", "exact": "N values (n = m points a side), e.g. 1000,3300",
            "explore": "N or NxM values, e.g. 1600,6400x3000"}[bench]
    out = []
    for tok in (t.strip().lower().replace("_", "") for t in text.split(",")):
        if not tok:
            continue
        try:
            parts = [int(float(p)) if "e" in p else int(p) for p in tok.split("x")]
        except ValueError:
            raise InputError(f"--sizes must be comma-separated {form}; got {tok!r}") from None
        if len(parts) > 2 or (bench in ("steplp", "exact") and len(parts) != 1):
            raise InputError(f"--sizes must be comma-separated {form}; got {tok!r}")
        if any(p < 1 for p in parts):
            raise InputError(f"--sizes: every size must be >= 1, got {tok!r}")
        if bench in ("steplp", "exact"):
            out.append(parts[0])
        elif len(parts) == 1:
            out.append((parts[0], 3000))
        else:
            out.append(tuple(parts))
    if not out:
        raise InputError(f"--sizes must hold at least one size ({form})")
    return out


def _command(args: argparse.Namespace) -> str:
    words = ["otbench", "bench", args.target, "--out", str(args.out)]
    if args.quick:
        words.append("--quick")
    for flag, v in (("--repeats", args.repeats), ("--sizes", args.sizes), ("--solvers", args.solvers),
                    ("--time-limit", args.time_limit), ("--cell-budget", args.cell_budget), ("--seed", args.seed)):
        if v is not None:
            words += [flag, f"{v:g}" if isinstance(v, float) else str(v)]
    if args.warmup != 1:
        words += ["--warmup", str(args.warmup)]
    return shlex.join(words)


def _options(args: argparse.Namespace, bench: str | None) -> dict:
    from .._checks import check_float, check_int

    opts: dict = {"quick": args.quick, "warmup": check_int("--warmup", args.warmup, low=0),
                  "progress": args.progress, "command": _command(args)}
    if args.repeats is not None:
        opts["repeats"] = check_int("--repeats", args.repeats, low=1)
    if args.time_limit is not None:
        opts["time_limit"] = check_float("--time-limit", args.time_limit, low=0.0, low_open=True)
    if args.cell_budget is not None:
        opts["cell_budget"] = check_float("--cell-budget", args.cell_budget, low=0.0, low_open=True)
    if args.seed is not None:
        opts["seed"] = check_int("--seed", args.seed, low=0)
    if bench is None:
        if args.sizes is not None or args.solvers is not None:
            raise InputError("--sizes and --solvers apply to one bench (steplp or explore), not to all")
        return opts
    if args.sizes is not None:
        opts["sizes"] = parse_sizes(bench, args.sizes)
    if args.solvers is not None:
        names = [s.strip() for s in args.solvers.split(",") if s.strip()]
        if not names:
            raise InputError("--solvers must name at least one solver")
        _check_solver_names(bench, names)
        opts["solvers"] = names
    return opts


def _check_solver_names(bench: str, names: list[str]) -> None:
    if bench == "exact":
        from ..bench.transport.presets import exact_solvers

        known = exact_solvers()
    else:
        from ..registry import list_solvers

        known = tuple(i.name for i in list_solvers())
    unknown = [n for n in names if n not in known]
    if unknown:
        raise InputError(f"--solvers: unknown {'exact transport solver' if bench == 'exact' else 'solver'}(s) "
                         f"{', '.join(map(repr, unknown))}; known: {', '.join(sorted(known))}")


def _headline(tables) -> str:
    from ..bench.markdown import pivot_markdown, slopes_markdown

    parts = []
    for b, t in tables.items():
        parts += [f"{b}: median time per call" if b != "explore" else f"{b}: median wall per run",
                  pivot_markdown(t, b), "", f"{b}: fitted slopes",
                  slopes_markdown(t, "seconds_per_agent_step" if b == "explore" else "seconds"), ""]
    return "\n".join(parts)


def cmd_bench(args: argparse.Namespace) -> int:
    """Handle ``otbench bench``; returns the exit code (user errors raise ``ValueError``)."""
    from ..bench.report import run_all, run_and_write, write_report

    if args.target not in _TARGETS:
        raise InputError(f"bench target must be one of {', '.join(_TARGETS)}; got {args.target!r}")
    if args.target == "transport":
        from .bench_transport import cmd_transport

        return cmd_transport(args)
    if args.target == "exact":
        return _cmd_exact(args)
    if args.target == "report":
        folder = args.dir or args.out
        if folder is None:
            raise InputError("bench report needs the folder of a bench table: otbench bench report DIR")
        if (Path(folder) / "transport.parquet").is_file():  # the transport bench's folder
            from ..bench.transport.report import write_report as _transport_report

            written = _transport_report(folder)
            print(f"wrote {', '.join(str(p) for p in written.values())}")
            return 0
        written = write_report(folder)
        print(f"wrote {', '.join(str(p) for p in written.values())}")
        return 0
    if args.dir is not None:
        raise InputError(f"unexpected argument {str(args.dir)!r}; the output folder is given with --out")
    if args.out is None:
        args.out = Path("out/bench")
    if args.target == "all":
        tables, written = run_all(args.out, **_options(args, None))
    else:
        table, written = run_and_write(args.target, args.out, **_options(args, args.target))
        tables = {args.target: table}
    print(_headline(tables))
    print(f"wrote {written['report']} (and {len(written) - 1} more files in {args.out})")
    return 0



def _cmd_exact(args: argparse.Namespace) -> int:
    """``otbench bench exact``: the exact preset of the transport bench into ``--out`` (default ``out/bench_exact``)."""
    from ..bench.transport.presets import run_exact
    from ..bench.transport.report import answer_table, fastest_markdown

    if args.dir is not None:
        raise InputError(f"unexpected argument {str(args.dir)!r}; the output folder is given with --out")
    if args.out is None:
        args.out = Path("out/bench_exact")
    table, written = run_exact(args.out, **_options(args, "exact"))
    print(fastest_markdown(answer_table(table)))
    print(f"wrote {written['report']} (and {len(written) - 1} more files in {args.out})")
    return 0
