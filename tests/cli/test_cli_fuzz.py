"""Property tests of the command line: any argument list or malformed file gives exit code 0 or 2, one error
line and never a traceback, and nothing in an existing output folder is lost."""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis_strategies import csv_texts, explore_argv, sweep_texts, toml_texts, validate_argv

from otbench.cli import main


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _used_folder(root: Path) -> Path:
    """An output folder holding an earlier run and a file of the user's."""
    out = root / "out"
    assert main(["explore", "--M", "10", "--N", "12", "--no-figure", "--no-progress", "--out", str(out)]) == 0
    (out / "keep.txt").write_text("the user's own file")
    return out


def _call(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = main(argv)
    return rc, err.getvalue()


def _check(rc: int, err: str, out: Path, before: dict[str, bytes]) -> None:
    assert rc in (0, 2), (rc, err)
    assert "Traceback" not in err, err
    if rc == 2:
        assert err.count("otbench") >= 1 and len(err.strip().splitlines()) == 1, err
        assert _snapshot(out) == before                      # a refused command changes nothing
    else:                                                    # a run replaces the earlier run's files only
        assert (out / "keep.txt").read_text() == "the user's own file"
        files = json.loads((out / "manifest.json").read_text())["files"]
        assert sorted(p.name for p in out.iterdir()) == sorted([*files, "manifest.json", "keep.txt"])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(argv=explore_argv(), csv=st.none() | csv_texts, toml=st.none() | toml_texts)
def test_explore_never_tracebacks_and_loses_nothing(argv, csv, toml):
    """Any explore argument list, with any samples CSV or config TOML, exits 0 or 2 without a traceback."""
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        out = _used_folder(root)
        before = _snapshot(out)
        extra = []
        if csv is not None:
            (root / "s.csv").write_text(csv, encoding="utf-8")
            extra += ["--samples", str(root / "s.csv")]
        if toml is not None:
            (root / "c.toml").write_text(toml, encoding="utf-8")
            extra += ["--config", str(root / "c.toml")]
        rc, err = _call(["explore", *argv, *extra, "--out", str(out)])
        _check(rc, err, out, before)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(argv=validate_argv())
def test_validate_bound_never_tracebacks_and_loses_nothing(argv):
    """Any validate-bound argument list exits 0 or 2 without a traceback; a refused one changes nothing."""
    with tempfile.TemporaryDirectory() as d:
        out = _used_folder(Path(d))
        before = _snapshot(out)
        rc, err = _call(["validate-bound", *argv, "--no-progress", "--out", str(out)])
        _check(rc, err, out, before)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(kind=st.sampled_from(["complex", "object", "3d", "bytes", "int", "empty", "bool"]), data=st.binary(max_size=64))
def test_malformed_npy_samples_exit_2_or_run(kind, data):
    """A .npy samples file of any dtype or shape, or not a .npy at all, exits 0 or 2 without a traceback."""
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        out = _used_folder(root)
        before = _snapshot(out)
        path = root / "s.npy"
        arrays = {"complex": np.ones((4, 2), complex), "object": np.array([[1, None]], dtype=object),
                  "3d": np.ones((2, 2, 2)), "int": np.full((5, 2), 100), "empty": np.zeros((0, 2)),
                  "bool": np.ones((3, 2), bool)}
        if kind == "bytes":
            path.write_bytes(data)
        else:
            np.save(path, arrays[kind], allow_pickle=True)
        rc, err = _call(["explore", "--M", "8", "--samples", str(path), "--no-figure", "--no-progress",
                         "--out", str(out)])
        _check(rc, err, out, before)
        assert rc == (0 if kind == "int" else 2)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(text=sweep_texts(), extra=st.lists(st.sampled_from(["--workers", "0", "--task-timeout", "-1", "--retry-failed",
                                                           "--max-task", "--status", "x"]), max_size=3))
def test_sweep_files_never_traceback(text, extra):
    """A malformed sweep file (or one over --max-tasks 1) exits 2 with one line and writes nothing."""
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        out = _used_folder(root)
        before = _snapshot(out)
        (root / "s.toml").write_text(text, encoding="utf-8")
        rc, err = _call(["sweep", str(root / "s.toml"), "--out", str(out), *extra, "--max-tasks", "1"])
        assert rc == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
        assert _snapshot(out) == before
        for action in ("status", "summarize"):
            rc, err = _call(["sweep", action, str(out)])
            assert rc == 2 and "holds no sweep" in err


def test_subprocess_examples_exit_0_or_2(tmp_path):
    """A few fuzz-like cases through the real entry point: exit 0 or 2, no traceback, the used folder intact."""
    out = _used_folder(tmp_path)
    (tmp_path / "bad.csv").write_text("x,y\n1,2\n3\n")
    cases = [(["explore", "--M", "1e3"], 2), (["explore", "--samples", str(tmp_path / "bad.csv")], 2),
             (["explore", "--M", "12", "--N", "16", "--snapshots", "0,3", "--no-progress"], 0),
             (["sweep"], 2), (["nonsense"], 2)]
    for argv, expected in cases:
        before = _snapshot(out)
        p = subprocess.run([sys.executable, "-m", "otbench", *argv, "--out", str(out)], capture_output=True,
                           text=True, env={**os.environ, "MPLBACKEND": "Agg"}, timeout=120)
        assert p.returncode == expected and "Traceback" not in p.stderr, (argv, p.stderr)
        if expected == 2:
            assert _snapshot(out) == before and len(p.stderr.strip().splitlines()) == 1
        else:
            assert (out / "figure.png").is_file() and (out / "keep.txt").read_text() == "the user's own file"
    shutil.rmtree(out)
