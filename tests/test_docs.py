"""The documentation site (docs/, Sphinx): it builds with warnings as errors, and its API pages render in Chromium.

Needs the ``docs`` extra (``pip install ".[docs]"``) and Debian's chromium; without them the module is
skipped, except in CI (env ``CI`` set), where a missing one fails instead.
"""

import html
import importlib.util
import inspect
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import otbench
import otbench.transport

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
DOCS_EXTRA = ("sphinx", "numpydoc", "sphinxarg", "myst_parser")
MISSING = [m for m in DOCS_EXTRA if importlib.util.find_spec(m) is None]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

if (MISSING or CHROMIUM is None) and not os.environ.get("CI"):
    pytest.skip(f"the docs extra ({', '.join(MISSING) or 'installed'}: pip install \".[docs]\") or Debian's chromium "
                f"({CHROMIUM or 'missing'}: apt-get install -y chromium) is not installed; in CI this fails instead",
                allow_module_level=True)


def test_docs_extra_and_chromium_are_installed_in_ci():
    """In CI (env CI set) the docs extra and the browser must be there: a missing one fails, never skips."""
    assert not MISSING, f"not importable: {MISSING}; .ci/run installs the docs extra (pip install \".[test,docs,geomloss]\")"
    assert CHROMIUM is not None, "chromium not found: .ci/run installs it with apt-get install -y chromium"


def _build(src: Path, out: Path) -> subprocess.CompletedProcess:
    """The documented build command (warnings are errors), from ``src`` into ``out``."""
    return subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html", "-d", str(out / ".doctrees"),
         str(src), str(out / "html")],
        cwd=ROOT, capture_output=True, text=True, timeout=300, check=False)


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("docs")
    proc = _build(DOCS, out)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-4000:]
    assert "build succeeded" in proc.stdout
    return out / "html"


def _dom(path: Path) -> str:
    proc = subprocess.run(
        [CHROMIUM, "--headless", "--disable-gpu", "--no-sandbox", "--virtual-time-budget=5000", "--dump-dom",
         path.resolve().as_uri()],
        capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


def _rendered_params(dom: str, anchor: str) -> list[str]:
    """Parameter names in the rendered signature ``<dt id=anchor>`` (stars of ``*args``/``**kw`` dropped)."""
    m = re.search(rf'<dt[^>]*\bid="{re.escape(anchor)}"[^>]*>(.*?)</dt>', dom, re.S)
    assert m, f"no signature with id {anchor!r} in the page"
    params = re.findall(r'<em class="sig-param">(.*?)</em>', m.group(1), re.S)
    text = [html.unescape(re.sub(r"<[^>]+>", "", p)).strip() for p in params]
    return [re.split(r"[:=]", t, maxsplit=1)[0].strip().lstrip("*") for t in text if t not in ("*", "/")]


@pytest.mark.parametrize("page, anchor, func", [
    ("api/otbench.html", "otbench.explore", otbench.explore),
    ("api/transport.html", "otbench.transport.solve", otbench.transport.solve),
])
def test_api_page_renders_the_signature(site, page, anchor, func):
    """Chromium shows the function's signature with every parameter of the code, in order, and its numpydoc
    Parameters section."""
    dom = _dom(site / page)
    assert _rendered_params(dom, anchor) == list(inspect.signature(func).parameters)
    body = dom[dom.find(f'id="{anchor}"'):]
    assert re.search(r"Parameters", body[:20000]), "no numpydoc Parameters section after the signature"


def test_cli_reference_has_every_sub_command(site):
    """The CLI page is generated from the parser: every sub-command of ``otbench`` has its section, and every
    option of every sub-command is on the page."""
    import argparse

    from otbench.cli.main import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    text = html.unescape((site / "cli.html").read_text(encoding="utf-8"))
    for name, parser in sub.choices.items():
        assert f'id="{name}"' in text, f"no section for `otbench {name}`"
        for action in parser._actions:
            for opt in action.option_strings:
                assert opt in text, f"`otbench {name}` option {opt} missing"


def test_a_warning_fails_the_build(tmp_path):
    """The same command and configuration with one broken directive fails: warnings are errors (so the build
    test above can fail). A one-page site, to keep it quick."""
    src = tmp_path / "src"
    src.mkdir()
    shutil.copy(DOCS / "conf.py", src / "conf.py")
    (src / "index.rst").write_text("Broken\n======\n\n.. autofunction:: otbench.no_such_function\n", encoding="utf-8")
    broken = _build(src, tmp_path / "broken-out")
    assert broken.returncode != 0
    assert "no_such_function" in broken.stderr
    (src / "index.rst").write_text("Fine\n====\n\n.. autofunction:: otbench.draw_samples\n", encoding="utf-8")
    fine = _build(src, tmp_path / "fine-out")
    assert fine.returncode == 0, fine.stderr[-2000:]
