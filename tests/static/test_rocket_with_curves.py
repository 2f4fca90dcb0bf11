"""A server flying the operator's own rocket (`serve --vehicle`): the
example vehicle's thrust and drag curves and its charge temperature, through the
dashboard's whole task at desktop and phone sizes, and the charge done wrong."""

from __future__ import annotations

import re

import pytest
from playwright.sync_api import expect

from app.resources import EXAMPLES_DIR
from tests.live_server import serve

from .conftest import DESKTOP, PHONE, expect_ink, fill_launch, open_page, shot

EXAMPLE = EXAMPLES_DIR / "rocket-with-curves.toml"


@pytest.fixture(scope="module")
def curves_server(tmp_path_factory):
    database = tmp_path_factory.mktemp("curves") / "ocs.sqlite3"
    with serve(database, vehicle_file=EXAMPLE) as url:
        yield url


@pytest.mark.parametrize("viewport", [DESKTOP, PHONE], ids=["desktop", "phone"])
def test_a_warm_charge_of_the_example_rocket_is_pushed_verified_and_recorded(
    browser, curves_server, viewport
):
    errors: list[str] = []
    context, page = open_page(browser, curves_server, viewport=viewport, errors=errors)
    try:
        expect(page.locator("#charge-info")).to_contain_text(
            "0.3 % faster per °C above 15 °C"
        )  # the server's vehicle, said under the field
        name = f"warm {viewport['width']}"
        fill_launch(page, name=name, wind="10", reference="")
        page.fill("#charge-temperature", "35")
        page.click("#compute-pitch")
        # (two solves with the curves, and the save of the field left first: on a loaded
        # machine more than the default 5 s)
        expect(page.locator("#form-status")).to_contain_text(
            "γ0 computed and saved", timeout=15_000
        )
        expect(page.locator("#derived")).to_contain_text("the charge at 35 °C")
        page.click("#push")
        expect(page.locator("#push-preview")).to_be_visible(timeout=15_000)
        page.click("#push-confirm")
        expect(page.locator("#device-message")).to_contain_text("committed", timeout=30_000)
        thrust = page.locator("#readback tbody tr", has_text="thrust_curve")
        expect(thrust).to_contain_text("10 points, all 121 values")
        expect(page.locator("#readback tbody tr", has_text="drag_curve")).to_contain_text(
            "11 points"
        )
        page.click("#verify")
        expect(page.locator("#device-message")).to_contain_text("verified", timeout=60_000)
        shot(page, f"curves-verified-{viewport['width']}")
        with page.context.expect_page() as popup:
            page.locator("#record-link").click()
        sheet = popup.value
        expect(sheet.locator("#launch")).to_contain_text("35 °C")
        expect(sheet.locator("#launch")).to_contain_text("thrust curve of 10 points")
        expect(sheet.locator("#launch")).to_contain_text("Cd(Mach) of 11 rows")
        sheet.close()

        # Done wrong: a charge the bounds refuse names the field; what flies stays saved.
        page.fill("#charge-temperature", "200")
        page.click("#save-config")
        expect(page.locator("#form-status")).to_contain_text(
            re.compile(r"charge temperature: .*80")
        )
    finally:
        context.close()
    assert not errors, f"JavaScript errors: {errors}"


ENG = EXAMPLES_DIR / "m122-shaped.eng"
CSV = EXAMPLES_DIR / "cd-122mm.csv"


@pytest.mark.parametrize("viewport", [DESKTOP, PHONE], ids=["desktop", "phone"])
def test_the_operators_curve_files_are_read_plotted_pushed_and_verified(
    browser, server, tmp_path, viewport
):
    errors: list[str] = []
    context, page = open_page(browser, server, viewport=viewport, errors=errors)
    try:
        expect(page.locator("#curves-text")).to_have_text("constant thrust; constant Cx")
        fill_launch(page, name=f"own files {viewport['width']}", wind="10", reference="")
        page.click("#save-config")
        expect(page.locator("#form-status")).to_contain_text("saved as #")
        page.set_input_files("#thrust-file", str(ENG))
        expect(page.locator("#thrust-file-info")).to_have_text("sent: m122-shaped.eng")
        expect(page.locator("#curves-text")).to_contain_text(
            "thrust curve: 10 points, burnout 1.75 s"
        )
        page.fill("#drag-form-factor", "2.4242008")
        page.set_input_files("#drag-file", str(CSV))
        expect(page.locator("#curves-text")).to_contain_text("drag curve: 11 rows, Mach 0–3")
        expect_ink(page, "#chart-thrust canvas")
        expect_ink(page, "#chart-drag canvas")
        expect(page.locator("#chart-drag")).to_contain_text("× 2.4242 flown")
        shot(page, f"curves-files-{viewport['width']}")
        page.click("#push")
        expect(page.locator("#push-preview")).to_be_visible(timeout=15_000)
        page.click("#push-confirm")
        expect(page.locator("#device-message")).to_contain_text("committed", timeout=30_000)
        expect(page.locator("#readback tbody tr", has_text="thrust_curve")).to_contain_text(
            "10 points"
        )
        expect(page.locator("#readback tbody tr", has_text="thrust_curve")).to_contain_text(
            re.compile(r"all 121 values, CRC32 0x[0-9A-F]{8}")
        )
        page.click("#verify")
        expect(page.locator("#device-message")).to_contain_text("verified", timeout=60_000)
        with page.context.expect_page() as popup:
            page.locator("#record-link").click()
        sheet = popup.value
        expect(sheet.locator("#launch")).to_contain_text(
            "thrust: m122-shaped.eng; drag: cd-122mm.csv (× 2.4242)"
        )
        sheet.close()

        # Done wrong: a file that does not parse is refused by name and line, and the
        # saved configuration keeps the curve it had (still pushed and verified).
        bad = tmp_path / "broken.eng"
        bad.write_text(ENG.read_text().replace("0.60 24669", "0.10 24669"))
        page.set_input_files("#thrust-file", str(bad))
        expect(page.locator("#form-status")).to_contain_text(
            "thrust curve: broken.eng: line 9: time 0.1 s is not after 0.2 s"
        )
        expect(page.locator("#thrust-file-info")).to_have_text("sent: m122-shaped.eng")
        expect(page.locator("#config-state")).to_have_text("verified")
        # Removing a curve is an edit: the server's constant motor again, a draft.
        page.click("#thrust-file-clear")
        expect(page.locator("#curves-text")).to_contain_text("constant thrust")
        expect(page.locator("#config-state")).to_have_text("draft")
        page.reload()  # what is saved comes back with the page
        expect(page.locator("#drag-file-info")).to_have_text("sent: cd-122mm.csv")
        expect(page.locator("#thrust-file-info")).to_have_text("none: the server's vehicle")
        expect(page.locator("#drag-form-factor")).to_have_value("2.4242008")
        # Removing the drag file takes its form factor with it (it scaled that file).
        page.click("#drag-file-clear")
        expect(page.locator("#curves-text")).to_have_text("constant thrust; constant Cx")
        expect(page.locator("#drag-form-factor")).to_have_value("")
        expect(page.locator("#derived")).not_to_contain_text("Not saved")
    finally:
        context.close()
    assert not errors, f"JavaScript errors: {errors}"
