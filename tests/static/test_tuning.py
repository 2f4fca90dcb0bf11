"""Tuning the loop in the dashboard: prepare a launch, push and verify it, tune
its loop, read the result and the map, use the gains (the unit stays verified: k and T
are not in its block), at desktop and phone sizes — then do it wrong: empty fields, a reload, an
edit that makes the result stale, a cancel."""

from __future__ import annotations

import re
import time
from urllib.parse import urlparse

import pytest
from playwright.sync_api import expect

from .conftest import DESKTOP, PHONE, fill_launch, open_page, serious_violations, shot

TIMEOUT = {"timeout": 120_000}


def push_and_verify(page) -> None:
    page.click("#compute-pitch")
    expect(page.locator("#pitch")).not_to_have_value("", timeout=15_000)
    page.click("#push")
    page.click("#push-confirm")
    expect(page.locator("#device-message")).to_contain_text("committed", timeout=15_000)
    page.click("#verify")
    expect(page.locator("#config-state")).to_have_text("verified", timeout=30_000)


def refreshes_of(config_id: int, n: int):
    """A response predicate true at the end of the page's n-th refresh of the
    configuration: GET /configs/{id} (the form shows it), then GET /configs."""
    seen = {"config": 0, "done": 0}

    def done(response) -> bool:
        path = urlparse(response.url).path if response.request.method == "GET" else ""
        if path == f"/api/v1/configs/{config_id}":
            seen["config"] += 1
        elif path == "/api/v1/configs" and seen["config"] > seen["done"]:
            seen["done"] += 1
        return seen["done"] >= n

    return done


def tune(page, api, flights: str = "200") -> dict:
    """A tuning started in the page, followed to its end there (not an earlier one's)."""
    before = {s["id"] for s in api.get("/tuning").json()}
    page.fill("#tune-flights", flights)
    page.click("#tune-start")
    deadline = time.monotonic() + 30  # (the page saves the configuration, then starts it)
    while not (new := [s for s in api.get("/tuning").json() if s["id"] not in before]):
        assert time.monotonic() < deadline, "no tuning started"
        time.sleep(0.2)
    assert len(new) == 1, new
    expect(page.locator("#tune-status")).to_contain_text(
        f"tuning {new[0]['id']}: finished", **TIMEOUT
    )
    return api.get(f"/tuning/{new[0]['id']}").json()


@pytest.mark.parametrize("viewport", [DESKTOP, PHONE], ids=["desktop", "phone"])
def test_tune_read_the_map_and_use_the_gains(browser, server, api, viewport):
    context, page = open_page(browser, server, viewport=viewport)
    try:
        expect(page.locator("#chip-device")).to_contain_text("connected", timeout=20_000)
        fill_launch(page, name=f"tuned {viewport['width']}")
        push_and_verify(page)
        study = tune(page, api)
        config_id = int(re.search(r"#(\d+)", page.locator("#config-label").inner_text())[1])
        assert study["config_id"] == config_id and study["status"] == "finished"
        result = study["result"]
        rows = page.locator("#tune-result tbody tr")
        expect(rows).to_have_count(3)
        expect(rows.nth(0)).to_contain_text("starting")
        expect(rows.nth(1)).to_contain_text(f"{result['best']['objective_m']:,.1f}")
        expect(rows.nth(2)).to_contain_text(f"{result['uncorrected_objective_m']:,.1f}")
        expect(page.locator("#tune-launch")).to_contain_text("200 cases (seed 0)")
        # The map: one row a k, one number a T, the tuned loop's cell outlined.
        expect(page.locator("#tune-map tbody tr")).to_have_count(len(result["map_gains_rad_per_m"]))
        first = page.locator("#tune-map tbody tr").first.locator("td")
        expect(first).to_have_count(len(result["map_time_constants_s"]))
        expect(first.first).to_have_text(f"{result['map_objective_m'][0][0]:,.1f}")
        expect(page.locator("#tune-map td.best")).to_have_count(1)
        if viewport is PHONE:
            width = page.evaluate("document.documentElement.scrollWidth")
            assert width <= PHONE["width"], f"the page scrolls sideways: {width} px"
        shot(page, f"dashboard-tuning-{viewport['width']}")

        expect(page.locator("#tune-apply")).to_be_enabled()
        page.click("#tune-apply")
        loop = result["tuned_loop"]
        expect(page.locator("#tune-apply-status")).to_contain_text("now flies k")
        # k and T are the rocket's loop, not in the unit's block: the unit still holds
        # exactly its set, so it stays verified (and says so).
        expect(page.locator("#tune-apply-status")).to_contain_text(": verified")
        expect(page.locator("#config-state")).to_have_text("verified")
        assert float(page.input_value("#loop-gain")) == loop["gain_rad_per_m"]
        assert float(page.input_value("#loop-time-constant")) == loop["time_constant_s"]
        assert api.get(f"/configs/{config_id}").json()["derived"]["loop"] == loop
        expect(page.locator("#tune-apply")).to_be_disabled()
        # The page's own refreshes of the configuration keep the reminder: two of them
        # seen through (each one's configuration shown, then the list asked for).
        with page.expect_response(refreshes_of(config_id, 2), timeout=30_000):
            pass
        status = page.locator("#tune-apply-status").inner_text()
        assert "now flies k" in status and status.endswith(": verified"), status

        page.reload()  # the tuning is shown again, already applied
        expect(page.locator("#tune-status")).to_contain_text("finished", timeout=15_000)
        expect(page.locator("#tune-apply-status")).to_contain_text("flies these gains")
        expect(page.locator("#tune-apply")).to_be_disabled()
    finally:
        context.close()


def test_empty_fields_an_edit_since_and_a_cancel(page, api):
    expect(page.locator("#chip-device")).to_contain_text("connected", timeout=20_000)
    fill_launch(page, name="tuned then edited")
    page.click("#save-config")  # (a click frees every button it held: not this one)
    expect(page.locator("#form-status")).to_contain_text("saved as")
    expect(page.locator("#tune-apply")).to_be_disabled()  # no tuning yet: nothing to use
    page.fill("#tune-flights", "")
    page.click("#tune-start")
    expect(page.locator("#tune-status")).to_contain_text("cases")
    tune(page, api)
    expect(page.locator("#tune-apply")).to_be_enabled()
    page.fill("#wind", "18")  # the launch changes: the result is for another one
    page.click("#save-config")
    expect(page.locator("#tune-apply-status")).to_contain_text("stale", timeout=15_000)
    expect(page.locator("#tune-apply")).to_be_disabled()
    # Another configuration: the result is not applied to it either.
    fill_launch(page, name="another")
    page.click("#save-config")
    expect(page.locator("#tune-apply-status")).to_contain_text("not the one above", timeout=15_000)
    # Too big for this server: said in one line, with the most it takes.
    page.fill("#tune-flights", "20000")
    page.click("#tune-start")
    expect(page.locator("#tune-status")).to_contain_text(
        "cases: at most 16,393 for 60 candidates", timeout=15_000
    )
    expect(page.locator("#tune-flights")).to_have_attribute("aria-invalid", "true")
    # A big tuning, cancelled: said so, no result shown.
    page.fill("#tune-flights", "10000")
    page.click("#tune-start")
    expect(page.locator("#tune-status")).to_contain_text("% of its budget", timeout=30_000)
    expect(page.locator("#tune-cancel")).to_be_enabled()
    page.click("#tune-cancel")
    expect(page.locator("#tune-status")).to_contain_text("cancelled", **TIMEOUT)
    expect(page.locator("#tune-result")).to_be_hidden()
    assert not serious_violations(page)
