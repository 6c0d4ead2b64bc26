"""Presets of the transport bench: ``otbench bench exact``, the exact transport solvers on uniform clouds.

The exact-W bench (which timed the backends of ``otbench.transport.exact``) is
now this preset of :func:`~otbench.bench.transport.bench.bench_transport`:
every registered exact transport solver (``emd``, ``emd-shortlist``,
``highs-ot``, ``clarabel-ot``, ``assignment``) on the ``uniform`` family (two
clouds of ``n`` points uniform in the paper's 1500 x 1800 domain, uniform
masses, :func:`~otbench.bench.transport.families.cloud_instance`), with the
sizes, repeats and limits the exact-W bench had. The sizes are ``n = m``
points a side (the old bench's 3300 x 1600 is its square 3300 here). The
table and the report are the transport bench's (``transport.parquet``,
``report.md``, ``report.html``).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

from ...errors import InputError
from ..harness import check_sizes

__all__ = ["EXACT_FAMILY", "EXACT_COSTS", "EXACT_SIZES", "EXACT_LIMITS", "exact_solvers", "exact_options",
           "bench_exact",
           "run_exact"]

#: The family the exact preset runs on.
EXACT_FAMILY = "uniform"

#: Sizes (``n = m``) of the exact preset, full and ``quick``.
EXACT_SIZES = {"full": (100, 300, 1000, 1600, 3300, 5000, 10000), "quick": (50, 100, 200)}

#: The costs of the exact preset (the former exact-W bench's: W1; ``costs=...`` overrides it).
EXACT_COSTS = ("euclidean",)

#: Repeats and limits of the exact preset, full and ``quick`` (those of the former exact-W bench).
EXACT_LIMITS = {"full": dict(repeats=3, time_limit=90.0, cell_budget=90.0),
                "quick": dict(repeats=2, time_limit=20.0, cell_budget=5.0)}


def exact_solvers() -> tuple[str, ...]:
    """The registered transport solvers that claim ``exact``, by name.

    Returns
    -------
    tuple of str
    """
    from ...transport.solve import transport_solvers

    return tuple(i.name for i in transport_solvers() if i.exact)


def exact_options(sizes: Sequence[int] | None = None, *, solvers: Sequence[str] | None = None, quick: bool = False,
                  **options: Any) -> dict[str, Any]:
    """The options of :func:`~otbench.bench.transport.bench.bench_transport` that make the exact preset.

    Parameters
    ----------
    sizes : sequence of int, optional
        Points a side (``n = m``); default :data:`EXACT_SIZES`.
    solvers : sequence of str, optional
        Exact transport solvers (default :func:`exact_solvers`).
    quick : bool
        The small version.
    **options
        Further options of ``bench_transport`` (they override the preset's repeats and limits).

    Returns
    -------
    dict

    Raises
    ------
    InputError
        On a size that is not a positive integer, or a solver that is not an exact transport solver.
    """
    known = exact_solvers()
    if solvers is not None:
        solvers = [solvers] if isinstance(solvers, str) else list(solvers)
        bad = [s for s in solvers if s not in known]
        if bad or not solvers or len(set(solvers)) != len(solvers):
            raise InputError(f"solvers must be distinct exact transport solvers ({', '.join(known)}); "
                             f"got {solvers!r}")
    kind = "quick" if quick else "full"
    sizes = check_sizes(EXACT_SIZES[kind] if sizes is None else sizes)
    return {**EXACT_LIMITS[kind], "families": (EXACT_FAMILY,), "sizes": {EXACT_FAMILY: sizes}, "costs": EXACT_COSTS,
            "solvers": list(known if solvers is None else solvers), "quick": quick, **options}


def bench_exact(sizes: Sequence[int] | None = None, *, solvers: Sequence[str] | None = None, quick: bool = False,
                **options: Any):
    """Time the exact transport solvers on uniform clouds of growing size (:func:`exact_options`).

    Returns
    -------
    pandas.DataFrame
        The transport table (:data:`~otbench.bench.transport.bench.TRANSPORT_COLUMNS`).
    """
    from .bench import bench_transport

    return bench_transport(**exact_options(sizes, solvers=solvers, quick=quick, **options))


def run_exact(out_dir: str | os.PathLike, *, sizes: Sequence[int] | None = None,
              solvers: Sequence[str] | None = None, quick: bool = False, report: bool = True, **options: Any):
    """Run the exact preset into ``out_dir`` (checkpointed) and write the transport report there.

    Returns
    -------
    (DataFrame, dict of str to Path)
    """
    from .report import run_and_write

    return run_and_write(out_dir, report=report, **exact_options(sizes, solvers=solvers, quick=quick, **options))
