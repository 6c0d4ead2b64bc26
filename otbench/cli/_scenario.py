"""The scenario a command's options describe (shared by ``explore`` and ``bound-trace``)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import InputError

__all__ = ["scenario_from_args"]


def scenario_from_args(args: argparse.Namespace):
    """The scenario and samples the options ``--preset``, ``--config``, ``--samples``, ``--seed``, ``--M``, ``--N``
    (and explore's readings) ask for; ``ValueError`` naming the option when one is out of range."""
    from .._checks import check_int, check_run_size
    from ..io import load_samples, load_scenario
    from ..scenario import preset

    sc = load_scenario(args.config) if args.config else preset(args.preset)
    changes = {}
    for name, field in (("seed", "seed"), ("h", "h"), ("M", "M"), ("N", "N"), ("r_comm", "r_comm")):
        v = getattr(args, name)
        if v is not None:
            changes[field] = v
    for name in ("comm", "neighbours", "motion", "bound"):
        v = getattr(args, name)
        if v is not None:
            changes[name] = v
    starts = args.starts if args.starts is not None else sc.starts
    if args.n_agents is not None:
        check_int("--n-agents", args.n_agents, low=1, high=len(starts))
        starts = starts[: args.n_agents]
    changes["starts"] = tuple(starts)
    n = args.N if args.N is not None else sc.N
    check_run_size(args.M if args.M is not None else sc.M, n, len(starts),
                   names={"M": "--M", "N": "--N", "n_agents": "the number of agents"})
    sc = sc.replace(**changes)
    samples = None
    sample_path = args.samples or (Path(sc.samples_file) if sc.samples_file else None)
    if sample_path is not None:
        samples = load_samples(sample_path, domain=sc.domain)
        if args.N is not None and args.N != len(samples):
            raise InputError(f"--N {args.N} disagrees with the {len(samples)} rows of samples file "
                             f"{str(sample_path)!r}")
        check_run_size(sc.M, len(samples), sc.n_agents, names={"N": "the samples file's rows"})
        sc = sc.replace(N=len(samples), samples_file=str(sample_path))
    return sc, samples
