"""``otbench compare``: every strategy on the same maps, measured by the same metrics.

Writes into ``--out``: ``curves.parquet`` (one row per strategy, seed and grid
step: ``w`` — the team's exact W1 — ``ergodic``, ``coverage``, ``w_agent<k>``),
``runs.parquet`` (one row per strategy and seed: the summary metrics and the
computation time), ``trajectories.parquet`` (every agent-step of every run),
``summary.csv`` (mean and 95 % CI per strategy), ``w_curves.png`` and
``report.md``. Bad input (an unknown strategy, a bad seed range, a size out of
range, an output folder that cannot be written) is one line and exit code 2,
before any run.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from ..errors import InputError

__all__ = ["register", "cmd_compare", "parse_seeds"]


def parse_seeds(text: str) -> list[int]:
    """``"LO-HI"`` (inclusive) or one seed ``"S"``: the list of seeds, each an integer >= 0."""
    lo, sep, hi = text.strip().partition("-")
    try:
        a = int(lo)
        b = int(hi) if sep else a
    except ValueError:
        raise InputError(f"--seeds must be LO-HI or one seed (integers >= 0), got {text!r}") from None
    if a < 0 or b < a:
        raise InputError(f"--seeds must be LO-HI with 0 <= LO <= HI, got {text!r}")
    if b - a >= 10_000:
        raise InputError(f"--seeds: at most 10000 seeds, got {b - a + 1}")
    return list(range(a, b + 1))


def _strategy_names() -> str:
    """The strategies in the strategies/ folders, comma-separated: their literal ``name = "..."`` read from the
    files without importing them (building the parser stays cheap for every command)."""
    import re

    from ..engine.strategy import strategy_dirs

    names = set()
    for folder in strategy_dirs():
        for path in sorted(folder.glob("[!_]*.py")):
            names.update(re.findall(r'^\s+name\s*=\s*"([^"]+)"', path.read_text(), flags=re.M))
    return ", ".join(sorted(names)) or "none found"


def register(sub) -> None:
    """Add the ``compare`` sub-command to ``otbench``'s sub-parsers."""
    c = sub.add_parser(
        "compare", help="all (or some) strategies on the same maps, exact W1(t) and other metrics",
        description="Run every registered exploration strategy (or --strategies) on the same maps (one per seed), "
                    "with the same agents, starts, u_max, dt, M, r_comm and communication model, through the same "
                    "engine, and measure each run the same way: the team's exact, certified W1 between its "
                    "trajectory measure and the map on a grid of steps, W2 and each agent's W1 at M, the ergodic "
                    "metric, coverage within --radius, the time to W1 <= --eps, path length and contacts. Writes "
                    "report.md, runs.parquet, curves.parquet, trajectories.parquet and w_curves.png into --out. "
                    f"Strategies registered here: {_strategy_names()}. The paper's map at full size, 20 seeds: "
                    "about 14 minutes on one core (docs/results-compare.md).")
    c.add_argument("--strategies", help="comma-separated strategy names (default: every registered strategy)")
    c.add_argument("--seeds", default="0-4", help="LO-HI (inclusive) or one seed; each seed draws one map (default 0-4)")
    c.add_argument("--preset", default="paper", choices=["paper", "large"], help="base scenario (default paper)")
    c.add_argument("--M", type=int, help="robot points per agent (the step budget); default the preset's")
    c.add_argument("--N", type=int, help="sample points; default the preset's")
    c.add_argument("--every", type=int, default=25, help="W1(t) on every EVERY-th step and M (default 25)")
    c.add_argument("--radius", type=float, default=50.0, help="coverage radius, domain units (default 50)")
    c.add_argument("--eps", type=float, default=100.0, help="threshold of the time to W1 <= eps (default 100)")
    c.add_argument("--K", type=int, default=20, help="ergodic metric modes per axis (default 20)")
    c.add_argument("--agent-curves", action="store_true", help="each agent's W1 on the whole grid (else at M only)")
    c.add_argument("--no-w2", action="store_true", help="skip the exact W2 at M (the most expensive solve at full size)")
    c.add_argument("--no-agent-w", action="store_true", help="skip each agent's exact W1 (one solve per agent at full size)")
    c.add_argument("--path", default="auto", choices=["auto", "indexed", "compiled", "reference"],
                   help="speed path for every run (default auto: the fastest each strategy runs on)")
    c.add_argument("--resume", action="store_true",
                   help="run seed by seed, keeping each in OUT/seeds/seed<k>/; a re-run skips the seeds kept there")
    c.add_argument("--out", type=Path, required=True, help="output folder")


def _prepare(args):
    """Check every option; return the scenario, strategies, seeds and settings (nothing is run)."""
    from .._checks import check_run_size
    from ..compare.runner import CompareSettings, check_strategies
    from ..outdir import check_out_dir
    from ..scenario import preset

    sc = preset(args.preset)
    M = args.M if args.M is not None else sc.M
    N = args.N if args.N is not None else sc.N
    check_run_size(M, N, sc.n_agents, names={"M": "--M", "N": "--N", "n_agents": "the number of agents"})
    sc = sc.replace(M=M, N=N)
    names = None
    if args.strategies is not None:
        names = [s.strip() for s in args.strategies.split(",") if s.strip()]
        if not names:
            raise InputError("--strategies: give at least one strategy name")
    names = check_strategies(names)
    seeds = parse_seeds(args.seeds)
    try:
        settings = CompareSettings(every=args.every, radius=args.radius, eps=args.eps, K=args.K,
                                   agent_curves=args.agent_curves, w2=not args.no_w2,
                                   agent_w=not args.no_agent_w)
    except ValueError as exc:
        raise InputError(f"--{exc}") from None
    if args.path == "indexed" and any(n != "paper" for n in names):
        raise InputError("--path indexed runs the paper's strategy only; use auto, compiled or reference")
    check_out_dir(args.out)
    return sc, names, seeds, settings


def cmd_compare(args: argparse.Namespace) -> int:
    """Run the comparison and write its files (see the module docstring)."""
    sc, names, seeds, settings = _prepare(args)
    from ..compare.io import comparison_writers
    from ..compare.runner import compare
    from ..outdir import write_run

    command = "otbench " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:2] == ["compare"] else \
        f"otbench compare --strategies {','.join(names)} --seeds {seeds[0]}-{seeds[-1]} --M {sc.M} --N {sc.N}"
    progress = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    if args.resume:
        result = _resumable(args, sc, names, seeds, settings, command, progress)
    else:
        result = compare(sc, names, seeds, settings, path=args.path, progress=progress)
    written = write_run(args.out, comparison_writers(result, seeds, command), "compare")
    print((args.out / "report.md").read_text() if (args.out / "report.md").exists() else "")
    print(f"wrote {', '.join(sorted(written))} in {args.out}")
    return 0


def _resumable(args, sc, names, seeds, settings, command, progress):
    """``compare`` seed by seed, each seed's tables kept in ``OUT/seeds/seed<k>/`` as soon as it is done."""
    from ..compare.io import part_writers, read_part
    from ..compare.runner import compare, concat
    from ..outdir import write_run

    parts = []
    for seed in seeds:
        folder = args.out / "seeds" / f"seed{seed}"
        part = read_part(folder, settings, sc.to_dict(), names, [seed])
        if part is None:
            part = compare(sc, names, [seed], settings, path=args.path, progress=progress)
            write_run(folder, part_writers(part, [seed], command), "compare")
        else:
            progress(f"seed {seed}: kept in {folder}")
        parts.append(part)
    return concat(parts)
