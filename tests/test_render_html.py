"""`analyze --html` / `sweep --html` opened in a real headless browser (Chromium driven by
Playwright): no console errors, a non-empty 3-D canvas that the slider moves, and tables
holding the numbers of `--json`.

Needs Debian's ``chromium`` (``/usr/bin/chromium``) and the ``playwright`` Python package
(a dev dependency; its own browser download is not used).  Skipped, with the reason,
where either is missing.
"""

from __future__ import annotations

import io
import json
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from fixstiff.cli import app

EXAMPLES = Path(__file__).resolve().parents[1] / "fixstiff" / "examples"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
# as root in a closed network: no sandbox, no background connections; WebGL by SwiftShader
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]
# Chromium's own performance notes about WebGL readback are not errors of the page
runner = CliRunner()


@pytest.fixture(scope="module")
def browser():
    if CHROMIUM is None:
        pytest.skip("no Chromium on this machine (apt-get install chromium)")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright not installed")
    with sync_api.sync_playwright() as p, tempfile.TemporaryDirectory() as profile:
        ctx = p.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, args=FLAGS, viewport={"width": 1280, "height": 900}
        )
        yield ctx
        ctx.close()


def _open(browser, path: Path):
    page = browser.new_page()
    problems: list[str] = []
    page.on("console", lambda m: problems.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(str(e)))
    page.on(
        "request",
        lambda r: (
            None
            if r.url.startswith(("file:", "data:", "blob:"))
            else problems.append(f"network request {r.url}")
        ),
    )
    page.goto(path.as_uri())
    page.wait_for_function("window.Plotly !== undefined")
    return page, problems


def _coloured_fraction(png: bytes) -> float:
    """Fraction of pixels that are part-blue (the Blues colour map, shaded)."""
    from matplotlib.image import imread

    img = imread(io.BytesIO(png))[..., :3]
    r, b = img[..., 0], img[..., 2]
    return float(np.mean((b - r > 0.2) & (b > 0.3)))


def _cells(page, table: str) -> list[list[str]]:
    return page.eval_on_selector_all(
        f"#{table} tbody tr",
        "rows => rows.map(r => Array.from(r.querySelectorAll('td'))"
        ".map(td => td.dataset.value ?? null))",
    )


def test_analyze_html_in_browser(browser, tmp_path):
    out = tmp_path / "report.html"
    src = EXAMPLES / "block_321_clamp.yaml"
    r = runner.invoke(app, ["analyze", str(src), "--html", str(out), "-q"])
    assert r.exit_code == 0, r.output
    data = json.loads(runner.invoke(app, ["analyze", str(src), "--json"]).stdout)
    page, problems = _open(browser, out)
    page.wait_for_selector("#view .gl-container canvas")
    page.wait_for_timeout(500)
    before = page.locator("#view").screenshot()
    assert _coloured_fraction(before) > 0.05  # the part fills a good part of the scene
    x0 = page.evaluate("Array.from(document.getElementById('view').data[0].x.slice(0, 3))")
    assert len(x0) == 3 and all(isinstance(v, float) for v in x0)
    page.eval_on_selector("#amp", "el => { el.value = -1; el.dispatchEvent(new Event('input')); }")
    page.wait_for_timeout(300)
    x1 = page.evaluate("Array.from(document.getElementById('view').data[0].x.slice(0, 3))")
    assert x0 != x1  # the slider moves the part
    assert "magnified" in page.inner_text("#factor")

    contacts = _cells(page, "contacts")
    assert len(contacts) == len(data["contacts"])
    for row, c in zip(contacts, data["contacts"]):
        values = [float(v) for v in row if v]
        assert values[0] == c["force"] and values[1] == c["stiffness"]
        assert values[2] == c["overlap"] and values[3] == c["max_pressure"]
    for i, ld in enumerate(data["loads"]):  # per-load contact forces, last columns
        assert [float(row[-len(data["loads"]) + i]) for row in contacts] == ld["contact_forces"]
    K = [[float(v) for v in row if v] for row in _cells(page, "K")]
    assert K == data["K"]
    loads = _cells(page, "loads")
    assert [float(row[-1]) for row in loads] == [ld["max_point_deflection"] for ld in data["loads"]]
    rules = page.inner_text("#requirements")
    assert rules.count("pass") == 6 and "FAIL" not in rules
    assert data["stability"]["class"] in page.inner_text("#verdict")
    assert problems == []


def test_sweep_html_in_browser(browser, tmp_path):
    out = tmp_path / "sweep.html"
    src = EXAMPLES / "housing_7fixel.yaml"
    args = ["sweep", str(src), "--preload", "10 N:400 N:40", "--log"]
    r = runner.invoke(app, [*args, "--html", str(out), "-q"])
    assert r.exit_code == 0, r.output
    page, problems = _open(browser, out)
    page.wait_for_selector("#curves .main-svg")
    n_traces = page.evaluate("document.getElementById('curves').data.length")
    assert n_traces == 6 + 2 + 1 + 1  # eigenvalues, two loads, stiffness, pressure ratio
    lam1 = page.evaluate("Array.from(document.getElementById('curves').data[0].y)")
    data = json.loads(runner.invoke(app, [*args, "--json"]).stdout)
    np.testing.assert_allclose(lam1, [row[0] for row in data["eigenvalues"]], rtol=1e-12)
    onsets = page.inner_text("#critical")
    assert "yield onset" in onsets and "P3 reaches first yield" in onsets
    assert problems == []
