"""Solver timing: every bench of ``otbench bench``, its tables and its reports.

=============================  ==============================================================
:mod:`.harness`                the subprocess harness: each cell (solver x size) in a child process
:mod:`.machine`                the machine and versions recorded on every row
:mod:`.benches`                the table benches by name: columns, defaults
:mod:`.run`                    :func:`run_bench`: a table bench by name
:mod:`.instances`              the per-step LP instances (captured from a run, or random)
:mod:`.steplp`                 the per-step LP bench
:mod:`.explore`                the whole-exploration bench
:mod:`.slopes`                 empirical complexity (:func:`fit_slopes`)
:mod:`.tables`                 the tables on disk and their summaries
:mod:`.markdown`               the markdown of the reports (findings generated from the rows)
:mod:`.report`                 the report folders: figures, ``report.md``, ``run_all``
:mod:`.transport`              the transport bench (``otbench bench transport``, ``otbench bench exact``)
=============================  ==============================================================
"""

from .benches import BENCH_COLUMNS, BENCHES, default_settings, table_columns
from .explore import bench_explore
from .harness import COMMON_COLUMNS, OK_STATUSES, ROW_STATUSES
from .instances import (STEPLP_INSTANCES, StepInstance, capture_problems, greedy_objective, random_problem,
                        steplp_instances)
from .machine import MACHINE_COLUMNS, VERSION_PACKAGES, machine_info
from .run import run_bench
from .slopes import fit_slopes
from .steplp import bench_steplp

__all__ = [
    "BENCHES", "OK_STATUSES", "ROW_STATUSES", "STEPLP_INSTANCES", "VERSION_PACKAGES",
    "COMMON_COLUMNS", "MACHINE_COLUMNS", "BENCH_COLUMNS", "table_columns", "default_settings",
    "StepInstance", "capture_problems", "random_problem", "greedy_objective", "steplp_instances",
    "bench_steplp", "bench_explore", "run_bench", "machine_info", "fit_slopes",
]
