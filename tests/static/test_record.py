"""The launch record as an operator reads it on a phone and prints it: every cell of
the parameter table inside the page, and each printed page naming the record."""

from __future__ import annotations

import io
import re

import pypdf
from playwright.sync_api import expect

from .conftest import PHONE, open_page, shot

TIMEOUT = {"timeout": 30_000}
LAUNCH = {
    "name": "record on a phone",
    "range_m": 11_000.0,
    "wind_mps": 8.0,
    "reference_wind_mps": 10.0,
    "notes": "site B, motor lot 7",
}

# Cells that reach past the article's right edge (cut), and cells whose text wraps.
CELLS = """() => { const edge = document.getElementById('record').getBoundingClientRect().right;
  const cells = [...document.querySelectorAll('#parameters td')];
  const lines = td => { const r = document.createRange(); r.selectNodeContents(td);
    return new Set([...r.getClientRects()].map(q => Math.round(q.top))).size; };
  return { cut: cells.filter(td => td.getBoundingClientRect().right > edge + 0.5)
                     .map(td => td.textContent),
           wrapped: cells.filter(td => td.cellIndex === 0 && lines(td) > 1)
                         .map(td => td.textContent) }; }"""


def verified_record(api) -> dict:
    config = api.post("/configs", json=LAUNCH).json()
    assert api.post("/device/push", json={"config_id": config["id"]}).status_code == 200
    assert api.post("/device/verify", json={}).json()["ok"]
    return api.get(f"/configs/{config['id']}").json()


def test_the_record_fits_a_phone_and_every_printed_page_names_it(browser, server, api):
    config = verified_record(api)
    context, page = open_page(browser, server, viewport=PHONE)
    try:
        page.goto(f"{server}/record.html?config={config['id']}")
        expect(page.locator("#crc")).to_contain_text("0x", **TIMEOUT)
        width = page.evaluate("document.documentElement.scrollWidth")
        assert width <= PHONE["width"], f"the record scrolls sideways: {width} px"
        cells = page.evaluate(CELLS)
        assert cells["cut"] == [] and cells["wrapped"] == []
        # Each stacked row titled by its parameter, its other cells named: the curve's
        # index range in one piece.
        row = page.locator("#parameters tbody tr", has_text="thrust_curve")
        assert (
            page.evaluate(
                "getComputedStyle(document.querySelector('#parameters tbody tr')).display"
            )
            == "flex"
        )
        expect(row.locator("td.title")).to_have_text("thrust_curve")
        expect(row.locator("td").first).to_have_attribute("data-label", "#")
        expect(row.locator("td").first).to_have_text(re.compile(r"^\d+–\d+$"))
        shot(page, "launch-record-phone")

        page.set_viewport_size({"width": 1400, "height": 900})  # as printed: a table
        assert page.evaluate(CELLS) == {"cut": [], "wrapped": []}
        assert (
            page.evaluate(
                "getComputedStyle(document.querySelector('#parameters tbody tr')).display"
            )
            == "table-row"
        )
        pdf = pypdf.PdfReader(io.BytesIO(page.pdf(format="A4")))
        crc = api.get(f"/configs/{config['id']}/record").json()["crc32"]
        title = (
            f"Launch record: configuration #{config['id']} “{LAUNCH['name']}”, "
            f"revision {config['revision']}, block CRC32 {crc}"
        )
        pages = [p.extract_text().replace("ﬁ", "fi") for p in pdf.pages]
        assert 1 <= len(pages) <= 2  # the signature on page 1 or 2
        for k, text in enumerate(pages, 1):
            assert title in text and f"page {k} of {len(pages)}" in text, text[:200]
    finally:
        context.close()
