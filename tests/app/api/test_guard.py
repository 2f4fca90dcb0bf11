"""The server's door (app/guard.py), in both modes: Host allow-list, Origin check,
JSON-only bodies of a bounded size, security headers, the token link."""

import json

import pytest
from fastapi.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from app.main import create_app
from app.settings import Settings

TOKEN = "field+token/with%odd&chars-0123"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
CONFIG = {"name": "c", "pitch_rad": 0.6, "wind_mps": 5.0}


@pytest.fixture
def lan_client(tmp_path):
    settings = Settings(host="0.0.0.0", token=TOKEN, database_url=f"sqlite:///{tmp_path}/db")
    with TestClient(create_app(settings)) as c:
        yield c


@pytest.fixture(params=["loopback", "lan"])
def any_client(request, client, lan_client):
    c = client if request.param == "loopback" else lan_client
    c.headers.update(AUTH)
    return c


def test_an_unknown_host_is_400_and_changes_nothing(any_client):
    r = any_client.post("/api/v1/configs", json=CONFIG, headers={"Host": "attacker.example"})
    assert r.status_code == 400 and r.json()["detail"].startswith("host: 'attacker.example'")
    assert any_client.get("/api/v1/configs").json() == []
    r = any_client.get("/api/v1/health", headers={"Host": "attacker.example:8000"})
    assert r.status_code == 400  # reads too: a rebound name reads nothing


def test_loopback_names_are_hosts(client):
    for host in ("127.0.0.1:8000", "localhost:8000", "[::1]:8000"):
        assert client.get("/api/v1/health", headers={"Host": host}).status_code == 200


def test_a_cross_site_request_is_403(any_client):
    writes = [
        ("POST", "/api/v1/device/verify"),
        ("POST", "/api/v1/configs"),
        ("DELETE", "/api/v1/scene/runs"),
        ("PUT", "/api/v1/configs/1"),
    ]
    for method, path in writes:
        r = any_client.request(
            method, path, json=CONFIG, headers={"Origin": "http://attacker.example"}
        )
        assert r.status_code == 403 and r.json()["detail"].startswith("origin:")
    r = any_client.post("/api/v1/configs", json=CONFIG, headers={"Origin": "null"})
    assert r.status_code == 403
    assert any_client.get("/api/v1/configs").json() == []


def test_the_servers_own_origin_passes_127_and_localhost_alike(client):
    headers = {"Host": "127.0.0.1:8000", "Origin": "http://localhost:8000"}
    assert client.post("/api/v1/configs", json=CONFIG, headers=headers).status_code == 201
    headers["Origin"] = "http://localhost:9999"  # another port is another site
    assert client.post("/api/v1/configs", json=CONFIG, headers=headers).status_code == 403


def test_no_origin_passes_scripts_and_curl(client):
    assert client.post("/api/v1/configs", json=CONFIG).status_code == 201


def test_a_cross_site_websocket_is_refused_at_the_handshake(any_client):
    with (
        pytest.raises(WebSocketDisconnect) as info,
        any_client.websocket_connect(
            "/api/v1/runs/1/stream", headers={"Origin": "http://attacker.example"}
        ) as ws,
    ):
        ws.receive_json()
    assert info.value.code == 1008


def test_a_websocket_without_the_token_is_accepted_then_closed_4401(lan_client):
    with (
        pytest.raises(WebSocketDisconnect) as info,
        lan_client.websocket_connect(
            "/api/v1/runs/1/stream", headers={"Origin": "http://testserver"}
        ) as ws,
    ):
        ws.receive_json()
    assert info.value.code == 4401


def test_bodies_are_json_only(any_client):
    r = any_client.post(
        "/api/v1/device/verify", content="{}", headers={"Content-Type": "text/plain"}
    )
    assert r.status_code == 415 and r.json()["detail"].startswith("content-type:")
    r = any_client.post("/api/v1/configs", data={"name": "x"})  # a form
    assert r.status_code == 415
    assert any_client.post("/api/v1/device/self-test").status_code in (200, 409)  # no body: fine


def test_a_large_body_is_413(tmp_path):
    settings = Settings(database_url=f"sqlite:///{tmp_path}/db", max_body_bytes=4096)
    with TestClient(create_app(settings)) as c:
        r = c.post("/api/v1/configs", json={**CONFIG, "notes": "x" * 5000})
        assert r.status_code == 413 and "at most 4,096 bytes" in r.json()["detail"]
        # the same body chunked (no Content-Length): counted as it arrives, and 413 too
        text = json.dumps({**CONFIG, "notes": "x" * 5000}).encode()
        pieces = (text[i : i + 1000] for i in range(0, len(text), 1000))
        r = c.post("/api/v1/configs", content=pieces, headers={"Content-Type": "application/json"})
        assert r.status_code == 413 and "at most 4,096 bytes" in r.json()["detail"]
        assert r.headers["x-content-type-options"] == "nosniff"
        assert c.get("/api/v1/configs").json() == []


def test_security_headers_on_every_answer(any_client):
    for path in ("/", "/api/v1/health", "/api/v1/runs/999"):
        headers = any_client.get(path).headers
        assert headers["x-content-type-options"] == "nosniff"
        assert headers["referrer-policy"] == "no-referrer"
        assert headers["content-security-policy"] == "frame-ancestors 'self'"


def test_the_token_link_sets_an_httponly_cookie_and_cleans_the_address(lan_client):
    from urllib.parse import quote

    lan_client.headers.pop("Authorization", None)
    r = lan_client.get(f"/?token={quote(TOKEN, safe='')}", follow_redirects=False)
    assert r.status_code == 303 and r.headers["location"] == "/"
    cookie = r.headers["set-cookie"]
    assert "HttpOnly" in cookie and "SameSite=Strict" in cookie and TOKEN not in cookie
    assert lan_client.get("/api/v1/health").status_code == 200  # the quoted cookie works
    lan_client.cookies.clear()
    r = lan_client.get("/?token=wrong-token-wrong", follow_redirects=False)
    assert r.status_code == 200 and "set-cookie" not in r.headers  # the page; no cookie


def test_the_api_description_needs_the_token_on_the_network(lan_client):
    lan_client.headers.pop("Authorization", None)
    assert lan_client.get("/openapi.json").status_code == 401
    assert lan_client.get("/docs").status_code == 401
    assert lan_client.get("/openapi.json", headers=AUTH).status_code == 200


def test_the_token_link_leads_only_to_a_path_on_this_server(lan_client):
    from urllib.parse import quote

    lan_client.headers.pop("Authorization", None)
    for path in ("//evil.example/", "/\\evil.example/", "///evil.example/x"):
        r = lan_client.get(
            f"http://testserver{path}?token={quote(TOKEN, safe='')}", follow_redirects=False
        )
        assert r.status_code == 303, path
        location = r.headers["location"]
        assert location.startswith("/") and not location.startswith(("//", "/\\")), location


def test_control_characters_in_the_path_are_400(any_client):
    from urllib.parse import quote

    for path in ("/%0D%0ASet-Cookie:%20x=1", "/api/v1/runs/1%00", f"/%0A?token={quote(TOKEN)}"):
        r = any_client.get(path, follow_redirects=False)
        assert r.status_code == 400, path
        assert r.json()["detail"] == "path: control characters (CR, LF, NUL…) are not allowed"
        assert r.headers["x-content-type-options"] == "nosniff"


def test_two_host_headers_are_400(any_client):
    r = any_client.get("/api/v1/health", headers=[("host", "127.0.0.1"), ("host", "evil.example")])
    assert r.status_code == 400 and r.json()["detail"] == "host: one Host header, not several"


def test_head_needs_what_get_needs(lan_client):
    lan_client.headers.pop("Authorization", None)
    for path in ("/openapi.json", "/redoc", "/docs", "/api/v1/configs"):
        assert lan_client.head(path).status_code == 401, path
        assert lan_client.get(path).status_code == 401, path
    assert lan_client.head("/openapi.json", headers=AUTH).status_code == 200


def test_options_on_an_api_path_says_its_methods(any_client):
    r = any_client.options("/api/v1/configs/7")
    assert r.status_code == 204 and r.headers["allow"] == "DELETE, GET, HEAD, OPTIONS, PUT"
    assert "access-control-allow-origin" not in r.headers  # (no CORS: cross-site is closed)
    r = any_client.options("/api/v1/no-such-thing")
    assert r.status_code == 404 and r.json()["detail"] == "/api/v1/no-such-thing: no such API path"


def test_a_json_syntax_error_is_said_in_words(any_client):
    r = any_client.post(
        "/api/v1/configs", content=b'{"name": "x",, }', headers={"Content-Type": "application/json"}
    )
    assert r.status_code == 422
    assert r.json()["detail"] == (
        "body: not valid JSON at character 13 (expecting property name enclosed in double quotes)"
    )
