"""otbench.provenance: the commit and tree state every run record carries, found in a checkout or at build time."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import types
from pathlib import Path

import pytest

from otbench import provenance as prov
from otbench.provenance import UNKNOWN, Provenance, find_provenance, provenance, provenance_text

ROOT = Path(__file__).resolve().parents[1]
HEX40 = re.compile(r"[0-9a-f]{40}")
pytestmark = pytest.mark.skipif(shutil.which("git") is None, reason="needs git")


def _git(cwd: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(cwd), *args], check=True, capture_output=True, text=True).stdout.strip()


@pytest.fixture
def repo(tmp_path: Path) -> Path:
    """A one-commit git repository laid out like an otbench checkout (otbench/__init__.py tracked)."""
    root = tmp_path / "repo"
    (root / "otbench").mkdir(parents=True)
    (root / "otbench" / "__init__.py").write_text("x = 1\n")
    (root / ".gitignore").write_text("out/\n")
    _git(root, "init", "-q")
    _git(root, "add", ".")
    _git(root, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "one")
    return root


def test_a_clean_checkout_gives_its_head_and_clean(repo, tmp_path):
    """A package that is a tracked file of a clean checkout records that checkout's HEAD, not dirty."""
    got = find_provenance(repo / "otbench", cwd=tmp_path)
    assert got == Provenance(_git(repo, "rev-parse", "HEAD"), "false", "checkout")
    assert HEX40.fullmatch(got.git_commit)


def test_an_untracked_file_makes_the_tree_dirty_but_an_ignored_one_does_not(repo, tmp_path):
    """Untracked files count as dirty (a stray solvers/**/*.py would be loaded); files in ignored folders do not."""
    (repo / "out").mkdir()
    (repo / "out" / "result.csv").write_text("1\n")
    assert find_provenance(repo / "otbench", cwd=tmp_path).git_dirty == "false"
    (repo / "otbench" / "new_solver.py").write_text("")
    assert find_provenance(repo / "otbench", cwd=tmp_path).git_dirty == "true"


def test_a_modified_tracked_file_makes_the_tree_dirty(repo, tmp_path):
    """An uncommitted change to a tracked file says dirty."""
    (repo / "otbench" / "__init__.py").write_text("x = 2\n")
    assert find_provenance(repo / "otbench", cwd=tmp_path) == Provenance(_git(repo, "rev-parse", "HEAD"), "true",
                                                                          "checkout")


def test_outside_any_checkout_everything_is_unknown(tmp_path, monkeypatch):
    """With no checkout and nothing embedded, every field is the word "unknown" (never "-" or empty)."""
    monkeypatch.setitem(sys.modules, "otbench._build_info", None)  # (import fails: nothing embedded)
    (tmp_path / "pkg").mkdir()
    got = find_provenance(tmp_path / "pkg", cwd=tmp_path)
    assert got == Provenance(UNKNOWN, UNKNOWN, UNKNOWN)
    assert provenance_text(got.as_dict()) == "git unknown (tree state unknown, source unknown)"


def test_a_package_inside_a_repository_that_does_not_track_it_is_not_a_checkout(repo, tmp_path, monkeypatch):
    """A site-packages inside some repository (a venv in a project folder) is not taken for the checkout."""
    monkeypatch.setitem(sys.modules, "otbench._build_info", None)
    site = repo / "venv" / "site-packages" / "otbench"
    site.mkdir(parents=True)
    (site / "__init__.py").write_text("")
    assert find_provenance(site, cwd=tmp_path).git_source == UNKNOWN


def test_embedded_build_info_comes_before_the_working_directory(repo, tmp_path, monkeypatch):
    """A non-editable install reports the commit it was built from, even when run inside another checkout."""
    built = types.ModuleType("otbench._build_info")
    built.GIT_COMMIT, built.GIT_DIRTY = "a" * 40, "false"
    monkeypatch.setitem(sys.modules, "otbench._build_info", built)
    (tmp_path / "pkg").mkdir()
    assert find_provenance(tmp_path / "pkg", cwd=repo) == Provenance("a" * 40, "false", "build")


def test_without_build_info_the_working_directory_checkout_is_used(repo, tmp_path, monkeypatch):
    """A wheel built without git, run inside an otbench checkout, records that checkout marked "cwd"."""
    monkeypatch.setitem(sys.modules, "otbench._build_info", None)
    (tmp_path / "pkg").mkdir()
    got = find_provenance(tmp_path / "pkg", cwd=repo / "otbench")
    assert got == Provenance(_git(repo, "rev-parse", "HEAD"), "false", "cwd")


def test_this_checkout_is_found_and_cached():
    """Run from this checkout, provenance() names its HEAD and a tree state, and asks git only once."""
    if not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    got = provenance()
    assert got.git_commit == _git(ROOT, "rev-parse", "HEAD") and got.git_dirty in ("true", "false")
    assert got.git_source == "checkout" and provenance() is got


def test_provenance_text_reads_old_records_as_unknown():
    """A table row from before the fields existed (or with empty ones) reads "unknown", not "-"."""
    assert provenance_text({"git_commit": ""}) == "git unknown (tree state unknown, source unknown)"
    assert "clean tree, embedded at build time" in provenance_text(
        {"git_commit": "b" * 40, "git_dirty": "false", "git_source": "build"})


def test_setup_py_build_step_embeds_the_checkout_commit(tmp_path):
    """setup.py's build_py writes otbench/_build_info.py with this checkout's HEAD into the build folder only."""
    if not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    setuptools = pytest.importorskip("setuptools")
    if int(setuptools.__version__.split(".")[0]) < 77:
        pytest.skip("pyproject.toml needs setuptools >= 77 (pip's isolated build has it; this environment does not)")
    before = _git(ROOT, "status", "--porcelain")
    subprocess.run([sys.executable, "setup.py", "-q", "build_py", "--build-lib", str(tmp_path)], cwd=ROOT,
                   check=True, capture_output=True, timeout=300)
    ns: dict = {}
    exec((tmp_path / "otbench" / "_build_info.py").read_text(), ns)
    assert ns["GIT_COMMIT"] == _git(ROOT, "rev-parse", "HEAD")
    assert ns["GIT_DIRTY"] == ("true" if before else "false")
    assert not (ROOT / "otbench" / "_build_info.py").exists() and _git(ROOT, "status", "--porcelain") == before
    assert prov.__name__ == "otbench.provenance"
    # (the solver folders by kind ship too: pyproject.toml lists otbench.solvers.step and .transport)
    shipped = tmp_path / "otbench" / "solvers"
    assert (shipped / "step" / "greedy.py").is_file() and (shipped / "transport" / "emd.py").is_file()
    assert (shipped / "step" / "_template.py").is_file() and (shipped / "transport" / "_template.py").is_file()
