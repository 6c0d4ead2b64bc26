"""Whether a speed path's compiled kernels are ready: loaded in this process, in numba's on-disk cache, or not.

``path="auto"`` (:func:`otbench.engine.paths.auto_path`) takes the fastest path when its kernels
need no compiling. :func:`state` says which of three cases holds for a *kernel set* (the key of
:func:`kernel_key`: the path, the readings, planner and strategy that choose which kernels a run
calls), by reading files and public attributes only, never numba's private API:

``"loaded"``
    every kernel the manifest (below) names for the set holds compiled code in this process
    (numba's public ``Dispatcher.signatures``), as after a warm-up or a run in this process (where
    numba has no writable cache there is no manifest, so a set is never "loaded": every run then
    decides as for "absent", the same way each time);
``"cached"``
    the set's manifest entry (below) is valid: numba's index file of every kernel of the set exists
    where numba keeps it, is no older than the kernels' sources (numba stamps an index with its
    source's modification time), and the sources' content, numba's and Python's versions are those
    the entry was written with (each index compared with its own kernel's source: a recompiled module does
    not make the others' indexes stale);
``"absent"``
    anything else: nothing was warmed up here, the cache was deleted, a kernel's source changed,
    another numba, or no writable cache (numba then compiles in memory only).

The manifest, ``otbench-kernels.json``, is this project's own file. After the engine compiled or
loaded a kernel set (:func:`otbench.engine.loop.explore`'s warm-up, or :func:`otbench.warmup`),
:func:`record` writes into it the names of the set's kernels (every engine kernel that then holds
code in the process: a superset of the set's, which can only make "cached" stricter) and the paths of their index files
(``<module>.<function>-<line>.py<X><Y>.nbi``, found by name in the folders numba caches in, in
numba's documented order: ``$NUMBA_CACHE_DIR/<folder's name>_<sha1 of the folder>`` where that is set, and
then only there; else the ``__pycache__`` beside the kernel's source, then the user-wide
``~/.cache/numba/<name>_<sha1>``; the step LP's kernels, :mod:`otbench.steplp_kernels`, sit one folder up from the
engine's), with the sha-256 of
the kernels' sources and the two versions. It lives in the folder of the engine's index files, so deleting
numba's cache deletes it too. Reading it imports nothing (numba's version comes from the package's
metadata): a run that takes the numpy path never imports numba.

Nothing here compiles or loads a kernel. A wrong answer costs time only (a run that compiles
after all, or runs on numpy), never a different run: every path gives the same run.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import tempfile
from pathlib import Path

__all__ = ["MANIFEST", "STATES", "kernel_key", "numba_available", "state", "on_disk", "loaded", "record", "manifest_folder",
           "cache_folders", "source_digest"]

#: The manifest's file name, in the folder of numba's index files of the engine's kernels.
MANIFEST = "otbench-kernels.json"

#: What :func:`state` returns, readiest first.
STATES = ("loaded", "cached", "absent")

#: The modules of the kernels an engine run calls (their sources are hashed into the manifest): the engine's, and
#: the step LP's below it (:mod:`otbench.steplp_kernels`). ``_kernels`` only gathers the others' names.
KERNEL_MODULES = ("otbench.steplp_kernels", "otbench.engine._near_kernels", "otbench.engine._brute_kernels",
                  "otbench.engine._view_kernels", "otbench.engine._grid_kernels", "otbench.engine._plan_kernels",
                  "otbench.engine._turn_kernels", "otbench.engine._agent_kernels", "otbench.engine._motion_kernels",
                  "otbench.engine._dot_kernels")

_ENGINE = Path(__file__).resolve().parent
_ROOT = _ENGINE.parent.parent  # (the folder that holds the otbench package)
_FORMAT = 1


def _source(module: str) -> Path:
    """The source file of the kernel module ``module`` (found without importing it)."""
    return _ROOT.joinpath(*module.split(".")).with_suffix(".py")


def kernel_key(scenario, path: str, strategy, planner: str) -> str:
    """The kernel set a run calls: its path and the readings, planner and strategy that choose its kernels."""
    rd = scenario.readings
    return "|".join(map(str, (path, rd.neighbours, rd.comm != "off", scenario.h >= 6, planner, strategy.name)))


def numba_available() -> bool:
    """Whether the kernels can run here: numba is installed and ``OTBENCH_DISABLE_NUMBA`` is unset (or "0").

    Found without importing numba (``importlib.util.find_spec``)."""
    import importlib.util

    if os.environ.get("OTBENCH_DISABLE_NUMBA", "") not in ("", "0"):
        return False
    return importlib.util.find_spec("numba") is not None


def cache_folders() -> list[Path]:
    """The folders numba may cache the engine's kernels in, in numba's documented order of lookup (the manifest's)."""
    return _folders_of(_ENGINE)


def _folders_of(source_folder: Path) -> list[Path]:
    """The folders numba may cache the kernels of the sources in ``source_folder`` in, in its order of lookup."""
    tag = f"{source_folder.name}_{hashlib.sha1(str(source_folder).encode()).hexdigest()}"
    if os.environ.get("NUMBA_CACHE_DIR"):  # (numba then caches there and nowhere else)
        return [Path(os.environ["NUMBA_CACHE_DIR"]) / tag]
    out = [source_folder / "__pycache__"]
    home = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    out.append(Path(home) / "numba" / tag)
    return out


def source_digest() -> str:
    """sha-256 of the engine's kernel sources, numba's version and Python's (what the manifest is valid for)."""
    from importlib.metadata import PackageNotFoundError, version

    h = hashlib.sha256()
    for name in KERNEL_MODULES:
        h.update(_source(name).read_bytes())
    try:
        h.update(version("numba").encode())
    except PackageNotFoundError:
        return ""
    h.update(f"{sys.version_info[0]}.{sys.version_info[1]}{getattr(sys, 'abiflags', '')}".encode())
    return h.hexdigest()


def _manifest() -> tuple[Path | None, dict]:
    """The first manifest found in :func:`cache_folders` and its content (``{}`` where none is readable)."""
    for folder in cache_folders():
        try:
            data = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if isinstance(data, dict) and data.get("format") == _FORMAT:
            return folder, data
    return None, {}


def manifest_folder() -> Path | None:
    """The folder of the manifest (numba's cache folder of the engine's kernels), or None where there is none."""
    return _manifest()[0]


def on_disk(key: str) -> bool:
    """Whether numba's on-disk cache holds every kernel of ``key`` for these sources and versions (the manifest)."""
    _, data = _manifest()
    entry = data.get("keys", {}).get(key)
    if not entry or not entry.get("index") or data.get("sources") != source_digest():
        return False
    names, index = entry.get("kernels", []), entry["index"]
    by_stem = {m.rsplit(".", 1)[-1]: m for m in KERNEL_MODULES}
    if len(names) != len(index) or any(n.split(".", 1)[0] not in by_stem for n in names):
        return False
    try:  # (numba stamps an index with its own source's mtime: an index older than that source is stale)
        return all(os.stat(p).st_mtime >= os.stat(_source(by_stem[n.split(".", 1)[0]])).st_mtime
                   for n, p in zip(names, index))
    except OSError:
        return False


def _dispatchers() -> dict[str, object]:
    """The engine run's numba kernels by ``module.function`` (those of :data:`KERNEL_MODULES`, made by
    :func:`otbench._jit.jit`)."""
    import importlib

    from .. import _jit

    if not _jit.AVAILABLE:
        return {}
    for m in KERNEL_MODULES:
        importlib.import_module(m)
    return {f"{d.py_func.__module__.rsplit('.', 1)[-1]}.{d.py_func.__name__}": d
            for d in _jit.JITTED if d.py_func.__module__ in KERNEL_MODULES}


def loaded(key: str) -> bool:
    """Whether every kernel the manifest names for ``key`` holds compiled code in this process (no import)."""
    if not any(m in sys.modules for m in KERNEL_MODULES):  # (none imported: numba was not, nothing compiled)
        return False
    _, data = _manifest()
    names = data.get("keys", {}).get(key, {}).get("kernels")
    if not names:
        return False
    disp = _dispatchers()
    return all(n in disp and disp[n].signatures for n in names)


def state(key: str) -> str:
    """``"loaded"``, ``"cached"`` or ``"absent"`` for the kernel set ``key`` (the module docstring says how)."""
    if loaded(key):
        return "loaded"
    return "cached" if on_disk(key) else "absent"


def _index_file(d) -> Path | None:
    """numba's index file of the kernel ``d``, by its documented name, in the first folder that holds one."""
    f = d.py_func
    source = Path(f.__code__.co_filename).resolve()
    prefix = f"{source.stem}.{f.__qualname__}-{f.__code__.co_firstlineno}.py"
    for folder in _folders_of(source.parent):
        try:
            hits = sorted(p for p in folder.glob(prefix + "*.nbi"))
        except OSError:
            continue
        if hits:
            return hits[0]
    return None


def record(key: str) -> Path | None:
    """After ``key``'s kernels were compiled or loaded: write their names and index files into the manifest.

    Returns the manifest's folder, or None where numba keeps no index for some kernel (no writable cache)."""
    disp = _dispatchers()
    names = sorted(n for n, d in disp.items() if d.signatures)
    index = [_index_file(disp[n]) for n in names]
    if not names or None in index:
        return None
    engine = [p.parent for n, p in zip(names, index) if disp[n].py_func.__module__.startswith(__package__ + ".")]
    folder = engine[0] if engine else index[0].parent  # (the manifest lives beside the engine's index files)
    old_folder, data = _manifest()
    if old_folder != folder or data.get("sources") != source_digest():
        data = {}
    data.update(format=_FORMAT, sources=source_digest())
    data.setdefault("keys", {})[key] = {"kernels": names, "index": [str(p) for p in index]}
    _write(folder / MANIFEST, data)
    return folder


def _write(path: Path, data: dict) -> None:
    """Write ``data`` to ``path`` by a rename (an unwritable folder leaves things as they were)."""
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".otbench-kernels-", suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=1, sort_keys=True)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, path)
    except OSError:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass
