"""Reading scenarios and samples, saving and loading results.

The numerics never touch the disk; this module is the only one that does.
Every file is written to a temporary name first and renamed into place, so a
failure half-way never leaves a truncated file where a good one was.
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
from .result import STEP_COLUMNS, ContactEvent, ExplorationResult
from .scenario import Scenario

__all__ = ["load_samples", "load_scenario", "read_toml", "save_result", "load_result", "write_atomic"]


def write_atomic(path: Path, write: Callable[[Path], None]) -> None:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def load_samples(path: str | os.PathLike) -> np.ndarray:
    """Read sample points from a ``.npy`` file or a CSV file (N rows of ``x,y``).

    A CSV may have one header line. Raises ``ValueError`` naming the file when
    it is missing, unreadable, or not an ``N x 2`` array of finite numbers.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"samples file {str(path)!r} does not exist")
    try:
        if path.suffix.lower() == ".npy":
            arr = np.load(path, allow_pickle=False)
        else:
            with open(path, encoding="utf-8") as fh:
                first = fh.readline()
            try:
                [float(v) for v in first.replace(",", " ").split()]
                skip = 0
            except ValueError:
                skip = 1
            arr = np.loadtxt(path, delimiter=",", skiprows=skip, ndmin=2)
    except (OSError, ValueError) as exc:
        raise ValueError(f"samples file {str(path)!r} could not be read as numbers: {exc}") from None
    try:
        return check_points(f"samples file {str(path)!r}", arr)
    except TypeError as exc:
        raise ValueError(str(exc)) from None


def read_toml(path: str | os.PathLike, what: str = "config file") -> dict[str, Any]:
    """Parse a TOML file; a missing file or bad TOML is one ValueError naming ``what`` and the path."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{what} {str(path)!r} does not exist")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{what} {str(path)!r} is not valid TOML: {exc}") from None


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
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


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


def save_result(result: ExplorationResult, out_dir: str | os.PathLike) -> dict[str, Path]:
    """Write a result to ``out_dir``.

    Files: ``summary.json`` (the summary, scenario included), ``steps.parquet``
    and ``steps.csv`` (the per-step table), ``contacts.csv`` (contact events),
    ``samples.npy``, ``final_weights.npy`` and ``depleted_at.npy``.

    Returns
    -------
    dict of str to Path
        What was written, by kind.
    """
    out = Path(out_dir)
    frame = result.to_frame()
    written = {
        "summary": out / "summary.json",
        "steps_parquet": out / "steps.parquet",
        "steps_csv": out / "steps.csv",
        "contacts": out / "contacts.csv",
        "samples": out / "samples.npy",
        "final_weights": out / "final_weights.npy",
        "depleted_at": out / "depleted_at.npy",
    }
    write_atomic(written["steps_parquet"], lambda p: frame.to_parquet(p, index=False))
    write_atomic(written["steps_csv"], lambda p: frame.to_csv(p, index=False))
    write_atomic(written["contacts"], lambda p: result.contacts_frame().to_csv(p, index=False))
    for key, arr in (
        ("samples", result.samples),
        ("final_weights", result.final_weights),
        ("depleted_at", result.depleted_at),
    ):
        write_atomic(written[key], lambda p, a=arr: _save_npy(p, a))
    text = json.dumps(_clean(result.summary()), indent=2, default=_json_default) + "\n"
    write_atomic(written["summary"], lambda p: p.write_text(text, encoding="utf-8"))
    return written


def load_result(out_dir: str | os.PathLike) -> ExplorationResult:
    """Read back a result written by :func:`save_result`."""
    import pandas as pd

    out = Path(out_dir)
    summary_path = out / "summary.json"
    if not summary_path.is_file():
        raise ValueError(f"{str(out)!r} holds no summary.json: not a saved result")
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
    )
