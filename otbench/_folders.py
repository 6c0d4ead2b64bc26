"""Folder registries: a folder of plug-in files *is* the registry (benchopt's pattern).

Every ``<folder>/<file>.py`` not starting with ``_`` is loaded and its class
``attr`` (or each class in its list ``attr_list``) is registered under its
``name``. :mod:`otbench.registry` (per-step and transport solvers) and
:mod:`otbench.engine.strategy` (exploration strategies) both load this way.

A registry may also name *kind subfolders* (``kinds``: subfolder name -> base class): then
``<folder>/<kind>/<file>.py`` is loaded too, and its classes must subclass that kind's base
(``solvers/step/`` holds per-step solvers, ``solvers/transport/`` transport solvers); a file
directly in ``<folder>`` may hold any of the bases (its kind is read from the class).
"""

from __future__ import annotations

import functools
import importlib.util
import os
import sys
from pathlib import Path

from .errors import InputTypeError

__all__ = ["folders", "load_classes", "scan"]


def folders(package: str, source: Path, env: str) -> list[Path]:
    """The folders to search: the installed ``package``, else the checkout's ``source``, then those in ``env``.

    Found once per process for each value of ``env`` (finding the package's folder and resolving paths
    cost about 0.3 ms, and every run of the engine looks up its solver and strategy).
    """
    return list(_folders(package, source, env, os.environ.get(env, "")))


@functools.lru_cache(maxsize=64)
def _folders(package: str, source: Path, env: str, env_value: str) -> tuple[Path, ...]:
    dirs: list[Path] = []
    try:
        spec = importlib.util.find_spec(package)
    except (ImportError, ValueError):
        spec = None
    if spec is not None and spec.submodule_search_locations:
        dirs.extend(Path(p) for p in spec.submodule_search_locations)
    if not dirs and source.is_dir():
        dirs.append(source)
    for extra in env_value.split(os.pathsep):
        if extra.strip():
            dirs.append(Path(extra))
    seen: list[Path] = []
    for d in dirs:
        if d.resolve() not in [s.resolve() for s in seen]:
            seen.append(d)
    return tuple(seen)


def load_classes(path: Path, prefix: str, base: type | tuple[type, ...], attr: str, attr_list: str,
                 kind: str | None = None) -> list[type]:
    """The plug-in classes of one file (``ImportError``/``TypeError`` if it is broken); ``base``: one class or
    a tuple of them, as :func:`issubclass` takes; ``kind``: the kind subfolder the file lies in, if any (named
    in the message when a class is of the wrong base)."""
    # (a name no import uses; a file in a kind subfolder is also named by the folder above it, so that
    # ``solvers/transport/emd.py`` and a drop-in folder ``transport/`` holding ``emd.py`` do not share one)
    parents = f"{path.parent.parent.name}_{path.parent.name}" if kind is not None else path.parent.name
    modname = f"otbench.{prefix}.{parents}_{path.stem}".replace("-", "_")
    spec = importlib.util.spec_from_file_location(modname, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[modname] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        sys.modules.pop(modname, None)
        raise
    classes = getattr(module, attr_list, None)
    if classes is None:
        cls = getattr(module, attr, None)
        classes = [] if cls is None else [cls]
    for cls in classes:
        if not (isinstance(cls, type) and issubclass(cls, base)) or not cls.name:
            names = " or ".join(f"{b.__module__}.{b.__name__}" for b in (base if isinstance(base, tuple) else (base,)))
            where = f" (a file in the {kind}/ folder holds {kind} plug-ins only)" if kind is not None else ""
            raise InputTypeError(f"{path}: {attr} must subclass {names} and set a name{where}")
    return list(classes)


def _files(d: Path, base: type | tuple[type, ...], kinds: dict[str, type] | None):
    """``(path, base it must subclass, kind or None)`` for each plug-in file of folder ``d``, in order:
    the files directly in ``d``, then those of each kind subfolder."""
    for path in sorted(d.glob("*.py")):
        yield path, base, None
    for kind, kind_base in (kinds or {}).items():
        for path in sorted((d / kind).glob("*.py")):
            yield path, kind_base, kind


def scan(dirs: tuple[Path, ...], prefix: str, base: type | tuple[type, ...], attr: str, attr_list: str,
         kinds: dict[str, type] | None = None):
    """``(found, broken)``: ``name -> (class, path)`` and ``name -> why it failed to load``.

    ``kinds`` (subfolder name -> base class): also load ``<folder>/<kind>/*.py``, whose classes must
    subclass that kind's base; without it only the files directly in each folder are loaded.
    """
    found: dict[str, tuple[type, Path]] = {}
    broken: dict[str, str] = {}
    for d in dirs:
        for path, need, kind in _files(d, base, kinds):
            if path.name.startswith("_"):
                continue
            try:
                classes = load_classes(path, prefix, need, attr, attr_list, kind)
            except Exception as exc:  # a broken file is reported, never a crash
                key = path.stem if path.stem not in broken else f"{path.stem} ({path})"  # (two kinds: one stem)
                broken[key] = f"{path}: {type(exc).__name__}: {exc}"
                continue
            for cls in classes:
                if cls.name in found:
                    broken[f"{cls.name} ({path})"] = f"{path}: name {cls.name!r} already defined in {found[cls.name][1]}"
                    continue
                found[cls.name] = (cls, path)
    return found, broken
