"""The objective of a short plan, ``np.dot(units, d)``, in compiled code and to the last bit.

The reference takes a plan's cost ``W~`` as ``np.dot(units, d)`` (BLAS ``ddot``), and
every path must report the same float. For the few points of one hand-out, this
machine's ``ddot`` adds the products one after another with fused multiply-adds:
``fma(u_n, d_n, ... fma(u_2, d_2, u_1 * d_1))``; :func:`short_dot` does exactly that,
through LLVM's ``fma`` intrinsic. Another BLAS or CPU may add in another order, so
:func:`matches_numpy` compares both on a battery of vectors once per process, and the
indexed path uses :func:`short_dot` only where they agree (else ``np.vdot`` from Python,
as before): a different BLAS can cost speed, never a different run.
"""

from __future__ import annotations

import numpy as np

from .._jit import AVAILABLE
from .._jit import jit as _jit

__all__ = ["short_dot", "matches_numpy", "MAX_N"]

#: The longest plan :func:`matches_numpy` checks and the indexed path adds in a kernel (from 16 terms on, this
#: machine's ddot adds in SIMD blocks).
MAX_N = 15

if AVAILABLE:
    from llvmlite import ir
    from numba import types
    from numba.core import cgutils
    from numba.extending import intrinsic

    @intrinsic
    def _fma(typingctx, a, b, c):
        """``a * b + c`` with one rounding (LLVM's ``llvm.fma.f64``)."""
        sig = types.float64(types.float64, types.float64, types.float64)

        def codegen(context, builder, signature, args):
            dbl = ir.DoubleType()
            fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(dbl, [dbl, dbl, dbl]), "llvm.fma.f64")
            return builder.call(fn, args)

        return sig, codegen
else:  # (never called without numba: the indexed path needs the kernels)
    def _fma(a, b, c):
        raise RuntimeError("short_dot needs numba")


@_jit
def short_dot(u, d, n):
    """``u[:n] . d[:n]`` as this machine's BLAS ``ddot`` adds a short vector: a chain of fused multiply-adds."""
    s = u[0] * d[0]
    for p in range(1, n):
        s = _fma(u[p], d[p], s)
    return s


def matches_numpy() -> bool:
    """Whether :func:`short_dot` gives ``np.dot``'s float for every length 1..:data:`MAX_N` on a fixed battery
    (integer units against distances at several scales, ties and cancellation-free sums); checked once."""
    global _MATCHES
    if _MATCHES is None:
        rng = np.random.default_rng(20090143)
        ok = AVAILABLE
        for n in range(1, MAX_N + 1):
            if not ok:
                break
            u = rng.integers(1, 3000, (64, n)).astype(np.float64)
            d = rng.uniform(0.0, 1.0, (64, n)) * 10.0 ** rng.integers(-6, 6, (64, 1))
            ok = all(float(short_dot(a, b, n)) == float(np.dot(a, b)) for a, b in zip(u, d))
        _MATCHES = bool(ok)
    return _MATCHES


_MATCHES: bool | None = None
