"""Bench tables on disk and their summaries: parquet / CSV, medians per group, slopes side by side.

Also the markdown helpers the reports share (:func:`md_table`, :func:`machine_md`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..provenance import provenance_text
from .benches import BENCHES, table_columns
from .harness import OK_STATUSES
from .slopes import fit_slopes

__all__ = ["default_report_dir", "write_table", "read_table", "load_tables", "format_seconds", "status_text",
           "summary_table", "slopes_table", "md_table", "machine_md"]


def default_report_dir() -> Path:
    """``results/bench/`` of the checkout this package runs from (the committed full report)."""
    return Path(__file__).resolve().parents[2] / "results" / "bench"


def write_table(table, out_dir: str | os.PathLike, name: str | None = None) -> dict[str, Path]:
    """Write ``table`` as ``<name>.parquet`` and ``<name>.csv`` in ``out_dir``, atomically.

    ``name`` defaults to the table's bench. Returns the paths by kind.
    """
    from ..io import write_atomic

    out = Path(out_dir)
    name = name or str(table["bench"].iloc[0])
    paths = {"parquet": out / f"{name}.parquet", "csv": out / f"{name}.csv"}
    write_atomic(paths["parquet"], lambda p: table.to_parquet(p, index=False))
    write_atomic(paths["csv"], lambda p: table.to_csv(p, index=False))
    return paths


def read_table(path: str | os.PathLike, bench: str | None = None):
    """Read a bench table from a ``.parquet`` or ``.csv`` file, or from the folder holding it.

    A CSV is given the table's dtypes back. Raises ``ValueError`` when there is no table.
    """
    import pandas as pd

    path = Path(path)
    if path.is_dir():
        names = [bench] if bench else list(BENCHES)
        for b in names:
            for ext in ("parquet", "csv"):
                if (path / f"{b}.{ext}").is_file():
                    return read_table(path / f"{b}.{ext}")
        raise InputError(f"{str(path)!r} holds no bench table ({', '.join(f'{b}.parquet' for b in names)})")
    if not path.is_file():
        raise InputError(f"bench table {str(path)!r} does not exist")
    if path.suffix == ".parquet":
        return pd.read_parquet(path)
    text_cols = {c for b in BENCHES for c, dt in table_columns(b).items() if dt == "str"}
    df = pd.read_csv(path, keep_default_na=False, na_values=[""], dtype={c: str for c in text_cols})
    b = str(df["bench"].iloc[0]) if len(df) else (bench or "steplp")
    for c, dt in table_columns(b).items():
        if c not in df:
            continue
        if dt == "str":
            df[c] = df[c].fillna("").astype("str")
        elif dt == "boolean":
            df[c] = df[c].map(lambda v: pd.NA if pd.isna(v) else str(v).lower() == "true").astype("boolean")
        elif dt == "bool":
            df[c] = df[c].map(lambda v: str(v).lower() == "true").astype(bool)
        else:
            df[c] = df[c].astype(dt)
    return df


def load_tables(path: str | os.PathLike | None = None) -> dict[str, Any]:
    """Every bench table under ``path``: ``path/<bench>.parquet`` or ``path/<bench>/<bench>.parquet``.

    ``path`` defaults to :func:`default_report_dir`. Returns ``{bench: DataFrame}``
    in :data:`~otbench.bench.BENCHES` order; ``ValueError`` when none is found.
    """
    root = Path(path) if path is not None else default_report_dir()
    found = {}
    for b in BENCHES:
        for folder in (root, root / b):
            if any((folder / f"{b}.{e}").is_file() for e in ("parquet", "csv")):
                found[b] = read_table(folder, b)
                break
    if not found:
        raise InputError(f"no bench table under {str(root)!r} (run `otbench bench steplp|explore|all --out {root}`, or `otbench bench transport --out {root}`)")
    return found


# ---------------------------------------------------------------------------
# Summaries


def format_seconds(s: float) -> str:
    """``s`` seconds as text with a unit (µs, ms, s), three significant digits."""
    if s is None or not np.isfinite(s):
        return "-"
    if s < 1e-3:
        return f"{s * 1e6:.3g} µs"
    if s < 1:
        return f"{s * 1e3:.3g} ms"
    return f"{s:.3g} s"


def status_text(counts: Mapping[str, int]) -> str:
    """Status counts as text, most frequent first (e.g. ``"optimal 14, skipped 6"``)."""
    return ", ".join(f"{k} {v}" for k, v in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


def summary_table(table, *, by: Sequence[str] = ("solver", "size"), y: str = "seconds"):
    """Per group: rows, measured rows, median, quartiles, min and max of ``y``, and the status counts.

    Returns
    -------
    pandas.DataFrame
        Columns: the ``by`` columns, ``rows``, ``measured``, ``median``,
        ``q25``, ``q75``, ``min``, ``max`` (over the measured rows,
        :data:`~otbench.bench.OK_STATUSES`) and ``statuses`` (e.g.
        ``"optimal 14, skipped 6"``).
    """
    import pandas as pd

    by = list(by)
    out = []
    for key, g in table.groupby(by, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        ok = g.loc[g["status"].isin(OK_STATUSES), y].astype(float)
        ok = ok[np.isfinite(ok)]
        out.append({**dict(zip(by, key)), "rows": len(g), "measured": len(ok),
                    "median": ok.median() if len(ok) else np.nan, "q25": ok.quantile(0.25) if len(ok) else np.nan,
                    "q75": ok.quantile(0.75) if len(ok) else np.nan, "min": ok.min() if len(ok) else np.nan,
                    "max": ok.max() if len(ok) else np.nan,
                    "statuses": status_text(g["status"].value_counts().to_dict())})
    return pd.DataFrame(out, columns=[*by, "rows", "measured", "median", "q25", "q75", "min", "max", "statuses"])


def slopes_table(table, *, by: str | Sequence[str] = "solver", y: str = "seconds", tail: int = 3):
    """Slopes over every measured size and over the ``tail`` largest ones, side by side.

    Returns
    -------
    pandas.DataFrame
        The ``by`` columns, ``slope``, ``r2``, ``n_sizes``, ``size_min``,
        ``size_max`` (all sizes), and ``slope_tail``, ``tail_min``,
        ``tail_max`` (the largest ``tail`` sizes).
    """
    by = [by] if isinstance(by, str) else list(by)
    full = fit_slopes(table, by=by, y=y)
    t = fit_slopes(table, by=by, y=y, tail=tail)[[*by, "slope", "size_min", "size_max"]]
    t = t.rename(columns={"slope": "slope_tail", "size_min": "tail_min", "size_max": "tail_max"})
    return full.drop(columns=["intercept"]).merge(t, on=by, how="left")


def md_table(header: Sequence[str], rows: Sequence[Sequence[Any]], align: str | None = None) -> str:
    """A markdown table.

    Parameters
    ----------
    header : sequence
        The column headings.
    rows : sequence of sequences
        The cells, as they should print.
    align : str, optional
        One letter per column, ``"l"`` or ``"r"`` (default: the first left, the rest right).

    Returns
    -------
    str
    """
    align = align or ("l" + "r" * (len(header) - 1))
    sep = ["---:" if a == "r" else "---" for a in align]
    lines = ["| " + " | ".join(str(h) for h in header) + " |", "| " + " | ".join(sep) + " |"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def machine_md(tables: Mapping[str, Any]) -> str:
    """The machine lines of a report (markdown bullets): CPU, load, code, versions, and each table's run.

    Parameters
    ----------
    tables : mapping of str to DataFrame
        ``{name: table}`` of bench tables (each with the machine columns); the first one's machine is described.

    Returns
    -------
    str
    """
    first = next(iter(tables.values())).iloc[0]
    loads = ", ".join(f"{b} {float(t['load_avg_1min'].iloc[0]):.2f}" for b, t in tables.items())
    versions = ", ".join(f"{k} {first[k]}" for k in ("numpy", "scipy", "pandas", "numba", "cvxpy", "clarabel",
                                                       "osqp", "scs", "highspy", "pot") if first.get(k))
    pinned = str(first["cpu_affinity"])
    lines = [
        (f"- Machine: {first['cpu']}, {int(first['n_cores'])} cores, the benches pinned to CPU {pinned} "
         f"(affinity of the process); {first['platform']}; Python {first['python']}."),
        f"- Load average (1 min) at the start of each bench: {loads}.",
        f"- Code: otbench {first['otbench']}, {provenance_text(first)}.",
        f"- Versions: {versions}.",
    ]
    for b, t in tables.items():
        lines.append(f"- `{b}`: run `{t['run_id'].iloc[0]}` started {t['timestamp'].iloc[0]}, "
                     f"command `{t['command'].iloc[0]}`.")
    return "\n".join(lines)
