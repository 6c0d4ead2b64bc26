"""The machine a bench runs on: CPU model, cores, load, commit and package versions (:func:`machine_info`)."""

from __future__ import annotations

import importlib.metadata
import os
import platform
from collections.abc import Iterable
from typing import Any

from ..provenance import provenance

__all__ = ["VERSION_PACKAGES", "MACHINE_COLUMNS", "machine_info"]

#: Distributions whose versions are recorded on every row (column name -> distribution).
VERSION_PACKAGES = {
    "otbench": "otbench", "numpy": "numpy", "scipy": "scipy", "pandas": "pandas", "pyarrow": "pyarrow",
    "numba": "numba", "cvxpy": "cvxpy", "clarabel": "clarabel", "osqp": "osqp", "scs": "scs",
    "highspy": "highspy", "pot": "POT", "matplotlib": "matplotlib",
}

_S, _I, _F = "str", "int64", "float64"

#: Machine and version columns, the same on every row of one bench call.
MACHINE_COLUMNS = {
    "python": _S, "platform": _S, "cpu": _S, "n_cores": _I, "cpu_affinity": _S, "load_avg_1min": _F,
    "git_commit": _S, "git_dirty": _S, "git_source": _S, "command": _S,
    **{name: _S for name in VERSION_PACKAGES},
}


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _ranges(values: Iterable[int]) -> str:
    vals = sorted(values)
    parts: list[str] = []
    i = 0
    while i < len(vals):
        j = i
        while j + 1 < len(vals) and vals[j + 1] == vals[j] + 1:
            j += 1
        parts.append(str(vals[i]) if i == j else f"{vals[i]}-{vals[j]}")
        i = j + 1
    return ",".join(parts)


def machine_info() -> dict[str, Any]:
    """The machine and the installed versions, as recorded on every row.

    Nothing heavy is imported: versions come from the installed distributions'
    metadata (``""`` when a package is not installed).

    Returns
    -------
    dict
        The keys of :data:`MACHINE_COLUMNS` except ``command`` (``python``, ``platform``, ``cpu`` (the model name from
        ``/proc/cpuinfo``), ``n_cores``, ``cpu_affinity`` (the CPUs this
        process may run on, e.g. ``"1"`` under ``taskset -c 1``),
        ``load_avg_1min``, ``git_commit``, ``git_dirty`` and ``git_source``
        (:func:`otbench.provenance.provenance`: the 40-hex commit, ``"true"``/``"false"`` and where they were
        found, each ``"unknown"`` when not found) and one entry per :data:`VERSION_PACKAGES`).
    """
    info: dict[str, Any] = {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "cpu": _cpu_model(),
        "n_cores": int(os.cpu_count() or 1),
        "cpu_affinity": _ranges(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else "",
        "load_avg_1min": float(os.getloadavg()[0]) if hasattr(os, "getloadavg") else float("nan"),
        **provenance().as_dict(),
    }
    for col, dist in VERSION_PACKAGES.items():
        try:
            info[col] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            info[col] = ""
    return info
