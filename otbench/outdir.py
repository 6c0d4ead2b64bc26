"""Output folders: checked before a run, one run per folder, nothing lost when a write fails.

* :func:`check_out_dir` refuses an output path that cannot become a writable
  folder (an existing file, a path under a file such as ``/dev/null/x``, a
  read-only or permission-denied folder) before any work is done.
* :func:`write_run` writes the files of one run into a staging folder inside
  the output folder, then moves them into place, removes the files an earlier
  otbench run left there that this run did not write (as listed in that run's
  ``manifest.json``), and writes this run's ``manifest.json``. Files that no
  otbench run wrote are never touched. When a write fails, the earlier run's
  files are left as they were and this run's files are written to a rescue
  folder in the system's temporary directory, whose path the error names.
* Every file is created with the permissions the umask gives (``0644`` under
  umask ``022``), not ``mkstemp``'s ``0600``.
* :func:`sweep_lock` keeps a second sweep out of a folder in use.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import socket
import tempfile
import time
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

from .errors import InputError

__all__ = [
    "MANIFEST", "LOCK", "OutputError", "file_mode", "check_out_dir", "write_run", "sweep_lock",
    "EARLIER_RUN_FILES",
]

#: Name of the file listing what one run wrote into its folder.
MANIFEST = "manifest.json"

#: Name of a sweep folder's lock file (JSON: pid, host, started).
LOCK = "sweep.lock"

#: Files written by otbench versions without a manifest, by the file that marks such a run.
EARLIER_RUN_FILES = {
    "summary.json": ("summary.json", "steps.parquet", "steps.csv", "contacts.csv", "samples.npy",
                     "final_weights.npy", "depleted_at.npy", "figure.png"),
    "bound.parquet": ("bound.parquet", "bound.csv"),
}

_UMASK: list[int] = []


class OutputError(Exception):
    """An output could not be written (exit code 2); the message says where what was computed is kept."""


def _umask() -> int:
    if not _UMASK:
        old = os.umask(0o022)
        os.umask(old)
        _UMASK.append(old)
    return _UMASK[0]


def file_mode() -> int:
    """Permission bits of a new file under the process's umask (``0o644`` under umask ``022``)."""
    return 0o666 & ~_umask()


def _nearest_existing(path: Path) -> Path:
    p = path
    while not os.path.lexists(p):
        if p.parent == p:
            break
        p = p.parent
    return p


def check_out_dir(path: str | os.PathLike, what: str = "--out") -> Path:
    """Check that ``path`` is, or can be made, a writable folder, without creating it.

    Parameters
    ----------
    path : path
        The output folder.
    what : str
        How the user named it (for the message), e.g. ``"--out"``.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        One line naming the path and the problem: an existing file, a part of
        the path that is not a folder, or a folder that cannot be written.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(f"{what} {str(path)!r} is an existing file, not a folder")
    base = _nearest_existing(path.absolute())
    if not base.is_dir():
        raise InputError(f"{what} {str(path)!r} cannot be created: {str(base)!r} is not a folder")
    if not os.access(base, os.W_OK | os.X_OK):
        raise InputError(f"{what} {str(path)!r} cannot be written: no permission to write in {str(base)!r}")
    try:  # os.access says yes to root and knows nothing of read-only file systems or immutable folders
        fd, probe = tempfile.mkstemp(prefix=".otbench-probe-", dir=base)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"{what} {str(path)!r} cannot be written: {exc.strerror or exc} in {str(base)!r}") from None
    return path


def _read_manifest(out: Path) -> list[str]:
    try:
        files = json.loads((out / MANIFEST).read_text(encoding="utf-8"))["files"]
        return [f for f in files if isinstance(f, str)]
    except (OSError, ValueError, KeyError, TypeError):
        pass
    earlier: list[str] = []
    for marker, names in EARLIER_RUN_FILES.items():
        if (out / marker).is_file():
            earlier += names
    if (out / "bound.parquet").is_file():
        earlier += [p.name for p in out.glob("bound_*_*.png")]
    return earlier


def _write_all(folder: Path, writers: Mapping[str, Callable[[Path], None]]) -> None:
    mode = file_mode()
    for name, write in writers.items():
        write(folder / name)
        os.chmod(folder / name, mode)


def _rescue(writers: Mapping[str, Callable[[Path], None]]) -> tuple[Path | None, list[str]]:
    """Write what can be written into a fresh folder in the temporary directory."""
    try:
        folder = Path(tempfile.mkdtemp(prefix="otbench-rescue-"))
    except OSError:
        return None, list(writers)
    lost = []
    for name, write in writers.items():
        try:
            write(folder / name)
        except OSError:
            lost.append(name)
    return folder, lost


def _commit(out: Path, stage: Path, names: list[str], command: str) -> None:
    old = _read_manifest(out)
    for name in names:
        os.replace(stage / name, out / name)
    for name in old:
        if name not in names and name != MANIFEST and "/" not in name and (out / name).is_file():
            (out / name).unlink()
    from .provenance import provenance

    manifest = {"otbench_command": command, "written_at": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                **provenance().as_dict(), "files": sorted(names)}
    tmp = stage / MANIFEST
    tmp.write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
    os.chmod(tmp, file_mode())
    os.replace(tmp, out / MANIFEST)


def write_run(out: str | os.PathLike, writers: Mapping[str, Callable[[Path], None]], command: str) -> dict[str, Path]:
    """Write one run's files into ``out``, replacing the previous run's (see the module docstring).

    Parameters
    ----------
    out : path
        The output folder (created if missing).
    writers : mapping of str to callable
        File name -> ``write(path)``, which writes that file at ``path``.
    command : str
        What produced the run (recorded in the manifest), e.g. ``"explore"``.

    Returns
    -------
    dict of str to Path
        File name -> where it now is.

    Raises
    ------
    OutputError
        When a file could not be written: the earlier files of ``out`` are as
        they were, and the message names the rescue folder holding this run's.
    """
    out = Path(out)
    stage = None
    try:
        out.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=".otbench-staging-", dir=out))
        os.chmod(stage, 0o777 & ~_umask())
        _write_all(stage, writers)
        _commit(out, stage, list(writers), command)
    except OSError as exc:
        folder, lost = _rescue(writers)
        kept = "nothing could be kept" if folder is None else f"this run's results were saved in {folder} instead"
        if folder is not None and lost:
            kept += f" (except {', '.join(lost)})"
        raise OutputError(f"could not write the results into {str(out)!r} ({exc}); {kept}") from None
    finally:
        if stage is not None:
            shutil.rmtree(stage, ignore_errors=True)
    return {name: out / name for name in writers}


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except (OverflowError, ValueError):
        return False
    return True


def _take(lock: Path, me: dict) -> bool:
    try:
        fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, file_mode())
    except FileExistsError:
        return False
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        json.dump(me, fh)
    return True


@contextlib.contextmanager
def sweep_lock(out: str | os.PathLike, log: Callable[[str], None] = print) -> Iterator[Path]:
    """Hold ``out/sweep.lock`` while a sweep runs in ``out``.

    A lock left by a process that no longer runs on this host is stale: it is
    removed (with a message) and taken.

    Raises
    ------
    ValueError
        When another sweep holds the lock, naming its pid and host.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    lock = out / LOCK
    host = socket.gethostname()
    me = {"pid": os.getpid(), "host": host, "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    for _ in range(3):
        if _take(lock, me):
            break
        try:
            other = json.loads(lock.read_text(encoding="utf-8"))
            pid, other_host = int(other["pid"]), str(other["host"])
        except FileNotFoundError:
            continue  # released between our two calls
        except (OSError, ValueError, KeyError, TypeError):
            raise InputError(f"sweep folder {str(out)!r} has an unreadable lock {str(lock)!r}; "
                             "remove it if no sweep runs there") from None
        if other_host == host and not _pid_alive(pid):
            log(f"removed a stale lock of pid {pid} on {host} (no longer running)")
            with contextlib.suppress(FileNotFoundError):
                lock.unlink()
            continue
        raise InputError(f"sweep folder {str(out)!r} is in use by pid {pid} on host {other_host} "
                         f"(since {other.get('started', '?')}); wait for it, or remove {str(lock)!r} if it is dead")
    else:
        raise InputError(f"could not take the lock {str(lock)!r}")
    try:
        yield lock
    finally:
        try:
            if json.loads(lock.read_text(encoding="utf-8")).get("pid") == me["pid"]:
                lock.unlink()
        except (OSError, ValueError):
            pass
