"""Tests of otbench.outdir: output-path checks, one run per folder, rescue on a failed write, umask, sweep lock."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from otbench.outdir import LOCK, MANIFEST, OutputError, check_out_dir, sweep_lock, write_run


def _text(value: str):
    return lambda p: Path(p).write_text(value, encoding="utf-8")


def test_check_out_dir_names_the_path_and_the_problem(tmp_path, unwritable_dir):
    """An existing file, a path under a file and an unwritable folder are refused; a new folder is not created."""
    f = tmp_path / "file.txt"
    f.write_text("keep me")
    with pytest.raises(ValueError, match="is an existing file, not a folder"):
        check_out_dir(f)
    with pytest.raises(ValueError, match=r"cannot be created: '.*file.txt' is not a folder"):
        check_out_dir(f / "x")
    with pytest.raises(ValueError, match="cannot be written"):
        check_out_dir(unwritable_dir / "sub")
    new = tmp_path / "a" / "b"
    assert check_out_dir(new) == new and not (tmp_path / "a").exists()
    assert f.read_text() == "keep me" and list(tmp_path.glob(".otbench-probe-*")) == []


def test_second_run_replaces_the_first_and_keeps_user_files(tmp_path):
    """Files the earlier run listed in its manifest and this run does not write are removed; others kept."""
    out = tmp_path / "run"
    write_run(out, {"a.txt": _text("1"), "figure.png": _text("old figure")}, "test")
    (out / "notes.txt").write_text("mine")
    write_run(out, {"a.txt": _text("2")}, "test")
    assert sorted(p.name for p in out.iterdir()) == ["a.txt", MANIFEST, "notes.txt"]
    assert (out / "a.txt").read_text() == "2" and (out / "notes.txt").read_text() == "mine"
    assert json.loads((out / MANIFEST).read_text())["files"] == ["a.txt"]


def test_a_folder_from_before_manifests_loses_its_stale_figure(tmp_path):
    """A run folder written without a manifest (summary.json present) counts its known files as the earlier run's."""
    out = tmp_path / "old"
    out.mkdir()
    for name in ("summary.json", "figure.png", "steps.csv", "mine.csv"):
        (out / name).write_text(name)
    write_run(out, {"summary.json": _text("{}"), "steps.csv": _text("new")}, "test")
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "mine.csv", "steps.csv", "summary.json"]


def test_failed_write_keeps_the_old_run_and_rescues_the_new(tmp_path):
    """When one file cannot be written, the folder is left as it was and this run's files land in a rescue folder."""
    out = tmp_path / "run"
    write_run(out, {"a.txt": _text("old")}, "test")
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def fails(p):
        raise OSError(28, "No space left on device")

    calls = []

    def flaky(p):  # fails in the staging folder, works in the rescue folder
        calls.append(p)
        if len(calls) == 1:
            fails(p)
        Path(p).write_text("new b")

    with pytest.raises(OutputError, match="saved in (.*) instead") as exc:
        write_run(out, {"a.txt": _text("new"), "b.txt": flaky}, "test")
    rescue = Path(str(exc.value).split("saved in ")[1].split(" instead")[0])
    try:
        assert {p.name: p.read_bytes() for p in out.iterdir()} == before
        assert (rescue / "a.txt").read_text() == "new" and (rescue / "b.txt").read_text() == "new b"
        assert rescue.parent == Path(tempfile.gettempdir())
    finally:
        for p in rescue.iterdir():
            p.unlink()
        rescue.rmdir()


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_files_follow_the_umask(tmp_path, umask, mode):
    """Files written by write_run and write_atomic get 0666 & ~umask, as `touch` would give (in a fresh process)."""
    code = ("import sys; from pathlib import Path; from otbench.outdir import write_run; from otbench.io import "
            "write_atomic; out = Path(sys.argv[1]); write_run(out, {'a.txt': lambda p: p.write_text('x')}, 't'); "
            "write_atomic(out / 'b.txt', lambda p: p.write_text('y'))")
    subprocess.run([sys.executable, "-c", code, str(tmp_path / "o")], check=True, umask=umask)
    for name in ("a.txt", "b.txt", MANIFEST):
        assert (tmp_path / "o" / name).stat().st_mode & 0o777 == mode, name


def test_sweep_lock_refuses_a_live_holder_and_replaces_a_stale_one(tmp_path):
    """A lock held by a running pid on this host is refused naming pid and host; a dead pid's lock is taken."""
    out = tmp_path / "sweep"
    out.mkdir()
    host = socket.gethostname()
    (out / LOCK).write_text(json.dumps({"pid": os.getppid(), "host": host, "started": "then"}))
    with pytest.raises(ValueError, match=f"in use by pid {os.getppid()} on host {host}"):
        with sweep_lock(out):
            pass
    (out / LOCK).write_text(json.dumps({"pid": os.getpid(), "host": "elsewhere.example", "started": "then"}))
    with pytest.raises(ValueError, match="on host elsewhere.example"):
        with sweep_lock(out):
            pass
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (out / LOCK).write_text(json.dumps({"pid": dead.pid, "host": host, "started": "then"}))
    messages = []
    with sweep_lock(out, log=messages.append) as lock:
        assert json.loads(lock.read_text())["pid"] == os.getpid()
    assert not (out / LOCK).exists()
    assert messages == [f"removed a stale lock of pid {dead.pid} on {host} (no longer running)"]


def test_the_manifest_records_the_commit_and_the_tree_state(tmp_path):
    """manifest.json names the commit, the tree state and where they came from (or "unknown")."""
    write_run(tmp_path / "run", {"a.txt": lambda p: p.write_text("a")}, "explore")
    manifest = json.loads((tmp_path / "run" / MANIFEST).read_text())
    assert {"git_commit", "git_dirty", "git_source"} <= set(manifest)
    assert manifest["git_dirty"] in ("true", "false", "unknown") and manifest["git_commit"]
