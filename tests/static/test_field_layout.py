"""The dashboard in the field: phone, tablet and laptop sizes without sideways
scrolling or small tap targets, night and sun themes, an accessibility scan
(axe-core, vendored in tests/static/vendor) in each, and deletes that ask first."""

from __future__ import annotations

import re

import pytest
from playwright.sync_api import expect

from .conftest import serious_violations, shot, type_launch

SIZES = {
    "small phone": (360, 740),
    "phone": (390, 844),
    "tablet": (820, 1180),
    "laptop": (1440, 900),
}
TIMEOUT = {"timeout": 20_000}


def open_at(browser, server, size, **context):
    width, height = SIZES[size]
    ctx = browser.new_context(viewport={"width": width, "height": height}, **context)
    page = ctx.new_page()
    page.goto(server + "/")
    expect(page.locator("#chip-api")).to_have_text("API ok", **TIMEOUT)
    return ctx, page


def fly_and_preview(page):
    type_launch(page)
    page.click("#run")
    expect(page.locator("#scope-status")).to_contain_text("landed at", **TIMEOUT)
    page.click("#push")
    expect(page.locator("#push-preview")).to_be_visible(**TIMEOUT)
    page.click("#unit-picker summary")
    expect(page.locator("#unit-found")).to_contain_text("found", **TIMEOUT)


def small_targets(page) -> list[str]:
    """Visible controls less than 44 x 44 px (a checkbox counts by its label; a chart
    legend's row toggles its series, so it is one)."""
    return page.evaluate(
        """() => [...document.querySelectorAll(
              'main button, main select, main a, main summary, main input, header select, ' +
              'header a, header button, main .u-legend tr.u-series')]
            .map(e => e.type === 'checkbox' ? e.closest('label') : e)
            .filter(e => { const r = e.getBoundingClientRect();
                           return r.width > 0 && r.height > 0 &&
                                  (r.height < 43.5 || r.width < 43.5); })
            .map(e => { const r = e.getBoundingClientRect();
                        return `${e.tagName}#${e.id} ${Math.round(r.width)}x` +
                               `${Math.round(r.height)} ${e.textContent.trim().slice(0, 20)}`; })"""
    )


LOOKS = [("small phone", "light"), ("phone", "dark"), ("tablet", "contrast"), ("laptop", "light")]


@pytest.mark.parametrize(("size", "theme"), LOOKS)
def test_no_sideways_scroll_big_targets_and_no_serious_accessibility_problem(
    browser, server, size, theme
):
    ctx, page = open_at(browser, server, size)
    try:
        page.select_option("#theme", theme)
        fly_and_preview(page)
        width = page.evaluate("document.documentElement.scrollWidth")
        assert width <= SIZES[size][0], f"the page scrolls sideways: {width} px"
        assert not small_targets(page)
        assert not serious_violations(page)
        # Reading the preview from its top, Write is in reach (it was screens below).
        page.locator("#preview-summary").evaluate("e => e.scrollIntoView({block: 'start'})")
        confirm = page.locator("#push-confirm").bounding_box()
        assert confirm["y"] >= 0 and confirm["y"] + confirm["height"] <= SIZES[size][1], confirm
        if size.endswith("phone"):  # the result and the live oscilloscope right under Run
            run = page.locator("#run").bounding_box()
            result = page.locator("#result").bounding_box()
            scope = page.locator("#scope").bounding_box()
            saved = page.locator("#saved").bounding_box()
            assert run["y"] < result["y"] < scope["y"] < saved["y"]
        shot(page, f"field-{size.replace(' ', '-')}-{theme}")
    finally:
        ctx.close()


def test_the_dark_theme_follows_the_browser_and_the_choice_is_remembered(browser, server):
    ctx, page = open_at(browser, server, "laptop", color_scheme="dark")
    try:
        assert page.evaluate("document.documentElement.dataset.theme") == "dark"
        background = page.evaluate("getComputedStyle(document.body).backgroundColor")
        assert background == "rgb(15, 20, 32)"  # --bg of the dark theme
        page.select_option("#theme", "contrast")  # for the sun, over the browser's dark
        page.reload()
        expect(page.locator("#theme")).to_have_value("contrast")
        assert page.evaluate("document.documentElement.dataset.theme") == "contrast"
        assert (
            page.evaluate("getComputedStyle(document.body).backgroundColor") == "rgb(255, 255, 255)"
        )
        page.select_option("#theme", "auto")
        assert page.evaluate("document.documentElement.dataset.theme") == "dark"
    finally:
        ctx.close()


def test_a_delete_asks_first(page, api):
    page.fill("#config-name", "to be deleted")
    type_launch(page)
    page.click("#save-config")
    # The Save's own answer first (the name field's blur saved it once already: the
    # row can show before the button's save has answered, and its answer is the
    # status line's newest message).
    expect(page.locator("#form-status")).to_contain_text("(draft)", **TIMEOUT)
    row = page.locator("#configs li", has_text="to be deleted")
    expect(row).to_be_visible(**TIMEOUT)
    row.get_by_role("button", name="delete configuration to be deleted").dblclick()  # one tap
    expect(row.locator("button", has_text="delete? tap again")).to_be_visible()
    expect(page.locator("#form-status")).to_contain_text("again to delete")
    assert any(c["name"] == "to be deleted" for c in api.get("/configs").json())
    second = row.locator("button", has_text="delete? tap again")
    # a second tap, not a double click (that is one tap): once the page takes it as one
    expect(second).to_have_attribute("data-tap", "ready")
    second.click()
    expect(row).to_have_count(0, **TIMEOUT)
    assert not any(c["name"] == "to be deleted" for c in api.get("/configs").json())


def test_connect_a_phone_says_how_on_loopback(page):
    page.click("#connect-open")
    dialog = page.locator("#connect")
    expect(dialog).to_be_visible()
    expect(page.locator("#connect-note")).to_contain_text("--host 0.0.0.0")
    expect(page.locator("#connect-links li")).to_have_count(0)
    page.click("#connect-close")
    expect(dialog).to_be_hidden()


def test_connect_a_phone_shows_each_link_and_its_qr_code(browser, tmp_path):
    """Bound to the network: the dialog lists the dashboard's link at each address
    with the server's QR code of it; a token set by the user is left out, and the
    dialog says so."""
    from tests.live_server import serve

    token = "a-field-token-set-by-the-user-42"
    with serve(tmp_path / "lan.sqlite3", host="0.0.0.0", token=token, mdns_s=0) as url:
        ctx = browser.new_context(viewport={"width": 390, "height": 844})
        page = ctx.new_page()
        try:
            page.goto(f"{url}/?token={token}")  # as the printed link does: then a cookie
            expect(page.locator("#chip-api")).to_have_text("API ok", **TIMEOUT)
            page.click("#connect-open")
            expect(page.locator("#connect-note")).to_contain_text("OCS_TOKEN is not shown")
            first = page.locator("#connect-links li").first
            expect(first.locator("a")).to_contain_text(":")
            assert token not in page.locator("#connect-links").inner_text()
            img = first.locator("img")
            expect(img).to_be_visible()
            page.wait_for_function(
                "() => document.querySelector('#connect-links img').naturalWidth > 100"
            )
            width = page.evaluate("document.documentElement.scrollWidth")
            assert width <= 390, f"the dialog scrolls the page sideways: {width} px"
            shot(page, "dashboard-connect-phone")
        finally:
            ctx.close()


def test_the_oscilloscope_has_axes_before_data_and_reads_the_same_instant(page):
    from .conftest import expect_ink

    expect_ink(page, "#chart-distance canvas")  # axes and grid, no run yet
    expect(page.locator("#chart-distance .u-legend")).to_contain_text("--")
    type_launch(page)
    page.click("#run")
    expect(page.locator("#scope-status")).to_contain_text("landed at", **TIMEOUT)
    legend = page.locator("#chart-distance .u-legend")
    expect(legend).not_to_contain_text("--")  # the latest values, not placeholders
    page.mouse.move(5, 5)  # the cursor over, then off the chart: still the latest values
    box = page.locator("#chart-distance .u-over").bounding_box()
    page.mouse.move(box["x"] + 10, box["y"] + 10)
    page.mouse.move(5, 5)
    expect(legend).not_to_contain_text("--")
    expect(page.locator("#scope-delta")).to_contain_text("Δ at the rocket's impact")
    box = page.locator("#chart-distance .u-over").bounding_box()
    page.mouse.move(box["x"] + box["width"] * 0.3, box["y"] + box["height"] / 2)
    t_distance = page.locator("#chart-distance .u-legend .u-series").first.inner_text()
    t_delta = page.locator("#chart-delta .u-legend .u-series").first.inner_text()
    assert t_distance == t_delta and t_distance.split(":")[-1].strip() not in ("", "--")


def test_a_stored_run_can_be_plotted_again(page):
    type_launch(page)
    page.click("#run")
    expect(page.locator("#scope-status")).to_contain_text("landed at", **TIMEOUT)
    landed = page.locator("#scope-status").inner_text().split("landed at ")[1]
    page.reload()  # the oscilloscope is empty again
    expect(page.locator("#chart-distance .u-legend")).to_contain_text("--", **TIMEOUT)
    # The page has loaded its state (the device panel comes after the runs table): a
    # click now is not lost to the table being drawn again under the pointer.
    expect(page.locator("#chip-device")).to_contain_text("connected", **TIMEOUT)
    row = page.locator("#runs tbody tr").first
    row.get_by_role("button", name=re.compile(r"plot run \d+ on the oscilloscope")).click()
    expect(page.locator("#scope-status")).to_contain_text(
        f"(stored): landed at {landed}", **TIMEOUT
    )
    expect(page.locator("#chart-distance .u-legend")).not_to_contain_text("--")
    expect(page.locator("#scope-delta")).to_contain_text("Δ at the rocket's impact")


def test_a_browser_asking_for_more_contrast_gets_the_high_contrast_theme(browser, server):
    ctx, page = open_at(browser, server, "phone", color_scheme="dark", contrast="more")
    try:
        assert page.evaluate("document.documentElement.dataset.theme") == "contrast"
        page.select_option("#theme", "dark")  # the user's choice wins over the browser's
        assert page.evaluate("document.documentElement.dataset.theme") == "dark"
    finally:
        ctx.close()


CARD_GAPS = """() => [...document.querySelectorAll('main > .card')].map(card => {
  const shown = [...card.children].filter(e => e.getClientRects().length > 0);
  const bottom = Math.max(...shown.map(e => e.getBoundingClientRect().bottom));
  return [card.id, card.getBoundingClientRect().bottom - bottom]; })"""


@pytest.mark.parametrize("size", ["tablet", "laptop"])
def test_no_card_is_taller_than_what_it_holds_and_the_runs_table_fits(browser, server, size):
    """Beside the tall launch form the oscilloscope kept ~2,000 px empty (each card was
    stretched to its row); at 1440 px the runs table's actions were cut."""
    ctx, page = open_at(browser, server, size)
    try:
        type_launch(page)
        page.click("#run")
        expect(page.locator("#scope-status")).to_contain_text("landed at", **TIMEOUT)
        expect(page.locator("#runs tbody tr").first).to_be_visible()
        gaps = dict(page.evaluate(CARD_GAPS))
        assert all(gap < 40 for gap in gaps.values()), gaps  # (its padding and a margin)
        fits = page.evaluate(
            "() => { const s = document.querySelector('#runs').parentElement;"
            " return [s.scrollWidth, s.clientWidth]; }"
        )
        if size == "laptop":
            assert fits[0] <= fits[1] + 1, f"the runs table is cut: {fits}"
    finally:
        ctx.close()


EMPTY_CHARTS = """() => [...document.querySelectorAll('.chart')]
  .filter(c => !c.children.length && c.getBoundingClientRect().height > 1).map(c => c.id)"""


def test_a_chart_with_nothing_drawn_leaves_no_blank(browser, server):
    """Table 2 and a study's chart kept 220 px empty under their buttons on a phone
    before their first answer; drawn, the chart has its room."""
    ctx, page = open_at(browser, server, "phone")
    try:
        assert page.evaluate(EMPTY_CHARTS) == []
        page.click("#compute-table2")
        expect(page.locator("#table2-rows")).to_be_visible(**TIMEOUT)
        box = page.locator("#chart-table2").bounding_box()
        assert box and box["height"] >= 200, box
    finally:
        ctx.close()
