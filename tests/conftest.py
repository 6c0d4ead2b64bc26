"""Test configuration: hypothesis profiles and the import path of the shared helpers of tests/.

The folders of tests/ mirror the package (``tests/transport/`` for ``otbench.transport``, ...) and have no
``__init__.py``: pytest's default import mode imports each test file by its basename, so basenames are unique
across tests/ (``tests/test_architecture.py`` checks it).

Profiles (select with the environment variable ``HYPOTHESIS_PROFILE``):

``dev`` (default)
    Modest ``max_examples`` for a quick local run.
``ci``
    More examples and no deadline (shared CI machines have noisy timings).
"""

from __future__ import annotations

import os
import sys
from datetime import timedelta
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

# ``tests/`` has no ``__init__.py``: make ``import hypothesis_strategies`` and
# ``import transport_oracle`` work however pytest is invoked, from any folder of tests/.
_HERE = str(Path(__file__).resolve().parent)
if _HERE not in sys.path:
    sys.path.insert(0, _HERE)

settings.register_profile(
    "dev",
    max_examples=25,
    deadline=timedelta(seconds=5),
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "ci",
    max_examples=120,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    print_blob=True,
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))


@pytest.fixture(scope="session", autouse=True)
def _warm_up_compiled_kernels():
    """Compile (or load from numba's cache) the engine's kernels once, so that no
    hypothesis example pays the compilation and trips the deadline."""
    try:
        import otbench

        sc = otbench.paper_scenario().replace(N=5, M=3, starts=((0.0, 0.0), (1.0, 1.0)))
        variants = [dict(neighbours="knn"), dict(neighbours="radius"), dict(comm="off"), dict(comm="pairwise"),
                    dict(h=6, N=8), dict(M=1, N=40)]  # (h = 6: the Held-Karp planner; M = 1: a step over many points)
        for changes in variants:
            # (named: path="auto" runs a run this small on numpy while the kernels are not compiled)
            otbench.explore(sc.replace(**changes), path="indexed")
            otbench.explore(sc.replace(**changes), observers=[lambda s: None], path="compiled")
    except Exception:  # the tests themselves will report what is wrong
        pass
    yield


@pytest.fixture
def unwritable_dir(tmp_path):
    """A folder nobody may write in: mode 0500 for a normal user, `chattr +i` (immutable) for root."""
    import os
    import shutil
    import subprocess

    d = tmp_path / "unwritable"
    d.mkdir()
    if os.geteuid() != 0:
        d.chmod(0o500)
        yield d
        d.chmod(0o700)
        return
    if shutil.which("chattr") is None or subprocess.run(["chattr", "+i", str(d)], capture_output=True).returncode:
        pytest.skip("running as root without chattr +i: no way to make a folder unwritable here")
    try:
        yield d
    finally:
        subprocess.run(["chattr", "-i", str(d)], capture_output=True)
