"""Build step that embeds the git commit into the wheel (``otbench/_build_info.py``).

Metadata lives in pyproject.toml; this file only adds ``build_py``'s extra step, so that a non-editable
install (``pip install .``, ``pip install git+URL``) still knows which commit it was built from and whether
that tree was clean (read by :mod:`otbench.provenance`). The file is written into the build folder only,
never into the source tree, so building does not make the checkout dirty. Without git (a build from an
archive) nothing is written and the installed package reports ``unknown``.
"""

import subprocess
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py


def _git(*args):
    try:
        p = subprocess.run(["git", "-C", str(Path(__file__).resolve().parent), *args], capture_output=True,
                           text=True, timeout=30, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return p.stdout if p.returncode == 0 else None


def _ok(commit: str) -> bool:
    return len(commit) == 40 and all(c in "0123456789abcdef" for c in commit)


class BuildPyWithCommit(build_py):
    """``build_py`` plus ``otbench/_build_info.py`` holding ``GIT_COMMIT`` and ``GIT_DIRTY`` ("true"/"false")."""

    def run(self):
        super().run()
        if not (_git("ls-files", "--", "otbench/__init__.py") or "").strip():
            return  # not built from an otbench checkout: nothing to embed
        commit = (_git("rev-parse", "--verify", "HEAD") or "").strip()
        status = _git("status", "--porcelain")
        if not _ok(commit) or status is None:
            return
        target = Path(self.build_lib) / "otbench" / "_build_info.py"
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text('"""Written by setup.py at build time (see otbench.provenance)."""\n\n'
                          f'GIT_COMMIT = "{commit}"\nGIT_DIRTY = "{"true" if status.strip() else "false"}"\n',
                          encoding="utf-8")


setup(cmdclass={"build_py": BuildPyWithCommit})
