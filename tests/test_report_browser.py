"""``pathsweep report`` in a real headless browser: Debian's chromium driven by Playwright.

Playwright's own browser download needs the network, so the test launches the system chromium
(``PATHSWEEP_CHROMIUM``, else ``chromium`` on PATH, else /usr/bin/chromium). Without chromium or
the ``playwright`` package the test is skipped, except under CI=true, where it fails: CI installs
both (scripts/test.sh installs chromium when it runs as root; playwright is in the test extra).

A screenshot of the page is saved as tests/artifacts/report.png.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from test_report import make_run

ARTIFACTS = Path(__file__).resolve().parent / "artifacts"
IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")


def _missing(message: str):
    if IN_CI:
        pytest.fail(f"{message} (required under CI=true)", pytrace=False)
    pytest.skip(message)


@pytest.fixture(scope="module")
def chromium():
    """A launched headless chromium (Playwright), or skip / fail under CI."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _missing("the browser test needs the Python package playwright: pip install '.[test]'")
    path = os.environ.get("PATHSWEEP_CHROMIUM")
    if path:
        if not os.access(path, os.X_OK):
            _missing(f"PATHSWEEP_CHROMIUM={path} is not an executable chromium")
    else:
        path = shutil.which("chromium") or shutil.which("chromium-browser")
        if not path and os.access("/usr/bin/chromium", os.X_OK):
            path = "/usr/bin/chromium"
        if not path:
            _missing("the browser test needs chromium: apt-get install -y chromium (or set PATHSWEEP_CHROMIUM)")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=path, args=["--autoplay-policy=no-user-gesture-required"])
        try:
            yield browser
        finally:
            browser.close()


@pytest.fixture
def report_page(run_cli, tmp_path):
    ref = make_run(tmp_path / "reference", method="pt", spp=1024, noise=0.0, seed=9, is_reference=True, passes=None)
    a = make_run(tmp_path / "pt-16spp", method="pt", spp=16, noise=0.10, seed=1, reference_of=ref)
    b = make_run(tmp_path / "tp-16spp", method="tp", spp=16, noise=0.04, seed=2, reference_of=ref, passes=5)
    out = tmp_path / "report.html"
    result = run_cli("report", a, b, "--out", out, "--title", "Cornell box: pt against tp")
    assert result.status == 0, result.err
    return out


def test_report_in_chromium(chromium, report_page):
    page = chromium.new_page(viewport={"width": 1400, "height": 900})
    errors: list[str] = []
    page.on("console", lambda msg: errors.append(f"console {msg.type}: {msg.text}") if msg.type == "error" else None)
    page.on("pageerror", lambda exc: errors.append(f"page error: {exc}"))
    page.on("requestfailed", lambda req: errors.append(f"request failed: {req.url[:80]}"))
    page.goto(report_page.as_uri(), wait_until="load")

    # The table: the two runs and the reference, with their methods.
    rows = page.locator("#summary-table tbody tr")
    assert rows.count() == 3
    assert [rows.nth(i).get_attribute("data-kind") for i in range(3)] == ["run", "run", "reference"]
    assert [rows.nth(i).get_attribute("data-label") for i in range(3)] == ["pt-16spp", "tp-16spp", "reference"]
    assert page.locator("#summary-table td.method").all_inner_texts() == ["pt", "tp", "pt"]

    # The videos decode and play.
    videos = page.locator("video")
    assert videos.count() == 3
    for i in range(3):
        handle = videos.nth(i).element_handle()
        page.wait_for_function("v => v.readyState >= 2", arg=handle, timeout=10_000)
        t0 = handle.evaluate("async v => { await v.play(); return v.currentTime; }")
        page.wait_for_function("([v, t0]) => v.currentTime !== t0 && !v.paused", arg=[handle, t0], timeout=10_000)
        assert handle.evaluate("v => v.error") is None
        assert handle.evaluate("v => [v.videoWidth, v.videoHeight]") == [64, 48]

    # The crop viewer: images decoded, a click moves the region and changes every magnified crop.
    page.wait_for_function(
        "() => [...document.querySelectorAll('#crops .crop-full img')].every(i => i.complete && i.naturalWidth > 0)"
    )
    crops = page.locator("#crops")
    signature = """() => [...document.querySelectorAll('#crops canvas')].map(c => {
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let s = 0; for (let i = 0; i < d.length; i += 4) s += d[i] + 2 * d[i + 1] + 3 * d[i + 2];
        return [c.width, c.height, s]; })"""
    before_region = crops.get_attribute("data-region")
    before = page.evaluate(signature)
    assert len(before) == 3 and all(w == 32 and h == 32 for w, h, _ in before)
    target = page.locator("#crops .crop-full .pick img").first
    target.scroll_into_view_if_needed()
    box = target.bounding_box()
    page.mouse.click(box["x"] + 0.2 * box["width"], box["y"] + 0.45 * box["height"])
    after_region = crops.get_attribute("data-region")
    after = page.evaluate(signature)
    assert after_region != before_region
    assert [int(v) for v in after_region.split(",")] == [0, 6, 32, 32]  # centred at (12.8, 21.6), clamped
    assert all(a[2] != b[2] for a, b in zip(after, before, strict=True))
    assert "x 0–32, y 6–38" in page.inner_text("#crop-region-label")

    # Dragging draws a region of its own size.
    page.mouse.move(box["x"] + 0.5 * box["width"], box["y"] + 0.25 * box["height"])
    page.mouse.down()
    page.mouse.move(box["x"] + 0.6 * box["width"], box["y"] + 0.40 * box["height"], steps=5)
    page.mouse.move(box["x"] + 0.75 * box["width"], box["y"] + 0.75 * box["height"], steps=5)
    page.mouse.up()
    x0, y0, w, h = (int(v) for v in crops.get_attribute("data-region").split(","))
    assert abs(x0 - 32) <= 1 and abs(y0 - 12) <= 1 and abs(w - 16) <= 2 and abs(h - 24) <= 2

    # The frame slider changes the frame shown.
    page.locator("#crop-frame").fill("7")
    assert crops.get_attribute("data-frame") == "7"
    assert "frame 7" in page.inner_text("#crop-frame-label") and "t = 0.700 s" in page.inner_text("#crop-frame-label")
    page.wait_for_function(
        "() => [...document.querySelectorAll('#crops .crop-full img')].every(i => i.complete && i.naturalWidth > 0)"
    )
    page.locator("#crop-next").click()
    assert crops.get_attribute("data-frame") == "8"
    assert "relMSE" in page.locator("#crops .crop-metrics").first.inner_text()

    # Plots are embedded images that decoded.
    plot_sizes = page.evaluate("() => [...document.querySelectorAll('#plots img')].map(i => i.naturalWidth)")
    assert len(plot_sizes) == 5 and all(w > 0 for w in plot_sizes)  # overlay + 2 runs x (error, flicker)

    # Back to a frame with a visible region for the screenshot.
    page.locator("#crop-frame").fill("4")
    target.scroll_into_view_if_needed()
    box = target.bounding_box()
    page.mouse.click(box["x"] + 0.3 * box["width"], box["y"] + 0.45 * box["height"])
    for i in range(3):
        videos.nth(i).evaluate("v => { v.pause(); v.currentTime = 0.5; }")
    page.wait_for_timeout(300)
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "report.png"), full_page=True)
    assert errors == []
    page.close()
