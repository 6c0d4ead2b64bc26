"""Tests of otbench.bench: table schema, every solver recorded, failures and timeouts kept, slopes.

Timings are never asserted: only what was recorded, and how.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from otbench import bench, registry
from otbench.bench import (
    STEPLP_INSTANCES,
    bench_explore,
    bench_steplp,
    capture_problems,
    fit_slopes,
    greedy_objective,
    machine_info,
    random_problem,
    steplp_instances,
    table_columns,
)
from otbench.bench.transport.bench import TRANSPORT_COLUMNS
from otbench.bench.transport.presets import bench_exact, exact_solvers
from otbench.registry import get_solver, list_solvers
from otbench.scenario import paper_scenario
from otbench.steplp import check_plan

_FILL = '''
from pathlib import Path

import numpy as np
from otbench.steplp import BaseSolver, StepLPResult


def fill(problem, short=0):
    """Nearest-first fill in numpy (Proposition 1), ``short`` units too few."""
    d, caps = problem.distances, problem.capacities
    pos = np.flatnonzero(caps > 0)
    order = pos[np.lexsort((pos, d[pos]))]
    idx, units, left = [], [], problem.mass - short
    for j in order.tolist():
        u = min(int(caps[j]), left)
        idx.append(j)
        units.append(u)
        left -= u
        if left == 0:
            break
    o = np.argsort(idx)
    idx, units = np.array(idx, np.int64)[o], np.array(units, np.int64)[o]
    return StepLPResult(idx, units, float(np.dot(units, d[idx])))
'''

FAKES = {
    "bench_raises.py": _FILL + '''

class Solver(BaseSolver):
    name = "bench-raises"
    description = "test double: raises at every call"

    def solve(self, problem):
        raise RuntimeError("boom from the test solver")
''',
    "bench_sleeps.py": _FILL + '''
import time


class Solver(BaseSolver):
    name = "bench-sleeps"
    description = "test double: answers the set-up and warm-up calls, then sleeps past any small time limit"

    def __init__(self, **params):
        super().__init__(**params)
        self.calls = 0

    def solve(self, problem):
        self.calls += 1
        if self.calls > 2:
            time.sleep(120)
        return fill(problem)
''',
    "bench_liar.py": _FILL + '''

class Solver(BaseSolver):
    name = "bench-liar"
    description = "test double: says optimal, hands out one unit too few"

    def solve(self, problem):
        return fill(problem, short=1)
''',
    "bench_missing.py": '''
from otbench.steplp import BaseSolver


class Solver(BaseSolver):
    name = "bench-missing"
    requirements = ("otbench_no_such_module_bench",)
''',
    "bench_broken.py": "this is not python (\n",
}

FAKE_NAMES = ("bench-raises", "bench-sleeps", "bench-liar", "bench-missing")


@pytest.fixture(scope="module")
def fake_dir(tmp_path_factory):
    """A folder of fake solvers on OTBENCH_SOLVERS_PATH for this module (registry cache cleared around it)."""
    folder = tmp_path_factory.mktemp("bench_solvers")
    for name, text in FAKES.items():
        (folder / name).write_text(text)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("OTBENCH_SOLVERS_PATH", str(folder))
        registry._registry.cache_clear()
        yield folder
    registry._registry.cache_clear()


@pytest.fixture(scope="module")
def steplp_table(fake_dir):
    """The fakes and greedy at two tiny sizes, two instance kinds, two repeats, 3 s per call."""
    return bench_steplp([20, 40], solvers=["greedy", *FAKE_NAMES], instances=("early", "random"), repeats=2,
                        time_limit=3.0, cell_budget=20.0, progress=False)


@pytest.fixture(scope="module")
def all_solvers_table(fake_dir):
    """Every registered solver (real and fake) once at N = 20 on the random instance."""
    return bench_steplp([20], instances=("random",), repeats=1, time_limit=3.0, cell_budget=5.0, progress=False)


def check_schema(table: pd.DataFrame, which: str) -> None:
    """The table has exactly the documented columns, in order, with their dtypes."""
    cols = table_columns(which)
    assert list(table.columns) == list(cols)
    for c, dt in cols.items():
        assert table[c].dtype == pd.Series([], dtype=dt).dtype, c


def test_steplp_schema_one_row_per_solver_size_instance_repeat(steplp_table):
    """The steplp table has the documented columns and dtypes and one row per solver x N x instance x repeat."""
    t = steplp_table
    check_schema(t, "steplp")
    assert len(t) == 5 * 2 * 2 * 2
    keys = t[["solver", "N", "instance", "repeat"]].drop_duplicates()
    assert len(keys) == len(t)
    assert set(t["instance"]) == {"early", "random"} and set(t["repeat"]) == {0, 1}
    assert (t["size"] == t["N"]).all() and set(t["bench"]) == {"steplp"}
    assert t["run_id"].nunique() == 1 and (t["cpu"] != "").all() and (t["numpy"] == np.__version__).all()
    assert set(t["status"]) <= set(bench.ROW_STATUSES)


def test_steplp_rows_record_the_seed_and_repeats_asked(steplp_table):
    """Every steplp row records the bench's seed (the default 0) and the repeats asked of each cell (2)."""
    assert set(steplp_table["seed"]) == {0} and set(steplp_table["repeats"]) == {2}


def test_greedy_rows_are_measured_and_match_the_reference(steplp_table):
    """greedy is optimal everywhere, with a zero gap to Proposition 1's objective and a measured time."""
    g = steplp_table[steplp_table.solver == "greedy"]
    assert (g["status"] == "optimal").all()
    assert (g["gap"] == 0).all() and (g["plan_error"] == "").all()
    assert np.isfinite(g["seconds"]).all() and (g["seconds"] > 0).all()
    assert (g.loc[g.instance == "random", "step"] == -1).all() and (g.loc[g.instance == "early", "step"] > 0).all()


def test_failing_solvers_are_recorded_with_status_and_message(steplp_table):
    """A raising solver is 'failed' with its error; a plan check_plan refuses is 'failed' with the reason."""
    t = steplp_table
    r = t[t.solver == "bench-raises"]
    assert len(r) == 8 and (r["status"] == "failed").all()
    assert r["message"].str.contains("RuntimeError: boom from the test solver").all()
    liar = t[t.solver == "bench-liar"]
    assert len(liar) == 8 and (liar["status"] == "failed").all()
    assert liar["message"].str.startswith("plan check:").all() and (liar["plan_error"] != "").all()
    assert liar["objective"].isna().all()


def test_timeout_is_recorded_and_larger_sizes_are_skipped(steplp_table):
    """A call past the time limit is 'timeout' (the child is killed), the rest of its cell and larger N 'skipped'."""
    s = steplp_table[steplp_table.solver == "bench-sleeps"].reset_index(drop=True)
    small, large = s[s.N == 20], s[s.N == 40]
    assert small["status"].tolist() == ["timeout", "skipped", "skipped", "skipped"]
    assert "time limit of 3 s" in small["message"].iloc[0]
    assert np.isfinite(small["warmup_seconds"]).all()  # the warm-up answered
    assert (large["status"] == "skipped").all() and large["message"].str.contains("timed out at the smaller").all()
    assert s["seconds"].isna().all()


def test_unavailable_solver_rows(steplp_table):
    """A solver with a missing requirement appears in every row it would have had, status unavailable."""
    m = steplp_table[steplp_table.solver == "bench-missing"]
    assert len(m) == 8 and (m["status"] == "unavailable").all()
    assert m["message"].str.contains("otbench_no_such_module_bench").all()


def test_every_registered_solver_appears(all_solvers_table):
    """With no solver list, every registered solver (and every file that fails to load) has its rows."""
    t = all_solvers_table
    check_schema(t, "steplp")
    infos = list_solvers()
    assert sorted(t["solver"]) == sorted(i.name for i in infos)
    for i in infos:
        row = t[t.solver == i.name].iloc[0]
        if not i.available:
            assert row["status"] == "unavailable", i.name
        elif i.exact and i.name not in FAKE_NAMES:
            assert row["status"] in ("optimal", "timeout", "failed"), (i.name, row["message"])
    broken = t[t.solver.str.contains("bench_broken")]
    assert len(broken) == 1 and broken["status"].iloc[0] == "unavailable"


def test_bench_explore_compares_runs_with_greedy(fake_dir):
    """Whole runs: T and agent-steps recorded, an exact solver retraces greedy, a raising one is 'failed'."""
    t = bench_explore([(30, 20)], solvers=["greedy", "highs", "bench-raises"], repeats=1, time_limit=60.0,
                      progress=False)
    check_schema(t, "explore")
    assert len(t) == 3 and set(t["instance"]) == {"paper-N30-M20"}
    g, h, r = (t[t.solver == s].iloc[0] for s in ("greedy", "highs", "bench-raises"))
    assert g["status"] == h["status"] == "completed"
    assert g["T"] == h["T"] and g["agent_steps"] == h["agent_steps"] > 0
    assert bool(h["identical_to_greedy"]) and bool(g["identical_to_greedy"])
    assert r["status"] == "failed" and "boom" in r["message"] and pd.isna(r["identical_to_greedy"])


def test_bench_exact_is_the_transport_bench_on_uniform_clouds():
    """`bench_exact` (otbench bench exact) is a preset of the transport bench: the exact solvers on uniform clouds,
    one row per solver x size x repeat, every value certified and equal to W* (the first exact answer)."""
    t = bench_exact([20, 25], solvers=["emd", "highs-ot"], repeats=2, progress=False)
    assert list(t.columns) == list(TRANSPORT_COLUMNS)
    assert len(t) == 2 * 2 * 2 and set(t["family"]) == {"uniform"} and (t["n"] == t["m"]).all()
    assert (t["bench"] == "transport").all() and t["exact"].all()
    assert (t["status"] == "optimal").all() and t["interval_ok"].all()
    assert (t["rel_error"] < 1e-9).all()
    assert set(exact_solvers()) >= {"emd", "highs-ot", "clarabel-ot"}


def test_checkpoint_sees_every_cell_and_the_rows_before_an_interrupt():
    """The checkpoint gets the table after each cell, and the rows so far before an interrupt propagates."""
    frames = []

    def checkpoint(frame):
        frames.append(frame)
        if len(frames) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        bench_exact([10, 12], solvers=["emd"], repeats=1, progress=False, checkpoint=checkpoint)
    assert [len(f) for f in frames] == [1, 2, 2]
    frames.clear()
    bench_exact([10], solvers=["emd", "highs-ot"], repeats=1, progress=False, checkpoint=frames.append)
    assert [len(f) for f in frames] == [1, 2]


@pytest.mark.parametrize(
    "call, option",
    [
        (lambda: bench_steplp([0]), "sizes"),
        (lambda: bench_steplp([10], repeats=0), "repeats"),
        (lambda: bench_steplp([10], time_limit=-1.0), "time_limit"),
        (lambda: bench_steplp([10], cell_budget=0.0), "cell_budget"),
        (lambda: bench_steplp([10], solvers=["no-such-solver"]), "no-such-solver"),
        (lambda: bench_steplp([10], instances=("nope",)), "instances"),
        (lambda: bench_exact([10, 0]), "sizes"),
        (lambda: bench_exact([10], solvers=["sinkhorn-log"]), "solvers"),
        (lambda: bench_explore([10], repeats=-2), "repeats"),
        (lambda: fit_slopes(pd.DataFrame({"x": [1]})), "column"),
    ],
)
def test_bad_input_is_one_value_error_naming_the_option(call, option):
    """Bad sizes, repeats, limits, solver names or instances raise ValueError naming the option, before any run."""
    with pytest.raises(ValueError, match=option):
        call()


def test_fit_slopes_recovers_a_known_slope():
    """On synthetic times = c * size^1.5 (1 % noise) the slope is 1.5; timed-out and failed sizes are left out."""
    rng = np.random.default_rng(0)
    rows = []
    for size in (10, 100, 1000, 10_000, 100_000):
        for rep in range(5):
            rows.append({"solver": "a", "size": size, "seconds": 3e-6 * size**1.5 * rng.lognormal(0, 0.01),
                         "status": "optimal"})
            rows.append({"solver": "b", "size": size, "seconds": 1e-3 * size**0.5, "status": "optimal"})
    rows.append({"solver": "a", "size": 1_000_000, "seconds": 1.0, "status": "timeout"})  # censored, not a point
    rows.append({"solver": "a", "size": 1_000_000, "seconds": 1.0, "status": "optimal"})
    rows.append({"solver": "b", "size": 10**7, "seconds": 1e-9, "status": "failed"})
    rows.append({"solver": "c", "size": 10, "seconds": 1.0, "status": "optimal"})
    s = fit_slopes(pd.DataFrame(rows)).set_index("solver")
    assert s.loc["a", "slope"] == pytest.approx(1.5, abs=0.02) and s.loc["a", "n_sizes"] == 5
    assert s.loc["a", "size_max"] == 100_000 and s.loc["a", "r2"] > 0.999
    assert s.loc["b", "slope"] == pytest.approx(0.5, abs=1e-9)
    assert np.isnan(s.loc["c", "slope"]) and s.loc["c", "n_sizes"] == 1
    tail = fit_slopes(pd.DataFrame(rows), tail=2).set_index("solver")
    assert tail.loc["a", "size_min"] == 10_000 and tail.loc["a", "slope"] == pytest.approx(1.5, abs=0.05)


def test_instances_are_copies_with_partly_depleted_weights():
    """Captured and random instances own their arrays, get fuller to emptier, and greedy_objective is greedy's."""
    insts = steplp_instances(60, kinds=STEPLP_INSTANCES, seed=3)
    assert [i.kind for i in insts] == list(STEPLP_INSTANCES)
    early, mid, late, rnd = insts
    assert early.n_positive > mid.n_positive > late.n_positive > 0
    assert 0 < early.step < mid.step < late.step and rnd.step == -1
    greedy = get_solver("greedy")
    for i in insts:
        p = i.problem
        assert p.distances.flags.owndata and p.weights.flags.owndata and p.nearest is None
        r = greedy.solve(p)
        assert check_plan(p, r) is None and r.objective == i.greedy_objective
    p = random_problem(50, seed=1)
    assert 0 < np.count_nonzero(p.weights) < 50 and p.mass == p.cap == 50


def test_capture_problems_ends_the_run_early():
    """Capturing stops the exploration at the last fraction asked for: the late capture is an early step."""
    sc = paper_scenario().replace(N=40, M=200)
    got = capture_problems(sc, {"a": 0.95})
    step, prob = got["a"]
    assert 0 < step < sc.M and prob.size == 40
    assert greedy_objective(prob) > 0


def test_machine_info_names_the_machine_and_versions():
    """machine_info has the CPU, the core count and the version of every recorded package (or '')."""
    info = machine_info()
    assert info["n_cores"] >= 1 and info["cpu"] and info["python"]
    assert set(bench.VERSION_PACKAGES) <= set(info) and info["numpy"] == np.__version__


def test_bench_rows_carry_the_commit_and_the_tree_state(steplp_table):
    """Every bench row records the 40-hex commit of this checkout and whether its tree was clean."""
    if not (Path(__file__).resolve().parents[2] / ".git").exists():
        pytest.skip("not a git checkout")
    assert steplp_table["git_commit"].str.fullmatch(r"[0-9a-f]{40}").all()
    assert set(steplp_table["git_dirty"]) <= {"true", "false"} and set(steplp_table["git_source"]) == {"checkout"}
