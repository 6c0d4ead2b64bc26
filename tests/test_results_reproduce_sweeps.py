"""The committed sweeps (every folder of ``results/`` holding a ``sweep.toml``) reproduced at HEAD, one task each.

A sweep folder records everything a task needs (its copy of the sweep file; each task's id is a hash of the
resolved base scenario and its grid point), so the cheapest task the folder recorded ``done`` (the smallest
``seconds`` of its results table) is run again with :func:`otbench.sweep.run_task` and its row compared field by
field with the stored record: counts and texts exactly, reals to 1e-9 relative (certified W values are certified
to 1e-9), timing fields (:data:`otbench.sweep.TIMING_FIELDS`) not at all.

A ``bound-trace`` row's W values are certified to the task's tolerance, not to 1e-9: a step the carried interval
decides within ``rtol`` (literal series) or ``team_rtol`` (team series) is not solved exactly, so the largest
certified excess and the team's W_UB / W ratios are compared to those tolerances, and ``exact_solves`` (how many
steps needed an exact solve: work done, like an iteration count, which depends on the solver's path) is not
compared. Its steps, rows, violations, failing agents and first violations are compared exactly.
"""

from __future__ import annotations

import pandas as pd
import pytest
from results_reproduce_check import RESULTS, ROOT, differences

SWEEPS = sorted(p.parent for p in RESULTS.glob("*/sweep.toml"))


def test_the_committed_sweeps_are_found():
    """The check has something to check: the r_comm sweep and the two bound-trace sweeps."""
    assert {"sweep_paper_rcomm", "bound_trace_100", "bound_trace_100_literal"} <= {p.name for p in SWEEPS}


#: Fields of a bound-trace row that count work, not answers.
_WORK_FIELDS = ("exact_solves",)


def _tolerances(rec: dict) -> dict:
    """Per-field relative tolerances of a record's row: 1e-9, or a bound-trace task's certification tolerances."""
    if rec["kind"] != "bound-trace":
        return {}
    rtol, team = float(rec["params"].get("rtol", 2e-3)), float(rec["params"].get("team_rtol", 1e-2))
    for k in _WORK_FIELDS:
        rec["row"].pop(k, None)
    return {k: (team if k.startswith("team_") else rtol) for k in rec["row"]
            if k.startswith("team_") and "ratio" in k or k.startswith("literal_max_excess")}


@pytest.mark.parametrize("folder", SWEEPS, ids=[p.name for p in SWEEPS])
def test_cheapest_task_of_committed_sweep_is_reproduced(folder):
    """The sweep's cheapest recorded task, re-run at HEAD, gives its stored row (every field but the timings)."""
    from otbench.sweep import TIMING_FIELDS, expand, load_sweep, read_records, run_task

    tasks = {t.id: t for t in expand(load_sweep(folder / "sweep.toml"))}
    records = {r["id"]: r for r in read_records(folder, list(tasks.values()))}
    assert len(records) == len(tasks), f"{folder.name}: {len(tasks) - len(records)} tasks have no record"
    done = [r for r in records.values() if r["status"] == "done"]
    assert done, folder.name
    rec = min(done, key=lambda r: r["seconds"])
    tol = _tolerances(rec)
    got = run_task(tasks[rec["id"]].payload())
    name = f"{folder.relative_to(ROOT).as_posix()} task {rec['id']} ({rec['config']})"
    assert got["status"] == "done", (name, got["error"])
    want = {k: v for k, v in rec["row"].items() if k not in TIMING_FIELDS}
    flat_want = {k: v for k, v in want.items() if not isinstance(v, list)}
    flat_got = {k: got["row"].get(k) for k in flat_want}
    for k, v in want.items():
        if isinstance(v, list):  # (steps_per_agent, curves: one field per item)
            flat_want.update({f"{k}[{i}]": x for i, x in enumerate(v)})
            flat_got.update({f"{k}[{i}]": x for i, x in enumerate(got["row"].get(k) or [])})
            flat_want[f"len({k})"], flat_got[f"len({k})"] = len(v), len(got["row"].get(k) or [])
    bad = differences(name, f"index {rec['index']}", flat_want, flat_got, rtol=tol)
    assert not bad, bad
    missing = set(want) - set(got["row"])  # (HEAD may write fields a sweep made before it did not record)
    assert not missing, (name, "fields HEAD no longer writes", sorted(missing))


def test_an_edited_committed_number_is_named_by_the_comparison():
    """The comparison the reproduction tests share fails on a committed number edited in its 7th digit, a changed
    count and a changed status, naming the table, the row, the field and both values."""
    table = pd.read_parquet(RESULTS / "sweep_paper_rcomm" / "results.parquet").iloc[0]
    want = {"T": int(table["T"]), "final_w_ub_mean": float(table["final_w_ub_mean"]), "run_status": "completed"}
    assert differences("t", "r", want, dict(want)) == []
    edited = {"T": want["T"] + 1, "final_w_ub_mean": want["final_w_ub_mean"] * (1 + 1e-7), "run_status": "timeout"}
    bad = differences("results/x.parquet", "row 0", want, edited)
    assert len(bad) == 3 and all(b.startswith("results/x.parquet, row 0, ") for b in bad), bad
    assert f"committed {want['T']!r}, HEAD {want['T'] + 1!r}" in bad[0]
