"""Monte Carlo in the dashboard: a progress bar that moves steadily through a
10,000-case study with the time left, and the histogram's numbers as a table."""

from __future__ import annotations

import re

from playwright.sync_api import expect

from .conftest import type_launch
from .test_field_layout import small_targets

TIMEOUT = {"timeout": 120_000}

# Every value the progress bar shows, as the page draws it (not as a test polls it).
WATCH = """() => { window.seenProgress = new Set(); window.seenStatus = new Set();
  const bar = document.getElementById('mc-progress');
  const status = document.getElementById('mc-status');
  const look = () => { window.seenProgress.add(bar.value);
                       window.seenStatus.add(status.textContent);
                       if (window.seenProgress.size < 10000) requestAnimationFrame(look); };
  look(); }"""


def test_a_10000_case_study_shows_a_steady_progress_with_the_time_left(page):
    expect(page.locator("#chip-device")).to_contain_text("connected", timeout=20_000)
    type_launch(page)
    page.fill("#mc-flights", "10000")
    page.evaluate(WATCH)
    page.click("#mc-start")
    expect(page.locator("#mc-status")).to_contain_text(
        re.compile(r"about \d+ (s|min) left"), **TIMEOUT
    )
    expect(page.locator("#mc-status")).to_contain_text("finished", **TIMEOUT)
    said = page.evaluate("[...window.seenStatus]")
    # Before the first case is flown it says so, not "0 %, estimating the time left".
    assert any(re.fullmatch(r"study \d+: starting, no case of 10,000 flown yet", t) for t in said)
    assert not any(" 0 % of" in t for t in said), said
    seen = sorted(page.evaluate("[...window.seenProgress]"))
    inside = [v for v in seen if 0 < v < 1]
    assert len(inside) >= 10, seen
    # The histogram's numbers: every case counted once, with and without correction.
    assert not small_targets(page)  # (its summary was 19 px high)
    page.click("#mc-numbers summary")
    rows = page.locator("#mc-bins tr")
    expect(rows.first).to_be_visible()
    cells = [r.split("\t") for r in rows.all_inner_texts()]
    without = sum(int(c[2].replace(",", "")) for c in cells)
    with_ = sum(int(c[3].replace(",", "")) for c in cells)
    assert without == with_ == 10_000
    edges = [(float(c[0].replace(",", "")), float(c[1].replace(",", ""))) for c in cells]
    assert all(lo < hi for lo, hi in edges) and edges == sorted(edges)
