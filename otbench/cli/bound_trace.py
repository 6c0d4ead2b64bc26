"""``otbench bound-trace``: Theorem 1 checked literally at every step of one run, per agent and for the team.

Writes ``trace.parquet`` (one row per series and step, columns
:data:`otbench.bound.trace.COLUMNS`), ``summary.json`` (per series: exact
solves, literal violations and the largest excess, tightness), ``figure.png``
and ``manifest.json`` into ``--out``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

__all__ = ["register", "cmd_bound_trace"]


def register(sub) -> None:
    """Add the ``bound-trace`` sub-command to ``otbench``'s sub-parsers."""
    from ..scenario import PRESETS
    from ..bound.trace import SERIES

    b = sub.add_parser(
        "bound-trace", help="the true W beside W_UB at every step of one run, per agent and for the team",
        description="Run one exploration and certify, at every step, the literal W of each agent (Assumption 1) "
                    "beside its W_UB, and the team's W beside the team bound; write trace.parquet, summary.json, "
                    "figure.png and manifest.json into --out.")
    b.add_argument("--preset", default="paper", choices=sorted(PRESETS), help="base scenario (default: paper)")
    b.add_argument("--config", type=Path, help="TOML scenario file (overrides the preset)")
    b.add_argument("--samples", type=Path, help="sample points from a CSV (x,y lines) or .npy file (N x 2); sets N")
    b.add_argument("--seed", type=int, help="seed of the sample draw (>= 0)")
    b.add_argument("--M", type=int, help="robot points (the energy budget)")
    b.add_argument("--N", type=int, help="number of sample points drawn")
    b.add_argument("--series", action="append", choices=SERIES,
                   help="which series to trace; repeat for several (default: all)")
    b.add_argument("--every", type=int, default=1, help="trace every k-th step of each series (default 1: all)")
    b.add_argument("--rtol", type=float, default=2e-3,
                   help="largest relative width of an agent's certified interval accepted without an exact solve "
                        "(in [0, 1), default 2e-3)")
    b.add_argument("--team-rtol", type=float, default=1e-2,
                   help="the same for the team's series (in [0, 1), default 1e-2)")
    b.add_argument("--solver", default="emd-shortlist",
                   help="exact transport solver for the undecided steps (default emd-shortlist)")
    b.add_argument("--out", type=Path, default=Path("out/bound-trace"), help="output folder (default out/bound-trace)")
    prog = b.add_mutually_exclusive_group()
    prog.add_argument("--progress", dest="progress", action="store_true", default=None,
                      help="force a progress bar on stderr (default: on a terminal)")
    prog.add_argument("--no-progress", dest="progress", action="store_false", help="no progress output")
    b.set_defaults(h=None, r_comm=None, comm=None, neighbours=None, motion=None, bound=None, starts=None,
                   n_agents=None)


def _check(args) -> None:
    from .._checks import check_int
    from ..bound.observer import check_exact_solver
    from ..bound.trace import check_rtol

    check_int("--every", args.every, low=1)
    check_rtol("--rtol", args.rtol)
    check_rtol("--team-rtol", args.team_rtol)
    check_exact_solver(args.solver, "--solver")


class _Bar:
    """A tqdm bar whose total is set once the run's row count is known."""

    def __init__(self, enabled: bool) -> None:
        self.enabled, self.bar = enabled, None

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc="steps certified", unit="step", file=sys.stderr)
        self.bar.update(done - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def cmd_bound_trace(args: argparse.Namespace) -> int:
    """Run ``otbench bound-trace`` (see the module docstring)."""
    from ..outdir import check_out_dir, write_run
    from ..plotting import plot_bound_trace, render_png
    from ..bound.trace import SERIES, bound_trace
    from ._scenario import scenario_from_args

    _check(args)
    sc, samples = scenario_from_args(args)
    check_out_dir(args.out)
    series = tuple(dict.fromkeys(args.series or SERIES))
    bar = _Bar(sys.stderr.isatty() if args.progress is None else args.progress)
    t0 = time.perf_counter()
    try:
        trace = bound_trace(sc, samples, series=series, solver=args.solver, rtol=args.rtol,
                            team_rtol=args.team_rtol, every=args.every, progress=bar)
    finally:
        bar.close()
    summary = {"scenario": {"preset": args.preset, "seed": sc.seed, "M": sc.M, "N": sc.N, "n_agents": sc.n_agents},
               "params": trace.params, "seconds": {**trace.seconds, "total": time.perf_counter() - t0},
               "series": trace.summary()}
    fig = plot_bound_trace(trace.frame, title=f"Theorem 1 at every step (seed {sc.seed})")
    writers = {"trace.parquet": lambda p: trace.frame.to_parquet(p, index=False),
               "summary.json": lambda p: Path(p).write_text(json.dumps(_finite(summary), indent=1) + "\n"),
               "figure.png": lambda p: render_png(fig, p)}
    write_run(args.out, writers, "bound-trace")
    _print_summary(summary)
    print(f"wrote {args.out / 'trace.parquet'}, {args.out / 'summary.json'}, {args.out / 'figure.png'}")
    return 0


def _finite(obj):
    """``obj`` with NaN and inf replaced by None (strict JSON)."""
    import math

    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _print_summary(summary) -> None:
    for key, s in summary["series"].items():
        line = (f"{key}: {s['steps']} steps, {s['solved']} exact solves, {s['refined']} quick re-solves, "
                f"ratio bound/W median "
                f"{s['ratio_median']:.4g} max {s['ratio_max']:.4g}")
        if key.endswith("literal"):
            line += (f", W_UB fails at {s['violations']} steps (largest certified excess W - W_UB: "
                     f"{s['max_excess']:.4g})" if s["violations"] else ", W_UB holds at every step")
        print(line)
    print(f"seconds: {', '.join(f'{k} {v:.1f}' for k, v in summary['seconds'].items())}")
