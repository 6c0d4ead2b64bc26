"""A run's decisions do not depend on the machine's BLAS kernel: every strategy takes the same steps whichever kernel
OpenBLAS picks for the CPU (OPENBLAS_CORETYPE), so a committed comparison table reproduces on another machine."""

from __future__ import annotations

import json
import os
import subprocess
import sys

#: one child process: every registered strategy on one scenario, on the numpy reference path; per strategy T and a
#: hash of its decisions (positions, goals, candidates, hand-outs, views' mass; not the bound's float sums, which
#: BLAS may add in its own order and which decide nothing)
CHILD = r"""
import hashlib, json
import numpy as np
from otbench.engine import explore
from otbench.engine.strategy import list_strategies
from otbench.scenario import preset
sc = preset("paper").replace(N=400, M=750, seed=10)
out = {}
for name in sorted(list_strategies()):
    r = explore(sc, strategy=name, path="reference")
    cols = ["step", "agent", "x", "y", "goal", "n_candidates", "handed_units", "view_mass"]
    table = r.to_frame()[cols].to_numpy(dtype=float, na_value=-1.0)
    h = hashlib.sha256(np.ascontiguousarray(table).tobytes())
    h.update(np.ascontiguousarray(r.final_weights).tobytes())
    out[name] = [int(r.T), h.hexdigest()]
print(json.dumps(out))
"""


def _decisions(coretype: str | None) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
    if coretype:
        env["OPENBLAS_CORETYPE"] = coretype
    done = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_every_strategy_decides_the_same_under_another_blas_kernel():
    """The six strategies' runs (N=400, M=750, seed 10) are identical with the CPU's own OpenBLAS kernel and with the
    oldest one (Prescott); with their centroids as BLAS dots, d2oc's and lloyd's runs differ here."""
    native, prescott = _decisions(None), _decisions("Prescott")
    assert sorted(native) == sorted(prescott) and len(native) >= 6
    differ = {name: (native[name], prescott[name]) for name in native if native[name] != prescott[name]}
    assert not differ, differ
