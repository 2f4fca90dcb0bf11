"""The dashboard when things go wrong in the field: no unit, the server gone and
back, a double click, a phone."""

from __future__ import annotations

import httpx
from playwright.sync_api import expect

from tests.live_server import free_port, serve

from .conftest import PHONE, PITCH_11KM, fill_launch, open_page, shot


def test_a_failed_push_is_shown_where_the_operator_looks(browser, tmp_path):
    with serve(tmp_path / "db.sqlite3", device_url="socket://127.0.0.1:1") as url:
        context, page = open_page(browser, url)
        expect(page.locator("#chip-device")).to_have_text("device absent")
        expect(page.locator("#unit-state")).to_contain_text("does not answer")
        fill_launch(page, name="no unit")
        page.click("#push")
        message = page.locator("#device-message")
        expect(message).to_contain_text("cannot open socket://127.0.0.1:1")
        expect(message).to_have_class("status failed")
        assert message.is_visible()
        expect(page.locator("#push")).to_be_enabled()  # not stuck in "pushing…"
        expect(page.locator("#push-preview")).to_be_hidden()
        context.close()


def test_the_server_stopping_mid_run_is_shown_and_the_page_recovers(browser, tmp_path):
    db, port = tmp_path / "db.sqlite3", free_port()
    with serve(db, port=port) as url:
        context, page = open_page(browser, url)
        fill_launch(page, name="outage", range_m="", pitch="0.785", wind="22")
        page.fill("#sample-period", "0,01")
        page.click("#run")
        expect(page.locator("#scope-status")).to_contain_text("t = ", timeout=15_000)
    # the server is gone while the run streams
    expect(page.locator("#scope-status")).to_contain_text("interrupted", timeout=15_000)
    expect(page.locator("#chip-api")).to_have_text("server unreachable", timeout=15_000)
    expect(page.locator("#offline")).to_be_visible()
    expect(page.locator("#run")).to_be_disabled()
    expect(page.locator("#form-status")).to_contain_text("interrupted")
    shot(page, "dashboard-server-unreachable")
    with serve(db, port=port):  # back, on the same database
        expect(page.locator("#chip-api")).to_have_text("API ok", timeout=15_000)
        expect(page.locator("#offline")).to_be_hidden()
        # the cut run is followed again: its flight is on the scope; then Run is free
        expect(page.locator("#form-status")).to_contain_text("landed at", timeout=30_000)
        expect(page.locator("#run")).to_be_enabled()
        page.reload()  # the configuration comes back from the server
        expect(page.locator("#config-name")).to_have_value("outage")
        expect(page.locator("#pitch")).to_have_value("0.785")
        expect(page.locator("#sample-period")).to_have_value("0.01")
        expect(page.locator("#runs tbody tr")).to_have_count(1)
        context.close()


def test_a_message_that_the_server_cannot_be_reached_goes_when_it_is_back(browser, tmp_path):
    db, port = tmp_path / "db.sqlite3", free_port()
    with serve(db, port=port) as url:
        context, page = open_page(browser, url)
        fill_launch(page, name="away", wind="8")
        page.click("#save-config")
        expect(page.locator("#config-state")).to_have_text("draft")
    page.fill("#wind", "9")
    page.locator("#wind").press("Tab")  # saved on leaving it: the server is gone
    status = page.locator("#form-status")
    expect(status).to_contain_text("the server cannot be reached", timeout=15_000)
    # Nothing the server cannot say now is shown as done.
    expect(page.locator("#step-push")).to_have_attribute("data-state", "unknown", timeout=15_000)
    expect(page.locator("#step-verify")).to_have_attribute("data-state", "unknown")
    with serve(db, port=port):
        expect(page.locator("#chip-api")).to_have_text("API ok", timeout=15_000)
        expect(status).to_contain_text("the server is back: the request made as it went away")
        expect(page.locator("#step-push")).to_have_attribute("data-state", "todo", timeout=15_000)
        context.close()


def test_a_double_click_starts_one_run(page, api):
    before = len(api.get("/runs").json())
    fill_launch(page, name="double", range_m="", pitch="0.7", wind="10")
    page.dblclick("#run")
    expect(page.locator("#scope-status")).to_contain_text("landed at", timeout=30_000)
    assert len(api.get("/runs").json()) == before + 1


def test_a_reload_during_a_run_reattaches_the_oscilloscope(page, api):
    fill_launch(page, name="reattach", range_m="", pitch="0.785", wind="16")
    page.check("#correction")
    page.check("#hil")
    page.click("#run")
    expect(page.locator("#scope-status")).to_contain_text("flying", timeout=15_000)
    page.reload()
    expect(page.locator("#scope-status")).to_contain_text("landed at", timeout=60_000)
    expect(page.locator("#form-status")).to_contain_text("landed at")


def test_the_whole_task_on_a_phone(browser, server):
    context, page = open_page(browser, server, viewport=PHONE)
    fill_launch(page, name="phone", range_m="11000")
    page.click("#compute-pitch")
    expect(page.locator("#pitch")).to_have_value(PITCH_11KM)
    page.click("#push")
    page.click("#push-confirm")
    expect(page.locator("#device-message")).to_contain_text("committed", timeout=15_000)
    page.click("#verify")
    expect(page.locator("#unit-state")).to_contain_text("Verified", timeout=30_000)
    expect(page.locator("#record-link")).to_be_visible()
    shot(page, "dashboard-phone-verified")
    context.close()
    with httpx.Client(base_url=server) as client:
        assert client.get("/api/v1/device").json()["verified"] is True


def test_a_study_cut_by_a_server_stop_is_shown_as_interrupted(browser, tmp_path):
    db, port = tmp_path / "db.sqlite3", free_port()
    with serve(db, port=port) as url:
        context, page = open_page(browser, url)
        fill_launch(page, name="long study")
        page.fill("#mc-flights", "400000")
        page.click("#mc-start")
        expect(page.locator("#mc-status")).to_contain_text("% of 400,000 cases", timeout=15_000)
    expect(page.locator("#chip-api")).to_have_text("server unreachable", timeout=15_000)
    with serve(db, port=port):
        expect(page.locator("#chip-api")).to_have_text("API ok", timeout=15_000)
        expect(page.locator("#mc-status")).to_contain_text("was interrupted", timeout=15_000)
        expect(page.locator("#mc-status")).to_contain_text("the server stopped")
        expect(page.locator("#mc-start")).to_be_enabled()
        page.reload()  # and after a reload too: the latest study, as it ended
        expect(page.locator("#mc-status")).to_contain_text("was interrupted", timeout=15_000)
        context.close()


def test_without_the_token_the_page_says_so_not_unreachable(browser, tmp_path):
    token = "field-token-0123456789"
    with serve(tmp_path / "db.sqlite3", host="0.0.0.0", token=token) as url:
        context, page = open_page(browser, url)
        expect(page.locator("#chip-api")).to_have_text("token needed")
        expect(page.locator("#offline")).to_contain_text("needs its token")
        expect(page.locator("#run")).to_be_disabled()
        page.goto(f"{url}/?token={token}")
        expect(page.locator("#chip-api")).to_have_text("API ok")
        expect(page.locator("#offline")).to_be_hidden()
        expect(page.locator("#run")).to_be_enabled()
        context.close()
