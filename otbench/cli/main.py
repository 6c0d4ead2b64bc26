"""The ``otbench`` command line: a thin layer over the Python API.

Errors in what the user gave (a bad value, a missing file, an unknown or
unavailable solver, an output folder that cannot be written, a size outside
:data:`otbench._checks.RUN_LIMITS`: :class:`otbench.errors.InputError`) are printed
as one line ``otbench: error: ...`` and exit with code 2 before any work is done,
never a traceback (set ``OTBENCH_DEBUG=1`` to see one). Any other exception is a
bug: its traceback is printed with a line asking to report it, exit code 1. Options are never abbreviated (``--m`` is not
``--motion``). A run's files replace the previous run's in its folder
(:func:`otbench.outdir.write_run`); when a write fails, what was computed is
kept in a rescue folder the error names (exit code 2).

Exit codes: 0 done; 1 an internal error (a bug); 2 bad input, a run stopped
early, or an output that could not be written; 3 (``sweep``) some tasks failed
or timed out; 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from .. import __version__
from .bench import cmd_bench as _cmd_bench
from .bench import register as _register_bench
from .compare import cmd_compare as _cmd_compare
from .compare import register as _register_compare
from .sweep import cmd_sweep as _cmd_sweep
from .sweep import normalise_argv as _normalise_sweep_argv
from .solvers import cmd_solvers as _cmd_solvers
from .solvers import register as _register_solvers
from .sweep import register as _register_sweep
from .wasserstein import cmd_wasserstein as _cmd_wasserstein
from ._scenario import scenario_from_args
from .bound_trace import cmd_bound_trace as _cmd_bound_trace
from .bound_trace import register as _register_bound_trace
from .wasserstein import _param as _solver_param
from .wasserstein import register as _register_wasserstein
from . import warmup as _warmup

__all__ = ["main", "build_parser", "PROGRESS_SECONDS", "EXIT_USAGE", "EXIT_BUG"]

#: Exit code of a user error (bad input, a run stopped early, an output that could not be written).
EXIT_USAGE = 2
#: Exit code of an internal error: an exception that is not a user error (a bug; its traceback is printed).
EXIT_BUG = 1

from .._checks import PROGRESS_SECONDS
from .._checks import progress_seconds as _progress_seconds
from ..errors import InputError


class UsageError(Exception):
    """A problem with what the user asked for (exit code 2)."""


class _Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` that never abbreviates options and reports an error in one line."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        self.exit(EXIT_USAGE, f"otbench: error: {message} (see `{self.prog} --help`)\n")


def _r_comm(text: str) -> float:
    if text.strip().lower() in ("inf", "infinity"):
        return math.inf
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number >= 0 or 'inf' (contact everywhere), got {text!r}") from None
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"r_comm must be a number >= 0 or 'inf', got {text!r}")
    return value


def _snapshots(text: str) -> list[int]:
    try:
        steps = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be comma-separated steps, got {text!r}") from None
    if not steps or min(steps) < 0:
        raise argparse.ArgumentTypeError(f"must be comma-separated steps >= 0, got {text!r}")
    return steps


def _starts(text: str) -> tuple[tuple[float, float], ...]:
    try:
        pts = tuple(tuple(float(v) for v in pair.split(",")) for pair in text.split(";") if pair.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be X,Y pairs separated by ';' (e.g. '100,200;900,400'), "
                                         f"got {text!r}") from None
    if not pts or any(len(p) != 2 or not all(math.isfinite(v) for v in p) for p in pts):
        raise argparse.ArgumentTypeError(f"must be finite X,Y pairs separated by ';' (e.g. '100,200;900,400'), "
                                         f"got {text!r}")
    return pts


def _int_range(text: str) -> tuple[int, int]:
    try:
        parts = [int(v) for v in text.split("-")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer or a range LO-HI, got {text!r}") from None
    if len(parts) == 1:
        parts = parts * 2
    if len(parts) != 2 or parts[0] > parts[1] or parts[0] < 0:
        raise argparse.ArgumentTypeError(f"must be an integer or a range LO-HI with 0 <= LO <= HI, got {text!r}")
    return parts[0], parts[1]


def _w_ub_every(text: str) -> int | str:
    if text.strip().lower() == "auto":
        return "auto"
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be 'auto' or an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be 'auto' or an integer >= 1, got {text!r}")
    return value


def _size_pair(text: str) -> tuple[int, int]:
    try:
        n, m = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be NxM (e.g. 160x150) or 0x0 for none, got {text!r}") from None
    if n < 0 or m < 0 or (n == 0) != (m == 0):
        raise argparse.ArgumentTypeError(f"must be NxM with N, M >= 1 (or 0x0 for none), got {text!r}")
    return n, m


def _progress_flags(parser: argparse.ArgumentParser, what: str = "a progress bar") -> None:
    prog = parser.add_mutually_exclusive_group()
    prog.add_argument("--progress", dest="progress", action="store_true", default=None,
                      help=f"force {what} on stderr (default: on a terminal; elsewhere, for explore, "
                           f"a progress line every {PROGRESS_SECONDS:g} s)")
    prog.add_argument("--no-progress", dest="progress", action="store_false", help="no progress output")


def _add_explore(sub) -> None:
    from .._checks import RUN_LIMITS
    from ..scenario import MAX_H, PRESETS

    e = sub.add_parser(
        "explore", help="run Algorithm 1 and write summary, tables and figure",
        description="Run Algorithm 1 on a scenario and write summary.json, steps.parquet/.csv, contacts.csv, "
                    "the arrays, figure.png and manifest.json into --out (replacing an earlier run's files there). "
                    f"Sizes are limited to M, N <= {RUN_LIMITS['M']:,}, agents <= {RUN_LIMITS['n_agents']}, "
                    f"M x agents <= {RUN_LIMITS['agent_steps']:,}, N x agents <= {RUN_LIMITS['view_entries']:,}.",
    )
    e.add_argument("--preset", default="paper", choices=sorted(PRESETS), help="base scenario (default: paper)")
    e.add_argument("--config", type=Path, help="TOML scenario file (overrides the preset)")
    e.add_argument("--samples", type=Path, help="sample points from a CSV (x,y lines) or .npy file (N x 2); sets N")
    e.add_argument("--seed", type=int, help="seed of the sample draw (>= 0)")
    e.add_argument("--solver", default="greedy", help="per-step LP solver (see `otbench solvers`)")
    e.add_argument("--on-failure", choices=("stop", "greedy"), default="stop", help="when the solver fails")
    e.add_argument("--h", type=int, help=f"planning horizon h (1..{MAX_H})")
    e.add_argument("--M", type=int, help="robot points per agent: the energy budget, an upper bound on T")
    e.add_argument("--N", type=int, help="number of sample points drawn")
    e.add_argument("--n-agents", type=int, metavar="K", help="keep the first K starts of the scenario")
    e.add_argument("--starts", type=_starts, metavar="X,Y;X,Y...",
                   help="the agents' start positions, e.g. '1000,200;400,900' (one agent per pair)")
    e.add_argument("--r-comm", type=_r_comm, metavar="R",
                   help="communication range in domain units; 'inf' means contact everywhere")
    e.add_argument("--comm", choices=("relay", "pairwise", "off"), help="view exchange reading")
    e.add_argument("--neighbours", choices=("knn", "radius"), help="candidate selection reading")
    e.add_argument("--motion", choices=("clamped", "literal"), help="motion reading")
    e.add_argument("--bound", choices=("own", "component"), help="which agents W_UB sums over")
    e.add_argument("--planner", choices=("auto", "brute", "dp"), default="auto",
                   help="how the cheapest path is found (same answer; default auto: the faster)")
    e.add_argument("--path", choices=("auto", "indexed", "compiled", "reference"), default="auto",
                   help="speed path, the same run on each (default auto: the fastest whose kernels are compiled or "
                        "in numba's cache; while they are not, a small run takes the numpy reference rather than "
                        "spend seconds compiling them, until such runs have cost about as much; docs/architecture.md)")
    e.add_argument("--w-ub-every", type=_w_ub_every, default="auto",
                   help="compute W_UB every k-th step (default auto: every step up to N = 5000)")
    e.add_argument("--snapshots", type=_snapshots, metavar="T1,T2,...",
                   help="steps to draw, each 0..M, e.g. 0,600,800,1000 (steps beyond the run's T are "
                        "drawn at T, with a note)")
    e.add_argument("--agent", type=int, default=0, help="whose W_UB the figure shows (default 0, red)")
    e.add_argument("--no-figure", action="store_true", help="skip figure.png")
    e.add_argument("--out", type=Path, default=Path("out/paper"), help="output folder (default out/paper)")
    _progress_flags(e)


def _add_validate_bound(sub) -> None:
    v = sub.add_parser("validate-bound", help="check W_UB (Theorem 1) against the exact W on many instances",
                       description="Check Theorem 1's W_UB against the exact W on random small scenarios and the "
                                   "paper preset; write bound.parquet, bound.csv, plots, settings.json (every setting of the batch "
                                   "and the command line that re-runs it) and manifest.json into --out.")
    v.add_argument("--instances", type=int, default=200, help="random small scenarios (default 200)")
    v.add_argument("--agents", type=_int_range, default=(1, 4), help="agent counts, e.g. 1-4 or 1 (default 1-4)")
    v.add_argument("--size", type=_int_range, default=(10, 120), help="range of N and M (default 10-120)")
    v.add_argument("--definition", action="append", choices=("share", "trajectory", "team"),
                   help="reading of W^k(t); repeat for several (default share)")
    v.add_argument("--paper-size", type=_size_pair, action="append",
                   help="also the paper preset at N x M, e.g. 160x150 (the default); 0x0 for none")
    v.add_argument("--every", type=int, default=1, help="check every k-th step of each agent (default 1)")
    v.add_argument("--solver", default="exact",
                   help="exact transport solver of each W (see `otbench solvers`); default exact: dense emd up to 2e6 pairs (W1: "
                        "after the mass both sides hold at the same points is set aside), else emd-shortlist")
    v.add_argument("--param", type=_solver_param, action="append", default=[], metavar="KEY=VALUE",
                   help="parameter of --solver, e.g. max_iter=1000000 (repeatable)")
    v.add_argument("--first-seed", type=int, default=0, help="seed of the first random instance")
    v.add_argument("--plot", type=int, action="append", help="instance(s) to plot W and W_UB for (default 0)")
    v.add_argument("--out", type=Path, default=Path("out/bound"), help="output folder (default out/bound)")
    _progress_flags(v)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``otbench`` (sub-commands explore, solvers, validate-bound, sweep, bench).

    No option is abbreviated anywhere (``allow_abbrev=False`` in every parser).
    """
    p = _Parser(
        prog="otbench",
        description="Decentralized multi-robot exploration by optimal transport (Kabir & Lee 2020). "
                    "Exit codes: 0 done, 1 an internal error (a bug), 2 bad input or an output that could not be written, "
                    "3 a sweep with failed or timed-out tasks.",
    )
    p.add_argument("--version", action="version", version=f"otbench {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_explore(sub)
    _register_solvers(sub)
    _add_validate_bound(sub)
    _register_sweep(sub)
    _register_bench(sub)
    _register_wasserstein(sub)
    _register_bound_trace(sub)
    _register_compare(sub)
    _warmup.register(sub)
    return p


class _Progress:
    """Progress of a run: a bar on a terminal, a line every ``PROGRESS_SECONDS`` elsewhere, or nothing.

    The bar's total is the run's upper bound ``M``; when the run ends it is set to
    the run's ``T`` so that a finished run shows 100 %.
    """

    def __init__(self, M: int, setting: bool | None):
        self.M, self.step, self.bar, self.lines = M, 0, None, False
        self.every = _progress_seconds()
        self.t0 = self.last = time.monotonic()
        if setting or (setting is None and sys.stderr.isatty()):
            from tqdm.auto import tqdm

            self.bar = tqdm(total=M, desc="steps (at most M)", unit="step", file=sys.stderr)
        elif setting is None:
            self.lines = True

    def __call__(self, step: int) -> None:
        if self.bar is not None:
            self.bar.update(step - self.step)
        elif self.lines:
            now = time.monotonic()
            if now - self.last >= self.every:
                self.last = now
                print(f"otbench: step {step} of at most {self.M}, {now - self.t0:.0f} s", file=sys.stderr, flush=True)
        self.step = step

    def close(self, T: int | None) -> None:
        if self.bar is not None:
            if T is not None and T > 0:
                self.bar.total = T
                self.bar.set_description("steps")
                self.bar.n = T
                self.bar.refresh()
            self.bar.close()


def _figure_writer(result, snapshots, agent):
    from ..plotting import figure_paper, render_png

    fig = figure_paper(result, snapshots=snapshots, agent=agent)
    return lambda p: render_png(fig, p)


def _snapshot_note(snapshots, T: int) -> None:
    beyond = [s for s in snapshots or () if s > T]
    if beyond:
        print(f"otbench: note: --snapshots {','.join(map(str, beyond))} beyond the run's T = {T}; drawn at T",
              file=sys.stderr)


def _cmd_explore(args: argparse.Namespace) -> int:
    from .._checks import check_int
    from ..engine import explore
    from ..outdir import check_out_dir
    from ..registry import get_solver

    sc, samples = scenario_from_args(args)
    solver = get_solver(args.solver)
    check_int("--agent", args.agent, low=0, high=sc.n_agents - 1)
    if args.snapshots and max(args.snapshots) > sc.M:
        raise InputError(f"--snapshots must be steps in [0, {sc.M}] (M, the longest a run can take), "
                         f"got {max(args.snapshots)}")
    _progress_seconds()
    check_out_dir(args.out)
    bar = _Progress(sc.M, args.progress)
    result = None
    try:
        result = explore(sc, samples, solver=solver, on_failure=args.on_failure, planner=args.planner,
                         w_ub_every=args.w_ub_every, progress=bar, path=args.path)
    finally:
        bar.close(None if result is None else result.T)
    return _write_explore(args, result)


def _write_explore(args: argparse.Namespace, result) -> int:
    from ..io import result_writers
    from ..outdir import write_run

    compile_seconds = result.timings.get("compile_seconds")  # (the engine's, before its loop)
    writers = result_writers(result, {"compile_seconds": compile_seconds})
    if not args.no_figure and result.T > 0:
        _snapshot_note(args.snapshots, result.T)
        writers["figure.png"] = _figure_writer(result, args.snapshots, args.agent)
    written = write_run(args.out, writers, "explore")
    s = result.summary()
    compiled = "" if not compile_seconds else f" (+ {compile_seconds:.2f} s compiling or loading the kernels)"
    print(
        f"T = {s['T']} (bounds {s['bounds_on_T']['all_in_contact']}..{s['M']}), "
        f"steps per agent {s['steps_per_agent']}, "
        f"first contact t = {s['first_contact_t']}, final W_UB {[round(w, 4) for w in s['final_w_ub']]}, "
        f"{s['wall_seconds']:.3f} s{compiled}"
    )
    print(f"path {result.path}: {result.path_reason}")
    print(f"wrote {', '.join(sorted(written))} and manifest.json into {args.out}")
    if result.status != "completed":
        raise UsageError(f"run stopped early ({result.status}): {result.message}; partial results kept in {args.out}")
    return 0


#: Sane ranges of ``validate-bound`` (each instance solves an exact transport problem per checked step).
VALIDATE_LIMITS = {"instances": 100_000, "size": 5_000, "agents": 100}


def _check_validate_args(args: argparse.Namespace) -> tuple[list, tuple, list, dict]:
    from .._checks import check_int
    from ..bound.observer import check_solver

    lim = VALIDATE_LIMITS
    check_int("--instances", args.instances, low=0, high=lim["instances"])
    check_int("--every", args.every, low=1)
    check_int("--first-seed", args.first_seed, low=0, high=2**62)
    check_int("--agents", args.agents[0], low=1, high=lim["agents"])
    check_int("--agents", args.agents[1], low=1, high=lim["agents"])
    check_int("--size", args.size[0], low=1, high=lim["size"])
    check_int("--size", args.size[1], low=1, high=lim["size"])
    paper = [(160, 150)] if args.paper_size is None else [p for p in args.paper_size if p != (0, 0)]
    for n, m in paper:
        check_int("--paper-size N", n, low=1, high=lim["size"])
        check_int("--paper-size M", m, low=1, high=lim["size"])
    plots = args.plot if args.plot is not None else [0]
    n_inst = args.instances + len(paper)
    for i in plots:
        if n_inst:
            check_int("--plot", i, low=0, high=n_inst - 1)
    params = check_solver(args.solver, dict(args.param), "--solver")
    return paper, tuple(args.definition or ("share",)), [i for i in plots if i < n_inst], params


def _cmd_validate_bound(args: argparse.Namespace) -> int:
    from ..bound.validate import validate_bound_batch
    from ..outdir import check_out_dir

    paper, definitions, plots, params = _check_validate_args(args)
    every = _progress_seconds()
    check_out_dir(args.out)
    progress = sys.stderr.isatty() if args.progress is None else args.progress
    if args.progress is None and not progress:  # off a terminal: a line every PROGRESS_SECONDS
        clock = {"t0": time.monotonic(), "last": time.monotonic()}

        def progress(done: int, total: int) -> None:
            now = time.monotonic()
            if now - clock["last"] >= every:
                clock["last"] = now
                print(f"otbench: {done} of {total} checks done, {now - clock['t0']:.0f} s", file=sys.stderr,
                      flush=True)

    table, records = validate_bound_batch(
        args.instances, definitions=definitions, n_agents=args.agents, size=args.size, paper_sizes=paper,
        every=args.every, solver=args.solver, params=params, first_seed=args.first_seed, keep_records=plots,
        progress=progress,
    )
    return _write_validate(args.out, table, records, _validate_settings(args, paper, definitions, params))


def _validate_settings(args: argparse.Namespace, paper: list, definitions: tuple, params: dict) -> dict:
    """Every setting of a validate-bound batch, and the command line that re-runs it (``settings.json``)."""
    settings = {"instances": args.instances, "agents": list(args.agents), "size": list(args.size),
                "definitions": list(definitions), "paper_sizes": [list(p) for p in paper], "every": args.every,
                "solver": args.solver, "params": dict(params), "first_seed": args.first_seed}
    words = ["otbench", "validate-bound", "--instances", str(args.instances), "--agents", "%d-%d" % args.agents,
             "--size", "%d-%d" % args.size, *(w for d in definitions for w in ("--definition", d)),
             *(w for n, m in paper or [(0, 0)] for w in ("--paper-size", f"{n}x{m}")), "--every", str(args.every),
             "--solver", args.solver, *(w for k, v in params.items() for w in ("--param", f"{k}={v}")),
             "--first-seed", str(args.first_seed), "--out", "DIR"]
    return {"command": shlex.join(words), **settings}


def _write_validate(out: Path, table, records, settings: dict) -> int:
    from ..outdir import write_run
    from ..plotting import plot_bound_records, render_png

    writers = {"bound.parquet": lambda p: table.to_parquet(p, index=False),
               "bound.csv": lambda p: table.to_csv(p, index=False),
               "settings.json": lambda p: p.write_text(json.dumps(settings, indent=1) + "\n", encoding="utf-8")}
    for (inst, d), rec in records.items():
        fig = plot_bound_records(rec, title=f"instance {inst}, definition {d}")
        writers[f"bound_{inst}_{d}.png"] = lambda p, f=fig: render_png(f, p)
    try:
        write_run(out, writers, "validate-bound")
    finally:
        if "matplotlib.pyplot" in sys.modules:  # the bound plots are pyplot figures
            sys.modules["matplotlib.pyplot"].close("all")
    from ..bound.validate import bound_summary

    g = bound_summary(table)
    print(g.drop(columns="what_a_zero_shows").to_string())
    for d, meaning in g["what_a_zero_shows"].items():
        print(f"{d}: {g.at[d, 'violations']} violations ({meaning})")
    print("median_of_instance_medians: the median over instances of each instance's median W_UB / W")
    print(f"wrote {out / 'bound.parquet'}, {out / 'bound.csv'}, {len(records)} plot(s), {out / 'settings.json'} and "
          f"{out / 'manifest.json'}")
    return 0


COMMANDS = {
    "explore": _cmd_explore,
    "solvers": _cmd_solvers,
    "validate-bound": _cmd_validate_bound,
    "sweep": _cmd_sweep,
    "bench": _cmd_bench,
    "wasserstein": _cmd_wasserstein,
    "bound-trace": _cmd_bound_trace,
    "compare": _cmd_compare,
    "warmup": _warmup.cmd_warmup,
}


def _error_exit(exc: BaseException) -> int:
    if os.environ.get("OTBENCH_DEBUG"):
        raise exc
    print(f"otbench: error: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}", file=sys.stderr)
    return EXIT_USAGE


#: The cyclic garbage collector's thresholds while a command runs. A command allocates about a million
#: objects that stay alive (numba's and matplotlib's modules, the figure), and Python's default (700, 10, 10)
#: traverses them again and again: measured with gc.callbacks on `otbench explore` (paper preset, warm),
#: 421 collections took 0.66-0.88 s of a 5.5 s run on a busy core, against 14 collections and 0.26-0.35 s
#: with these. Cyclic garbage is still collected (every 20,000 net allocations); restored on return.
GC_THRESHOLD = (20_000, 50, 100)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``otbench`` command; returns the exit code (see the module docstring)."""
    import gc

    saved = gc.get_threshold()
    gc.set_threshold(*GC_THRESHOLD)
    try:
        return _main(argv)
    finally:
        gc.set_threshold(*saved)


def _main(argv: Sequence[str] | None) -> int:
    from ..outdir import OutputError

    parser = build_parser()
    try:
        argv = _normalise_sweep_argv(list(sys.argv[1:] if argv is None else argv))
    except ValueError as exc:
        return _error_exit(exc)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a parse error (already printed)
        return int(exc.code or 0) if not isinstance(exc.code, str) else EXIT_USAGE
    try:
        return COMMANDS[args.command](args)
    except (UsageError, OutputError, InputError) as exc:
        return _error_exit(exc)
    except OSError as exc:  # a file that vanished or could not be read while the command ran
        return _error_exit(OSError(f"{exc.strerror or exc}: {exc.filename!r}" if exc.filename else str(exc)))
    except KeyboardInterrupt:
        print("otbench: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - anything else is a bug, and says so
        return _bug_exit(exc)


def _bug_exit(exc: BaseException) -> int:
    """Print the traceback of an unexpected exception and a line saying it is a bug; exit code 1."""
    import platform
    import traceback

    if os.environ.get("OTBENCH_DEBUG"):
        raise exc
    traceback.print_exception(exc, file=sys.stderr)
    print(f"otbench: internal error ({type(exc).__name__}): this is a bug in otbench or a library it calls, not "
          f"a problem with your input; please report it with the command and the traceback above (otbench "
          f"{__version__}, Python {platform.python_version()})", file=sys.stderr)
    return EXIT_BUG


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
