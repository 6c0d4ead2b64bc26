"""Run a table bench by name (:func:`run_bench`): ``otbench bench steplp`` and ``otbench bench explore``."""

from __future__ import annotations

from typing import Any

from .benches import check_bench

__all__ = ["run_bench"]


def run_bench(bench: str, **options: Any):
    """Run the bench called ``bench`` (``"steplp"`` or ``"explore"``) with ``options``.

    The transport solvers (and the exact-W preset, ``otbench bench exact``) have
    their own bench, :func:`otbench.bench.transport.bench.bench_transport`.

    Returns
    -------
    pandas.DataFrame
    """
    from .explore import bench_explore
    from .steplp import bench_steplp

    check_bench(bench)
    return {"steplp": bench_steplp, "explore": bench_explore}[bench](**options)
