"""Sweeps: grids of explorations or bound checks, run on Dask, resumable.

A sweep is a TOML file with three parts::

    task = "explore"            # or "validate-bound", "bound-trace", "compare", "transport"
    task_timeout = 600          # optional: seconds per task (the CLI's --task-timeout wins)

    [base]                      # the base scenario: any key of Scenario.from_dict
    preset = "paper"            # (preset, N, M, h, starts, r_comm, [base.readings] ...)
    N = 400

    [grid]                      # the axes; the tasks are their Cartesian product
    seed = { start = 0, stop = 100 }      # a range (stop excluded, optional step) ...
    r_comm = [50.0, 100.0, 200.0, 400.0, inf]   # ... or a list, or one value

Grid keys (a key may appear once; ``seeds`` is accepted for ``seed``):

* scenario fields: ``seed``, ``N``, ``M``, ``h``, ``r0``, ``delta``, ``u_max``,
  ``dt``, ``r_comm`` (a number, TOML ``inf`` or ``"inf"``), ``starts`` (a list of
  start lists, one per grid value);
* readings: ``neighbours``, ``motion``, ``comm``, ``bound``, ``max_candidates``,
  ``finished_agents_communicate``;
* ``n_agents``: keep the first ``n_agents`` of the base scenario's starts (more
  than it has is an error of that task);
* ``explore`` only: ``solver`` (default ``"greedy"``);
* ``validate-bound`` only: ``definition`` (default ``"share"``), ``every``
  (default 1); ``solver`` there is the exact transport solver of each W
  (default ``"exact"``, :func:`otbench.transport.solve`);
* ``bound-trace`` only: ``every`` (default 1), ``rtol`` (default 2e-3),
  ``team_rtol`` (default 1e-2) and ``series`` (comma-separated names of
  :data:`otbench.bound.trace.SERIES`, default all) of
  :func:`otbench.bound.trace.bound_trace`.
* ``compare`` only: ``strategy`` (default ``"paper"``; see ``strategies/``),
  ``every`` (the W1 grid, default 25), ``radius`` (default 50), ``eps``
  (default 100): one strategy on one map measured as ``otbench compare`` does
  (``docs/compare.md``).
* ``transport`` only: ``family`` (one of
  :data:`otbench.bench.transport.families.FAMILIES`, default ``"uniform"``), ``size``
  (the generator's size: n = m for clouds, the step for in-loop families, the
  resolution for dotmark; default 1000), ``solver`` (a transport solver, default
  ``"emd-shortlist"``), ``seed`` (the clouds' and images' seed, and the base
  scenario's for in-loop families), ``repeats`` (default 1) and ``time_limit``
  (seconds one solver call may take, default 600): one cell of
  ``otbench bench transport`` (:func:`otbench.bench.transport.bench.bench_transport`,
  each call in its own child process, peak RSS measured there).

Limits: a sweep of more than :data:`DEFAULT_MAX_TASKS` tasks (or the file's
``max_tasks``, or ``run_sweep(max_tasks=...)`` / ``--max-tasks``) is refused when
the file is read, before anything is expanded or written; the count is the
product of the axis lengths and a range axis stays a ``range``
(:func:`iter_tasks` builds each task from its index). A task whose run is
outside :data:`otbench._checks.RUN_LIMITS` fails with that error.

Exit codes of ``otbench sweep``: :data:`EXIT_DONE` (0) every task done,
:data:`EXIT_USAGE` (2) a user error, :data:`EXIT_TASKS_FAILED` (3) some tasks
recorded failed or timed out.

Types are checked when the file is read (an unknown key or a wrong type is an
error naming it); value ranges are checked by :class:`otbench.Scenario` inside
each task, so an impossible combination (``h = 11``, ``n_agents`` beyond the
starts) fails that task only, recorded as ``"failed"`` with its error text.

Tasks and their ids
-------------------
Each grid point is one task, in the order of the grid keys as written (the last
key varies fastest). Its id is the first 16 hex digits of the SHA-1 of the
canonical JSON (sorted keys, no spaces) of ``{"task", "base", "params"}``,
where ``base`` is the fully resolved base scenario (``Scenario.to_dict``) and
``params`` the grid point with its values normalised (integers as integers,
reals as floats, ``inf`` as ``"inf"``). Equal parameters give equal ids on any
machine; a change to the base scenario changes every id.

Seeds: a task's only randomness is the draw of its sample points,
``numpy.random.default_rng(seed)`` in :func:`otbench.scenario.draw_samples`,
where ``seed`` is the task's ``seed`` grid value (or the base scenario's seed
when the grid has no ``seed`` axis). Nothing is derived from worker, order or
time, so a task gives the same row wherever and whenever it runs (up to its
timing fields ``wall_seconds``, ``solver_seconds`` and the record's ``seconds``).

Rows
----
``compare``: :data:`COMPARE_COLUMNS` and ``w_curve`` (the team's exact W1 on the
grid, written as comma-separated text). ``explore``: :data:`EXPLORE_COLUMNS` (``T``, ``steps_per_agent``,
``first_contact_t``, ``final_w_ub_mean``, ``wall_seconds``, and ``M``,
``n_agents``, ``run_status`` for the summary). ``validate-bound``: the fields of
:func:`otbench.bound.validate.bound_row` (``instance`` is the task's index in the
grid, ``kind`` is ``"sweep"``). ``bound-trace``: per run, the literal reading's
steps, violations (certified), agents failing, largest excess and first
violation, and the steps and violations on the grid alone (``literal_grid_*``:
steps divisible by ``every``, a systematic sample without the last rows each
series adds); the team bound's median and largest ratio to the exact team W
under each reading; exact solves and seconds.
``transport``: :data:`TRANSPORT_ROW_COLUMNS` (the cell's rows of the transport
bench summarised: statuses, certified rows, W*, the best relative error, the
median solver seconds, the largest peak RSS, the first message, e.g. why
``fits`` refused the problem: such rows are ``skipped``, not failed).

Files
-----
``DIR/sweep.lock`` (pid, host, start) exists while a sweep runs there: a second
sweep on ``DIR`` is refused naming them; a lock of a dead pid on this host is
stale and taken over (:func:`otbench.outdir.sweep_lock`).
``DIR/sweep.toml`` is a copy of the sweep (so ``status`` knows every task);
``DIR/records.parquet`` holds every finished task's record (status ``done``, ``failed`` or ``timeout``), one row
each (:mod:`~otbench.sweep.store`), rewritten atomically by the driver within a second of each arriving
record and when the sweep ends or is interrupted (a sweep killed outright loses at most that second's
records: their tasks run again). A re-run skips every recorded task (``retry=True`` redoes failed and
timed-out ones). Folders of one JSON file per task (``DIR/tasks/<id>.json``) are still read, and
:func:`pack_task_files` moves them into ``records.parquet``. ``summarize`` writes ``DIR/results.parquet``,
``DIR/results.csv`` (the records as one flat table) and ``DIR/summary.md``.

Time limit: with a limit set, the driver keeps at most one task per worker
thread in flight (two without one), so a task starts when it is submitted;
one still running ``task_timeout`` seconds after submission is cancelled and
recorded ``"timeout"``. Dask cannot interrupt
a running Python function, so a timed-out computation still runs to its end on
its worker (its result is discarded).


The package: :mod:`~otbench.sweep.spec` (the file and its tasks), :mod:`~otbench.sweep.kinds` (the task kinds,
a registry), :mod:`~otbench.sweep.tasks` (one task run), :mod:`~otbench.sweep.store` (the record store),
:mod:`~otbench.sweep.summary` (tables and summaries) and :mod:`~otbench.sweep.driver` (the Dask driver).
"""

from .driver import EXIT_DONE, EXIT_TASKS_FAILED, EXIT_USAGE, run_sweep
from .kinds import COMPARE_COLUMNS, EXPLORE_COLUMNS, KINDS, TASK_KINDS, TRANSPORT_ROW_COLUMNS, TaskKind
from .spec import (DEFAULT_MAX_TASKS, GRID_KEYS, TIMING_FIELDS, SweepSpec, Task, check_task_limit, expand, iter_tasks,
                   load_sweep, parse_sweep, task_id)
from .store import RECORDS_FILE, RecordStore, pack_task_files, read_records, sweep_status
from .summary import records_frame, summarize_sweep, summary_markdown
from .tasks import run_task

__all__ = [
    "TASK_KINDS", "KINDS", "TaskKind", "GRID_KEYS", "EXPLORE_COLUMNS", "COMPARE_COLUMNS", "TRANSPORT_ROW_COLUMNS", "TIMING_FIELDS", "SweepSpec", "Task",
    "parse_sweep", "load_sweep", "expand", "iter_tasks", "task_id", "run_task", "check_task_limit",
    "DEFAULT_MAX_TASKS", "EXIT_DONE", "EXIT_USAGE", "EXIT_TASKS_FAILED",
    "records_frame", "summary_markdown",
    "run_sweep", "sweep_status", "summarize_sweep", "read_records", "RECORDS_FILE", "RecordStore", "pack_task_files",
]
