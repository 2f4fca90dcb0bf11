"""Two editors of one configuration (two pages, or a page and a script): the second
save of a version changed since is not written; the page says so where the form is
and lets the operator reload that version or overwrite it."""

from __future__ import annotations

import re
import time

import httpx
import pytest
from playwright.sync_api import expect

from .conftest import DESKTOP, PHONE, fill_launch, open_page

SIZES = [pytest.param(PHONE, id="phone"), pytest.param(DESKTOP, id="desktop")]


@pytest.mark.parametrize("viewport", SIZES)
def test_a_stale_save_is_refused_then_reloaded_or_overwritten(browser, server, viewport):
    ctx_a, a = open_page(browser, server, viewport=viewport)
    fill_launch(a, name=f"shared {viewport['width']}")
    a.click("#save-config")
    expect(a.locator("#form-status")).to_contain_text("saved as #")
    config_id = int(a.locator("#form-status").inner_text().split("#")[1].split()[0])
    ctx_b = browser.new_context(viewport=viewport)
    ctx_b.add_init_script(f"localStorage.setItem('ocs.config', '{config_id}')")
    b = ctx_b.new_page()
    b.goto(server + "/")
    expect(b.locator("#config-name")).to_have_value(f"shared {viewport['width']}")
    with httpx.Client(base_url=server + "/api/v1") as api:

        def wind() -> float:
            return api.get(f"/configs/{config_id}").json()["wind_mps"]

        b.fill("#wind", "14")  # B edits the version it read...
        a.fill("#wind", "12")  # ...while A edits and saves the same one
        a.click("#save-config")
        deadline = time.monotonic() + 15  # (the status said "saved as" already: the server)
        while wind() != 12.0:
            assert time.monotonic() < deadline, "A's save did not land"
            time.sleep(0.1)
        b.click("#save-config")
        conflict = b.locator("#config-conflict")
        expect(conflict).to_be_visible()
        expect(conflict).to_contain_text(f"configuration #{config_id}")
        expect(conflict).to_contain_text("was changed elsewhere at")
        assert wind() == 12.0  # B's edit not written over A's
        b.click("#conflict-overwrite")
        expect(b.locator("#form-status")).to_contain_text("saved over the other edit")
        expect(conflict).to_be_hidden()
        assert wind() == 14.0
        # A holds no edit of its own: its form follows B's version, and says so
        expect(a.locator("#wind")).to_have_value("14", timeout=10_000)
        expect(a.locator("#form-status")).to_contain_text("was changed elsewhere at")
        # A edits while a script edits the same version: A's save is the stale one
        a.fill("#wind", "9")
        etag = api.get(f"/configs/{config_id}").json()["etag"]
        body = {**api.get(f"/configs/{config_id}").json(), "wind_mps": 5.0, "based_on": etag}
        script = {
            k: body[k]
            for k in ("name", "range_m", "wind_mps", "reference_wind_mps", "correction", "based_on")
        }
        assert api.put(f"/configs/{config_id}", json=script).status_code == 200
        a.click("#save-config")
        expect(a.locator("#config-conflict")).to_be_visible()
        assert wind() == 5.0
        a.click("#conflict-reload")
        expect(a.locator("#wind")).to_have_value("5")
        expect(a.locator("#config-conflict")).to_be_hidden()
        assert wind() == 5.0
        overflow = a.evaluate("document.documentElement.scrollWidth > window.innerWidth")
        assert not overflow, "the page scrolls sideways"
    ctx_a.close()
    ctx_b.close()


def test_saves_asked_before_a_reload_write_nothing_over_the_version_reloaded(browser, server):
    """The page saw the script's edit (the conflict shown) while the operator was still
    typing; leaving the field and Save asked for two saves, the first on its way when
    the operator chose to reload. The second, queued, is thrown away with the edits:
    it would have been based on the version just reloaded, and written over it."""
    ctx, a = open_page(browser, server, viewport=DESKTOP)
    try:
        fill_launch(a, name="queued saves")
        a.click("#save-config")
        expect(a.locator("#form-status")).to_have_text(re.compile(r"^saved as #\d+ \(draft\)$"))
        config_id = int(a.locator("#form-status").inner_text().split("#")[1].split()[0])
        with httpx.Client(base_url=server + "/api/v1") as api:
            a.fill("#wind", "9")  # typing, not left yet
            saved = api.get(f"/configs/{config_id}").json()
            script = {k: saved[k] for k in ("name", "range_m", "reference_wind_mps")}
            edited = {**script, "wind_mps": 5.0, "based_on": saved["etag"]}
            assert api.put(f"/configs/{config_id}", json=edited).status_code == 200
            expect(a.locator("#config-conflict")).to_be_visible(timeout=20_000)  # polled
            held, sent = [], []

            def hold_the_first(route):
                body = route.request.post_data_json
                sent.append(body["wind_mps"])
                if len(sent) == 1:
                    held.append(route)  # on its way while the operator reloads
                else:
                    route.continue_()

            a.route(
                f"**/api/v1/configs/{config_id}",
                lambda route: (
                    hold_the_first(route) if route.request.method == "PUT" else route.continue_()
                ),
            )
            a.click("#save-config")  # leaving the field saves, and so does the button
            deadline = time.monotonic() + 10
            while not held:
                assert time.monotonic() < deadline, "the page sent no save"
                a.wait_for_timeout(50)
            a.click("#conflict-reload")
            expect(a.locator("#wind")).to_have_value("5")
            status = a.locator("#form-status")
            expect(status).to_contain_text("reloaded configuration")
            with a.expect_response(lambda r: r.request.method == "PUT") as refused:
                held[0].continue_()  # refused (an old version), and the queued one...
            assert refused.value.status == 409
            a.evaluate("() => new Promise((done) => setTimeout(done, 100))")  # (its answer read)
            expect(status).to_contain_text("reloaded configuration")  # not the refusal
            a.fill("#wind", "7")  # ...is behind this edit's saves, which land
            a.click("#save-config")
            expect(a.locator("#form-status")).to_have_text(re.compile(r"^saved as #\d+"))
            assert sent[0] == 9.0 and 9.0 not in sent[1:], sent
            assert api.get(f"/configs/{config_id}").json()["wind_mps"] == 7.0
    finally:
        ctx.close()
