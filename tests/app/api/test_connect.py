"""Connecting a phone: the dashboard's links on this network, with the generated
token (never a user-set one), and a QR code of each."""

from fastapi.testclient import TestClient

from app.connect import qr_svg
from app.main import create_app
from app.settings import Settings


def test_on_loopback_there_is_no_link_and_the_note_says_how(client):
    r = client.get("/api/v1/connect").json()
    assert r["links"] == [] and "--host 0.0.0.0" in r["note"]
    assert client.get("/api/v1/connect/0/qr.svg").status_code == 404


def test_on_the_network_each_address_has_a_link_with_the_generated_token(tmp_path):
    app = create_app(Settings(host="0.0.0.0", port=8123, database_url=f"sqlite:///{tmp_path}/db"))
    token = app.state.token
    with TestClient(app) as c:
        assert c.get("/api/v1/connect").status_code == 401  # behind the token like all
        r = c.get(f"/api/v1/connect?token={token}").json()
        assert r["links"], "this machine has a non-loopback IPv4 address"
        for link in r["links"]:
            assert link["url"] == f"http://{link['address']}:8123/?token={token}"
            assert link["token_included"] and not link["address"].startswith("127.")
        svg = c.get(f"/api/v1/connect/0/qr.svg?token={token}")
        assert svg.status_code == 200 and svg.headers["content-type"] == "image/svg+xml"
        assert svg.content == qr_svg(r["links"][0]["url"]) and b"<svg" in svg.content
        n = len(r["links"])
        assert c.get(f"/api/v1/connect/{n}/qr.svg?token={token}").status_code == 404


def test_a_token_set_by_the_user_is_never_echoed(tmp_path):
    token = "a-token-set-by-the-user-0123456789"
    settings = Settings(host="0.0.0.0", token=token, database_url=f"sqlite:///{tmp_path}/db")
    with TestClient(create_app(settings)) as c:
        answer = c.get("/api/v1/connect", headers={"Authorization": f"Bearer {token}"})
        assert answer.headers["cache-control"] == "no-store"
        r = answer.json()
        assert r["links"], "this machine has a non-loopback IPv4 address"
        assert all(not link["token_included"] and token not in link["url"] for link in r["links"])
        assert "OCS_TOKEN is not shown" in r["note"]
