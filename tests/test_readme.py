"""The README's Python examples run as written, each alone, and its test command is what .ci/run runs."""

import codeop
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
#: The Python blocks of the README and of the guide (docs/*.md): (file, index in that file, code).
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
ALL_BLOCKS = [(p.relative_to(ROOT).as_posix(), i, code) for p in PAGES
              for i, code in enumerate(re.findall(r"```python\n(.*?)```", p.read_text(), flags=re.S))]
BLOCKS = [code for page, _, code in ALL_BLOCKS if page == "README.md"]
IDS = [f"{page}:{i}" for page, i, _ in ALL_BLOCKS]


def test_readme_has_python_examples():
    """The README shows at least the main Python example and the bound example."""
    assert len(BLOCKS) >= 2


def test_readme_is_at_most_250_lines():
    """The README is a front page (what otbench is, the two commands, two examples, the verbs, the key results,
    a map of the docs); the guide and the measurements live in docs/."""
    assert len(README.splitlines()) <= 250


@pytest.mark.parametrize("page, i, code", ALL_BLOCKS, ids=IDS)
def test_python_block_runs_alone_in_a_fresh_interpreter(page, i, code, tmp_path):
    """Each Python block of the README and the guide runs by itself in a new `python` process (as a reader
    pastes it), so a block that relies on an import of an earlier one fails here; only the paper preset's size
    is made smaller."""
    code = code.replace("otbench.paper_scenario()", "otbench.paper_scenario().replace(M=60, N=80)")
    env = {**os.environ, "MPLBACKEND": "Agg"}
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, f"{page} block {i} failed alone:\n{p.stderr[-3000:]}"
    if 'save_result(result, "out/run3")' in code:
        assert (tmp_path / "out" / "run3" / "summary.json").is_file()


def _repl_statements(code: str) -> list[str]:
    """The statements the interactive interpreter reads when ``code`` is pasted line by line (``SyntaxError``
    where it would stop: e.g. a statement right after an indented block with no blank line between)."""
    out, buf = [], []
    for line in code.splitlines() + [""]:
        buf.append(line)
        src = "\n".join(buf)
        if not src.strip():
            buf = []
            continue
        if codeop.compile_command(src, "<stdin>", "single") is not None:
            out.append(src)
            buf = []
    return out


@pytest.mark.parametrize("page, i, code", ALL_BLOCKS, ids=IDS)
def test_python_block_pastes_into_the_repl(page, i, code):
    """Each Python block of the README and the guide, pasted into the interactive interpreter, is read statement
    by statement with no SyntaxError, and no bare explore(...) call prints a whole result there (each is
    assigned)."""
    statements = _repl_statements(code)
    assert statements
    bare = [s for s in statements if re.match(r"\s*otbench\.explore\(", s)]
    assert not bare, bare


def test_ci_runs_the_readme_test_command():
    """.ci/run contains the README's test command verbatim."""
    cmd = re.search(r"Set up and run all tests:\n\n```bash\n(.*?)\n```", README).group(1)
    assert cmd in (ROOT / ".ci" / "run").read_text()
