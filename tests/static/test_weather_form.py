"""The weather in the dashboard: the operator enters the site's air and
the forecast profile, sees the wind plotted against height, pushes, verifies and
reads the record, at desktop and phone sizes; then does it wrong (a broken profile,
a pressure no site has, a profile and a constant both, a reload)."""

from __future__ import annotations

import pytest
from playwright.sync_api import expect

from app.resources import EXAMPLES_DIR

from .conftest import DESKTOP, PHONE, expect_ink, fill_launch, open_page, shot

FORECAST = EXAMPLES_DIR / "wind-forecast.csv"


@pytest.mark.parametrize("viewport", [DESKTOP, PHONE], ids=["desktop", "phone"])
def test_the_site_and_the_forecast_are_flown_pushed_verified_and_recorded(
    browser, server, tmp_path, viewport
):
    errors: list[str] = []
    context, page = open_page(browser, server, viewport=viewport, errors=errors)
    try:
        fill_launch(page, name=f"hot high site {viewport['width']}", wind="14", reference="")
        page.fill("#site-altitude", "2500")
        page.fill("#ground-temperature", "35")
        page.fill("#ground-pressure", "765")
        page.click("#save-config")
        expect(page.locator("#form-status")).to_contain_text("saved as #")
        expect(page.locator("#site-text")).to_have_text(
            "flies a site at 2,500 m, 35 °C and 765 hPa at the ground"
        )
        page.fill("#reference-wind", "10")
        page.set_input_files("#forecast-file", str(FORECAST))
        expect(page.locator("#forecast-file-info")).to_have_text("sent: wind-forecast.csv")
        expect(page.locator("#reference-wind")).to_have_value("")  # the profile replaces it
        expect(page.locator("#profiles-text")).to_contain_text(
            "forecast (the unit's RM): 6 rows to 4,500 m"
        )
        expect_ink(page, "#chart-wind canvas")
        page.click("#compute-pitch")
        expect(page.locator("#form-status")).to_contain_text("γ0 computed and saved")
        expect(page.locator("#pitch-info")).to_contain_text("reach in the wind profile")
        expect(page.locator("#derived")).to_contain_text("in the forecast wind profile (6 rows)")
        expect(page.locator("#derived")).to_contain_text("in the air of a site at 2,500 m")
        shot(page, f"weather-form-{viewport['width']}")
        page.click("#push")
        expect(page.locator("#push-preview")).to_be_visible(timeout=15_000)
        page.click("#push-confirm")
        expect(page.locator("#device-message")).to_contain_text("committed", timeout=30_000)
        wind_table = page.locator("#readback tbody tr", has_text="reference_wind_profile")
        expect(wind_table).to_contain_text("6 points")
        page.click("#verify")
        expect(page.locator("#device-message")).to_contain_text("verified", timeout=60_000)
        with page.context.expect_page() as popup:
            page.locator("#record-link").click()
        sheet = popup.value
        expect(sheet.locator("#launch")).to_contain_text(
            "the profile wind-forecast.csv (6 rows, 0 m: 6 m/s"
        )
        expect(sheet.locator("#launch")).to_contain_text("2,500 m above sea level, 35 °C, 765 hPa")
        sheet.close()
        # A Monte Carlo study around the forecast, its winds varying along height.
        page.fill("#mc-flights", "200")
        page.fill("#mc-profile-sigma", "3")
        page.click("#mc-start")
        expect(page.locator("#mc-launch")).to_contain_text(
            "the reference wind profile (6 rows), actual winds σ 4 m/s around it and σ 3 m/s "
            "along height (correlated over 1,000 m)",
            timeout=60_000,
        )

        # Done wrong: a broken profile is refused by file and line, the forecast kept.
        bad = tmp_path / "broken.csv"
        bad.write_text("altitude_m,wind_mps\n0,5\n900,45\n")
        page.set_input_files("#forecast-file", str(bad))
        expect(page.locator("#form-status")).to_contain_text(
            "forecast profile: broken.csv: line 3: wind 45 m/s: allowed [-30, 30]"
        )
        expect(page.locator("#forecast-file-info")).to_have_text("sent: wind-forecast.csv")
        expect(page.locator("#config-state")).to_have_text("verified")
        # A pressure no site at 2500 m has: named, and what flies stays saved.
        page.fill("#ground-pressure", "1013")
        page.click("#save-config")
        expect(page.locator("#form-status")).to_contain_text(
            "ground pressure: 1013 hPa is not a pressure at 2500 m"
        )
        expect(page.locator("#derived")).to_contain_text("Not saved")
        page.reload()  # what is saved comes back with the page
        expect(page.locator("#ground-pressure")).to_have_value("765")
        expect(page.locator("#forecast-file-info")).to_have_text("sent: wind-forecast.csv")
        expect(page.locator("#config-state")).to_have_text("verified")
        # A constant and a profile both: the server says which, nothing changes.
        page.fill("#reference-wind", "9")
        page.click("#save-config")
        expect(page.locator("#form-status")).to_contain_text(
            "reference wind, forecast profile: give one of them, not both"
        )
        page.fill("#reference-wind", "")
        # Removing the forecast: the RM flies the measured wind again, a draft.
        page.click("#forecast-file-clear")
        expect(page.locator("#profiles-text")).to_contain_text("the reference: a constant wind")
        expect(page.locator("#config-state")).to_have_text("draft")
        expect(page.locator("#chart-wind")).to_be_hidden()
    finally:
        context.close()
    assert not errors, f"JavaScript errors: {errors}"


@pytest.mark.parametrize("viewport", [DESKTOP, PHONE], ids=["desktop", "phone"])
def test_the_loops_parameters_are_set_kept_and_refused_by_name(browser, server, viewport):
    """The advanced group: k, T and the α limit of a configuration."""
    errors: list[str] = []
    context, page = open_page(browser, server, viewport=viewport, errors=errors)
    try:
        fill_launch(page, name=f"own loop {viewport['width']}")
        page.click("#loop-advanced summary")
        page.fill("#loop-gain", "0.0003")
        page.click("#save-config")
        expect(page.locator("#form-status")).to_contain_text("saved as #")
        expect(page.locator("#loop-text")).to_have_text(
            "flies k 0.0003 rad/m, T 0.2 s, α limit 0.0873 rad"
        )
        page.fill("#loop-alpha-limit", "1")
        page.click("#save-config")
        expect(page.locator("#form-status")).to_contain_text("α limit: at most ")
        expect(page.locator("#loop-alpha-limit")).to_have_attribute("aria-invalid", "true")
        page.reload()  # what is saved comes back, the group open since it is the operator's
        expect(page.locator("#loop-gain")).to_have_value("0.0003")
        expect(page.locator("#loop-alpha-limit")).to_have_value("")
        expect(page.locator("#loop-advanced")).to_have_attribute("open", "")
    finally:
        context.close()
    assert not errors, f"JavaScript errors: {errors}"
