"""The sweep's record store (otbench.sweep.store): one parquet file per sweep, task files of older folders read and
packed, records kept exactly."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pytest

from otbench.sweep import (RECORDS_FILE, RecordStore, expand, load_sweep, pack_task_files, read_records,
                           summarize_sweep, sweep_status)

TEXT = 'task = "explore"\n[base]\npreset = "paper"\nN = 30\nM = 20\n[grid]\nseed = [0, 1, 2]\n'


def _folder(tmp_path: Path) -> tuple[Path, list]:
    out = tmp_path / "out"
    out.mkdir()
    (out / "sweep.toml").write_text(TEXT, encoding="utf-8")
    return out, expand(load_sweep(out / "sweep.toml"))


def _records(tasks) -> list[dict]:
    """A done record with NaN, infinity, a list and None in its row, a failed one without a row, and a timeout."""
    base = {"kind": "explore", "git_commit": "abc", "git_dirty": "false", "git_source": "checkout"}
    rows = [{"T": 7, "steps_per_agent": [7, 6, 5], "final_w_ub_mean": math.nan, "first_contact_t": None,
             "w": math.inf, "run_status": "completed", "M": 20, "n_agents": 3}, None, None]
    statuses, errors = ["done", "failed", "timeout"], [None, "InputError: n_agents must be in [1, 3]", "no result"]
    return [{**base, "id": t.id, "index": t.index, "params": t.params, "config": t.config, "status": s, "row": r,
             "error": e, "seconds": 0.25 * (i + 1)} for i, (t, s, r, e) in enumerate(zip(tasks, statuses, rows, errors))]


def _same(a: dict, b: dict) -> bool:
    """Equal records, NaN equal to NaN (json's text of both)."""
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def test_records_round_trip_through_one_parquet_file(tmp_path):
    """Every record, NaN, infinity, lists and missing rows included, is read back exactly from records.parquet, the
    sweep folder's only record file."""
    out, tasks = _folder(tmp_path)
    store = RecordStore(out)
    for rec in _records(tasks):
        store.add(rec)
    store.flush()
    assert sorted(p.name for p in out.iterdir()) == [RECORDS_FILE, "sweep.toml"]
    got = read_records(out, tasks)
    assert [r["id"] for r in got] == [t.id for t in tasks]
    assert all(_same(a, b) for a, b in zip(got, _records(tasks))), got
    assert sweep_status(out) == {"total": 3, "done": 1, "failed": 1, "timeout": 1, "pending": 0}


def test_store_writes_within_its_flush_time_and_on_flush(tmp_path):
    """A record reaches the file once flush_seconds have passed since the last write, or at flush(); with a long
    flush time it waits for flush(), and a re-opened store holds what was written."""
    out, tasks = _folder(tmp_path)
    recs = _records(tasks)
    slow = RecordStore(out, flush_seconds=3600)
    slow.add(recs[0])
    assert not (out / RECORDS_FILE).exists()
    slow.flush()
    assert [r["id"] for r in read_records(out, tasks)] == [tasks[0].id]
    eager = RecordStore(out, flush_seconds=0)
    assert set(eager.records) == {tasks[0].id}
    eager.add(recs[1])
    assert [r["id"] for r in read_records(out, tasks)] == [tasks[0].id, tasks[1].id]


def test_task_files_of_an_older_folder_are_read_and_packed(tmp_path):
    """A folder with one JSON file per task is read as before; pack_task_files moves its records into
    records.parquet (the same records), removes the files and the tasks/ folder, and a second pack moves none."""
    out, tasks = _folder(tmp_path)
    recs = _records(tasks)
    (out / "tasks").mkdir()
    for rec in recs:
        (out / "tasks" / f"{rec['id']}.json").write_text(json.dumps(rec, indent=1, sort_keys=True))
    assert all(_same(a, b) for a, b in zip(read_records(out, tasks), recs))
    before = pd.read_parquet(summarize_sweep(out)["parquet"])
    assert pack_task_files(out) == 3 and not (out / "tasks").exists()
    assert all(_same(a, b) for a, b in zip(read_records(out, tasks), recs))
    pd.testing.assert_frame_equal(pd.read_parquet(summarize_sweep(out)["parquet"]), before)
    assert pack_task_files(out) == 0


def test_pack_refuses_a_folder_without_a_sweep(tmp_path):
    """pack_task_files on a folder holding no sweep.toml is an error naming the folder and how to start one."""
    with pytest.raises(ValueError, match="holds no sweep"):
        pack_task_files(tmp_path)
