"""The live scene in the dashboard: each run hidden or shown from the page, and
the embedded viewer in the page's theme."""

from __future__ import annotations

import re

import numpy as np
import pytest
from playwright.sync_api import expect

from app.scene import MIN_ASPECT

from .conftest import colour_pixels, open_page

pytestmark = pytest.mark.scene
TIMEOUT = {"timeout": 30_000}
ROCKET = (214, 40, 57)


def scene_png(page) -> bytes:
    return page.locator("#scene-frame").screenshot()


def until(page, check, tries=40):
    """Look again every 0.5 s (software WebGL on a busy machine is slow to draw)."""
    for _ in range(tries):
        png = scene_png(page)
        if check(png):
            return png
        page.wait_for_timeout(500)
    raise AssertionError("the scene never showed it")


def test_a_run_is_hidden_and_shown_again_from_the_page(page):
    page.frame_locator("#scene-frame").locator("canvas").first.wait_for(**TIMEOUT)
    page.fill("#range", "")
    page.fill("#pitch", "0.785")
    page.fill("#wind", "22")
    page.fill("#reference-wind", "10")  # (else the blue reference path covers the red one)
    page.click("#run")
    expect(page.locator("#scope-status")).to_contain_text("landed at", **TIMEOUT)
    box = page.locator("#scene-runs input[type=checkbox]").first
    expect(box).to_be_checked(**TIMEOUT)
    label = page.locator("#scene-runs label").first
    expect(label).to_have_text(re.compile(r"run \d+: [\d,]+ m"))
    until(page, lambda png: colour_pixels(png, ROCKET) > 200)
    box.uncheck()
    expect(page.locator("#scene-status")).to_contain_text("hidden in the scene", **TIMEOUT)
    until(page, lambda png: colour_pixels(png, ROCKET) < 20)
    box.check()
    expect(page.locator("#scene-status")).to_contain_text("shown in the scene", **TIMEOUT)
    until(page, lambda png: colour_pixels(png, ROCKET) > 200)


def test_the_viewer_follows_the_page_into_the_dark_theme(page):
    import io

    import matplotlib.image

    def mean_brightness(png: bytes) -> float:
        return float(np.mean(matplotlib.image.imread(io.BytesIO(png), format="png")[..., :3]))

    page.frame_locator("#scene-frame").locator("canvas").first.wait_for(**TIMEOUT)
    assert page.locator("#scene-frame").get_attribute("src") == "/scene/"
    light = until(page, lambda png: mean_brightness(png) > 0.6)
    page.select_option("#theme", "dark")
    expect(page.locator("#scene-frame")).to_have_attribute("src", "/scene/?darkMode")
    page.frame_locator("#scene-frame").locator("canvas").first.wait_for(**TIMEOUT)
    dark = until(page, lambda png: mean_brightness(png) < 0.35)
    assert mean_brightness(dark) < mean_brightness(light) - 0.3
    page.select_option("#theme", "contrast")  # high contrast is a light page
    expect(page.locator("#scene-frame")).to_have_attribute("src", "/scene/")


# The share of the viewer's area where viser's own controls are on top: sampled on a
# grid; the controls are the fixed or absolute box around its connection status.
PANEL_SHARE = """() => {
  const status = [...document.querySelectorAll('*')].find(e =>
    e.children.length === 0 && /^(Connected|Connecting)/.test(e.textContent.trim()));
  if (!status) return null;
  let panel = status;
  while (panel.parentElement && !['fixed', 'absolute'].includes(getComputedStyle(panel).position))
    panel = panel.parentElement;
  let over = 0, n = 0;
  for (let i = 1; i < 20; i++) for (let j = 1; j < 20; j++) {
    n++;
    const e = document.elementFromPoint(innerWidth * i / 20, innerHeight * j / 20);
    if (e && panel.contains(e)) over++;
  }
  return over / n; }"""


@pytest.mark.parametrize("size", [(390, 844), (820, 1180), (1440, 900)])
def test_the_viewers_own_controls_leave_the_view_free(browser, server, size):
    context, page = open_page(
        browser, server, viewport=dict(zip(("width", "height"), size)), scene=True
    )
    try:
        page.frame_locator("#scene-frame").locator("canvas").first.wait_for(**TIMEOUT)
        # As wide as tall at least: the one framing the server sends fits this view too.
        box = page.locator("#scene-frame").bounding_box()
        assert box["width"] >= MIN_ASPECT * box["height"] - 1, box
        frame = page.frame(url=lambda u: "/scene/" in u)
        page.wait_for_function(
            "() => document.querySelector('#scene-frame').contentDocument.body.innerText"
            ".includes('Connected')",
            **TIMEOUT,
        )
        share = None
        for _ in range(40):  # the page folds viser's sheet once it is drawn
            share = frame.evaluate(PANEL_SHARE)
            if share is not None and share <= 0.1:
                break
            page.wait_for_timeout(250)
        assert share is not None and share <= 0.1, f"viser's controls cover {share:.0%} of the view"
    finally:
        context.close()
