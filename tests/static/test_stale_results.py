"""Nothing green outlives what it says: once a verification no longer describes what
the unit holds (an input the unit flies edited, a server restart that found the unit
without its set, a unit that stopped answering), the page shows no green "verified"
anywhere; the old result is history, struck through with its time and the reason."""

from __future__ import annotations

import os
import signal

import pytest
from playwright.sync_api import expect

from device.emulator import start_emulator
from tests.live_server import free_port, serve

from .conftest import DESKTOP, PHONE, PITCH_11KM, fill_launch, open_page

SIZES = [pytest.param(PHONE, id="phone"), pytest.param(DESKTOP, id="desktop")]


def push_and_verify(page) -> None:
    fill_launch(page, name="battery A")
    page.click("#compute-pitch")
    expect(page.locator("#pitch")).to_have_value(PITCH_11KM)
    expect(page.locator("#form-status")).to_contain_text("computed and saved")
    page.click("#push")
    expect(page.locator("#push-preview")).to_be_visible(timeout=15_000)
    page.click("#push-confirm")
    expect(page.locator("#device-message")).to_contain_text("committed", timeout=15_000)
    expect(page.locator("#readback")).to_be_visible()
    expect(page.locator("#d-holds")).to_contain_text("configuration #")
    page.click("#verify")
    message = page.locator("#device-message")
    expect(message).to_contain_text("verified: largest deviation", timeout=30_000)
    expect(message).to_have_class("status verified")
    expect(page.locator("#unit-state")).to_contain_text("Verified")


def expect_nothing_green(page, reason: str) -> None:
    """No green verified left: the unit's state, the configuration's badge and the
    device message say what is true now; the read-back is gone."""
    expect(page.locator("#unit-state")).to_contain_text(reason, timeout=15_000)
    message = page.locator("#device-message")
    expect(message).to_have_class("status history")
    expect(message.locator("s")).to_contain_text("verified at")
    expect(message).to_contain_text("— no longer true: ")
    expect(message).to_contain_text(reason)
    expect(page.locator("#readback")).to_be_hidden()
    expect(page.locator(".verified:visible")).to_have_count(0)
    expect(page.locator("#record-link")).to_be_hidden()


def expect_the_history_kept(page, reason: str) -> None:
    """Reloaded, the page shows the lost verification again from the server's record."""
    page.reload()
    message = page.locator("#device-message")
    expect(message.locator("s")).to_contain_text("verified at", timeout=15_000)
    expect(message.locator("s")).to_contain_text("configuration #")
    expect(message).to_contain_text("— no longer true since ")
    expect(message).to_contain_text(reason)
    expect(message).to_have_class("status history")
    expect(page.locator(".verified:visible")).to_have_count(0)


@pytest.mark.parametrize("viewport", SIZES)
def test_an_edit_of_what_the_unit_flies_retires_the_green_result(browser, tmp_path, viewport):
    with serve(tmp_path / "db.sqlite3") as url:
        context, page = open_page(browser, url, viewport=viewport)
        push_and_verify(page)
        # The page's 2 s poll stops (it skips a hidden page): what retires the green is
        # the save itself, not the next poll (which left it up to 2 s).
        page.evaluate("Object.defineProperty(document, 'hidden', {get: () => true})")
        page.fill("#reference-wind", "9")  # the RM's input: the unit flies it
        page.click("#save-config")
        expect_nothing_green(page, "was edited after its push")
        # what the unit holds is the revision pushed, not the form's
        expect(page.locator("#d-holds")).to_contain_text(", before its edit to revision")
        expect_the_history_kept(page, "was edited after its push")
        context.close()


@pytest.mark.parametrize("viewport", SIZES)
def test_a_server_restart_that_finds_the_unit_without_its_set(browser, tmp_path, viewport):
    db, port = tmp_path / "db.sqlite3", free_port()
    with serve(db, port=port) as url:  # (its own emulator: it stops with the server)
        context, page = open_page(browser, url, viewport=viewport)
        push_and_verify(page)
    expect(page.locator("#chip-api")).to_have_text("server unreachable", timeout=15_000)
    with serve(db, port=port):  # a new emulator: it holds no set
        expect(page.locator("#chip-api")).to_have_text("API ok", timeout=15_000)
        expect_nothing_green(page, "the unit reported no active set")
        expect(page.locator("#d-holds")).to_have_text("nothing: the unit has no active set")
        # the saved list says why beside its "void" badge
        expect(page.locator("#configs li", has_text="battery A")).to_contain_text(
            "void: the unit reported no active set"
        )
        expect_the_history_kept(page, "the unit reported no active set")
        context.close()


@pytest.mark.parametrize("viewport", SIZES)
def test_a_silent_unit_retires_the_green_result(browser, tmp_path, viewport):
    with (
        start_emulator("host", "tcp") as unit,
        serve(tmp_path / "db.sqlite3", device_url=unit.url) as url,
    ):
        context, page = open_page(browser, url, viewport=viewport)
        push_and_verify(page)
        os.kill(unit.process.pid, signal.SIGSTOP)
        try:
            expect_nothing_green(page, "the unit does not answer")
        finally:
            os.kill(unit.process.pid, signal.SIGCONT)
        context.close()


def test_a_self_tests_push_back_keeps_the_verification(browser, tmp_path):
    """The self-test writes its calibration set, then pushes the verified one back bit
    for bit: still verified, and the page does not strike the verification out."""
    with serve(tmp_path / "db.sqlite3") as url:
        context, page = open_page(browser, url, viewport=PHONE)
        push_and_verify(page)
        page.click("#self-test")  # it writes the unit's set: asked twice
        message = page.locator("#device-message")
        expect(message).to_contain_text("it writes its calibration set to the unit")
        expect(page.locator("#self-test")).to_have_attribute("data-tap", "ready")
        page.click("#self-test")
        expect(message).to_contain_text("self-test passed", timeout=30_000)
        expect(page.locator("#self-test")).to_be_enabled()  # (its refresh of the unit done)
        expect(message).not_to_contain_text("no longer true")
        expect(page.locator("#unit-state")).to_contain_text("Verified")
        # The checklist: verified before the push back, and says why that is still true.
        expect(page.locator("#step-verify .step-why")).to_contain_text(
            "; pushed back bit-identical (the same CRC32) "
        )
        context.close()


def test_a_refused_push_of_another_form_leaves_no_old_read_back_under_it(browser, tmp_path):
    """After a verified push, New and Push with the form empty: the refusal is not
    written above the last push's read-back table (it would read as this attempt's);
    the unit's own line still says what it holds, verified."""
    with serve(tmp_path / "db.sqlite3") as url:
        context, page = open_page(browser, url, viewport=PHONE)
        push_and_verify(page)
        page.click("#new-config")
        page.click("#push")
        message = page.locator("#device-message")
        expect(message).to_contain_text("measured wind: required")
        expect(page.locator("#readback")).to_be_hidden()
        expect(page.locator("#unit-state")).to_contain_text("Verified")
        context.close()
