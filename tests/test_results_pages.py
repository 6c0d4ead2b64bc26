"""The measured tables of the results pages are what their scripts make of the committed files.

``benchmarks/compare_readme_table.py`` writes ``readme_tables.md`` from a comparison folder's
``runs.parquet`` and ``curves.parquet``; the committed ``readme_tables.md`` must be exactly what it prints
now, and every row with a confidence interval in ``docs/results-compare.md`` must be a row of one of them.
Editing a committed number, in a table file or in the page, fails here.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TABLES = sorted((ROOT / "results" / "compare").glob("*/readme_tables.md"))


def _steps(text: str) -> str:
    """The grid steps of a readme_tables.md's W1-along-the-run table (its ``| strategy | t = ...`` header)."""
    header = next(line for line in text.splitlines() if line.startswith("| strategy | t = "))
    return ",".join(re.findall(r"t = (\d+)", header))


@pytest.mark.parametrize("table", TABLES, ids=[t.parent.name for t in TABLES])
def test_committed_readme_tables_are_what_the_script_prints(table):
    """Re-running compare_readme_table.py on the committed folder prints the committed readme_tables.md."""
    committed = table.read_text()
    folder = table.parent.relative_to(ROOT).as_posix()
    out = subprocess.run([sys.executable, "benchmarks/compare_readme_table.py", folder, "--steps", _steps(committed)],
                         cwd=ROOT, capture_output=True, text=True, timeout=300, check=True)
    assert out.stdout == committed


def test_every_interval_row_of_the_comparison_page_comes_from_a_table_file():
    """Each table row with a [lo, hi] interval in docs/results-compare.md is a row of a readme_tables.md."""
    assert TABLES
    rows = {line for t in TABLES for line in t.read_text().splitlines() if line.startswith("| ")}
    page = (ROOT / "docs" / "results-compare.md").read_text().splitlines()
    cited = [line for line in page if line.startswith("| ") and re.search(r"\[-?\d", line)]
    assert cited
    assert [line for line in cited if line not in rows] == []
