"""Accuracy against time for every transport solver, the way benchopt samples a solver.

:func:`bench_transport` runs every registered transport solver
(``solvers/transport/*.py``) on the problem families of
:mod:`otbench.bench.transport.families` and returns one tidy table (a pandas
``DataFrame``, one row per solver x instance x budget (or repeat), the machine
and the package versions on every row).

How a solver is sampled
-----------------------
* An **exact** solver is timed ``repeats`` times per instance.
* An **approximate** solver is run once per point of its ``sampling`` schedule
  (the class attribute, e.g. ``{"epsilon": (...), "max_iter": (...)}``): the
  grid in the schedule's order, the last axis (``max_iter`` or
  ``time_limit`` when present) being the budget. Each run starts from scratch,
  so a row's time is the time to get that answer. Within one setting of the
  other axes the budgets stop growing once a run returned before its budget
  (it converged: a larger budget gives the same answer), failed, took more
  than ``run_cap`` seconds, or the next budget is predicted to (a line
  through the runs so far; after one run, that run's time scaled by the budget
  ratio against 80 % of ``time_limit``); the rest are recorded ``"skipped"``
  with the reason. Approximate solvers with a ``time_limit`` parameter are
  given ``run_cap`` (exact solvers never get a time budget: they run to their
  certificate or the ``time_limit``).

Every instance is solved once per cost of ``costs`` (W1 and W2², :mod:`.axes`:
a squared-cost instance's id ends in ``"@sqeuclidean"``), and the real DOTmark
images (family ``dotmark-files``, :mod:`.dotmark_files`) join when
``dotmark_dir`` is given.

Every row records its ``cost``, the answer ``value`` and its certified interval
``[lower, upper]`` (:class:`~otbench.transport.TransportResult`), the raw
plan's marginal violation, the time, and the peak resident memory of the call
(``rss_peak``: Linux ``VmHWM`` after resetting it through
``/proc/self/clear_refs`` just before the call; ``rss_delta``: that minus the
resident memory before it). After the run, each instance's ``W*`` is taken
from a certified exact answer (:data:`REFERENCE_ORDER`) -- run as an extra
``role = "reference"`` cell with ``solve(..., "exact")`` when no exact solver
of the bench certified one -- and every row gets ``rel_error = |value - W*| /
W*`` and ``interval_ok`` (``lower <= W* <= upper`` to 1e-9 relative: the
certificate checked against an independently computed optimum).

Each cell (one solver on one family at one size, all its instances) runs in a
fresh child process on the harness of :mod:`otbench.bench.harness` (worker: :mod:`.worker`)
(the same per-call ``time_limit``, ``cell_budget`` (here per instance),
``warmup``, statuses and checkpointing; a call that times out skips that
solver on every later cell at least as large, ``max(n, m)``, in any family).
Solvers whose ``fits`` refuses an instance (memory), or that cannot take its cost, get ``"skipped"`` rows.
The numerics stay in this module; :mod:`otbench.bench.transport.report` writes files.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from ..._checks import check_float, check_int
from ...errors import InputError, InputTypeError
from ...transport.base import DEFAULT_MEMORY_BYTES, check_cost_taken
from ..harness import COMMON_COLUMNS, Cell, Run, check_common, frame, guard
from ..machine import MACHINE_COLUMNS
from .axes import DEFAULT_COST, FILE_FAMILY, check_costs, check_file_options, with_cost
from .axes import check_families as _check_families
from .families import make_instances
from .worker import WORKER_KIND

__all__ = [
    "TRANSPORT_COLUMNS", "TRANSPORT_OK", "REFERENCE_ORDER", "SIZE_CLASSES", "TARGETS", "default_settings",
    "schedule", "bench_transport", "size_class", "solver_infos", "check_families", "attach_reference", "cpu_note",
]

_S, _F, _I, _NI, _B, _NB = "str", "float64", "int64", "Int64", "bool", "boolean"

#: Columns of the transport table (name -> pandas dtype): the common ones, these, then the machine's.
TRANSPORT_COLUMNS = {
    **COMMON_COLUMNS,
    "role": _S,  # "solver" (a measured solver) or "reference" (the extra W* solve)
    "family": _S,  # one of otbench.bench.transport.axes.BENCH_FAMILIES
    "cost": _S,  # the problem's cost: "euclidean" (W1) or "sqeuclidean" (W2²)
    "n": _I, "m": _I,  # source and target points
    "gen_size": _I,  # the generator's size argument: step t (in-loop), n (clouds), resolution r (dotmark, files)
    "size_class": _S,  # "paper", "1e4" or "" (SIZE_CLASSES)
    "exact": _B,  # the solver's own claim
    "sample": _I,  # index in the solver's schedule (exact solvers: 0)
    "params": _S,  # the schedule point as JSON (e.g. {"epsilon": 0.01, "max_iter": 100})
    "epsilon": _F,  # relative to the problem's cost_scale (NaN for exact solvers)
    "budget": _F,  # the budget axis' value (max_iter or time_limit; NaN for exact solvers)
    "value": _F, "lower": _F, "upper": _F,
    "certified": _NB,  # status == "optimal": upper - lower within the 1e-9 tolerance
    "rel_gap": _F,  # (upper - lower) / |upper|
    "marginal_error": _F,  # L1 violation of the raw plan's marginals
    "iterations": _NI,
    "solver_seconds": _F,  # TransportResult.seconds
    "certificate_seconds": _F,
    "rss_peak": _F,  # bytes: peak resident memory of the child during the call
    "rss_delta": _F,  # bytes: rss_peak - resident memory before the call
    "w_star": _F,  # the instance's certified exact W
    "w_star_solver": _S,
    "rel_error": _F,  # |value - w_star| / w_star
    "rel_error_upper": _F,  # |upper - w_star| / w_star (the feasible plan's error)
    "interval_ok": _NB,  # lower <= w_star <= upper (1e-9 relative slack)
    "generate_seconds": _F,  # time to generate the instance (for in-loop: the exploration that captured it)
    "warmup_seconds": _F,
    **MACHINE_COLUMNS,
}

#: Statuses of a measured transport row.
TRANSPORT_OK = ("optimal", "approximate")

#: Exact solvers whose certified answer is taken as W*, in this order of preference.
REFERENCE_ORDER = ("emd", "emd-shortlist", "highs-ot", "clarabel-ot", "assignment")

#: The accuracy targets of the report (0.0: the exact value, certified).
TARGETS = (1e-2, 1e-4, 0.0)

#: The report's two sizes: which generator size of each family group is "paper" and which "1e4"
#: (in-loop: every step captured from the paper's own run, N = 1600, M = 3000).
SIZE_CLASSES = {
    "paper": {"uniform": 1600, "gmm": 1600, "dotmark": 32, FILE_FAMILY: 32},
    "1e4": {"uniform": 10_000, "gmm": 10_000, "dotmark": 128, FILE_FAMILY: 128},
}

_QUICK_SCENARIO = {"N": 120, "M": 60}

_DEFAULTS = {
    "full": dict(
        sizes={"inloop": (250, 1000), "uniform": (100, 316, 1000, 1600, 3162, 10000),
               "gmm": (316, 1600, 10000), "dotmark": (32, 64, 128), FILE_FAMILY: (32, 64, 128)},
        costs=("euclidean", "sqeuclidean"),
        repeats=3, time_limit=25.0, cell_budget=25.0, run_cap=5.0, total_budget=1800.0),
    "quick": dict(
        sizes={"inloop": (30,), "uniform": (30, 60), "gmm": (40,), "dotmark": (8,), FILE_FAMILY: (32,)},
        costs=("euclidean",), repeats=1, time_limit=20.0, cell_budget=6.0, run_cap=1.0, total_budget=math.inf),
}


def default_settings(quick: bool = False) -> dict[str, Any]:
    """The default ``sizes`` (per family group), ``costs``, ``repeats``, ``time_limit``, ``cell_budget``, ``run_cap``,
    ``total_budget``.

    ``sizes`` maps ``"inloop"`` (steps ``t``), ``"uniform"``, ``"gmm"``
    (``n = m``), ``"dotmark"`` and ``"dotmark-files"`` (resolutions) to tuples.
    """
    d = _DEFAULTS["quick" if quick else "full"]
    return {**d, "sizes": dict(d["sizes"])}


def size_class(family: str, gen_size: int, params=None) -> str:
    """``"paper"``, ``"1e4"`` or ``""``: the report's size class of a generated group (:data:`SIZE_CLASSES`).

    ``gen_size`` is the generator's size argument (n for clouds, the resolution
    for DOTmark); in-loop problems are ``"paper"`` when captured from the
    paper's scenario size (``params`` with ``N = 1600``, ``M = 3000``).
    """
    if family.startswith("inloop-"):
        p = params or {}
        return "paper" if (p.get("N"), p.get("M")) == (1600, 3000) else ""
    for name, sizes in SIZE_CLASSES.items():
        if sizes.get(family) == gen_size:
            return name
    return ""


def _group(family: str) -> str:
    return "inloop" if family.startswith("inloop-") else family


# ---------------------------------------------------------------------------
# Schedules


def _budget_axis(sampling: Mapping[str, Sequence]) -> str | None:
    for k in ("max_iter", "time_limit"):
        if k in sampling:
            return k
    return list(sampling)[-1] if sampling else None


def schedule(sampling: Mapping[str, Sequence]) -> list[dict[str, Any]]:
    """The grid of a solver's ``sampling`` as a list of parameter dicts, budget axis innermost.

    Examples
    --------
    >>> schedule({"epsilon": (0.1, 0.01), "max_iter": (10, 100)})
    [{'epsilon': 0.1, 'max_iter': 10}, {'epsilon': 0.1, 'max_iter': 100}, {'epsilon': 0.01, 'max_iter': 10}, {'epsilon': 0.01, 'max_iter': 100}]
    """
    if not sampling:
        return [{}]
    budget = _budget_axis(sampling)
    keys = [k for k in sampling if k != budget] + [budget]
    return [dict(zip(keys, vals)) for vals in itertools.product(*(tuple(sampling[k]) for k in keys))]


# ---------------------------------------------------------------------------
# The run


class _TransportRun(Run):
    """:class:`otbench.bench.harness.Run` with the transport table's columns and a skip rule per solver x family."""

    total_budget = math.inf
    started = 0.0

    def _skip(self, cell: Cell, message: str) -> None:
        self.not_run(cell.base, cell.keys, cell.per_instance, "skipped", message)
        if self.checkpoint is not None:
            self.checkpoint(self.frame())

    def cell(self, cell: Cell, info) -> None:
        hit = self.timed_out_at.get(cell.solver)
        used = time.monotonic() - self.started
        if cell.base.get("role") == "solver" and (info is None or info.available) and used > self.total_budget:
            return self._skip(cell, f"not run: the bench's total budget of {self.total_budget:g} s was used up")
        if (info is None or info.available) and hit is not None and hit <= cell.size:
            return self._skip(cell, f"not run: timed out at the size {hit} (max(n, m)), not larger than this one")
        saved = self.timed_out_at.pop(cell.solver, None)
        per_instance = self.cell_budget
        self.cell_budget = per_instance * max(1, len(cell.payload.get("problems", ())))  # (budget per instance)
        try:
            super().cell(cell, info)
        finally:
            self.cell_budget = per_instance
        if saved is not None and cell.solver not in self.timed_out_at:
            self.timed_out_at[cell.solver] = saved

    def frame(self):
        rows = []
        for r in self.rows:
            r = {**self.meta, **r}
            inst = r.get("instance")
            if isinstance(inst, tuple):
                r["instance"], r["sample"] = inst
            rows.append(r)
        return frame(rows, TRANSPORT_COLUMNS)


def solver_infos(solvers: Sequence[str] | None) -> list:
    """The registered transport solvers asked for, checked.

    Parameters
    ----------
    solvers : sequence of str, str or None
        Transport solver names; ``None`` is every registered one (available or not).

    Returns
    -------
    list of SolverInfo

    Raises
    ------
    InputError
        On an unknown name, an empty list or a repeated name.
    """
    from ...transport.solve import transport_solvers
    from ..benches import pick_solvers

    infos = transport_solvers()
    return infos if solvers is None else pick_solvers(infos, solvers, "transport solver")


def check_families(families: Sequence[str] | None, dotmark_dir=None) -> tuple[str, ...]:
    """The family names asked for, checked (:func:`otbench.bench.transport.axes.check_families`).

    ``None`` is every generated family of
    :data:`~otbench.bench.transport.families.FAMILIES`, and ``dotmark-files``
    when ``dotmark_dir`` is given.

    Raises
    ------
    InputError
        On an unknown or repeated name, none, or ``dotmark-files`` without a folder.
    """
    return _check_families(families, dotmark_dir)


def _check_sizes(sizes, defaults: dict) -> dict[str, tuple[int, ...]]:
    if sizes is None:
        return defaults
    if not isinstance(sizes, Mapping):
        raise InputTypeError(f"sizes must map family groups ({', '.join(defaults)}) to sequences of sizes, got {sizes!r}")
    out = dict(defaults)
    for k, v in sizes.items():
        if k not in defaults:
            raise InputError(f"sizes: unknown family group {k!r}; known: {', '.join(defaults)}")
        v = (v,) if isinstance(v, int) else tuple(v)
        if not v:
            raise InputError(f"sizes[{k!r}] must hold at least one size")
        low = 2 if k in ("dotmark", FILE_FAMILY) else 1
        out[k] = tuple(sorted({check_int(f"sizes[{k!r}] (each)", s, low=low) for s in v}))
    return out


def _instances(families, sizes, seed: int, scenario, costs=(DEFAULT_COST,), files=None) -> list[tuple]:
    """``(family, size, instances, seconds, gen_size, size_class)`` per cell group (size: the largest
    ``max(n, m)``), one group per cost (:func:`~otbench.bench.transport.axes.with_cost`), in run order.

    The report's size classes run first (paper, then 1e4), then the rest by
    size, each cost after the other; the DOTmark groups (eight or ten instances
    each) come after all others, so that a ``total_budget`` cuts them first.
    ``files`` holds the loaded ``dotmark-files`` instances by resolution.
    """
    from .families import inloop_instances

    groups = []
    inloop = [f for f in families if f.startswith("inloop-")]
    if inloop:
        t0 = time.perf_counter()
        got = inloop_instances(sizes["inloop"], readings=[f.removeprefix("inloop-") for f in inloop], scenario=scenario)
        secs = time.perf_counter() - t0
        for f in inloop:
            for t in sizes["inloop"]:
                insts = [i for i in got if i.family == f and i.params["t"] == t]
                groups.append((f, max(i.size for i in insts), insts, secs, t, size_class(f, t, insts[0].params)))
    for f in families:
        if f in inloop:
            continue
        for s in sizes[f]:
            t0 = time.perf_counter()
            insts = files[s] if f == FILE_FAMILY else make_instances(f, s, seed=seed)
            groups.append((f, max(i.size for i in insts), insts, time.perf_counter() - t0, s, size_class(f, s)))
    order = {"paper": 0, "1e4": 1, "": 2}
    groups = [(f, size, [with_cost(i, c) for i in insts], secs, s, klass)
              for c in costs for f, size, insts, secs, s, klass in groups]
    return sorted(groups, key=lambda g: (g[0] in ("dotmark", FILE_FAMILY), order[g[5]], g[1]))


def _payload_problem(inst) -> tuple:
    p = inst.problem
    return (np.asarray(p.x), np.asarray(p.a), np.asarray(p.y), np.asarray(p.b), p.cost)


def _takes(obj, problem, memory_bytes: float) -> tuple[bool, str]:
    """The solver's ``fits``, after whether it takes the problem's cost at all (grid-flow: W2² only; the
    transport layer's own check and message)."""
    try:
        check_cost_taken(obj, problem)
    except InputError as exc:
        return False, str(exc)
    return obj.fits(problem, memory_bytes)


def _cell_for(info, cls, family: str, size: int, insts: list, gen_seconds: float, gen_size: int, klass: str, *,
              repeats: int, warmup: int,
              run_cap: float, memory_bytes: float, time_limit: float, role: str = "solver") -> tuple[Cell, list[tuple]]:
    """The cell of one solver on one group, and the (instance, sample) keys its ``fits`` refused."""
    sampling = {} if cls is None or cls.exact else dict(cls.sampling)
    points = schedule(sampling)
    budget_key = _budget_axis(sampling)
    params = {} if cls is None else dict(cls.parameters)
    obj = None
    if cls is not None and info.available:
        from ...registry import get_solver

        obj = get_solver(info.name)
    keys, refused, per_instance, problems = [], [], {}, {}
    reps = range(repeats) if not sampling else range(1)
    for inst in insts:
        ok, why = (True, "") if obj is None else _takes(obj, inst.problem, memory_bytes)
        for j, pt in enumerate(points):
            k = (inst.id, j)
            per_instance[k] = {"family": family, "cost": inst.problem.cost, "n": inst.problem.n, "m": inst.problem.m,
                               "params": json.dumps(pt, sort_keys=True),
                               "epsilon": float(pt.get("epsilon", math.nan)),
                               "budget": float(pt.get(budget_key, math.nan)) if budget_key else math.nan,
                               "generate_seconds": gen_seconds, "gen_size": gen_size, "size_class": klass}
            if not ok:
                refused.append((k, why))
        if ok:
            problems[inst.id] = _payload_problem(inst)
    for rep in reps:
        for inst in insts:
            if inst.id in problems:
                keys += [((inst.id, j), rep) for j in range(len(points))]
    name = "exact" if info is None else info.name
    base = {"solver": name if role == "solver" else f"reference:{name}",
            "solver_version": "" if info is None else info.version, "size": size,
            "exact": True if info is None else bool(info.exact), "role": role}
    payload = {"solver": name, "problems": problems, "points": points, "budget_key": budget_key,
               "solver_time_limit": "time_limit" in params and not (info is None or info.exact),  # (approximate only)
               "run_cap": float(run_cap), "warmup": warmup, "cost": insts[0].problem.cost if insts else DEFAULT_COST,
               "time_limit": float(time_limit)}
    cell = Cell(WORKER_KIND, name, size, keys, payload, base, per_instance)
    return cell, refused


def _checked_options(d: dict, families, sizes, repeats, warmup: int, time_limit, cell_budget, run_cap,
                     total_budget, memory_bytes: float, seed: int, costs=None, dotmark_dir=None,
                     dotmark_pairs: int = 1) -> dict[str, Any]:
    """The bench's options checked one after another (``d``'s defaults where None), by name.

    The ``dotmark-files`` family's files are read and checked here, before any solve.
    """
    families = check_families(families, dotmark_dir)
    sizes = _check_sizes(sizes, d["sizes"])
    costs = d["costs"] if costs is None else check_costs(costs)
    repeats = d["repeats"] if repeats is None else repeats
    time_limit = d["time_limit"] if time_limit is None else time_limit
    cell_budget = d["cell_budget"] if cell_budget is None else cell_budget
    run_cap = d["run_cap"] if run_cap is None else check_float("run_cap", run_cap, low=0.0, low_open=True)
    total_budget = d["total_budget"] if total_budget is None else check_float("total_budget", total_budget, low=0.0,
                                                                              low_open=True)
    check_common(repeats, warmup, time_limit, cell_budget)
    check_float("memory_bytes", memory_bytes, low=0.0, low_open=True)
    seed = check_int("seed", seed, low=0)
    files = check_file_options(dotmark_dir, sizes[FILE_FAMILY], dotmark_pairs) if FILE_FAMILY in families else {}
    return dict(families=families, sizes=sizes, costs=costs, repeats=repeats, warmup=warmup, time_limit=time_limit,
                cell_budget=cell_budget, run_cap=run_cap, total_budget=total_budget, memory_bytes=memory_bytes,
                seed=seed, files=files)


def _bench_scenario(scenario, quick: bool):
    """The in-loop families' scenario: ``scenario``, else (quick) the paper's map with :data:`_QUICK_SCENARIO`."""
    if scenario is None and quick:
        from ...scenario import paper_scenario

        scenario = paper_scenario().replace(**_QUICK_SCENARIO)
    return scenario


def _transport_cells(run: _TransportRun, infos: list, scenario, o: dict[str, Any]) -> None:
    """Run every solver (exact ones first: W* early) on every instance group, then the W* reference cells."""
    from ...registry import solver_class

    classes = {i.name: _class_or_none(solver_class, i.name) for i in infos}
    order = sorted(infos, key=lambda i: (not i.exact, i.name))
    run.started = time.monotonic()
    run.progress.cell("generating instances")
    groups = _instances(o["families"], o["sizes"], o["seed"], scenario, o["costs"], o["files"])
    opts = {k: o[k] for k in ("repeats", "warmup", "run_cap", "memory_bytes", "time_limit")}
    for family, size, insts, secs, gen_size, klass in groups:
        for info in order:
            cell, refused = _cell_for(info, classes[info.name], family, size, insts, secs, gen_size, klass, **opts)
            _add_refused(run, cell, refused)
            run.progress.bar.total = (run.progress.bar.total or 0) + len(cell.keys)
            if cell.keys or not info.available:
                run.cell(cell, info)
    _reference_cells(run, groups, opts)
    attach_reference(run.rows)


def bench_transport(families: Sequence[str] | None = None, *, sizes: Mapping[str, Sequence[int]] | None = None,
                    solvers: Sequence[str] | None = None, repeats: int | None = None, warmup: int = 1,
                    time_limit: float | None = None, cell_budget: float | None = None, run_cap: float | None = None,
                    total_budget: float | None = None, memory_bytes: float = DEFAULT_MEMORY_BYTES, seed: int = 0,
                    costs: Sequence[str] | None = None, dotmark_dir: str | os.PathLike | None = None,
                    dotmark_pairs: int = 1, scenario=None, quick: bool = False, progress: bool | None = None,
                    checkpoint: Callable[[Any], None] | None = None, command: str = ""):
    """Accuracy against time of every transport solver on every problem family (module docstring).

    Parameters
    ----------
    families : sequence of str, optional
        Any of :data:`~otbench.bench.transport.axes.BENCH_FAMILIES` (default:
        every generated family, and ``dotmark-files`` when ``dotmark_dir`` is given).
    sizes : mapping, optional
        Per family group, overriding :func:`default_settings`: ``"inloop"``
        (steps t of agent 0), ``"uniform"``, ``"gmm"`` (n = m), ``"dotmark"``
        (resolutions r, one image pair per class), ``"dotmark-files"``
        (DOTmark resolutions, ``dotmark_pairs`` pairs per class).
    solvers : sequence of str, optional
        Transport solver names (default every registered one, available or not).
    repeats : int, optional
        Timed calls per instance of an exact solver (default 3; quick 1).
    warmup : int
        Untimed calls per cell on a 10 x 12 problem first.
    time_limit : float, optional
        Seconds one call may take before the child is killed (default 25; quick 20).
    cell_budget : float, optional
        Seconds one solver may spend per instance of one family at one size (the
        cell's budget is this times its instances; default 25; quick 6).
    run_cap : float, optional
        An approximate solver's budgets stop growing after a run this long
        (or predicted this long); also passed as ``time_limit`` to solvers
        that take one (default 5; quick 1).
    total_budget : float, optional
        Seconds after which no further solver cell starts (its rows are
        ``"skipped"``; the W* reference cells still run). Default 1800; quick: none.
    memory_bytes : float
        Memory budget handed to each solver's ``fits`` (and to ``"exact"``'s choice).
    seed : int
        Seed of the clouds and images.
    costs : sequence of str, optional
        Every instance is solved once per cost (``"euclidean"``: W1,
        ``"sqeuclidean"``: W2²; default both; quick: Euclidean only).
    dotmark_dir : path, optional
        DOTmark's data folder (``<Class>/data<RES>_<ID>.csv``,
        :mod:`~otbench.bench.transport.dotmark_files`): the ``dotmark-files``
        family joins the bench. Every file needed is read and checked first.
    dotmark_pairs : int
        Standard pairs per class and resolution of ``dotmark-files`` (the first ``k`` of 45; default 1).
    scenario : Scenario, optional
        Scenario of the in-loop families (default the paper's; quick: the paper's
        map with ``N = 120, M = 60``).
    quick, progress, checkpoint, command
        As in :func:`otbench.bench.bench_steplp`.

    Returns
    -------
    pandas.DataFrame
        Columns :data:`TRANSPORT_COLUMNS`, one row per solver x instance x
        schedule point (exact: x repeat), plus ``role == "reference"`` rows
        for the W* solves that no exact solver of the bench provided.
    """
    o = _checked_options(default_settings(quick), families, sizes, repeats, warmup, time_limit, cell_budget, run_cap,
                         total_budget, memory_bytes, seed, costs, dotmark_dir, dotmark_pairs)
    infos = solver_infos(solvers)
    scenario = _bench_scenario(scenario, quick)
    run = _TransportRun("transport", columns=TRANSPORT_COLUMNS, time_limit=o["time_limit"], cell_budget=o["cell_budget"], warmup=warmup,
                        command=command, checkpoint=checkpoint, progress=progress, total=0)
    run.total_budget = o["total_budget"]
    return guard(run, lambda: _transport_cells(run, infos, scenario, o))


def _class_or_none(solver_class, name: str):
    try:
        return solver_class(name)
    except Exception:  # noqa: BLE001 - a file that does not load: its rows say "unavailable"
        return None


def _add_refused(run: Run, cell: Cell, refused: list[tuple]) -> None:
    for k, why in refused:
        run.rows.append({**cell.base, **cell.per_instance[k], "instance": k, "repeat": 0, "status": "skipped",
                         "message": f"not run: {why}"})


def _certified_value(rows: list[dict]) -> dict[str, tuple[float, str]]:
    """Each instance's W* from the certified exact rows, by :data:`REFERENCE_ORDER` (then any exact solver)."""
    found: dict[str, dict[str, float]] = {}
    for r in rows:
        inst = r["instance"][0] if isinstance(r["instance"], tuple) else r["instance"]
        if r.get("exact") and r.get("status") == "optimal" and np.isfinite(r.get("value", np.nan)):
            name = r["solver"].removeprefix("reference:")
            found.setdefault(inst, {}).setdefault(name, float(r["value"]))
    out = {}
    for inst, vals in found.items():
        name = next((s for s in REFERENCE_ORDER if s in vals), None) or sorted(vals)[0]
        out[inst] = (vals[name], name)
    return out


def _reference_cells(run: Run, groups, opts) -> None:
    """Solve, with ``solve(..., "exact")``, the instances no exact solver of the bench certified."""
    have = _certified_value(run.rows)
    for family, size, insts, secs, gen_size, klass in groups:
        todo = [i for i in insts if i.id not in have]
        if not todo:
            continue
        cell, _ = _cell_for(None, None, family, size, todo, secs, gen_size, klass,
                            **{**opts, "repeats": 1, "memory_bytes": 2**62},
                            role="reference")
        run.progress.bar.total = (run.progress.bar.total or 0) + len(cell.keys)
        run.cell(cell, None)


def attach_reference(rows: list[dict]) -> None:
    """Set each row's ``w_star``, ``w_star_solver``, ``rel_error``, ``rel_error_upper`` and ``interval_ok``, in place.

    ``W*`` of an instance is the certified exact answer of its rows, by
    :data:`REFERENCE_ORDER`; rows whose instance has none are left as they are.
    """
    ref = _certified_value(rows)
    for r in rows:
        inst = r["instance"][0] if isinstance(r["instance"], tuple) else r["instance"]
        if inst not in ref:
            continue
        w, name = ref[inst]
        r["w_star"], r["w_star_solver"] = w, name
        if r.get("status") not in TRANSPORT_OK:
            continue
        scale = abs(w) if w != 0 else 1.0
        v, lo, up = (float(r.get(k, np.nan)) for k in ("value", "lower", "upper"))
        r["rel_error"] = abs(v - w) / scale
        r["rel_error_upper"] = abs(up - w) / scale if np.isfinite(up) else np.inf
        slack = 1e-9 * max(abs(w), 1e-12)
        r["interval_ok"] = bool(lo <= w + slack and up >= w - slack)


def cpu_note() -> str:
    """Which CPUs this process may use (the bench is meant to run under ``taskset -c 1``)."""
    cpus = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    return ",".join(map(str, cpus))
