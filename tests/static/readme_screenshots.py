"""The README's three screenshots, taken from a real server in Debian's chromium:
`make screenshots` (or `python -m tests.static.readme_screenshots DIR`).

- laptop, light: a flight run and two earlier ones compared on the oscilloscope;
- phone, dark: the result and the live oscilloscope right under "Run flight";
- tablet, high contrast: the correction unit verified after a push.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import httpx
from playwright.sync_api import expect, sync_playwright

from tests.live_server import serve
from tests.static.conftest import CHROMIUM, FLAGS

WAIT = {"timeout": 30_000}


def _fly(api: httpx.Client, wind: float) -> None:
    body = {"range_m": 11_000, "wind_mps": wind, "reference_wind_mps": 10.0, "correction": True}
    run_id = api.post("/runs", json=body).json()["id"]
    deadline = time.monotonic() + 60
    while api.get(f"/runs/{run_id}").json()["status"] == "running":
        if time.monotonic() > deadline:
            raise TimeoutError(f"run {run_id} still running after 60 s")
        time.sleep(0.05)


def _page(browser, url, size, theme):
    context = browser.new_context(viewport=dict(zip(("width", "height"), size)))
    page = context.new_page()
    page.goto(url + "/")
    page.select_option("#theme", theme)
    expect(page.locator("#chip-device")).to_contain_text("connected", **WAIT)
    return context, page


def _run(page, name: str) -> None:
    page.fill("#config-name", name)
    for field, value in (("#range", "11000"), ("#wind", "16"), ("#reference-wind", "10")):
        page.fill(field, value)  # (a new configuration starts without them)
    page.click("#run")
    expect(page.locator("#scope-status")).to_contain_text("landed at", **WAIT)


def take(out: Path, browser=None) -> list[Path]:
    """The three screenshots into `out`; in `browser` if given (the tests' own), else in
    a chromium started here."""
    if browser is None:
        with sync_playwright() as p:
            own = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
            try:
                return take(out, own)
            finally:
                own.close()
    out.mkdir(parents=True, exist_ok=True)
    shots = []
    with tempfile.TemporaryDirectory() as tmp, serve(Path(tmp) / "ocs.sqlite3") as url:
        with httpx.Client(base_url=url + "/api/v1", timeout=30) as api:
            for wind in (4.0, 22.0):
                _fly(api, wind)
        context, page = _page(browser, url, (1440, 900), "light")
        _run(page, "battery A, pad 2")
        for run_id in (1, 2):
            page.get_by_role(
                "button", name=f"compare run {run_id} with the oscilloscope's run"
            ).click()
        expect(page.locator("#compared li")).to_have_count(2, **WAIT)
        page.evaluate("window.scrollTo(0, 0)")
        shots.append(out / "laptop-light.png")
        page.screenshot(path=str(shots[-1]))
        context.close()

        context, page = _page(browser, url, (390, 844), "dark")
        _run(page, "battery B")
        # From the Run button down: the result, then the oscilloscope.
        page.evaluate("document.querySelector('#run').scrollIntoView()")
        shots.append(out / "phone-dark.png")
        page.screenshot(path=str(shots[-1]))
        context.close()

        context, page = _page(browser, url, (820, 1180), "contrast")
        page.fill("#config-name", "battery C")
        for field, value in (("#range", "11000"), ("#wind", "16"), ("#reference-wind", "10")):
            page.fill(field, value)
        page.click("#push")
        expect(page.locator("#push-preview")).to_be_visible(**WAIT)
        page.click("#push-confirm")
        expect(page.locator("#readback")).to_be_visible(**WAIT)
        page.click("#verify")
        expect(page.locator("#unit-state.verified")).to_be_visible(**WAIT)
        page.evaluate("document.querySelector('#device').scrollIntoView()")
        shots.append(out / "tablet-contrast.png")
        page.screenshot(path=str(shots[-1]))
        context.close()
    return shots


if __name__ == "__main__":
    for path in take(Path(sys.argv[1] if len(sys.argv) > 1 else "docs/screenshots")):
        print(path)
