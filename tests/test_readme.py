"""The README's Python examples run as written, and its test command is what .ci/run runs."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
BLOCKS = re.findall(r"```python\n(.*?)```", README, flags=re.S)


def test_readme_has_python_examples():
    """The README shows at least the main Python example and the bound example."""
    assert len(BLOCKS) >= 2


@pytest.mark.parametrize("i", range(len(BLOCKS)))
def test_readme_python_block_runs(i, tmp_path, monkeypatch):
    """Each README Python block runs (in order, sharing names, on a smaller scenario) without error."""
    monkeypatch.chdir(tmp_path)
    env: dict = {}
    for block in BLOCKS[: i + 1]:
        # the examples use the paper preset; a smaller M and N keep the test quick
        code = block.replace("otbench.paper_scenario()", "otbench.paper_scenario().replace(M=60, N=80)")
        exec(compile(code, f"README block {i}", "exec"), env)
    if i == 0:
        assert (tmp_path / "out" / "run3" / "summary.json").is_file()


def test_ci_runs_the_readme_test_command():
    """.ci/run contains the README's test command verbatim."""
    cmd = re.search(r"Set up and run all tests:\n\n```bash\n(.*?)\n```", README).group(1)
    assert cmd in (ROOT / ".ci" / "run").read_text()
