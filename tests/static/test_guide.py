"""The manual in a phone's browser, from the dashboard's link: it opens, and its own
search (no internet) finds a task."""

from __future__ import annotations

import pytest
from playwright.sync_api import expect

from app import manual
from tests.live_server import serve

from .conftest import PHONE, open_page


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """A server started once the manual is built (it mounts /guide/ if it is)."""
    manual.ensure_site()
    with serve(tmp_path_factory.mktemp("guide") / "ocs.sqlite3") as url:
        yield url


def test_a_panels_link_opens_its_page_and_search_finds_a_task(browser, server):
    errors: list[str] = []
    context, page = open_page(browser, server, viewport=PHONE, errors=errors)
    try:
        link = page.locator("#montecarlo .guide-link")
        expect(link).to_have_attribute("href", "/guide/tasks/monte-carlo/")
        with context.expect_page() as opened:
            link.click()
        guide = opened.value
        guide.on("pageerror", lambda exc: errors.append(str(exc)))
        expect(guide.locator("h1")).to_contain_text("Monte Carlo dispersion", timeout=15_000)
        guide.goto(server + "/guide/")
        guide.locator("label[for='__search']").first.click()
        guide.locator("input[data-md-component='search-query']").fill("flash the Due")
        results = guide.locator(".md-search-result__item")
        expect(results.first).to_be_visible(timeout=15_000)
        expect(guide.locator(".md-search-result")).to_contain_text("Flashing")
    finally:
        context.close()
    assert not errors, errors
