def test_health(client):
    assert client.get("/api/v1/health").json() == {"status": "ok"}


def test_the_icon_a_browser_asks_for_on_its_own_is_served(client):
    """/favicon.ico (asked by every browser, whatever the page links) is the page's icon,
    not a 404 in every log."""
    for path in ("/favicon.ico", "/favicon.svg"):
        r = client.get(path)
        assert r.status_code == 200, path
        assert r.headers["content-type"].startswith("image/svg+xml")
        assert r.text.startswith("<svg")
