"""``otbench bench transport``: the transport bench from the command line (hooked into :mod:`otbench.cli.bench`).

Form::

    otbench bench transport --out DIR [--quick] [--families LIST] [--solvers LIST] [--sizes LIST]
                  [--repeats R] [--time-limit S] [--cell-budget S] [--run-cap S] [--total-budget S]
                  [--warmup W] [--seed S] [--costs LIST] [--dotmark-dir DIR] [--dotmark-pairs K]
                  [--progress | --no-progress]

``--families`` names families of :data:`otbench.bench.transport.families.FAMILIES`;
``--solvers`` transport solvers (``otbench solvers``); ``--sizes`` is a
comma-separated list of ``GROUP=SIZE`` (groups ``inloop`` (step t), ``uniform``,
``gmm`` (n = m), ``dotmark`` (resolution r)) or plain ``SIZE`` (= both cloud
groups), e.g. ``--sizes 1000,10000,dotmark=32,inloop=1000``. A group not named
keeps its default sizes. ``--costs`` names costs (``euclidean``: W1,
``sqeuclidean``: W2²; default both, ``--quick`` Euclidean only). ``--dotmark-dir``
is DOTmark's data folder (``<Class>/data<RES>_<ID>.csv``): the real images join
as the family ``dotmark-files`` (group ``dotmark-files``: resolutions 32 ... 512),
``--dotmark-pairs`` standard pairs per class (default 1); every file it needs is
read and checked before anything runs.
"""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from ..errors import InputError

__all__ = ["add_arguments", "parse_sizes", "cmd_transport"]

_GROUPS = ("inloop", "uniform", "gmm", "dotmark", "dotmark-files")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The transport-only options of ``otbench bench`` (the shared ones are :mod:`otbench.cli.bench`'s)."""
    parser.add_argument("--families", help="transport: comma-separated problem families (default all)")
    parser.add_argument("--run-cap", type=float, metavar="S",
                        help="transport: an approximate solver's budgets stop growing past a run this long")
    parser.add_argument("--total-budget", type=float, metavar="S",
                        help="transport: no further solver cell starts after this many seconds")
    parser.add_argument("--costs", help="transport: comma-separated costs, euclidean (W1), sqeuclidean (W2²) "
                                        "(default both; --quick: euclidean)")
    parser.add_argument("--dotmark-dir", type=Path, metavar="DIR",
                        help="transport: DOTmark's data folder (<Class>/data<RES>_<ID>.csv): adds the dotmark-files "
                             "family")
    parser.add_argument("--dotmark-pairs", type=int, metavar="K",
                        help="transport: standard pairs per class and resolution of dotmark-files (1..45, default 1)")


def parse_sizes(text: str) -> dict[str, tuple[int, ...]]:
    """``--sizes`` of the transport bench as ``{group: sizes}``; ``ValueError`` naming ``--sizes`` otherwise."""
    out: dict[str, list[int]] = {}
    for tok in (t.strip().lower() for t in text.split(",")):
        if not tok:
            continue
        group, _, value = tok.rpartition("=")
        groups = [group] if group else ["uniform", "gmm"]
        if group and group not in _GROUPS:
            raise InputError(f"--sizes: unknown group {group!r} in {tok!r}; groups: {', '.join(_GROUPS)}")
        try:
            size = int(float(value)) if "e" in value else int(value)
        except ValueError:
            raise InputError(f"--sizes must be comma-separated GROUP=SIZE or SIZE values, e.g. 1000,dotmark=32; "
                             f"got {tok!r}") from None
        if size < 1:
            raise InputError(f"--sizes: every size must be >= 1, got {tok!r}")
        for g in groups:
            out.setdefault(g, []).append(size)
    if not out:
        raise InputError("--sizes must hold at least one size")
    return {g: tuple(v) for g, v in out.items()}


def _names(flag: str, text: str | None) -> list[str] | None:
    if text is None:
        return None
    names = [s.strip() for s in text.split(",") if s.strip()]
    if not names:
        raise InputError(f"{flag} must name at least one entry")
    return names


def _command(args: argparse.Namespace) -> str:
    words = ["otbench", "bench", "transport", "--out", str(args.out)]
    if args.quick:
        words.append("--quick")
    for flag in ("families", "solvers", "sizes", "repeats", "time_limit", "cell_budget", "run_cap", "total_budget",
                 "seed", "costs", "dotmark_dir", "dotmark_pairs"):
        v = getattr(args, flag, None)
        if v is not None:
            words += ["--" + flag.replace("_", "-"), f"{v:g}" if isinstance(v, float) else str(v)]
    if args.warmup != 1:
        words += ["--warmup", str(args.warmup)]
    return shlex.join(words)


def _options(args: argparse.Namespace) -> dict:
    from .._checks import check_float, check_int
    from ..bench.transport.axes import check_costs
    from ..bench.transport.bench import check_families, solver_infos

    opts: dict = {"quick": args.quick, "warmup": check_int("--warmup", args.warmup, low=0),
                  "progress": args.progress, "command": _command(args)}
    families = _names("--families", args.families)
    if families is not None:
        try:
            opts["families"] = check_families(families, args.dotmark_dir)
        except ValueError as exc:
            raise InputError(f"--families: {exc}") from None
    costs = _names("--costs", args.costs)
    if costs is not None:
        try:
            opts["costs"] = check_costs(costs)
        except ValueError as exc:
            raise InputError(f"--{exc}") from None
    if args.dotmark_dir is not None:
        opts["dotmark_dir"] = args.dotmark_dir
    if args.dotmark_pairs is not None:
        opts["dotmark_pairs"] = check_int("--dotmark-pairs", args.dotmark_pairs, low=1, high=45)
    solvers = _names("--solvers", args.solvers)
    if solvers is not None:
        try:
            solver_infos(solvers)
        except ValueError as exc:
            raise InputError(f"--{exc}") from None
        opts["solvers"] = solvers
    if args.sizes is not None:
        opts["sizes"] = parse_sizes(args.sizes)
    for flag, key in (("--time-limit", "time_limit"), ("--cell-budget", "cell_budget"), ("--run-cap", "run_cap"),
                      ("--total-budget", "total_budget")):
        v = getattr(args, key, None)
        if v is not None:
            opts[key] = check_float(flag, v, low=0.0, low_open=True)
    if args.repeats is not None:
        opts["repeats"] = check_int("--repeats", args.repeats, low=1)
    if args.seed is not None:
        opts["seed"] = check_int("--seed", args.seed, low=0)
    return opts


def cmd_transport(args: argparse.Namespace) -> int:
    """Run the transport bench into ``--out`` (default ``out/bench_transport``) and print the one-table answer."""
    from ..bench.transport.report import answer_table, fastest_markdown, run_and_write

    if args.dir is not None:
        raise InputError(f"unexpected argument {str(args.dir)!r}; the output folder is given with --out")
    args.out = Path("out/bench_transport") if args.out is None else args.out
    table, written = run_and_write(args.out, **_options(args))
    print(fastest_markdown(answer_table(table)))
    print(f"wrote {written['report']} (and {len(written) - 1} more files in {args.out})")
    return 0
