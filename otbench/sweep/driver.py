"""The Dask driver of a sweep: :func:`run_sweep` (or resume) on a local cluster or a scheduler, one task per
worker slot, time limits, progress, and each record stored as its task ends (:class:`~otbench.sweep.store.RecordStore`:
one parquet file per sweep, written within a second of each record and when the sweep ends or is interrupted)."""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

from ..errors import InputError
from .spec import SweepSpec, Task, check_task_limit, load_sweep
from .store import RecordStore, _prepare, sweep_status
from .tasks import _record, run_task

__all__ = ["run_sweep", "EXIT_DONE", "EXIT_USAGE", "EXIT_TASKS_FAILED"]

#: Exit codes of ``otbench sweep``: every task done; a user error (bad file or option, a grid over the
#: task limit, a folder in use by another sweep); some tasks recorded failed or timed out.
EXIT_DONE, EXIT_USAGE, EXIT_TASKS_FAILED = 0, 2, 3


def _check_run_options(workers, scheduler, task_timeout, max_tasks) -> tuple[int | None, float | None, int | None]:
    """``workers``, ``task_timeout`` and ``max_tasks`` checked (None where not given), before anything is read."""
    from .._checks import check_float, check_int

    if workers is not None:
        workers = check_int("--workers", workers, low=1)
        if scheduler is not None:
            raise InputError("--workers applies to the local cluster only, not with --scheduler")
    if task_timeout is not None:
        task_timeout = check_float("--task-timeout", task_timeout, low=0.0, low_open=True)
    if max_tasks is not None:
        max_tasks = check_int("--max-tasks", max_tasks, low=1)
    return workers, task_timeout, max_tasks


def _run_pending(path: Path, out: Path, spec: SweepSpec, task_timeout, retry: bool, log, cluster: dict) -> bool:
    """Copy the sweep into ``out``, run its unrecorded tasks (``retry``: failed, timed-out ones too); whether any."""
    tasks = _prepare(path, out, spec)
    timeout = task_timeout if task_timeout is not None else spec.task_timeout
    store = RecordStore(out)
    done = {tid: r["status"] for tid, r in store.records.items()}
    pending = [t for t in tasks if t.id not in done or (retry and done[t.id] in ("failed", "timeout"))]
    if not pending:
        log(f"all {len(tasks)} tasks already recorded in {out / 'records.parquet'}")
        return False
    log(f"{len(pending)} of {len(tasks)} tasks to run ({len(tasks) - len(pending)} already recorded)")
    _warm_up(pending, log)
    try:
        _run_on_cluster(store, pending, len(tasks), timeout, log=log, **cluster)
    finally:
        store.flush()  # (also when interrupted: every record that arrived is kept)
    return True


def _warm_up(pending: list[Task], log) -> None:
    """Compile the kernels of the pending ``explore`` tasks first where their runs repay it (path="auto"'s rule
    on the batch, :func:`otbench.engine.warmup.warm_up_batch`), once per solver; the workers of a local
    cluster then find them in numba's cache. A scenario a task cannot build is left to that task to report."""
    from ..engine.warmup import warm_up_batch
    from .tasks import _scenario

    by_solver: dict[str, list] = {}
    for t in pending:
        if t.kind == "explore":
            try:
                by_solver.setdefault(t.params.get("solver", "greedy"), []).append(_scenario(t.base, t.params))
            except (InputError, ValueError, TypeError):
                continue
    for solver, scenarios in by_solver.items():
        try:
            if warm_up_batch(scenarios, solver=solver):
                log(f"compiled the engine's kernels for {len(scenarios)} explore tasks (solver {solver})")
        except InputError:
            continue  # (e.g. an unknown solver: each task reports it)


def run_sweep(path: str | os.PathLike, out: str | os.PathLike, *, scheduler: str | None = None,
              workers: int | None = None, task_timeout: float | None = None, retry: bool = False,
              progress: bool | None = None, dashboard_address: str | None = ":8787", log: Callable[[str], None] = print,
              max_tasks: int | None = None, warn: Callable[[str], None] | None = None) -> dict[str, int]:
    """Run (or resume) the sweep in ``path``, storing every task's record in ``out/records.parquet``.

    Parameters
    ----------
    path : path
        The sweep TOML file.
    out : path
        Output folder; tasks recorded there are skipped. It is locked
        (``out/sweep.lock``, see :func:`otbench.outdir.sweep_lock`) while the sweep runs.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://HOST:PORT``); by default a
        ``LocalCluster`` with ``workers`` single-threaded worker processes.
    workers : int, optional
        Local workers (default: the number of cores). Not allowed with ``scheduler``.
    task_timeout : float, optional
        Seconds per task (default: the file's ``task_timeout``, else none).
    retry : bool
        Also redo tasks recorded ``failed`` or ``timeout``.
    progress : bool, optional
        Progress bar on stderr; by default only when stderr is a terminal.
    dashboard_address : str or None
        Dashboard of the local cluster (``None``: none, ``":0"``: any free port).
    log : callable
        Where the one-line messages go (dashboard link, counts).
    max_tasks : int, optional
        Task limit (default: the file's ``max_tasks``, else :data:`DEFAULT_MAX_TASKS`),
        checked before the grid is expanded or anything is written.
    warn : callable, optional
        Where the one line per timed-out task goes (default: stderr).

    Returns
    -------
    dict
        :func:`sweep_status` counts after the run.

    Raises
    ------
    ValueError
        On a bad option or file, a grid over the task limit, an output folder
        that cannot be written, or a folder in use by another sweep.
    """
    from ..outdir import check_out_dir, sweep_lock

    out = Path(out)
    workers, task_timeout, max_tasks = _check_run_options(workers, scheduler, task_timeout, max_tasks)
    spec = load_sweep(path)
    check_task_limit(spec, max_tasks)
    check_out_dir(out)
    warn = warn or (lambda m: print(m, file=sys.stderr, flush=True))
    cluster = dict(progress=progress, scheduler=scheduler, workers=workers, dashboard_address=dashboard_address,
                   warn=warn)
    with sweep_lock(out, log=log):
        if not _run_pending(Path(path), out, spec, task_timeout, retry, log, cluster):
            return sweep_status(out)  # (nothing to run: counted while the folder is still locked)
    return sweep_status(out)


def _run_on_cluster(store, pending, total, timeout, progress, scheduler, workers, dashboard_address, log, warn):
    import logging
    from contextlib import ExitStack

    from dask.distributed import Client, LocalCluster

    with ExitStack() as stack:
        # Cancelling a running task makes Dask log a warning per task (workers and scheduler);
        # the sweep prints one line per timed-out task instead.
        stack.enter_context(_QuietLoggers(("distributed", "tornado", "asyncio"), logging.ERROR))
        if scheduler is None:
            cluster = stack.enter_context(LocalCluster(
                n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                dashboard_address=dashboard_address, silence_logs=logging.ERROR,
            ))
            client = stack.enter_context(Client(cluster))
        else:
            try:
                client = stack.enter_context(Client(scheduler, timeout=10))
            except (OSError, TimeoutError) as exc:
                raise InputError(f"could not connect to the scheduler {scheduler!r}: {exc}") from None
        try:
            import bokeh  # noqa: F401

            log(f"dashboard: {client.dashboard_link}")
        except ImportError:
            log(f"dashboard: {client.dashboard_link} (needs `pip install bokeh`)")
        _drive(client, store, pending, total, timeout, progress, warn)


def _progress_seconds() -> float:
    """:func:`otbench._checks.progress_seconds`, or its default where the variable is not a number >= 0 (a
    sweep already under way prints on rather than stop)."""
    from .._checks import PROGRESS_SECONDS, progress_seconds

    try:
        return progress_seconds()
    except ValueError:
        return PROGRESS_SECONDS


class _QuietLoggers:
    """Raise the level of some loggers for the duration of a ``with`` block."""

    def __init__(self, names, level):
        import logging

        self.loggers = [logging.getLogger(n) for n in names]
        self.level = level

    def __enter__(self):
        self.old = [lg.level for lg in self.loggers]
        for lg in self.loggers:
            lg.setLevel(self.level)
        return self

    def __exit__(self, *exc):
        for lg, old in zip(self.loggers, self.old):
            lg.setLevel(old)
        return False


def _drive(client, store: RecordStore, pending: list[Task], total: int, timeout: float | None, progress: bool | None,
           warn: Callable[[str], None]) -> None:
    from dask.distributed import wait
    from tqdm.auto import tqdm

    # With a time limit, one task per worker thread so that a task starts when submitted (its clock starts
    # then); without one, two per thread so that no worker waits for the driver's round trip.
    slots = max(1, sum(client.nthreads().values())) * (1 if timeout is not None else 2)
    queue = iter(pending)
    inflight: dict = {}  # future -> (task, submitted at)
    disable = not sys.stderr.isatty() if progress is None else not progress
    lines = progress is None and disable  # off a terminal: a line every PROGRESS_SECONDS instead of a bar
    clock = {"t0": time.monotonic(), "last": time.monotonic(), "done": total - len(pending)}
    with tqdm(total=total, initial=total - len(pending), desc="tasks", unit="task", disable=disable,
              file=sys.stderr) as bar:

        def refill() -> None:
            while len(inflight) < slots:
                t = next(queue, None)
                if t is None:
                    return
                f = client.submit(run_task, t.payload(), key=f"otbench-{t.id}-{time.time_ns()}", pure=False)
                inflight[f] = (t, time.monotonic())

        def finish(f, rec) -> None:
            store.add(rec)
            del inflight[f]
            bar.update()
            clock["done"] += 1
            now = time.monotonic()
            if lines and now - clock["last"] >= _progress_seconds():
                clock["last"] = now
                warn(f"otbench: {clock['done']} of {total} tasks recorded, {now - clock['t0']:.0f} s")

        refill()
        while inflight:
            now = time.monotonic()
            wait_for = 5.0
            if timeout is not None:
                wait_for = max(0.0, min(wait_for, min(s + timeout for _, s in inflight.values()) - now))
            try:
                wait(list(inflight), timeout=wait_for, return_when="FIRST_COMPLETED")
            except TimeoutError:
                pass
            now = time.monotonic()
            for f, (t, start) in list(inflight.items()):
                if f.status == "finished":
                    finish(f, f.result())
                elif f.status in ("error", "cancelled", "lost"):
                    try:
                        exc = f.exception()
                        err = f"{type(exc).__name__}: {exc}"
                    except Exception as e2:  # cancelled futures raise on .exception()
                        err = f"{type(e2).__name__}: {e2}"
                    finish(f, _record(t.payload(), "failed", None, err, now - start))
                elif timeout is not None and now - start >= timeout:
                    f.cancel()
                    finish(f, _record(t.payload(), "timeout", None, f"no result within {timeout:g} s", now - start))
                    warn(f"otbench: task {t.index} ({t.id}, {t.config}) timed out after {timeout:g} s")
            refill()
