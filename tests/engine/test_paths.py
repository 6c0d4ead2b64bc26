"""Tests of path="auto"'s choice (otbench.engine.paths.auto_path) and of the kernels' state (kernel_cache)."""

import json
import os
import subprocess
import sys

import pytest

from otbench import paper_scenario
from otbench.engine.paths import (COMPILE_SECONDS, LOAD_SECONDS, PATHS, REFERENCE_COST, CompiledViews, IndexedViews,
                                  ReferenceViews, auto_path, reference_seconds)
from otbench.scenario import PRESETS

#: The paper preset's per-step table hash (tests/engine/test_engine.py pins it, measured on c7a0841).
PAPER_HASH = "9dc58941976db8bf8739eabdb3d660828f655fbbdd346919d269b2d6e8304c38"
KEY = "indexed|knn|True|False|auto|paper"

_HASH = """
import hashlib, json, numpy as np, sys
from otbench import explore, paper_scenario
from otbench.engine import kernel_cache
r = explore(paper_scenario())
h = hashlib.sha256()
for c in ("step", "agent", "x", "y", "goal", "handed_units"):
    h.update(np.ascontiguousarray(r.steps[c]).tobytes())
compiled = sorted(n for n, d in kernel_cache._dispatchers().items() if d.signatures) if "numba" in sys.modules else []
print(json.dumps({"path": r.path, "reason": r.path_reason, "hash": h.hexdigest(), "compiled": compiled,
                  "compile_seconds": r.timings["compile_seconds"], "numba": "numba" in sys.modules,
                  "state": kernel_cache.state("indexed|knn|True|False|auto|paper")}))
"""


def _need_kernels():
    """Skip where the engine's numba kernels cannot run in this process (numba absent, or OTBENCH_DISABLE_NUMBA)."""
    kernels = pytest.importorskip("otbench.engine._kernels")
    if kernels.load() is None:
        pytest.skip("numba kernels not available here")


def _run(code: str, **env) -> dict:
    e = {**os.environ, **env}
    e.pop("OTBENCH_DISABLE_NUMBA", None)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=e, timeout=300)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_auto_takes_the_fast_path_when_its_kernels_are_loaded():
    """Kernels loaded in this process: auto runs the fastest path, whatever the run's size."""
    for sc in (paper_scenario().replace(M=10, N=20), paper_scenario()):
        c = auto_path(IndexedViews, sc, cache="loaded", reference_ok=True)
        assert c.cls is IndexedViews and not c.numpy_only and c.reason == "kernels loaded"


def test_auto_loads_cached_kernels_unless_the_run_is_below_the_load_time():
    """Kernels in numba's cache: the paper preset loads them; a run estimated under LOAD_SECONDS stays on numpy."""
    c = auto_path(IndexedViews, paper_scenario(), cache="cached", reference_ok=True)
    assert c.cls is IndexedViews and not c.numpy_only and c.reason == "kernels cached"
    tiny = paper_scenario().replace(M=60, N=80)
    assert reference_seconds(tiny) < LOAD_SECONDS < reference_seconds(paper_scenario())
    c = auto_path(IndexedViews, tiny, cache="cached", reference_ok=True)
    assert c.cls is PATHS["reference"] and c.numpy_only


def test_auto_runs_a_small_run_on_numpy_while_the_kernels_are_absent():
    """The paper preset with no kernel compiled: about 2 s on numpy against about 19 s compiling, so numpy only."""
    c = auto_path(IndexedViews, paper_scenario(), cache="absent", reference_ok=True)
    assert c.cls is PATHS["reference"] and c.numpy_only and "warmup" in c.reason
    assert reference_seconds(paper_scenario()) < COMPILE_SECONDS["indexed"]


def test_large_runs_compile_the_kernels():
    """The large preset (N = M = 100,000, ten agents) is estimated at hours on numpy: auto compiles."""
    large = PRESETS["large"]()
    assert reference_seconds(large) > 100 * COMPILE_SECONDS["indexed"]
    for fast in (IndexedViews, CompiledViews):
        c = auto_path(fast, large, cache="absent", reference_ok=True)
        assert c.cls is fast and not c.numpy_only and "compiling" in c.reason


def test_auto_is_a_pure_function_of_its_arguments():
    """The same scenario, choices and cache state give the same choice, however often and in whatever order."""
    cases = [(f, sc, st, ok) for f in (IndexedViews, CompiledViews, ReferenceViews)
             for sc in (paper_scenario(), paper_scenario().replace(M=60, N=80), PRESETS["large"]())
             for st in ("loaded", "cached", "absent") for ok in (True, False)]
    first = [auto_path(f, sc, cache=st, reference_ok=ok) for f, sc, st, ok in cases]
    again = [auto_path(f, sc, cache=st, reference_ok=ok) for f, sc, st, ok in reversed(cases)][::-1]
    assert first == again
    with pytest.raises(ValueError, match="cache"):
        auto_path(IndexedViews, paper_scenario(), cache="warm", reference_ok=True)


def test_no_numpy_choice_where_the_numpy_path_cannot_run():
    """A strategy without the reference path, or h beyond REFERENCE_MAX_H: auto compiles even a tiny run."""
    for st in ("cached", "absent"):
        c = auto_path(IndexedViews, paper_scenario().replace(M=5), cache=st, reference_ok=False)
        assert c.cls is IndexedViews and not c.numpy_only


def test_the_cost_model_is_per_agent_step_and_grows_with_N():
    """reference_seconds is n_agents * M agent-steps at a + b N seconds each (the documented model)."""
    sc = paper_scenario()
    a, b = REFERENCE_COST
    assert reference_seconds(sc) == pytest.approx(sc.n_agents * sc.M * (a + b * sc.N))
    assert reference_seconds(sc.replace(N=10 * sc.N)) > reference_seconds(sc)


def test_a_run_with_an_empty_cache_compiles_nothing_the_same_path_every_time(tmp_path):
    """Fresh NUMBA_CACHE_DIR: the paper preset runs on numpy only, never imports numba, hashes as pinned; the
    second and third runs (fresh processes) take the same path: nothing of the first run is kept."""
    pytest.importorskip("numba")
    runs = [_run(_HASH, NUMBA_CACHE_DIR=str(tmp_path / "numba")) for _ in range(3)]
    for r in runs:
        assert r["path"] == "reference (numpy only)" and r["compile_seconds"] == 0.0 and not r["numba"]
        assert r["hash"] == PAPER_HASH and r["state"] == "absent"
    assert not (tmp_path / "numba").exists() or not list((tmp_path / "numba").rglob("*"))


def test_after_warmup_the_paper_preset_takes_the_indexed_path(tmp_path):
    """otbench.warmup() in one process: the kernels read as cached in the next, which loads them; same run."""
    _need_kernels()
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    w = _run("import json, otbench; print(json.dumps(otbench.warmup(progress=None)))", **env)
    assert set(w) == {"indexed", "compiled"}
    r = _run(_HASH, **env)
    assert r["path"] == "indexed" and r["reason"] == "kernels cached" and r["hash"] == PAPER_HASH


def test_a_touched_source_or_a_deleted_index_reads_as_absent(tmp_path, monkeypatch):
    """The manifest names index files; one deleted, or a kernel source newer than it, reads as absent."""
    _need_kernels()
    from otbench.engine import kernel_cache

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    folder = tmp_path / "numba" / "x"
    folder.mkdir(parents=True)
    index = folder / "a.nbi"
    index.write_bytes(b"")
    monkeypatch.setattr(kernel_cache, "cache_folders", lambda: [folder])
    kernel_cache._write(folder / kernel_cache.MANIFEST, {"format": 1, "sources": kernel_cache.source_digest(),
                                                        "keys": {"k": {"kernels": ["_near_kernels.x"],
                                                                       "index": [str(index)]}}})
    assert kernel_cache.state("k") == "cached" and kernel_cache.manifest_folder() == folder
    os.utime(index, (1, 1))  # (older than every kernel source: numba would recompile)
    assert kernel_cache.state("k") == "absent"
    index.unlink()
    assert kernel_cache.state("k") == "absent"
    assert kernel_cache.state("another key") == "absent"


def test_each_index_is_compared_with_its_own_source(tmp_path, monkeypatch):
    """A kernel module edited (and so recompiled) after another's index was written leaves that index valid; an
    index older than its own source reads as absent (after a checkout that touched one module, `otbench warmup`
    must still make the set "cached")."""
    from otbench.engine import kernel_cache

    src = {m: tmp_path / f"{m.rsplit('.', 1)[-1]}.py" for m in ("pkg.mod_a", "pkg.mod_b")}
    for path in src.values():
        path.write_text("")
    idx = {m: tmp_path / f"{m}.nbi" for m in src}
    for path in idx.values():
        path.write_bytes(b"")
    monkeypatch.setattr(kernel_cache, "KERNEL_MODULES", tuple(src))
    monkeypatch.setattr(kernel_cache, "_source", lambda m: src[m])
    monkeypatch.setattr(kernel_cache, "source_digest", lambda: "digest")
    entry = {"kernels": ["mod_a.f", "mod_b.g"], "index": [str(idx["pkg.mod_a"]), str(idx["pkg.mod_b"])]}
    monkeypatch.setattr(kernel_cache, "_manifest", lambda: (tmp_path, {"format": 1, "sources": "digest",
                                                                     "keys": {"k": entry}}))
    times = {src["pkg.mod_a"]: 100, idx["pkg.mod_a"]: 150, src["pkg.mod_b"]: 200, idx["pkg.mod_b"]: 250}
    for path, t in times.items():
        os.utime(path, (t, t))
    assert kernel_cache.on_disk("k")  # (mod_a's index predates mod_b's source, not its own)
    os.utime(idx["pkg.mod_b"], (180, 180))
    assert not kernel_cache.on_disk("k")  # (mod_b's index predates mod_b's source)


def test_a_tiny_run_never_imports_numba_and_is_the_same_run():
    """A run below LOAD_SECONDS runs without importing numba, and equals the same run on the indexed path."""
    _need_kernels()
    import numpy as np

    from otbench import explore

    code = """
import json, sys
from otbench import explore, paper_scenario
r = explore(paper_scenario().replace(M=60, N=80))
print(json.dumps({"numba": "numba" in sys.modules, "path": r.path, "x": r.steps["x"].tolist(),
                  "goal": r.steps["goal"].tolist(), "units": r.steps["handed_units"].tolist(), "T": r.T}))
"""
    r = _run(code)
    ref = explore(paper_scenario().replace(M=60, N=80), path="indexed")
    assert r["numba"] is False and r["path"] == "reference (numpy only)" and r["T"] == ref.T
    assert np.array_equal(r["x"], ref.steps["x"]) and r["goal"] == ref.steps["goal"].tolist()
    assert r["units"] == ref.steps["handed_units"].tolist()


def test_a_batch_warms_up_first_where_its_numpy_seconds_reach_the_compile_time(monkeypatch):
    """warm_up_batch: auto's rule over the batch's summed estimate; kernels not absent, or a small batch: nothing."""
    pytest.importorskip("numba")
    from otbench.engine import kernel_cache, loop, warmup

    calls = []
    monkeypatch.setattr(loop, "explore", lambda sc, **kw: calls.append(kw["path"]))
    monkeypatch.setattr(kernel_cache, "state", lambda key: "absent")
    sc = paper_scenario()
    n = int(COMPILE_SECONDS["indexed"] // reference_seconds(sc))
    assert not warmup.warm_up_batch([sc] * n) and calls == []
    assert warmup.warm_up_batch([sc] * (n + 1)) and calls == ["indexed"]
    monkeypatch.setattr(kernel_cache, "state", lambda key: "cached")
    assert not warmup.warm_up_batch([sc] * 100) and calls == ["indexed"]
