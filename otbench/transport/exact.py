"""Exact Wasserstein-1 distance between weighted point sets (eq. 1, p = 1, Euclidean cost).

.. math::

    W(\\mu, \\nu) = \\min_{\\pi \\ge 0} \\sum_{i,j} \\pi_{ij} \\lVert x_i - y_j \\rVert
    \\quad \\text{s.t.} \\quad \\sum_j \\pi_{ij} = a_i,\\ \\sum_i \\pi_{ij} = b_j

Backends:

``"pot"``
    POT's network simplex (``ot.emd``): the fast exact backend.
``"highs"``
    scipy ``linprog(method="highs")`` on the LP with a sparse constraint matrix:
    the reference check.
``"clarabel"``
    Clarabel's interior point on the same sparse LP (slower, less exact).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .._checks import check_choice, check_points
from ..errors import InputError, InputTypeError
from .problem import cost_between

__all__ = ["WassersteinResult", "wasserstein", "BACKENDS", "cost_matrix", "compare_backends", "BackendMismatch"]

BACKENDS = ("pot", "highs", "clarabel")


class BackendMismatch(RuntimeError):
    """Two exact backends disagreed beyond the tolerance."""


@dataclass(frozen=True, eq=False)
class WassersteinResult:
    """One exact W computation.

    Attributes
    ----------
    value : float
        ``W(mu, nu)`` (mass x distance); NaN unless ``status == "optimal"``.
    plan : ndarray or None
        The optimal plan, shape ``(len(a), len(b))``, when asked for.
    backend : str
        Which backend computed it.
    status : str
        ``"optimal"``, ``"failed"`` or ``"timeout"``.
    message : str
        The backend's own status text.
    seconds : float
        Time spent in the backend (cost matrix included).
    """

    value: float
    plan: np.ndarray | None
    backend: str
    status: str
    message: str
    seconds: float


def cost_matrix(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Euclidean distances ``||x_i - y_j||``, shape ``(len(x), len(y))``."""
    return cost_between(x, y)


def _check_masses(name: str, m: object, n: int) -> np.ndarray:
    try:
        arr = np.asarray(m, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InputTypeError(f"{name} must be an array of numbers: {exc}") from None
    if arr.shape != (n,):
        raise InputError(f"{name} must have {n} entries (one per point), got {arr.size}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise InputError(f"{name} must be finite and >= 0")
    return arr


def _pot(C, a, b, want_plan, time_limit):
    import ot

    plan, log = ot.emd(a, b, C, numItermax=10_000_000, log=True)
    warning = log.get("warning")
    status = "optimal" if warning is None else "failed"
    return float(log["cost"]), plan if want_plan else None, status, warning or "network simplex optimal"


def _sparse_lp(C, a, b):
    import scipy.sparse as sp

    m, n = C.shape
    rows = np.repeat(np.arange(m), n)
    cols = np.arange(m * n)
    A_rows = sp.csr_matrix((np.ones(m * n), (rows, cols)), shape=(m, m * n))
    A_cols = sp.csr_matrix((np.ones(m * n), (np.tile(np.arange(n), m), cols)), shape=(n, m * n))
    return sp.vstack([A_rows, A_cols], format="csr"), np.concatenate([a, b])


def _highs(C, a, b, want_plan, time_limit):
    from scipy.optimize import linprog

    scale = float(C.max()) if C.size and C.max() > 0 else 1.0
    A, rhs = _sparse_lp(C, a, b)
    res = linprog((C / scale).ravel(), A_eq=A, b_eq=rhs, bounds=(0, None), method="highs",
                  options={"time_limit": time_limit})
    status = {0: "optimal", 1: "timeout"}.get(res.status, "failed")
    if status != "optimal":
        return float("nan"), None, status, str(res.message)
    plan = res.x.reshape(C.shape)
    return float(res.fun) * scale, plan if want_plan else None, status, str(res.message)


def _clarabel(C, a, b, want_plan, time_limit):
    import clarabel
    import scipy.sparse as sp

    scale = float(C.max()) if C.size and C.max() > 0 else 1.0
    A_eq, rhs = _sparse_lp(C, a, b)
    k = C.size
    A = sp.vstack([A_eq, -sp.identity(k, format="csr")], format="csc")
    bvec = np.concatenate([rhs, np.zeros(k)])
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.time_limit = time_limit
    for attr in ("tol_gap_abs", "tol_gap_rel", "tol_feas"):
        setattr(settings, attr, 1e-12)
    solver = clarabel.DefaultSolver(
        sp.csc_matrix((k, k)), (C / scale).ravel(), A, bvec,
        [clarabel.ZeroConeT(A_eq.shape[0]), clarabel.NonnegativeConeT(k)], settings,
    )
    sol = solver.solve()
    st = str(sol.status)
    if st not in ("Solved", "AlmostSolved"):
        return float("nan"), None, "timeout" if "Time" in st else "failed", st
    x = np.asarray(sol.x)
    return float(np.dot((C / scale).ravel(), x)) * scale, x.reshape(C.shape) if want_plan else None, "optimal", st


_IMPL = {"pot": _pot, "highs": _highs, "clarabel": _clarabel}


def wasserstein(
    x: np.ndarray,
    a: np.ndarray,
    y: np.ndarray,
    b: np.ndarray,
    *,
    backend: str = "pot",
    return_plan: bool = False,
    time_limit: float = 600.0,
) -> WassersteinResult:
    """Exact ``W_1`` between ``sum_i a_i delta_{x_i}`` and ``sum_j b_j delta_{y_j}`` (eq. 1).

    Parameters
    ----------
    x, y : array, shape (m, 2) and (n, 2)
        Support points.
    a, b : array, shape (m,) and (n,)
        Non-negative masses with equal totals (to 1e-9 relative).
    backend : {"pot", "highs", "clarabel"}
        See the module docstring.
    return_plan : bool
        Fill ``plan`` in the result (memory ``m x n`` floats).
    time_limit : float
        Seconds allowed to the HiGHS and Clarabel backends.

    Returns
    -------
    WassersteinResult
    """
    check_choice("backend", backend, BACKENDS)
    x = check_points("x", x)
    y = check_points("y", y)
    a = _check_masses("a", a, len(x))
    b = _check_masses("b", b, len(y))
    sa, sb = a.sum(), b.sum()
    if abs(sa - sb) > 1e-9 * max(sa, sb, 1e-300):
        raise InputError(f"a and b must have equal totals, got {sa!r} and {sb!r}")
    t0 = time.perf_counter()
    C = cost_matrix(x, y)
    value, plan, status, message = _IMPL[backend](C, a, b, return_plan, float(time_limit))
    return WassersteinResult(value, plan, backend, status, message, time.perf_counter() - t0)


def compare_backends(x, a, y, b, *, backends=("pot", "highs"), rtol: float = 1e-9) -> dict[str, WassersteinResult]:
    """Compute W with several backends and raise :class:`BackendMismatch` if they disagree beyond ``rtol``."""
    results = {be: wasserstein(x, a, y, b, backend=be) for be in backends}
    ref = results[backends[0]]
    for be, r in results.items():
        if r.status != "optimal":
            raise BackendMismatch(f"backend {be!r} did not solve: {r.status} ({r.message})")
        scale = max(abs(ref.value), 1e-300)
        if abs(r.value - ref.value) > rtol * scale + 1e-15:
            raise BackendMismatch(
                f"backends disagree: {backends[0]} = {ref.value!r}, {be} = {r.value!r} (rtol {rtol:g})"
            )
    return results
