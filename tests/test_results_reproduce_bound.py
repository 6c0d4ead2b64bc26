"""The committed bound tables and the paper run (``results/bound_*``, ``results/bound_trace_paper``,
``results/paper``) reproduced at HEAD, one sample each.

``results/bound_{single,multi,paper,paper_full}/`` (``otbench validate-bound``) record each instance's scenario
fields and seed in ``bound.csv`` and the batch's settings in ``settings.json`` (the agent and size ranges of the
random instances, the first seed, the paper sizes, ``every``, the solver and its parameters, and the command line
that re-runs the batch): a sample instance is rebuilt from those settings, checked to have the recorded N, M, h,
r_comm, comm, agent count and seed, and checked again. The full-size paper table (129 exact solves, minutes) is
re-run up to its exploration and its count of checks. Counts and statuses are compared exactly, ratios and
W - W_UB to 1e-9 relative (W is certified to 1e-9).
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from results_reproduce_check import RESULTS, differences

_SCENARIO_FIELDS = ("n_agents", "N", "M", "h", "r_comm", "comm", "seed")
_CHECK_FIELDS = ("T", "steps_checked", "violations", "max_w_minus_ub", "ratio_min", "ratio_median", "ratio_max")


def _scenario_fields(sc) -> dict:
    return {"n_agents": sc.n_agents, "N": sc.N, "M": sc.M, "h": sc.h, "r_comm": float(sc.r_comm),
            "comm": sc.readings.comm, "seed": sc.seed}


def _settings(table: str) -> dict:
    """The batch settings ``otbench validate-bound`` recorded beside the table."""
    return json.loads((RESULTS / table / "settings.json").read_text())


def _rebuilt(table: str, row):
    """The row's scenario, from the batch settings recorded with the table (``settings.json``)."""
    from otbench.bound.validate import random_scenario
    from otbench.scenario import paper_scenario

    s = _settings(table)
    if row["kind"] == "paper":
        return paper_scenario().replace(N=int(row["N"]), M=int(row["M"]))
    return random_scenario(s["first_seed"] + int(row["instance"]), n_agents=tuple(s["agents"]), size=tuple(s["size"]))


def test_validate_bound_settings_name_every_table_row():
    """Each table's recorded settings account for its rows: the random instances, the paper sizes and the readings."""
    for table in ("bound_single", "bound_multi", "bound_paper", "bound_paper_full"):
        s, rows = _settings(table), pd.read_csv(RESULTS / table / "bound.csv")
        assert s["command"].startswith("otbench validate-bound "), table
        assert set(rows["definition"]) == set(s["definitions"]), table
        assert (rows["kind"] == "random").sum() == s["instances"] * len(s["definitions"]), table
        paper = rows[rows["kind"] == "paper"]
        assert sorted({(int(n), int(m)) for n, m in zip(paper["N"], paper["M"])}) == sorted(map(tuple, s["paper_sizes"]))


@pytest.mark.parametrize("table, instance", [("bound_single", 0), ("bound_multi", 0), ("bound_paper", 0)])
def test_validate_bound_table_first_instance_is_reproduced(table, instance):
    """The instance's every check (each reading in the table) gives the committed T, count of checks, certified
    violations, largest W - W_UB and W_UB / W ratios at HEAD."""
    from otbench.bound.validate import bound_row, check_bound

    rows = pd.read_csv(RESULTS / table / "bound.csv")
    rows = rows[rows["instance"] == instance]
    assert len(rows) >= 1
    name = f"results/{table}/bound.csv"
    sc = _rebuilt(table, rows.iloc[0])
    bad = differences(name, f"instance {instance} (scenario)", {k: rows.iloc[0][k] for k in _SCENARIO_FIELDS},
                      _scenario_fields(sc))
    assert not bad, bad
    s = _settings(table)
    for _, r in rows.iterrows():
        result, rec = check_bound(sc, definition=r["definition"], every=s["every"], solver=s["solver"],
                                  params=s["params"])
        got = bound_row(instance, r["kind"], r["definition"], sc, result, rec)
        bad += differences(name, f"instance {instance} {r['definition']}", {k: r[k] for k in _CHECK_FIELDS}, got,
                           atol=1e-9 * float(np.nanmax(rec["w"])) if len(rec) else 0.0)
    assert not bad, bad


def test_validate_bound_full_size_paper_table_has_heads_run_and_count_of_checks():
    """results/bound_paper_full (every 25th step, its settings.json): HEAD's run of the paper preset has the
    committed T and, at every ``every``-th step of each agent, the committed number of checks (its solves are not
    re-run here)."""
    from otbench.engine import explore
    from otbench.scenario import draw_samples, paper_scenario

    rows = pd.read_csv(RESULTS / "bound_paper_full" / "bound.csv")
    sc = paper_scenario()
    bad = differences("results/bound_paper_full/bound.csv", "instance 0 (scenario)",
                      {k: rows.iloc[0][k] for k in _SCENARIO_FIELDS}, _scenario_fields(sc))
    res = explore(sc, draw_samples(sc))
    every = _settings("bound_paper_full")["every"]
    checks = sum(len(range(every, s + 1, every)) for s in res.steps_per_agent)
    for _, r in rows.iterrows():
        bad += differences("results/bound_paper_full/bound.csv", f"instance 0 {r['definition']}",
                           {"T": r["T"], "steps_checked": r["steps_checked"]}, {"T": res.T, "steps_checked": checks})
    assert not bad, bad


def test_bound_trace_of_the_paper_run_is_reproduced_on_a_sample_of_its_steps():
    """results/bound_trace_paper: the literal series re-traced every 400th step (the trace's solver and
    tolerances) gives, at each of those steps, the committed W_UB and contact flag, a certified W interval that
    meets the committed one, and the same violation where both are decided."""
    from otbench.bound.trace import bound_trace
    from otbench.scenario import paper_scenario

    folder = RESULTS / "bound_trace_paper"
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["scenario"] == {"preset": "paper", "seed": 36, "M": 3000, "N": 1600, "n_agents": 3}
    p = summary["params"]
    want = pd.read_parquet(folder / "trace.parquet").set_index(["reading", "agent", "step"])
    got = bound_trace(paper_scenario(), series=("literal",), solver=p["solver"], rtol=p["rtol"],
                      team_rtol=p["team_rtol"], every=400).frame
    assert len(got) >= 9
    name, bad = "results/bound_trace_paper/trace.parquet", []
    for _, g in got.iterrows():
        key = (g["reading"], int(g["agent"]), int(g["step"]))
        w = want.loc[key]
        label = f"{key[0]} agent {key[1]} step {key[2]}"
        bad += differences(name, label, {"bound": w["bound"], "contact": bool(w["contact"])},
                           {"bound": g["bound"], "contact": bool(g["contact"])}, rtol=1e-12)
        slack = 1e-9 * max(abs(w["w_upper"]), 1.0)
        if not (max(w["w_lower"], g["w_lower"]) <= min(w["w_upper"], g["w_upper"]) + slack):
            bad.append(f"{name}, {label}, W interval: committed [{w['w_lower']!r}, {w['w_upper']!r}], "
                       f"HEAD [{g['w_lower']!r}, {g['w_upper']!r}]")
        if w["decided"] and g["decided"]:
            bad += differences(name, label, {"violation": bool(w["violation"])}, {"violation": bool(g["violation"])})
    assert not bad, bad


def _flat(d: dict, keys) -> dict:
    """``d``'s ``keys``, lists and dicts spread into one field per item (``final_w_ub[0]``, ``bounds_on_T[x]``)."""
    out = {}
    for k in keys:
        v = d.get(k)
        items = enumerate(v) if isinstance(v, list) else v.items() if isinstance(v, dict) else None
        if items is None:
            out[k] = v
        else:
            out.update({f"{k}[{i}]": x for i, x in items})
    return out


#: The deterministic fields of an explore summary (not its timings, path or compile seconds).
_SUMMARY_FIELDS = ("T", "status", "message", "solver", "n_agents", "M", "N", "steps_per_agent", "first_contact_t",
                   "first_contact_pairs", "final_w_ub", "bounds_on_T", "readings")


def test_paper_run_summary_is_reproduced():
    """results/paper/summary.json (``otbench explore --preset paper``): the recorded scenario and solver give the
    committed T, steps per agent, first contacts, final W_UB and bounds on T at HEAD."""
    from otbench.engine import explore
    from otbench.scenario import Scenario, draw_samples

    want = json.loads((RESULTS / "paper" / "summary.json").read_text())
    sc = Scenario.from_dict(want["scenario"])
    got = explore(sc, draw_samples(sc), solver=want["solver"]).summary()
    bad = differences("results/paper/summary.json", "the paper preset", _flat(want, _SUMMARY_FIELDS),
                      _flat(got, _SUMMARY_FIELDS), rtol=1e-12)
    assert not bad, bad
