"""The operator picks another unit in the dashboard without restarting the server:
the verified state does not carry over, a bad or silent unit changes nothing, and
the picker fits a phone. A server of its own (the switch changes its unit)."""

from __future__ import annotations

import pytest
from playwright.sync_api import expect

from device.emulator import start_emulator
from tests.live_server import serve

from .conftest import PHONE, fill_launch, open_page, shot

TIMEOUT = {"timeout": 15_000}


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    # mDNS off: what the page lists must not depend on this machine's network
    with serve(tmp_path_factory.mktemp("switch") / "ocs.sqlite3", mdns_s=0) as url:
        yield url


@pytest.fixture(scope="module")
def other_unit():
    with start_emulator("host", "tcp") as emu:
        yield emu.url


def push_and_verify(page):
    fill_launch(page, name="battery B")
    page.click("#compute-pitch")
    page.click("#push")
    expect(page.locator("#push-confirm")).to_be_visible(**TIMEOUT)
    page.click("#push-confirm")
    expect(page.locator("#device-message")).to_contain_text("committed", **TIMEOUT)
    page.click("#verify")
    expect(page.locator("#unit-state")).to_contain_text("Verified", timeout=30_000)


def choose_other(page, url):
    page.select_option("#unit-choice", "other")
    page.fill("#unit-url", url)
    page.click("#unit-switch")


def test_switching_the_unit_voids_the_verification_and_refuses_bad_ones(page, api, other_unit):
    push_and_verify(page)
    embedded = api.get("/device").json()["url"]
    page.click("#unit-picker summary")
    expect(page.locator("#unit-found")).to_contain_text("mDNS not searched", **TIMEOUT)
    expect(page.locator("#unit-choice option").first).to_contain_text("(in use)")

    choose_other(page, "")  # empty: named, nothing sent
    expect(page.locator("#device-message")).to_contain_text("URL: required")
    choose_other(page, "http://192.168.4.1")  # not a unit URL: the server says why
    page.click("#unit-switch-confirm")
    expect(page.locator("#device-message")).to_contain_text("url", **TIMEOUT)
    expect(page.locator("#device-message")).to_have_class("status failed")
    choose_other(page, "socket://127.0.0.1:1")  # nobody there: kept the unit, and verified
    page.click("#unit-switch-confirm")
    expect(page.locator("#device-message")).to_contain_text("cannot open", **TIMEOUT)
    expect(page.locator("#unit-state")).to_contain_text("Verified", **TIMEOUT)
    assert api.get("/device").json()["url"] == embedded

    choose_other(page, other_unit)
    expect(page.locator("#unit-confirm-text")).to_contain_text("void")
    page.click("#unit-switch-cancel")
    expect(page.locator("#device-message")).to_contain_text("switch cancelled")
    assert api.get("/device").json()["url"] == embedded
    page.click("#unit-switch")
    page.click("#unit-switch-confirm")
    expect(page.locator("#d-status")).to_have_text(f"connected at {other_unit}", **TIMEOUT)
    expect(page.locator("#unit-state")).to_contain_text("the server switched to unit", **TIMEOUT)
    expect(page.locator("#config-state")).to_have_text("void")
    expect(page.locator("#chip-device")).to_have_text("device connected")
    shot(page, "dashboard-unit-switched")

    page.reload()  # the server keeps the switch; the page shows it again
    expect(page.locator("#d-status")).to_have_text(f"connected at {other_unit}", **TIMEOUT)
    expect(page.locator("#unit-state")).to_contain_text("Not verified", **TIMEOUT)

    page.click("#unit-picker summary")
    expect(page.locator("#unit-choice option", has_text="in use")).to_contain_text(
        other_unit, **TIMEOUT
    )
    page.select_option("#unit-choice", "")  # back to an embedded emulator: a new one
    page.click("#unit-switch")
    page.click("#unit-switch-confirm")
    expect(page.locator("#chip-device")).to_have_text("device (emulated) connected", **TIMEOUT)
    now = api.get("/device").json()
    assert now["emulated"] and now["url"] not in (embedded, other_unit) and not now["verified"]


def test_the_unit_picker_fits_a_phone(browser, server):
    context, page = open_page(browser, server, viewport=PHONE)
    try:
        expect(page.locator("#chip-device")).to_contain_text("connected", **TIMEOUT)
        closed = page.evaluate("document.documentElement.scrollWidth")
        page.click("#unit-picker summary")
        expect(page.locator("#unit-found")).to_contain_text("found", **TIMEOUT)
        page.select_option("#unit-choice", "other")
        expect(page.locator("#unit-url")).to_be_visible()
        # (The page's own sideways scroll at 390 px is tested elsewhere; the picker adds none.)
        assert page.evaluate("document.documentElement.scrollWidth") <= closed
        card = page.locator("#device").bounding_box()
        for part in ("#unit-picker summary", "#unit-choice", "#unit-url", "#unit-switch"):
            box = page.locator(part).bounding_box()
            assert box["x"] + box["width"] <= card["x"] + card["width"] + 0.5, part
            assert box["height"] >= 32, part  # a finger's target
        shot(page, "dashboard-unit-picker-phone")
    finally:
        context.close()
