"""A real browser (Debian's chromium driven by Playwright) against a real server.

Screenshots land in tests/artifacts/ (kept by CI as artefacts, ignored by git).
"""

from __future__ import annotations

import io
from pathlib import Path

import httpx
import matplotlib.image
import numpy as np
import pytest
from playwright.sync_api import sync_playwright

from sim import solve_pitch
from tests.live_server import serve

CHROMIUM = "/usr/bin/chromium"
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
ARTIFACTS = Path(__file__).resolve().parents[1] / "artifacts"
AXE = (Path(__file__).parent / "vendor" / "axe-core" / "axe.min.js").read_text()
DESKTOP = {"width": 1400, "height": 1500}
PHONE = {"width": 390, "height": 844}


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    with serve(tmp_path_factory.mktemp("dashboard") / "ocs.sqlite3") as url:
        yield url


@pytest.fixture(scope="module")
def browser():
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        yield b
        b.close()


# The live scene drawn in software WebGL (no GPU here) runs on the page's own renderer
# thread (the frame is the same origin): with runs in it, every step of a test slowed
# by seconds (a second tap missed its 5 s, a verify its 30 s). Tests of something else
# leave the frame undisplayed (no frames drawn); `@pytest.mark.scene` ones show it.
NO_SCENE = """document.addEventListener('DOMContentLoaded', () => {
  const frame = document.getElementById('scene-frame');
  if (frame) frame.style.display = 'none'; });"""


def open_page(browser, url, viewport=DESKTOP, errors=None, scene=False):
    context = browser.new_context(viewport=viewport)
    if not scene:
        context.add_init_script(NO_SCENE)
    page = context.new_page()
    if errors is not None:
        page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.goto(url + "/")
    return context, page


@pytest.fixture
def page(browser, server, request):
    errors: list[str] = []
    scene = request.node.get_closest_marker("scene") is not None
    context, page = open_page(browser, server, errors=errors, scene=scene)
    yield page
    context.close()
    assert not errors, f"JavaScript errors: {errors}"


@pytest.fixture
def api(server):
    with httpx.Client(base_url=server + "/api/v1", timeout=30) as client:
        yield client


def shot(page, name: str) -> None:
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / f"{name}.png"), full_page=True)


def expect_ink(page, selector: str, timeout_ms: float = 15_000) -> None:
    """Wait until the canvas has something drawn on it (over 500 pixels that are not
    transparent): a chart draws on the frame after its data arrives."""
    page.wait_for_function(
        """s => { const c = document.querySelector(s); if (!c) return false;
                  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
                  let n = 0; for (let i = 3; i < d.length; i += 4) if (d[i]) n++;
                  return n > 500; }""",
        arg=selector,
        timeout=timeout_ms,
    )


def colour_pixels(png: bytes, rgb: tuple[int, int, int], tolerance: int = 40) -> int:
    image = matplotlib.image.imread(io.BytesIO(png), format="png")[..., :3] * 255
    return int(np.sum(np.all(np.abs(image - np.array(rgb)) < tolerance, axis=-1)))


# gamma0 the server solves for the forms' 11 km in a 10 m/s reference wind, as the page
# shows it: from sim, not copied from an earlier answer.
PITCH_11KM = f"{solve_pitch(11_000.0, 10.0).pitch_rad:.6f}"


def type_launch(page, *, range_m="11000", pitch="", wind="16", reference="10"):
    """The launch's own numbers, typed (a new configuration starts without them)."""
    page.fill("#range", range_m)
    page.fill("#pitch", pitch)
    page.fill("#wind", wind)
    page.fill("#reference-wind", reference)


def fill_launch(page, *, name, **numbers):
    page.click("#new-config")
    page.fill("#config-name", name)
    type_launch(page, **numbers)


def serious_violations(page) -> list[str]:
    """axe-core's serious and critical findings on the page as it is now (the
    embedded viser viewer is not this project's page, and is left out)."""
    page.add_script_tag(content=AXE)
    return page.evaluate(
        """async () => (await axe.run(document, { exclude: [['#scene-frame']] })).violations
            .filter(v => v.impact === 'serious' || v.impact === 'critical')
            .map(v => `${v.id}: ${v.nodes.map(n => n.target.join(' ')).join(', ')}`)"""
    )
