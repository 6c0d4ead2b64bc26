"""Whether numba's on-disk cache holds a speed path's kernels, and the numpy seconds spent instead.

``path="auto"`` (:func:`otbench.engine.paths.auto_path`) weighs compiling the kernels of the
fastest path against running the numpy reference; it needs to know whether they are compiled
already. numba caches each kernel in its own index file (beside the source, in ``__pycache__``,
or under ``NUMBA_CACHE_DIR``), valid while the source file's time stamp and size and numba's
version are unchanged. After a path's kernels were compiled or loaded (the engine's warm-up),
:func:`record_warm` writes the names of the kernels that then hold code into a small file,
``otbench-kernels.json``, in numba's cache folder of the engine's kernels; :func:`cached` says
whether every kernel named there for a path still has a valid index (numba's own check).

The same file keeps the *rent*: the seconds that runs on the numpy reference path spent
instead of compiling (:func:`add_rent`, :func:`rent`), over processes, so that a command run
again and again compiles the kernels once the numpy runs have cost about as much as compiling
(the ski-rental rule, which never spends more than twice the better of the two choices).

Nothing here compiles or loads a kernel. Any problem with the file (absent, unreadable,
unwritable, another version) reads as "not cached" and "no rent": the run is the same either
way, only its speed differs.
"""

from __future__ import annotations

import json
import os
import tempfile

__all__ = ["MARKER", "cached", "record_warm", "rent", "process_rent", "add_rent", "cache_folder"]

#: The file's name, in numba's cache folder of :mod:`otbench.engine._kernels`.
MARKER = "otbench-kernels.json"

_RENT: dict[str, float] = {}  # rent by key in this process (where the file cannot be written)


def _modules():
    from . import _agent_kernels, _dot_kernels, _kernels, _motion_kernels, _plan_kernels, _turn_kernels

    mods = (_kernels, _plan_kernels, _turn_kernels, _agent_kernels, _motion_kernels, _dot_kernels)
    return mods if _kernels.AVAILABLE else ()


def _dispatchers() -> dict[str, object]:
    """Every numba kernel of the engine by ``module.name`` (none without numba)."""
    out = {}
    for mod in _modules():
        for name, v in vars(mod).items():
            if getattr(v, "_cache", None) is not None and hasattr(v, "signatures") and v.__module__ == mod.__name__:
                out[f"{mod.__name__.rsplit('.', 1)[-1]}.{name}"] = v
    return out


def cache_folder() -> str | None:
    """numba's cache folder of the engine's kernels (where :data:`MARKER` lives), or None without numba."""
    for d in _dispatchers().values():
        return d._cache.cache_path
    return None


def _read() -> dict:
    folder = cache_folder()
    if folder is None:
        return {}
    try:
        with open(os.path.join(folder, MARKER), encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, ValueError):
        return {}
    from . import _kernels

    ok = isinstance(data, dict) and data.get("numba") == _kernels.numba.__version__
    return data if ok else {}


def _write(data: dict) -> None:
    folder = cache_folder()
    if folder is None:
        return
    from . import _kernels

    data["numba"] = _kernels.numba.__version__
    try:
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".otbench-kernels-", suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=1, sort_keys=True)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, os.path.join(folder, MARKER))
    except OSError:  # (an unwritable cache: numba cannot cache there either)
        try:
            os.unlink(tmp)
        except (OSError, UnboundLocalError):
            pass


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _valid_index(dispatcher) -> bool:
    try:
        return bool(dispatcher._cache._cache_file._load_index())
    except Exception:  # (numba's private API changed, or an unreadable index: treat as not cached)
        return False


def cached(key: str) -> bool:
    """Whether numba's cache holds every kernel that the warm-up of ``key`` compiled or loaded."""
    names = _read().get("warm", {}).get(key)
    if not names:
        return False
    disp = _dispatchers()
    return all(n in disp and _valid_index(disp[n]) for n in names)


def record_warm(key: str) -> None:
    """After the warm-up of ``key``: name the kernels that hold code, if numba's cache has an index for each."""
    disp = _dispatchers()
    names = sorted(n for n, d in disp.items() if d.signatures)
    if not names or not all(_valid_index(disp[n]) for n in names):
        return  # (nothing cached: numba could not write its cache, or caching is off)
    data = _read()
    data.setdefault("warm", {})[key] = names
    data.get("rent", {}).pop(key, None)
    _write(data)


def rent(key: str) -> float:
    """Seconds that runs on the numpy reference path spent instead of compiling ``key``'s kernels."""
    return max(_RENT.get(key, 0.0), float(_read().get("rent", {}).get(key, 0.0)))


def process_rent(key: str) -> float:
    """``key``'s rent as this process knows it (no file read, no numba import)."""
    return _RENT.get(key, 0.0)


def add_rent(key: str, seconds: float, *, persist: bool = True) -> None:
    """Add ``seconds`` of a numpy reference run to ``key``'s rent (in this process, and in the file if ``persist``)."""
    if not persist:  # (a run that never imported numba: the file's folder is numba's to say)
        _RENT[key] = process_rent(key) + max(0.0, float(seconds))
        return
    total = rent(key) + max(0.0, float(seconds))
    _RENT[key] = total
    data = _read()
    data.setdefault("rent", {})[key] = total
    _write(data)
