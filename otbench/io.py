"""Reading scenarios and samples, saving and loading results.

The numerics never touch the disk; this module is the only one that does.
Every file is written to a temporary name first and renamed into place, so a
failure half-way never leaves a truncated file where a good one was; files get
the permissions the umask gives. A run's files are written as one run by
:func:`otbench.outdir.write_run` (manifest, stale files removed, rescue folder
when a write fails).
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ._checks import check_points
from .errors import InputError, InputTypeError
from .result import STEP_COLUMNS, ContactEvent, ExplorationResult
from .scenario import Scenario

__all__ = ["load_samples", "load_scenario", "read_toml", "save_result", "load_result", "write_atomic",
           "result_writers", "summary_text"]


def write_atomic(path: Path, write: Callable[[Path], None]) -> None:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it to ``path``.

    The file gets the permissions the umask gives (``0644`` under umask ``022``).
    """
    from .outdir import file_mode

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        os.chmod(tmp, file_mode())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _csv_rows(path: Path, text: str) -> np.ndarray:
    """Parse ``x,y`` lines (one optional header line); errors name the 1-based line of the file."""
    rows = []
    first = True
    for lineno, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        parts = [v.strip() for v in line.split(",")]
        try:
            vals = [float(v) for v in parts]
        except ValueError:
            if first:
                first = False
                continue  # a header line
            raise InputError(f"samples file {str(path)!r}, line {lineno}: expected two numbers x,y, "
                             f"got {line.strip()[:60]!r}") from None
        first = False
        if len(vals) != 2:
            raise InputError(f"samples file {str(path)!r}, line {lineno}: expected two numbers x,y "
                             f"(shape (n, 2)), got {len(vals)} values")
        if not all(math.isfinite(v) for v in vals):
            raise InputError(f"samples file {str(path)!r}, line {lineno}: coordinates must be finite, "
                             f"got {line.strip()[:60]!r}")
        rows.append(vals)
    if not rows:
        raise InputError(f"samples file {str(path)!r} holds no sample points (it is empty or only a header)")
    return np.array(rows, dtype=np.float64)


def _read_npy(path: Path) -> np.ndarray:
    try:
        arr = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError) as exc:
        raise InputError(f"samples file {str(path)!r} could not be read as a .npy array: {exc}") from None
    if not isinstance(arr, np.ndarray) or arr.dtype.kind not in "iuf":
        kind = {"c": "complex numbers", "b": "booleans"}.get(getattr(arr, "dtype", np.dtype(object)).kind,
                                                             f"dtype {getattr(arr, 'dtype', type(arr).__name__)}")
        raise InputError(f"samples file {str(path)!r} holds {kind}; sample points must be real numbers")
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] == 0:
        raise InputError(f"samples file {str(path)!r} must hold an array of shape (n, 2) with n >= 1, "
                         f"got shape {arr.shape}")
    bad = ~np.isfinite(arr.astype(np.float64))
    if bad.any():
        j = int(np.argwhere(bad)[0, 0])
        raise InputError(f"samples file {str(path)!r}: coordinates must be finite; row {j} (0-based) is "
                         f"{arr[j].tolist()}")
    return arr.astype(np.float64)


def load_samples(path: str | os.PathLike, *, domain: tuple[float, float] | None = None) -> np.ndarray:
    """Read sample points from a ``.npy`` file or a CSV file (N rows of ``x,y``).

    A CSV may have one header line; blank lines are skipped. Errors name the
    file and, for a CSV, the 1-based line of the file.

    Parameters
    ----------
    path : path
        The file.
    domain : (float, float), optional
        When given, every point must lie in ``[0, width] x [0, height]``.

    Returns
    -------
    ndarray, shape (N, 2)
        Read-only float64 points.

    Raises
    ------
    ValueError
        When the file is missing, a folder, unreadable, empty, holds complex or
        non-numeric values, is not ``N x 2``, holds a non-finite value, or (with
        ``domain``) a point outside the domain.
    """
    path = Path(path)
    if path.is_dir():
        raise InputError(f"samples file {str(path)!r} is a folder, not a file")
    if not path.is_file():
        raise InputError(f"samples file {str(path)!r} does not exist")
    lines = None
    if path.suffix.lower() == ".npy":
        arr = _read_npy(path)
    else:
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"samples file {str(path)!r} could not be read as text: {exc}") from None
        arr = _csv_rows(path, text)
        lines = [i for i, ln in enumerate(text.splitlines(), start=1) if ln.strip()]
        lines = lines[len(lines) - len(arr):]  # drop the header's line
    if domain is not None:
        w, h = domain
        outside = (arr[:, 0] < 0) | (arr[:, 0] > w) | (arr[:, 1] < 0) | (arr[:, 1] > h)
        if outside.any():
            j = int(np.argmax(outside))
            where = f"line {lines[j]}" if lines is not None else f"row {j} (0-based)"
            raise InputError(f"samples file {str(path)!r}, {where}: point {arr[j].tolist()} is outside the "
                             f"domain [0, {w:g}] x [0, {h:g}]")
    try:
        return check_points(f"samples file {str(path)!r}", arr)
    except TypeError as exc:
        raise InputError(str(exc)) from None


def read_toml(path: str | os.PathLike, what: str = "config file") -> dict[str, Any]:
    """Parse a TOML file; a missing file or bad TOML is one ValueError naming ``what`` and the path."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{what} {str(path)!r} does not exist")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{what} {str(path)!r} is not valid TOML: {exc}") from None


def load_scenario(path: str | os.PathLike) -> Scenario:
    """Read a scenario from a TOML file (see :meth:`Scenario.from_dict` for the keys).

    A relative ``samples_file`` is taken relative to the TOML file's folder.
    """
    path = Path(path)
    data = read_toml(path, "config file")
    sf = data.get("samples_file")
    if isinstance(sf, str) and not os.path.isabs(sf):
        data["samples_file"] = str((path.parent / sf).resolve())
    try:
        return Scenario.from_dict(data)
    except (TypeError, ValueError) as exc:
        raise type(exc)(f"config file {str(path)!r}: {exc}") from None


def _json_default(o: Any) -> Any:
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    raise InputTypeError(f"not JSON serialisable: {type(o).__name__}")


def _clean(o: Any) -> Any:
    """Replace non-finite floats by strings so the JSON is strict."""
    if isinstance(o, float) and not math.isfinite(o):
        return "nan" if math.isnan(o) else ("inf" if o > 0 else "-inf")
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_clean(v) for v in o]
    return o


def _save_npy(path: Path, arr: np.ndarray) -> None:
    with open(path, "wb") as fh:
        np.save(fh, arr, allow_pickle=False)


def _arrow(v):
    """A pyarrow array over a numpy column's buffer, or of a list of strings.

    ``pyarrow.array`` imports pandas (0.15 s) to ask whether its argument is a
    pandas object; building from buffers does not.
    """
    import pyarrow as pa

    if isinstance(v, np.ndarray):
        if v.dtype == np.bool_:
            bits = np.packbits(np.ascontiguousarray(v, dtype=np.uint8), bitorder="little")
            return pa.Array.from_buffers(pa.bool_(), len(v), [None, pa.py_buffer(bits)])
        v = np.ascontiguousarray(v)
        return pa.Array.from_buffers(pa.from_numpy_dtype(v.dtype), len(v), [None, pa.py_buffer(v)])
    data = [str(x).encode("utf-8") for x in v]
    offsets = np.zeros(len(data) + 1, dtype=np.int32)
    np.cumsum([len(d) for d in data], out=offsets[1:])
    return pa.Array.from_buffers(pa.string(), len(data), [None, pa.py_buffer(offsets), pa.py_buffer(b"".join(data))])


def _table(columns: dict):
    """A pyarrow table from numpy columns and lists of strings (no pandas: it is slow to import)."""
    import pyarrow as pa

    return pa.Table.from_arrays([_arrow(v) for v in columns.values()], names=list(columns))


def _write_parquet(path: Path, columns: dict) -> None:
    import pyarrow.parquet as pq

    pq.write_table(_table(columns), path)


def _write_csv(path: Path, columns: dict) -> None:
    import pyarrow.csv as pcsv

    pcsv.write_csv(_table(columns), path)


def summary_text(result: ExplorationResult, extra: dict[str, Any] | None = None) -> str:
    """The run's ``summary.json`` text: :meth:`ExplorationResult.summary` plus ``extra`` keys (strict JSON)."""
    summary = result.summary()
    if extra:
        summary.update(extra)
    return json.dumps(_clean(summary), indent=2, default=_json_default) + "\n"


def result_writers(result: ExplorationResult, extra: dict[str, Any] | None = None) -> dict[str, Callable[[Path], None]]:
    """What :func:`save_result` writes, as file name -> ``write(path)`` (for :func:`otbench.outdir.write_run`).

    ``extra`` holds keys added to ``summary.json`` (e.g. the CLI's ``compile_seconds``).
    """
    steps = {c: result.steps[c] for c in STEP_COLUMNS}
    contacts = {
        "step": np.array([e.step for e in result.contacts], dtype=np.int64),
        "agent": np.array([e.agent for e in result.contacts], dtype=np.int64),
        "members": [" ".join(map(str, e.members)) for e in result.contacts],
    }
    text = summary_text(result, extra)
    writers: dict[str, Callable[[Path], None]] = {
        "summary.json": lambda p: p.write_text(text, encoding="utf-8"),
        "steps.parquet": lambda p: _write_parquet(p, steps),
        "steps.csv": lambda p: _write_csv(p, steps),
        "contacts.csv": lambda p: _write_csv(p, contacts),
    }
    for name, arr in (("samples", result.samples), ("final_weights", result.final_weights),
                      ("depleted_at", result.depleted_at)):
        writers[f"{name}.npy"] = lambda p, a=arr: _save_npy(p, a)
    return writers


def save_result(result: ExplorationResult, out_dir: str | os.PathLike) -> dict[str, Path]:
    """Write a result to ``out_dir`` as one run (see :func:`otbench.outdir.write_run`).

    Files: ``summary.json`` (the summary, scenario included), ``steps.parquet``
    and ``steps.csv`` (the per-step table), ``contacts.csv`` (contact events),
    ``samples.npy``, ``final_weights.npy`` and ``depleted_at.npy``, and
    ``manifest.json`` listing them. Files an earlier otbench run wrote into
    ``out_dir`` that this one does not are removed; other files are kept.

    Returns
    -------
    dict of str to Path
        What was written, by kind.

    Raises
    ------
    otbench.outdir.OutputError
        When a write failed (the message names the rescue folder).
    """
    from .outdir import write_run

    paths = write_run(out_dir, result_writers(result), "save_result")
    return {_KIND.get(name, name): path for name, path in paths.items()}


_KIND = {"summary.json": "summary", "steps.parquet": "steps_parquet", "steps.csv": "steps_csv",
         "contacts.csv": "contacts", "samples.npy": "samples", "final_weights.npy": "final_weights",
         "depleted_at.npy": "depleted_at"}


def load_result(out_dir: str | os.PathLike) -> ExplorationResult:
    """Read back a result written by :func:`save_result`."""
    import pandas as pd

    out = Path(out_dir)
    summary_path = out / "summary.json"
    if not summary_path.is_file():
        raise InputError(f"{str(out)!r} holds no summary.json: not a saved result")
    summary = json.loads(summary_path.read_text(encoding="utf-8"))
    scenario = Scenario.from_dict(summary["scenario"])
    parquet = out / "steps.parquet"
    frame = pd.read_parquet(parquet) if parquet.is_file() else pd.read_csv(out / "steps.csv")
    steps = {}
    for c in STEP_COLUMNS:
        a = frame[c].to_numpy().copy()
        a.setflags(write=False)
        steps[c] = a
    cf = pd.read_csv(out / "contacts.csv", dtype={"members": str}, keep_default_na=False)
    contacts = tuple(
        ContactEvent(int(s), int(a), tuple(int(v) for v in m.split()))
        for s, a, m in zip(cf["step"], cf["agent"], cf["members"])
    )

    def arr(name: str) -> np.ndarray:
        a = np.load(out / f"{name}.npy", allow_pickle=False)
        a.setflags(write=False)
        return a

    return ExplorationResult(
        scenario=scenario,
        solver=summary["solver"],
        samples=arr("samples"),
        T=int(summary["T"]),
        steps_per_agent=tuple(int(s) for s in summary["steps_per_agent"]),
        status=summary["status"],
        message=summary["message"],
        steps=steps,
        contacts=contacts,
        final_weights=arr("final_weights"),
        depleted_at=arr("depleted_at"),
        timings={k: float(v) for k, v in summary["timings"].items()},
        path=str(summary.get("path", "")),
        path_reason=str(summary.get("path_reason", "")),
    )
