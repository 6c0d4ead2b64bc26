"""Tests of otbench.bench.transport.html_report: the self-contained HTML report renders in headless Chromium."""

import os
import re
import shutil
import subprocess

import pytest

from otbench.bench.transport.bench import bench_transport
from otbench.bench.transport.html_report import html_report
from otbench.bench.transport.report import answer_table, profiles

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

if CHROMIUM is None and not os.environ.get("CI"):
    pytest.skip("Debian's chromium is not installed (apt-get install -y chromium); in CI this fails instead",
                allow_module_level=True)


def test_chromium_is_installed_in_ci():
    """In CI (env CI set) the browser must be there: a missing chromium fails, never skips."""
    assert CHROMIUM is not None, "chromium not found: .ci/run installs it with apt-get install -y chromium"


def _render(path):
    """Load ``path`` in headless Chromium; return the DOM after scripts ran and the browser's log."""
    proc = subprocess.run(
        [CHROMIUM, "--headless", "--disable-gpu", "--no-sandbox", "--enable-logging=stderr", "--v=0",
         "--virtual-time-budget=10000", "--dump-dom", path.resolve().as_uri()],
        capture_output=True, text=True, timeout=120, check=False)
    return proc.returncode, proc.stdout, proc.stderr


def _console_errors(log: str) -> list[str]:
    return [ln for ln in log.splitlines() if "CONSOLE" in ln and re.search(r"Uncaught|Error", ln)]


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    table = bench_transport(["uniform"], solvers=["emd", "sinkhorn-log"], sizes={"uniform": (15, 30)}, quick=True,
                            progress=False)
    out = tmp_path_factory.mktemp("html") / "report.html"
    page = html_report(table, answer_table(table), profiles(table), notes="hand-written notes <b>escaped</b>")
    out.write_text(page, encoding="utf-8")
    return out


def test_report_is_self_contained(page):
    """No script, stylesheet or image is fetched from the network: plotly.js is inlined."""
    text = page.read_text(encoding="utf-8")
    assert not re.search(r"<script[^>]+src=|<link[^>]+href=\"?https?:", text)  # (the bundle names cdn.plot.ly only for geo maps)
    assert "Plotly.newPlot" in text and len(text) > 1_000_000  # the library itself is in the page
    assert "&lt;b&gt;escaped&lt;/b&gt;" in text


def test_report_renders_its_plots_without_javascript_errors(page):
    """Chromium draws every figure (plotly's SVG layers with data points) and logs no uncaught JS error."""
    rc, dom, log = _render(page)
    assert rc == 0, log[-2000:]
    assert not _console_errors(log), _console_errors(log)
    assert dom.count('class="main-svg"') >= 3  # one per figure at least
    for k in range(3):
        assert re.search(rf'id="fig{k}"[^>]*class="[^"]*js-plotly-plot', dom) or f'id="fig{k}"' in dom
    assert dom.count('class="point"') > 10  # markers of the error-time scatter were drawn
    assert '<table id="fastest">' in dom


def test_the_check_catches_a_broken_page(tmp_path):
    """A page whose script throws is caught by the same console check (the test above can fail)."""
    bad = tmp_path / "bad.html"
    bad.write_text("<html><body><script>undefinedFunction();</script></body></html>", encoding="utf-8")
    rc, dom, log = _render(bad)
    assert _console_errors(log)
