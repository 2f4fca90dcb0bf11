import pytest
from fastapi.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from app.main import create_app
from app.settings import Settings

TOKEN = "s3cret-token-for-the-bench"


@pytest.fixture
def lan_client(tmp_path):
    settings = Settings(host="0.0.0.0", token=TOKEN, database_url=f"sqlite:///{tmp_path}/db")
    with TestClient(create_app(settings)) as c:
        yield c


def test_loopback_needs_no_token(client):
    assert client.get("/api/v1/health").status_code == 200


@pytest.mark.parametrize(
    "path",
    ["/api/v1/health", "/api/v1/vehicle", "/api/v1/runs", "/api/v1/configs", "/api/v1/device"],
)
def test_lan_bind_without_token_is_401(lan_client, path):
    r = lan_client.get(path)
    assert r.status_code == 401
    assert "token" in r.json()["detail"]


def test_lan_bind_with_token_in_header_query_or_cookie(lan_client):
    assert (
        lan_client.get("/api/v1/health", headers={"Authorization": f"Bearer {TOKEN}"}).status_code
        == 200
    )
    assert lan_client.get(f"/api/v1/health?token={TOKEN}").status_code == 200
    lan_client.cookies.set("ocs_token", TOKEN)
    assert lan_client.get("/api/v1/health").status_code == 200


def test_wrong_token_is_401(lan_client):
    r = lan_client.get("/api/v1/health", headers={"Authorization": "Bearer not-the-token-at-all"})
    assert r.status_code == 401


def test_websocket_needs_the_token_too(lan_client):
    with (
        pytest.raises(WebSocketDisconnect) as info,
        lan_client.websocket_connect("/api/v1/runs/1/stream") as ws,
    ):
        ws.receive_json()
    assert info.value.code == 4401


def test_a_token_is_generated_when_none_is_configured(tmp_path):
    app = create_app(Settings(host="0.0.0.0", database_url=f"sqlite:///{tmp_path}/db"))
    assert app.state.token_generated and len(app.state.token) >= 24
    with TestClient(app) as c:
        assert c.get("/api/v1/health").status_code == 401
        assert c.get(f"/api/v1/health?token={app.state.token}").status_code == 200


def test_cors_is_closed(client):
    r = client.get("/api/v1/health", headers={"Origin": "http://evil.example"})
    assert "access-control-allow-origin" not in r.headers
