"""The measured tables of the engine and transport pages are what ``benchmarks/results_tables.py`` makes of the raw files.

Each page holds its tables verbatim between ``<!-- table: NAME -->`` and ``<!-- /table -->``; re-making every
block from the committed files under ``results/`` must give the committed text, so editing a number in a page
(or a raw file) without the other fails here.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _script():
    spec = importlib.util.spec_from_file_location("results_tables", ROOT / "benchmarks" / "results_tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


TABLES = _script()


@pytest.mark.parametrize("page", TABLES.PAGES)
def test_every_table_block_of_the_page_is_what_the_script_prints(page):
    """No table block of the page differs from its function's output on the committed files."""
    text = (ROOT / page).read_text()
    assert TABLES.stale_blocks(text) == []


def test_every_table_of_the_script_is_on_a_page():
    """Each function of the script has a block on one of the pages (a table the docs dropped fails)."""
    names = {name for page in TABLES.PAGES for name, _ in TABLES.BLOCK.findall((ROOT / page).read_text())}
    assert names == set(TABLES.TABLES)


def test_an_edited_number_in_a_block_is_caught():
    """Changing one digit of the start-up table in the page text makes its block stale."""
    text = (ROOT / "docs" / "results-engine.md").read_text()
    edited = text.replace("| `otbench --version` | 0.", "| `otbench --version` | 9.", 1)
    assert edited != text
    assert TABLES.stale_blocks(edited) == ["startup"]


def test_a_raw_file_the_table_cannot_read_is_named(tmp_path):
    """A start-up file without its header line fails with a message naming the file, not a wrong table."""
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "bench_startup.txt").write_text("no header\n")
    with pytest.raises(ValueError, match="bench_startup.txt"):
        TABLES.startup(tmp_path)


def test_an_edited_number_in_the_raw_file_changes_the_table(tmp_path):
    """The start-up table made from a copy of the raw file with one median changed is not the committed one."""
    raw = (ROOT / "results" / "bench_startup.txt").read_text()
    edited = raw.replace("otbench --version                        wall median 0.", "otbench --version"
                         "                        wall median 7.", 1)
    assert edited != raw
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "bench_startup.txt").write_text(edited)
    assert TABLES.startup(tmp_path) != TABLES.startup(ROOT)
    assert "| `otbench --version` | 7." in TABLES.startup(tmp_path)


@pytest.mark.parametrize("page", ["docs/results-engine.md", "docs/results-compare.md"])
def test_every_table_of_a_results_page_is_a_generated_block(page):
    """A results page holds no markdown table outside a ``<!-- table: NAME -->`` block (a hand-written table fails)."""
    text = TABLES.BLOCK.sub("", (ROOT / page).read_text())
    assert [line for line in text.splitlines() if line.startswith("|")] == []


def test_the_lemon_table_follows_its_raw_file(tmp_path):
    """The LEMON table made from a copy of ``bench_lemon.txt`` with one ``ot.emd2`` time doubled is not the committed one."""
    raw = (ROOT / "results" / "transport" / "bench_lemon.txt").read_text()
    edited = raw.replace("ot.emd2 (direct)      0.131", "ot.emd2 (direct)      0.262", 1)
    assert edited != raw
    (tmp_path / "results" / "transport").mkdir(parents=True)
    (tmp_path / "results" / "transport" / "bench_lemon.txt").write_text(edited)
    assert TABLES.lemon(tmp_path) != TABLES.lemon(ROOT)
