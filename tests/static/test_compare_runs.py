"""Runs compared: stored runs drawn over the oscilloscope's, each in its colour
and in the legends, the charts exported as SVG and PNG with what is on screen, labels
and notes beside runs and configurations, the charts' numbers as a table."""

from __future__ import annotations

import re
import time
import xml.etree.ElementTree as ET

import pytest
from playwright.sync_api import expect

from .conftest import PHONE, open_page, serious_violations, shot, type_launch

TIMEOUT = {"timeout": 20_000}
SVG = "{http://www.w3.org/2000/svg}"


def fly(api, wind: float) -> int:
    body = {"range_m": 9000, "wind_mps": wind, "reference_wind_mps": 10.0, "correction": True}
    run_id = api.post("/runs", json=body).json()["id"]
    deadline = time.monotonic() + 60
    while api.get(f"/runs/{run_id}").json()["status"] == "running":
        assert time.monotonic() < deadline, f"run {run_id} still running"
        time.sleep(0.05)
    return run_id


@pytest.fixture(scope="module")
def flown(server):
    import httpx

    with httpx.Client(base_url=server + "/api/v1", timeout=30) as api:
        return [fly(api, wind) for wind in (4.0, 10.0, 16.0, 20.0, 24.0, 26.0)]


def ready(page):
    expect(page.locator("#chip-api")).to_have_text("API ok", **TIMEOUT)
    expect(page.locator("#chip-device")).to_contain_text("connected", **TIMEOUT)


def row_of(page, run_id):
    first_cell = page.locator("td:first-child", has_text=re.compile(f"^{run_id}$"))
    return page.locator("#runs tbody tr", has=first_cell)


def legend_labels(page, chart):
    return page.locator(f"#{chart} .u-legend .u-series .u-label").all_inner_texts()


def test_runs_are_compared_on_the_oscilloscope_each_in_the_legends(page, flown):
    ready(page)
    first, second = flown[0], flown[1]
    row_of(page, flown[2]).get_by_role("button", name=re.compile("plot run")).click()
    expect(page.locator("#scope-status")).to_contain_text("(stored)", **TIMEOUT)
    for run_id in (first, second):
        button = row_of(page, run_id).get_by_role("button", name=re.compile("compare run"))
        button.click()
        expect(button).to_have_attribute("aria-pressed", "true", **TIMEOUT)
    labels = legend_labels(page, "chart-distance")
    assert f"run {first} f_rocket, m" in labels and f"run {second} f_rocket, m" in labels
    assert f"run {first} Δ, m" in legend_labels(page, "chart-delta")
    expect(page.locator("#compared li")).to_have_count(2)
    # The compared runs are drawn: each reads a value at an instant of the flight.
    over = page.locator("#chart-distance .u-over")
    over.scroll_into_view_if_needed()
    box = over.bounding_box()
    page.mouse.move(5, 5)
    page.mouse.move(box["x"] + box["width"] * 0.4, box["y"] + box["height"] / 2, steps=3)
    drawn = page.evaluate(
        """() => [...document.querySelectorAll('#chart-distance .u-legend .u-series')]
              .map(s => s.querySelector('.u-value')?.textContent)"""
    )
    assert all(re.fullmatch(r"[\d,.]+", v or "") for v in drawn[1:]), drawn
    # Removing one: its lines and its legend entries go, the button says so.
    page.get_by_role("button", name=f"stop comparing run {first}").click()
    expect(page.locator("#compared li")).to_have_count(1)
    assert f"run {first} f_rocket, m" not in legend_labels(page, "chart-distance")
    expect(
        row_of(page, first).get_by_role("button", name=re.compile("compare run"))
    ).to_have_attribute("aria-pressed", "false")


def test_at_most_four_runs_are_compared_and_a_fifth_says_why(page, flown):
    ready(page)
    for run_id in flown[:4]:
        row_of(page, run_id).get_by_role("button", name=re.compile("compare run")).click()
        expect(
            row_of(page, run_id).get_by_role("button", name=re.compile("compare run"))
        ).to_have_attribute("aria-pressed", "true", **TIMEOUT)
    fifth = row_of(page, flown[4]).get_by_role("button", name=re.compile("compare run"))
    fifth.click()
    expect(page.locator("#form-status")).to_contain_text("at most 4 runs", **TIMEOUT)
    expect(fifth).to_have_attribute("aria-pressed", "false")
    expect(page.locator("#compared li")).to_have_count(4)


# The exported drawing laid out by the browser: pairs of its texts whose boxes overlap
# (a chart's title on its legend, a legend on the plot, one chart on the next).
OVERLAPS = """svg => {
  const box = document.createElement('div');
  box.innerHTML = svg;
  document.body.append(box);
  const texts = [...box.querySelectorAll('text')].filter(t => t.textContent.trim());
  const r = texts.map(t => t.getBoundingClientRect());
  const out = [];
  for (let i = 0; i < r.length; i++) for (let j = i + 1; j < r.length; j++) {
    const w = Math.min(r[i].right, r[j].right) - Math.max(r[i].left, r[j].left);
    const h = Math.min(r[i].bottom, r[j].bottom) - Math.max(r[i].top, r[j].top);
    if (w > 1 && h > 1) out.push(`${texts[i].textContent} / ${texts[j].textContent}`);
  }
  box.remove();
  return out; }"""


def overlapping_texts(page, svg: str) -> list[str]:
    return page.evaluate(OVERLAPS, svg)


def test_the_charts_export_as_svg_and_png_with_the_compared_runs(page, flown, tmp_path):
    ready(page)
    row_of(page, flown[3]).get_by_role("button", name=re.compile("plot run")).click()
    expect(page.locator("#scope-status")).to_contain_text("(stored)", **TIMEOUT)
    row_of(page, flown[0]).get_by_role("button", name=re.compile("compare run")).click()
    expect(page.locator("#compared li")).to_have_count(1, **TIMEOUT)

    with page.expect_download() as info:
        page.click("#export-svg")
    svg_path = tmp_path / info.value.suggested_filename
    info.value.save_as(svg_path)
    assert svg_path.suffix == ".svg" and f"run-{flown[3]}" in svg_path.name
    root = ET.parse(svg_path).getroot()
    lines = {p.get("data-series"): p.get("points") for p in root.iter(f"{SVG}polyline")}
    assert set(lines) == {
        "f_rocket, m",
        "f_reference, m",
        f"run {flown[0]} f_rocket, m",
        "Δ = f_rocket − f_reference, m",
        "α, deg",
        f"run {flown[0]} Δ, m",
    }
    assert all(len(points.split()) > 100 for points in lines.values())
    texts = [t.text for t in root.iter(f"{SVG}text")]
    assert any(f"run {flown[3]}" in (t or "") for t in texts)  # the title names the run
    assert "t, s" in texts and "α, deg" in texts  # the axes' names
    assert "0" in texts and not [t for t in texts if re.fullmatch(r"-0(\.0*)?( m)?", t or "")]
    assert overlapping_texts(page, svg_path.read_text()) == []

    with page.expect_download() as info:
        page.click("#export-png")
    png = info.value.path().read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    width = int.from_bytes(png[16:20], "big")
    shown = page.evaluate("document.querySelector('#chart-distance .uplot').offsetWidth")
    assert width >= 2 * shown - 2  # drawn at twice the chart's size at least


def test_a_label_and_notes_on_a_run_are_kept_and_a_bad_one_loses_nothing(page, flown, api):
    ready(page)
    run_id = flown[5]
    row_of(page, run_id).get_by_role("button", name=f"label and notes of run {run_id}").click()
    expect(page.locator("#run-notes")).to_be_visible()
    page.fill("#run-label", "pad 2, gusty")
    page.fill("#run-notes-text", "gust at 14 s\nmotor lot 7")
    page.click("#run-notes-save")
    expect(page.locator("#run-notes")).to_be_hidden(**TIMEOUT)
    expect(row_of(page, run_id).locator("td.label")).to_contain_text("pad 2, gusty", **TIMEOUT)
    expect(row_of(page, run_id).locator("td.label")).to_contain_text("motor lot 7")
    run = api.get(f"/runs/{run_id}").json()
    assert (run["label"], run["notes"]) == ("pad 2, gusty", "gust at 14 s\nmotor lot 7")

    # A label the server refuses: said in the dialog, which stays open; nothing changes.
    row_of(page, run_id).get_by_role("button", name=f"label and notes of run {run_id}").click()
    expect(page.locator("#run-label")).to_have_value("pad 2, gusty")
    page.fill("#run-label", "evil\u202etxt")
    page.click("#run-notes-save")
    expect(page.locator("#run-notes-status")).to_contain_text("label", **TIMEOUT)
    expect(page.locator("#run-notes-status")).to_contain_text("U+202E")
    expect(page.locator("#run-notes")).to_be_visible()
    assert api.get(f"/runs/{run_id}").json()["label"] == "pad 2, gusty"
    page.click("#run-notes-cancel")
    expect(page.locator("#run-notes")).to_be_hidden()

    # The label names the run in the legends when it is compared.
    row_of(page, run_id).get_by_role("button", name=re.compile("compare run")).click()
    expect(page.locator("#compared li")).to_contain_text("pad 2, gusty", **TIMEOUT)
    assert f"run {run_id} “pad 2, gusty” f_rocket, m" in legend_labels(page, "chart-distance")


def test_notes_on_a_configuration_are_saved_and_leave_its_state(page, api):
    ready(page)
    page.fill("#config-name", "with notes")
    type_launch(page)
    page.click("#save-config")
    # The button's own answer, after every save before it (leaving the wind field saved
    # the form without its reference wind: revision 1; the button's save is revision 2).
    expect(page.locator("#form-status")).to_have_text(
        re.compile(r"^saved as #\d+ \(draft\)$"), **TIMEOUT
    )
    config_id = int(page.locator("#config-label").inner_text().split()[0][1:])
    revision = api.get(f"/configs/{config_id}").json()["revision"]
    page.fill("#config-notes", "site B, motor lot 7")
    page.locator("#config-notes").blur()
    expect(page.locator("#configs li", has_text="with notes")).to_contain_text(
        "site B, motor lot 7", **TIMEOUT
    )
    saved = api.get(f"/configs/{config_id}").json()
    assert saved["notes"] == "site B, motor lot 7" and saved["revision"] == revision
    page.reload()
    expect(page.locator("#config-notes")).to_have_value("site B, motor lot 7", **TIMEOUT)


def test_the_oscilloscope_numbers_are_a_table_every_5_s(page, flown, api):
    ready(page)
    run = api.get(f"/runs/{flown[1]}").json()
    row_of(page, flown[1]).get_by_role("button", name=re.compile("plot run")).click()
    expect(page.locator("#scope-status")).to_contain_text("(stored)", **TIMEOUT)
    page.click("#scope-numbers summary")
    rows = page.locator("#scope-rows tr")
    expect(rows.first).to_be_visible()
    times = [
        float(t.replace(",", ""))
        for t in page.locator("#scope-rows tr td:first-child").all_inner_texts()
    ]
    flight_time = run["summary"]["flight_time_s"]
    assert times[:3] == [0.0, 5.0, 10.0] and times[-1] == pytest.approx(flight_time, abs=0.005)
    assert len(times) == int(flight_time // 5) + 2 - (flight_time % 5 < 1e-9)
    last = rows.last.locator("td").all_inner_texts()
    assert float(last[1].replace(",", "")) == pytest.approx(run["summary"]["range_m"], abs=0.05)


def test_the_scene_is_cleared_on_a_second_tap_only(page, api, flown):
    ready(page)
    deadline = time.monotonic() + 60
    while not api.get("/scene/runs").json():  # the module's runs reach the scene
        assert time.monotonic() < deadline, "no run reached the scene"
        time.sleep(0.1)
    # (the frame is not displayed, conftest's NO_SCENE: the runs are in the scene itself)
    page.click("#clear-scene")
    expect(page.locator("#clear-scene")).to_have_text("Clear? tap again")
    expect(page.locator("#scene-status")).to_contain_text("tap “Clear?” again")
    assert api.get("/scene/runs").json(), "a first tap cleared the scene"
    expect(page.locator("#clear-scene")).to_have_attribute("data-tap", "ready")  # not a dblclick
    page.click("#clear-scene")
    expect(page.locator("#scene-status")).to_have_text("the live scene cleared", **TIMEOUT)
    expect(page.locator("#clear-scene")).to_have_text("Clear")
    assert page.locator("#clear-scene").get_attribute("aria-label") is None  # not "confirm"
    assert api.get("/scene/runs").json() == []
    expect(page.locator("#scene-runs-note")).to_have_text("no run in the scene yet")


def test_markup_in_a_label_is_shown_as_text_everywhere(page, api, flown, tmp_path):
    label = '<img src=x onerror="window.pwned=1">&amp;'
    run_id = flown[4]
    assert api.patch(f"/runs/{run_id}", json={"label": label}).status_code == 200
    page.reload()
    ready(page)
    expect(row_of(page, run_id).locator("td.label")).to_have_text(label, **TIMEOUT)
    row_of(page, run_id).get_by_role("button", name=re.compile("compare run")).click()
    expect(page.locator("#compared li")).to_contain_text(label, **TIMEOUT)
    assert f"run {run_id} “{label}” f_rocket, m" in legend_labels(page, "chart-distance")
    with page.expect_download() as info:
        page.click("#export-svg")
    root = ET.parse(info.value.path()).getroot()  # well-formed, the label as text
    assert f"run {run_id} “{label}” f_rocket, m" in [t.text for t in root.iter(f"{SVG}text")]
    assert page.evaluate("window.pwned") is None
    assert page.locator("#runs img, #compared img").count() == 0
    api.patch(f"/runs/{run_id}", json={"label": ""})


def test_comparing_on_a_phone_keeps_the_page_narrow(browser, server, flown):
    context, page = open_page(browser, server, viewport=PHONE)
    try:
        ready(page)
        for run_id in flown[:2]:
            row_of(page, run_id).get_by_role("button", name=re.compile("compare run")).click()
        expect(page.locator("#compared li")).to_have_count(2, **TIMEOUT)
        width = page.evaluate("document.documentElement.scrollWidth")
        assert width <= PHONE["width"], f"the page scrolls sideways: {width} px"
        # The runs stacked, one block a run: every action inside the card, none cut off.
        row = row_of(page, flown[0])
        assert row.evaluate("tr => getComputedStyle(tr).display") == "flex"
        card = page.locator("#history").bounding_box()
        for target in [row.get_by_role("link", name="CSV"), row.get_by_role("button").last]:
            box = target.bounding_box()
            assert box["x"] + box["width"] <= card["x"] + card["width"], box
        shot(page, "dashboard-phone-compare")
        with page.expect_download() as info:  # the export of a phone's narrow charts
            page.click("#export-svg")
        assert overlapping_texts(page, info.value.path().read_text()) == []
    finally:
        context.close()


def test_no_serious_accessibility_problem_with_runs_compared_and_each_dialog_open(page, flown):
    ready(page)
    row_of(page, flown[0]).get_by_role("button", name=re.compile("compare run")).click()
    expect(page.locator("#compared li")).to_have_count(1, **TIMEOUT)
    page.click("#scope-numbers summary")
    assert serious_violations(page) == []
    row_of(page, flown[0]).get_by_role("button", name=f"label and notes of run {flown[0]}").click()
    expect(page.locator("#run-notes")).to_be_visible()
    assert serious_violations(page) == []
    page.click("#run-notes-cancel")
    page.click("#connect-open")
    expect(page.locator("#connect")).to_be_visible()
    assert serious_violations(page) == []


def test_the_readme_screenshots_are_taken_by_their_script(browser, tmp_path):
    import matplotlib.image

    from .readme_screenshots import take

    sizes = {p.name: matplotlib.image.imread(p).shape[:2] for p in take(tmp_path, browser)}
    assert sizes == {
        "laptop-light.png": (900, 1440),
        "phone-dark.png": (844, 390),
        "tablet-contrast.png": (1180, 820),
    }
