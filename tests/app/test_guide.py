"""The manual: its generated reference pages are current, `mkdocs build --strict` builds
it (no broken link or anchor) into a site that loads nothing from elsewhere, the server
serves it at /guide/ under the dashboard's rules, and every panel's link to it leads to
a page it has."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from app import manual
from app.main import create_app
from app.resources import STATIC_DIR
from app.settings import Settings

ROOT = Path(__file__).resolve().parents[2]
TOKEN = "guide-token-0123456789abcdef"


def test_the_generated_reference_pages_are_current():
    for path, text in manual.pages().items():
        assert str(ROOT) not in text, f"{path.name} names this clone's folder"
        assert path.read_text(encoding="utf-8") == text, (
            f"{path.relative_to(ROOT)} is stale: python -m app.manual"
        )


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The manual built as `make guide` builds it (strict), in a folder of its own."""
    folder = tmp_path_factory.mktemp("guide")
    built = manual.build_site(folder)
    assert built.returncode == 0, built.stdout + built.stderr
    return folder


def test_the_site_works_offline(site):
    """No web font, script, style sheet or image from elsewhere; search is built in."""
    pages = list(site.rglob("*.html"))
    assert len(pages) >= 20
    for page in pages:
        html = page.read_text(encoding="utf-8")
        outside = re.findall(r'<(?:script|img|link)\b[^>]*\b(?:src|href)="(https?:)?//', html)
        assert not outside, f"{page.relative_to(site)} loads something from elsewhere"
        assert "fonts.googleapis" not in html
    assert (site / "search" / "search_index.json").is_file()


def test_each_panel_links_to_a_page_the_manual_has(site):
    html = (STATIC_DIR / "index.html").read_text(encoding="utf-8")
    links = re.findall(r'<a class="guide-link" href="/guide/([^"]*)"', html)
    panels = re.findall(r'<section class="card[^"]*" id="([^"]+)"', html)
    assert len(links) >= len(panels) >= 9
    for link in links:
        page = site / link / "index.html"
        assert page.is_file(), f"the dashboard links /guide/{link}, which the manual lacks"


def test_the_server_serves_the_manual_as_it_serves_the_dashboard(tmp_path):
    manual.ensure_site()
    loopback = Settings(database_url=f"sqlite:///{tmp_path}/a.db", scene=False)
    network = Settings(
        host="0.0.0.0", token=TOKEN, database_url=f"sqlite:///{tmp_path}/b.db", scene=False
    )
    for settings in (loopback, network):
        with TestClient(create_app(settings), base_url="http://127.0.0.1:8000") as client:
            dashboard = client.get("/")
            front = client.get("/guide/")
            assert front.status_code == dashboard.status_code == 200
            assert "OCS Bench manual" in front.text
            task = client.get("/guide/tasks/prepare-and-verify/")
            assert task.status_code == 200 and "Prepare and verify a launch" in task.text
            assert client.get("/guide/no-such-page/").status_code == 404
            # the dashboard's headers (its Content-Security-Policy among them)
            assert front.headers.get("content-security-policy") == dashboard.headers.get(
                "content-security-policy"
            )
