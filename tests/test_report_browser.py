"""The report pages in a real browser (issue 16): Debian's chromium,
headless, driven by playwright (pip package; it uses the system browser via
``executable_path`` and downloads none). A missing browser or playwright
FAILS these tests: CI installs chromium (.ci/run) and playwright ([test]).

Each page must load with no console error, make no request but for itself,
draw every figure with all its traces, link the zoom of its time figures,
and give a screenshot that is not blank. The screenshots are kept in
$HOMODIFF_SCREENSHOT_DIR when set (to look at them), else in a temporary
folder.
"""

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from homodiff.cli import main

CHROMIUM = os.environ.get("HOMODIFF_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
VIEWPORT = {"width": 1400, "height": 900}
# Drawing every figure of a page; generous, the machine is shared.
RENDER_TIMEOUT_MS = 120_000
# A screenshot is "not blank" when at least this share of its pixels is not
# the page's white background, and it holds saturated (coloured) pixels, the
# traces: a page that failed to draw is white with black text.
MIN_INK_SHARE = 0.02
MIN_COLOURED_SHARE = 0.002
INK_THRESHOLD = 40        # sum over RGB of the distance to white
SATURATION_THRESHOLD = 80  # max - min channel of a coloured pixel

FIGURE_INFO = """() => [...document.querySelectorAll('div.hd-figure')].map(d => ({
  id: d.id, declared: +d.dataset.traces, data: (d.data || []).length,
  full: (d._fullData || []).length, svg: d.querySelectorAll('svg.main-svg').length,
  traces: d.querySelectorAll('g.trace').length,
  lines: [...d.querySelectorAll('path.js-line')].filter(p => (p.getAttribute('d') || '').length > 10).length,
  bars: d.querySelectorAll('g.trace.bars path').length,
  height: d.getBoundingClientRect().height}))"""


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    d = os.environ.get("HOMODIFF_SCREENSHOT_DIR")
    if d:
        Path(d).mkdir(parents=True, exist_ok=True)
        return Path(d)
    return tmp_path_factory.mktemp("screenshots")


@pytest.fixture(scope="module")
def browser():
    if not (os.path.isfile(CHROMIUM) and os.access(CHROMIUM, os.X_OK)):
        pytest.fail(f"no chromium at {CHROMIUM}: install Debian's chromium (apt-get install "
                    "chromium; .ci/run does) or set HOMODIFF_CHROMIUM", pytrace=False)
    from playwright.sync_api import sync_playwright  # the [test] extra; missing = failure
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True)
        try:
            yield b
        finally:
            b.close()


@pytest.fixture(scope="module")
def report_page(tmp_path_factory):
    d = tmp_path_factory.mktemp("report")
    n, h = 12_000, 1e-3  # > 2 * DISPLAY_BUCKETS samples: the traces are decimated
    t = np.arange(n) * h
    rng = np.random.default_rng(5)
    q1 = np.round((np.sin(2 * t) + 1e-4 * rng.standard_normal(n)) * 4000) / 4000
    q2 = 0.5 * np.cos(3 * t) + 1e-3 * rng.standard_normal(n)
    log = d / "log.csv"
    with open(log, "w") as f:
        f.write("t,q1,q2,v1,v2\n")
        for row in zip(t, q1, q2, 2 * np.cos(2 * t), -1.5 * np.sin(3 * t)):
            f.write(",".join(repr(float(x)) for x in row) + "\n")
    out = d / "report.html"
    assert main(["report", str(log), "--time", "t", "--columns", "q1,q2", "--reference",
                 "v1,v2", "--methods", "sihd2,bd,taylor@2", "--L", "20", "--out", str(out),
                 "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def reproduce_page(tmp_path_factory):
    d = tmp_path_factory.mktemp("rp")
    assert main(["reproduce", "pneumatic", "--short", "--html", "--out", str(d)]) == 0
    return d / "pneumatic.html"


def load(browser, path: Path, shot: Path):
    """(page, console errors, requests other than the page, figures' info)."""
    page = browser.new_page(viewport=VIEWPORT)
    errors, requests = [], []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    uri = path.resolve().as_uri()

    def route(r):
        if r.request.url == uri:
            r.continue_()
        else:  # the page is self-contained: nothing else may be asked for
            requests.append(r.request.url)
            r.abort()
    page.route("**/*", route)
    page.goto(uri)
    page.wait_for_selector("body[data-rendered]", timeout=RENDER_TIMEOUT_MS)
    info = page.evaluate(FIGURE_INFO)
    page.screenshot(path=str(shot), full_page=True)
    return page, errors, requests, info


def ink(png: bytes | str) -> tuple[float, float]:
    """(share of non-background pixels, share of coloured pixels) of a PNG."""
    import io
    from PIL import Image
    im = Image.open(io.BytesIO(png) if isinstance(png, bytes) else png).convert("RGB")
    a = np.asarray(im).astype(np.int32)
    non_white = (255 - a).sum(axis=2) > INK_THRESHOLD
    coloured = (a.max(axis=2) - a.min(axis=2)) > SATURATION_THRESHOLD
    return float(non_white.mean()), float(coloured.mean())


def check_figures(page, info, expected: int):
    assert page.evaluate("document.body.dataset.rendered") == str(expected)
    assert len(info) == expected
    for f in info:
        assert f["declared"] > 0, f
        assert f["data"] == f["full"] == f["declared"], f  # every trace reached plotly
        assert f["svg"] >= 1 and f["height"] > 200, f
        assert f["traces"] >= f["declared"], f             # and was drawn
        assert f["lines"] + f["bars"] > 0, f
        png = page.locator(f"#{f['id']}").screenshot()
        share, colour = ink(png)
        assert share > MIN_INK_SHARE and colour > MIN_COLOURED_SHARE, (f["id"], share, colour)


def test_report_renders_in_chromium(browser, report_page, shots):
    shot = shots / "report.png"
    page, errors, requests, info = load(browser, report_page, shot)
    try:
        assert errors == []
        assert requests == []
        # q1 and q2: time figure + spectra each, then the diagnostics' bars
        check_figures(page, info, 5)
        share, colour = ink(str(shot))
        assert share > MIN_INK_SHARE and colour > MIN_COLOURED_SHARE
        assert "smallest and the largest" in page.inner_text("#hd-decimation")
        tables = page.locator("table.hd-table")
        assert tables.count() == 3  # diagnostics, metrics, parameters
        assert "rmse" in tables.nth(1).inner_text()
        # linked zoom: a zoom on the bottom row of the first time figure (what
        # a drag there does) zooms its other rows and the second time figure
        page.evaluate("Plotly.relayout('hd-fig-1', {'xaxis4.range[0]': 2, "
                      "'xaxis4.range[1]': 4})")
        page.wait_for_function("() => { const r = document.getElementById('hd-fig-2')"
                               ".layout.xaxis.range; return r && Math.abs(r[0] - 2) < 1e-9 "
                               "&& Math.abs(r[1] - 4) < 1e-9; }", timeout=10_000)
        assert page.evaluate("document.getElementById('hd-fig-1').layout.xaxis.range") == [2, 4]
        assert page.evaluate("document.getElementById('hd-fig-3').layout.xaxis.type") == "log"
        page.evaluate("window.scrollTo(0, 0)")
        page.screenshot(path=str(shots / "report-zoomed.png"))
        assert errors == []
    finally:
        page.close()


def test_reproduce_page_renders_in_chromium(browser, reproduce_page, shots):
    shot = shots / "reproduce-pneumatic.png"
    page, errors, requests, info = load(browser, reproduce_page, shot)
    try:
        assert errors == []
        assert requests == []
        check_figures(page, info, 6)
        share, colour = ink(str(shot))
        assert share > MIN_INK_SHARE and colour > MIN_COLOURED_SHARE
        assert page.locator("table.hd-table").count() >= 3
    finally:
        page.close()
