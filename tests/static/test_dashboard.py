"""The dashboard in a real browser: Debian's chromium driven by Playwright.

Screenshots land in tests/artifacts/ (kept by CI as artefacts, ignored by git).
"""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
from playwright.sync_api import expect, sync_playwright

from tests.live_server import serve

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run"]  # fmt: skip
ARTIFACTS = Path(__file__).resolve().parents[1] / "artifacts"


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


@pytest.fixture
def page(browser, server):
    context = browser.new_context(viewport={"width": 1400, "height": 1500})
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.goto(server + "/")
    yield page
    context.close()
    assert not errors, f"JavaScript errors: {errors}"


def shot(page, name: str) -> None:
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / f"{name}.png"), full_page=True)


def canvas_has_ink(page, selector: str) -> bool:
    return page.eval_on_selector(
        selector,
        """c => { const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
                   let n = 0; for (let i = 3; i < d.length; i += 4) if (d[i]) n++;
                   return n > 500; }""",
    )


def test_compute_pitch_run_a_corrected_flight_and_push_it(page):
    expect(page.locator("#chip-api")).to_have_text("API ok")
    page.fill("#range", "11000")
    page.fill("#wind", "16")
    page.fill("#reference-wind", "10")
    page.click("#compute-pitch")
    expect(page.locator("#pitch")).to_have_value("0.530686")
    expect(page.locator("#pitch-info")).to_contain_text("low branch")

    page.check("#correction")
    page.click("#run")
    expect(page.locator("#scope-status")).to_contain_text("landed at", timeout=30_000)
    expect(page.locator("#r-range")).to_contain_text(" m")
    error_text = page.locator("#r-error").inner_text()
    assert error_text.endswith(" m") and abs(float(error_text[:-2].replace(",", ""))) < 50
    assert canvas_has_ink(page, "#chart-distance canvas")
    assert canvas_has_ink(page, "#chart-delta canvas")
    expect(page.locator("#runs tbody tr")).to_have_count(1)
    expect(page.locator("#runs tbody tr td").nth(7)).not_to_have_text("—")  # error vs target
    shot(page, "dashboard-after-run")

    page.click("#push")
    expect(page.locator("#push-status")).to_contain_text("verified", timeout=15_000)
    expect(page.locator("#readback tbody tr")).to_have_count(11)
    expect(page.locator("#readback tbody tr", has_text="target_range_m")).to_contain_text("11000")
    expect(page.locator("#d-crc")).to_have_text(
        page.locator("#push-status").inner_text().split()[-1]
    )
    shot(page, "dashboard-after-push")


def colour_pixels(png: bytes, rgb: tuple[int, int, int], tolerance: int = 40) -> int:
    image = matplotlib.image.imread(io.BytesIO(png), format="png")[..., :3] * 255
    return int(np.sum(np.all(np.abs(image - np.array(rgb)) < tolerance, axis=-1)))


def test_the_scene_shows_the_run_in_the_dashboard(page):
    frame = page.frame_locator("#scene-frame")
    frame.locator("canvas").first.wait_for(timeout=30_000)
    page.fill("#pitch", "0.785")
    page.fill("#wind", "22")
    page.click("#run")
    expect(page.locator("#scope-status")).to_contain_text("landed at", timeout=30_000)
    page.wait_for_timeout(3_000)  # the scene plays the flight at 10x real time too
    png = page.locator("#scene-frame").screenshot()
    (ARTIFACTS / "dashboard-scene.png").write_bytes(png)
    assert colour_pixels(png, (214, 40, 57)) > 200, "the rocket's path (red) is not drawn"
    assert colour_pixels(png, (31, 95, 191)) > 50, "the reference path (blue) is not drawn"


def test_verify_and_table2(page):
    page.click("#verify")
    expect(page.locator("#verify-status")).to_contain_text("matches the model", timeout=30_000)
    page.click("#compute-table2")
    page.wait_for_selector("#chart-table2 canvas", timeout=30_000)
    page.wait_for_timeout(300)
    assert canvas_has_ink(page, "#chart-table2 canvas")
    shot(page, "dashboard-table2")


def test_api_errors_are_shown(page):
    page.fill("#pitch", "")
    page.fill("#range", "40000")
    page.click("#compute-pitch")
    expect(page.locator("#error")).to_be_visible()
    expect(page.locator("#error")).to_contain_text("beyond reach")
    page.fill("#range", "11000")
    page.fill("#wind", "45")
    page.click("#run")
    expect(page.locator("#error")).to_contain_text(
        "wind_mps: input should be less than or equal to 30"
    )
    shot(page, "dashboard-error")


def test_saved_configuration_round_trip(page):
    page.fill("#range", "9500")
    page.fill("#wind", "5")
    page.fill("#config-name", "battery B")
    page.click("#save-config")
    expect(page.locator("#configs li")).to_contain_text(["battery B: target 9,500 m, wind 5 m/s"])
    page.fill("#range", "1")
    page.locator("#configs li", has_text="battery B").get_by_role("button", name="load").click()
    expect(page.locator("#range")).to_have_value("9500")


def test_monte_carlo_panel(page):
    page.fill("#mc-flights", "600")
    page.fill("#mc-sigma", "4")
    page.click("#mc-start")
    expect(page.locator("#mc-status")).to_contain_text("finished", timeout=60_000)
    expect(page.locator("#mc-stats tbody tr")).to_have_count(2)
    page.wait_for_selector("#chart-mc canvas")
    page.wait_for_timeout(300)
    assert canvas_has_ink(page, "#chart-mc canvas")
    assert page.locator("#mc-progress").evaluate("p => p.value") == 1
    page.locator("#montecarlo").screenshot(path=str(ARTIFACTS / "dashboard-montecarlo.png"))


def test_a_hardware_in_the_loop_run_from_the_dashboard(page):
    page.fill("#pitch", "0.785")
    page.fill("#wind", "22")
    page.check("#correction")
    page.check("#hil")
    page.click("#run")
    expect(page.locator("#scope-status")).to_contain_text("landed at", timeout=60_000)
    expect(page.locator("#runs tbody tr").first).to_contain_text("(HIL)")
    assert canvas_has_ink(page, "#chart-distance canvas")
