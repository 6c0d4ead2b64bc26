"""Where the code of a run came from: the git commit and whether the tree was clean.

Every run record (bench rows, ``transport.csv``, sweep task records, ``compare.json``, ``manifest.json`` and
the markdown and HTML reports) takes these fields from :func:`provenance`:

``git_commit``
    The full 40-hex commit, or ``"unknown"``.
``git_dirty``
    ``"false"`` (the tree was the commit), ``"true"`` (it was not) or ``"unknown"``. A string, not a
    boolean, so that "unknown" survives CSV and parquet as itself.
``git_source``
    Where the two came from, in the order they are looked for:

    1. ``"checkout"``: the imported ``otbench`` package is a tracked file of a git checkout (an editable
       install, or running from the source tree): that checkout's ``HEAD`` and ``git status``.
    2. ``"build"``: ``otbench/_build_info.py``, written into the wheel by ``setup.py``'s ``build_py`` step
       from the checkout it was built from (a non-editable ``pip install .`` or ``pip install git+URL``).
    3. ``"cwd"``: nothing embedded (a wheel built without git), but the working directory is inside an
       otbench checkout: its commit, which may not be the installed code's.
    4. ``"unknown"``: none of these.

    The installed package comes before the working directory because a record describes the code that
    computed it: after ``pip install .`` the working tree may have moved on from the installed copy.

A tree is clean when ``git status --porcelain`` is empty: modified or staged tracked files **and untracked
files** make it dirty (ignored files do not). Untracked files count because the folder registries load
every ``solvers/**/*.py`` and ``strategies/*.py`` on disk, committed or not, so a new file can change a result.
Write run outputs outside the checkout or into an ignored folder (``out/``), or later runs will be dirty.

The answer is looked up once per process and working directory (two ``git`` calls, about 10 ms): code
imported at the start of a process is what it runs with.
"""

from __future__ import annotations

import functools
import os
import subprocess
from dataclasses import asdict, dataclass
from pathlib import Path

__all__ = ["UNKNOWN", "Provenance", "provenance", "find_provenance", "git_state", "provenance_text"]

#: The value of every field that could not be found.
UNKNOWN = "unknown"

_PACKAGE_DIR = Path(__file__).resolve().parent


@dataclass(frozen=True)
class Provenance:
    """The commit a run's code came from, whether the tree was clean, and where that was found.

    Attributes
    ----------
    git_commit : str
        40 hex digits, or ``"unknown"``.
    git_dirty : str
        ``"false"``, ``"true"`` or ``"unknown"``.
    git_source : str
        ``"checkout"``, ``"build"``, ``"cwd"`` or ``"unknown"`` (see the module docstring).
    """

    git_commit: str = UNKNOWN
    git_dirty: str = UNKNOWN
    git_source: str = UNKNOWN

    def as_dict(self) -> dict[str, str]:
        """``{"git_commit": ..., "git_dirty": ..., "git_source": ...}``, the fields of every run record."""
        return asdict(self)


def _git(cwd: Path, *args: str) -> str | None:
    try:
        p = subprocess.run(["git", "-C", str(cwd), *args], capture_output=True, text=True, timeout=20, check=False,
                           env={**os.environ, "GIT_OPTIONAL_LOCKS": "0"})
    except (OSError, subprocess.SubprocessError):
        return None
    return p.stdout if p.returncode == 0 else None


def git_state(path: str | os.PathLike, tracked: str | os.PathLike) -> tuple[str, str] | None:
    """``(commit, dirty)`` of the git checkout holding ``path``, when ``tracked`` is a file git tracks there.

    Parameters
    ----------
    path : path-like
        A folder inside the checkout.
    tracked : path-like
        A file that must be tracked by that checkout (relative to its top, or absolute), so that a folder
        that merely sits inside some other repository (a virtual environment in a project, say) is not
        taken for an otbench checkout.

    Returns
    -------
    tuple of str or None
        ``(40-hex commit, "true" or "false")``, or ``None`` when ``path`` is not in a git checkout, ``git`` is
        missing, the checkout has no commit, or ``tracked`` is not tracked there.
    """
    top = _git(Path(path), "rev-parse", "--show-toplevel")
    if not top:
        return None
    top_path = Path(top.strip())
    rel = Path(tracked)
    if rel.is_absolute():
        try:
            rel = rel.resolve().relative_to(top_path.resolve())
        except ValueError:
            return None
    if not (_git(top_path, "ls-files", "--", rel.as_posix()) or "").strip():
        return None
    head = (_git(top_path, "rev-parse", "--verify", "HEAD") or "").strip()
    status = _git(top_path, "status", "--porcelain")
    if len(head) != 40 or status is None:
        return None
    return head, "true" if status.strip() else "false"


def _built() -> Provenance | None:
    try:
        from . import _build_info  # written by setup.py's build_py into wheels, absent in a checkout
    except ImportError:
        return None
    commit, dirty = str(getattr(_build_info, "GIT_COMMIT", "")), str(getattr(_build_info, "GIT_DIRTY", ""))
    if len(commit) != 40:
        return None
    return Provenance(commit, dirty if dirty in ("true", "false") else UNKNOWN, "build")


def find_provenance(package_dir: str | os.PathLike | None = None, cwd: str | os.PathLike | None = None) -> Provenance:
    """The provenance of the code in ``package_dir`` run from ``cwd``, looked up now (not cached).

    Parameters
    ----------
    package_dir : path-like, optional
        The folder of the imported ``otbench`` package (default: this one).
    cwd : path-like, optional
        The working directory of the command (default: the process's).

    Returns
    -------
    Provenance
        From the first of: the checkout holding ``package_dir``, the embedded build info, the otbench checkout
        holding ``cwd``; else every field ``"unknown"``.
    """
    pkg = Path(package_dir) if package_dir is not None else _PACKAGE_DIR
    state = git_state(pkg, pkg / "__init__.py")
    if state is not None:
        return Provenance(*state, "checkout")
    built = _built()
    if built is not None:
        return built
    state = git_state(Path(cwd) if cwd is not None else Path.cwd(), "otbench/__init__.py")
    if state is not None:
        return Provenance(*state, "cwd")
    return Provenance()


@functools.lru_cache(maxsize=8)
def _cached(cwd: str) -> Provenance:
    return find_provenance(cwd=cwd)


def provenance() -> Provenance:
    """The provenance of this process's otbench (found once per process and working directory).

    Returns
    -------
    Provenance
        See the module docstring for the order of the look-up and what "clean" means.
    """
    try:
        cwd = os.getcwd()
    except OSError:
        cwd = "/"
    return _cached(cwd)


def provenance_text(record) -> str:
    """One line for a report: ``"git <commit> (clean tree, from the checkout)"``; ``record`` is a mapping (or a
    table row) with the three fields, any of them missing or empty read as ``"unknown"``."""
    def get(key: str) -> str:
        try:
            v = record[key]
        except (KeyError, IndexError):
            return UNKNOWN
        v = "" if v is None else str(v)
        return v if v and v != "nan" and v != "<NA>" else UNKNOWN

    commit, dirty, source = get("git_commit"), get("git_dirty"), get("git_source")
    tree = {"false": "clean tree", "true": "dirty tree: uncommitted or untracked files",
            "mixed": "runs from different trees"}.get(dirty, "tree state unknown")
    where = {"checkout": "from the checkout", "build": "embedded at build time",
             "cwd": "from the working directory's checkout", "mixed": "found in different ways"}.get(source, "source unknown")
    return f"git {commit} ({tree}, {where})"
