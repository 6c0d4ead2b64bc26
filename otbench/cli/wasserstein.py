"""``otbench wasserstein SOURCE TARGET [--cost euclidean|sqeuclidean]``: certified W1 or W2 between two weighted
point files.

A point file is a CSV with the header ``x,y,mass`` (one point per row) or a
``.npy`` array with three columns ``x, y, mass``. ``--cost euclidean`` (default)
prints W1; ``--cost sqeuclidean`` prints W2² (the optimal value of the squared
cost) and W2 (its square root), each with its certified interval. Bad input (a
missing file, a wrong header or shape, NaN or negative masses, totals that
differ by more than a relative 1e-9, an unknown cost, an unknown or unavailable
solver or one that cannot take the cost) is one ``ValueError`` that the
``otbench`` entry point prints as one line with exit code 2, before anything is
written.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
from pathlib import Path

import numpy as np

from ..errors import InputError

__all__ = ["register", "cmd_wasserstein", "read_weighted_points"]

HEADER = ("x", "y", "mass")


def _table(path: Path) -> np.ndarray:
    if not path.is_file():
        raise InputError(f"point file {str(path)!r} does not exist")
    try:
        if path.suffix.lower() == ".npy":
            return np.asarray(np.load(path, allow_pickle=False), dtype=np.float64)
        with open(path, encoding="utf-8") as fh:
            header = tuple(h.strip().lower() for h in fh.readline().strip().split(","))
        if header != HEADER:
            raise InputError(f"point file {str(path)!r}: the first line must be the header 'x,y,mass', "
                             f"got {','.join(header)!r}")
        return np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, dtype=np.float64)
    except (OSError, TypeError) as exc:
        raise InputError(f"point file {str(path)!r} could not be read: {exc}") from None
    except ValueError as exc:
        if str(exc).startswith("point file"):
            raise
        raise InputError(f"point file {str(path)!r} could not be read as numbers: {exc}") from None


def read_weighted_points(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Points ``(k, 2)`` and masses ``(k,)`` from a CSV (header ``x,y,mass``) or a 3-column ``.npy`` file.

    Raises ``ValueError`` naming the file and what is wrong: not found, wrong
    header, not ``k x 3`` with ``k >= 1``, non-finite values, negative masses.
    """
    path = Path(path)
    arr = _table(path)
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 1:
        raise InputError(f"point file {str(path)!r} must hold k >= 1 rows of 3 columns x, y, mass; got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"point file {str(path)!r} has NaN or inf values (coordinates and masses must be finite)")
    if np.any(arr[:, 2] < 0):
        row = int(np.argmax(arr[:, 2] < 0))
        raise InputError(f"point file {str(path)!r}: masses must be >= 0, row {row + 1} has mass {float(arr[row, 2])!r}")
    return np.ascontiguousarray(arr[:, :2]), np.ascontiguousarray(arr[:, 2])


def _param(text: str) -> tuple[str, object]:
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise argparse.ArgumentTypeError(f"must be KEY=VALUE, got {text!r}")
    try:
        return key.strip(), json.loads(value)
    except json.JSONDecodeError:
        return key.strip(), value


def register(sub) -> None:
    """Add the ``wasserstein`` sub-command to ``otbench``'s sub-parsers."""
    w = sub.add_parser("wasserstein", help="certified W between two weighted point files (x,y,mass)")
    w.add_argument("source", type=Path, help="CSV with header x,y,mass, or .npy with 3 columns")
    w.add_argument("target", type=Path, help="the same format; equal total mass (to 1e-9 relative)")
    w.add_argument("--cost", default="euclidean", metavar="{euclidean,sqeuclidean}",
                   help="the cost of a pair: euclidean (the value is W1, default) or sqeuclidean (W2^2, and W2)")
    w.add_argument("--solver", default="exact",
                   help="transport solver (see `otbench solvers`); default exact: dense emd up to 2e6 pairs (W1: "
                        "after the mass both sides hold at the same points is set aside), else emd-shortlist")
    w.add_argument("--param", type=_param, action="append", default=[], metavar="KEY=VALUE",
                   help="solver parameter, e.g. epsilon=0.01 (repeatable)")
    w.add_argument("--plan", type=Path, help="write the plan: .npz (scipy.sparse) or CSV rows i,j,mass")
    w.add_argument("--potentials", type=Path, help="write the feasible potentials: .npz (u, v) or CSV side,index,value")
    w.add_argument("--json", action="store_true", help="print one JSON object instead of text")


@contextlib.contextmanager
def _stdout_to_stderr():
    """Send what C libraries print on fd 1 (HiGHS's banner) to stderr, so --json stays parseable."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def _check_solver(name: str, cost: str = "euclidean") -> None:
    from ..registry import list_solvers

    infos = {i.name: i for i in list_solvers(problem=None)}
    transport = sorted(n for n, i in infos.items() if i.problem == "transport")
    if name == "exact":
        return
    if name not in infos or infos[name].problem != "transport":
        raise InputError(f"--solver: unknown transport solver {name!r}; choose exact or one of {', '.join(transport)}")
    if not infos[name].available:
        raise InputError(f"--solver: {name!r} is unavailable here ({infos[name].reason})")
    if cost not in infos[name].costs:
        raise InputError(f"--solver: {name!r} cannot take --cost {cost} (it takes: {', '.join(infos[name].costs)})")


def _write_outputs(args, result) -> list[str]:
    from ..io import write_atomic

    done = []
    if args.plan is not None and result.plan is not None:
        coo = result.plan.tocoo()
        rows = np.column_stack([coo.row, coo.col, coo.data])

        def plan_writer(p):
            if args.plan.suffix.lower() == ".npz":
                import scipy.sparse as sp

                with open(p, "wb") as fh:
                    sp.save_npz(fh, sp.csr_array(coo))
            else:
                np.savetxt(p, rows, delimiter=",", header="i,j,mass", comments="", fmt=["%d", "%d", "%.17g"])

        write_atomic(args.plan, plan_writer)
        done.append(str(args.plan))
    if args.potentials is not None and result.potentials is not None:
        u, v = result.potentials

        def pot_writer(p):
            if args.potentials.suffix.lower() == ".npz":
                with open(p, "wb") as fh:
                    np.savez(fh, u=u, v=v)
            else:
                with open(p, "w", encoding="utf-8") as fh:
                    fh.write("side,index,value\n")
                    for side, vec in (("source", u), ("target", v)):
                        fh.writelines(f"{side},{k},{val!r}\n" for k, val in enumerate(vec.tolist()))

        write_atomic(args.potentials, pot_writer)
        done.append(str(args.potentials))
    return done


def cmd_wasserstein(args: argparse.Namespace) -> int:
    """Run ``otbench wasserstein``; ``ValueError`` for bad input (exit 2 from the entry point)."""
    from ..transport import TransportProblem, solve
    from ..transport.problem import COSTS

    cost = getattr(args, "cost", "euclidean")
    if cost not in COSTS:
        raise InputError(f"--cost must be one of {', '.join(COSTS)}, got {cost!r}")
    _check_solver(args.solver, cost)
    for out in (args.plan, args.potentials):
        if out is not None and out.exists() and out.is_dir():
            raise InputError(f"output {str(out)!r} is a folder, not a file")
    x, a = read_weighted_points(args.source)
    y, b = read_weighted_points(args.target)
    try:
        problem = TransportProblem(x, a, y, b, cost=cost)
    except ValueError as exc:
        raise InputError(f"{exc} (a: masses of {str(args.source)!r}, b: masses of {str(args.target)!r})") from None
    params = dict(args.param)
    if args.plan is not None and args.solver != "exact":
        params.setdefault("keep_plan", True)
    with _stdout_to_stderr():
        result = solve(problem, args.solver, **params)
    written = _write_outputs(args, result)
    if args.json:
        print(json.dumps({**result.to_dict(), "cost": cost, "n": problem.n, "m": problem.m, "written": written}))
    else:
        q = result.quantity
        print(f"{q} = {result.value:.12g}  ({result.status}; {result.lower:.12g} <= {q} <= {result.upper:.12g}, "
              f"relative gap {result.relative_gap:.2g}; cost {cost})")
        if result.distance_name != q:
            lo, hi = result.distance_interval
            print(f"{result.distance_name} = {result.distance:.12g}  ({lo:.12g} <= {result.distance_name} <= {hi:.12g})")
        print(f"solver {result.solver}, {problem.n} x {problem.m} points, {result.seconds:.3f} s; {result.message}")
        for path in written:
            print(f"wrote {path}")
    return 0 if result.status in ("optimal", "approximate") else 1
