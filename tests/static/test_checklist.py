"""The launch checklist at the top of the page leads a first-time operator through the
launch in order — configure and save, push, verify, print the record — each step's
state the server's (done, stale with the reason, not yet), each a link to its panel."""

from __future__ import annotations

import re

import pytest
from playwright.sync_api import expect

from tests.live_server import serve

from .conftest import PHONE, fill_launch, open_page
from .test_field_problems import LAPTOP, TABLET


def expect_step(page, step: str, state: str, why: str | re.Pattern) -> None:
    item = page.locator(f"#step-{step}")
    expect(item).to_have_attribute("data-state", state, timeout=30_000)
    expect(item.locator(".step-why")).to_have_text(why)


def follow(page, step: str, panel: str, viewport) -> None:
    """The step's link brings its panel into view (one tap on a phone)."""
    page.click(f"#step-{step} a")
    page.wait_for_function(
        """([id, h]) => { const top = document.getElementById(id).getBoundingClientRect().top;
                          return top >= -2 && top < h / 2; }""",
        arg=[panel, viewport["height"]],
    )


@pytest.mark.parametrize(
    "viewport",
    [
        pytest.param(PHONE, id="phone"),
        pytest.param(TABLET, id="tablet"),
        pytest.param(LAPTOP, id="desktop"),
    ],
)
def test_the_checklist_leads_through_a_launch_and_says_what_went_stale(browser, server, viewport):
    errors: list[str] = []
    context, page = open_page(browser, server, viewport=viewport, errors=errors)
    try:
        page.click("#new-config")
        box = page.locator("#checklist").bounding_box()
        assert box and box["y"] < viewport["height"], "the checklist is at the top"
        # (New: whatever the unit holds, this is another launch's form; what the unit
        # holds, if anything, is named beside it)
        expect_step(
            page,
            "save",
            "todo",
            re.compile(
                r"^(nothing saved yet|a new configuration, not saved yet): fill in the form and "
                r"press Save"
            ),
        )
        expect_step(page, "push", "todo", "after the save")
        expect_step(page, "record", "todo", "after the verification")

        follow(page, "save", "launch", viewport)
        page.fill("#range", "11000")
        page.fill("#wind", "8")
        page.fill("#reference-wind", "10")
        page.click("#save-config")
        expect_step(page, "save", "done", re.compile(r"^#\d+ launch .*, revision \d+$"))
        revision = int(page.locator("#step-save .step-why").inner_text().rsplit(" ", 1)[1])
        expect_step(page, "push", "todo", f"revision {revision} is not on the unit")

        follow(page, "push", "device", viewport)
        page.click("#push")
        page.click("#push-confirm", timeout=15_000)
        expect_step(page, "push", "done", re.compile(rf"^revision {revision}, pushed "))
        expect_step(page, "verify", "todo", "pushed: verify what the unit holds")
        expect(page.locator("#config-label")).to_contain_text(
            f"(revision {revision}, the one on the unit)"
        )
        page.click("#verify")
        expect_step(page, "verify", "done", re.compile(r"^verified "))
        expect_step(page, "record", "ready", "open it, print it, sign it")
        href = page.get_attribute("#step-record a", "href")
        assert href == page.get_attribute("#record-link", "href")
        assert re.fullmatch(r"record\.html\?config=\d+", href)

        # The measured wind is not in the unit's block: it stays verified, and says so.
        follow(page, "save", "launch", viewport)
        page.fill("#wind", "9")
        page.locator("#wind").press("Tab")
        expect(page.locator("#wind-note")).to_contain_text(
            "not in the unit's block (CRC32 0x", timeout=15_000
        )
        expect(page.locator("#wind-note")).to_contain_text("the unit stays verified")
        revision += 1
        expect_step(page, "save", "done", re.compile(rf", revision {revision}$"))
        expect_step(
            page,
            "push",
            "done",
            re.compile(  # (not "revision N, pushed": it was not)
                rf"^revision {revision}: pushed as revision {revision - 1} .*, the edits since "
                "not in the unit's block$"
            ),
        )
        expect_step(page, "verify", "done", re.compile(r"^verified "))
        expect_step(page, "record", "ready", "open it, print it, sign it")
        sheet = context.new_page()  # the record: of this revision, naming the one pushed
        sheet.goto(f"{server}/{href}")
        expect(sheet.locator("#title")).to_contain_text(f"revision {revision}: verified")
        expect(sheet.locator("#subtitle")).to_contain_text(
            f"Pushed and verified as revision {revision - 1}; the edits since left the unit's "
            "block bit for bit as it was"
        )
        sheet.close()

        # An edit of the unit's block: the push is stale, with why; nothing green stays.
        page.fill("#range", "11500")
        expect_step(page, "save", "stale", re.compile(r"^the form differs from #\d+ as saved"))
        page.locator("#range").press("Tab")  # left: saved
        stale = (
            f"the unit holds the set pushed as revision {revision - 1}; edited since "
            f"to revision {revision + 1}: push it again"
        )
        expect_step(page, "push", "stale", stale)
        expect_step(page, "verify", "todo", "after the push")
        expect_step(page, "record", "todo", "after the verification")
        expect(page.locator("#config-label")).to_contain_text(
            f"(revision {revision + 1}: 1 edit since revision {revision}, the one on the unit)"
        )
    finally:
        context.close()
    assert not errors, errors


def test_a_page_opened_elsewhere_names_the_launch_the_unit_holds(browser, tmp_path):
    """A second phone (or a new browser) has no configuration of its own: the first
    step names the one on the unit, and its link leads to where it is loaded."""
    with serve(tmp_path / "db.sqlite3") as url:
        first, page = open_page(browser, url, viewport=PHONE)
        fill_launch(page, name="on the unit", wind="8")
        page.click("#push")
        page.click("#push-confirm", timeout=15_000)
        page.click("#verify", timeout=15_000)
        expect(page.locator("#unit-state")).to_contain_text("Verified", timeout=30_000)
        second, other = open_page(browser, url, viewport=PHONE)  # its own storage
        try:
            expect_step(
                other,
                "save",
                "todo",
                re.compile(
                    r"^the unit holds #\d+ on the unit \(verified\): load it from the saved "
                    r"configurations, or fill in the form for another launch$"
                ),
            )
            page.click("#new-config")  # the first phone starts another launch
            expect_step(
                page,
                "save",
                "todo",
                re.compile(
                    r"^a new configuration, not saved yet: fill in the form and press Save \(the "
                    r"unit holds #\d+ on the unit \(verified\): load it from the saved "
                    r"configurations to launch it\)$"
                ),
            )
            follow(other, "save", "saved", PHONE)
            other.locator("#configs li", has_text="on the unit").get_by_role(
                "button", name="load"
            ).click()
            expect_step(other, "verify", "done", re.compile(r"^verified "))
        finally:
            second.close()
            first.close()
