"""The one switch for every numba kernel of the package, and the decorator that compiles them.

Low level on purpose: the OT core (:mod:`otbench.transport`), the step LP (:mod:`otbench.steplp_kernels`)
and the engine (:mod:`otbench.engine`) all compile their kernels through :func:`jit`, so none of them
imports another's kernels for it. Importing this module imports numba (where it is installed and not
disabled); ``import otbench`` never imports it.

``AVAILABLE`` is False when numba is not installed, or the environment variable ``OTBENCH_DISABLE_NUMBA``
is set to anything but ``""`` or ``"0"``; :func:`jit` then returns the function unchanged (the numpy
reference paths are used instead).
"""

from __future__ import annotations

import os

__all__ = ["AVAILABLE", "JITTED", "jit", "numba"]

numba = None
if os.environ.get("OTBENCH_DISABLE_NUMBA", "") in ("", "0"):
    try:
        import numba
    except ImportError:
        numba = None

#: Whether the kernels are compiled (numba importable and not disabled).
AVAILABLE = numba is not None

#: Every kernel :func:`jit` made, in order (:mod:`otbench.engine.kernel_cache` reads their public
#: ``signatures`` and ``py_func``).
JITTED: list = []


def jit(f):
    """``f`` compiled by numba (cached on disk, no GIL, numpy's error model), or ``f`` itself without numba."""
    # error_model="numpy": x / 0.0 is inf or nan as in numpy, not ZeroDivisionError
    if not AVAILABLE:
        return f
    d = numba.njit(cache=True, nogil=True, error_model="numpy")(f)
    JITTED.append(d)
    return d
