"""Tests of path="auto"'s choice (otbench.engine.paths.auto_path) and of the kernel-cache marks (kernel_cache)."""

import json
import os
import subprocess
import sys

import pytest

from otbench import paper_scenario
from otbench.engine.paths import (COMPILE_SECONDS, LOAD_SECONDS, PATHS, REFERENCE_COST, CompiledViews, IndexedViews,
                                  auto_path, reference_seconds, tiny_run)
from otbench.scenario import PRESETS

#: The paper preset's per-step table hash (tests/engine/test_engine.py pins it, measured on c7a0841).
PAPER_HASH = "9dc58941976db8bf8739eabdb3d660828f655fbbdd346919d269b2d6e8304c38"

_HASH = """
import hashlib, json, numpy as np, sys
from otbench import explore, paper_scenario
from otbench.engine import kernel_cache
r = explore(paper_scenario())
h = hashlib.sha256()
for c in ("step", "agent", "x", "y", "goal", "handed_units"):
    h.update(np.ascontiguousarray(r.steps[c]).tobytes())
compiled = sorted(n for n, d in kernel_cache._dispatchers().items() if d.signatures)
print(json.dumps({"path": r.path, "reason": r.path_reason, "hash": h.hexdigest(), "compiled": compiled,
                  "compile_seconds": r.timings["compile_seconds"], "rent": kernel_cache._read().get("rent", {})}))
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


def test_auto_takes_the_fast_path_when_its_kernels_need_no_compiling():
    """Kernels compiled in this process or in numba's cache: auto runs the fastest path, whatever the run's size."""
    sc = paper_scenario().replace(M=10, N=20)
    for warm, cached in ((True, False), (False, True)):
        c = auto_path(IndexedViews, sc, warm=warm, cached=cached, rent=0.0, reference_ok=True)
        assert c.cls is IndexedViews and not c.numpy_only


def test_auto_runs_a_small_run_on_numpy_while_the_kernels_are_not_compiled():
    """The paper preset with no kernel compiled: about 2 s on numpy against about 8 s compiling, so numpy only."""
    c = auto_path(IndexedViews, paper_scenario(), warm=False, cached=False, rent=0.0, reference_ok=True)
    assert c.cls is PATHS["reference"] and c.numpy_only and "numpy only" in c.reason
    assert reference_seconds(paper_scenario()) < COMPILE_SECONDS["indexed"]


def test_large_runs_compile_the_kernels():
    """The large preset (N = M = 100,000, ten agents) is estimated at hours on numpy: auto compiles."""
    large = PRESETS["large"]()
    assert reference_seconds(large) > 100 * COMPILE_SECONDS["indexed"]
    for fast in (IndexedViews, CompiledViews):
        c = auto_path(fast, large, warm=False, cached=False, rent=0.0, reference_ok=True)
        assert c.cls is fast and not c.numpy_only and "compiling" in c.reason


def test_the_rent_paid_on_numpy_ends_in_compiling():
    """Once the numpy runs so far plus this one would reach the compile time, auto compiles (ski rental)."""
    sc = paper_scenario()
    est = reference_seconds(sc)
    below = COMPILE_SECONDS["indexed"] - est - 0.01
    assert auto_path(IndexedViews, sc, warm=False, cached=False, rent=below, reference_ok=True).numpy_only
    c = auto_path(IndexedViews, sc, warm=False, cached=False, rent=below + 0.02, reference_ok=True)
    assert c.cls is IndexedViews and not c.numpy_only


def test_no_numpy_choice_where_the_numpy_path_cannot_run():
    """A strategy without the reference path, or h beyond REFERENCE_MAX_H: auto compiles even a tiny run."""
    c = auto_path(IndexedViews, paper_scenario().replace(M=5), warm=False, cached=False, rent=0.0, reference_ok=False)
    assert c.cls is IndexedViews and not c.numpy_only


def test_the_cost_model_is_per_agent_step_and_grows_with_N():
    """reference_seconds is n_agents * M agent-steps at a + b N seconds each (the documented model)."""
    sc = paper_scenario()
    a, b = REFERENCE_COST
    assert reference_seconds(sc) == pytest.approx(sc.n_agents * sc.M * (a + b * sc.N))
    assert reference_seconds(sc.replace(N=10 * sc.N)) > reference_seconds(sc)


def test_a_first_run_with_an_empty_cache_compiles_nothing_and_is_the_same_run(tmp_path):
    """Fresh NUMBA_CACHE_DIR: the paper preset runs on numpy only, compiles no kernel, and hashes as pinned."""
    pytest.importorskip("numba")
    r = _run(_HASH, NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    assert r["path"] == "reference (numpy only)" and r["compiled"] == [] and r["compile_seconds"] == 0.0
    assert r["hash"] == PAPER_HASH
    assert list(r["rent"]) == ["indexed|knn|True|False|auto|paper"] and r["rent"]["indexed|knn|True|False|auto|paper"] > 0


def test_a_run_after_the_kernels_were_cached_takes_the_indexed_path(tmp_path):
    """Once a process compiled the indexed kernels (this session's warm-up did), a new process loads them: same run."""
    _need_kernels()
    from otbench import explore
    from otbench.engine import kernel_cache

    explore(paper_scenario().replace(M=3, N=5, starts=((0.0, 0.0), (1.0, 1.0))), path="indexed")  # (warm, or cached)
    assert kernel_cache.cached("indexed|knn|True|False|auto|paper")
    r = _run(_HASH)
    assert r["path"] == "indexed" and "numba's cache" in r["reason"] and r["hash"] == PAPER_HASH


def test_a_stale_mark_reads_as_not_cached(tmp_path):
    """A mark naming a kernel that numba's cache does not hold, or from another numba, is not taken for cached."""
    pytest.importorskip("numba")
    code = """
import json, os
from otbench.engine import _kernels, kernel_cache
d = kernel_cache.cache_folder(); os.makedirs(d, exist_ok=True)
path = os.path.join(d, kernel_cache.MARKER)
json.dump({"numba": _kernels.numba.__version__, "warm": {"k": ["_kernels.grid_nearest"]}}, open(path, "w"))
a = kernel_cache.cached("k")
json.dump({"numba": "0.0", "warm": {"k": []}}, open(path, "w"))
print(json.dumps({"a": a, "b": kernel_cache.cached("k"), "rent": kernel_cache.rent("k")}))
"""
    r = _run(code, NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    assert r == {"a": False, "b": False, "rent": 0.0}


def test_a_tiny_run_takes_numpy_unless_the_kernels_are_loaded_or_the_rent_is_paid():
    """Below LOAD_SECONDS on numpy: numpy only; not when warm in this process, above it, or once the rent reaches compiling."""
    tiny = paper_scenario().replace(M=60, N=80)
    assert reference_seconds(tiny) < LOAD_SECONDS < reference_seconds(paper_scenario())
    c = tiny_run(tiny, IndexedViews, warm=False, rent=0.0, reference_ok=True)
    assert c.cls is PATHS["reference"] and c.numpy_only and c.tiny
    assert tiny_run(tiny, IndexedViews, warm=True, rent=0.0, reference_ok=True) is None
    assert tiny_run(paper_scenario(), IndexedViews, warm=False, rent=0.0, reference_ok=True) is None
    assert tiny_run(tiny, IndexedViews, warm=False, rent=COMPILE_SECONDS["indexed"], reference_ok=True) is None
    assert tiny_run(tiny, IndexedViews, warm=False, rent=0.0, reference_ok=False) is None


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
