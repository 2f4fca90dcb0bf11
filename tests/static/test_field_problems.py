"""A mistake is shown where it is: the launch's own numbers start empty, a missing or
refused value marks its field (aria-invalid, the problem under it, the focus on it) in
the form's words, and a refused file leaves the form as it was."""

from __future__ import annotations

import re
import time

import pytest
from playwright.sync_api import expect

from app.resources import EXAMPLES_DIR as EXAMPLES
from app.schemas import ConfigIn
from sim.montecarlo import Dispersion

from .conftest import NO_SCENE, PHONE, fill_launch, open_page

TABLET = {"width": 820, "height": 1180}
LAPTOP = {"width": 1440, "height": 900}
SIZES = [
    pytest.param(PHONE, id="phone"),
    pytest.param(TABLET, id="tablet"),
    pytest.param(LAPTOP, id="desktop"),
]
# The example motor with one time out of order: the server refuses it, naming the line.
BROKEN_ENG = (EXAMPLES / "m122-shaped.eng").read_text().replace("0.60 24669", "0.10 1")


def marked(page) -> list[str]:
    return page.eval_on_selector_all("[aria-invalid=true]", "els => els.map(e => e.id)")


def focused(page) -> str:
    return page.evaluate("document.activeElement && document.activeElement.id")


def expect_marked(page, field: str, problem: str) -> None:
    """`field` alone is marked, its problem is under it and named by it, and it has
    the focus."""
    expect(page.locator(f"#{field}")).to_have_attribute("aria-invalid", "true")
    expect(page.locator(f"#{field}-problem")).to_contain_text(problem)
    assert marked(page) == [field]
    described = page.get_attribute(f"#{field}", "aria-describedby")
    assert f"{field}-problem" in described.split()
    # (the save on leaving the field may answer first: it marks without the focus)
    page.wait_for_function("id => document.activeElement.id === id", arg=field, timeout=10_000)


@pytest.mark.parametrize("viewport", SIZES)
def test_a_new_launch_starts_empty_and_each_mistake_is_marked_at_its_field(
    browser, server, viewport
):
    errors: list[str] = []
    context, page = open_page(browser, server, viewport=viewport, errors=errors)
    try:
        page.click("#new-config")
        for field in ("range", "pitch", "wind", "reference-wind"):
            expect(page.locator(f"#{field}")).to_have_value("")  # nobody typed them
        expect(page.locator("#reference-wind-info")).to_have_text(
            "empty: the RM flies the measured wind (not entered yet)"
        )
        page.click("#save-config")  # nothing typed: every required field is marked
        expect(page.locator("#form-status")).to_have_text(
            "target range or γ0: required (the range in m, or γ0 in rad); measured wind: required"
        )
        assert marked(page) == ["range", "wind"]
        expect(page.locator("#wind-problem")).to_have_text("required")
        page.wait_for_function("document.activeElement.id === 'range'")  # the first, on top

        page.fill("#wind", "8")  # typing clears its mark; the reference says what it flies
        assert marked(page) == ["range"]
        expect(page.locator("#reference-wind-info")).to_have_text(
            "empty: the RM flies the measured wind, 8 m/s"
        )
        page.click("#save-config")
        expect_marked(page, "range", "required")

        # The server's refusal, at the field, in the form's words (not "range_m").
        page.fill("#range", "50000")
        page.click("#save-config")
        expect_marked(page, "range", "50000 m is beyond reach in a 8 m/s wind")
        status = page.locator("#form-status")
        expect(status).to_contain_text("target range: 50000 m is beyond reach")
        assert "range_m" not in status.inner_text()
        box = page.locator("#range-problem").bounding_box()
        assert box and 0 <= box["y"] <= viewport["height"], "the problem is in view"

        page.fill("#range", "11000")
        page.click("#save-config")
        expect(status).to_have_text(re.compile(r"saved as #\d+ \(draft\)"))
        assert marked(page) == []
        expect(page.locator("#range-problem")).to_have_count(0)
    finally:
        context.close()
    assert not errors, errors


def saved_draft(page, name: str) -> None:
    """A new configuration of 11 km in an 8 m/s wind, saved."""
    fill_launch(page, name=name, wind="8", reference="")
    page.click("#save-config")
    expect(page.locator("#config-state")).to_have_text("draft")


def test_a_saved_value_refused_when_leaving_the_field_is_marked_without_the_focus(page):
    saved_draft(page, "refused on leaving")
    page.fill("#ground-pressure", "400")
    page.locator("#ground-pressure").press("Tab")  # left: saved, and refused
    expect(page.locator("#ground-pressure")).to_have_attribute("aria-invalid", "true")
    expect(page.locator("#form-status")).to_contain_text("ground pressure: ")
    assert focused(page) != "ground-pressure"  # the operator is on the next field


def test_a_refused_file_is_marked_and_leaves_the_form_as_it_was(page):
    fill_launch(page, name="refused file", wind="8", reference="")
    page.click("#compute-pitch")
    expect(page.locator("#form-status")).to_have_text("γ0 computed and saved")
    pitch = page.input_value("#pitch")
    info = page.locator("#pitch-info").inner_text()

    broken = {"name": "broken.eng", "mimeType": "text/plain", "buffer": BROKEN_ENG.encode()}
    page.set_input_files("#thrust-file", files=[broken])
    expect(page.locator("#thrust-file")).to_have_attribute("aria-invalid", "true")
    expect(page.locator("#thrust-file-problem")).to_contain_text("broken.eng: line 9: time 0.1 s")
    expect(page.locator("#form-status")).to_contain_text("thrust curve: broken.eng")
    assert "thrust_curve_file" not in page.locator("#form-status").inner_text()
    expect(page.locator("#pitch")).to_have_value(pitch)  # not emptied by a refused file
    expect(page.locator("#pitch-info")).to_have_text(info)
    expect(page.locator("#thrust-file-info")).to_have_text("none: the server's vehicle")

    png = b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 230  # a 58.9 KB image, renamed
    page.set_input_files(
        "#drag-file", files=[{"name": "photo.csv", "mimeType": "text/csv", "buffer": png}]
    )
    expect(page.locator("#drag-file-problem")).to_contain_text(
        "photo.csv is not a text file (an image or another binary file?)"
    )
    expect(page.locator("#pitch")).to_have_value(pitch)


def test_every_field_the_api_names_has_its_place_in_the_form(page):
    """One mapping from the API's field names to the form's: every input a
    configuration has is in it, each at an input of the form whose label reads its
    words; every input of the form is one of them; the studies' cases likewise."""
    fields = page.evaluate(
        """async () => { const f = await import('/js/fields.js');
            return { launch: f.LAUNCH, montecarlo: f.MONTECARLO, tuning: f.TUNING }; }"""
    )
    api_fields = set(ConfigIn.model_fields)
    assert set(fields["launch"]) == api_fields
    for name, (input_id, words) in fields["launch"].items():
        label = page.locator(f"label:has(#{input_id})")
        expect(label).to_have_count(1)
        assert words.lower() in " ".join(label.text_content().split()).lower(), (name, words)
        assert page.locator(f"#launch-form #{input_id}").count() == 1, name
    inputs = page.eval_on_selector_all(
        "#launch-form input[id], #launch-form select[id], #launch-form textarea[id]",
        "els => els.map(e => e.id)",
    )
    assert set(inputs) - {"hil"} == {input_id for input_id, _ in fields["launch"].values()}
    dispersion = {f"dispersion.{name}" for name in Dispersion.model_fields}
    for form in ("montecarlo", "tuning"):
        assert {k for k in fields[form] if k.startswith("dispersion.")} <= dispersion
        for input_id, words in fields[form].values():
            assert words.lower() in page.locator(f"label:has(#{input_id})").text_content().lower()


def test_a_field_that_takes_a_negative_value_offers_a_minus_key(page):
    """A phone's decimal keypad (iOS's) has no minus key: a field whose bound admits
    a value below zero (a tailwind, a cold site, the Dead Sea shore) asks for the
    text keyboard; the others keep the decimal keypad."""
    fields = page.evaluate("async () => (await import('/js/fields.js')).LAUNCH")
    published = page.evaluate("fetch('/openapi.json').then((r) => r.json())")
    schema = published["components"]["schemas"]["ConfigIn"]["properties"]
    signed = set()
    for name, (input_id, _) in fields.items():
        prop = schema.get(name, {})
        options = prop.get("anyOf", [prop])
        low = [
            o.get("minimum", o.get("exclusiveMinimum"))
            for o in options
            if o.get("type") == "number"
        ]
        if low:
            mode = page.get_attribute(f"#{input_id}", "inputmode")
            negative = any(v is None or v < 0 for v in low)
            assert (mode == "text") == negative, (name, mode, low)
            if negative:
                signed.add(input_id)
    assert {"wind", "reference-wind", "ground-temperature", "site-altitude"} <= signed


def test_a_number_that_rounds_to_zero_is_shown_without_a_sign(page):
    """The page's one formatter (labels, legends, axis ticks, the exports): -0.04 m is
    "0 m", not "-0 m"; a tick's decimals follow its step."""
    shown = page.evaluate(
        """async () => { const a = await import('/js/api.js');
            return [a.num(-0), a.num(-0.04), a.num(-0.06), a.m(-0.04), a.signedM(-0.04),
                    a.signedM(0.04), a.signedM(2.5), a.tickDigits(0.25), a.tickDigits(20),
                    a.num(-1e-17, a.tickDigits(0.5))]; }"""
    )
    assert shown == ["0", "0", "-0.1", "0 m", "0 m", "0 m", "+2.5 m", 2, 0, "0"]


@pytest.mark.parametrize("viewport", SIZES)
def test_the_read_back_fits_its_card_and_breaks_no_number(browser, server, viewport):
    """Where the unit's card is narrow (a phone, a tablet, a desktop's column) each
    read-back row is a stacked block, every cell named; nothing scrolls sideways and no
    value breaks inside; a long value shows 6 decimals, the exact one a tap away."""
    errors: list[str] = []
    context, page = open_page(browser, server, viewport=viewport, errors=errors)
    try:
        fill_launch(page, name=f"read-back {viewport['width']}", wind="8", reference="")
        page.click("#push")
        page.click("#push-confirm", timeout=15_000)
        expect(page.locator("#device-message")).to_contain_text("committed", timeout=15_000)
        readback = page.locator("#readback")
        assert page.evaluate(
            "() => { const s = document.querySelector('#readback').parentElement;"
            " return s.scrollWidth <= s.clientWidth + 1; }"
        ), "the read-back scrolls sideways"
        stacked = page.evaluate(
            "getComputedStyle(document.querySelector('#readback tbody tr')).display"
        )
        card = page.locator("#device").bounding_box()["width"]
        assert (stacked == "flex") == (card <= 40 * 16), (stacked, card)
        broken = page.eval_on_selector_all(  # (a text on more than one line)
            "#readback td.num, #readback td .num, #readback td summary",
            """els => els.filter(e => { const r = document.createRange(); r.selectNodeContents(e);
                       const tops = [...r.getClientRects()].map(q => Math.round(q.top));
                       return new Set(tops).size > 1; }).map(e => e.textContent)""",
        )
        assert broken == [], broken
        pitch = readback.locator("tbody tr", has_text="pitch_rad")
        summary = pitch.locator("details summary").first
        expect(summary).to_have_text(re.compile(r"^0\.\d{6} …$"))
        summary.click()
        expect(pitch.locator("details").first).to_contain_text(re.compile(r"exactly 0\.\d{10,}"))
    finally:
        context.close()
    assert not errors, errors


def load_dropping_edits(page, name: str) -> None:
    """Load configuration `name` over a form whose edits were refused: the load asks
    first ("drop edits?"), the second tap loads."""
    button = page.locator("#configs li", has_text=name).get_by_role(
        "button", name="load", exact=True
    )
    button.click()
    asked = page.locator("#configs li", has_text=name).locator("button[data-tap=ready]")
    expect(asked).to_have_text("drop edits?")
    asked.click()


def test_loading_another_configuration_clears_the_marks_of_the_one_before(page):
    saved_draft(page, "kept")
    fill_launch(page, name="refused", range_m="50000", wind="8", reference="")
    page.click("#save-config")
    expect(page.locator("#range")).to_have_attribute("aria-invalid", "true")
    load_dropping_edits(page, "kept")
    expect(page.locator("#range")).to_have_value("11000")
    assert marked(page) == [] and page.locator(".field-problem").count() == 0


def test_a_refusal_answered_after_a_load_marks_nothing_of_the_one_loaded(page):
    """The saves of a refused form still on their way when the operator loads another
    configuration: their refusals are of the form no longer shown (a CI run saw the
    range of the loaded one marked by the save asked before the load)."""
    saved_draft(page, "loaded after")
    held = []  # the first save of the refused form, on its way; the next ones queue behind

    def hold_the_first(route):
        if route.request.method == "POST" and not held:
            held.append(route)
        else:
            route.continue_()

    page.route("**/api/v1/configs", hold_the_first)
    fill_launch(page, name="refused then left", range_m="50000", wind="8", reference="")
    page.click("#save-config")
    deadline = time.monotonic() + 10
    while not held:
        assert time.monotonic() < deadline, "the page sent no save"
        page.wait_for_timeout(50)
    # (a save is on its way: the load does not ask, the form it sent is not lost yet)
    page.locator("#configs li", has_text="loaded after").get_by_role(
        "button", name="load", exact=True
    ).click()
    expect(page.locator("#range")).to_have_value("11000")
    with page.expect_response(lambda r: r.request.method == "POST" and r.status == 422):
        held[0].continue_()
    page.evaluate("() => new Promise((done) => setTimeout(done, 300))")  # (answers read)
    assert marked(page) == [] and page.locator(".field-problem").count() == 0
    expect(page.locator("#form-status")).to_contain_text("loaded configuration")


def test_a_save_answered_after_a_refused_edit_leaves_the_refusal_shown(page, api):
    """An edit saved on leaving its field, its save still on its way; then a range the
    form refuses ("1,000") on leaving it. The older save's answer says nothing of the
    form as it is now: the range stays marked and the form "Not saved"."""
    saved_draft(page, "refused after a save")
    config_id = int(page.locator("#config-label").inner_text().split()[0][1:])
    revision = api.get(f"/configs/{config_id}").json()["revision"]
    held = []
    page.route(
        f"**/api/v1/configs/{config_id}",
        lambda route: held.append(route) if route.request.method == "PUT" else route.continue_(),
    )
    page.fill("#wind", "12")
    page.locator("#wind").press("Tab")  # left: saved (held on its way)
    deadline = time.monotonic() + 10
    while not held:
        assert time.monotonic() < deadline, "the page sent no save"
        page.wait_for_timeout(50)
    page.fill("#range", "1,000")
    page.locator("#range").press("Tab")  # left: refused by the form itself
    expect(page.locator("#range")).to_have_attribute("aria-invalid", "true")
    expect(page.locator("#derived")).to_contain_text("Not saved")
    held[0].continue_()
    page.unroute(f"**/api/v1/configs/{config_id}")
    expect(page.locator("#config-label")).to_contain_text(f"revision {revision + 1}")
    assert api.get(f"/configs/{config_id}").json()["wind_mps"] == 12.0
    expect(page.locator("#derived")).to_contain_text("Not saved: the form differs")
    expect(page.locator("#range")).to_have_attribute("aria-invalid", "true")


def test_a_fields_problem_under_push_goes_once_the_field_is_saved(page):
    """The problem written under Push is about a field: once that field is fixed and
    saved it is no longer true, and goes with the field's mark."""
    expect(page.locator("#chip-api")).to_have_text("API ok", timeout=20_000)
    page.click("#new-config")
    page.fill("#wind", "8")
    page.locator("#wind").press("Tab")  # (left first: its save says nothing of the range)
    expect(page.locator("#derived")).to_have_text("Not saved yet.")
    page.click("#push")
    message = page.locator("#device-message")
    expect(message).to_contain_text("target range")
    expect(message).to_contain_text("required")
    expect(page.locator("#range")).to_have_attribute("aria-invalid", "true")
    page.fill("#range", "11000")
    page.locator("#range").press("Tab")  # left: saved, the problem fixed
    expect(page.locator("#form-status")).to_have_text(re.compile(r"^saved as #\d+$"))
    expect(message).not_to_contain_text("required")
    expect(page.locator("#range")).not_to_have_attribute("aria-invalid", "true")


def test_leaving_a_field_speaks_only_of_the_fields_typed_in(page):
    """Leaving the range of a new form saves it, refused: the measured wind is required.
    Not reached yet, it is not called missing nor marked on leaving (a mark inserted
    there moved the page under a finger on its way to Push); an action says it."""
    expect(page.locator("#chip-api")).to_have_text("API ok", timeout=20_000)
    page.click("#new-config")
    page.fill("#range", "11000")
    page.locator("#range").press("Tab")  # left: saved, and refused by the form
    expect(page.locator("#derived")).to_have_text("Not saved yet.")
    expect(page.locator("#form-status")).to_have_text(  # (what it said before: still true)
        "a new configuration: saved when you leave a field, run, push or press Save"
    )
    assert marked(page) == []
    page.click("#save-config")  # an action: the field it needs, focused
    expect_marked(page, "wind", "required")
    expect(page.locator("#form-status")).to_have_text("measured wind: required")
    page.fill("#wind", "8")
    page.locator("#wind").press("Tab")  # saved now
    expect(page.locator("#config-state")).to_have_text("draft")
    page.fill("#reference-wind", "1e9")  # typed, and wrong: said on leaving it
    page.locator("#reference-wind").press("Tab")
    expect(page.locator("#reference-wind")).to_have_attribute("aria-invalid", "true")
    assert marked(page) == ["reference-wind"]


def test_every_wrong_field_is_named_at_once_in_the_forms_order(page):
    """The page's own checks name every field they refuse, not the first in the form's
    order: a typo in a later field is said on leaving it while an earlier field, not
    reached yet, is empty; an action then names them all, top down."""
    expect(page.locator("#chip-api")).to_have_text("API ok", timeout=20_000)
    page.click("#new-config")
    page.fill("#reference-wind", "abc")
    page.locator("#reference-wind").press("Tab")  # left: the range and wind not reached
    expect(page.locator("#reference-wind-problem")).to_contain_text('"abc" is not a number')
    assert marked(page) == ["reference-wind"]
    page.fill("#ground-pressure", "1,013")  # a second typo, further down: both stay said
    page.locator("#ground-pressure").press("Tab")
    expect(page.locator("#ground-pressure-problem")).to_contain_text("is ambiguous")
    assert marked(page) == ["reference-wind", "ground-pressure"]

    page.click("#save-config")  # an action: every field it needs, the first focused
    expect(page.locator("#form-status")).to_have_text(
        re.compile(
            r"^target range or γ0: required .*; measured wind: required; "
            r'reference wind: "abc" is not a number .*; ground pressure: "1,013" is ambiguous'
        )
    )
    assert marked(page) == ["range", "wind", "reference-wind", "ground-pressure"]
    page.wait_for_function("document.activeElement.id === 'range'")
    page.fill("#range", "11000")
    page.fill("#wind", "8")
    page.fill("#reference-wind", "")
    page.fill("#ground-pressure", "1013")
    page.click("#save-config")
    expect(page.locator("#config-state")).to_have_text("draft")
    assert marked(page) == []


def test_nothing_moves_under_a_pressed_finger_and_the_tap_lands(browser, server):
    """A typo left by tapping Save below it: the field's problem (found as the finger
    comes down, when the field loses focus) would push Save from under the finger. It
    is written once the tap has landed; Save then names every field it needs."""
    errors: list[str] = []
    context, page = open_page(browser, server, viewport=PHONE, errors=errors)
    try:
        expect(page.locator("#chip-api")).to_have_text("API ok", timeout=20_000)
        page.click("#new-config")
        page.fill("#charge-temperature", "warm")  # typed, not left yet
        save = page.locator("#save-config")
        save.scroll_into_view_if_needed()
        before = save.bounding_box()
        assert before
        page.mouse.move(before["x"] + before["width"] / 2, before["y"] + before["height"] / 2)
        page.mouse.down()  # the field is left: refused by the page, said on release
        expect(page.locator("#derived")).to_have_class(re.compile("failed"))
        assert save.bounding_box() == before, "Save moved under the pressed pointer"
        assert marked(page) == []
        page.mouse.up()
        expect(page.locator("#form-status")).to_contain_text(  # the tap landed: Save's words
            "target range or γ0: required"
        )
        expect(page.locator("#charge-temperature-problem")).to_contain_text(
            '"warm" is not a number'
        )
        assert marked(page) == ["range", "wind", "charge-temperature"]
    finally:
        context.close()
    assert not errors, errors


def test_a_press_held_long_shows_the_problem_within_its_bound(browser, server):
    """A press that never ends (the release outside the page): the problem still shows,
    after the hold's bound (1 s), not never."""
    context, page = open_page(browser, server, viewport=PHONE)
    try:
        expect(page.locator("#chip-api")).to_have_text("API ok", timeout=20_000)
        page.click("#new-config")
        page.fill("#charge-temperature", "warm")
        box = page.locator("#derived").bounding_box()  # (a press on no control)
        assert box
        page.mouse.move(box["x"] + 5, box["y"] + 5)
        page.mouse.down()
        expect(page.locator("#charge-temperature-problem")).to_contain_text("is not a number")
        assert marked(page) == ["charge-temperature"]
        page.mouse.up()
    finally:
        context.close()


def test_a_tap_on_a_touch_screen_lands_though_the_field_is_left_after_it(browser, server):
    """On a touch screen the field loses focus after the finger is lifted (the tap's
    mouse events come after the touch's): the problem found then waits for the click
    too, and Save, tapped once, answers."""
    context = browser.new_context(viewport=PHONE, has_touch=True, is_mobile=True)
    context.add_init_script(NO_SCENE)
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    try:
        page.goto(server + "/")
        expect(page.locator("#chip-api")).to_have_text("API ok", timeout=20_000)
        page.tap("#new-config")
        page.fill("#sample-period", "0.0l")  # typed, not left yet
        page.locator("#save-config").scroll_into_view_if_needed()
        page.tap("#save-config")
        expect(page.locator("#form-status")).to_contain_text("target range or γ0: required")
        expect(page.locator("#sample-period-problem")).to_contain_text('"0.0l" is not a number')
    finally:
        context.close()
    assert not errors, errors


def test_the_reference_says_only_what_the_rm_would_fly(page):
    """An empty reference wind says the RM flies the measured wind: never a measured
    value the form refuses (not a number, or beyond the server's bound)."""
    expect(page.locator("#chip-api")).to_have_text("API ok", timeout=20_000)
    page.click("#new-config")
    info = page.locator("#reference-wind-info")
    page.fill("#wind", "8 m/s")
    expect(info).to_have_text("empty: the RM flies the measured wind, once the form takes it")
    page.fill("#wind", "8.25")
    expect(info).to_have_text("empty: the RM flies the measured wind, 8.25 m/s")
    page.fill("#range", "11000")
    page.fill("#wind", "500")
    page.click("#save-config")  # the server's bound: marked at the field
    expect(page.locator("#wind-problem")).to_contain_text("at most 30")
    expect(info).to_have_text("empty: the RM flies the measured wind, once the form takes it")


def test_new_asks_before_it_drops_edits_the_server_has_not_taken(page):
    """Edits the form could not save (the measured wind still missing) are not thrown
    away by one tap on New: it asks, and a second tap drops them. A form that is all
    saved starts a new configuration at once."""
    expect(page.locator("#chip-api")).to_have_text("API ok", timeout=20_000)
    page.click("#new-config")
    page.fill("#config-name", "site C evening")
    page.fill("#sample-period", "abc")  # refused by the page
    page.uncheck("#correction")
    page.fill("#range", "9000")
    page.locator("#range").press("Tab")  # left: refused (no measured wind), not saved
    expect(page.locator("#derived")).to_have_text("Not saved yet.")
    new = page.locator("#new-config")
    new.click()
    expect(new).to_have_text("drop edits?")
    expect(page.locator("#form-status")).to_have_text(
        "the form holds edits not saved: tap “drop edits?” again to drop them and start a "
        "new configuration"
    )
    assert page.input_value("#range") == "9000"
    expect(new).to_have_attribute("data-tap", "ready")
    new.click()
    expect(page.locator("#range")).to_have_value("")
    expect(new).to_have_text("New")
    # every field as the page starts it: a refused value of the form dropped is not kept
    expect(page.locator("#sample-period")).to_have_value("0.01")
    expect(page.locator("#correction")).to_be_checked()
    page.fill("#wind", "8")
    page.fill("#range", "11000")
    page.click("#save-config")
    expect(page.locator("#config-state")).to_have_text("draft")
    new.click()  # all saved: at once
    expect(page.locator("#range")).to_have_value("")
    expect(new).to_have_text("New")
