"""The dashboard, as the operator uses it: prepare a launch, run it, push it to the
unit, verify it, print the record — and the flows that used to go wrong."""

from __future__ import annotations

import re

import pytest
from playwright.sync_api import expect

from device.client import DeviceClient
from device.spec import PARAMETERS, TABLE_OF, TABLES
from sim import PAPER_TABLE2, FlightConfig
from sim.bounds import PITCH_RAD

from .conftest import ARTIFACTS, PITCH_11KM, colour_pixels, expect_ink, fill_launch, shot

SAVED = re.compile(r"saved as #\d+ \((draft|pushed|verified)\)")  # the Save button's own answer


def test_prepare_run_push_verify_and_print_the_record(page, api):
    expect(page.locator("#chip-api")).to_have_text("API ok")
    fill_launch(page, name="battery A")
    page.click("#compute-pitch")
    expect(page.locator("#pitch")).to_have_value(PITCH_11KM)
    expect(page.locator("#pitch-info")).to_contain_text("low branch")
    expect(page.locator("#config-state")).to_have_text("draft")

    page.check("#correction")
    page.click("#run")
    expect(page.locator("#scope-status")).to_contain_text("landed at", timeout=30_000)
    error_text = page.locator("#r-error").inner_text()
    assert error_text.endswith(" m") and abs(float(error_text[:-2].replace(",", ""))) < 50
    expect_ink(page, "#chart-distance canvas")
    expect_ink(page, "#chart-delta canvas")
    expect(page.locator("#runs tbody tr").first).to_contain_text("battery A")

    page.click("#push")  # a preview first: nothing is written yet
    expect(page.locator("#push-preview")).to_be_visible(timeout=15_000)  # it asks the unit
    # The preview counts the rows it lists (each curve one, its table values folded).
    rows = len([p for p in PARAMETERS if TABLE_OF[p.name] is None]) + len(TABLES)
    folded = len(PARAMETERS) - len([p for p in PARAMETERS if TABLE_OF[p.name] is None])
    expect(page.locator("#preview-summary")).to_contain_text(
        f"changes {rows} of the {rows} rows below (each curve one row: its {folded} table "
        "values folded):"
    )
    pitch_row = page.locator("#preview-table tbody tr", has_text="pitch_rad")
    expect(pitch_row).to_contain_text("30.406°")
    expect(pitch_row).to_contain_text("launch angle γ0")  # in words, the code name under it
    assert api.get("/device").json()["active_crc32"] is None
    page.click("#push-confirm")
    expect(page.locator("#device-message")).to_contain_text("committed", timeout=15_000)
    expect(page.locator("#device-message")).to_contain_text("Not verified yet")
    # One row a scalar, one a curve (its count and 120 entries folded: "2 points").
    scalars = [p for p in PARAMETERS if TABLE_OF[p.name] is None]
    expect(page.locator("#readback tbody tr")).to_have_count(len(scalars) + len(TABLES))
    thrust_row = page.locator("#readback tbody tr", has_text="thrust_curve")
    expect(thrust_row).to_contain_text("2 points, all 121 values")
    expect(thrust_row).to_contain_text("✓ yes")
    expect(page.locator("#readback tbody tr", has_text="target_range_m")).to_contain_text("11000")
    expect(page.locator("#unit-state")).to_contain_text("Pushed, not verified")
    expect(page.locator("#config-state")).to_have_text("pushed")
    pushed_crc = api.get("/device").json()["active_crc32"]
    expect(page.locator("#d-crc")).to_have_text(pushed_crc)
    shot(page, "dashboard-after-push")

    page.click("#verify")
    expect(page.locator("#device-message")).to_contain_text("verified", timeout=30_000)
    expect(page.locator("#unit-state")).to_contain_text("Verified: the unit holds “battery A”")
    expect(page.locator("#config-state")).to_have_text("verified")
    expect(page.locator("#d-crc")).to_have_text(pushed_crc)  # verify wrote nothing
    record = page.locator("#record-link")
    expect(record).to_be_visible()
    with page.context.expect_page() as popup:
        record.click()
    sheet = popup.value
    expect(sheet.locator("#title")).to_contain_text("battery A")
    expect(sheet.locator("#crc")).to_contain_text(pushed_crc)
    expect(sheet.locator("#launch")).to_contain_text("30.406")
    expect(sheet.locator("#unit")).to_contain_text("host-tcp")
    # Each curve in one row (its points and CRC32), its points' values below it.
    scalars = [p for p in PARAMETERS if TABLE_OF[p.name] is None]
    expect(sheet.locator("#parameters tbody tr")).to_have_count(len(scalars) + len(TABLES))
    expect(sheet.locator("#parameters tbody tr", has_text="thrust_curve")).to_contain_text(
        "2 points, CRC32 0x"
    )
    expect(sheet.locator("#curves table")).to_have_count(len(TABLES))
    sheet.screenshot(path=str(ARTIFACTS / "launch-record.png"), full_page=True)
    pdf = sheet.pdf(format="A4")  # what Print gives: the signature on page 1 or 2
    assert 1 <= len(re.findall(rb"/Type\s*/Page\b", pdf)) <= 2
    sheet.close()
    shot(page, "dashboard-verified")


def test_the_unit_changed_behind_the_server_is_never_a_stale_green(page, api):
    fill_launch(page, name="battery C", range_m="10000")
    page.click("#push")
    page.click("#push-confirm")
    expect(page.locator("#device-message")).to_contain_text("committed", timeout=15_000)
    page.click("#verify")
    expect(page.locator("#unit-state")).to_contain_text("Verified", timeout=30_000)
    with DeviceClient(api.get("/device").json()["url"]) as other:  # another host writes
        other.push(FlightConfig(pitch_rad=0.5, wind_mps=0.0))
    expect(page.locator("#unit-state")).to_contain_text("Not verified", timeout=10_000)
    expect(page.locator("#unit-state")).to_contain_text("something else changed it")
    expect(page.locator("#config-state")).to_have_text("void")
    expect(page.locator("#config-reason")).to_contain_text("something else changed it")
    expect(page.locator("#record-link")).to_be_hidden()
    page.click("#verify")  # a set this server cannot account for: refused, nothing pushed
    expect(page.locator("#device-message")).to_contain_text("cannot account for")


def test_a_hil_run_after_verify_restores_or_voids_never_stale(page, api):
    fill_launch(page, name="battery D", range_m="10500")
    page.click("#push")
    page.click("#push-confirm")
    expect(page.locator("#device-message")).to_contain_text("committed", timeout=15_000)
    page.click("#verify")
    expect(page.locator("#unit-state")).to_contain_text("Verified", timeout=30_000)
    verified_crc = api.get("/device").json()["active_crc32"]
    fill_launch(page, name="battery E", range_m="9000")  # another configuration, HIL
    page.check("#correction")
    page.check("#hil")
    page.click("#run")
    expect(page.locator("#scope-status")).to_contain_text("landed at", timeout=60_000)
    expect(page.locator("#runs tbody tr").first).to_contain_text("(HIL)")
    status = api.get("/device").json()
    assert status["active_crc32"] == verified_crc  # battery D's set is back
    expect(page.locator("#unit-state")).to_contain_text("Verified: the unit holds “battery D”")
    expect(page.locator("#d-pushed")).to_contain_text("restored after HIL run")
    page.uncheck("#hil")


def test_loading_a_saved_configuration_keeps_its_target(page, api):
    fill_launch(page, name="direct", range_m="10500", pitch="0.55", wind="5", reference="")
    page.click("#save-config")
    expect(page.locator("#form-status")).to_have_text(SAVED)
    fill_launch(page, name="scratch", range_m="9999")
    page.locator("#configs li", has_text="direct").get_by_role("button", name="load").click()
    expect(page.locator("#range")).to_have_value("10500")
    expect(page.locator("#pitch")).to_have_value("0.55")
    expect(page.locator("#reference-wind")).to_have_value("")
    page.click("#push")  # the preview waits for the saves still queued and asks the unit
    expect(page.locator("#preview-table tbody tr", has_text="target_range_m")).to_contain_text(
        "10,500", timeout=15_000
    )
    page.click("#push-confirm")
    expect(page.locator("#readback tbody tr", has_text="target_range_m")).to_contain_text(
        "10500", timeout=15_000
    )
    pushed = next(c for c in api.get("/configs").json() if c["name"] == "direct")
    page.click("#save-config")  # saving again loses nothing and changes nothing
    expect(page.locator("#form-status")).to_have_text(SAVED)
    stored = next(c for c in api.get("/configs").json() if c["name"] == "direct")
    assert stored["target_range_m"] == 10_500.0 and stored["pitch_rad"] == 0.55
    assert stored["state"] == "pushed" and stored["revision"] == pushed["revision"]
    assert api.get("/device").json()["holds"]["target_range_m"] == 10_500.0


def test_empty_and_malformed_fields_are_refused_with_their_name(page, api):
    runs_before = len(api.get("/runs").json())
    fill_launch(page, name="typos", range_m="11000")
    page.click("#compute-pitch")
    expect(page.locator("#pitch-info")).to_contain_text("low branch")
    # (the solve saves the configuration: its answer, once in, says so on the status line;
    # waited for, or it could land after the refusal below and replace it)
    expect(page.locator("#form-status")).to_contain_text("γ0 computed and saved")
    page.fill("#range", "")
    expect(page.locator("#pitch")).to_have_value("")  # solved from a range that is gone
    expect(page.locator("#pitch-info")).to_contain_text("γ0 cleared")
    page.click("#run")
    expect(page.locator("#form-status")).to_contain_text("target range or γ0: required")
    page.fill("#range", "11 km")
    page.click("#run")
    expect(page.locator("#form-status")).to_contain_text('target range: "11 km" is not a number')
    page.fill("#range", "11000")
    page.fill("#wind", "")
    page.click("#run")
    expect(page.locator("#form-status")).to_contain_text("measured wind: required")
    page.fill("#wind", "45")  # the server's bounds, in the form's words, at the field
    page.click("#run")
    expect(page.locator("#form-status")).to_contain_text("measured wind: at most 30 (got 45)")
    expect(page.locator("#wind-problem")).to_contain_text("at most 30")
    page.fill("#wind", "8")
    page.fill("#pitch", "2")  # a limit in radians: 6 figures, rounded to stay within it
    page.click("#run")
    expect(page.locator("#form-status")).to_contain_text("γ0: at most 1.48352 (got 2)")
    assert 1.48352 <= PITCH_RAD.high < 1.48353  # the words hold within the bound
    page.fill("#pitch", "")
    assert len(api.get("/runs").json()) == runs_before  # nothing flew
    page.fill("#wind", "14,5")  # a decimal comma is a decimal point
    page.click("#save-config")
    expect(page.locator("#form-status")).to_have_text(SAVED)
    stored = next(c for c in api.get("/configs").json() if c["name"] == "typos")
    assert stored["wind_mps"] == 14.5 and stored["range_m"] == 11_000.0


def test_a_computed_gamma0_follows_the_target_it_was_solved_for(page, api):
    fill_launch(page, name="retarget", range_m="11000")
    page.click("#compute-pitch")
    expect(page.locator("#pitch")).to_have_value(PITCH_11KM)
    page.fill("#range", "9000")  # a new target: the old gamma0 is not kept silently
    expect(page.locator("#pitch")).to_have_value("")
    page.click("#save-config")
    expect(page.locator("#derived")).to_contain_text("solved from 9,000 m on the low branch")
    stored = next(c for c in api.get("/configs").json() if c["name"] == "retarget")
    assert stored["range_m"] == 9_000.0 and stored["pitch_rad"] is None
    assert stored["derived"]["pitch_solved"] and stored["derived"]["pitch_rad"] < 0.45
    page.fill("#pitch", "0.6")  # typed: taken as entered, with the range as its target
    page.click("#save-config")
    expect(page.locator("#derived")).to_contain_text("as entered")
    page.fill("#range", "9500")
    expect(page.locator("#pitch")).to_have_value("0.6")


def test_a_refused_value_says_the_unit_flies_what_was_saved(page):
    fill_launch(page, name="refused", range_m="11000")
    page.click("#save-config")
    expect(page.locator("#derived")).to_contain_text("solved from 11,000 m")
    page.fill("#range", "40000")
    page.click("#save-config")
    expect(page.locator("#form-status")).to_contain_text("beyond reach")
    expect(page.locator("#derived")).to_contain_text("Not saved: the form differs")
    expect(page.locator("#derived")).to_contain_text("solved from 11,000 m")


def test_the_api_docs_work_offline(page, server):
    page.goto(server + "/docs")
    expect(page.locator(".swagger-ui .info .title")).to_contain_text("OCS Bench", timeout=15_000)
    expect(page.locator(".opblock-tag", has_text="device")).to_be_visible()


def test_an_unreachable_range_says_why(page):
    fill_launch(page, name="too far", range_m="40000")
    page.click("#run")
    expect(page.locator("#form-status")).to_contain_text("beyond reach")
    expect(page.locator("#form-status")).not_to_contain_text("Error")
    expect(page.locator("#run")).to_be_enabled()


def test_monte_carlo_flies_the_configured_launch_and_says_so(page):
    fill_launch(page, name="dispersion", range_m="11000")
    page.fill("#mc-flights", "600")
    page.fill("#mc-sigma", "4")
    page.click("#mc-start")
    expect(page.locator("#mc-status")).to_contain_text("finished", timeout=60_000)
    expect(page.locator("#mc-launch")).to_contain_text(f"γ0 {PITCH_11KM} rad")
    expect(page.locator("#mc-launch")).to_contain_text("solved for 11,000 m")
    expect(page.locator("#mc-launch")).to_contain_text("reference wind 10 m/s")
    expect(page.locator("#mc-stats tbody tr")).to_have_count(2)
    expect_ink(page, "#chart-mc canvas")
    assert page.locator("#mc-progress").evaluate("p => p.value") == 1
    page.locator("#montecarlo").screenshot(path=str(ARTIFACTS / "dashboard-montecarlo.png"))


def test_a_reload_reopens_the_configuration(page):
    fill_launch(page, name="kept", range_m="10200", wind="7", reference="6")
    page.click("#save-config")
    expect(page.locator("#form-status")).to_have_text(SAVED)
    page.reload()
    expect(page.locator("#config-name")).to_have_value("kept")
    expect(page.locator("#range")).to_have_value("10200")
    expect(page.locator("#reference-wind")).to_have_value("6")
    expect(page.locator("#config-state")).to_have_text("draft")


def test_table2_is_the_papers_sweep_and_says_so(page):
    page.click("#compute-table2")
    expect_ink(page, "#chart-table2 canvas", timeout_ms=30_000)
    expect(page.locator("#table2 h2")).to_contain_text("γ0 0.785 rad, reference wind 10 m/s")
    expect(page.locator("#chart-table2")).to_contain_text("the study's sweep")
    # The chart's numbers as a table too (a text alternative): the study's nine rows.
    rows = page.locator("#table2-rows tbody tr")
    expect(rows).to_have_count(len(PAPER_TABLE2))
    for row, (deviation, uncorrected, corrected) in zip(rows.all(), PAPER_TABLE2, strict=True):
        cells = [td.inner_text() for td in row.locator("td").all()]
        assert cells[0] == f"{deviation:,.0f}" and cells[3:] == [
            f"{uncorrected:,.0f}",
            f"{corrected:,.0f}",
        ]


@pytest.mark.scene
def test_the_scene_shows_the_run_in_the_dashboard(page):
    frame = page.frame_locator("#scene-frame")
    frame.locator("canvas").first.wait_for(timeout=30_000)
    fill_launch(page, name="scene", range_m="", pitch="0.785", wind="22")
    page.click("#run")
    expect(page.locator("#scope-status")).to_contain_text("landed at", timeout=30_000)
    # The scene plays the flight at 10x real time too (~6 s); software WebGL on a busy
    # machine can take longer to draw it: look again until it is there (20 s at most).
    for _ in range(40):
        page.wait_for_timeout(500)
        png = page.locator("#scene-frame").screenshot()
        red, blue = colour_pixels(png, (214, 40, 57)), colour_pixels(png, (31, 95, 191))
        if red > 200 and blue > 50:
            break
    (ARTIFACTS / "dashboard-scene.png").write_bytes(png)
    assert red > 200, "the rocket's path (red) is not drawn"
    assert blue > 50, "the reference path (blue) is not drawn"


def test_a_weathercocking_rocket_is_prepared_under_its_wind_model(page, api):
    from sim import solve_pitch

    fill_launch(page, name="weathercock", range_m="11000", reference="10")
    page.click("#compute-pitch")
    expect(page.locator("#pitch")).to_have_value(PITCH_11KM)
    page.select_option("#wind-model", "relative")  # gamma0 was solved under the other model
    expect(page.locator("#pitch")).to_have_value("")
    expect(page.locator("#pitch-info")).to_contain_text("γ0 cleared")
    page.click("#compute-pitch")
    relative = f"{solve_pitch(11_000.0, 10.0, wind_model='relative').pitch_rad:.6f}"
    expect(page.locator("#pitch")).to_have_value(relative)
    expect(page.locator("#pitch-info")).to_contain_text("air-relative wind model")
    expect(page.locator("#derived")).to_contain_text("under the air-relative wind model")
    stored = next(c for c in api.get("/configs").json() if c["name"] == "weathercock")
    assert (stored["wind_model"], stored["reference_wind_model"]) == ("relative", None)
    # The RM keeps the study's model: the rocket's choice no longer moves gamma0.
    page.select_option("#reference-wind-model", "study")
    expect(page.locator("#pitch")).to_have_value("")
    page.click("#compute-pitch")
    expect(page.locator("#pitch")).to_have_value(PITCH_11KM)
    page.select_option("#wind-model", "study")
    expect(page.locator("#pitch")).to_have_value(PITCH_11KM)  # not its model: kept
    page.select_option("#wind-model", "relative")
    page.check("#correction")
    page.click("#run")
    expect(page.locator("#scope-status")).to_contain_text("landed at", timeout=30_000)
    expect(page.locator("#runs tbody tr").first).to_contain_text("on (air-rel./study)")
    page.click("#push")
    page.click("#push-confirm")
    expect(page.locator("#device-message")).to_contain_text("committed", timeout=15_000)
    assert api.get("/device").json()["holds"]["reference_wind_model"] == "study"
    page.click("#verify")
    expect(page.locator("#unit-state")).to_contain_text("Verified", timeout=30_000)
    with page.context.expect_page() as popup:
        page.locator("#record-link").click()
    sheet = popup.value
    expect(sheet.locator("#launch")).to_contain_text(
        "rocket: air-relative (the body turns into the wind); reference model: the study's"
    )
    sheet.close()
    page.reload()  # what the form shows comes back from the server
    expect(page.locator("#wind-model")).to_have_value("relative")
    expect(page.locator("#reference-wind-model")).to_have_value("study")
