"""The subprocess harness of every bench: each cell (one solver at one size) in a fresh child process.

A bench builds :class:`Cell` objects (a worker class named ``"package.module:Class"``,
its payload, the keys of its rows) and hands them to a :class:`Run`, which runs
each in a child (:func:`run_cell`), keeps the rows, the checkpoint and the
progress bar; :func:`guard` runs the bench's body and returns the table
(:func:`frame`). A worker class takes the payload in its constructor and has
``warmup() -> dict`` and ``measure(key) -> dict`` (and optionally
``disable_gc = False``).

-------------------------
Each cell (one solver at one size) runs in a fresh child process
(``python -c``, fed its job on stdin, reporting each call on a pipe). The child
imports what the solver needs,
makes ``warmup`` untimed calls at the cell's size (for the per-step LP on a
further random instance, so that a kept model is warm but not on the answer;
cvxpy compiles its problem there, and its compile time is reported apart in
``warmup_compile_time``), then times one call per row with
``time.perf_counter`` (garbage collected once before the first, and no
collection during the timed calls, as ``timeit`` does; whole explorations
run with the collector on, as a user runs them). The rows of a
cell cycle through its instances (``early, mid, late, random, early, ...``), so
a solver that keeps a model from call to call (``highs-direct``, ``osqp``,
cvxpy) always starts from a different problem, as it does inside the engine.

Time limits
-----------
``time_limit`` applies to every single call (a warm-up or a measurement): the
parent waits that long for the child's next answer, then kills the child and
records the call ``"timeout"``; the rest of the cell is ``"skipped"``, and so
is every larger size of that solver (times grow with size). ``cell_budget``
bounds a cell: once it is used up no further measurement starts (at least one
always runs) and the remaining rows are ``"skipped"``. A solver that raises,
returns a non-optimal status, or returns a plan that
:func:`otbench.steplp.check_plan` rejects is recorded with that status
(``"failed"`` for the last two kinds) and its message, and the bench goes on. A
solver whose requirements are missing (or whose file does not load) appears
with status ``"unavailable"`` in every row it would have had.

Statuses of a row: ``"optimal"`` (steplp), ``"completed"``
(explore), ``"infeasible"``, ``"failed"``, ``"solver_failed"`` (explore),
``"timeout"``, ``"skipped"``, ``"unavailable"``; :data:`OK_STATUSES` are the
measured ones.
"""

from __future__ import annotations

import gc
import importlib
import math
import os
import pickle
import select
import struct
import subprocess
import sys
import time
import uuid
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from .._checks import check_float, check_int
from ..errors import InputError, InputTypeError
from .machine import MACHINE_COLUMNS, machine_info

__all__ = [
    "OK_STATUSES", "ROW_STATUSES", "COMMON_COLUMNS", "MACHINE_COLUMNS", "SETUP_SECONDS", "Cell", "Run", "run_cell",
    "guard", "frame", "check_common", "checked_limits", "check_sizes", "check_pairs", "import_requirements",
    "child_main",
]

#: Statuses of a row that was measured and succeeded.
OK_STATUSES = ("optimal", "completed")

#: Every status a row can have.
ROW_STATUSES = ("optimal", "completed", "infeasible", "failed", "solver_failed", "timeout", "skipped", "unavailable")

_S, _F, _I = "str", "float64", "int64"

#: Columns every bench's table starts with (name -> pandas dtype).
COMMON_COLUMNS = {
    "run_id": _S,  # one id per bench call
    "timestamp": _S,  # when the bench started (UTC, ISO 8601)
    "bench": _S,  # steplp | explore | transport
    "solver": _S,  # registry name
    "solver_version": _S,  # version of the solver's first requirement
    "instance": _S,  # steplp: early | mid | late | random; explore: the scenario; transport: the instance id
    "size": _I,  # the x axis of the plots and slopes: N (steplp, explore) or max(n, m) (transport)
    "repeat": _I,  # 0 .. repeats-1
    "seconds": _F,  # wall time of the call (NaN when not measured)
    "status": _S,  # see ROW_STATUSES
    "message": _S,  # the solver's status text, the error, or why the row was not run
    "time_limit": _F,  # seconds allowed to one call
    "cell_budget": _F,  # seconds allowed to the cell (solver x size)
    "warmup_calls": _I,  # untimed calls per cell before the timed ones
}


def import_requirements(solver) -> None:
    """Import a solver's modules at set-up, so that the warm-up times its first call, not the imports.

    Parameters
    ----------
    solver : Solver
        A registered solver object; its class's ``requirements`` are imported.
    """
    for mod in type(solver).requirements:
        importlib.import_module(mod)


def _error_text(exc: BaseException) -> str:
    text = f"{type(exc).__name__}: {exc}".strip()
    return text if len(text) <= 500 else text[:497] + "..."


class _Channel:
    """Length-prefixed pickles over a pipe (unbuffered, so ``select`` tells the truth)."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.buf = b""

    def send(self, obj: Any) -> None:
        data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
        data = struct.pack("<Q", len(data)) + data
        while data:
            n = os.write(self.fd, data)
            data = data[n:]

    def _read(self, n: int, deadline: float | None) -> bytes | None:
        """``n`` bytes, or ``None`` at the deadline; ``EOFError`` if the other end closed."""
        while len(self.buf) < n:
            if deadline is not None:
                wait = deadline - time.monotonic()
                if wait <= 0 or not select.select([self.fd], [], [], wait)[0]:
                    return None
            chunk = os.read(self.fd, max(1 << 16, n - len(self.buf)))
            if not chunk:
                raise EOFError("pipe closed")
            self.buf += chunk
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def recv(self, deadline: float | None = None) -> Any:
        """The next object, or ``_NOTHING`` if none arrived before ``deadline`` (``time.monotonic``)."""
        head = self._read(8, deadline)
        if head is None:
            return _NOTHING
        (n,) = struct.unpack("<Q", head)
        body = self._read(n, None)  # (the rest of a message follows its head)
        return pickle.loads(body)


_NOTHING = object()


def _worker_class(kind: str):
    """The worker class named ``"package.module:Class"``."""
    module, _, name = kind.partition(":")
    return getattr(importlib.import_module(module), name)


def child_main() -> None:
    """Entry point of a cell's child process (``python -c``): read the job from stdin, report on a pipe.

    Not for calling in a user's process: :func:`run_cell` starts it.

    Messages: ``("ready",)`` after set-up (imports, instance), ``("warm", info)``
    after the warm-up, ``("row", i, fields)`` after each measurement,
    ``("budget", i)`` when the cell budget stops it before row ``i``,
    ``("setup_failed", text)``, ``("done",)``.
    """
    out = _Channel(int(os.environ.pop("OTBENCH_BENCH_FD")))
    job = pickle.loads(sys.stdin.buffer.read())
    try:  # solvers that print banners on stdout would garble the progress bars
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
    except OSError:
        pass
    kind, payload, keys, budget = job["kind"], job["payload"], job["keys"], job["budget"]
    try:
        worker = _worker_class(kind)(payload)
    except BaseException as exc:  # noqa: BLE001 - reported to the parent, which records it
        out.send(("setup_failed", _error_text(exc)))
        return
    out.send(("ready",))
    t_cell = time.perf_counter()
    try:
        warm = worker.warmup()
    except BaseException as exc:  # noqa: BLE001 - the measurements will say what fails
        warm = {"warmup_error": _error_text(exc)}
    out.send(("warm", warm))
    gc.collect()
    if getattr(worker, "disable_gc", True):
        gc.disable()  # (as timeit does: no collection pause inside a timed call)
    for i, key in enumerate(keys):
        if i > 0 and time.perf_counter() - t_cell > budget:
            out.send(("budget", i))
            return
        try:
            fields = worker.measure(key)
        except BaseException as exc:  # noqa: BLE001 - a raising solver is a failed row
            fields = {"status": "failed", "message": _error_text(exc)}
        out.send(("row", i, fields))
    out.send(("done",))


#: How long a child may take to import what it needs and build its instance.
SETUP_SECONDS = 120.0


def _start_child(job: dict) -> tuple[subprocess.Popen, _Channel]:
    r, w = os.pipe()
    env = dict(os.environ)
    env["OTBENCH_BENCH_FD"] = str(w)
    pkg_root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = pkg_root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    try:
        proc = subprocess.Popen(
            [sys.executable, "-c", "from otbench.bench.harness import child_main; child_main()"],
            stdin=subprocess.PIPE, pass_fds=(w,), env=env,
        )
    finally:
        os.close(w)
    try:
        proc.stdin.write(pickle.dumps(job, protocol=pickle.HIGHEST_PROTOCOL))
        proc.stdin.close()
    except (BrokenPipeError, OSError):
        pass  # the child died at once: the parent sees the pipe close
    return proc, _Channel(r)


@dataclass
class Cell:
    """One cell of a bench: one solver at one size, every row it should produce.

    Attributes
    ----------
    kind : str
        The worker class, ``"package.module:Class"`` (built in the child from ``payload``).
    solver : str
        The solver's name (a timeout at a size skips that solver's later cells).
    size : int
        The cell's size (the x axis).
    keys : list
        ``(instance, repeat)`` per planned row, in run order (``measure`` gets each).
    payload : dict
        What the worker is built from (picklable).
    base : dict
        Columns shared by the cell's rows.
    per_instance : dict
        Instance -> its own columns.
    """

    kind: str
    solver: str
    size: int
    keys: list  # (instance, repeat) per planned row, in run order
    payload: dict
    base: dict  # columns shared by the cell's rows
    per_instance: dict = field(default_factory=dict)  # instance -> its columns


def run_cell(cell: Cell, *, time_limit: float, cell_budget: float, on_row: Callable[[], None]) -> tuple[list[dict], bool]:
    """Run one cell in a child process.

    Parameters
    ----------
    cell : Cell
    time_limit, cell_budget : float
        Seconds allowed to each call (then the child is killed) and to the cell (then no further call starts).
    on_row : callable
        Called once per row (progress).

    Returns
    -------
    (list of dict, bool)
        The cell's rows (one per key, with ``status`` and ``message``) and
        whether a call timed out.
    """
    proc, chan = _start_child({"kind": cell.kind, "payload": cell.payload, "keys": cell.keys, "budget": cell_budget})
    results: dict[int, dict] = {}
    warm: dict = {}
    timed_out = False
    ticked = 0
    filler: tuple[int, str, str] | None = None  # (first row not run, status, message)
    try:
        phase, current = "setup", 0
        deadline = time.monotonic() + SETUP_SECONDS + time_limit
        while True:
            try:
                msg = chan.recv(deadline)
            except (EOFError, OSError, pickle.UnpicklingError):
                try:
                    code = proc.wait(10)
                except subprocess.TimeoutExpired:
                    code = None
                text = f"worker process died (exit code {code})"
                if phase == "measure":
                    results[current] = {"status": "failed", "message": text}
                    filler = (current + 1, "skipped", "not run: the worker died at an earlier call")
                else:
                    filler = (0, "failed", text + (" during the warm-up" if phase == "warm" else " while starting"))
                break
            if msg is _NOTHING:
                timed_out = phase != "setup"
                if phase == "setup":
                    filler = (0, "failed", f"worker did not start within {SETUP_SECONDS + time_limit:g} s")
                elif phase == "warm":
                    filler = (0, "timeout", f"warm-up call did not finish within the time limit of {time_limit:g} s")
                else:
                    results[current] = {"status": "timeout",
                                        "message": f"did not finish within the time limit of {time_limit:g} s"}
                    filler = (current + 1, "skipped", "not run: an earlier call of this cell timed out")
                break
            deadline = time.monotonic() + time_limit
            tag = msg[0]
            if tag == "ready":
                phase = "warm"
            elif tag == "warm":
                warm, phase = msg[1], "measure"
            elif tag == "row":
                results[msg[1]] = msg[2]
                current = msg[1] + 1
                ticked += 1
                on_row()
            elif tag == "budget":
                filler = (msg[1], "skipped",
                          f"not run: the cell budget of {cell_budget:g} s was used up after {msg[1]} measurement(s)")
                break
            elif tag == "setup_failed":
                filler = (0, "failed", f"could not set up: {msg[1]}")
                break
            elif tag == "done":
                break
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        os.close(chan.fd)
    for _ in range(len(cell.keys) - ticked):
        on_row()
    return _cell_rows(cell, results, warm, filler), timed_out


def _cell_rows(cell: Cell, results: dict[int, dict], warm: dict, filler: tuple[int, str, str] | None) -> list[dict]:
    """The rows of a cell: the results received, the rest filled in from ``filler`` (first row not run, status,
    message), each with the cell's columns and the warm-up's."""
    if filler is not None:
        start, status, message = filler
        for i in range(start, len(cell.keys)):
            results.setdefault(i, {"status": status, "message": message})
    warm_error = warm.pop("warmup_error", "")
    rows = []
    for i, (inst, rep) in enumerate(cell.keys):
        fields = dict(results.get(i, {"status": "failed", "message": "no result"}))
        if warm_error and fields.get("status") not in OK_STATUSES and "warm-up" not in fields.get("message", ""):
            fields["message"] = f"{fields.get('message', '')} (warm-up: {warm_error})".strip()
        rows.append({**cell.base, **cell.per_instance.get(inst, {}), "instance": inst, "repeat": rep, **warm, **fields})
    return rows


def check_common(repeats: int, warmup: int, time_limit: float, cell_budget: float) -> None:
    """Check the options every bench takes (``InputError`` / ``InputTypeError`` naming the bad one).

    Parameters
    ----------
    repeats : int
        At least 1.
    warmup : int
        At least 0.
    time_limit, cell_budget : float
        Positive.
    """
    check_int("repeats", repeats, low=1)
    check_int("warmup", warmup, low=0)
    check_float("time_limit", time_limit, low=0.0, low_open=True)
    check_float("cell_budget", cell_budget, low=0.0, low_open=True)


def _nonempty_tuple(sizes: Iterable, name: str, of: str) -> tuple:
    """``sizes`` as a non-empty tuple (``InputTypeError`` where it is no sequence of ``of``, ``InputError`` where
    it is empty)."""
    try:
        sizes = tuple(sizes)
    except TypeError:
        raise InputTypeError(f"{name} must be a sequence of {of}, got {sizes!r}") from None
    if not sizes:
        raise InputError(f"{name} must hold at least one size")
    return sizes


def check_sizes(sizes: Iterable[int], name: str = "sizes") -> tuple[int, ...]:
    """``sizes`` as a non-empty tuple of positive integers (``InputError`` naming ``name`` otherwise)."""
    return tuple(check_int(f"{name} (each size)", s, low=1) for s in _nonempty_tuple(sizes, name, "integers"))


def check_pairs(sizes: Iterable, name: str, what: str) -> tuple[tuple[int, int], ...]:
    """``sizes`` as a non-empty tuple of pairs of positive integers.

    Parameters
    ----------
    sizes : iterable
        Pairs, or integers ``k``: ``(k, k)`` when ``what`` is ``"(m, n)"``, else ``(k, 3000)``.
    name, what : str
        The option's name and what a pair is, for the error messages.
    """
    out = []
    for s in _nonempty_tuple(sizes, name, f"{what} pairs"):
        if isinstance(s, int | np.integer) and not isinstance(s, bool):
            s = (s, s) if what == "(m, n)" else (s, 3000)
        try:
            a, b = s
        except (TypeError, ValueError):
            raise InputError(f"{name} must hold {what} pairs, got {s!r}") from None
        out.append((check_int(f"{name} (each size)", a, low=1), check_int(f"{name} (each size)", b, low=1)))
    return tuple(out)


class _Progress:
    def __init__(self, total: int, desc: str, progress: bool | None) -> None:
        from tqdm import tqdm

        disable = None if progress is None else not progress  # None: only on a terminal
        self.bar = tqdm(total=total, desc=desc, unit="call", file=sys.stderr, disable=disable, dynamic_ncols=True)

    def cell(self, text: str) -> None:
        self.bar.set_postfix_str(text, refresh=True)

    def tick(self, n: int = 1) -> None:
        self.bar.update(n)

    def close(self) -> None:
        self.bar.close()


class Run:
    """Shared bookkeeping of one bench call: rows, metadata, checkpoint, progress.

    Parameters
    ----------
    bench : str
        The ``bench`` column and the run id's prefix.
    columns : mapping of str to str
        The table's columns (name -> pandas dtype), for :meth:`frame`.
    time_limit, cell_budget : float
        As in :func:`run_cell`.
    warmup : int
        Untimed calls per cell (recorded).
    command : str
        The command line to record.
    checkpoint : callable or None
        Called with the table so far after every cell.
    progress : bool or None
        Progress bar on stderr (``None``: only on a terminal).
    total : int
        Rows expected (the progress bar's length).
    """

    def __init__(self, bench: str, *, columns: dict[str, str], time_limit: float, cell_budget: float, warmup: int,
                 command: str, checkpoint, progress, total: int) -> None:
        self.bench = bench
        self.columns = dict(columns)
        now = datetime.now(UTC)
        self.meta = {
            "run_id": f"{bench}-{now:%Y%m%dT%H%M%SZ}-{uuid.uuid4().hex[:6]}",
            "timestamp": now.isoformat(timespec="seconds"),
            "bench": bench, "time_limit": float(time_limit), "cell_budget": float(cell_budget), "warmup_calls": warmup,
            **machine_info(), "command": command or "(python API)",
        }
        self.rows: list[dict] = []
        self.checkpoint = checkpoint
        self.time_limit, self.cell_budget = time_limit, cell_budget
        self.progress = _Progress(total, f"bench {bench}", progress)
        self.timed_out_at: dict[str, int] = {}

    def not_run(self, base: dict, keys: list, per_instance: dict, status: str, message: str) -> None:
        """Record the rows of ``keys`` as not run, with ``status`` and ``message``."""
        for inst, rep in keys:
            self.rows.append({**base, **per_instance.get(inst, {}), "instance": inst, "repeat": rep,
                              "status": status, "message": message})
        self.progress.tick(len(keys))

    def cell(self, cell: Cell, info) -> None:
        """Run (or record as unavailable / skipped) one cell."""
        if info is not None and not info.available:
            self.not_run(cell.base, cell.keys, cell.per_instance, "unavailable", info.reason or "unavailable")
        elif cell.solver in self.timed_out_at:
            self.not_run(cell.base, cell.keys, cell.per_instance, "skipped",
                         f"not run: timed out at the smaller size {self.timed_out_at[cell.solver]}")
        else:
            self.progress.cell(f"{cell.solver} @ {cell.size}")
            rows, timed_out = run_cell(cell, time_limit=self.time_limit, cell_budget=self.cell_budget,
                                        on_row=self.progress.tick)
            self.rows.extend(rows)
            if timed_out:
                self.timed_out_at[cell.solver] = cell.size
        if self.checkpoint is not None:
            self.checkpoint(self.frame())

    def frame(self):
        """The table so far (:func:`frame` of the rows with the run's metadata)."""
        return frame([{**self.meta, **r} for r in self.rows], self.columns)


def frame(rows: list[dict], cols: dict[str, str]):
    """The rows as a DataFrame with exactly the columns ``cols``, each of its dtype.

    Parameters
    ----------
    rows : list of dict
        Missing keys become ``""`` (str), ``-1`` (int64), NA (Int64, boolean),
        ``False`` (bool) or NaN (float64).
    cols : mapping of str to str
        Column name -> pandas dtype (``"str"``, ``"int64"``, ``"Int64"``,
        ``"bool"``, ``"boolean"``, ``"float64"``).

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd

    df = pd.DataFrame(rows, columns=list(cols))
    for c, dt in cols.items():
        if dt == "str":
            df[c] = df[c].map(lambda v: "" if v is None or (isinstance(v, float) and math.isnan(v)) else str(v))
            df[c] = df[c].astype("str")
        elif dt in ("int64", "Int64"):
            df[c] = pd.array(df[c].tolist(), dtype="Int64")
            if dt == "int64":
                df[c] = df[c].fillna(-1).astype("int64")
        elif dt == "bool":
            df[c] = df[c].fillna(False).astype(bool)
        elif dt == "boolean":
            df[c] = pd.array([None if v is None or (isinstance(v, float) and math.isnan(v)) else bool(v)
                              for v in df[c].tolist()], dtype="boolean")
        else:
            df[c] = pd.to_numeric(df[c], errors="coerce").astype("float64")
    return df


def _finish(run: Run):
    run.progress.close()
    return run.frame()


def guard(run: Run, body: Callable[[], None]):
    """Run ``body``; on an interrupt or error, hand the rows so far to the checkpoint first.

    Returns
    -------
    pandas.DataFrame
        The run's table (:meth:`Run.frame`) once ``body`` returned.
    """
    try:
        body()
    except BaseException:
        run.progress.close()
        if run.checkpoint is not None and run.rows:
            run.checkpoint(run.frame())
        raise
    return _finish(run)


def checked_limits(d: dict, repeats: int | None, warmup: int, time_limit: float | None,
            cell_budget: float | None) -> tuple[int, float, float]:
    """The repeats, time limit and cell budget asked for (``d``'s defaults where None), checked.

    Returns
    -------
    (int, float, float)
        ``repeats``, ``time_limit``, ``cell_budget``.
    """
    repeats = d["repeats"] if repeats is None else repeats
    time_limit = d["time_limit"] if time_limit is None else time_limit
    cell_budget = d["cell_budget"] if cell_budget is None else cell_budget
    check_common(repeats, warmup, time_limit, cell_budget)
    return repeats, time_limit, cell_budget
